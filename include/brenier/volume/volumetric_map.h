// Volumetric maps of tet meshes with Dirichlet boundary: harmonic, as-conformal-as-possible
// (ACAP) and the scaled-rotated-Jacobian map (E_s), following Paillé & Poulin,
// "As-conformal-as-possible discrete volumetric mapping", Computers & Graphics 36(5) 2012.
//
// Input: a tet mesh (V n×3, T k×4; orientation does not matter here) and a BoundaryMap
// (boundary vertices and their images, volume/boundary_map.h). Output: the image of every
// vertex (n×3); boundary vertices get exactly their given positions.
//
// Harmonic (step 2 of the paper): L_II X_I = −L_IB X_B with L the cotan tet Laplacian
// (geometry/laplacian.h; P1 stiffness, so affine boundary data are reproduced exactly on any
// mesh), the three coordinates solved with one CHOLMOD factorization, or (solver JacobiCg, the
// paper's method) Jacobi-preconditioned CG per coordinate.
//
// ACAP (steps 3–4). Notation per tet t: volume V_t, ∇φ_i the gradient of the hat function of
// its vertex i, n_i = 3V_t ∇φ_i (the area vector of the face opposite i, pointing toward i:
// |n_i| = face area, |∇φ_i| = 1/height = area/(3V_t)). A linear map f has Jacobian
// J = Σ_i f_i ∇φ_iᵀ = Σ_i f_i n_iᵀ / (3V_t).
//  * Rotation: R_t = the rotation factor of the polar decomposition of the harmonic map's
//    Jacobian, J_t = R_t S_t (SVD J = U Σ Wᵀ, R = U Wᵀ, with U's last column negated when
//    det < 0, so R_t is always a proper rotation — as in warped stiffness).
//  * Generalized Cauchy–Riemann operator. A map is conformal where its Jacobian is a scaled
//    rotation s·R. With R_t fixed, write J' = R_tᵀ J and ask J' = s·I. In 2D this is the
//    Cauchy–Riemann system u_x = v_y, u_y = −v_x; its 3D generalization (f = (u, v, w)) is
//        uniform scaling:  u_x − v_y = 0,  v_y − w_z = 0,  w_z − u_x = 0,
//        orthogonality:    u_y + v_x = 0,  u_z + w_x = 0,  v_z + w_y = 0,
//    six linear equations C(J') = 0 in the entries of J' (J'_ab = ∂f'_a/∂x_b). Each vertex i
//    contributes C(f'_i n_iᵀ) / (3V_t) = D_i f'_i / (3V_t) with the 6×3 block, n = (n_x, n_y, n_z),
//        D_i = [ a·n_x  −a·n_y   0     ;   0     a·n_y  −a·n_z ;  −a·n_x   0     a·n_z ;
//                b·n_y   b·n_x   0     ;   b·n_z   0     b·n_x ;   0      b·n_z  b·n_y ],
//    a = √(2ω), b = √(2(1−ω)): ω weights the squared scaling rows against the orthogonality
//    rows (ω = 0.5 gives a = b = 1, the plain operator). The ACAP energy is
//        E(f) = Σ_t V_t |C(R_tᵀ J_t(f))|² = Σ_t |Σ_j D_tj R_tᵀ f_j|² / (9V_t) = fᵀ K f,
//        K_ij = Σ_t R_t D_tiᵀ D_tj R_tᵀ / (9V_t)        (3×3 blocks, the paper's formula),
//    symmetric PSD; its kernel holds translations and every f with R_tᵀ J_t ∈ {s·I + W, W
//    antisymmetric} on all tets, in particular f = s·R·x + c whenever R_t = R (so a scaled
//    rotation of the source is reproduced exactly). ACAP solves K_II f_I = −K_IB f_B (3n_I
//    unknowns, vertex-major x0 y0 z0 x1 ...), by CHOLMOD or Jacobi-CG started at the harmonic
//    map. `acap_iterations` > 1 recomputes the rotations from the last ACAP map and solves
//    again (the paper does one).
//  * ω. The paper describes ω as the weight of the uniform-scaling equations against the
//    orthogonality equations (ω = 0.5: equal weight; best range 0.3–0.7) but its formula for
//    the scaled rows could not be consulted here. Two readings are possible: weights ω and
//    1 − ω on the squared groups (the energy ω·E_scale + (1 − ω)·E_ortho), or ω and 1 − ω on
//    the rows themselves (ω², (1 − ω)² on the squares). This library takes the first: the
//    rows are scaled by √(2ω), √(2(1 − ω)); the factor 2 only makes ω = 0.5 the unweighted
//    operator and does not change the minimizer. Under the other reading our ω corresponds to
//    ω'²/(ω'² + (1 − ω')²) (e.g. the paper's 0.3 / 0.7 would be ours 0.155 / 0.845). ω ∈ (0, 1)
//    keeps K_II definite.
//  * Inversions. The quadratic energy does not see orientation: with the rotations of a
//    harmonic map that squeezes some tets nearly flat (real models, where the sphere map
//    shrinks protrusions by orders of magnitude), the ACAP solve can fold tets the harmonic
//    map keeps positive. With `prevent_new_inversions` (default) the result is then blended
//    back toward the harmonic map per vertex, x_v = h_v + λ_v (a_v − h_v): every round, the
//    vertices of each tet that is inverted in x but not in h, and their neighbours, get λ
//    halved (λ < 1/64 becomes 0), until no such tet remains. Since λ = 0 everywhere is the
//    harmonic map, this ends, and the result never has a tet inverted that the harmonic map
//    has positive; `inversion_guard` reports what it did (vertices blended, rounds, tets the
//    plain solve had folded). Before the blend, a local untangling runs (up to
//    untangle_passes passes): each free vertex of a folded tet moves to its neighbours'
//    centroid, or ½ or ¼ of the way, whichever leaves fewer folded tets around it, or as
//    many with a larger smallest volume (kept where it is otherwise). This keeps ACAP's
//    positions where the harmonic map is nearly flat (reverting there would bring back its
//    huge distortion); the blend then only handles what is left (λ multiplies the untangled
//    displacement). Disabled, the plain linear ACAP solution is returned.
//  * Distortion polish (`polish_passes` > 0, default, with the guard). The blend mixes ACAP
//    and harmonic positions, and tets between vertices at different λ can end up far more
//    distorted than in either map; such outliers dominate the raw means. So, last, every free
//    vertex of a tet that measures worse than in the harmonic map (e_angle or e_volume as the
//    metrics define them, metrics/volume_distortion.h, with the image's volume scale) and
//    either has a value above polish_level (outliers) or touches a vertex the guard moved,
//    tries
//    its harmonic position, the points ¼, ½, ¾ of the way from there to its own, and its
//    neighbours' centroid and points ½, ¼, 1/10 of the way to it; it takes the one with the
//    smallest Σ V_t (e_angle_t + e_volume_t) over its tets, but only if neither Σ V_t e_angle_t
//    nor Σ V_t e_volume_t grows, no tet around it becomes inverted and no inverted tet grows
//    (Pareto descent: with the image's volume scale held, the raw means of both energies can
//    only decrease; the total image volume Σ|v_t| cannot grow, so neither can the 1/det part
//    of e_volume through the metrics' normalization). It measures what the metrics measure:
//    image tets they leave out as degenerate (|v_t| ≤ 10⁻¹² · mean |v|) are left out of the
//    sums and no move may add one; a move that brings one back pays its (huge) value. Moved
//    vertices and their neighbours are looked at again, for up to polish_passes passes. Where
//    the guard did nothing and no tet is above polish_level (or none is worse than harmonic),
//    nothing moves: the plain ACAP solution stands.
//
// Scaled-rotated-Jacobian map (E_s, the alternative the paper compares): minimizes
// E_s(f) = Σ_t V_t ‖J_t(f) − s_t R_t‖²_F over f and per-tet similarities s_t R_t, by local-global
// iterations started at the harmonic map: local R_t from the polar decomposition, s_t =
// tr(R_tᵀ J_t)/3 (clamped ≥ 0); global L_II f_I = b_I − L_IB f_B with b_i = Σ_t V_t s_t R_t ∇φ_ti
// (one factorization of L_II reused). Stops when E_s decreases by less than es_tolerance
// (relative) or after es_iterations.
//
// Failure: InputError for inconsistent sizes, boundary vertices out of range, or a mesh whose
// every vertex is on the boundary (nothing to solve is fine: the image is the boundary data
// and figures are 0); NumericalError when a factorization fails or CG does not converge.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "brenier/core/types.h"
#include "brenier/mesh/tet_mesh.h"
#include "brenier/solve/spd_solver.h"
#include "brenier/volume/boundary_map.h"

