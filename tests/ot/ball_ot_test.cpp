// Tests of 3D power cells clipped to the unit ball and of semi-discrete OT on the ball:
// closed forms (whole ball, plane cuts), line-by-line quadrature, partition of 4π/3, the
// Hessian against finite differences, symmetry, convergence, refused input.
// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <vector>

#include "brenier/ot/ball_ot.h"

namespace brenier {
namespace {

constexpr double kBall = 4 * M_PI / 3;

Points3 random_in_ball(int n, double radius, std::mt19937& rng) {
  std::uniform_real_distribution<double> U(-1, 1);
  Points3 P(n, 3);
  for (int i = 0; i < n;) {
    const Vector3d v(U(rng), U(rng), U(rng));
    if (v.squaredNorm() >= 1) continue;
    P.row(i++) = radius * v.transpose();
  }
  return P;
}

/// Non-uniform masses (1 + 3|y|²)·U(0.5, 1.5) for the targets y.
VectorXd radial_masses(const Points3& y, std::mt19937& rng) {
  std::uniform_real_distribution<double> U(0.5, 1.5);
  VectorXd nu(y.rows());
  for (Index i = 0; i < y.rows(); ++i) nu[i] = (1 + 3 * y.row(i).squaredNorm()) * U(rng);
  return nu;
}

/// ∫_{P∩B} |x|² dV recovered from the reported cost ∫|x − y|² = ∫|x|² − 2y·∫x + |y|²·vol.
double second_moment(const BallPowerCells& C, const Points3& y, Index i) {
  const Vector3d yi = y.row(i).transpose(), c = C.centroid.row(i).transpose();
  return C.cost[i] + 2 * C.mass[i] * yi.dot(c) - yi.squaredNorm() * C.mass[i];
}

TEST(BallCells, SingleSiteIsTheWholeBall) {
  for (const Vector3d& p : {Vector3d(0, 0, 0), Vector3d(0.3, -0.2, 0.1), Vector3d(2, 1, -3)}) {
    Points3 y(1, 3);
    y.row(0) = p.transpose();
    const auto C = compute_ball_power_cells(y, VectorXd::Constant(1, 0.7));
    EXPECT_EQ(C.empty_cells, 0);
    EXPECT_NEAR(C.mass[0], kBall, 1e-13);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(C.centroid(0, k), 0, 1e-14);
    // ∫_B |x − y|² = 4π/5 + |y|²·4π/3 (the cross term vanishes).
    EXPECT_NEAR(C.cost[0], 4 * M_PI / 5 + p.squaredNorm() * kBall, 1e-12);
  }
}

TEST(BallCells, TwoSitesCutByAPlane) {
  // Boundary 2x·(y1 − y0) = |y1|² − |y0|² − (w1 − w0): with y = ±0.5 e_z, w = (0.3, 0) it is
  // z = −0.15, so cell 1 is the cap below it (height t = 0.85); the same rotated.
  const double h = 0.15, t = 1 - h;
  const double cap = M_PI * t * t * (3 - t) / 3;
  const double cap_centroid = 3 * (2 - t) * (2 - t) / (4 * (3 - t));
  const double cap_second = M_PI / 2 * ((1 - h) - (1 - std::pow(h, 5)) / 5);
  for (const double tilt : {0.0, 0.7, 2.0}) {
    const Eigen::Matrix3d Rm =
        Eigen::AngleAxisd(tilt, Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    const Vector3d ez = Rm * Vector3d(0, 0, 1);
    Points3 y(2, 3);
    y.row(0) = 0.5 * ez.transpose();
    y.row(1) = -0.5 * ez.transpose();
    VectorXd w(2);
    w << 0.3, 0.0;
    const auto C = compute_ball_power_cells(y, w);
    ASSERT_EQ(C.empty_cells, 0);
    EXPECT_NEAR(C.mass[1], cap, 1e-13);
    EXPECT_NEAR(C.mass[0], kBall - cap, 1e-13);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(C.centroid(1, k), -cap_centroid * ez[k], 1e-13);
      // the two cells' first moments cancel (∫_B x = 0)
      EXPECT_NEAR(C.centroid(0, k) * C.mass[0] + C.centroid(1, k) * C.mass[1], 0, 1e-14);
    }
    EXPECT_NEAR(second_moment(C, y, 1), cap_second, 1e-13);
    EXPECT_NEAR(second_moment(C, y, 0), 4 * M_PI / 5 - cap_second, 1e-13);
    ASSERT_EQ(C.diagram.degree(0), 1);
    EXPECT_NEAR(C.facet[0], M_PI * (1 - h * h), 1e-13);
    EXPECT_NEAR(C.coupling[0], M_PI * (1 - h * h) / 2, 1e-13);
  }
}

TEST(BallCells, PlanesNearTheSphereAndThroughTheCentre) {
  // A cut at distance h from the centre, h → 1 (a tiny cap) and h = 0 (a half ball). The
  // moments are accurate to ~1e-16 absolute (the faces outside the ball subtend O(1) solid
  // angles that cancel), so a cap of volume ~1e-12 has its centroid to ~1e-4 only; one of
  // volume ~3e-18 (h = 1 − 1e-9) is below rounding and may come out empty.
  for (const double h : {0.0, 1e-9, 0.5, 0.99, 0.999999, 1 - 1e-9}) {
    Points3 y(2, 3);
    y << 0, 0, 0, 0, 0, 1;
    // 2z = 1 − w1 ⇒ z = h for w1 = 1 − 2h.
    VectorXd w(2);
    w << 0, 1 - 2 * h;
    const auto C = compute_ball_power_cells(y, w);
    const double t = 1 - h;
    const double cap = M_PI * t * t * (3 - t) / 3;
    EXPECT_NEAR(C.mass[1], cap, 1e-15 + 1e-12 * cap) << "h = " << h;
    EXPECT_NEAR(C.mass[0] + C.mass[1], kBall, 1e-13);
    if (cap > 1e-14) {
      EXPECT_NEAR(C.centroid(1, 2), 3 * (2 - t) * (2 - t) / (4 * (3 - t)), 1e-13 + 1e-15 / cap)
          << "h = " << h;
    }
    EXPECT_NEAR(C.facet[0], M_PI * (1 - h) * (1 + h), 1e-13);
  }
}

/// Cells by quadrature along vertical lines: on each line (x, y) of a g×g midpoint grid the
/// ball and every power cell are intervals in z (the cell's inequalities are linear in z),
/// integrated exactly; only the 2D midpoint rule remains.
struct LineQuadrature {
  VectorXd mass, second;
  Points3 first;
};
LineQuadrature line_quadrature(const Points3& y, const VectorXd& w, int g) {
  const Index n = y.rows();
  LineQuadrature Q{VectorXd::Zero(n), VectorXd::Zero(n), Points3::Zero(n, 3)};
  const double hx = 2.0 / g, dA = hx * hx;
  for (int a = 0; a < g; ++a)
    for (int b = 0; b < g; ++b) {
      const double x = -1 + (a + 0.5) * hx, yy = -1 + (b + 0.5) * hx;
      const double r2 = x * x + yy * yy;
      if (r2 >= 1) continue;
      const double zm = std::sqrt(1 - r2);
      for (Index i = 0; i < n; ++i) {
        double lo = -zm, hi = zm;
        for (Index j = 0; j < n && lo < hi; ++j) {
          if (j == i) continue;
          const Vector3d dy = (y.row(j) - y.row(i)).transpose();
          const double rhs = y.row(j).squaredNorm() - y.row(i).squaredNorm() - (w[j] - w[i]) -
                             2 * (x * dy.x() + yy * dy.y());
          const double alpha = 2 * dy.z();
          if (alpha > 0) hi = std::min(hi, rhs / alpha);
          else if (alpha < 0) lo = std::max(lo, rhs / alpha);
          else if (rhs < 0) hi = lo;
        }
        if (!(hi > lo)) continue;
        const double len = hi - lo;
        Q.mass[i] += dA * len;
        Q.first.row(i) += dA * Eigen::RowVector3d(x * len, yy * len, 0.5 * (hi * hi - lo * lo));
        Q.second[i] += dA * (r2 * len + (hi * hi * hi - lo * lo * lo) / 3);
      }
    }
  return Q;
}

TEST(BallCells, AgainstLineQuadrature) {
  std::mt19937 rng(7);
  const int n = 24;
  Points3 y = random_in_ball(n, 1.15, rng);  // a few sites outside the ball
  std::uniform_real_distribution<double> W(-0.05, 0.05);
  VectorXd w(n);
  for (auto& v : w) v = W(rng);
  const auto C = compute_ball_power_cells(y, w);
  const auto Q = line_quadrature(y, w, 800);
  // The quadrature's own error, measured on the whole ball: ~1e-5 relative (the rim, where
  // the column height has a square-root edge, dominates); the bound below is 10× that.
  EXPECT_LT(std::abs(Q.mass.sum() - kBall) / kBall, 2e-5);
  for (Index i = 0; i < n; ++i) {
    if (C.mass[i] == 0) {
      EXPECT_LT(Q.mass[i], 1e-4);
      continue;
    }
    EXPECT_NEAR(C.mass[i], Q.mass[i], 2e-4 * kBall / n) << "cell " << i;
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(C.centroid(i, k) * C.mass[i], Q.first(i, k), 2e-4 * kBall / n) << "cell " << i;
    EXPECT_NEAR(second_moment(C, y, i), Q.second[i], 2e-4 * kBall / n) << "cell " << i;
  }
}

TEST(BallCells, PartitionOfTheBall) {
  std::mt19937 rng(11);
  for (const int n : {5, 60, 3000}) {
    Points3 y = random_in_ball(n, 1.4, rng);  // about a third of the sites outside the ball
    std::uniform_real_distribution<double> W(-0.1, 0.1);
    VectorXd w(n);
    for (auto& v : w) v = W(rng) * std::pow(double(n), -2.0 / 3);
    const auto C = compute_ball_power_cells(y, w);
    double vol = 0, second = 0;
    Vector3d first = Vector3d::Zero();
    for (Index i = 0; i < n; ++i) {
      if (C.mass[i] == 0) continue;
      vol += C.mass[i];
      first += C.mass[i] * C.centroid.row(i).transpose();
      second += second_moment(C, y, i);
    }
    EXPECT_LT(std::abs(vol - kBall) / kBall, 1e-12) << "n = " << n;
    EXPECT_LT(first.norm(), 1e-12) << "n = " << n;
    EXPECT_LT(std::abs(second - 4 * M_PI / 5), 1e-11) << "n = " << n;
    // facets are symmetric per pair
    const auto& D = C.diagram;
    for (Index i = 0; i < n; ++i)
      for (Index k = D.offsets[i]; k < D.offsets[i + 1]; ++k) {
        const Index j = D.neighbors[k];
        const auto b = D.neighbors.begin() + D.offsets[j];
        const auto it = std::lower_bound(b, D.neighbors.begin() + D.offsets[j + 1], i);
        ASSERT_EQ(*it, i);
        ASSERT_EQ(C.facet[k], C.facet[it - D.neighbors.begin()]);
      }
  }
}

TEST(BallCells, HiddenAndCoincidentSites) {
  // Collinear sites (a one-dimensional triangulation): 1 duplicates 0 with a smaller
  // weight, 3 lies between 0 and 2 with a weight that hides it; then the same in 3D with
  // the hidden site inside a tetrahedron of the others.
  Points3 y(4, 3);
  y << 0.1, 0, 0, 0.1, 0, 0, -0.5, 0, 0, -0.2, 0, 0;
  VectorXd w(4);
  w << 0, -0.01, 0, -5;
  const auto C = compute_ball_power_cells(y, w);
  EXPECT_EQ(C.diagram.hidden[0], 0);
  EXPECT_EQ(C.diagram.hidden[1], 1);
  EXPECT_EQ(C.diagram.hidden[3], 1);
  EXPECT_EQ(C.empty_cells, 2);
  EXPECT_NEAR(C.mass.sum(), kBall, 1e-13);
  // the plane between 0 and 2 is x = −0.2: cell 2 is the cap of height 0.8
  EXPECT_NEAR(C.mass[2], M_PI * 0.64 * (3 - 0.8) / 3, 1e-13);
  Points3 y3(5, 3);
  y3 << 0.5, 0.5, 0.5, 0.5, -0.5, -0.5, -0.5, 0.5, -0.5, -0.5, -0.5, 0.5, 0.05, 0, 0;
  VectorXd w3 = VectorXd::Zero(5);
  w3[4] = -1.0;  // hides site 4: its four inequalities summed give x₁ ≥ 2.5, two forbid it
  const auto C3 = compute_ball_power_cells(y3, w3);
  EXPECT_EQ(C3.diagram.hidden[4], 1);
  EXPECT_EQ(C3.diagram.degree(4), 0);
  EXPECT_EQ(C3.empty_cells, 1);
  // the four tetrahedral cells are congruent
  for (Index i = 0; i < 4; ++i) EXPECT_NEAR(C3.mass[i], kBall / 4, 1e-13);
}

TEST(BallCells, HessianAgainstFiniteDifferences) {
  std::mt19937 rng(5);
  const int n = 40;
  const Points3 y = random_in_ball(n, 1.1, rng);
  std::uniform_real_distribution<double> W(-0.02, 0.02);
  VectorXd w(n);
  for (auto& v : w) v = W(rng);
  const auto C = compute_ball_power_cells(y, w);
  ASSERT_EQ(C.diagram.num_hidden(), 0);
  const auto& D = C.diagram;
  const double eps = 1e-6;
  double worst = 0, scale = 0;
  for (Index j = 0; j < n; j += 3) {
    VectorXd wp = w, wm = w;
    wp[j] += eps;
    wm[j] -= eps;
    const VectorXd dmu =
        (compute_ball_power_cells(y, wp).mass - compute_ball_power_cells(y, wm).mass) / (2 * eps);
    // Predicted: ∂μᵢ/∂wⱼ = −coupling(i, j), ∂μⱼ/∂wⱼ = Σ_k coupling(j, k).
    VectorXd pred = VectorXd::Zero(n);
    for (Index k = D.offsets[j]; k < D.offsets[j + 1]; ++k) {
      pred[D.neighbors[k]] -= C.coupling[k];
      pred[j] += C.coupling[k];
    }
    worst = std::max(worst, (dmu - pred).cwiseAbs().maxCoeff());
    scale = std::max(scale, pred.cwiseAbs().maxCoeff());
  }
  EXPECT_GT(scale, 0.1);
  EXPECT_LT(worst, 1e-7 * scale);
}

TEST(BallOt, SymmetricLatticesGiveEqualWeights) {
  // The octahedron ±0.5 e_k with the centre, and the cubic lattice 0.4·{−1, 0, 1}³: under the
  // octahedral group the weights of sites in one orbit must agree.
  for (const int which : {0, 1}) {
    std::vector<Vector3d> pts;
    if (which == 0) {
      pts.emplace_back(0, 0, 0);
      for (int k = 0; k < 3; ++k)
        for (const double s : {-0.5, 0.5}) {
          Vector3d v = Vector3d::Zero();
          v[k] = s;
          pts.push_back(v);
        }
    } else {
      for (int a = -1; a <= 1; ++a)
        for (int b = -1; b <= 1; ++b)
          for (int c = -1; c <= 1; ++c) pts.emplace_back(0.4 * a, 0.4 * b, 0.4 * c);
    }
    const Index n = static_cast<Index>(pts.size());
    Points3 y(n, 3);
    for (Index i = 0; i < n; ++i) y.row(i) = pts[i].transpose();
    SemiDiscreteOtOptions o;
    o.tolerance = 1e-12;
    const auto R = solve_ball_ot(y, VectorXd::Ones(n), o);
    ASSERT_TRUE(R.status.ok) << R.status.message;
    EXPECT_LE(R.max_relative_error, 1e-12);
    std::map<int, std::vector<double>> orbit;  // by the number of non-zero coordinates
    for (Index i = 0; i < n; ++i) {
      int nz = 0;
      for (int k = 0; k < 3; ++k) nz += pts[i][k] != 0;
      orbit[nz].push_back(R.weights[i]);
    }
    for (const auto& [nz, ws] : orbit) {
      const auto [lo, hi] = std::minmax_element(ws.begin(), ws.end());
      EXPECT_LT(*hi - *lo, 1e-11) << "lattice " << which << ", orbit " << nz;
    }
    // ... and so must the centroids: on the sites' rays, by the same symmetry.
    for (Index i = 0; i < n; ++i) {
      const Vector3d c = R.centroid.row(i).transpose();
      EXPECT_LT(c.cross(pts[i]).norm(), 1e-12);
    }
  }
}

TEST(BallOt, ConvergesOnRandomTargetsWithNonUniformMasses) {
  std::mt19937 rng(2024);
  const int n = 2000;
  const Points3 y = random_in_ball(n, 1.0, rng);
  const VectorXd nu = radial_masses(y, rng);
  SemiDiscreteOtOptions o;
  o.tolerance = 1e-9;
  const auto R = solve_ball_ot(y, nu, o);
  ASSERT_TRUE(R.status.ok) << R.status.message;
  EXPECT_EQ(R.start, "voronoi");
  EXPECT_LE(R.max_relative_error, 1e-9);
  EXPECT_NEAR(R.mass_scale * nu.sum(), kBall, 1e-12);
  // Recompute the cells at the returned weights.
  const auto C = compute_ball_power_cells(y, R.weights);
  const VectorXd target = nu * R.mass_scale;
  EXPECT_LE(((C.mass - target).cwiseQuotient(target)).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT(std::abs(C.mass.sum() - kBall) / kBall, 1e-12);
  for (Index i = 0; i < n; ++i) ASSERT_LT(R.centroid.row(i).norm(), 1.0);
  EXPECT_NEAR(R.cost, C.cost.sum(), 1e-12);
  for (std::size_t k = 1; k < R.history.size(); ++k)
    EXPECT_LT(R.history[k].l2_error, R.history[k - 1].l2_error);
}

TEST(BallOt, MultigridAndCholeskyReachTheSameWeights) {
  // The Newton systems by AMG-preconditioned CG (no factorization of the fine matrix) or by
  // CHOLMOD: the same fixed point, each checked by recomputing the cells at its weights.
  std::mt19937 rng(2025);
  const int n = 3000;
  const Points3 y = random_in_ball(n, 1.0, rng);
  const VectorXd nu = radial_masses(y, rng);
  SemiDiscreteOtOptions o;
  o.tolerance = 1e-10;
  o.linear_solver = OtLinearSolver::Multigrid;
  const auto M = solve_ball_ot(y, nu, o);
  o.linear_solver = OtLinearSolver::Cholesky;
  const auto C = solve_ball_ot(y, nu, o);
  ASSERT_TRUE(M.status.ok) << M.status.message;
  ASSERT_TRUE(C.status.ok) << C.status.message;
  EXPECT_GE(M.multigrid_setups, 1);
  EXPECT_EQ(M.factorizations, 0);
  EXPECT_GT(M.cg_iterations, 0);
  EXPECT_EQ(C.multigrid_setups, 0);
  EXPECT_GE(C.factorizations, 1);
  EXPECT_LE(M.iterations, C.iterations + 2);
  const VectorXd target = nu * M.mass_scale;
  for (const auto* R : {&M, &C}) {
    const auto cells = compute_ball_power_cells(y, R->weights);
    EXPECT_LE(((cells.mass - target).cwiseQuotient(target)).cwiseAbs().maxCoeff(), 1e-10);
  }
  // Weights are defined up to a constant: compare after removing the means.
  const VectorXd dm = M.weights.array() - M.weights.mean();
  const VectorXd dc = C.weights.array() - C.weights.mean();
  EXPECT_LT((dm - dc).cwiseAbs().maxCoeff(), 1e-9 * dc.cwiseAbs().maxCoeff());
}

TEST(BallOt, TargetsOnTheSphereAndOutside) {
  std::mt19937 rng(3);
  const int n_in = 300, n_on = 60, n_out = 60;
  Points3 y(n_in + n_on + n_out, 3);
  y.topRows(n_in) = random_in_ball(n_in, 1.0, rng);
  std::normal_distribution<double> N(0, 1);
  std::uniform_real_distribution<double> Rr(1.05, 3.0);
  for (int i = 0; i < n_on + n_out; ++i) {
    const Vector3d v = Vector3d(N(rng), N(rng), N(rng)).normalized();
    y.row(n_in + i) = (i < n_on ? 1.0 : Rr(rng)) * v.transpose();
  }
  const Index n = y.rows();
  std::uniform_real_distribution<double> U(0.5, 1.5);
  VectorXd nu(n);
  for (auto& v : nu) v = U(rng);
  SemiDiscreteOtOptions o;
  o.tolerance = 1e-9;
  const auto R = solve_ball_ot(y, nu, o);
  ASSERT_TRUE(R.status.ok) << R.status.message;
  EXPECT_NE(R.start, "given");
  EXPECT_LE(R.max_relative_error, 1e-9);
  const auto C = compute_ball_power_cells(y, R.weights);
  EXPECT_EQ(C.empty_cells, 0);
  EXPECT_LT(std::abs(C.mass.sum() - kBall) / kBall, 1e-12);
}

TEST(BallOt, CrowdedClusterByMassContinuation) {
  // A cluster of 300 targets in a ball of radius 1e-3 that must take 60 % of the ball, beside
  // 700 targets spread through it: the start cells of the cluster are ~1e-7 of what they must
  // become, so the direct Newton stalls and the mass continuation takes over.
  std::mt19937 rng(77);
  const int n_cluster = 300, n_spread = 700, n = n_cluster + n_spread;
  Points3 y(n, 3);
  y.topRows(n_cluster) = random_in_ball(n_cluster, 1e-3, rng);
  y.topRows(n_cluster).rowwise() += Eigen::RowVector3d(0.3, -0.2, 0.1);
  y.bottomRows(n_spread) = random_in_ball(n_spread, 0.95, rng);
  std::uniform_real_distribution<double> U(0.5, 1.5);
  VectorXd nu(n);
  for (Index i = 0; i < n; ++i) nu[i] = U(rng);
  nu.head(n_cluster) *= 0.6 / nu.head(n_cluster).sum();
  nu.tail(n_spread) *= 0.4 / nu.tail(n_spread).sum();
  SemiDiscreteOtOptions o;
  o.tolerance = 1e-9;
  // Both linear solvers (the preconditioner carried across the stages).
  for (const auto linear : {OtLinearSolver::Cholesky, OtLinearSolver::Multigrid}) {
    o.linear_solver = linear;
    const auto R = solve_ball_ot(y, nu, o);
    ASSERT_TRUE(R.status.ok) << R.status.message;
    EXPECT_GT(R.continuation_stages, 0);
    EXPECT_NE(R.start.find("mass continuation"), std::string::npos) << R.start;
    // Recomputed at the returned weights.
    const auto C = compute_ball_power_cells(y, R.weights);
    EXPECT_EQ(C.empty_cells, 0);
    const VectorXd target = nu * R.mass_scale;
    EXPECT_LE(((C.mass - target).cwiseQuotient(target)).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_NEAR(C.mass.head(n_cluster).sum(), 0.6 * kBall, 1e-9 * kBall);
    EXPECT_LT(std::abs(C.mass.sum() - kBall) / kBall, 1e-12);
    std::printf("  crowded cluster, %s: %d stages, %d iterations, %d diagrams, %d "
                "factorizations, %d AMG setups, %d CG iterations\n",
                linear == OtLinearSolver::Cholesky ? "cholesky" : "multigrid",
                R.continuation_stages, R.iterations, R.diagrams, R.factorizations,
                R.multigrid_setups, R.cg_iterations);
  }
  o.linear_solver = OtLinearSolver::Automatic;
  // Without the continuation (at most 12 halvings) the same problem is not solved.
  o.max_step_halvings = 12;
  const auto D = solve_ball_ot(y, nu, o);
  EXPECT_FALSE(D.status.ok);
  EXPECT_EQ(D.continuation_stages, 0);
}

TEST(BallOt, TargetsTenBillionthApartReachTheTolerance) {
  // Two targets 1e-10 apart among 300: the bisector between them moves by Δw / (2·1e-10), so
  // plane offsets taken as differences of squared norms (absolute error ~1e-16) or weights
  // rounded to plain doubles shift it by ~1e-6 (without both, this solve stalls).
  std::mt19937 rng(5);
  const int n = 300;
  Points3 y = random_in_ball(n, 0.9, rng);
  y.row(1) = y.row(0) + Eigen::RowVector3d(1e-10, 0, 0);
  std::uniform_real_distribution<double> U(0.5, 1.5);
  VectorXd nu(n);
  for (Index i = 0; i < n; ++i) nu[i] = U(rng);
  nu[1] = 0.5 * nu[0];  // unequal: the bisector must sit off the pair's midpoint
  SemiDiscreteOtOptions o;
  o.tolerance = 1e-9;
  const auto R = solve_ball_ot(y, nu, o);
  ASSERT_TRUE(R.status.ok) << R.status.message;
  EXPECT_LE(R.max_relative_error, 1e-9);
  ASSERT_EQ(R.weights_low.size(), n);
  const VectorXd target = nu * R.mass_scale;
  EXPECT_LE(std::abs(R.cell_mass[1] - target[1]) / target[1], 1e-9);
  EXPECT_LT(std::abs(R.cell_mass.sum() - kBall) / kBall, 1e-12);
  // Recomputed at the plain weights: every cell but the pair's to 1e-9; the pair's sum too
  // (it does not depend on the bisector between them).
  const auto C = compute_ball_power_cells(y, R.weights);
  for (Index i = 2; i < n; ++i) EXPECT_LE(std::abs(C.mass[i] - target[i]) / target[i], 1e-9) << i;
  EXPECT_LE(std::abs(C.mass[0] + C.mass[1] - target[0] - target[1]) / (target[0] + target[1]), 1e-9);
}

TEST(BallOt, RefusesBadInput) {
  Points3 y(3, 3);
  y << 0.1, 0.2, 0.3, -0.2, 0, 0.1, 0.1, 0.2, 0.3;
  auto R = solve_ball_ot(y, VectorXd::Ones(3));
  EXPECT_FALSE(R.status.ok);
  EXPECT_TRUE(R.invalid_input);
  EXPECT_NE(R.status.message.find("targets 0 and 2 coincide"), std::string::npos)
      << R.status.message;
  y(2, 0) = std::nan("");
  R = solve_ball_ot(y, VectorXd::Ones(3));
  EXPECT_TRUE(R.invalid_input);
  EXPECT_NE(R.status.message.find("target 2 has a non-finite coordinate"), std::string::npos)
      << R.status.message;
  y(2, 0) = 0.5;
  VectorXd m = VectorXd::Ones(3);
  m[1] = 0;
  R = solve_ball_ot(y, m);
  EXPECT_TRUE(R.invalid_input);
  EXPECT_NE(R.status.message.find("target 1 has mass 0"), std::string::npos) << R.status.message;
  R = solve_ball_ot(y, VectorXd::Ones(2));
  EXPECT_TRUE(R.invalid_input);
  VectorXd w = VectorXd::Zero(3);
  w[0] = std::nan("");
  EXPECT_THROW(compute_ball_power_cells(y, w), InputError);
}

}  // namespace
}  // namespace brenier
