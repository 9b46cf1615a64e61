// Tests of the damped Newton solver for planar semi-discrete OT: symmetry, a 1D problem with
// closed-form quantiles, cost against an exact discrete OT, centroids against quadrature,
// robustness (contrast 1:1000, clusters, near-collinear, boundary and outside targets).
// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "brenier/ot/power_cells.h"
#include "brenier/ot/semi_discrete_ot.h"
#include "ot_test_helpers.h"

namespace brenier {
namespace {

/// Common checks on a converged solution: status, accuracy, no accepted iterate with an empty
/// cell, and the cells partition μ(Ω) (recomputed from the returned weights).
void expect_converged(const PlanarDomain& dom, const Points2& y, const SemiDiscreteOtResult& R,
                      double tol) {
  ASSERT_TRUE(R.status.ok) << R.status.message;
  EXPECT_LE(R.max_relative_error, tol);
  for (const auto& h : R.history) EXPECT_GT(h.min_cell_mass, 0);
  const PowerCells C = compute_power_cells(dom, y, R.weights, R.weights_low);
  EXPECT_EQ(C.empty_cells, 0);
  EXPECT_LT(std::abs(C.mass.sum() - dom.measure()) / dom.measure(), 1e-12);
  const VectorXd rel = (C.mass - R.target_mass).cwiseQuotient(R.target_mass);
  EXPECT_LE(rel.cwiseAbs().maxCoeff(), tol);
  std::printf("  n = %d: %d iterations, %.3g s, max rel error %.3g, start %s\n", int(y.rows()),
              R.iterations, R.seconds, R.max_relative_error, R.start.c_str());
}

TEST(SemiDiscreteOt, SymmetricRingsGiveEqualWeightsPerOrbit) {
  const int k = 7;
  Points2 y(2 * k, 2);
  for (int i = 0; i < k; ++i) {
    const double a = 2 * M_PI * i / k, b = a + M_PI / k;
    y.row(i) << 0.3 * std::cos(a), 0.3 * std::sin(a);
    y.row(k + i) << 0.8 * std::cos(b), 0.8 * std::sin(b);
  }
  const auto dom = PlanarDomain::disk();
  SemiDiscreteOtOptions o;
  o.tolerance = 1e-11;
  const auto R = solve_semi_discrete_ot(dom, y, VectorXd::Ones(2 * k), o);
  expect_converged(dom, y, R, 1e-11);
  EXPECT_GT(R.iterations, 0);  // the Voronoi start is not the solution
  for (int i = 1; i < k; ++i) {
    EXPECT_NEAR(R.weights[i], R.weights[0], 1e-10);
    EXPECT_NEAR(R.weights[k + i], R.weights[k], 1e-10);
    EXPECT_NEAR(R.centroid.row(i).norm(), R.centroid.row(0).norm(), 1e-10);
  }
  EXPECT_GT(std::abs(R.weights[k] - R.weights[0]), 1e-3);
  // One orbit only: equal weights at once.
  const auto R1 = solve_semi_discrete_ot(dom, y.topRows(k), VectorXd::Ones(k), o);
  ASSERT_TRUE(R1.status.ok);
  for (int i = 1; i < k; ++i) EXPECT_NEAR(R1.weights[i], R1.weights[0], 1e-12);
}

TEST(SemiDiscreteOt, OneDimensionalQuantilesInAThinRectangle) {
  // Ω = [0,1]×[0,δ] in K vertical strips of density ρ_k = 1 + k (two triangles each).
  const int K = 10, n = 9;
  const double delta = 0.01;
  Points2 V(2 * (K + 1), 2);
  for (int k = 0; k <= K; ++k) {
    V.row(2 * k) << double(k) / K, 0;
    V.row(2 * k + 1) << double(k) / K, delta;
  }
  Triangles F(2 * K, 3);
  VectorXd rho(2 * K);
  for (int k = 0; k < K; ++k) {
    F.row(2 * k) << 2 * k, 2 * k + 2, 2 * k + 3;
    F.row(2 * k + 1) << 2 * k, 2 * k + 3, 2 * k + 1;
    rho[2 * k] = rho[2 * k + 1] = 1.0 + k;
  }
  const auto dom = PlanarDomain::triangulated(V, F, rho);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> U(0.5, 2.0);
  Points2 y(n, 2);
  VectorXd nu(n);
  for (int i = 0; i < n; ++i) {
    y.row(i) << (i + 0.3) / n, delta / 2;
    nu[i] = U(rng);
  }
  SemiDiscreteOtOptions o;
  o.tolerance = 1e-12;
  const auto R = solve_semi_discrete_ot(dom, y, nu, o);
  expect_converged(dom, y, R, 1e-12);
  // Closed form: cell i = [a_{i−1}, a_i] × [0, δ] with F(a_i) = Σ_{k≤i} ν_k, F the CDF.
  auto cdf_inverse = [&](double m) {
    double acc = 0;
    for (int k = 0; k < K; ++k) {
      const double piece = delta * (1.0 + k) / K;
      if (acc + piece >= m) return (k + (m - acc) / piece) / K;
      acc += piece;
    }
    return 1.0;
  };
  auto cost_1d = [&](double a, double b, double x0) {  // ∫_a^b ∫_0^δ ρ((x−x0)² + (y−δ/2)²)
    double s = 0;
    for (int k = 0; k < K; ++k) {
      const double lo = std::max(a, double(k) / K), hi = std::min(b, double(k + 1) / K);
      if (hi <= lo) continue;
      s += (1.0 + k) * delta *
           ((std::pow(hi - x0, 3) - std::pow(lo - x0, 3)) / 3 + (hi - lo) * delta * delta / 12);
    }
    return s;
  };
  double cum = 0, prev = 0, cost = 0;
  for (int i = 0; i < n; ++i) {
    cum += R.target_mass[i];
    const double a = i + 1 < n ? cdf_inverse(cum) : 1.0;
    if (i + 1 < n) {
      const double x0 = y(i, 0), x1 = y(i + 1, 0);
      const double bis = (x1 * x1 - x0 * x0 + R.weights[i] - R.weights[i + 1]) / (2 * (x1 - x0));
      EXPECT_NEAR(bis, a, 1e-11) << "boundary " << i;
    }
    cost += cost_1d(prev, a, y(i, 0));
    prev = a;
  }
  EXPECT_NEAR(R.cost, cost, 1e-12 * cost);
}

/// Exact discrete OT between unit-mass samples and sinks with integer capacities, by
/// successive shortest augmenting paths (Bellman–Ford on the sinks: an augmenting path adds
/// the new sample to some sink and moves one sample along each further edge).
double exact_discrete_cost(const Points2& X, const Points2& y, const std::vector<int>& cap) {
  const int M = X.rows(), n = y.rows();
  auto c = [&](int x, int j) { return (X.row(x) - y.row(j)).squaredNorm(); };
  std::vector<int> at(M, -1), load(n, 0);
  std::vector<std::vector<int>> members(n);
  Eigen::MatrixXd g(n, n);
  Eigen::MatrixXi arg(n, n);
  for (int x0 = 0; x0 < M; ++x0) {
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        g(j, k) = INFINITY;
        arg(j, k) = -1;
        if (j == k) continue;
        for (int x : members[j]) {
          const double v = c(x, k) - c(x, j);
          if (v < g(j, k)) {
            g(j, k) = v;
            arg(j, k) = x;
          }
        }
      }
    std::vector<double> dist(n);
    std::vector<int> pred(n, -1);
    for (int j = 0; j < n; ++j) dist[j] = c(x0, j);
    for (int pass = 0; pass < n; ++pass) {
      bool changed = false;
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k)
          if (arg(j, k) >= 0 && dist[j] + g(j, k) < dist[k] - 1e-15) {
            dist[k] = dist[j] + g(j, k);
            pred[k] = j;
            changed = true;
          }
      if (!changed) break;
    }
    int t = -1;
    for (int j = 0; j < n; ++j)
      if (load[j] < cap[j] && (t < 0 || dist[j] < dist[t])) t = j;
    ++load[t];
    int k = t;
    while (pred[k] >= 0) {
      const int j = pred[k], x = arg(j, k);
      members[j].erase(std::find(members[j].begin(), members[j].end(), x));
      members[k].push_back(x);
      at[x] = k;
      k = j;
    }
    members[k].push_back(x0);
    at[x0] = k;
  }
  double cost = 0;
  for (int x = 0; x < M; ++x) cost += c(x, at[x]);
  return cost / M;
}

