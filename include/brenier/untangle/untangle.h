// Foldover-free untangling of planar triangle maps and tetrahedral maps with fixed vertices.
// SPDX-License-Identifier: GPL-3.0-or-later
//
// Method: V. Garanzha, I. Kaporin, L. Kudryavtseva, F. Protais, N. Ray, D. Sokolov,
// "Foldover-free maps in 50 lines of code", ACM TOG 40(4), 2021. Each element t has a reference
// shape (its edge matrix R_t, det R_t > 0) and a Jacobian J_t = D_t R_t⁻¹, D_t the edge matrix
// of the current positions. The energy
//     E_ε = Σ_t w_t [ (1−θ) f_ε(J_t) + θ g_ε(J_t) ],
//     2D: f = tr(JᵀJ) / χ(det J, ε),        g = (det² J + 1) / χ(det J, ε),
//     3D: f = tr(JᵀJ) / χ(det J, ε)^{2/3},  g = (det² J + 1) / χ(det J, ε),
//     χ(D, ε) = (D + sqrt(ε² + D²)) / 2,
// is finite for folded elements (det J ≤ 0) while ε > 0; it is minimized over the free vertices
// by L-BFGS while ε is driven to 0 by the paper's rule, so that the minimizer of the limit
// (the shape/volume-distortion energy with its barrier at det J = 0) is fold-free. f is the
// conformal (2D) or shape (3D) distortion relative to the reference, g is minimal at
// det J = 1: the reference's area/volume. θ weighs area/volume against shape.
//
// Preconditions: rows of F/T index rows of X; reference has one entry per element, each with
// positive determinant; fixed has one entry per vertex. Elements whose vertices are all fixed
// cannot move: they are counted in the result but do not stop the others.
// Failure: invalid input throws brenier::Error; a map that cannot be made fold-free within the
// iteration limits is returned in its best state with inverted_after > 0 (never NaN: a step
// that produces a non-finite energy is rejected).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "brenier/core/types.h"

