// Discrete conformal maps of triangle meshes: topological disk → unit disk, closed genus-0
// surface → unit sphere, genus-0 surface with several boundaries → circle domain (unit disk
// minus round holes). One method underlies all three: discrete conformal equivalence by vertex
// scaling with intrinsic Delaunay (Ptolemy) flips — Gillespie, Springborn, Crane, "Discrete
// conformal equivalence of polyhedral surfaces", ACM TOG 40(4) 2021 — solved by Newton's
// method on the convex energy of Springborn–Schröder–Pinkall ("Conformal equivalence of
// triangle meshes", SIGGRAPH 2008) whose Hessian is the cotan Laplacian of the current
// intrinsic Delaunay triangulation, with a backtracking line search.
//
//  * Disk / circle domain: curvature 0 at interior vertices; on each boundary loop the
//    turning angle at vertex i is (α_{i−1} + α_i)/2, where α are the central angles of the
//    loop's current edge lengths inscribed in a circle (negated for inner loops). These
//    targets are refreshed from the solution until they stop changing, so at the fixed point
//    every loop is a polygon inscribed in a circle (Anderson-accelerated fixed point; a loop
//    of three vertices is on a circle whatever its shape and keeps the input's angles). The
//    flat metric is laid out, the outer circle scaled to the unit circle, the interior
//    optionally refined (cotan-harmonic extension, see ConformalOptions::harmonic_refinement),
//    and a Möbius automorphism of the disk normalizes it.
//  * Sphere: one vertex v∞ is removed; the rest is flattened with u_j = −2 log ℓ(j, v∞) on its
//    link (Dirichlet) and curvature 0 inside. This is exactly the stereographic projection from
//    v∞ of a vertex-scaled inscribed polyhedron (SSP 2008, §5), so inverse stereographic
//    projection gives the spherical map; a Möbius transformation then balances it. Newton
//    starts from u = −2 log|x − x∞| (the inversion of R³ about x∞: a valid metric).
//
// The original faces are drawn straight between the mapped vertices (flips change the
// intrinsic connectivity only, never the vertex set). A few faces (slivers of the input) can
// come out inverted that way; they are repaired by local averaging of their vertices
// (untangled_vertex_moves) and flipped_faces counts what remains. Layout and Möbius algebra
// run in long double; conformal factors are kept in the log domain, so huge conformal-factor
// ranges (conformal crowding) are reported, not turned into Inf or NaN.
//
// Preconditions: a manifold, consistently oriented mesh of the topology the target needs
// (check_conformal_topology says which and why not). Failure: InputError for wrong topology
// or degenerate input (zero-length edges); NumericalError when Newton does not converge.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "brenier/core/types.h"
#include "brenier/mesh/surface_mesh.h"
#include "brenier/solve/spd_solver.h"

