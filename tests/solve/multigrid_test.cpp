// Tests of the smoothed-aggregation AMG preconditioner and the block PCG.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "brenier/solve/multigrid.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "brenier/geometry/laplacian.h"
#include "brenier/mesh/generators.h"
#include "brenier/solve/spd_solver.h"

namespace brenier {
namespace {

/// The cotan Laplacian of the generated ball (2m cells per axis) with its boundary
/// vertices (those on the unit sphere) removed: the matrix of the harmonic volume map.
SparseMatrix dirichlet_ball_laplacian(Index m) {
  const TetMesh ball = make_tet_ball({m, 1.0});
  const SparseMatrix L = tet_cotan_laplacian(ball.V, ball.T);
  const Index n = static_cast<Index>(ball.V.rows());
  std::vector<Index> slot(n, -1);
  Index ni = 0;
  for (Index v = 0; v < n; ++v)
    if (ball.V.row(v).norm() < 1 - 1e-9) slot[v] = ni++;
  std::vector<Triplet> t;
  for (int c = 0; c < L.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(L, c); it; ++it)
      if (slot[it.row()] >= 0 && slot[c] >= 0) t.emplace_back(slot[it.row()], slot[c], it.value());
  SparseMatrix A(ni, ni);
  A.setFromTriplets(t.begin(), t.end());
  A.makeCompressed();
  return A;
}

DenseBlock random_block(Index rows, Index cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  DenseBlock B(rows, cols);
  for (Index i = 0; i < rows; ++i)
    for (Index j = 0; j < cols; ++j) B(i, j) = u(rng);
  return B;
}

TEST(Multigrid, AmgPcgMatchesCholeskyOnDirichletTetLaplacian) {
  const SparseMatrix A = dirichlet_ball_laplacian(8);
  AmgOptions ao;
  ao.coarse_size = 100;  // force several levels on this small matrix
  AmgPreconditioner amg;
  ASSERT_TRUE(amg.compute(A, ao).ok);
  const AmgStats& st = amg.stats();
  ASSERT_GE(st.level_sizes.size(), 3u);
  EXPECT_EQ(st.level_sizes[0], A.rows());
  for (std::size_t l = 1; l < st.level_sizes.size(); ++l)
    EXPECT_LT(st.level_sizes[l], st.level_sizes[l - 1] / 4) << "level " << l;
  EXPECT_GT(st.operator_complexity, 1.0);
  EXPECT_LT(st.operator_complexity, 2.5);

  const DenseBlock B = random_block(A.rows(), 3, 5);
  DenseBlock X;
  PcgOptions po{1e-11, 200};
  const PcgResult r = solve_amg_pcg(A, amg, B, X, po);
  ASSERT_TRUE(r.status.ok) << r.status.message;
  EXPECT_LE(r.relative_residual, 1e-11);
  EXPECT_LE(r.iterations, 30);
  SpdSolver chol;
  ASSERT_TRUE(chol.compute(A).ok);
  Eigen::MatrixXd Xd;
  ASSERT_TRUE(chol.solve(Eigen::MatrixXd(B), Xd).ok);
  for (int c = 0; c < 3; ++c) {
    // Residuals recomputed here with Eigen's own product.
    EXPECT_LE((A * VectorXd(X.col(c)) - VectorXd(B.col(c))).norm() / B.col(c).norm(), 1e-11);
    EXPECT_LE((VectorXd(X.col(c)) - Xd.col(c)).norm(), 1e-8 * Xd.col(c).norm());
  }
}

TEST(Multigrid, IterationsStayNearlyConstantUnderRefinement) {
  PcgOptions po{1e-10, 300};
  std::vector<int> its;
  for (Index m : {4, 8, 14}) {
    const SparseMatrix A = dirichlet_ball_laplacian(m);
    AmgOptions ao;
    ao.coarse_size = 50;
    AmgPreconditioner amg;
    ASSERT_TRUE(amg.compute(A, ao).ok);
    const DenseBlock B = random_block(A.rows(), 1, 11);
    DenseBlock X;
    const PcgResult r = solve_amg_pcg(A, amg, B, X, po);
    ASSERT_TRUE(r.status.ok) << r.status.message;
    its.push_back(r.iterations);
    // Jacobi-CG on the same system, for contrast: its count grows like 1/h.
    if (m == 14) {
      VectorXd x;
      const PcgResult rj = solve_jacobi_pcg(A, VectorXd(B.col(0)), x, po);
      EXPECT_GT(rj.iterations, 2 * r.iterations);
    }
  }
  // 27× the unknowns from m = 4 to m = 14: the AMG count grows by a few iterations at most.
  EXPECT_LE(its[2], its[0] + 8) << its[0] << " " << its[1] << " " << its[2];
}

TEST(Multigrid, VcycleIsSymmetricPositiveDefinite) {
  const SparseMatrix A = dirichlet_ball_laplacian(6);
  AmgOptions ao;
  ao.coarse_size = 40;
  AmgPreconditioner amg;
  ASSERT_TRUE(amg.compute(A, ao).ok);
  const DenseBlock U = random_block(A.rows(), 4, 1);
  DenseBlock MU;
  amg.apply(U, MU);
  for (int i = 0; i < 4; ++i) {
    EXPECT_GT(U.col(i).dot(MU.col(i)), 0);
    for (int j = 0; j < 4; ++j) {
      const double a = U.col(i).dot(MU.col(j)), b = U.col(j).dot(MU.col(i));
      EXPECT_NEAR(a, b, 1e-12 * (std::abs(a) + std::abs(b)) + 1e-300) << i << " " << j;
    }
  }
  // Columns are independent: one column alone gives the same result.
  DenseBlock u0 = U.col(2), mu0;
  amg.apply(u0, mu0);
  EXPECT_LE((mu0.col(0) - MU.col(2)).norm(), 1e-14 * MU.col(2).norm());
}

/// A diagonally dominant matrix on the pattern of A: off-diagonal entries −|a_ij|·f_ij with
/// f_ij = f_ji drawn from [1/spread, spread] (spread 1: f = 1), the diagonal their row sum
/// plus A's own excess over its off-diagonal row sum (the Dirichlet part). SPD.
SparseMatrix reweighted(const SparseMatrix& A, double spread, unsigned seed) {
  std::vector<Triplet> t;
  VectorXd diag = VectorXd::Zero(A.rows()), excess = A.diagonal();
  for (int c = 0; c < A.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(A, c); it; ++it) {
      const Index i = it.row(), j = c;
      if (i == j) continue;
      excess[i] -= std::abs(it.value());
      // f from a hash of the unordered pair: symmetric by construction.
      const std::uint64_t key = (static_cast<std::uint64_t>(std::min(i, j)) << 32) ^
                                static_cast<std::uint64_t>(std::max(i, j)) ^ seed;
      std::mt19937_64 rng(key);
      const double u = std::uniform_real_distribution<double>(-1, 1)(rng);
      const double v = std::abs(it.value()) * std::pow(spread, u);
      t.emplace_back(i, j, -v);
      diag[i] += v;
    }
  for (Index i = 0; i < A.rows(); ++i) t.emplace_back(i, i, diag[i] + std::max(0.0, excess[i]) + 1e-3 * diag[i]);
  SparseMatrix B(A.rows(), A.cols());
  B.setFromTriplets(t.begin(), t.end());
  B.makeCompressed();
  return B;
}

TEST(Multigrid, RetargetedFinestLevelPreconditionsANearbyMatrix) {
  // The hierarchy of one matrix, then CG on another with the same unknowns (coefficients
  // moved by up to 3× either way): smoothing with the new matrix on the finest level keeps
  // the V-cycle a symmetric positive definite operator and beats the stale hierarchy.
  const SparseMatrix L = dirichlet_ball_laplacian(10);
  const SparseMatrix A1 = reweighted(L, 1, 0), A2 = reweighted(L, 3, 7);
  AmgOptions ao;
  ao.coarse_size = 60;
  AmgPreconditioner amg;
  ASSERT_TRUE(amg.compute(A1, ao).ok);
  ASSERT_GE(amg.stats().level_sizes.size(), 3u);
  const DenseBlock B = random_block(A2.rows(), 1, 4);
  PcgOptions po{1e-10, 400};
  DenseBlock Xs;
  const PcgResult stale = solve_amg_pcg(A2, amg, B, Xs, po);
  ASSERT_TRUE(stale.status.ok) << stale.status.message;

  ASSERT_TRUE(amg.retarget_finest(A2).ok);
  const DenseBlock U = random_block(A2.rows(), 3, 9);
  DenseBlock MU;
  amg.apply(U, MU);
  for (int i = 0; i < 3; ++i) {
    EXPECT_GT(U.col(i).dot(MU.col(i)), 0);
    for (int j = 0; j < i; ++j) {
      const double a = U.col(i).dot(MU.col(j)), b = U.col(j).dot(MU.col(i));
      EXPECT_NEAR(a, b, 1e-12 * (std::abs(a) + std::abs(b))) << i << " " << j;
    }
  }
  DenseBlock X;
  const PcgResult r = solve_amg_pcg(A2, amg, B, X, po);
  ASSERT_TRUE(r.status.ok) << r.status.message;
  EXPECT_LE((A2 * VectorXd(X.col(0)) - VectorXd(B.col(0))).norm(), 1e-10 * B.col(0).norm());
  EXPECT_LT(4 * r.iterations, 3 * stale.iterations) << "retargeted " << r.iterations << ", stale "
                                            << stale.iterations;

  // A matrix of another size is refused and the hierarchy's own finest matrix is back.
  const SparseMatrix small = dirichlet_ball_laplacian(6);
  const Status bad = amg.retarget_finest(small);
  EXPECT_FALSE(bad.ok);
  EXPECT_NE(bad.message.find("retarget_finest"), std::string::npos);
  DenseBlock X1;
  const PcgResult back = solve_amg_pcg(A2, amg, B, X1, po);
  ASSERT_TRUE(back.status.ok);
  EXPECT_EQ(back.iterations, stale.iterations);
}

TEST(Multigrid, BlockPcgMatchesColumnByColumnAndReportsFailures) {
  const SparseMatrix A = dirichlet_ball_laplacian(4);
  AmgPreconditioner amg;
  ASSERT_TRUE(amg.compute(A).ok);  // small: one level, factored
  EXPECT_EQ(amg.stats().level_sizes.size(), 1u);
  DenseBlock B = random_block(A.rows(), 5, 3);
  B.col(1).setZero();  // a zero right-hand side gives a zero column
  DenseBlock X;
  PcgOptions po{1e-12, 100};
  const PcgResult r = solve_amg_pcg(A, amg, B, X, po);
  ASSERT_TRUE(r.status.ok) << r.status.message;
  EXPECT_EQ(X.col(1).norm(), 0);
  EXPECT_LE(r.iterations, 2);  // the exact inverse as preconditioner
  for (int c = 0; c < 5; ++c) {
    if (c == 1) continue;
    EXPECT_LE((A * VectorXd(X.col(c)) - VectorXd(B.col(c))).norm(), 1e-12 * B.col(c).norm());
  }
  // Failures: no iterations allowed; an indefinite operator; mismatched sizes; bad matrices.
  DenseBlock X2;
  const BlockOperator identity = [](const DenseBlock& x, DenseBlock& y) { y = x; };
  const BlockOperator negated = [](const DenseBlock& x, DenseBlock& y) { y = -x; };
  EXPECT_FALSE(solve_block_pcg(identity, identity, B, X2, {1e-10, 0}).status.ok);
  X2.resize(0, 0);
  const PcgResult neg = solve_block_pcg(negated, identity, B, X2);
  EXPECT_FALSE(neg.status.ok);
  EXPECT_NE(neg.status.message.find("not positive definite"), std::string::npos);
  X2.resize(0, 0);
  EXPECT_FALSE(solve_amg_pcg(A, amg, random_block(A.rows() + 1, 1, 2), X2).status.ok);
  SparseMatrix Z = A;
  Z.coeffRef(3, 3) = 0;
  AmgPreconditioner bad;
  const Status s = bad.compute(Z);
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.message.find("diagonal entry 3"), std::string::npos) << s.message;
  EXPECT_FALSE(bad.compute(SparseMatrix(3, 4)).ok);
}

}  // namespace
}  // namespace brenier
