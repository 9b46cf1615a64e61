// Semi-discrete optimal transport in the plane by damped Newton on the power weights
// (Kitagawa, Mérigot, Thibert, "Convergence of a Newton algorithm for semi-discrete optimal
// transport", JEMS 2019; Gu et al., "Variational principles for Minkowski type problems,
// discrete optimal transport, and discrete Monge–Ampère equations", 2016).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <string>
#include <vector>

#include "brenier/core/error.h"
#include "brenier/core/types.h"
#include "brenier/ot/planar_domain.h"

namespace brenier {

/// What to do with targets that coincide exactly.
enum class CoincidentTargets {
  Refuse,  ///< status failure naming the first pair (the default)
  Merge,   ///< solve with one target carrying the summed mass; every copy reports the
           ///< shared weight and centroid, and its own share of the mass as its measure
};

/// How the Newton systems H δ = ν − μ are solved (see damped_newton in the solvers' notes).
enum class OtLinearSolver {
  /// Cholesky for surface diagrams (planar, spherical) of fewer than 100 000 sites and for
  /// volumetric ones of fewer than 8 000 sites; multigrid for larger ones (the Cholesky
  /// factor fills in: n log n in the plane, n^(4/3) in space).
  Automatic,
  /// CHOLMOD factorization of a Newton matrix; later systems by conjugate gradients
  /// preconditioned with it, refactorized when that converges slowly.
  Cholesky,
  /// Conjugate gradients preconditioned by a smoothed-aggregation AMG hierarchy of a Newton
  /// matrix (solve/multigrid.h), rebuilt when that converges slowly; no factorization of the
  /// fine matrix.
  Multigrid,
};

struct SemiDiscreteOtOptions {
  /// Stop when max_i |μ(W_i) − ν_i| / ν_i ≤ tolerance.
  double tolerance = 1e-6;
  int max_iterations = 100;
  /// Halvings of the Newton step before giving up on an iteration.
  int max_step_halvings = 40;
  CoincidentTargets coincident = CoincidentTargets::Refuse;
  /// Keep the final cells as polygons (arcs discretized) in the result, for drawing.
  bool keep_polygons = false;
  /// Start weights (size n, power-distance convention); empty = the safe default start.
  VectorXd initial_weights;
  OtLinearSolver linear_solver = OtLinearSolver::Automatic;
};

struct OtIteration {
  double max_relative_error = 0;  ///< max_i |μ(W_i) − ν_i| / ν_i at the accepted iterate
  double l2_error = 0;            ///< ‖μ(W) − ν‖₂
  double step = 0;                ///< accepted step length τ (0 for the start)
  int halvings = 0;
  double min_cell_mass = 0;
  double seconds = 0;             ///< since the start of the solve
  int cg_iterations = 0;          ///< preconditioned CG iterations of this step's solves
};

/// The figures every 3D-embedded solve (sphere, ball) returns: weights, cells' masses,
/// centroids (n×3) and costs, errors, counts and times, and the per-iteration history. The
/// meaning of each field is that of SemiDiscreteOtResult below.
struct OtResult3 {
  Status status;
  bool invalid_input = false;
  VectorXd weights, target_mass, cell_mass, cell_cost;
  Points3 centroid;
  double cost = 0, max_relative_error = 0, rms_relative_error = 0, mass_scale = 1;
  int iterations = 0, diagrams = 0;
  double seconds = 0, diagram_seconds = 0, integration_seconds = 0, linear_seconds = 0;
  int factorizations = 0;  ///< Cholesky factorizations of a Newton matrix
  int cg_iterations = 0;   ///< preconditioned CG iterations (factor or AMG hierarchy held)
  int multigrid_setups = 0;  ///< AMG hierarchies built (OtLinearSolver::Multigrid)
  std::string start;       ///< how the start weights were chosen
  std::vector<OtIteration> history;
};

/// The solution. Weights use the power-distance convention (power_diagram.h):
/// cell_i = {x ∈ Ω : |x − y_i|² − w_i ≤ |x − y_j|² − w_j}; the gauge is fixed by w_k = w⁰_k for
/// one index k (weights are defined up to a common constant).
struct SemiDiscreteOtResult {
  Status status;
  /// With a failed status: the input was at fault (sizes, non-finite values, masses ≤ 0,
  /// refused coincident targets, a start with empty cells), not the numerics.
  bool invalid_input = false;
  VectorXd weights;          ///< n
  /// Low-order parts of the weights: the solution is weights + weights_low (|weights_low| ≤
  /// ½ ulp); cell_mass and the other integrals are those of the compensated weights, which
  /// matters only for nearly coincident targets (see compute_power_cells). n, or empty.
  VectorXd weights_low;
  VectorXd target_mass;      ///< ν after scaling to Σν = μ(Ω)
  VectorXd cell_mass;        ///< μ(W_i ∩ Ω)
  Points2 centroid;          ///< n×2, ∫_{W_i} x dμ / μ(W_i)
  VectorXd cell_cost;        ///< ∫_{W_i} |x − y_i|² dμ
  double cost = 0;           ///< Σ_i cell_cost_i = W₂² between μ and Σ ν_i δ_{y_i}
  double max_relative_error = 0;
  double rms_relative_error = 0;
  double mass_scale = 1;     ///< factor applied to the input masses to reach μ(Ω)
  int iterations = 0;
  double seconds = 0;
  double diagram_seconds = 0;     ///< time spent in power-diagram constructions
  int diagrams = 0;               ///< number of power diagrams built
  double integration_seconds = 0; ///< time spent clipping and integrating cells
  double linear_seconds = 0;      ///< time spent assembling, factorizing and solving
  double analyze_seconds = 0;     ///< of which symbolic analyses (pattern changes)
  double factorize_seconds = 0;   ///< of which numeric factorizations
  int factorizations = 0;         ///< Cholesky factorizations of a Newton matrix
  int cg_iterations = 0;          ///< CG iterations preconditioned by the factorization held
                                  ///< or (Multigrid) by the AMG hierarchy held
  int multigrid_setups = 0;       ///< AMG hierarchies built (OtLinearSolver::Multigrid)
  std::string start;              ///< "voronoi", "scaled voronoi (s = …)" or "given"
  std::vector<OtIteration> history;
  std::vector<Index> merged_into;  ///< Merge: representative of each target (else empty)
  std::vector<std::vector<Vector2d>> polygons;  ///< with keep_polygons
};

/// Solves for the weights whose cells carry the target masses: μ(W_i(w) ∩ Ω) = ν_i.
/// targets: n×2; masses: n, all > 0 (scaled by μ(Ω)/Σν to total μ(Ω); the scale is reported).
/// Start: w = 0 (Voronoi) when every Voronoi cell has positive mass, else the power diagram
/// equal to the Voronoi diagram of targets pulled towards an interior point p,
/// w_i = (1 − s)|y_i − p|², with s small enough that all pulled points lie in a disk inside Ω:
/// no cell is empty, so targets outside Ω or on its boundary are solved too (for a
/// triangulated domain the pulled points must land in the interior ball found there).
/// Newton: solve H δ = ν − μ(W(w)) with H_ij = −facet_ij / (2|y_i − y_j|), H_ii = −Σ_j H_ij,
/// gauge pinned by adding H_kk to one diagonal entry (δ_k = 0 exactly since Σ(ν − μ) = 0),
/// CHOLMOD through SpdSolver for the first system, later ones by conjugate gradients
/// preconditioned with the last factorization (refactorized when that converges slowly),
/// or (options.linear_solver = Multigrid, and Automatic from 100 000 targets) every system by
/// CG preconditioned with an AMG hierarchy (rebuilt when that converges slowly); the step τ
/// is halved until every cell has mass ≥ ε₀ = ½ min(min ν, min μ(W(w⁰))) and ‖μ − ν‖₂ ≤ (1 − τ/2)‖μ_k − ν‖₂. Internally the targets are
/// renumbered along a Hilbert curve (memory locality; the diagrams are built without a new
/// spatial sort) and the weights carried in compensated form (weights_low); results come
/// back in input order.
/// Failure (status.ok false, best iterate returned): invalid input, coincident targets with
/// Refuse, a start with empty cells, a singular Hessian, no admissible step, or
/// max_iterations reached.
SemiDiscreteOtResult solve_semi_discrete_ot(const PlanarDomain& domain, const Points2& targets,
                                            const VectorXd& masses,
                                            const SemiDiscreteOtOptions& options = {});

}  // namespace brenier