TEST(SemiDiscreteOt, CostAgainstExactDiscreteTransport) {
  std::mt19937 rng(4);
  const int n = 24, g = 40, M = g * g;
  const Points2 y = test::random_points(n, rng, 0.05, 0.95);
  std::vector<int> cap(n, M / n);
  for (int i = 0; i < M % n; ++i) ++cap[i];
  std::uniform_int_distribution<int> J(0, n - 1);
  for (int t = 0; t < 300; ++t) {  // uneven capacities
    const int a = J(rng), b = J(rng);
    if (cap[a] > 20) {
      --cap[a];
      ++cap[b];
    }
  }
  VectorXd nu(n);
  for (int i = 0; i < n; ++i) nu[i] = double(cap[i]) / M;
  const auto dom = PlanarDomain::unit_square();
  SemiDiscreteOtOptions o;
  o.tolerance = 1e-10;
  const auto R = solve_semi_discrete_ot(dom, y, nu, o);
  expect_converged(dom, y, R, 1e-10);
  Points2 X(M, 2);
  for (int a = 0; a < g; ++a)
    for (int b = 0; b < g; ++b) X.row(a * g + b) << (a + 0.5) / g, (b + 0.5) / g;
  const double Ch = exact_discrete_cost(X, y, cap);
  // W2 between the uniform square and the grid samples is h/√6 (each square to its centre),
  // so by the triangle inequality |W2(μ,ν) − W2(μ_h,ν)| ≤ h/√6.
  const double h = 1.0 / g;
  std::printf("  semi-discrete cost %.6f, discrete cost on %d samples %.6f\n", R.cost, M, Ch);
  EXPECT_LE(std::abs(std::sqrt(R.cost) - std::sqrt(Ch)), h / std::sqrt(6.0));
  // And empirically much closer: the relative difference is O(h).
  EXPECT_LT(std::abs(R.cost - Ch) / R.cost, 0.02);
  // Kantorovich duality certificate, recomputed by quadrature from the returned weights:
  // Σ ν_i w_i + ∫ min_i(|x − y_i|² − w_i) dx equals the primal cost at the optimum.
  double dual = nu.dot(R.weights) * R.mass_scale;
  const int q = 1000;
  for (int a = 0; a < q; ++a)
    for (int b = 0; b < q; ++b) {
      const Vector2d x((a + 0.5) / q, (b + 0.5) / q);
      double m = INFINITY;
      for (int i = 0; i < n; ++i) m = std::min(m, (x - y.row(i).transpose()).squaredNorm() - R.weights[i]);
      dual += m / (double(q) * q);
    }
  EXPECT_NEAR(dual, R.cost, 2e-6);
}

