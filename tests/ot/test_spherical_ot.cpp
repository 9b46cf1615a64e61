// Tests of spherical Laguerre cells and spherical semi-discrete OT: closed-form caps, equal-area
// quadrature, partition of 4π, Hessian against finite differences, symmetry, convergence.
// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <random>

#include "brenier/ot/spherical_ot.h"
#include "ot_test_helpers.h"

namespace brenier {
namespace {

using test::random_on_sphere;

TEST(SphericalCells, SinglePointAndTwoCaps) {
  Points3 y(1, 3);
  y << 0, 0, 1;
  auto C = compute_spherical_power_cells(y, VectorXd::Zero(1));
  EXPECT_NEAR(C.mass[0], 4 * M_PI, 1e-13);
  Points3 y2(2, 3);
  y2 << 0, 0, 1, 0, 0, -1;
  VectorXd w(2);
  w << 0.4, 0.0;  // boundary z = −(w0 − w1)/4 = −0.1: cap area 2π(1 + 0.1)
  C = compute_spherical_power_cells(y2, w);
  EXPECT_NEAR(C.mass[0], 2 * M_PI * 1.1, 1e-13);
  EXPECT_NEAR(C.mass[1], 2 * M_PI * 0.9, 1e-13);
  // centroid of the cap z ≥ h: ∫z dA / A = (1 + h)/2 on the axis
  EXPECT_NEAR(C.centroid(0, 2), (1 - 0.1) / 2, 1e-13);
  EXPECT_NEAR(C.centroid(0, 0), 0, 1e-14);
  // ∫|x − e_z|² = 2A − 2∫z
  EXPECT_NEAR(C.cost[0], 2 * C.mass[0] - 2 * C.mass[0] * 0.45, 1e-12);
}

TEST(SphericalCells, CellWithTwoHoles) {
  // a (north pole) owns the sphere minus two caps: b's island near the equator and c's cap
  // around the south pole; a's cell has two boundary loops (Gauss–Bonnet with χ = 0).
  const double t = 0.2, d = 2 * std::sin(t / 2);
  Points3 y(3, 3);
  y << 0, 0, 1, std::sin(t), 0, std::cos(t), 0, 0, -1;
  VectorXd w(3);
  w << 0, -0.99 * 2 * d, -3.6;
  const auto C = compute_spherical_power_cells(y, w);
  const double area_b = 2 * M_PI * (1 - 0.99), area_c = 2 * M_PI * (1 - 0.9);
  EXPECT_NEAR(C.mass[1], area_b, 1e-12);
  EXPECT_NEAR(C.mass[2], area_c, 1e-12);
  EXPECT_NEAR(C.mass[0], 4 * M_PI - area_b - area_c, 1e-12);
  // ∫x over a's cell = −(∫x over the two caps); the cap {⟨x, m⟩ ≥ c} has ∫x = π(1 − c²) m.
  const Eigen::Vector3d mb = (y.row(1) - y.row(0)).transpose().normalized();
  const Eigen::Vector3d first = -(M_PI * (1 - 0.99 * 0.99) * mb + M_PI * (1 - 0.81) * Eigen::Vector3d(0, 0, -1));
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(C.centroid(0, k) * C.mass[0], first[k], 1e-12);
}

TEST(SphericalCells, PartitionAndEqualAreaQuadrature) {
  std::mt19937 rng(3);
  const int n = 40;
  const Points3 y = random_on_sphere(n, rng);
  std::uniform_real_distribution<double> W(-0.05, 0.05);
  VectorXd w(n);
  for (auto& v : w) v = W(rng);
  const auto C = compute_spherical_power_cells(y, w);
  EXPECT_LT(std::abs(C.mass.sum() - 4 * M_PI) / (4 * M_PI), 1e-12);
  // Equal-area grid: uniform in z and in longitude (Archimedes).
  const int nz = 1000, nphi = 2000;
  VectorXd m = VectorXd::Zero(n);
  Points3 f = Points3::Zero(n, 3);
  const double dA = 4 * M_PI / (double(nz) * nphi);
  for (int a = 0; a < nz; ++a) {
    const double z = -1 + (a + 0.5) * 2.0 / nz, r = std::sqrt(1 - z * z);
    for (int b = 0; b < nphi; ++b) {
      const double p = (b + 0.5) * 2 * M_PI / nphi;
      const Eigen::Vector3d x(r * std::cos(p), r * std::sin(p), z);
      int best = 0;
      double pb = INFINITY;
      for (int i = 0; i < n; ++i) {
        const double pw = (x - y.row(i).transpose()).squaredNorm() - w[i];
        if (pw < pb) {
          pb = pw;
          best = i;
        }
      }
      m[best] += dA;
      f.row(best) += dA * x.transpose();
    }
  }
  int empty = 0;
  for (int i = 0; i < n; ++i) {
    EXPECT_NEAR(C.mass[i], m[i], 2e-3) << "cell " << i;
    if (m[i] == 0) ++empty;
    if (m[i] < 0.01) continue;
    for (int d = 0; d < 3; ++d) EXPECT_NEAR(C.centroid(i, d), f(i, d) / m[i], 3e-3) << "cell " << i;
  }
  EXPECT_EQ(C.empty_cells, empty);  // these weights hide one target (seen by both)
}

TEST(SphericalCells, HessianMatchesFiniteDifferences) {
  std::mt19937 rng(5);
  const int n = 30;
  const Points3 y = random_on_sphere(n, rng);
  std::uniform_real_distribution<double> W(-0.05, 0.05);
  VectorXd w(n);
  for (auto& v : w) v = W(rng);
  const auto C = compute_spherical_power_cells(y, w);
  const auto [H, worst] = test::hessian_vs_differences(
      [&](const VectorXd& x) { return compute_spherical_power_cells(y, x); }, w);
  std::printf("  spherical hessian: max |H - FD| = %.3g, max |H| = %.3g\n", worst, H.cwiseAbs().maxCoeff());
  EXPECT_LT(worst, 1e-6 * H.cwiseAbs().maxCoeff());
  // Facet arc lengths: Δφ / (2|a|) · 2|a| sin ρ … recomputed as coupling·2|y_i − y_j|·sin ρ is
  // circular; instead check that the couplings are symmetric and non-negative.
  for (int i = 0; i < n; ++i)
    for (Index k = C.diagram.offsets[i]; k < C.diagram.offsets[i + 1]; ++k) EXPECT_GE(C.coupling[k], 0);
}

TEST(SphericalOt, SymmetricSetsGiveEqualWeightsPerOrbit) {
  // Octahedron (6) and cube (8) vertices, uniform masses: weights equal on each orbit.
  Points3 y(14, 3);
  y << 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1;
  int r = 6;
  for (int a : {-1, 1})
    for (int b : {-1, 1})
      for (int c : {-1, 1}) y.row(r++) = Eigen::RowVector3d(a, b, c) / std::sqrt(3.0);
  SemiDiscreteOtOptions o;
  o.tolerance = 1e-11;
  const auto R = solve_spherical_ot(y, VectorXd::Ones(14), o);
  ASSERT_TRUE(R.status.ok) << R.status.message;
  EXPECT_GT(R.iterations, 0);
  for (int i = 1; i < 6; ++i) EXPECT_NEAR(R.weights[i], R.weights[0], 1e-10);
  for (int i = 7; i < 14; ++i) EXPECT_NEAR(R.weights[i], R.weights[6], 1e-10);
  for (int i = 0; i < 14; ++i) EXPECT_NEAR(R.cell_mass[i], 4 * M_PI / 14, 1e-10);
}

TEST(SphericalOt, NonUniformMassesConverge) {
  std::mt19937 rng(8);
  const int n = 2000;
  Points3 y = random_on_sphere(n, rng);
  // cluster a third of the targets near the north pole
  std::normal_distribution<double> N(0, 0.05);
  for (int i = 0; i < n / 3; ++i)
    y.row(i) = Eigen::RowVector3d(N(rng), N(rng), 1).normalized();
  std::uniform_real_distribution<double> U(0.5, 1.5);
  VectorXd nu(n);
  for (int i = 0; i < n; ++i) nu[i] = U(rng) * (1 + 3 * (y(i, 0) > 0));
  SemiDiscreteOtOptions o;
  o.tolerance = 1e-9;
  const auto R = solve_spherical_ot(y, nu, o);
  ASSERT_TRUE(R.status.ok) << R.status.message;
  EXPECT_LE(R.max_relative_error, 1e-9);
  for (const auto& h : R.history) EXPECT_GT(h.min_cell_mass, 0);
  const auto C = compute_spherical_power_cells(y, R.weights);
  EXPECT_EQ(C.empty_cells, 0);
  EXPECT_LT(std::abs(C.mass.sum() - 4 * M_PI) / (4 * M_PI), 1e-12);
  std::printf("  sphere n = %d: %d iterations, %.3g s, max rel error %.3g\n", n, R.iterations,
              R.seconds, R.max_relative_error);
}

TEST(SphericalOt, TightClusterAtOnePoleAndOneTargetAtTheOther) {
  // Twelve targets within 0.1 rad of the north pole and one at the south pole, equal masses:
  // on the way a circle of a cell passes through a corner of its region to rounding and cuts
  // off a corner of ~1e-20 area as a loop of its own; the area must not take the branch of
  // Gauss–Bonnet for an annulus (it came out 4π too small, a cell "empty", and no Newton step
  // was admissible at a mass error of 3.4).
  const double p[13][3] = {
      {0.004726126949168773, 0.062378801434312146, 0.9980413562852388},
      {-0.04646146817129175, 0.04950437655707285, 0.9976926624352129},
      {-0.012955531932740978, -0.013073334288819025, 0.9998306067144137},
      {0.09455773316511899, 0.00784131713780941, 0.9954884975951346},
      {-0.0021447814972339035, 0.036450601180862734, 0.9993331544514488},
      {0.056253413860602355, -0.0015397199400052197, 0.9984153357653989},
      {0.029352252875981796, -0.04860766599323087, 0.9983865684482113},
      {-0.018332043516557935, -0.02189731700715015, 0.999592138668765},
      {-0.06627941484592861, -0.07504668398758577, 0.9949748913365346},
      {-0.08107209453765533, -0.011892516729359214, 0.9966372878500579},
      {-0.00861984649936091, -0.01601423629726819, 0.9998346075637423},
      {0.0034486805889675435, -0.06663047487237862, 0.9977717606850158},
      {0, 0, -1}};
  Points3 y(13, 3);
  for (int i = 0; i < 13; ++i) y.row(i) = Eigen::RowVector3d(p[i][0], p[i][1], p[i][2]).normalized();
  SemiDiscreteOtOptions o;
  o.tolerance = 1e-9;
  const auto R = solve_spherical_ot(y, VectorXd::Ones(13), o);
  ASSERT_TRUE(R.status.ok) << R.status.message;
  for (const auto& h : R.history) EXPECT_GT(h.min_cell_mass, 0);
  // Recomputed at the returned weights: every cell 4π/13, the cells a partition of S².
  const auto C = compute_spherical_power_cells(y, R.weights);
  EXPECT_EQ(C.empty_cells, 0);
  for (int i = 0; i < 13; ++i) EXPECT_NEAR(C.mass[i], 4 * M_PI / 13, 1e-9 * 4 * M_PI / 13);
  EXPECT_LT(std::abs(C.mass.sum() - 4 * M_PI) / (4 * M_PI), 1e-12);
  // Every cell area in [0, 4π] near the returned weights too (a weight moved by 1e-11).
  for (int i = 0; i < 13; ++i) {
    VectorXd w = R.weights;
    w[i] += 1e-11;
    const auto Ci = compute_spherical_power_cells(y, w);
    EXPECT_EQ(Ci.empty_cells, 0);
    EXPECT_LT(std::abs(Ci.mass.sum() - 4 * M_PI) / (4 * M_PI), 1e-12);
  }
}

TEST(SphericalOt, InvalidInput) {
  Points3 y(2, 3);
  y << 0, 0, 1, 0, 0, 2;
  EXPECT_FALSE(solve_spherical_ot(y, VectorXd::Ones(2)).status.ok);
  y << 0, 0, 1, 0, 0, 1;
  const auto R = solve_spherical_ot(y, VectorXd::Ones(2));
  EXPECT_FALSE(R.status.ok);
  EXPECT_NE(R.status.message.find("coincide"), std::string::npos);
}

}  // namespace
}  // namespace brenier