namespace brenier {

enum class ConformalTarget { Auto, Disk, Sphere, CircleDomain };

std::string_view to_string(ConformalTarget target);
/// "auto", "disk", "sphere", "circle-domain"; throws InputError otherwise.
ConformalTarget parse_conformal_target(std::string_view name);

/// What the conformal maps need to know about a mesh's topology.
struct ConformalTopology {
  Index vertices = 0, faces = 0, edges = 0;
  Index unreferenced_vertices = 0;
  Index components = 0;
  Index boundary_loops = 0;
  Index euler_characteristic = 0;
  Index genus = 0;  ///< meaningful when manifold and oriented
  Index non_manifold_edges = 0, non_manifold_vertices = 0, misoriented_edges = 0;
  bool manifold() const { return non_manifold_edges == 0 && non_manifold_vertices == 0; }
  bool oriented() const { return misoriented_edges == 0; }
};

/// Counts everything above from F alone (works on any triangle soup).
ConformalTopology conformal_topology(const SurfaceMesh& mesh);
/// The target `Auto` stands for: disk (genus 0, one loop), sphere (genus 0, closed) or circle
/// domain (genus 0, ≥ 2 loops). Throws InputError saying why no conformal map is available
/// and what would work (cut a handle, split components, repair non-manifold parts).
ConformalTarget choose_conformal_target(const ConformalTopology& topology);
/// Throws InputError when `target` is impossible for this topology (message says why and
/// names the target that would work, if any).
void check_conformal_topology(const ConformalTopology& topology, ConformalTarget target);

struct ConformalOptions {
  double curvature_tolerance = 1e-11;  ///< max |Θ − θ| (angle sums), radians
  double circle_tolerance = 1e-12;     ///< max change of boundary turning targets at the fixed point
  int max_newton_iterations = 100;     ///< per Newton solve
  int max_boundary_iterations = 400;   ///< refreshes of the boundary targets (disk, circle domain)
  /// Sparse Cholesky for the Newton steps (Eigen's simplicial LDLᵀ measured faster than
  /// CHOLMOD supernodal on meshes of ≤ 40k vertices here, see bench/bench_conformal.cpp).
  SolverBackend solver = SolverBackend::Eigen;
  /// Disk and circle domain normalization: vertex sent to 0 (−1: with two boundary loops the
  /// circles are made concentric; otherwise the image is Möbius-centered so that the area
  /// centroid of the input (original face areas at the image face centroids) is 0).
  Index center_vertex = -1;
  /// Boundary vertex of the outer loop sent to 1 (−1: the first vertex of the outer loop).
  Index angle_vertex = -1;
  /// Circle domain: which boundary loop becomes the unit circle (index into the loops in the
  /// order of `ConformalResult::loops`; −1: the longest in the input metric).
  Index outer_loop = -1;
  /// Disk and circle domain: replace the interior by the cotan-harmonic extension of the
  /// boundary (the interior of Boundary First Flattening; for the disk also with the boundary
  /// slid along the circle to lower the conformal energy), blended back toward the discrete
  /// conformal layout as far as needed to keep every face positively oriented (a few inverted
  /// faces are repaired locally), whenever that lowers the area-weighted QC. (For the sphere
  /// the same step in the stereographic plane was measured worse and is not offered.)
  bool harmonic_refinement = true;
  /// Fold-free descent of the piecewise-linear QC after the layout (all targets): L-BFGS on the
  /// area-weighted mean σmax/σmin with the boundary condition kept (outer loop on the unit
  /// circle, inner loop vertices sliding on their circles, sphere vertices on S²) and no
  /// face ever inverted; the normalization is applied again afterwards. It is also what places
  /// the ear vertices of inner loops (see ConformalResult::ear_faces). Skipped for the sphere
  /// when three_points is set.
  bool qc_descent = true;
  /// L-BFGS iterations at most (0: off). Measured: 25 keep the QC at or below the anchors on
  /// every disk, sphere and circle-domain mesh of bench_conformal (40 gain a little more).
  int qc_descent_iterations = 25;
  /// Sphere: vertex removed during the computation (−1: automatic, the one with the best-shaped star).
  Index puncture_vertex = -1;
  /// Sphere: Möbius balancing (area centroid of the image at the origin).
  bool balance = true;
  /// Sphere: if all three are ≥ 0, these vertices go to 0, 1 and ∞ of the stereographic
  /// coordinate z = (x + iy)/(1 − z) (∞ = north pole), replacing the balancing.
  std::array<Index, 3> three_points = {-1, -1, -1};
};

/// One setting of ConformalOptions by name, as the CLI flags and the benchmark spell them:
///   center-vertex, angle-vertex, outer-loop, puncture-vertex, qc-descent-iterations,
///   max-newton-iterations (integers); curvature-tolerance (number); three-points ("a,b,c");
///   balance, harmonic-refinement, qc-descent ("true"/"false", "1"/"0", "on"/"off");
///   solver ("eigen", "cholmod", "automatic").
/// Throws InputError naming the setting for an unknown name or a value that does not parse.
void set_conformal_option(ConformalOptions& options, std::string_view name, std::string_view value);
/// Every "name=value" of `settings` applied in order on top of `base` (set_conformal_option).
ConformalOptions conformal_options_from_strings(const std::vector<std::string>& settings,
                                                ConformalOptions base = {});

/// A boundary loop of the image (disk, circle domain).
struct ImageCircle {
  std::vector<Index> vertices;  ///< the loop, surface on the left
  bool outer = false;
  Vector2d center = Vector2d::Zero();
  double radius = 0;
  /// max |‖z − center‖ − radius| / radius before the loop was projected onto its circle.
  double max_relative_deviation = 0;
  double input_length = 0;  ///< length of the loop on the input mesh
  /// max |‖z − center‖ − radius| / radius of the final image: 0 up to rounding, except for
  /// the ear vertices of inner loops, kept 5e-5 (relative) inside the circle.
  double final_relative_deviation = 0;
};

struct ConformalResult {
  ConformalTarget target = ConformalTarget::Disk;
  /// n×3 image: (x, y, 0) for planar targets, on the unit sphere for the sphere target.
  Points3 image;
  /// n×2 planar coordinates: the image for planar targets; for the sphere the stereographic
  /// coordinates from the north pole (a vertex at the pole gets +∞-free large values clamped).
  Points2 uv;
  /// λ per vertex and per face with e^{2λ} = image area / input area: per vertex from the
  /// discrete conformal factor (log domain, exact even under crowding), per face from the
  /// image triangle (long double).
  VectorXd vertex_log_factor, face_log_factor;
  double log_factor_min = 0, log_factor_max = 0;  ///< over vertices
  std::vector<ImageCircle> loops;                 ///< boundary loops (planar targets)