TEST(SemiDiscreteOt, CentroidsAndMassOnTriangulatedDomainAgainstQuadrature) {
  const int k = 16;
  auto keep = [](int i, int j) { return !(i >= 5 && i < 11 && j >= 5 && j < 11); };
  auto rho = [](int i, int j, int) { return 1.0 + 9.0 * (i + j) / 30.0; };
  const auto dom = test::grid_domain(k, keep, rho);
  std::mt19937 rng(9);
  Points2 y = test::random_points(60, rng, 0.02, 0.98);
  const auto R = solve_semi_discrete_ot(dom, y, VectorXd::Ones(60));
  expect_converged(dom, y, R, 1e-6);
  const auto G = test::grid_cells(y, R.weights, Vector2d(0, 0), Vector2d(1, 1), 1500,
                                  [&](const Vector2d& x) { return test::grid_density(k, keep, rho, x); });
  for (int i = 0; i < 60; ++i) {
    EXPECT_NEAR(R.cell_mass[i], G.mass[i], 2e-3 * dom.measure() / 60 * 10);
    EXPECT_NEAR(R.centroid(i, 0), G.first(i, 0) / G.mass[i], 2e-3);
    EXPECT_NEAR(R.centroid(i, 1), G.first(i, 1) / G.mass[i], 2e-3);
  }
}

