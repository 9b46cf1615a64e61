// Area-preserving and importance-driven (measure-controlled) surface parameterizations:
// the composition of a conformal map φ with a semi-discrete optimal transport map
// (D. Gu et al., "Area-preserving surface mapping using optimal mass transport" / the OMT
// parameterizations of "Applications of optimal mass transportation"; DESIGN.md §1.1, §3).
//
// Pipeline, for a topological disk (→ unit disk), a genus-0 surface with several boundaries
// (→ its circle domain: unit disk minus round holes) or a closed genus-0 surface (→ S²):
//  1. conformal map φ (conformal/conformal_map.h);
//  2. spread (crowding-robust, `spread`): semi-discrete OT from the wanted measure carried
//     by the conformal image triangulation (density q_f / a_f on face f, q_f its share of
//     the input area times its importance weight, renormalized, a_f its image area) to
//     equal-mass uniform samples of Ω (sunflower points of the disk / circle domain;
//     Fibonacci points of S², the sphere punctured at its largest image face and projected
//     stereographically to a bounded planar triangulation); each vertex is sent through the
//     map (barycentric over the triangulation of the cell centroids ↦ samples; a least-
//     squares affine fit outside it), boundary vertices then onto their circle, sphere
//     vertices onto S². Crowding stays in the source as tiny faces of huge density, so the
//     OT starts and converges where the φ(vᵢ) coincide or nearly so;
//  2b. crowding rounds (automatic, `crowding_rounds`; when the spread is off): where the
//     conformal image crowds beyond what doubles and the OT resolve (image edges shorter
//     than `crowding_length` × the mean spacing √(|Ω|/n): camel's legs, long thin limbs),
//     each cluster of such points becomes one OT target carrying its summed mass, every
//     vertex moves to its cell's centroid, and the vertices of each cluster are spread over
//     the cluster's (now large) cell by the uniform-Laplacian (Tutte) extension of the ring
//     of resolved vertices around it (sphere: in the stereographic chart from the point
//     opposite the ring's centre; inner-circle vertices along their circle by input edge
//     length), then untangled. A round resolves the next stretch of a crowded limb; the
//     rounds stop when (almost) no crowded edge is left, and the classic step starts from
//     their image instead of φ (`crowding_rounds`, `crowded_vertices`, a warning);
//  3. classic step: targets Σ νᵢ δ_{xᵢ} at the spread image points xᵢ (without the spread:
//     the conformal points φ(vᵢ)), νᵢ = Σ_{f ∋ i} q_f / 3 · |Ω|; semi-discrete OT from the
//     uniform measure on Ω (disk: exact arcs; circle domain: the outer disk, each inner
//     disk one more target of mass π r² (`hole_targets`); sphere: spherical Laguerre cells)
//     to those targets; every vertex moves to the centroid of its cell, each inner circle
//     to its disk's (boundary vertices then onto their circle, sphere vertices onto S²);
//  4. mass correction (optional, `mass_corrections`): the OT is solved again from the
//     previous weights with νᵢ multiplied by (wanted / achieved vertex area of the image),
//     which removes part of the smoothing bias of the centroid step; the iterate with the
//     lowest logA is kept;
//  5. flip guard: faces of the image with signed area ≤ 0 (sphere: det[a, b, c] ≤ 0) are
//     untangled by moving their vertices, then growing rings around them, into the kernel of
//     their link polygon (vertex average of the kernel; sphere: in the gnomonic chart;
//     boundary vertices along their circle), a move that never folds a face; what that
//     leaves is untangled patch by patch with the foldover-free barrier of Garanzha et al.
//     2021 (untangle/untangle.h): each group of folded vertices grown by 1, 2, 4, … rings
//     (`patch_max_rings`), its ring fixed, reference triangles = the input triangles scaled
//     to their wanted share of the patch's area (`untangle_theta` weighs area against
//     shape); sphere patches in the gnomonic chart centred on the patch; circle vertices
//     fixed, or spread along their arc; a patch is kept only when it folds nothing; planar
//     images end with one patch of every vertex off the circles. What cannot be repaired is
//     counted in `folded_faces` and in `warnings`, never hidden;
//  6. local area polish (optional, `polish_sweeps`): nonlinear Gauss–Seidel on the
//     face-level log area ratios plus a small conformal term, Σ_f log²(a_f / t_f) + λ·MIPS_f
//     (`polish_angle_weight`), one vertex at a time, every step kept only if no face of the
//     star folds. OT fixes the area distribution down to the scale of
//     a vertex star; the centroid step cannot resolve the face-to-face variation of an
//     irregular mesh's triangle areas, and this step does. It is reported separately.
//     Then a global stage on the same energy (`polish_lbfgs_iterations`): L-BFGS over all
//     vertices at once, exact gradients, steps that fold a face rejected; it removes the
//     smooth, long-range part of the error that the sweeps reduce slowly (camel: logA
//     0.040 after 300 sweeps, 0.019 after 2000 L-BFGS iterations).
//
// Circle domain: an inner circle crowded far below its natural size (a boundary of long
// input length on a circle of tiny radius: head's eyes, the horns of a surface, the punctures
// of ChineseDragon) cannot take its boundary faces' share of the area. Each group of such
// circles is magnified together with the conformal image around it ("hole magnification"):
// a similarity about the group's centre inside the group, a radial equalization of the
// wanted measure (1-D transport along the radius) out to the nearest other circle, the
// identity beyond (magnify_crowded_holes in the source; `enlarged_holes`, `loops`, a warning).
// A circle the room left still keeps too small is enlarged in place: its loop is spread
// along the new circle and the image vertices the enlarged disk covers are re-placed by the
// harmonic extension ("hole fill" stage). In the classic step (`hole_targets`) the OT source
// is the outer disk and each inner disk one more target of mass π r²: the hole moves to its
// cell's centroid with the loop vertices' cells around it, instead of the loop vertices
// being projected onto a fixed circle (which bunched them on one arc). The barrier repair
// lets circle vertices slide along their circles when fixing them leaves folds. An outer
// loop of a few vertices (ChineseDragon-10kv's is a triangle) can only span their inscribed
// polygon, whatever the map: its vertices are spread along the circle by input length and
// the OT source is that polygon, not the disk (`outer_polygon_deficit`,
// `outer_polygon_vertices`, a warning); with the disk, the faces sent to its rim folded.
// Without the spread stage, or when it fails (conformal crowding): targets that coincide in double
// precision are merged for the OT (each copy keeps its own mass share) and separated again
// by the untangling; when the OT cannot start or converge from the conformal points (empty
// cells, iteration limit), it is retried from targets relaxed by uniform-Laplacian sweeps
// of φ (20, 80, 320; boundary fixed), which keeps their order but not φ itself — a warning
// and `relaxed_target_sweeps` say so. The mass correction and the polish then work on the
// image itself, not on φ.
//
// Preconditions: a manifold, consistently oriented, genus-0 mesh of the requested topology
// (check_conformal_topology). Failure: InputError (wrong topology, bad importance weights),
// NumericalError (the conformal map or the OT failed); remaining folds are reported in the
// result and in `warnings`.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <string>
#include <vector>

