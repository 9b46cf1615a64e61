// Smoothed-aggregation algebraic multigrid (AMG) as a preconditioner for sparse SPD matrices
// of the Laplacian kind (scalar elliptic operators, e.g. a cotan Laplacian with Dirichlet
// rows removed), and a conjugate gradient that takes any preconditioner and solves several
// right-hand sides at once.
//
// Method (Vaněk, Mandel & Brezina, "Algebraic multigrid by smoothed aggregation for second
// and fourth order elliptic problems", Computing 56, 1996):
//  * strength of connection: j is a strong neighbour of i when |a_ij| ≥ θ √(a_ii a_jj)
//    (θ = 0.08 on the finest level, 0.05 below: coarse stencils are wider and flatter);
//  * greedy aggregation: (1) every node whose strong neighbours are all free starts an
//    aggregate with them; (2) the nodes left join the aggregate of their strongest aggregated
//    neighbour; (3) what is still left forms aggregates with its free neighbours;
//  * tentative prolongator P₀ (piecewise constant per aggregate: the constants are the near
//    kernel), smoothed by one damped Jacobi step P = (I − (4/3)/λ D_F⁻¹A_F) P₀ with A_F the
//    filtered matrix (strong connections only, the weak ones lumped onto the diagonal, which
//    keeps the coarse stencils narrow) and λ an upper estimate of ρ(D⁻¹A) (power iteration
//    × 1.1, at most the Gershgorin bound);
//  * Galerkin coarse matrices A_c = Pᵀ A P, until a level has ≤ coarse_size unknowns, which
//    is factored (SpdSolver);
//  * one V-cycle with a Chebyshev polynomial smoother in D⁻¹A on [λ/ratio, λ] before and after
//    the coarse correction (the same polynomial both times, so the V-cycle is a symmetric
//    operator: a valid CG preconditioner). Every smoother and transfer step is a sparse
//    matrix–vector product, run in parallel (TBB) over rows.
// The iteration count of CG with this preconditioner stays nearly constant under mesh
// refinement, unlike Jacobi-CG (∝ h⁻¹), and needs no factorization of the fine matrix (whose
// Cholesky factor fills in heavily in 3D).
//
// Preconditions: A square, symmetric (stored in full), positive definite, with a positive
// diagonal. Failures come back as a Status (non-square, non-finite or non-positive diagonal,
// a coarse factorization that fails).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <functional>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "brenier/core/error.h"
#include "brenier/core/types.h"
#include "brenier/solve/spd_solver.h"

namespace brenier {

struct AmgOptions {
  double strength_threshold = 0.08;  ///< θ of the strength of connection, finest level
  double coarse_strength_threshold = 0.05;  ///< θ on the coarser levels
  Index coarse_size = 2000;          ///< a level this small is factored
  int max_levels = 25;
  int smoother_degree = 2;           ///< Chebyshev degree (pre- and post-smoothing each)
  double smoother_ratio = 30;        ///< the smoother targets eigenvalues in [λ/ratio, λ]
};

struct AmgStats {
  std::vector<Index> level_sizes;     ///< unknowns per level, finest first
  std::vector<long long> level_nonzeros;
  double operator_complexity = 0;     ///< Σ nnz(A_l) / nnz(A_0)
  double setup_seconds = 0;
};

/// Row-major dense block: one row per unknown, one column per right-hand side.
using DenseBlock = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

class AmgPreconditioner {
 public:
  AmgPreconditioner();
  ~AmgPreconditioner();
  AmgPreconditioner(AmgPreconditioner&&) noexcept;
  AmgPreconditioner& operator=(AmgPreconditioner&&) noexcept;

  /// Builds the hierarchy of A (see above).
  Status compute(const SparseMatrix& A, const AmgOptions& options = {});
  bool ready() const;
  Index size() const;
  const AmgStats& stats() const;
  /// z = one V-cycle applied to each column of r (r: size() rows, any number of columns).
  void apply(const DenseBlock& r, DenseBlock& z) const;
  /// Makes the V-cycle smooth with A (symmetric, stored in full, compressed, size() rows, any
  /// pattern) on the finest level while the coarse levels stay: a preconditioner for a matrix
  /// near the one the hierarchy was built from, at the cost of one estimate of ρ(D⁻¹A) (the
  /// V-cycle stays symmetric, so it is still a valid CG preconditioner). A is not copied: it
  /// must outlive every apply() until the next compute(). Fails on a hierarchy of one level.
  Status retarget_finest(const SparseMatrix& A);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// y = A x for a symmetric A stored in full (column j read as row j), in parallel over rows;
/// x and y have A.rows() rows and the same number of columns.
void symmetric_multiply(const SparseMatrix& A, const DenseBlock& x, DenseBlock& y);

/// y = op(x) for blocks of right-hand sides (rows: unknowns, columns: right-hand sides).
using BlockOperator = std::function<void(const DenseBlock& x, DenseBlock& y)>;

/// Preconditioned conjugate gradient on every column of B at once (each column its own
/// scalars; a column stops when its residual ‖b − A x‖ ≤ tolerance · ‖b‖). A and M must be
/// symmetric positive definite operators. X holds the initial guess on entry (set to zero if
/// its shape is wrong) and the solution on return. `iterations`: the most any column took;
/// `relative_residual`: the largest, recomputed at the end. Fails (with the iterates reached)
/// on non-finite input, pᵀAp ≤ 0 or rᵀMr < 0, or when max_iterations is reached.
PcgResult solve_block_pcg(const BlockOperator& A, const BlockOperator& M, const DenseBlock& B,
                          DenseBlock& X, const PcgOptions& options = {});

/// solve_block_pcg with A the symmetric sparse matrix and M one AMG V-cycle of A.
PcgResult solve_amg_pcg(const SparseMatrix& A, const AmgPreconditioner& amg, const DenseBlock& B,
                        DenseBlock& X, const PcgOptions& options = {});

}  // namespace brenier