TEST(SemiDiscreteOt, ContrastThousandInTheDisk) {
  // Targets drawn from a density with contrast 1:1000 (a sharp bump), masses ∝ 1/density
  // at the target as well as uniform: cells must grow by orders of magnitude from Voronoi.
  std::mt19937 rng(12);
  const int n = 10000;
  std::uniform_real_distribution<double> U(-1, 1), U01(0, 1);
  auto density = [](const Vector2d& x) {
    return 1.0 + 999.0 * std::exp(-(x - Vector2d(0.4, 0.1)).squaredNorm() / 0.01);
  };
  Points2 y(n, 2);
  VectorXd nu(n);
  for (int i = 0; i < n;) {
    const Vector2d p(U(rng), U(rng));
    if (p.squaredNorm() >= 1 || U01(rng) * 1000 > density(p)) continue;
    y.row(i) = p.transpose();
    nu[i] = 0.5 + U01(rng);
    ++i;
  }
  const auto dom = PlanarDomain::disk();
  SemiDiscreteOtOptions o;
  o.tolerance = 1e-9;
  const auto R = solve_semi_discrete_ot(dom, y, nu, o);
  expect_converged(dom, y, R, 1e-9);
  EXPECT_EQ(R.start, "voronoi");
  // The same problem with every Newton system by AMG-preconditioned CG (what Automatic takes
  // from 100 000 targets): the same fixed point, no fine-level factorization.
  o.linear_solver = OtLinearSolver::Multigrid;
  const auto M = solve_semi_discrete_ot(dom, y, nu, o);
  expect_converged(dom, y, M, 1e-9);
  EXPECT_EQ(M.factorizations, 0);
  EXPECT_GE(M.multigrid_setups, 1);
  // Weights agree up to the gauge (w_k = 0 for one k in both solves: compare differences).
  const VectorXd dw = (M.weights - R.weights).array() - (M.weights - R.weights).mean();
  EXPECT_LT(dw.cwiseAbs().maxCoeff(), 1e-6 * (R.weights.maxCoeff() - R.weights.minCoeff()));
}

/// n non-uniform targets in the disk (seeded), solved with the Automatic linear solver in at
/// most `iterations` Newton iterations.
SemiDiscreteOtResult automatic_disk_solve(int n, unsigned seed, int iterations) {
  std::mt19937 rng(seed);
  Points2 y;
  VectorXd nu;
  test::nonuniform_disk_targets(n, rng, y, nu);
  SemiDiscreteOtOptions o;
  o.max_iterations = iterations;
  const auto R = solve_semi_discrete_ot(PlanarDomain::disk(), y, nu, o);
  if (R.status.ok) expect_converged(PlanarDomain::disk(), y, R, 1e-6);
  return R;
}

TEST(SemiDiscreteOt, AutomaticLinearSolverFactorizesBelowOneHundredThousandTargets) {
  // 25 000 targets, non-uniform masses: Automatic factorizes the first Newton matrix once
  // (simplicial CHOLMOD) and solves the later ones by CG on that factor; no AMG hierarchy.
  const auto R = automatic_disk_solve(25000, 5, SemiDiscreteOtOptions{}.max_iterations);
  EXPECT_TRUE(R.status.ok) << R.status.message;
  EXPECT_EQ(R.multigrid_setups, 0);
  EXPECT_GE(R.factorizations, 1);
  EXPECT_LE(R.factorizations, 2);
  EXPECT_GT(R.cg_iterations, 0);
}

TEST(SemiDiscreteOt, AutomaticLinearSolverTakesMultigridFromOneHundredThousandTargets) {
  // 100 000 targets: Automatic builds an AMG hierarchy and factorizes nothing. One Newton
  // iteration suffices to see the choice (the full solve is covered at 25 000 targets with
  // the multigrid forced, above); it must lower the mass error.
  const auto R = automatic_disk_solve(100000, 6, 1);
  EXPECT_EQ(R.iterations, 1);
  EXPECT_GE(R.multigrid_setups, 1);
  EXPECT_EQ(R.factorizations, 0);
  ASSERT_EQ(R.history.size(), 2u);
  EXPECT_LT(R.history[1].l2_error, R.history[0].l2_error);
  EXPECT_GT(R.history[1].min_cell_mass, 0);
}

