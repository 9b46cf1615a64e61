// Tests of `brenier volume` (run when the CLI is built).
// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "brenier/check/self_intersections.h"
#include "brenier/io/mesh_io.h"
#include "brenier/mesh/generators.h"
#include "brenier/metrics/volume_distortion.h"
#include "brenier/volume/boundary_map.h"
#include "brenier/volume/tetrahedralize.h"
#include "test_support.h"

namespace brenier {
namespace test {
SurfaceMesh folded_sphere(Index* moved, double push, Index subdivisions);  // test_volume.cpp
}  // namespace test
namespace {

#ifdef BRENIER_EXE
// A fold of folded_sphere (s = 4) that the default self-intersection repair undoes.
constexpr double kRepairablePush = 1.2;

TEST(VolumeCli, TetMeshToCubeKeepsVerticesAndTets) {
  test::TempDir tmp;
  const TetMesh in = make_tet_ball({3, 1.0});
  write_tet_mesh(tmp / "ball.mesh", in);
  const auto r = test::run_brenier("--quiet volume '" + (tmp / "ball.mesh").string() +
                                   "' --method acap --codomain cube -o '" +
                                   (tmp / "out.mesh").string() + "' --report '" +
                                   (tmp / "r.json").string() + "' --cut '" +
                                   (tmp / "cut.png").string() + "' --histogram '" +
                                   (tmp / "h.png").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const TetMesh out = read_tet_mesh(tmp / "out.mesh");
  ASSERT_EQ(out.V.rows(), in.V.rows());
  EXPECT_EQ(out.T, in.T);
  for (Index v : tet_boundary_vertices(in))
    EXPECT_NEAR(out.V.row(v).cwiseAbs().maxCoeff(), 1.0, 1e-15);
  std::ifstream js(tmp / "r.json");
  const nlohmann::json j = nlohmann::json::parse(js);
  EXPECT_EQ(j["method"], "acap");
  EXPECT_EQ(j["codomain"], "cube");
  EXPECT_LT(j["metrics"]["e_angle"]["raw"].get<double>(),
            j["harmonic_metrics"]["e_angle"]["raw"].get<double>());
  EXPECT_TRUE(std::filesystem::file_size(tmp / "cut.png") > 100);
  EXPECT_TRUE(std::filesystem::file_size(tmp / "h.png") > 100);
}

TEST(VolumeCli, SurfaceInputIsTetrahedralized) {
  if (!tetgen_available()) GTEST_SKIP() << "tetgen not installed";
  test::TempDir tmp;
  SurfaceMesh s = make_icosphere({2, 1.0});
  for (Index i = 0; i < s.V.rows(); ++i) s.V(i, 1) *= 0.6;
  write_surface_mesh(tmp / "e.off", s);
  const auto r = test::run_brenier("--quiet volume '" + (tmp / "e.off").string() +
                                   "' --method harmonic --codomain ball -o '" +
                                   (tmp / "out.mesh").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const TetMesh out = read_tet_mesh(tmp / "out.mesh");
  ASSERT_GT(out.V.rows(), 0);
  // Surface vertices first: they are the boundary and land on the unit sphere.
  for (Index i = 0; i < s.V.rows(); ++i) EXPECT_NEAR(out.V.row(i).norm(), 1.0, 1e-12);
  const auto bad = test::run_brenier("--quiet volume '" + (tmp / "e.off").string() +
                                     "' --codomain polycube -o '" + (tmp / "x.mesh").string() +
                                     "'");
  EXPECT_NE(bad.exit_code, 0);
}
TEST(VolumeCli, NoRepairRefusesASelfIntersectingSurface) {
  if (!tetgen_available()) GTEST_SKIP() << "tetgen not installed";
  test::TempDir tmp;
  const SurfaceMesh s = test::folded_sphere(nullptr, kRepairablePush, 4);
  ASSERT_GT(find_self_intersections(s).intersecting_pairs, 0);
  write_surface_mesh(tmp / "f.off", s);
  const std::string base = "--quiet volume '" + (tmp / "f.off").string() +
                           "' --method harmonic --codomain ball -o '" +
                           (tmp / "out.mesh").string() + "' --report '" +
                           (tmp / "r.json").string() + "'";
  const auto ok = test::run_brenier(base);
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  std::ifstream js(tmp / "r.json");
  const nlohmann::json j = nlohmann::json::parse(js);
  const auto& rep = j["tetrahedralization"]["self_intersection_repair"];
  EXPECT_TRUE(rep["enabled"].get<bool>());
  EXPECT_GT(rep["initial_pairs"].get<long long>(), 0);
  EXPECT_EQ(rep["final_pairs"].get<long long>(), 0);
  EXPECT_GT(rep["moved_vertices"].get<long long>(), 0);
  const auto no = test::run_brenier(base + " --no-repair");
  EXPECT_EQ(no.exit_code, 2) << no.err;
  EXPECT_NE(no.err.find("self-intersects"), std::string::npos) << no.err;
}

TEST(VolumeCli, TrimFractionSetsTheTrimmedEnergies) {
  test::TempDir tmp;
  const TetMesh in = make_tet_ball({3, 1.0});
  write_tet_mesh(tmp / "ball.mesh", in);
  const std::string base = "--quiet volume '" + (tmp / "ball.mesh").string() +
                           "' --method acap --codomain cube -o '" + (tmp / "out.mesh").string() +
                           "' --report '" + (tmp / "r.json").string() + "'";
  const auto r = test::run_brenier(base + " --trim-fraction 0.05");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream js(tmp / "r.json");
  const nlohmann::json j = nlohmann::json::parse(js);
  // The report's trimmed means are those of the written image at that fraction.
  const TetMesh out = read_tet_mesh(tmp / "out.mesh");
  VolumeMetricsOptions mo;
  mo.trim_volume_fraction = 0.05;
  const VolumeMapMetrics q = volume_map_metrics(in.V, in.T, out.V, mo);
  for (const char* e : {"e_angle", "e_volume"}) {
    const auto& t = j["metrics"][e]["trimmed"];
    EXPECT_EQ(t["volume_fraction"].get<double>(), 0.05);
    EXPECT_GT(t["dropped_tets"].get<long long>(), 0) << e;
    EXPECT_LE(t["dropped_volume_fraction"].get<double>(), 0.05) << e;
  }
  EXPECT_NEAR(j["metrics"]["e_angle"]["trimmed"]["mean"].get<double>(), q.e_angle_trimmed, 1e-9);
  EXPECT_NEAR(j["metrics"]["e_volume"]["trimmed"]["mean"].get<double>(), q.e_volume_trimmed,
              1e-9);
  EXPECT_LT(q.e_angle_trimmed, q.e_angle);
  for (const char* bad : {"-0.1", "0.7", "abc"}) {
    const auto b = test::run_brenier(base + " --trim-fraction " + bad);
    EXPECT_EQ(b.exit_code, 1) << bad;
    EXPECT_NE(b.err.find("trim-fraction"), std::string::npos) << b.err;
  }
}
#endif

}  // namespace
}  // namespace brenier
