// Tests of `brenier ot`: output columns and order, accuracy recomputed from the file, the
// sphere variants (uniform and per-face density on a spherical mesh), and bad input reported with file and line.
// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <sstream>
#include <vector>

#include "brenier/ot/semi_discrete_ot.h"
#include "ot_test_helpers.h"
#include "test_support.h"

#ifdef BRENIER_EXE
namespace brenier::test {
namespace {

std::vector<std::vector<double>> read_csv(const fs::path& p, std::string& header) {
  std::istringstream in(read_text(p));
  std::getline(in, header);
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<double> r;
    std::stringstream ss(line);
    std::string f;
    while (std::getline(ss, f, ',')) r.push_back(std::stod(f));
    rows.push_back(r);
  }
  return rows;
}

TEST(OtCli, DiskOutputInInputOrderWithAccurateAreas) {
  TempDir tmp;
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> U(-1, 1), M(0.5, 2);
  std::ostringstream pts;
  pts << "x,y,mass\n";
  std::vector<std::array<double, 3>> in;
  while (in.size() < 300) {
    const double x = U(rng), y = U(rng);
    if (x * x + y * y >= 1) continue;
    in.push_back({x, y, M(rng)});
    pts.precision(17);
    pts << x << ',' << y << ',' << in.back()[2] << '\n';
  }
  write_text(tmp / "pts.csv", pts.str());
  const auto r = run_brenier("ot --points '" + (tmp / "pts.csv").string() +
                             "' --domain disk -o '" + (tmp / "out.csv").string() +
                             "' --tol 1e-9 --report '" + (tmp / "r.json").string() +
                             "' --weights-low '" + (tmp / "low.txt").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::string header;
  const auto rows = read_csv(tmp / "out.csv", header);
  EXPECT_EQ(header, "x,y,mass,weight,area,cx,cy");
  ASSERT_EQ(rows.size(), in.size());
  double total = 0, area = 0;
  for (const auto& t : in) total += t[2];
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i][0], in[i][0]);
    EXPECT_EQ(rows[i][1], in[i][1]);
    const double target = in[i][2] * M_PI / total;
    EXPECT_LE(std::abs(rows[i][4] - target) / target, 1e-9);
    EXPECT_LE(rows[i][5] * rows[i][5] + rows[i][6] * rows[i][6], 1.0);
    area += rows[i][4];
  }
  EXPECT_NEAR(area, M_PI, 1e-12 * M_PI);
  EXPECT_NE(read_text(tmp / "r.json").find("\"iterations\""), std::string::npos);
  // Weights are written with 17 significant digits: they read back as the library's doubles,
  // and --weights-low holds the low-order parts.
  Points2 y(in.size(), 2);
  VectorXd nu(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    y.row(i) << in[i][0], in[i][1];
    nu[i] = in[i][2];
  }
  SemiDiscreteOtOptions o;
  o.tolerance = 1e-9;
  const auto R = solve_semi_discrete_ot(PlanarDomain::disk(), y, nu, o);
  ASSERT_TRUE(R.status.ok);
  std::istringstream low(read_text(tmp / "low.txt"));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i][3], R.weights[i]) << "row " << i;
    double l = NAN;
    ASSERT_TRUE(low >> l);
    EXPECT_EQ(l, R.weights_low[i]);
    EXPECT_LE(std::abs(l), std::abs(R.weights[i]) * 1.2e-16 + 1e-300);
  }
}