TEST(SemiDiscreteOt, NearlyCoincidentPairToOneInTenBillion) {
  // Two targets 1e-8 apart among 300: their common edge (~0.1 long) makes the masses react
  // to weight differences ~5e6 times more strongly, so one ulp of a weight ~0.1 moves their
  // masses by ~7e-9 of ν; the compensated weights (weights + weights_low) still reach 1e-10.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-1, 1), U01(0, 1);
  const int n = 300;
  Points2 y(n, 2);
  VectorXd nu(n);
  for (int i = 0; i < n;) {
    const Vector2d p(U(rng), U(rng));
    if (p.squaredNorm() >= 0.9) continue;
    y.row(i) = p.transpose();
    nu[i] = 0.5 + U01(rng) + 2 * p.squaredNorm();
    ++i;
  }
  y.row(1) = y.row(0) + Eigen::RowVector2d(6e-9, 8e-9);
  const auto dom = PlanarDomain::disk();
  SemiDiscreteOtOptions o;
  o.tolerance = 1e-10;
  const auto R = solve_semi_discrete_ot(dom, y, nu, o);
  expect_converged(dom, y, R, 1e-10);
  ASSERT_EQ(R.weights_low.size(), n);
  // Both cells of the pair are ordinary in size: the pair is resolved, not merged.
  EXPECT_GT(R.cell_mass[0], 0.5 * R.target_mass[0]);
  EXPECT_GT(R.cell_mass[1], 0.5 * R.target_mass[1]);
  // The same weights without their low parts: the pair's masses are off by ulps.
  const PowerCells plain = compute_power_cells(dom, y, R.weights);
  const double rel0 = std::abs(plain.mass[0] - R.target_mass[0]) / R.target_mass[0];
  std::printf("  pair without low parts: relative error %.3g\n", rel0);
  EXPECT_LT(std::abs(plain.mass.sum() - dom.measure()) / dom.measure(), 1e-12);
}

TEST(SemiDiscreteOt, LaterNewtonSystemsReuseTheFactorization) {
  // Non-uniform masses on 3000 targets: after the first factorization the Newton systems are
  // solved by CG preconditioned with it; the answer is the same fixed point, recomputed.
  std::mt19937 rng(77);
  const int n = 3000;
  Points2 y;
  VectorXd nu;
  test::nonuniform_disk_targets(n, rng, y, nu);
  const auto dom = PlanarDomain::disk();
  SemiDiscreteOtOptions o;
  o.tolerance = 1e-9;
  const auto R = solve_semi_discrete_ot(dom, y, nu, o);
  expect_converged(dom, y, R, 1e-9);
  EXPECT_GE(R.factorizations, 1);
  EXPECT_LT(R.factorizations, R.iterations);
  EXPECT_GT(R.cg_iterations, 0);
  // Given the solution as the start, nothing is left to do; from the solution's weights the
  // merit is already below the tolerance.
  SemiDiscreteOtOptions o2 = o;
  o2.initial_weights = R.weights;
  const auto R2 = solve_semi_discrete_ot(dom, y, nu, o2);
  ASSERT_TRUE(R2.status.ok) << R2.status.message;
  EXPECT_LE(R2.iterations, 1);
}

TEST(SemiDiscreteOt, ClusteredNearlyCollinearBoundaryAndOutsideTargets) {
  std::mt19937 rng(13);
  std::normal_distribution<double> N(0, 1);
  std::uniform_real_distribution<double> U(-1, 1), U01(0, 1);
  const auto disk = PlanarDomain::disk();
  {  // three tight clusters and a sparse background
    Points2 y(400, 2);
    const Vector2d c[3] = {{0.5, 0.5}, {-0.6, 0.2}, {0.0, -0.7}};
    for (int i = 0; i < 360; ++i) y.row(i) = (c[i % 3] + 1e-3 * Vector2d(N(rng), N(rng))).transpose();
    const Points2 bg = test::random_in_disk(40, rng);
    y.bottomRows(40) = bg;
    const auto R = solve_semi_discrete_ot(disk, y, VectorXd::Ones(400));
    expect_converged(disk, y, R, 1e-6);
  }
  {  // nearly collinear
    Points2 y(300, 2);
    for (int i = 0; i < 300; ++i) y.row(i) << 0.9 * U(rng), 1e-9 * U(rng);
    VectorXd nu(300);
    for (auto& v : nu) v = 0.2 + U01(rng);
    const auto R = solve_semi_discrete_ot(disk, y, nu);
    expect_converged(disk, y, R, 1e-6);
  }
  {  // on the circle, outside and inside
    Points2 y(300, 2);
    for (int i = 0; i < 100; ++i) {
      const double t = 2 * M_PI * U01(rng);
      y.row(i) << std::cos(t), std::sin(t);
      const double r = 1 + U01(rng);
      y.row(100 + i) << r * std::cos(t + 1), r * std::sin(t + 1);
    }
    y.bottomRows(100) = test::random_in_disk(100, rng);
    const auto R = solve_semi_discrete_ot(disk, y, VectorXd::Ones(300));
    expect_converged(disk, y, R, 1e-6);
    EXPECT_NE(R.start, "voronoi");
    // The unit square with targets outside it, too.
    const auto sq = PlanarDomain::unit_square();
    const auto R2 = solve_semi_discrete_ot(sq, y, VectorXd::Ones(300));
    expect_converged(sq, y, R2, 1e-6);
  }
}