namespace brenier {

struct UntangleOptions {
  /// θ: weight of the area/volume term g against the shape term f. The paper uses 1/128 for
  /// untangling in 2D; maps that must keep areas (area-preserving) weigh area more.
  double theta = 1.0 / 128;
  /// Outer iterations (ε updates); each runs at most `lbfgs_iterations` L-BFGS steps.
  int max_outer_iterations = 100;
  int lbfgs_iterations = 200;
  /// L-BFGS history length.
  int lbfgs_memory = 8;
  /// An L-BFGS stage stops when every free vertex's gradient, relative to its stiffness
  /// Σ_t w_t / ℓ_t over its elements (ℓ_t = det(R_t)^{1/d}, the reference size), falls below
  /// this, or when an iteration lowers E_ε by less than stage_tolerance × E_ε (the reference
  /// code's L-BFGS stops on the same relative decrease).
  double gradient_tolerance = 1e-8;
  double stage_tolerance = 1e-6;
  /// false: the relative-decrease test applies only while no element is folded, and not on a
  /// stage's first step: on a large mesh a few folded elements weigh too little in E_ε for
  /// that test to see them, and stages of one or two steps leave them folded while ε
  /// shrinks (the whole-mesh stage of volume_preserving.h sets it). A stage with folded
  /// elements still stops after 30 consecutive steps of such tiny decrease (a stalled stage
  /// run to lbfgs_iterations cost minutes on armadillo's rings for nothing).
  bool stop_stage_while_folded = true;
  /// The outer loop stops once no element has det J ≤ 0 and the last stage lowered E by less
  /// than this fraction.
  double energy_tolerance = 1e-5;
  /// Threads for the energy and gradient sums (0: TBB's default).
  int threads = 0;
};

/// Vertices that slide on spheres (2D: circles) instead of being free or fixed: a vertex v
/// with fixed[v] == 0 and on[v] = s ≥ 0 stays on the sphere of centre center[s] (2D: its x, y)
/// and radius radius[s] > 0; it is projected onto it first (radially from the centre), then
/// moves only along it. on empty: no sliding vertex. Used to untangle maps whose boundary must
/// stay on the unit circle, the circles of a circle domain, or the unit sphere bounding a ball
/// while its vertices redistribute along it.
///
/// Sliding alone would let boundary vertices pass one another along their sphere (every element
/// positive, yet the boundary folded over itself and interior vertices across it). So each
/// boundary edge (2D) or boundary triangle (3D) whose vertices all lie on sphere s is joined to
/// the sphere's centre by an order element, oriented as most of them are at the start, whose
/// barrier keeps the boundary's central projection onto the sphere locally injective: a
/// fold-free result has each such boundary covering its sphere once, in its original order.
/// Order elements weigh order_weight × the mean element weight and are not counted as inverted
/// elements in the result.
struct SlidingConstraints {
  std::vector<int> on;                 ///< per vertex: its sphere, or −1 (none)
  std::vector<Eigen::Vector3d> center;  ///< per sphere
  std::vector<double> radius;          ///< per sphere
  double order_weight = 1e-2;          ///< 0: no order elements
};

struct UntangleResult {
  Index inverted_before = 0;  ///< elements with det J ≤ 0 at the start
  Index inverted_after = 0;   ///< elements with det J ≤ 0 at the end (0: fold-free)
  Index inverted_fixed = 0;   ///< of inverted_after, elements with every vertex fixed
  /// Order elements (see SlidingConstraints) with det ≤ 0 at the end: > 0 means a sliding
  /// boundary still folds over itself along its sphere (e.g. it started winding around its
  /// centre other than once), although its real elements may all be positive.
  Index order_inverted_after = 0;
  double min_det_before = 0;  ///< min over elements of det J at the start
  double min_det_after = 0;   ///< min over elements of det J at the end
  double energy = 0;          ///< E_ε at the end (ε as last used)
  double epsilon = 0;         ///< the last ε
  int outer_iterations = 0;
  int lbfgs_iterations = 0;   ///< total over all stages
  long evaluations = 0;       ///< energy + gradient evaluations (line searches included)
  double seconds = 0;
};

/// Planar triangles: X (n×2) is moved in place (free vertices only). reference[t] is the
/// 2×2 edge matrix [p1−p0, p2−p0] of face t's reference triangle (det > 0: counter-clockwise).
/// weight[t] is w_t (empty: |det reference[t]| / 2, the reference area).
UntangleResult untangle_triangles(Points2& X, const Triangles& F,
                                  const std::vector<Eigen::Matrix2d>& reference,
                                  const std::vector<char>& fixed,
                                  const std::vector<double>& weight = {},
                                  const UntangleOptions& options = {},
                                  const SlidingConstraints& sliding = {});

/// Tetrahedra: X (n×3) is moved in place (free vertices only). reference[t] is the 3×3 edge
/// matrix [p1−p0, p2−p0, p3−p0] of tet t's reference (det > 0: positively oriented).
/// weight[t] is w_t (empty: det reference[t] / 6, the reference volume).
UntangleResult untangle_tetrahedra(Points3& X, const Tetrahedra& T,
                                   const std::vector<Eigen::Matrix3d>& reference,
                                   const std::vector<char>& fixed,
                                   const std::vector<double>& weight = {},
                                   const UntangleOptions& options = {},
                                   const SlidingConstraints& sliding = {});

/// E_ε of the map X (every vertex free) for this θ and ε, with the user's weights (empty: the
/// reference areas); `gradient`, when given, receives dE_ε/dX (n×2). +∞ where a term is not
/// finite. The energy untangle_triangles minimizes, exposed for checks and diagnostics.
double untangle_energy(const Points2& X, const Triangles& F,
                       const std::vector<Eigen::Matrix2d>& reference,
                       const std::vector<double>& weight, double theta, double epsilon,
                       Points2* gradient = nullptr);

/// The same for tetrahedra (3D energy; weights empty: the reference volumes).
double untangle_energy(const Points3& X, const Tetrahedra& T,
                       const std::vector<Eigen::Matrix3d>& reference,
                       const std::vector<double>& weight, double theta, double epsilon,
                       Points3* gradient = nullptr);

/// Reference edge matrices from a shape map and target areas: face t of `shape` (n×2, e.g.
/// the conformal image) scaled uniformly to area target_area[t]; a face of `shape` that is
/// degenerate or folded gets the equilateral triangle of that area.
std::vector<Eigen::Matrix2d> scaled_reference_triangles(const Points2& shape, const Triangles& F,
                                                        const std::vector<double>& target_area);

/// The same for tetrahedra: tet t of `shape` (n×3) scaled uniformly to target_volume[t]; a
/// degenerate or inverted tet gets the regular tetrahedron of that volume.
std::vector<Eigen::Matrix3d> scaled_reference_tetrahedra(const Points3& shape,
                                                         const Tetrahedra& T,
                                                         const std::vector<double>& target_volume);

}  // namespace brenier