namespace brenier {

enum class VolumeMethod { Harmonic, Acap, ScaledRotation };
std::string_view to_string(VolumeMethod method);
/// "harmonic", "acap", "es" (also "scaled-rotation"); InputError otherwise.
VolumeMethod parse_volume_method(std::string_view name);

enum class VolumeSolver {
  Cholmod,   ///< sparse Cholesky (SpdSolver, CHOLMOD supernodal; Eigen when CHOLMOD is absent)
  JacobiCg,  ///< Jacobi-preconditioned CG (the paper's solver)
  /// Harmonic by sparse Cholesky; ACAP by CG preconditioned with that Cholesky factor of L_II
  /// applied to each coordinate (K_II and L_II ⊗ I₃ are spectrally equivalent by a Korn-type
  /// inequality for the trace-free symmetric gradient, so the iteration count stays nearly
  /// constant as the mesh is refined), started at the harmonic map. The ACAP matrix is never
  /// factored: the fastest option for large meshes.
  LaplacianPcg,
  /// No factorization of any fine matrix: the harmonic map by CG preconditioned with a
  /// smoothed-aggregation AMG V-cycle of L_II (solve/multigrid.h; the three coordinates as
  /// one block), ACAP by CG preconditioned with that V-cycle applied to each coordinate (the
  /// spectral equivalence of LaplacianPcg, with the V-cycle in place of the exact inverse),
  /// started at the harmonic map. Iteration counts stay nearly constant under refinement and
  /// memory stays linear in the mesh size: the default, and the fastest from ~10⁴ tets up.
  Multigrid,
};
std::string_view to_string(VolumeSolver solver);
/// "cholmod" (also "direct"), "jacobi-cg" (also "cg"), "laplacian-pcg", "multigrid" (also
/// "amg"); InputError otherwise.
VolumeSolver parse_volume_solver(std::string_view name);

struct VolumeMapOptions {
  VolumeMethod method = VolumeMethod::Acap;
  VolumeSolver solver = VolumeSolver::Multigrid;  ///< fastest: nothing is factored
  double omega = 0.5;          ///< ACAP weight, in (0, 1)
  int acap_iterations = 1;     ///< rotation updates (1 = the paper)
  bool prevent_new_inversions = true;  ///< ACAP: untangle, then blend toward harmonic
  int untangle_passes = 50;             ///< of the local untangling (0: blend only)
  int polish_passes = 20;  ///< ACAP with the guard: distortion polish passes (0: none)
  double polish_level = 10;  ///< polish tets above this e_angle or e_volume (and guard moves)
  PcgOptions pcg{1e-10, 20000};
  /// Multigrid: relative residual of the harmonic solve, tighter than pcg.tolerance because
  /// the harmonic map is the start and reference of every ACAP figure and nearly flat image
  /// tets of real models (bunny00) react to residuals of 1e-8.
  double harmonic_tolerance = 1e-13;
  int es_iterations = 100;     ///< E_s local-global iterations (max)
  double es_tolerance = 1e-6;  ///< relative decrease of E_s that stops the iterations
};

/// Timings and solver figures of one linear solve (three coordinates or one blocked system).
struct SolveFigures {
  Index unknowns = 0;
  long long nonzeros = 0;        ///< of the interior matrix
  double assemble_seconds = 0;
  double solve_seconds = 0;      ///< factorization + solves, or CG
  int iterations = 0;            ///< CG (sum over right-hand sides)
  double relative_residual = 0;  ///< max over right-hand sides, recomputed
};

/// What the ACAP inversion guard did (all 0 when the plain solve folded nothing new).
struct InversionGuardFigures {
  Index new_inverted_tets = 0;  ///< tets the plain ACAP solve inverted, harmonic positive
  Index blended_vertices = 0;   ///< vertices with λ < 1
  Index reverted_vertices = 0;  ///< vertices with λ = 0 (harmonic position)
  Index untangled_vertices = 0; ///< vertices the untangling moved
  Index after_untangling = 0;   ///< new folds left for the blend
  int untangle_passes = 0;
  int rounds = 0;               ///< of the blend
  double seconds = 0;
  /// Sums the figures of another round (the ACAP iterations each run the guard).
  InversionGuardFigures& operator+=(const InversionGuardFigures& o) {
    new_inverted_tets += o.new_inverted_tets, blended_vertices += o.blended_vertices;
    reverted_vertices += o.reverted_vertices, untangled_vertices += o.untangled_vertices;
    after_untangling += o.after_untangling, untangle_passes += o.untangle_passes;
    rounds += o.rounds, seconds += o.seconds;
    return *this;
  }
};

/// What the distortion polish did.
struct DistortionPolishFigures {
  Index worse_tets = 0;          ///< tets measuring worse than the reference at the start
  Index candidate_vertices = 0;  ///< their free vertices
  Index moves = 0;               ///< accepted vertex moves
  Index moved_vertices = 0;      ///< distinct vertices moved
  int passes = 0;
  double seconds = 0;
  /// Sums the figures of another polish (one per ACAP iteration).
  DistortionPolishFigures& operator+=(const DistortionPolishFigures& o) {
    worse_tets += o.worse_tets, candidate_vertices += o.candidate_vertices;
    moves += o.moves, moved_vertices += o.moved_vertices;
    passes += o.passes, seconds += o.seconds;
    return *this;
  }
};

struct VolumeMapResult {
  VolumeMethod method = VolumeMethod::Harmonic;
  VolumeSolver solver = VolumeSolver::Cholmod;
  double omega = 0.5;
  Points3 image;           ///< n×3
  Points3 harmonic_image;  ///< the harmonic map (every method starts from it)
  SolveFigures harmonic, acap;
  double rotation_seconds = 0;
  double harmonic_seconds = 0;  ///< assemble + solve of the harmonic step
  double seconds = 0;           ///< whole map (boundary map not included)
  double energy = 0;            ///< ACAP energy fᵀKf or E_s of the result (0 for harmonic)
  double initial_energy = 0;    ///< the same energy of the harmonic map
  int es_iterations = 0;
  InversionGuardFigures inversion_guard;  ///< ACAP (summed over acap_iterations)
  DistortionPolishFigures polish;         ///< ACAP (summed over acap_iterations)
  double plain_energy = 0;  ///< ACAP energy of the plain solve, before the guard
};

/// Per-tet proper rotation factor of the polar decomposition of the Jacobian of V → image
/// (identity for a degenerate tet).
std::vector<Eigen::Matrix3d> jacobian_rotations(const Points3& V, const Tetrahedra& T,
                                                const Points3& image);

/// The 3n×3n ACAP matrix K (vertex-major), see above; rotations.size() == T.rows().
SparseMatrix acap_operator(const Points3& V, const Tetrahedra& T,
                           const std::vector<Eigen::Matrix3d>& rotations, double omega = 0.5);

/// E(f) = Σ_t V_t |C(R_tᵀ J_t(f))|² evaluated per tet (equals fᵀKf).
double acap_energy(const Points3& V, const Tetrahedra& T,
                   const std::vector<Eigen::Matrix3d>& rotations, double omega,
                   const Points3& image);

/// The harmonic map alone.
VolumeMapResult harmonic_volume_map(const TetMesh& mesh, const BoundaryMap& boundary,
                                    const VolumeMapOptions& options = {});
/// options.method decides (harmonic, ACAP, E_s).
VolumeMapResult volume_map(const TetMesh& mesh, const BoundaryMap& boundary,
                           const VolumeMapOptions& options = {});

/// Untangles `target` locally, then blends it toward `reference` per vertex (x_v = r_v +
/// λ_v (u_v − r_v), u the untangled positions, λ halved on the vertices of every tet inverted
/// in x but not in `reference`, and on their neighbours, until none is left; see above).
/// Vertices where target = reference are untouched.
/// Orientation is judged against the source mesh V (tets of either orientation).
Points3 blend_out_new_inversions(const Points3& V, const Tetrahedra& T, const Points3& reference,
                                 const Points3& target, InversionGuardFigures* figures = nullptr,
                                 int untangle_passes = 50);

/// The distortion polish (see above): moves the free vertices (all but fixed_vertices) of the
/// tets where `target` measures worse than `reference` and that have a value above `level` or
/// a vertex in seed_vertices, each only where neither local energy sum grows, no tet around
/// it becomes inverted and no inverted tet grows; returns the polished positions. Like the
/// metrics (VolumeMetricsOptions::degenerate_ratio), tets with image volume ≤
/// degenerate_ratio · mean |v| are left out of the sums, and no move adds one.
/// Orientation is judged against the source mesh V (tets of either orientation).
Points3 polish_against_reference(const Points3& V, const Tetrahedra& T, const Points3& reference,
                                 const Points3& target, const std::vector<Index>& fixed_vertices,
                                 DistortionPolishFigures* figures = nullptr, int passes = 20,
                                 double level = 10,
                                 const std::vector<Index>& seed_vertices = {},
                                 double degenerate_ratio = 1e-12);

/// T with each negatively oriented tet's last two vertices swapped (for the metrics, which
/// assume positive source orientation); `flipped` counts them.
Tetrahedra positively_oriented(const Points3& V, const Tetrahedra& T, Index* flipped = nullptr);

}  // namespace brenier
