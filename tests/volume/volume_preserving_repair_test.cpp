// Tests of the repair of inverted tets in the volume-preserving map: a generated ball whose OT
// centroid map inverts tets, repaired to none, recounted from the written .mesh positions.
// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include <cmath>
#include <array>
#include <fstream>
#include <map>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <numbers>

#include "brenier/geometry/areas_volumes.h"
#include "brenier/io/mesh_io.h"
#include "brenier/mesh/generators.h"
#include "brenier/mesh/topology.h"
#include "brenier/volume/volume_importance.h"
#include "brenier/volume/volume_preserving.h"
#include "test_support.h"

namespace brenier {
namespace {

constexpr double kBall = 4.0 / 3.0 * std::numbers::pi;

// The magnified region: a small sphere of the ball near its boundary. The OT cells of its
// crowded targets push the centroids of the vertices around it across each other: with three
// mass corrections the kept OT map (lowest logV) inverts tets (with one, or none, it does not).
constexpr double kRegionX = 0.55, kRegionR = 0.35, kFactor = 16;

/// Boundary faces of X folded over on the sphere (det[a, b, c] ≤ 0 for the face's outward
/// order in the source V), counted from scratch.
Index recount_folded_boundary_faces(const Points3& V, const Tetrahedra& T, const Points3& X) {
  std::map<std::array<Index, 3>, std::pair<std::array<Index, 3>, int>> faces;
  for (Index t = 0; t < T.rows(); ++t)
    for (int k = 0; k < 4; ++k) {
      std::array<Index, 3> f;
      for (int j = 0, r = 0; j < 4; ++j)
        if (j != k) f[r++] = T(t, j);
      // Outward order in V: the opposite vertex lies on the negative side.
      const Vector3d a = V.row(f[0]), b = V.row(f[1]), c = V.row(f[2]), d = V.row(T(t, k));
      if ((b - a).cross(c - a).dot(d - a) > 0) std::swap(f[1], f[2]);
      std::array<Index, 3> key = f;
      std::sort(key.begin(), key.end());
      auto& e = faces[key];
      e.first = f;
      ++e.second;
    }
  Index k = 0;
  for (const auto& [key, e] : faces) {
    if (e.second != 1) continue;
    const Vector3d a = X.row(e.first[0]), b = X.row(e.first[1]), c = X.row(e.first[2]);
    if (!(a.dot(b.cross(c)) > 0)) ++k;
  }
  return k;
}

/// Inverted tets of X (T positively oriented against the source V), counted from scratch.
Index recount_inverted(const Points3& V, const Tetrahedra& T, const Points3& X) {
  const VectorXd v0 = tet_signed_volumes(V, T), v1 = tet_signed_volumes(X, T);
  Index k = 0;
  for (Index t = 0; t < T.rows(); ++t)
    if (!((v0[t] > 0 ? 1.0 : -1.0) * v1[t] > 0)) ++k;
  return k;
}

/// Options whose OT map of make_tet_ball({4, 1}) inverts tets: the region magnified kFactor×,
/// three mass corrections (the region's tets returned in `region`).
VolumePreservingOptions inverting_options(const TetMesh& mesh, std::vector<Index>* region) {
  *region = tets_in_sphere(mesh.V, mesh.T, Vector3d(kRegionX, 0, 0), kRegionR);
  VolumePreservingOptions o;
  o.tet_importance = tet_importance_from_region(mesh.num_tets(), *region, kFactor);
  o.mass_corrections = 3;
  return o;
}

TEST(VolumePreservingRepair, OtInversionsRepairedWithBoundaryOnTheSphere) {
  const TetMesh mesh = make_tet_ball({4, 1.0});
  std::vector<Index> region;
  VolumePreservingOptions o = inverting_options(mesh, &region);
  ASSERT_FALSE(region.empty());
  const VolumePreservingResult r = volume_preserving_map(mesh, o);
  EXPECT_LE(r.ot_max_relative_error, 1e-6);
  // The OT map inverts tets (recounted from its positions), the repair removes all of them.
  const Index before = recount_inverted(mesh.V, mesh.T, r.image_ot);
  EXPECT_EQ(before, r.inverted_before_repair);
  ASSERT_GT(before, 0) << "the case no longer exercises the repair";
  EXPECT_EQ(recount_inverted(mesh.V, mesh.T, r.image), 0);
  EXPECT_EQ(r.inverted_tets, 0);
  EXPECT_EQ(r.inverted_boundary_tets, 0);
  // Injective on the boundary too: no boundary face folded over along the sphere.
  EXPECT_EQ(recount_folded_boundary_faces(mesh.V, mesh.T, r.image), 0);
  EXPECT_EQ(r.folded_boundary_faces, 0);
  std::vector<Index> bnd;
  (void)boundary_surface(mesh, &bnd);
  for (Index b : bnd) EXPECT_NEAR(r.image.row(b).norm(), 1.0, 1e-12);
  for (Index i = 0; i < r.image.rows(); ++i) EXPECT_LE(r.image.row(i).norm(), 1.0 + 1e-12);
  // The repaired map keeps the magnified share (share balancing runs after the repair).
  const double s = [&] {
    const VectorXd v = tet_volumes(mesh.V, mesh.T);
    double a = 0;
    for (Index t : region) a += v[t];
    return a / v.sum();
  }();
  const VectorXd v = tet_signed_volumes(r.image, mesh.T);
  double got = 0;
  for (Index t : region) got += v[t];
  got /= v.sum();
  EXPECT_NEAR(got / magnified_share(s, kFactor), 1.0, 0.02) << "input share " << s;
}

// Pass c alone (kernel moves off, polish off): the barrier untangling repairs every inverted
// tet of the OT map, with the boundary vertices sliding on S² (kept on it exactly) as with
// them fixed.
TEST(VolumePreservingRepair, BarrierAloneWithSlidingBoundary) {
  const TetMesh mesh = make_tet_ball({4, 1.0});
  std::vector<Index> region;
  VolumePreservingOptions o = inverting_options(mesh, &region);
  o.global_untangle = false;
  o.untangle_rounds = 0;
  o.polish_sweeps = 0;
  std::vector<Index> bnd;
  (void)boundary_surface(mesh, &bnd);
  for (bool slide : {false, true}) {
    o.untangle_slide_boundary = slide;
    const VolumePreservingResult r = volume_preserving_map(mesh, o);
    ASSERT_GT(recount_inverted(mesh.V, mesh.T, r.image_ot), 0);
    EXPECT_EQ(recount_inverted(mesh.V, mesh.T, r.image), 0) << "slide " << slide;
    EXPECT_EQ(r.untangle_sliding_vertices > 0, slide);
    EXPECT_GE(r.untangle_passes, 1);
    for (Index b : bnd) EXPECT_NEAR(r.image.row(b).norm(), 1.0, 1e-12);
    for (Index i = 0; i < r.image.rows(); ++i) EXPECT_LE(r.image.row(i).norm(), 1.0 + 1e-12);
  }
}

/// logV recomputed: mean over the tets of |log((v_t / Σv) / q_t)|, q_t = k_t V_t / Σ k V the
/// wanted shares of the input volumes V_t with importance k_t.
double recomputed_log_volume(const TetMesh& mesh, const VectorXd& importance, const Points3& X) {
  const VectorXd v0 = tet_volumes(mesh.V, mesh.T), v1 = tet_volumes(X, mesh.T);
  const VectorXd w = v0.cwiseProduct(importance);
  double s = 0;
  for (Index t = 0; t < mesh.num_tets(); ++t)
    s += std::abs(std::log((v1[t] / v1.sum()) / (w[t] / w.sum())));
  return s / static_cast<double>(mesh.num_tets());
}

// The whole-mesh stage alone (local passes and polish off): the foldover-free minimization
// over every vertex, boundary sliding on S², references scaled to the wanted volumes, leaves
// no inverted tet where the OT map had some, and its volumes are closer to the wanted shares
// than the OT map's (both recounted from the positions).
TEST(VolumePreservingRepair, WholeMeshStageAloneLeavesNoInvertedTet) {
  const TetMesh mesh = make_tet_ball({4, 1.0});
  std::vector<Index> region;
  VolumePreservingOptions o = inverting_options(mesh, &region);
  o.local_repair = false;
  o.polish_sweeps = 0;
  const VolumePreservingResult r = volume_preserving_map(mesh, o);
  ASSERT_GT(recount_inverted(mesh.V, mesh.T, r.image_ot), 0);
  EXPECT_EQ(recount_inverted(mesh.V, mesh.T, r.image), 0);
  EXPECT_EQ(r.inverted_tets, 0);
  EXPECT_EQ(r.global_untangle.inverted_after, 0);
  EXPECT_EQ(r.global_untangle.order_inverted_after, 0);
  EXPECT_EQ(recount_folded_boundary_faces(mesh.V, mesh.T, r.image), 0);
  EXPECT_EQ(r.untangle_moves, 0);  // the local passes did not run
  EXPECT_EQ(r.untangle_passes, 0);
  std::vector<Index> bnd;
  (void)boundary_surface(mesh, &bnd);
  for (Index b : bnd) EXPECT_NEAR(r.image.row(b).norm(), 1.0, 1e-12);
  for (Index i = 0; i < r.image.rows(); ++i) EXPECT_LE(r.image.row(i).norm(), 1.0 + 1e-12);
  const double log_ot = recomputed_log_volume(mesh, o.tet_importance, r.image_ot);
  const double log_final = recomputed_log_volume(mesh, o.tet_importance, r.image);
  EXPECT_NEAR(log_final, r.log_volume_final, 1e-9);
  EXPECT_LT(log_final, log_ot);
}

/// An ellipsoid (the ball stretched 6× along x) and options that magnify the region of the
/// ball k×.
struct StretchedBall {
  TetMesh mesh;
  VolumePreservingOptions options;
};
StretchedBall stretched_ball(double k) {
  StretchedBall c{make_tet_ball({4, 1.0}), {}};
  const std::vector<Index> region =
      tets_in_sphere(c.mesh.V, c.mesh.T, Vector3d(kRegionX, 0, 0), kRegionR);
  c.mesh.V.col(0) *= 6;
  c.options.tet_importance = tet_importance_from_region(c.mesh.num_tets(), region, k);
  return c;
}

// An ellipsoid (the ball stretched 6× along x, so its sphere map is conformal, not radial)
// with a region magnified 64×: the OT map folds boundary faces over along the sphere. In the
// whole-mesh stage alone (no region runs, no local passes), order elements of weight 1 on
// the sliding boundary unfold them all and leave no tet inverted; at the untangler's default
// weight (1e-2) their barrier is too weak and defects remain. Faces and tets recounted from
// the positions.
TEST(VolumePreservingRepair, OrderElementsUnfoldTheBoundaryInTheWholeMeshStage) {
  auto [mesh, o] = stretched_ball(64);
  o.local_repair = false;
  o.polish_sweeps = 0;
  o.global_untangle_rings = {};
  o.global_untangle_order_weight = 1.0;
  o.global_untangle_harmonic_start = -1;  // the stage from the OT map alone
  const VolumePreservingResult r = volume_preserving_map(mesh, o);
  ASSERT_GT(recount_folded_boundary_faces(mesh.V, mesh.T, r.image_ot), 0)
      << "the case no longer folds the boundary";
  ASSERT_GT(recount_inverted(mesh.V, mesh.T, r.image_ot), 0);
  EXPECT_EQ(recount_folded_boundary_faces(mesh.V, mesh.T, r.image), 0);
  EXPECT_EQ(recount_inverted(mesh.V, mesh.T, r.image), 0);
  EXPECT_EQ(r.folded_boundary_faces, 0);
  EXPECT_EQ(r.global_untangle.order_inverted_after, 0);
  EXPECT_EQ(r.global_untangle_region_runs, 0);
  EXPECT_EQ(r.untangle_moves, 0);

  o.global_untangle_order_weight = 1e-2;
  const VolumePreservingResult weak = volume_preserving_map(mesh, o);
  EXPECT_GT(recount_folded_boundary_faces(mesh.V, mesh.T, weak.image) +
                recount_inverted(mesh.V, mesh.T, weak.image),
            0);

  // Region runs on what stays folded, cut short (one ε-update each, one weight, so no rerun)
  // so that defects remain after the first run: 12 rings hold the whole of this small mesh,
  // so the 24-ring run (the same problem again) is not run.
  o.global_untangle_rings = {12, 24};
  o.global_untangle_region_outer = 1;
  o.boundary_order_weight = o.global_untangle_order_weight;
  const VolumePreservingResult ringed = volume_preserving_map(mesh, o);
  ASSERT_GT(recount_folded_boundary_faces(mesh.V, mesh.T, ringed.image) +
                recount_inverted(mesh.V, mesh.T, ringed.image),
            0)
      << "the 12-ring run repaired everything: the case no longer exercises the skip";
  EXPECT_EQ(ringed.global_untangle_region_runs, 1);
}

/// The map r.image of `mesh` recounted from its positions: no tet inverted, no boundary face
/// folded over on the sphere, the boundary on S² and every vertex in the closed ball.
void expect_fold_free_ball_map(const TetMesh& mesh, const VolumePreservingResult& r) {
  EXPECT_EQ(recount_inverted(mesh.V, mesh.T, r.image), 0);
  EXPECT_EQ(recount_folded_boundary_faces(mesh.V, mesh.T, r.image), 0);
  EXPECT_EQ(r.inverted_tets, 0);
  EXPECT_EQ(r.folded_boundary_faces, 0);
  std::vector<Index> bnd;
  (void)boundary_surface(mesh, &bnd);
  for (Index b : bnd) EXPECT_NEAR(r.image.row(b).norm(), 1.0, 1e-12);
  for (Index i = 0; i < r.image.rows(); ++i) EXPECT_LE(r.image.row(i).norm(), 1.0 + 1e-12);
}

// The whole-mesh stage alone at the weak order barrier: from the OT map it leaves defects;
// run from the harmonic image too, the repair goes on from that start, which leaves none.
// Defects recounted from the positions.
TEST(VolumePreservingRepair, WholeMeshStageGoesOnFromTheStartWithFewerDefects) {
  auto [mesh, o] = stretched_ball(64);
  o.local_repair = false;
  o.polish_sweeps = 0;
  o.global_untangle_rings = {};
  o.global_untangle_order_weight = 1e-2;
  o.global_untangle_harmonic_start = -1;
  const VolumePreservingResult from_ot = volume_preserving_map(mesh, o);
  const Index ot_defects = recount_inverted(mesh.V, mesh.T, from_ot.image) +
                           recount_folded_boundary_faces(mesh.V, mesh.T, from_ot.image);
  ASSERT_GT(ot_defects, 0) << "the case no longer leaves defects from the OT map";
  EXPECT_EQ(from_ot.repair_start, "ot");
  // The harmonic image of this ellipsoid inverts tets too: the start is not fold-free.
  ASSERT_GT(recount_inverted(mesh.V, mesh.T, from_ot.harmonic_image), 0);

  o.global_untangle_harmonic_start = 0;
  const VolumePreservingResult both = volume_preserving_map(mesh, o);
  EXPECT_EQ(both.repair_start, "harmonic image");
  expect_fold_free_ball_map(mesh, both);
  // The OT map itself is unchanged; the start only changes what the repair works on.
  EXPECT_EQ(both.image_ot, from_ot.image_ot);
}

// Without the whole-mesh stage, passes a–e leave boundary faces folded over on the sphere on
// the ellipsoid with a 256× region; step f (untangling against the image, then kernel moves)
// unfolds them and inverts no tet. Recounted from the positions.
TEST(VolumePreservingRepair, UntanglingAgainstTheImageRepairsWhatThePassesLeave) {
  auto [mesh, o] = stretched_ball(256);
  o.global_untangle = false;
  o.image_untangle = false;
  const VolumePreservingResult without = volume_preserving_map(mesh, o);
  ASSERT_GT(recount_inverted(mesh.V, mesh.T, without.image) +
                recount_folded_boundary_faces(mesh.V, mesh.T, without.image),
            0)
      << "passes a-e repair everything: the case no longer exercises step f";
  EXPECT_EQ(without.image_untangle_runs, 0);

  o.image_untangle = true;
  const VolumePreservingResult with = volume_preserving_map(mesh, o);
  expect_fold_free_ball_map(mesh, with);
  EXPECT_GE(with.image_untangle_kept, 1);
  EXPECT_LE(with.image_untangle_kept, with.image_untangle_runs);
}

// Share balancing stops where it cannot bring the shares closer: on the ellipsoid with a 64×
// region and no whole-mesh stage the polish cannot give the region its share, and scaled
// targets compounding round after round squeezed tets flat (logV 12.6, 8 tets inverted at
// rounding level). Now no tet is inverted and logV stays that of the plain polish.
TEST(VolumePreservingRepair, ShareBalancingStopsWhereItCannotHelp) {
  auto [mesh, o] = stretched_ball(64);
  o.global_untangle = false;
  o.share_rounds = 0;
  const VolumePreservingResult plain = volume_preserving_map(mesh, o);
  o.share_rounds = 12;
  const VolumePreservingResult balanced = volume_preserving_map(mesh, o);
  EXPECT_EQ(recount_inverted(mesh.V, mesh.T, balanced.image), 0);
  EXPECT_LE(recomputed_log_volume(mesh, o.tet_importance, balanced.image),
            recomputed_log_volume(mesh, o.tet_importance, plain.image) + 1e-9);
  EXPECT_LT(balanced.share_rounds, 12);
}

#ifdef BRENIER_EXE
TEST(VolumePreservingRepair, CliOutputMeshHasNoInvertedTet) {
  test::TempDir tmp;
  const TetMesh in = make_tet_ball({4, 1.0});
  write_tet_mesh(tmp / "ball.mesh", in);
  test::write_text(tmp / "imp.txt", "sphere " + std::to_string(kRegionX) + " 0 0 " +
                                        std::to_string(kRegionR) + " " +
                                        std::to_string(kFactor) + "\n");
  const auto r = test::run_brenier("--quiet volume '" + (tmp / "ball.mesh").string() +
                                   "' --method volume-preserving --codomain ball -o '" +
                                   (tmp / "out.mesh").string() + "' --importance '" +
                                   (tmp / "imp.txt").string() +
                                   "' --mass-corrections 3 --report '" +
                                   (tmp / "r.json").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const TetMesh out = read_tet_mesh(tmp / "out.mesh");
  ASSERT_EQ(out.T, in.T);
  EXPECT_EQ(recount_inverted(in.V, in.T, out.V), 0);
  std::vector<Index> bnd;
  (void)boundary_surface(out, &bnd);
  ASSERT_FALSE(bnd.empty());
  for (Index b : bnd) EXPECT_NEAR(out.V.row(b).norm(), 1.0, 1e-12);
  const VectorXd v = tet_volumes(out.V, out.T);
  EXPECT_GT(v.sum(), 0.9 * kBall);
  std::ifstream js(tmp / "r.json");
  const nlohmann::json j = nlohmann::json::parse(js);
  const auto& vp = j["volume_preserving"];
  EXPECT_GT(vp["inverted_before_repair"].get<Index>(), 0);
  EXPECT_EQ(vp["inverted_tets"].get<Index>(), 0);
  EXPECT_EQ(j["metrics"]["inverted_tets"].get<Index>(), 0);
}
#endif

}  // namespace
}  // namespace brenier
