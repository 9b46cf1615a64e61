// Sparse LDLᵀ for the conformal maps' Newton and harmonic systems (private to
// brenier_conformal): Eigen's simplicial LDLᵀ (AMD ordering) whose multi-column solves run the
// columns in parallel (TBB), and which skips SpdSolver's input checks (the matrices are built
// symmetric here). SpdSolver serializes its solves; the harmonic refinement's Schur complement
// needs one solve per boundary vertex. Accepted only when every pivot of D is positive.
// (Keeping the AMD ordering of an earlier Newton Hessian across intrinsic flips was measured
// worse: flipped edges cross the separators the ordering relied on and the fill grows.)
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <memory>

#include "brenier/core/error.h"
#include "brenier/core/types.h"

namespace brenier::conformal_detail {

/// Fill-reducing (approximate minimum degree) ordering of a matrix stored symmetric in full,
/// as Eigen's AMDOrdering returns it (the inverse permutation).
void symmetric_amd(const SparseMatrix& A,
                   Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int>& pinv);

class ParallelLdlt {
 public:
  ParallelLdlt();
  ~ParallelLdlt();
  ParallelLdlt(ParallelLdlt&&) noexcept;
  ParallelLdlt& operator=(ParallelLdlt&&) noexcept;

  /// Factorizes A (symmetric, stored in full, finite). Fails when a pivot is not positive.
  /// The ordering of the last analysis is kept while A's (compressed) pattern is unchanged.
  Status factorize(const SparseMatrix& A);
  /// Solves A x = b (b may have several columns) with the last factorization.
  Status solve(const Eigen::Ref<const Eigen::MatrixXd>& b, Eigen::MatrixXd& x) const;
  Status solve(const Eigen::Ref<const VectorXd>& b, VectorXd& x) const;
  bool factorized() const { return factorized_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  bool factorized_ = false;
};

}  // namespace brenier::conformal_detail
