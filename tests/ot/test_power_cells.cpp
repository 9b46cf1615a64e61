// Tests of power diagrams clipped to planar domains: exact integrals recomputed by brute-force
// quadrature, partition of the total measure, hidden sites, Hessian against finite differences.
// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>
#include <string>

#include "brenier/ot/power_cells.h"
#include "brenier/ot/power_svg.h"
#include "ot_test_helpers.h"

namespace brenier {
namespace {

using test::grid_cells;

double rel_sum_error(const PowerCells& C, double total) {
  return std::abs(C.mass.sum() - total) / total;
}

TEST(PowerCells, SingleSiteCoversTheDisk) {
  Points2 y(1, 2);
  y << 0.3, -0.2;
  const PowerCells C = compute_power_cells(PlanarDomain::disk(), y, VectorXd::Zero(1));
  EXPECT_NEAR(C.mass[0], M_PI, 1e-14);
  EXPECT_NEAR(C.centroid(0, 0), 0, 1e-14);
  EXPECT_NEAR(C.centroid(0, 1), 0, 1e-14);
  // ∫_D |x − y|² = π/2 + π |y|²
  EXPECT_NEAR(C.cost[0], M_PI / 2 + M_PI * 0.13, 1e-13);
}

TEST(PowerCells, TwoSitesHalfDisksExact) {
  // Bisector x = 0.2: cell of (−1, 0) is the circular segment {x ≤ 0.2}.
  Points2 y(2, 2);
  y << -1, 0, 1.4, 0;
  const PowerCells C = compute_power_cells(PlanarDomain::disk(), y, VectorXd::Zero(2));
  const double a = 0.2, seg = std::acos(a) - a * std::sqrt(1 - a * a);  // area of {x ≥ a}
  EXPECT_NEAR(C.mass[1], seg, 1e-14);
  EXPECT_NEAR(C.mass[0], M_PI - seg, 1e-14);
  // centroid of the segment {x ≥ a}: 2(1−a²)^{3/2} / (3·seg)
  EXPECT_NEAR(C.centroid(1, 0), 2 * std::pow(1 - a * a, 1.5) / (3 * seg), 1e-13);
  EXPECT_NEAR(C.centroid(1, 1), 0, 1e-14);
  // facet: chord length 2√(1−a²)
  ASSERT_EQ(C.diagram.degree(0), 1);
  EXPECT_NEAR(C.facet[C.diagram.offsets[0]], 2 * std::sqrt(1 - a * a), 1e-14);
}

TEST(PowerCells, DiskMatchesQuadratureAndPartitions) {
  std::mt19937 rng(7);
  const int n = 40;
  Points2 y = test::random_points(n, rng, -1.3, 1.3);  // some targets outside the disk
  y.row(0) << 1, 0;                                     // one on the boundary
  std::uniform_real_distribution<double> W(-0.05, 0.05);
  VectorXd w(n);
  for (int i = 0; i < n; ++i) w[i] = W(rng);
  const auto domain = PlanarDomain::disk(Vector2d(0.1, -0.2), 1.0, 2.0);
  const PowerCells C = compute_power_cells(domain, y, w);
  EXPECT_LT(rel_sum_error(C, 2 * M_PI), 1e-12);
  const auto G = grid_cells(y, w, Vector2d(-0.9, -1.2), Vector2d(1.1, 0.8), 2000,
                            [&](const Vector2d& x) {
                              return (x - Vector2d(0.1, -0.2)).squaredNorm() < 1 ? 2.0 : 0.0;
                            });
  for (int i = 0; i < n; ++i) {
    EXPECT_GE(C.mass[i], 0);
    EXPECT_NEAR(C.mass[i], G.mass[i], 2e-3) << "cell " << i;
    if (G.mass[i] > 0.02) {
      EXPECT_NEAR(C.centroid(i, 0), G.first(i, 0) / G.mass[i], 2e-3) << "cell " << i;
      EXPECT_NEAR(C.centroid(i, 1), G.first(i, 1) / G.mass[i], 2e-3) << "cell " << i;
    }
  }
}

TEST(PowerCells, SquareMatchesQuadratureAndPartitions) {
  std::mt19937 rng(11);
  const int n = 30;
  const Points2 y = test::random_points(n, rng, -0.2, 1.2);
  std::uniform_real_distribution<double> W(-0.02, 0.02);
  VectorXd w(n);
  for (int i = 0; i < n; ++i) w[i] = W(rng);
  const PowerCells C = compute_power_cells(PlanarDomain::unit_square(), y, w);
  EXPECT_LT(rel_sum_error(C, 1.0), 1e-12);
  const auto G = grid_cells(y, w, Vector2d(0, 0), Vector2d(1, 1), 1500,
                            [](const Vector2d&) { return 1.0; });
  for (int i = 0; i < n; ++i) {
    EXPECT_NEAR(C.mass[i], G.mass[i], 1e-3) << "cell " << i;
    if (G.mass[i] > 0.01) {
      EXPECT_NEAR(C.centroid(i, 0), G.first(i, 0) / G.mass[i], 2e-3);
      EXPECT_NEAR(C.centroid(i, 1), G.first(i, 1) / G.mass[i], 2e-3);
    }
  }
  // Cost recomputed from the clipped polygons: ∫|x − y|² over each polygon by Green.
  PowerCellOptions o;
  o.keep_polygons = true;
  const PowerCells P = compute_power_cells(PlanarDomain::unit_square(), y, w, o);
  for (int i = 0; i < n; ++i) {
    double area = 0, s = 0;
    const auto& poly = P.polygons[i];
    for (std::size_t k = 0; k < poly.size(); ++k) {
      const Vector2d p = poly[k] - y.row(i).transpose();
      const Vector2d q = poly[(k + 1) % poly.size()] - y.row(i).transpose();
      const double c = p.x() * q.y() - p.y() * q.x();
      area += c / 2;
      s += c * (p.squaredNorm() + p.dot(q) + q.squaredNorm()) / 12;
    }
    EXPECT_NEAR(area, C.mass[i], 1e-13);
    EXPECT_NEAR(s, C.cost[i], 1e-13);
  }
}

TEST(PowerCells, TriangulatedDomainWithHoleAndDensity) {
  const int k = 12;
  auto keep = [](int i, int j) { return !(i >= 4 && i < 8 && j >= 4 && j < 8) && !(i > 9 && j < 3); };
  auto rho = [](int i, int j, int t) { return 1.0 + ((i * 7 + j * 3 + t) % 5) * 2.0; };
  const PlanarDomain dom = test::grid_domain(k, keep, rho);
  std::mt19937 rng(3);
  const int n = 50;
  const Points2 y = test::random_points(n, rng, -0.1, 1.1);
  std::uniform_real_distribution<double> W(-0.01, 0.01);
  VectorXd w(n);
  for (int i = 0; i < n; ++i) w[i] = W(rng);
  const PowerCells C = compute_power_cells(dom, y, w);
  EXPECT_LT(rel_sum_error(C, dom.measure()), 1e-12);
  const auto G = grid_cells(y, w, Vector2d(0, 0), Vector2d(1, 1), 1200,
                            [&](const Vector2d& x) { return test::grid_density(k, keep, rho, x); });
  EXPECT_NEAR(G.total, dom.measure(), 1e-2);
  for (int i = 0; i < n; ++i) {
    EXPECT_NEAR(C.mass[i], G.mass[i], 5e-3 + 0.01 * G.mass[i]) << "cell " << i;
    if (G.mass[i] > 0.05) {
      EXPECT_NEAR(C.centroid(i, 0), G.first(i, 0) / G.mass[i], 3e-3);
      EXPECT_NEAR(C.centroid(i, 1), G.first(i, 1) / G.mass[i], 3e-3);
    }
  }
}

TEST(PowerCells, LowWeightPartsMoveTheBisectorBelowAnUlp) {
  // Sites (∓1e-9, 0), equal weights 0.3: the bisector is the y axis. A low-order part 2e-18
  // on site 0 (far below ulp(0.3) ≈ 5.6e-17) moves it by 2e-18 / (2 · 2e-9) = 5e-10 to the
  // right: cell 0 gains the strip 2 · 5e-10 = 1e-9 (to first order).
  Points2 y(2, 2);
  y << -1e-9, 0, 1e-9, 0;
  const VectorXd w = VectorXd::Constant(2, 0.3);
  VectorXd lo(2);
  lo << 2e-18, 0;
  const auto dom = PlanarDomain::disk();
  const PowerCells plain = compute_power_cells(dom, y, w);
  const PowerCells comp = compute_power_cells(dom, y, w, lo);
  EXPECT_NEAR(plain.mass[0], M_PI / 2, 1e-14);
  EXPECT_NEAR(comp.mass[0] - M_PI / 2, 1e-9, 1e-13);
  EXPECT_NEAR(comp.mass.sum(), M_PI, 1e-14);
}

TEST(PowerCells, PresortedInsertionGivesTheSameDiagram) {
  std::mt19937 rng(8);
  const int n = 3000;
  const Points2 y0 = test::random_points(n, rng, -1, 1);
  std::uniform_real_distribution<double> W(-0.002, 0.002);
  VectorXd w0(n);
  for (int i = 0; i < n; ++i) w0[i] = W(rng);
  w0[17] = -0.05;  // hidden
  const std::vector<Index> order = spatial_sort_order(y0);
  ASSERT_EQ(order.size(), std::size_t(n));
  std::vector<Index> seen(order);
  std::sort(seen.begin(), seen.end());
  for (int i = 0; i < n; ++i) ASSERT_EQ(seen[i], i);
  Points2 y(n, 2);
  VectorXd w(n);
  for (int k = 0; k < n; ++k) {
    y.row(k) = y0.row(order[k]);
    w[k] = w0[order[k]];
  }
  const PowerDiagram2 A = PowerDiagram2::build(y, w), B = PowerDiagram2::build(y, w, true);
  EXPECT_EQ(A.hidden, B.hidden);
  EXPECT_EQ(A.offsets, B.offsets);
  EXPECT_EQ(A.neighbors, B.neighbors);
  EXPECT_GE(A.num_hidden(), 1);
  // Symmetric adjacency.
  for (Index i = 0; i < n; ++i)
    for (Index k = A.offsets[i]; k < A.offsets[i + 1]; ++k) {
      const Index j = A.neighbors[k];
      EXPECT_TRUE(std::binary_search(A.neighbors.begin() + A.offsets[j],
                                     A.neighbors.begin() + A.offsets[j + 1], i));
    }
}

TEST(PowerCells, BuildStoppingAtAHiddenSiteAgreesWithTheFullBuild) {
  // Spatially sorted sites; weights that hide some sites, then weights that hide none. The
  // build that stops at the first hidden site must report a hidden site exactly when the
  // full build has one, the site it stopped at among those the full build hides (a hidden
  // site stays hidden), and with none hidden the same neighbour lists.
  std::mt19937 rng(17);
  const int n = 3000;
  const Points2 y0 = test::random_points(n, rng, -1, 1);
  const std::vector<Index> order = spatial_sort_order(y0);
  Points2 y(n, 2);
  for (int k = 0; k < n; ++k) y.row(k) = y0.row(order[k]);
  std::uniform_real_distribution<double> U(0, 1);
  VectorXd hiding(n), mild(n);
  for (int i = 0; i < n; ++i) {
    hiding[i] = 0.02 * U(rng);   // spacing² ~ 1.3e-3: many sites hidden
    mild[i] = 1e-5 * U(rng);     // none hidden
  }
  for (const VectorXd* w : {&hiding, &mild}) {
    const PowerDiagram2 full = PowerDiagram2::build(y, *w, true);
    const PowerDiagram2 stop = PowerDiagram2::build(y, *w, true, true);
    if (w == &hiding) ASSERT_GT(full.num_hidden(), 10);
    if (w == &mild) ASSERT_EQ(full.num_hidden(), 0);
    EXPECT_EQ(stop.num_hidden() > 0, full.num_hidden() > 0);
    bool common = false;
    for (Index i = 0; i < n; ++i) common = common || (full.hidden[i] && stop.hidden[i]);
    EXPECT_EQ(common, full.num_hidden() > 0);
    if (full.num_hidden() == 0) {
      EXPECT_EQ(stop.offsets, full.offsets);
      EXPECT_EQ(stop.neighbors, full.neighbors);
    } else {
      EXPECT_TRUE(stop.neighbors.empty());
    }
  }
}

TEST(PowerCells, SvgOfAMeshDomainIsClippedToItsBoundaryLoops) {
  // A square with a square hole: the cells (clipped to the bounding box for drawing) are
  // painted through a clip path of two loops, so nothing lands on the hole.
  const int k = 8;
  auto keep = [](int i, int j) { return !(i >= 3 && i < 5 && j >= 3 && j < 5); };
  auto rho = [](int, int, int) { return 1.0; };
  const PlanarDomain dom = test::grid_domain(k, keep, rho);
  std::mt19937 rng(4);
  const Points2 y = test::random_points(30, rng, 0, 1);
  PowerCellOptions o;
  o.keep_polygons = true;
  const PowerCells C = compute_power_cells(dom, y, VectorXd::Zero(30), o);
  std::ostringstream svg;
  write_power_diagram_svg(svg, dom, y, C.polygons, &C.centroid);
  const std::string s = svg.str();
  const auto clip = s.find("<clipPath id=\"domain\">");
  ASSERT_NE(clip, std::string::npos);
  const auto d0 = s.find(" d=\"", clip) + 4, d1 = s.find('"', d0);
  const std::string d = s.substr(d0, d1 - d0);
  EXPECT_EQ(std::count(d.begin(), d.end(), 'Z'), 2);
  EXPECT_EQ(std::count(d.begin(), d.end(), 'M'), 2);
  // Outer loop 4 sides of 8 edges, hole 4 sides of 2 edges: 40 vertices in all.
  EXPECT_EQ(std::count(d.begin(), d.end(), 'L') + 2, 40);
  EXPECT_NE(s.find("clip-path=\"url(#domain)\""), std::string::npos);
  EXPECT_LT(s.find("clip-path=\"url(#domain)\""), s.find("<polygon"));
}

TEST(PowerCells, HiddenSiteHasEmptyCell) {
  Points2 y(4, 2);
  y << -0.5, 0, 0.5, 0, 0, 0.5, 0.0, 0.1;
  VectorXd w(4);
  w << 0.5, 0.5, 0.5, -1.0;  // site 3 is dominated by its neighbours everywhere
  const PowerCells C = compute_power_cells(PlanarDomain::disk(), y, w);
  EXPECT_EQ(C.diagram.hidden[3], 1);
  EXPECT_EQ(C.mass[3], 0);
  EXPECT_EQ(C.empty_cells, 1);
  EXPECT_TRUE(std::isnan(C.centroid(3, 0)));
  EXPECT_LT(rel_sum_error(C, M_PI), 1e-12);
}

TEST(PowerCells, CollinearSitesGiveSlabs) {
  // All sites on the x-axis: the regular triangulation is one-dimensional.
  Points2 y(5, 2);
  y << -0.8, 0, -0.3, 0, 0.1, 0, 0.4, 0, 0.9, 0;
  const VectorXd w = VectorXd::Zero(5);
  const PowerCells C = compute_power_cells(PlanarDomain::unit_square(), y + Points2::Constant(5, 2, 0.0), w);
  // square [0,1]²: bisectors at x = −0.1 (outside), 0.25, 0.65 → cells 0,1 empty/ slab widths
  EXPECT_NEAR(C.mass[0], 0, 1e-15);
  EXPECT_NEAR(C.mass[1], 0, 1e-15);
  EXPECT_NEAR(C.mass[2], 0.25, 1e-14);
  EXPECT_NEAR(C.mass[3], 0.4, 1e-14);
  EXPECT_NEAR(C.mass[4], 0.35, 1e-14);
}

/// Jacobian of the cell masses w.r.t. the weights, from the facets, against central
/// differences: ∂μ_i/∂w_j = −facet_ij / (2|y_i − y_j|) for j ≠ i, ∂μ_i/∂w_i = −Σ_j of those.
void check_hessian(const PlanarDomain& dom, const Points2& y, const VectorXd& w, double tol) {
  const PowerCells C = compute_power_cells(dom, y, w);
  const Index n = y.rows();
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  for (Index i = 0; i < n; ++i)
    for (Index k = C.diagram.offsets[i]; k < C.diagram.offsets[i + 1]; ++k) {
      const Index j = C.diagram.neighbors[k];
      const double v = C.facet[k] / (2 * (y.row(i) - y.row(j)).norm());
      H(i, j) = -v;
      H(i, i) += v;
    }
  const double h = 1e-6;
  double worst = 0, scale = H.cwiseAbs().maxCoeff();
  for (Index j = 0; j < n; ++j) {
    VectorXd wp = w, wm = w;
    wp[j] += h;
    wm[j] -= h;
    const VectorXd fd = (compute_power_cells(dom, y, wp).mass - compute_power_cells(dom, y, wm).mass) / (2 * h);
    worst = std::max(worst, (fd - H.col(j)).cwiseAbs().maxCoeff());
  }
  std::printf("hessian check: max |H - FD| = %.3g, max |H| = %.3g\n", worst, scale);
  EXPECT_GT(scale, 0.1);
  EXPECT_LT(worst, tol * scale) << "max |H − FD| = " << worst << ", max |H| = " << scale;
}

TEST(PowerCells, HessianMatchesFiniteDifferencesDisk) {
  std::mt19937 rng(5);
  const Points2 y = test::random_in_disk(25, rng, 1.1);
  std::uniform_real_distribution<double> W(-0.02, 0.02);
  VectorXd w(25);
  for (auto& v : w) v = W(rng);
  check_hessian(PlanarDomain::disk(), y, w, 1e-6);
}

TEST(PowerCells, HessianMatchesFiniteDifferencesPolygon) {
  std::mt19937 rng(6);
  Points2 hex(6, 2);
  for (int k = 0; k < 6; ++k) hex.row(k) << std::cos(k * M_PI / 3), std::sin(k * M_PI / 3);
  const Points2 y = test::random_in_disk(25, rng, 0.9);
  std::uniform_real_distribution<double> W(-0.02, 0.02);
  VectorXd w(25);
  for (auto& v : w) v = W(rng);
  check_hessian(PlanarDomain::convex_polygon(hex, 3.0), y, w, 1e-6);
}

TEST(PowerCells, HessianMatchesFiniteDifferencesTriangulated) {
  const int k = 10;
  auto keep = [](int i, int j) { return !(i >= 3 && i < 6 && j >= 3 && j < 7); };
  auto rho = [](int i, int j, int t) { return 0.5 + ((i + 2 * j + t) % 4); };
  const PlanarDomain dom = test::grid_domain(k, keep, rho);
  std::mt19937 rng(8);
  const Points2 y = test::random_points(25, rng, 0.05, 0.95);
  std::uniform_real_distribution<double> W(-0.005, 0.005);
  VectorXd w(25);
  for (auto& v : w) v = W(rng);
  check_hessian(dom, y, w, 1e-6);
}

}  // namespace
}  // namespace brenier