  // figures
  int newton_iterations = 0;     ///< total over all solves
  int boundary_iterations = 0;   ///< refreshes of the boundary targets
  long intrinsic_flips = 0;      ///< Ptolemy flips in the intrinsic triangulation
  double curvature_error = 0;    ///< max |Θ − θ| over all vertices of the final metric
  double circle_error = 0;       ///< max relative radial deviation of any loop (before projection)
  /// Area-weighted mean and max of σmax/σmin over the input faces, flipped (wrong orientation)
  /// and degenerate image faces: as metrics/surface_distortion.h measures them.
  double qc_mean = 0, qc_max = 0;
  Index flipped_faces = 0;
  /// Ear faces: faces with two edges on one inner boundary loop (circle domain). With their
  /// three vertices on the hole's circle they would lie inside the hole, inverted; their
  /// middle (ear) vertex is kept 5e-5 (relative) inside the circle, and the fold-free QC
  /// descent slides its neighbours along the circle until the face is positively oriented.
  Index ear_faces = 0;
  /// Ear faces that are still inverted (descent off or failed; included in flipped_faces).
  Index forced_inversions = 0;
  int qc_descent_iterations = 0;  ///< L-BFGS iterations of the QC descent (penalty phase included)
  double qc_mean_before_descent = 0;  ///< mean QC of the layout the descent started from
  Index degenerate_faces = 0;    ///< image faces of zero area in double precision
  long untangled_vertex_moves = 0;  ///< local averaging moves that repaired inverted faces
  double boundary_slide = 0;     ///< disk: fraction of the conformal-energy boundary slide kept
  double harmonic_blend = 0;     ///< weight t of the harmonic interior kept (0 = pure DCE layout)
  Index puncture_vertex = -1;    ///< sphere: vertex removed during the computation
  double seconds = 0;
  std::vector<std::string> warnings;
};

ConformalResult conformal_disk_map(const SurfaceMesh& mesh, const ConformalOptions& options = {});
ConformalResult conformal_sphere_map(const SurfaceMesh& mesh, const ConformalOptions& options = {});
ConformalResult circle_domain_map(const SurfaceMesh& mesh, const ConformalOptions& options = {});
/// Triage, then the map for `target` (Auto: chosen from the topology).
ConformalResult conformal_map(const SurfaceMesh& mesh, ConformalTarget target = ConformalTarget::Auto,
                              const ConformalOptions& options = {});

}  // namespace brenier