TEST(OtCli, SphereColumns) {
  TempDir tmp;
  std::mt19937 rng(2);
  std::normal_distribution<double> N(0, 1);
  std::ostringstream pts;
  pts.precision(17);
  pts << "x,y,z,mass\n";
  for (int i = 0; i < 200; ++i) {
    double v[3] = {N(rng), N(rng), N(rng)};
    const double l = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    pts << v[0] / l << ',' << v[1] / l << ',' << v[2] / l << ',' << 1 + (i % 3) << '\n';
  }
  write_text(tmp / "s.csv", pts.str());
  const auto r = run_brenier("ot --points '" + (tmp / "s.csv").string() +
                             "' --domain sphere -o '" + (tmp / "o.csv").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::string header;
  const auto rows = read_csv(tmp / "o.csv", header);
  EXPECT_EQ(header, "x,y,z,mass,weight,area,cx,cy,cz");
  double area = 0;
  for (const auto& row : rows) area += row[5];
  EXPECT_NEAR(area, 4 * M_PI, 1e-11);
}

TEST(OtCli, SphereMeshWithFaceDensity) {
  TempDir tmp;
  Points3 V;
  Triangles F;
  octasphere(2, V, F);
  std::ostringstream off, dens;
  off.precision(17);
  off << "OFF\n" << V.rows() << ' ' << F.rows() << " 0\n";
  for (Index i = 0; i < V.rows(); ++i) off << V(i, 0) << ' ' << V(i, 1) << ' ' << V(i, 2) << '\n';
  for (Index t = 0; t < F.rows(); ++t) off << "3 " << F(t, 0) << ' ' << F(t, 1) << ' ' << F(t, 2) << '\n';
  const VectorXd rho = hemisphere_density(V, F, 4, 1);
  for (double r : rho) dens << r << '\n';
  write_text(tmp / "s.off", off.str());
  write_text(tmp / "d.txt", dens.str());
  std::mt19937 rng(3);
  std::normal_distribution<double> N(0, 1);
  std::ostringstream pts;
  pts.precision(17);
  pts << "x,y,z,mass\n";
  std::vector<double> mass;
  for (int i = 0; i < 100; ++i) {
    double v[3] = {N(rng), N(rng), N(rng)};
    const double l = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    mass.push_back(1 + (i % 2));
    pts << v[0] / l << ',' << v[1] / l << ',' << v[2] / l << ',' << mass.back() << '\n';
  }
  write_text(tmp / "p.csv", pts.str());
  const auto r = run_brenier("ot --points '" + (tmp / "p.csv").string() +
                             "' --domain sphere-mesh '" + (tmp / "s.off").string() +
                             "' --density '" + (tmp / "d.txt").string() + "' --tol 1e-9 -o '" +
                             (tmp / "o.csv").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::string header;
  const auto rows = read_csv(tmp / "o.csv", header);
  EXPECT_EQ(header, "x,y,z,mass,weight,area,cx,cy,cz");
  ASSERT_EQ(rows.size(), 100u);
  const double total = 150, measure = 10 * M_PI;  // 4 × 2π + 1 × 2π
  double sum = 0;
  for (int i = 0; i < 100; ++i) {
    const double target = mass[i] * measure / total;
    EXPECT_LE(std::abs(rows[i][5] - target) / target, 1e-9);
    sum += rows[i][5];
  }
  EXPECT_NEAR(sum, measure, 1e-11 * measure);
  // a density file of the wrong length is refused, naming the file
  write_text(tmp / "short.txt", "1\n2\n");
  const auto bad = run_brenier("ot --points '" + (tmp / "p.csv").string() +
                               "' --domain sphere-mesh '" + (tmp / "s.off").string() +
                               "' --density '" + (tmp / "short.txt").string() + "' -o '" +
                               (tmp / "o2.csv").string() + "'");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("short.txt"), std::string::npos) << bad.err;
}

TEST(OtCli, BadInputNamesFileAndLine) {
  TempDir tmp;
  write_text(tmp / "bad.csv", "x,y,mass\n0,0,1\n0.5,zz,1\n");
  auto r = run_brenier("ot --points '" + (tmp / "bad.csv").string() + "' --domain disk -o '" +
                       (tmp / "o.csv").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("bad.csv:3"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(tmp / "o.csv"));
  write_text(tmp / "neg.csv", "0,0,1\n0.5,0.2,-3\n");
  r = run_brenier("ot --points '" + (tmp / "neg.csv").string() + "' --domain square -o '" +
                  (tmp / "o.csv").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("neg.csv:2"), std::string::npos) << r.err;
  r = run_brenier("ot --points '" + (tmp / "none.csv").string() + "' --domain disk -o '" +
                  (tmp / "o.csv").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("none.csv"), std::string::npos);
  write_text(tmp / "dup.csv", "0.1,0.1,1\n0.1,0.1,2\n");
  r = run_brenier("ot --points '" + (tmp / "dup.csv").string() + "' --domain disk -o '" +
                  (tmp / "o.csv").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("coincide"), std::string::npos);
}

}  // namespace
}  // namespace brenier::test
#endif
