// Simplicial LDLᵀ with column-parallel solves.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "parallel_ldlt.h"

#include <Eigen/OrderingMethods>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace brenier::conformal_detail {

void symmetric_amd(const SparseMatrix& A,
                   Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int>& pinv) {
  SparseMatrix C = A;  // minimum_degree_ordering works in place
  Eigen::internal::minimum_degree_ordering(C, pinv);
}

namespace {
/// Eigen's AMDOrdering for a matrix the factorization has already made symmetric (full
/// storage; SimplicialLDLT passes its own temporary copy, which the ordering may overwrite):
/// the same minimum degree ordering without first forming the pattern of A + Aᵀ (measured:
/// 74M → 50M instructions for the three orderings of a lion-head disk map).
struct SymmetricAmdOrdering {
  using PermutationType = Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int>;
  void operator()(SparseMatrix& C, PermutationType& pinv) const {
    Eigen::internal::minimum_degree_ordering(C, pinv);
  }
};
}  // namespace

struct ParallelLdlt::Impl {
  Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower, SymmetricAmdOrdering> ldlt;
  // pattern of the last analysis (compressed A only): the same pattern skips the ordering
  std::vector<SparseMatrix::StorageIndex> outer, inner;
  bool same_pattern(const SparseMatrix& A) const {
    return A.isCompressed() && outer.size() == static_cast<size_t>(A.outerSize() + 1) &&
           inner.size() == static_cast<size_t>(A.nonZeros()) &&
           std::equal(outer.begin(), outer.end(), A.outerIndexPtr()) &&
           std::equal(inner.begin(), inner.end(), A.innerIndexPtr());
  }
};

ParallelLdlt::ParallelLdlt() : impl_(std::make_unique<Impl>()) {}
ParallelLdlt::~ParallelLdlt() = default;
ParallelLdlt::ParallelLdlt(ParallelLdlt&&) noexcept = default;
ParallelLdlt& ParallelLdlt::operator=(ParallelLdlt&&) noexcept = default;

Status ParallelLdlt::factorize(const SparseMatrix& A) {
  factorized_ = false;
  if (A.rows() != A.cols() || A.rows() == 0)
    return Status::failure("LDLT: matrix is empty or not square");
  auto& ldlt = impl_->ldlt;
  if (impl_->same_pattern(A)) {
    ldlt.factorize(A);
  } else {
    impl_->outer.clear();
    impl_->inner.clear();
    ldlt.compute(A);
    if (A.isCompressed()) {
      impl_->outer.assign(A.outerIndexPtr(), A.outerIndexPtr() + A.outerSize() + 1);
      impl_->inner.assign(A.innerIndexPtr(), A.innerIndexPtr() + A.nonZeros());
    }
  }
  if (ldlt.info() != Eigen::Success)
    return Status::failure("matrix is not positive definite: LDLT hit a zero pivot");
  const VectorXd& D = ldlt.vectorD();
  for (Index k = 0; k < D.size(); ++k)
    if (!(D(k) > 0))
      return Status::failure("matrix is not positive definite: LDLT pivot " + std::to_string(k) +
                             " (in the fill-reducing order) is " + std::to_string(D(k)));
  factorized_ = true;
  return Status::success();
}

Status ParallelLdlt::solve(const Eigen::Ref<const Eigen::MatrixXd>& b, Eigen::MatrixXd& x) const {
  if (!factorized_) return Status::failure("LDLT solve: no valid factorization");
  const auto& ldlt = impl_->ldlt;
  if (b.rows() != ldlt.rows()) return Status::failure("LDLT solve: size mismatch");
  if (!b.allFinite()) return Status::failure("LDLT solve: right-hand side is not finite");
  x.resize(b.rows(), b.cols());
  if (b.cols() <= 2) {
    x = ldlt.solve(b);
  } else {
    // a few columns per task; each solve only reads the factor
    tbb::parallel_for(tbb::blocked_range<Index>(0, b.cols(), 4), [&](const tbb::blocked_range<Index>& r) {
      const Index c0 = r.begin(), nc = r.end() - r.begin();
      x.middleCols(c0, nc) = ldlt.solve(b.middleCols(c0, nc));
    });
  }
  if (!x.allFinite()) return Status::failure("LDLT solve: solution is not finite");
  return Status::success();
}

Status ParallelLdlt::solve(const Eigen::Ref<const VectorXd>& b, VectorXd& x) const {
  if (!factorized_) return Status::failure("LDLT solve: no valid factorization");
  if (b.rows() != impl_->ldlt.rows()) return Status::failure("LDLT solve: size mismatch");
  if (!b.allFinite()) return Status::failure("LDLT solve: right-hand side is not finite");
  x = impl_->ldlt.solve(b);
  if (!x.allFinite()) return Status::failure("LDLT solve: solution is not finite");
  return Status::success();
}

}  // namespace brenier::conformal_detail