#include "brenier/conformal/conformal_map.h"
#include "brenier/core/types.h"
#include "brenier/mesh/surface_mesh.h"
#include "brenier/ot/semi_discrete_ot.h"

namespace brenier {

struct AreaPreservingOptions {
  ConformalTarget target = ConformalTarget::Auto;
  /// The conformal map's options; its final QC descent is off here: the OT moves every
  /// vertex anyway, and the descent's image (sheared near the boundary) leaves folds the
  /// untangling cannot repair (lion-head: 2 folds with it, 0 without; logA 0.0154 vs 0.0113).
  ConformalOptions conformal = [] {
    ConformalOptions c;
    c.qc_descent = false;
    return c;
  }();
  /// OT tolerance: max relative cell-mass error (default 1e-6).
  SemiDiscreteOtOptions ot;
  /// Per-face importance weights (m, finite, > 0): face f gets the share
  /// w_f·A_f / Σ w·A of the domain. Empty = all 1 (plain area-preserving map).
  VectorXd face_importance;
  /// Crowding-robust first stage (measure_spread): OT from the wanted measure on the
  /// conformal image triangulation (density q_f / a_f per face) to equal-mass uniform samples
  /// of the domain; the vertices are moved by that map and become the targets of the
  /// classic step. Off (the default): the classic step starts from the conformal image
  /// points. Measured on the disk meshes the spread gives a slightly higher final logA
  /// (lion-head 0.021 against 0.011) and is much slower (lion-head 128 s), so it is opt-in
  /// for strongly crowded conformal images.
  bool spread = false;
  /// Samples of the spread stage per vertex.
  double spread_samples_per_vertex = 2.0;
  /// Spread passes, each from the previous image (stops early when one does not lower logA).
  int spread_passes = 2;
  /// Newton iterations allowed to the first spread pass when more passes follow (the pass
  /// from the crowded conformal image is the slow one; an unconverged pass is replaced by
  /// the next, converged one).
  int spread_first_pass_iterations = 100;
  /// Also run the classic step (and its mass corrections) after a successful spread; the
  /// iterate with the lowest logA is kept. (Measured: the centroid step blurs the spread
  /// image, so it is off by default; it still runs when the spread fails.)
  bool classic_after_spread = false;
  /// Crowding rounds (at most this many; 0 = off): run when image edges are shorter than
  /// crowding_length × the mean vertex spacing √(|Ω|/n), i.e. where the conformal image
  /// crowds beyond what the OT can resolve. Each round merges such clusters into one OT
  /// target with their summed mass, moves every vertex to its cell's centroid and spreads
  /// each cluster's vertices over its cell by the harmonic (Tutte) extension of the ring
  /// around it (inner-circle vertices along their circle); the next round resolves the next
  /// stretch of a crowded limb. The classic step then starts from the result.
  int crowding_rounds = 40;
  double crowding_length = 0.01;
  /// The rounds run only where some cluster of at least 4 image points has edges shorter
  /// than crowding_trigger_length × the spacing (crowding the classic OT cannot resolve:
  /// camel, long limbs). Moderately crowded disks (mannequin-devil: edges down to ~1e-3 of
  /// the spacing) measured better with the classic step alone (logA 0.0185 vs 0.035).
  double crowding_trigger_length = 1e-6;
  /// The rounds stop once no more than this fraction of the vertices (or 8) is crowded.
  double crowding_stop_fraction = 0.002;
  /// OT tolerance of the crowding rounds (intermediate maps; the classic step after them
  /// solves to `ot.tolerance`).
  double crowding_ot_tolerance = 1e-3;
  /// After the crowding rounds: OT steps to the current image points with masses
  /// α^(1−s) ν^s (α the image's vertex areas, ν the wanted ones, s the largest that keeps
  /// every ratio ν_k/α within continuation_ratio), vertices moved to the centroids, until
  /// s = 1 and logA improves by less than continuation_tolerance (relative).
  int continuation_steps = 0;
  double continuation_ratio = 4.0;
  double continuation_tolerance = 0.02;
  /// Circle domain: an inner circle whose conformal radius is below this fraction of its
  /// natural radius (circumference = the loop's input length at the scale of the domain)
  /// is enlarged to the natural radius (as far as the other circles leave room): a
  /// crowded hole's boundary faces could not get their share of the area otherwise.
  double hole_enlargement_threshold = 0.5;
  /// Circle domain: when the polygon of the outer loop's conformal image vertices lacks more
  /// than this fraction of the outer disk's area (a loop of a few vertices, which the mesh
  /// cannot bend to a circle: ChineseDragon-10kv's outer loop is a triangle), the loop's
  /// vertices are spread along the circle by input edge length and the classic step's OT
  /// source is their polygon instead of the disk (the disk's rim beyond the polygon, which
  /// no face can cover, would fold the faces sent there). 0 = always the disk.
  double outer_polygon_deficit = 0.02;
  /// Circle domain: the classic step's OT source is the whole outer disk, and each inner
  /// circle's disk is one more target, of mass π r² at its centre (a convex source: the
  /// cells of a hole's loop vertices then surround the hole's cell, and the hole moves to
  /// its cell's centroid, its radius kept). False: the source is the current image
  /// triangulation (density 1) and the loop vertices are projected radially onto their
  /// fixed circles after the centroid step, which bunches them on one arc wherever the OT
  /// moves a hole's neighbourhood far (measured with it: head 15, lion 146 folds left).
  bool hole_targets = true;
  /// OT re-solves with masses corrected by the achieved vertex areas (0 = the plain
  /// centroid map of step 3). The iterate with the lowest logA (spread stage included) is kept.
  int mass_corrections = 3;
  /// Exponent of the multiplicative mass correction (1 = full, < 1 damped).
  double correction_exponent = 1.0;
  /// Untangling: rounds of local averaging before the folded region is grown by one ring.
  int untangle_rounds = 30;
  int untangle_max_rings = 6;
  /// Patch repair of what the kernel moves leave: each group of folded vertices grown by up
  /// to this many rings is untangled by the barrier energy with its ring fixed (kept only
  /// when it folds nothing; 0 = off).
  int patch_max_rings = 12;
  /// θ of the barrier untangling of the patches (untangle/untangle.h): weight of the area
  /// term against the shape term (reference: the input triangle scaled to its wanted area).
  double untangle_theta = 0.5;
  /// Sweeps of the local area polish (0 = off).
  int polish_sweeps = 300;
  /// Stop the polish when its energy (mean of log² area ratio + λ·MIPS) drops by less
  /// than this fraction in a sweep.
  double polish_tolerance = 1e-4;
  /// λ: weight of the conformal distortion (MIPS energy ‖J‖²/(2 det J) − 1 per face,
  /// against the input triangle) in the polish, so that fixing face areas does not wreck
  /// the angles (0 = areas only). Measured on mannequin-devil (300 sweeps): λ = 0 gives
  /// logA 0.016 but QC 37.7; λ = 0.0005 logA 0.018, QC 7.8; λ = 0.002 logA 0.024, QC 6.4.
  double polish_angle_weight = 0.0005;
  /// Global stage of the polish after the sweeps: L-BFGS iterations on the same energy, all
  /// vertices at once (0 = off); it removes the smooth, long-range part of the area error
  /// that the vertex-by-vertex sweeps reduce only slowly. Stops when 10 iterations lower the
  /// energy by less than polish_lbfgs_tolerance (relative).
  int polish_lbfgs_iterations = 2000;
  /// The L-BFGS cap instead when the OT source was a coarse outer loop's polygon
  /// (outer_polygon_deficit): a punctured surface, whose long tube between the punctures
  /// converges slowest (ChineseDragon-10kv: logA 0.0199 when stopped at 2000 iterations,
  /// 0.0171 at 5000). Elsewhere the extra iterations gain little for their time (bunny00:
  /// 0.0022 → 0.0021 for 1800 more iterations, ~220 s on a loaded machine).
  int polish_lbfgs_iterations_polygon = 5000;
  double polish_lbfgs_tolerance = 1e-4;
};

/// One stage of the pipeline as measured on the image (logA as in metrics: mean over faces
/// of |log r_f|, r_f the normalized area ratio against the wanted share q_f).
struct AreaPreservingStage {
  std::string name;            ///< "conformal", "ot", "ot+correction k", "untangle", "polish"
  double log_area_mean = 0;
  Index folded_faces = 0;
  double ot_max_relative_error = 0;  ///< for OT stages
  int ot_iterations = 0;
  double seconds = 0;          ///< duration of the stage
};

struct AreaPreservingResult {
  ConformalTarget target = ConformalTarget::Disk;
  ConformalResult conformal;  ///< the map φ (its image, factors, loops, figures)
  /// n×3 area-preserving image: (x, y, 0) for planar targets, on the unit sphere for S².
  Points3 image;
  /// The image after OT, mass correction and untangling, before the local area polish.
  Points3 image_before_polish;
  /// n×2: the planar image (disk, circle domain); for the sphere, Lambert's cylindrical
  /// equal-area coordinates (longitude/2π + ½, (z + 1)/2) per vertex.
  Points2 uv;
  VectorXd face_share;  ///< q_f: wanted share of the domain per face (Σ = 1)
  double domain_measure = 0;  ///< |Ω| used for the OT (π, 4π, or the circle-domain area)

