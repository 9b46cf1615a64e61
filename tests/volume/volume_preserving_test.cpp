// Tests of the volume-preserving map onto the ball (harmonic + 3D OT + repair + polish), tet
// importance regions and files, and morph sequences: volumes recomputed from the images.
// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "brenier/core/error.h"
#include "brenier/geometry/areas_volumes.h"
#include "brenier/io/mesh_io.h"
#include "brenier/mesh/generators.h"
#include "brenier/mesh/topology.h"
#include "brenier/render/image.h"
#include "brenier/volume/morph.h"
#include "brenier/volume/volume_importance.h"
#include "brenier/volume/volume_preserving.h"
#include "test_support.h"

namespace brenier {
namespace {

constexpr double kBall = 4.0 / 3.0 * std::numbers::pi;

/// A non-ball solid: the cube stretched 3× along x, interior jittered.
TetMesh stretched_cube(Index cells = 6) {
  TetMesh m = make_tet_cube({cells, 1.0, 0.05, 7});
  m.V.col(0) *= 3.0;
  return m;
}

/// Volume enclosed by the boundary surface of (X, T) (divergence theorem over the faces used
/// by one tet, oriented outward for positive tets).
double enclosed_volume(const Points3& X, const Tetrahedra& T) {
  const SurfaceMesh s = boundary_surface(TetMesh{X, T});
  double v = 0;
  for (Index f = 0; f < s.F.rows(); ++f) {
    const Vector3d a = s.V.row(s.F(f, 0)), b = s.V.row(s.F(f, 1)), c = s.V.row(s.F(f, 2));
    v += a.dot(b.cross(c)) / 6;
  }
  return v;
}

/// Mean |log normalized volume ratio| recomputed from scratch.
double log_v(const Points3& V, const Tetrahedra& T, const Points3& X) {
  const VectorXd a = tet_volumes(V, T), b = tet_volumes(X, T);
  double s = 0;
  for (Index t = 0; t < T.rows(); ++t) s += std::abs(std::log((b[t] / b.sum()) / (a[t] / a.sum())));
  return s / T.rows();
}

double region_share(const Points3& X, const Tetrahedra& T, const std::vector<Index>& region) {
  const VectorXd v = tet_signed_volumes(X, T);
  double r = 0;
  for (Index t : region) r += v[t];
  return r / v.sum();
}

TEST(VolumePreserving, BallStaysBallAndFillsIt) {
  const TetMesh mesh = make_tet_ball({4, 1.0});
  const VolumePreservingResult r = volume_preserving_map(mesh);
  ASSERT_EQ(r.image.rows(), mesh.V.rows());
  EXPECT_LE(r.ot_max_relative_error, 1e-6);
  EXPECT_EQ(r.inverted_tets, 0);
  const VectorXd v = tet_signed_volumes(r.image, mesh.T);
  EXPECT_GT(v.minCoeff(), 0);
  // The tets tile the inscribed polyhedron of the boundary: Σ v = enclosed volume to rounding,
  // and that is the ball's volume up to the polyhedral deficit of the source mesh.
  EXPECT_NEAR(v.sum(), enclosed_volume(r.image, mesh.T), 1e-12 * kBall);
  EXPECT_NEAR(v.sum() / tet_volumes(mesh.V, mesh.T).sum(), 1.0, 1e-2);
  EXPECT_GT(v.sum(), 0.9 * kBall);
  for (Index b : r.boundary.vertices) EXPECT_NEAR(r.image.row(b).norm(), 1.0, 1e-14);
  EXPECT_NEAR(r.image_volume, v.sum(), 1e-12);
  EXPECT_NEAR(r.log_volume_final, log_v(mesh.V, mesh.T, r.image), 1e-12);
  EXPECT_LT(r.log_volume_final, 0.05);
}

TEST(VolumePreserving, StretchedCubeFarBelowHarmonic) {
  const TetMesh mesh = stretched_cube();
  const VolumePreservingResult r = volume_preserving_map(mesh);
  EXPECT_LE(r.ot_max_relative_error, 1e-6);
  EXPECT_EQ(r.inverted_tets, 0);
  const double lh = log_v(mesh.V, mesh.T, r.harmonic_image), lf = log_v(mesh.V, mesh.T, r.image);
  EXPECT_NEAR(lh, r.log_volume_harmonic, 1e-12);
  EXPECT_NEAR(lf, r.log_volume_final, 1e-12);
  EXPECT_LT(lf, 0.3 * lh) << "harmonic " << lh << " volume-preserving " << lf;
  EXPECT_LT(r.log_volume_ot, 0.5 * lh);
  const VectorXd v = tet_signed_volumes(r.image, mesh.T);
  EXPECT_GT(v.minCoeff(), 0);
  EXPECT_NEAR(v.sum(), enclosed_volume(r.image, mesh.T), 1e-12 * kBall);
  EXPECT_GT(v.sum(), 0.9 * kBall);
  EXPECT_LT(v.sum(), kBall);
  for (Index b : r.boundary.vertices) EXPECT_NEAR(r.image.row(b).norm(), 1.0, 1e-14);
  for (Index i = 0; i < r.image.rows(); ++i) EXPECT_LE(r.image.row(i).norm(), 1.0 + 1e-14);
  ASSERT_FALSE(r.stages.empty());
  EXPECT_EQ(r.stages.front().name, "harmonic");
}

TEST(VolumePreserving, ImportanceRegionGetsKTimesItsShare) {
  const TetMesh mesh = stretched_cube();
  const std::vector<Index> region = tets_in_box(mesh.V, mesh.T, Vector3d(-1, -1, -1), Vector3d(1.0, 2, 2));
  const double s = region_share(mesh.V, mesh.T, region);
  ASSERT_GT(s, 0.2);
  ASSERT_LT(s, 0.45);
  for (double k : {2.0, 4.0, 8.0}) {
    VolumePreservingOptions o;
    o.tet_importance = tet_importance_from_region(mesh.num_tets(), region, k);
    const VolumePreservingResult r = volume_preserving_map(mesh, o);
    EXPECT_LE(r.ot_max_relative_error, 1e-6);
    EXPECT_EQ(r.inverted_tets, 0) << "k = " << k;
    const double want = magnified_share(s, k), got = region_share(r.image, mesh.T, region);
    EXPECT_NEAR(got / want, 1.0, 0.02) << "k = " << k << " input share " << s << " got " << got;
  }
}

TEST(VolumePreserving, JaggedSphereRegionSharesRecomputedFromTheTets) {
  // A region selected by tet centroids in a sphere has a jagged border: most of its vertices
  // are border vertices, where the centroid map splits the mass between the two sides
  // (before share balancing, a sphere region of hand got 0.83–0.90 of its share).
  const TetMesh mesh = stretched_cube();
  const std::vector<Index> region = tets_in_sphere(mesh.V, mesh.T, Vector3d(1.2, 0.5, 0.5), 0.42);
  const double s = region_share(mesh.V, mesh.T, region);
  ASSERT_GT(s, 0.03);
  ASSERT_LT(s, 0.15);
  for (double k : {2.0, 4.0}) {
    VolumePreservingOptions o;
    o.tet_importance = tet_importance_from_region(mesh.num_tets(), region, k);
    const VolumePreservingResult r = volume_preserving_map(mesh, o);
    EXPECT_LE(r.ot_max_relative_error, 1e-6);
    EXPECT_EQ(r.inverted_tets, 0) << "k = " << k;
    const double want = magnified_share(s, k), got = region_share(r.image, mesh.T, region);
    EXPECT_NEAR(got / want, 1.0, 0.02) << "k = " << k << " input share " << s << " got " << got;
    // The reported groups (weight 1 and weight k) against the tets.
    ASSERT_EQ(r.importance_shares.size(), 2u);
    const ImportanceGroupShare& g = r.importance_shares[1];
    EXPECT_EQ(g.weight_min, k);
    EXPECT_EQ(g.tets, static_cast<Index>(region.size()));
    EXPECT_NEAR(g.wanted, want, 1e-12);
    EXPECT_NEAR(g.achieved, got, 1e-12);
    EXPECT_NEAR(r.importance_shares[0].achieved + g.achieved, 1.0, 1e-12);
    for (Index b : r.boundary.vertices) EXPECT_NEAR(r.image.row(b).norm(), 1.0, 1e-14);
  }
}

TEST(VolumePreserving, RefusesOtherCodomains) {
  const TetMesh mesh = make_tet_ball({2, 1.0});
  const BoundaryMap cube = map_boundary(mesh, VolumeCodomain::Cube);
  EXPECT_THROW(volume_preserving_map(mesh, cube), InputError);
  VolumePreservingOptions o;
  o.tet_importance = VectorXd::Ones(3);
  EXPECT_THROW(volume_preserving_map(mesh, o), InputError);
}

TEST(VolumePreserving, LogVolumeAndInversionCounts) {
  const TetMesh mesh = make_tet_cube({2, 1.0, 0.0, 1});
  const VectorXd q = wanted_tet_shares(mesh.V, mesh.T, VectorXd());
  EXPECT_NEAR(q.sum(), 1.0, 1e-15);
  double sd = 1;
  EXPECT_NEAR(log_volume_deviation(mesh.V, mesh.T, q, &sd), 0.0, 1e-14);
  EXPECT_NEAR(sd, 0.0, 1e-7);
  const Points3 scaled = 2.5 * mesh.V;
  EXPECT_NEAR(log_volume_deviation(scaled, mesh.T, q), 0.0, 1e-14);
  EXPECT_EQ(count_inverted_tets(mesh.V, mesh.T), 0);
  Points3 bent = mesh.V;
  bent(13, 0) = 3.0;  // the centre vertex (1,1,1)·0.5 pushed through the +x faces
  EXPECT_GT(count_inverted_tets(bent, mesh.T), 0);
  // logV against shares: doubling one tet's share with the image unchanged.
  VectorXd w = VectorXd::Ones(mesh.num_tets());
  w[0] = 2;
  const VectorXd q2 = wanted_tet_shares(mesh.V, mesh.T, w);
  EXPECT_NEAR(q2[0] / q2[1], 2.0, 1e-14);
  EXPECT_NEAR(q2.segment(0, 1).sum(), magnified_share(q[0], 2.0), 1e-15);
}

TEST(VolumeImportance, FileStatements) {
  test::TempDir tmp;
  const TetMesh mesh = make_tet_cube({3, 3.0, 0.0, 1});  // unit cells
  const Index m = mesh.num_tets(), n = mesh.num_vertices();
  auto read = [&](const std::string& text) {
    test::write_text(tmp / "imp.txt", text);
    return read_tet_importance_file(tmp / "imp.txt", mesh);
  };
  // box: the cells with x < 1 (centroid inside)
  VectorXd w = read("# left slab\nbox -1 -1 -1  1 4 4  5\n");
  const std::vector<Index> left = tets_in_box(mesh.V, mesh.T, Vector3d(-1, -1, -1), Vector3d(1, 4, 4));
  EXPECT_EQ(static_cast<Index>(left.size()), m / 3);
  for (Index t = 0; t < m; ++t)
    EXPECT_EQ(w[t], std::find(left.begin(), left.end(), t) != left.end() ? 5.0 : 1.0);
  // sphere and box overlapping: factors multiply
  w = read("box -1 -1 -1 1 4 4 2\nsphere 0 0 0 1.2 3\n");
  const std::vector<Index> ball = tets_in_sphere(mesh.V, mesh.T, Vector3d::Zero(), 1.2);
  ASSERT_FALSE(ball.empty());
  for (Index t : ball) EXPECT_EQ(w[t], 6.0);  // the sphere lies in the slab
  // tets list and field threshold
  w = read("tets 4 0 1\n2\n");
  EXPECT_EQ(w[0], 4.0);
  EXPECT_EQ(w[2], 4.0);
  EXPECT_EQ(w[3], 1.0);
  std::string field = "field 2.5 3\n";
  VectorXd x = mesh.V.col(0);
  for (Index i = 0; i < n; ++i) field += std::to_string(x[i]) + "\n";
  w = read(field);
  const std::vector<Index> hot = tets_with_field_at_least(mesh.T, x, 2.5);
  ASSERT_FALSE(hot.empty());
  for (Index t : hot) EXPECT_EQ(w[t], 3.0);
  EXPECT_EQ((w.array() == 3.0).count(), static_cast<Index>(hot.size()));
  // per-vertex values: mean of the corners
  std::string vals;
  for (Index i = 0; i < n; ++i) vals += std::to_string(1 + i) + " ";
  w = read(vals);
  for (Index t = 0; t < m; t += 7)
    EXPECT_DOUBLE_EQ(w[t], 1 + (mesh.T(t, 0) + mesh.T(t, 1) + mesh.T(t, 2) + mesh.T(t, 3)) / 4.0);
  // errors
  EXPECT_THROW(read("blob 1 2 3\n"), IoError);
  EXPECT_THROW(read("box 0 0 0 1 1\n"), IoError);
  EXPECT_THROW(read("box 0 0 0 1 1 x 2\n"), IoError);
  EXPECT_THROW(read("box 10 10 10 11 11 11 2\n"), InputError);  // selects no tet
  EXPECT_THROW(read("box 1 1 1 0 0 0 2\n"), InputError);        // empty box
  EXPECT_THROW(read("sphere 0 0 0 1 -2\n"), InputError);        // bad factor
  EXPECT_THROW(read("sphere 0 0 0 0 2\n"), InputError);         // bad radius
  EXPECT_THROW(read("tets 2 0 99999\n"), InputError);           // out of range
  EXPECT_THROW(read("1 2 3\n"), InputError);                    // count
  EXPECT_THROW(read("# nothing\n"), IoError);
  EXPECT_THROW(read_tet_importance_file(tmp / "missing.txt", mesh), IoError);
}

TEST(Morph, FramesInterpolateAndArePictured) {
  test::TempDir tmp;
  const TetMesh mesh = make_tet_cube({2, 1.0, 0.0, 1});
  const Points3 A = normalized_like_ball(mesh.V, mesh.T);
  EXPECT_NEAR(tet_signed_volumes(A, mesh.T).sum(), kBall, 1e-12);
  Vector3d c = Vector3d::Zero();
  const VectorXd va = tet_signed_volumes(A, mesh.T);
  for (Index t = 0; t < mesh.num_tets(); ++t)
    for (int k = 0; k < 4; ++k) c += va[t] / 4 * A.row(mesh.T(t, k)).transpose();
  EXPECT_LT(c.norm(), 1e-12);
  Points3 B = A;
  B.col(1) *= 2;
  const Points3 C = -A;
  EXPECT_EQ(morph_positions({A, B, C}, 0.0), A);
  EXPECT_EQ(morph_positions({A, B, C}, 0.5), B);
  EXPECT_EQ(morph_positions({A, B, C}, 1.0), C);
  EXPECT_LT((morph_positions({A, B}, 0.25) - (0.75 * A + 0.25 * B)).norm(), 1e-15);
  EXPECT_THROW(morph_positions({A}, 0.5), InputError);
  EXPECT_THROW(morph_positions({A, Points3(2, 3)}, 0.5), InputError);

  EXPECT_EQ(morph_frame_path(tmp / "out.mesh", 7, 10, ".png"), tmp / "out_007.png");
  EXPECT_EQ(morph_frame_path(tmp / "o.vtk", 12, 2000, ".vtk"), tmp / "o_0012.vtk");

  MorphOptions o;
  o.frames = 5;
  o.render.width = o.render.height = 64;
  o.render.supersample = 1;
  const MorphResult r = write_morph(tmp / "m.mesh", mesh.T, {A, B}, o);
  ASSERT_EQ(r.meshes.size(), 5u);
  ASSERT_EQ(r.pictures.size(), 5u);
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(r.meshes[k], tmp / ("m_00" + std::to_string(k) + ".mesh"));
    const TetMesh f = read_tet_mesh(r.meshes[k]);
    EXPECT_EQ(f.T, mesh.T);
    EXPECT_EQ(f.V, morph_positions({A, B}, k / 4.0));
    const Image img = read_png(r.pictures[k]);
    EXPECT_EQ(img.width(), 64);
    EXPECT_LT(count_pixels(img, colors::white), 64 * 64);  // something drawn
  }
  o.frames = 1;
  EXPECT_THROW(write_morph(tmp / "m.mesh", mesh.T, {A, B}, o), InputError);
}

}  // namespace
}  // namespace brenier
