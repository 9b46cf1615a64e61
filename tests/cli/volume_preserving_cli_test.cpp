// End-to-end tests of `brenier volume --method volume-preserving`: the output tet mesh read
// back and its volumes recomputed, importance shares, morph frames, refusals.
// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>

#include "brenier/geometry/areas_volumes.h"
#include "brenier/io/mesh_io.h"
#include "brenier/mesh/generators.h"
#include "brenier/mesh/topology.h"
#include "test_support.h"

namespace brenier {
namespace {

#ifdef BRENIER_EXE
std::string q(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

TEST(VolumePreservingCli, RoundTripWithImportanceAndMorph) {
  test::TempDir tmp;
  TetMesh in = make_tet_cube({5, 1.0, 0.05, 3});
  in.V.col(2) *= 2.0;  // a 1 × 1 × 2 box
  write_tet_mesh(tmp / "box.mesh", in);
  test::write_text(tmp / "imp.txt", "# the top half, 4x\nbox -1 -1 1.0 2 2 3 4\n");
  const auto r = test::run_brenier("--quiet volume " + q(tmp / "box.mesh") +
                                   " --method volume-preserving --codomain ball -o " +
                                   q(tmp / "out.mesh") + " --report " + q(tmp / "r.json") +
                                   " --importance " + q(tmp / "imp.txt") + " --morph 3");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const TetMesh out = read_tet_mesh(tmp / "out.mesh");
  ASSERT_EQ(out.V.rows(), in.V.rows());
  ASSERT_EQ(out.T, in.T);
  // Recompute: orientation as in the source, volumes, the region's share.
  const VectorXd v0 = tet_signed_volumes(in.V, in.T), v1 = tet_signed_volumes(out.V, out.T);
  double total = 0, top = 0, top0 = 0, total0 = 0;
  Index inverted = 0;
  for (Index t = 0; t < in.T.rows(); ++t) {
    const double s = v0[t] > 0 ? 1 : -1;
    if (!(s * v1[t] > 0)) ++inverted;
    total += s * v1[t], total0 += std::abs(v0[t]);
    const double cz = (in.V(in.T(t, 0), 2) + in.V(in.T(t, 1), 2) + in.V(in.T(t, 2), 2) +
                       in.V(in.T(t, 3), 2)) / 4;
    if (cz >= 1.0) top += s * v1[t], top0 += std::abs(v0[t]);
  }
  EXPECT_EQ(inverted, 0);
  const double ball = 4.0 / 3.0 * std::numbers::pi;
  EXPECT_GT(total, 0.9 * ball);
  EXPECT_LT(total, ball);
  const double s0 = top0 / total0, want = 4 * s0 / (4 * s0 + 1 - s0);
  EXPECT_NEAR((top / total) / want, 1.0, 0.02) << "input share " << s0;
  // Boundary on the unit sphere.
  std::vector<Index> bnd;
  (void)boundary_surface(out, &bnd);
  for (Index b : bnd) EXPECT_NEAR(out.V.row(b).norm(), 1.0, 1e-14);

  std::ifstream js(tmp / "r.json");
  const nlohmann::json j = nlohmann::json::parse(js);
  EXPECT_EQ(j["method"], "volume-preserving");
  EXPECT_EQ(j["codomain"], "ball");
  const auto& vp = j["volume_preserving"];
  EXPECT_LE(vp["ot"]["max_relative_error"].get<double>(), 1e-6);
  EXPECT_GE(vp["ot"]["continuation_stages"].get<int>(), 0);  // reported (0: direct Newton)
  EXPECT_TRUE(vp["importance"].get<bool>());
  // The reported shares per importance weight, against the recomputed ones.
  ASSERT_EQ(vp["importance_shares"].size(), 2u);
  const auto& g4 = vp["importance_shares"][1];
  EXPECT_EQ(g4["weight_min"].get<double>(), 4.0);
  EXPECT_NEAR(g4["wanted_share"].get<double>(), want, 1e-9);
  EXPECT_NEAR(g4["achieved_share"].get<double>(), top / total, 1e-9);
  EXPECT_EQ(vp["inverted_tets"].get<Index>(), 0);
  EXPECT_NEAR(vp["image_volume"].get<double>(), total, 1e-9);
  EXPECT_LT(vp["log_volume"]["final"]["mean"].get<double>(),
            vp["log_volume"]["harmonic"]["mean"].get<double>());
  EXPECT_EQ(j["morph"]["frames"], 3);
  for (const char* f : {"out_000.mesh", "out_001.mesh", "out_002.mesh", "out_000.png",
                        "out_002.png"})
    EXPECT_TRUE(std::filesystem::exists(tmp / f)) << f;
  // The last frame is the image itself, the first the solid scaled to the ball's volume.
  EXPECT_EQ(read_tet_mesh(tmp / "out_002.mesh").V, out.V);
  EXPECT_NEAR(tet_volumes(read_tet_mesh(tmp / "out_000.mesh").V, in.T).sum(), ball, 1e-9);
}

TEST(VolumePreservingCli, MorphBetweenTwoSolidsThroughTheBall) {
  test::TempDir tmp;
  TetMesh a = make_tet_cube({3, 1.0, 0.05, 5});
  TetMesh b = a;
  b.V.col(0) *= 2.5;  // the same tets, a longer box
  write_tet_mesh(tmp / "a.mesh", a);
  write_tet_mesh(tmp / "b.mesh", b);
  const auto r = test::run_brenier("--quiet volume " + q(tmp / "a.mesh") +
                                   " --method volume-preserving -o " + q(tmp / "m.mesh") +
                                   " --report " + q(tmp / "r.json") + " --morph 7 --morph-to " +
                                   q(tmp / "b.mesh"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const double ball = 4.0 / 3.0 * std::numbers::pi;
  // Keys A, image(A), image(B), B at frames 0, 2, 4, 6: the ends are the solids scaled to
  // the ball's volume, the middle frames the two ball images (boundary on the unit sphere).
  const TetMesh f0 = read_tet_mesh(tmp / "m_000.mesh"), f6 = read_tet_mesh(tmp / "m_006.mesh");
  EXPECT_EQ(f0.T, a.T);
  EXPECT_NEAR(tet_volumes(f0.V, a.T).sum(), ball, 1e-9);
  EXPECT_NEAR(tet_volumes(f6.V, a.T).sum(), ball, 1e-9);
  // f6 is B up to translation and scale: its x extent over its y extent is B's.
  const auto extent = [](const Points3& X, int c) { return X.col(c).maxCoeff() - X.col(c).minCoeff(); };
  EXPECT_NEAR(extent(f6.V, 0) / extent(f6.V, 1), 2.5, 1e-9);
  EXPECT_EQ(read_tet_mesh(tmp / "m_002.mesh").V, read_tet_mesh(tmp / "m.mesh").V);
  std::vector<Index> bnd;
  (void)boundary_surface(a, &bnd);
  const TetMesh f4 = read_tet_mesh(tmp / "m_004.mesh");
  for (Index v : bnd) EXPECT_NEAR(f4.V.row(v).norm(), 1.0, 1e-14);
  EXPECT_GT(tet_signed_volumes(f4.V, a.T).minCoeff(), 0);  // B's image has no inverted tet
  const TetMesh f3 = read_tet_mesh(tmp / "m_003.mesh");
  EXPECT_LT((f3.V - 0.5 * (read_tet_mesh(tmp / "m_002.mesh").V + f4.V)).cwiseAbs().maxCoeff(), 1e-12);
  std::ifstream js(tmp / "r.json");
  const nlohmann::json j = nlohmann::json::parse(js);
  EXPECT_EQ(j["morph"]["keys"], 4);
  EXPECT_EQ(j["morph"]["to_inverted_tets"], 0);
  // Refusals: a solid with other tets, or --morph-to without --morph.
  TetMesh c = make_tet_cube({2, 1.0, 0.0, 1});
  write_tet_mesh(tmp / "c.mesh", c);
  auto bad = test::run_brenier("volume " + q(tmp / "a.mesh") + " --method volume-preserving -o " +
                               q(tmp / "x.mesh") + " --morph 3 --morph-to " + q(tmp / "c.mesh"));
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("tets differ"), std::string::npos) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(tmp / "x.mesh"));
  bad = test::run_brenier("volume " + q(tmp / "a.mesh") + " --method volume-preserving -o " +
                          q(tmp / "x.mesh") + " --morph-to " + q(tmp / "b.mesh"));
  EXPECT_EQ(bad.exit_code, 2);
}

TEST(VolumePreservingCli, Refusals) {
  test::TempDir tmp;
  write_tet_mesh(tmp / "b.mesh", make_tet_ball({2, 1.0}));
  const std::string base = "volume " + q(tmp / "b.mesh") + " -o " + q(tmp / "o.mesh");
  auto r = test::run_brenier(base + " --method volume-preserving --codomain cube");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("ball"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(tmp / "o.mesh"));
  test::write_text(tmp / "imp.txt", "sphere 0 0 0 0.5 2\n");
  r = test::run_brenier(base + " --method acap --importance " + q(tmp / "imp.txt"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("volume-preserving"), std::string::npos) << r.err;
  test::write_text(tmp / "bad.txt", "cylinder 0 0 0 1 2\n");
  r = test::run_brenier(base + " --method volume-preserving --importance " + q(tmp / "bad.txt"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("bad.txt:1"), std::string::npos) << r.err;
  r = test::run_brenier(base + " --method volume-conserving");
  EXPECT_EQ(r.exit_code, 1);
}
#endif

}  // namespace
}  // namespace brenier