  // OT figures (of the OT solve whose centroids were kept)
  double ot_max_relative_error = 0, ot_rms_relative_error = 0;
  int ot_iterations = 0;       ///< Newton iterations, all solves
  int ot_solves = 0;
  Index ot_merged_targets = 0; ///< targets that coincided in double precision and were merged
  double ot_seconds = 0;       ///< all solves
  std::string ot_start;
  // spread stage
  Index spread_samples = 0;            ///< samples of the spread OT (0: stage not run)
  double spread_ot_max_relative_error = 0;
  int spread_ot_iterations = 0;
  double spread_seconds = 0;
  /// Circles of the output image (circle domain: the conformal circles, an enlarged
  /// crowded inner circle excepted; disk: the unit circle; sphere: empty).
  std::vector<ImageCircle> loops;
  Index enlarged_holes = 0;
  /// Circle domain: vertices of the outer loop when the OT source was their polygon
  /// (AreaPreservingOptions::outer_polygon_deficit); 0 when it was the disk.
  Index outer_polygon_vertices = 0;
  /// Crowding rounds run (0: the conformal image was resolvable) and the conformal image
  /// points found crowded in the first.
  int crowding_rounds = 0;
  Index crowded_vertices = 0;
  /// > 0 when the OT could not start from the conformal image points (crowding) and its
  /// targets were relaxed by this many uniform-Laplacian sweeps (a warning says so).
  int relaxed_target_sweeps = 0;