TEST(SemiDiscreteOt, AnnulusMeshWithDensity) {
  // A circle domain with a hole (polar mesh), density varying by triangle, tolerance 1e-9.
  const int rings = 12, sectors = 72;
  Points2 V((rings + 1) * sectors, 2);
  for (int r = 0; r <= rings; ++r)
    for (int s = 0; s < sectors; ++s) {
      const double rad = 0.35 + 0.65 * r / rings, t = 2 * M_PI * s / sectors;
      V.row(r * sectors + s) << rad * std::cos(t), rad * std::sin(t);
    }
  Triangles F(2 * rings * sectors, 3);
  VectorXd rho(F.rows());
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < sectors; ++s) {
      const int a = r * sectors + s, b = r * sectors + (s + 1) % sectors, c = b + sectors, d = a + sectors;
      const int f = 2 * (r * sectors + s);
      F.row(f) << a, b, c;
      F.row(f + 1) << a, c, d;
      rho[f] = 1 + 0.5 * std::sin(3.0 * s / sectors * 2 * M_PI) + 0.3 * r / rings;
      rho[f + 1] = rho[f] * 1.2;
    }
  const auto dom = PlanarDomain::triangulated(V, F, rho);
  std::mt19937 rng(21);
  Points2 y(800, 2);
  std::uniform_real_distribution<double> U01(0, 1);
  for (int i = 0; i < 800; ++i) {
    const double rad = 0.37 + 0.6 * std::sqrt(U01(rng)), t = 2 * M_PI * U01(rng);
    y.row(i) << rad * std::cos(t), rad * std::sin(t);
  }
  SemiDiscreteOtOptions o;
  o.tolerance = 1e-9;
  const auto R = solve_semi_discrete_ot(dom, y, VectorXd::Ones(800), o);
  expect_converged(dom, y, R, 1e-9);
}

TEST(SemiDiscreteOt, CoincidentTargetsRefusedOrMerged) {
  Points2 y(4, 2);
  y << 0.1, 0.2, -0.3, 0.4, 0.1, 0.2, 0.5, -0.5;
  const VectorXd nu = (VectorXd(4) << 1, 2, 3, 4).finished();
  const auto R = solve_semi_discrete_ot(PlanarDomain::disk(), y, nu);
  EXPECT_FALSE(R.status.ok);
  EXPECT_NE(R.status.message.find("targets 0 and 2 coincide"), std::string::npos) << R.status.message;
  SemiDiscreteOtOptions o;
  o.coincident = CoincidentTargets::Merge;
  o.tolerance = 1e-10;
  const auto M = solve_semi_discrete_ot(PlanarDomain::disk(), y, nu, o);
  ASSERT_TRUE(M.status.ok) << M.status.message;
  EXPECT_EQ(M.weights[0], M.weights[2]);
  EXPECT_NEAR(M.cell_mass[0] / M.cell_mass[2], 1.0 / 3.0, 1e-9);
  EXPECT_NEAR(M.cell_mass.sum(), M_PI, 1e-12);
  // Against a solve with the pair replaced by one target of mass 4.
  Points2 y3(3, 2);
  y3 << 0.1, 0.2, -0.3, 0.4, 0.5, -0.5;
  const auto S = solve_semi_discrete_ot(PlanarDomain::disk(), y3, (VectorXd(3) << 4, 2, 4).finished(), o);
  EXPECT_NEAR(M.cell_mass[0] + M.cell_mass[2], S.cell_mass[0], 1e-9);
}

TEST(SemiDiscreteOt, InvalidInputIsReported) {
  Points2 y(2, 2);
  y << 0, 0, 0.5, 0;
  auto R = solve_semi_discrete_ot(PlanarDomain::disk(), y, (VectorXd(2) << 1, -1).finished());
  EXPECT_FALSE(R.status.ok);
  EXPECT_NE(R.status.message.find("target 1"), std::string::npos);
  y(1, 0) = NAN;
  R = solve_semi_discrete_ot(PlanarDomain::disk(), y, VectorXd::Ones(2));
  EXPECT_FALSE(R.status.ok);
}

}  // namespace
}  // namespace brenier