  // flip guard
  Index folded_before_repair = 0;  ///< folded faces of the kept OT centroid map
  Index folded_faces = 0;          ///< after untangling and polish (0 unless reported)
  /// Circle domain: faces with all 3 vertices on one inner circle that are left inverted (an
  /// ear face is repaired by moving its ear vertex 5e-5 × the radius off the circle, as the
  /// conformal map does). Not counted in folded_faces.
  Index forced_inversions = 0;
  long untangle_moves = 0;
  long polish_moves = 0;
  int polish_lbfgs_iterations = 0;  ///< iterations of the global polish stage

  double log_area_ot = 0;      ///< logA after OT (+ corrections), before the polish
  double log_area_final = 0;   ///< logA of `image`
  std::vector<AreaPreservingStage> stages;
  double seconds = 0;          ///< whole pipeline, conformal map included
  std::vector<std::string> warnings;
};

/// The area-preserving (or, with face_importance, measure-controlled) map of `mesh`.
AreaPreservingResult area_preserving_map(const SurfaceMesh& mesh,
                                         const AreaPreservingOptions& options = {});

/// Face shares q_f = w_f A_f / Σ w A (w empty = 1); InputError for bad weights.
VectorXd wanted_face_shares(const Points3& V, const Triangles& F, const VectorXd& face_importance);

/// Faces of a planar image with signed area ≤ 0 (P n×2), or of a sphere image with
/// det[a, b, c] ≤ 0 (P n×3 on the sphere): the count the flip guard reports.
Index count_folded_faces(const Points2& P, const Triangles& F);
Index count_folded_faces_on_sphere(const Points3& P, const Triangles& F);

}  // namespace brenier
