// Tests of the area-preserving and importance-driven maps: areas recomputed from the
// written files, flips, boundary on its circles, importance shares, topology refusal, CLI.
// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include <Eigen/Geometry>

#include "brenier/core/error.h"
#include "brenier/io/mesh_io.h"
#include "brenier/mesh/generators.h"
#include "brenier/param/area_preserving.h"
#include "brenier/param/importance.h"
#include "test_support.h"

namespace brenier {
namespace {

using test::TempDir;

/// The generator's disk with its vertices pulled towards the centre (r ↦ r^1.8, boundary
/// fixed) and lifted onto a paraboloid cap, so vertex density and triangle areas vary by
/// ~20× and the conformal map is far from area-preserving.
SurfaceMesh warped_disk(Index rings) {
  SurfaceMesh m = make_disk({.rings = rings, .radius = 1.0, .jitter = 0.15, .seed = 7});
  for (Index i = 0; i < m.num_vertices(); ++i) {
    const double x = m.V(i, 0), y = m.V(i, 1), r = std::hypot(x, y);
    const double s = r > 0 ? std::pow(r, 1.8) / r : 0;
    m.V(i, 0) = x * s, m.V(i, 1) = y * s;
    m.V(i, 2) = 1.5 * (1 - m.V(i, 0) * m.V(i, 0) - m.V(i, 1) * m.V(i, 1));
  }
  return m;
}

/// Planar areas of the faces of P (columns 0, 1) and 3D areas of V, both recomputed here.
struct AreaCheck {
  double log_area_mean = 0;
  Index flips = 0;
};
AreaCheck check_areas(const Points3& V, const Points3& P, const Triangles& F, bool sphere) {
  std::vector<double> a(F.rows()), A(F.rows());
  double sa = 0, sA = 0;
  AreaCheck c;
  for (Index f = 0; f < F.rows(); ++f) {
    const Vector3d p0 = P.row(F(f, 0)), p1 = P.row(F(f, 1)), p2 = P.row(F(f, 2));
    const Vector3d v0 = V.row(F(f, 0)), v1 = V.row(F(f, 1)), v2 = V.row(F(f, 2));
    double signed_a;
    if (sphere) {
      const double det = p0.dot(p1.cross(p2));
      signed_a = 2 * std::atan2(det, 1 + p0.dot(p1) + p1.dot(p2) + p2.dot(p0));
    } else {
      signed_a = 0.5 * ((p1 - p0).x() * (p2 - p0).y() - (p1 - p0).y() * (p2 - p0).x());
    }
    if (!(signed_a > 0)) ++c.flips;
    a[f] = std::abs(signed_a);
    A[f] = 0.5 * (v1 - v0).cross(v2 - v0).norm();
    sa += a[f], sA += A[f];
  }
  double s = 0;
  for (Index f = 0; f < F.rows(); ++f) s += std::abs(std::log((a[f] / sa) / (A[f] / sA)));
  c.log_area_mean = s / F.rows();
  return c;
}

/// The map's image written as an OBJ (input faces, image positions) and read back: the
/// figures are recomputed from the file, not from the result struct.
SurfaceMesh written_image(const SurfaceMesh& mesh, const AreaPreservingResult& r) {
  TempDir dir;
  SurfaceMesh img;
  img.V = r.image;
  img.F = mesh.F;
  write_surface_mesh(dir / "image.obj", img);
  return read_surface_mesh(dir / "image.obj");
}

TEST(AreaPreserving, NonUniformDiskFromWrittenFile) {
  const SurfaceMesh mesh = warped_disk(12);
  const AreaPreservingResult r = area_preserving_map(mesh);
  EXPECT_EQ(r.target, ConformalTarget::Disk);
  EXPECT_LE(r.ot_max_relative_error, 1e-6);
  const SurfaceMesh back = written_image(mesh, r);
  ASSERT_EQ(back.num_vertices(), mesh.num_vertices());
  const AreaCheck conformal = check_areas(mesh.V, r.conformal.image, mesh.F, false);
  const AreaCheck c = check_areas(mesh.V, back.V, back.F, false);
  EXPECT_EQ(c.flips, 0);
  EXPECT_LT(c.log_area_mean, 0.02) << "conformal logA " << conformal.log_area_mean;
  EXPECT_GT(conformal.log_area_mean, 0.3);  // the warp makes the conformal map far from it
  EXPECT_NEAR(c.log_area_mean, r.log_area_final, 1e-9);
  // boundary on the unit circle
  const Index rings = 12, nb = 6 * rings;
  for (Index i = mesh.num_vertices() - nb; i < mesh.num_vertices(); ++i)
    EXPECT_NEAR(std::hypot(back.V(i, 0), back.V(i, 1)), 1.0, 1e-12) << "vertex " << i;
}

TEST(AreaPreserving, PlainCentroidMapIsAlreadyCloseAndFlipFree) {
  const SurfaceMesh mesh = warped_disk(10);
  AreaPreservingOptions o;
  o.mass_corrections = 0;
  o.polish_sweeps = 0;
  const AreaPreservingResult r = area_preserving_map(mesh, o);
  const AreaCheck c = check_areas(mesh.V, r.image, mesh.F, false);
  const AreaCheck conformal = check_areas(mesh.V, r.conformal.image, mesh.F, false);
  EXPECT_EQ(c.flips, 0);
  EXPECT_LT(c.log_area_mean, 0.5 * conformal.log_area_mean) << "conformal " << conformal.log_area_mean;
}

TEST(AreaPreserving, GlobalPolishStageLowersTheAreaErrorFurther) {
  // the same map with and without the L-BFGS stage after the sweeps; areas recomputed here
  const SurfaceMesh mesh = warped_disk(12);
  AreaPreservingOptions off;
  off.polish_sweeps = 30;
  off.polish_lbfgs_iterations = 0;
  AreaPreservingOptions on = off;
  on.polish_lbfgs_iterations = 500;
  const AreaPreservingResult a = area_preserving_map(mesh, off);
  const AreaPreservingResult b = area_preserving_map(mesh, on);
  EXPECT_EQ(a.polish_lbfgs_iterations, 0);
  EXPECT_GT(b.polish_lbfgs_iterations, 0);
  const AreaCheck ca = check_areas(mesh.V, a.image, mesh.F, false);
  const AreaCheck cb = check_areas(mesh.V, b.image, mesh.F, false);
  EXPECT_EQ(ca.flips, 0);
  EXPECT_EQ(cb.flips, 0);
  EXPECT_LT(cb.log_area_mean, 0.8 * ca.log_area_mean) << "sweeps only " << ca.log_area_mean;
  // the boundary stays on the unit circle
  for (Index v : b.conformal.loops.at(0).vertices)
    EXPECT_NEAR(std::hypot(b.image(v, 0), b.image(v, 1)), 1.0, 1e-12);
}

TEST(AreaPreserving, SphereOfAnEllipsoid) {
  SurfaceMesh mesh = make_icosphere({.subdivisions = 3});
  for (Index i = 0; i < mesh.num_vertices(); ++i) mesh.V(i, 2) *= 0.4, mesh.V(i, 0) *= 1.5;
  const AreaPreservingResult r = area_preserving_map(mesh);
  ASSERT_EQ(r.target, ConformalTarget::Sphere);
  EXPECT_LE(r.ot_max_relative_error, 1e-6);
  const AreaCheck c = check_areas(mesh.V, r.image, mesh.F, true);
  EXPECT_EQ(c.flips, 0);
  EXPECT_LT(c.log_area_mean, 0.02);
  for (Index i = 0; i < r.image.rows(); ++i) EXPECT_NEAR(r.image.row(i).norm(), 1.0, 1e-12);
}

/// A UV sphere stretched into an ellipsoid 12× longer than wide: its conformal sphere map
/// crowds each end into a speck (image areas below 1e-10 of their share), the case the
/// crowding rounds are for.
SurfaceMesh long_ellipsoid() {
  SurfaceMesh m = make_uv_sphere({.slices = 12, .stacks = 90});
  for (Index i = 0; i < m.num_vertices(); ++i) m.V(i, 2) *= 12;
  return m;
}

TEST(AreaPreserving, CrowdedLongEllipsoidFromWrittenFile) {
  const SurfaceMesh mesh = long_ellipsoid();
  const AreaPreservingResult r = area_preserving_map(mesh);
  ASSERT_EQ(r.target, ConformalTarget::Sphere);
  const AreaCheck conformal = check_areas(mesh.V, r.conformal.image, mesh.F, true);
  EXPECT_GT(conformal.log_area_mean, 5.0);  // crowded far beyond what the classic step starts from
  EXPECT_GT(r.crowded_vertices, 50);
  EXPECT_GT(r.crowding_rounds, 0);
  EXPECT_LE(r.ot_max_relative_error, 1e-6);
  const SurfaceMesh back = written_image(mesh, r);
  ASSERT_EQ(back.num_vertices(), mesh.num_vertices());
  for (Index i = 0; i < back.num_vertices(); ++i) ASSERT_NEAR(back.V.row(i).norm(), 1.0, 1e-9);
  const AreaCheck c = check_areas(mesh.V, back.V, back.F, true);
  EXPECT_EQ(c.flips, 0);
  EXPECT_LT(c.log_area_mean, 0.02) << "conformal " << conformal.log_area_mean;
}

/// A disk pulled hard towards its centre (r ↦ r^2.5) with a Gaussian bump, and a region near
/// the bump magnified 60×: the OT centroid map folds faces at the region's edge.
SurfaceMesh bumped_disk() {
  SurfaceMesh m = make_disk({.rings = 14, .radius = 1.0, .jitter = 0.15, .seed = 3});
  for (Index i = 0; i < m.num_vertices(); ++i) {
    const double x = m.V(i, 0), y = m.V(i, 1), r = std::hypot(x, y);
    const double s = r > 0 ? std::pow(r, 2.5) / r : 0;
    m.V(i, 0) = x * s, m.V(i, 1) = y * s;
    const double dx = m.V(i, 0) - 0.3, dy = m.V(i, 1);
    m.V(i, 2) = 3 * std::exp(-20 * (dx * dx + dy * dy));
  }
  return m;
}

TEST(AreaPreserving, FoldsOfTheCentroidMapAreUntangledByTheBarrier) {
  const SurfaceMesh mesh = bumped_disk();
  AreaPreservingOptions o;
  o.face_importance =
      face_importance_from_region(mesh.num_faces(), faces_in_ball(mesh, 5, 0.3, BallMetric::Geodesic), 60);
  // the kernel moves off: the barrier patches alone repair the folds
  o.untangle_rounds = 0;
  const AreaPreservingResult r = area_preserving_map(mesh, o);
  EXPECT_GT(r.folded_before_repair, 5);
  EXPECT_EQ(r.folded_faces, 0);
  EXPECT_LE(r.ot_max_relative_error, 1e-6);
  const SurfaceMesh back = written_image(mesh, r);
  ASSERT_EQ(back.num_vertices(), mesh.num_vertices());
  // signed areas and the area error against the wanted shares, recomputed from the file
  Index flips = 0;
  double total = 0, err = 0;
  VectorXd a(mesh.num_faces());
  for (Index f = 0; f < mesh.num_faces(); ++f) {
    const Vector3d p0 = back.V.row(mesh.F(f, 0)), p1 = back.V.row(mesh.F(f, 1)), p2 = back.V.row(mesh.F(f, 2));
    a[f] = 0.5 * ((p1 - p0).x() * (p2 - p0).y() - (p1 - p0).y() * (p2 - p0).x());
    flips += !(a[f] > 0);
    total += std::abs(a[f]);
  }
  EXPECT_EQ(flips, 0);
  for (Index f = 0; f < mesh.num_faces(); ++f)
    err += std::abs(std::log((std::abs(a[f]) / total) / r.face_share[f]));
  err /= mesh.num_faces();
  EXPECT_NEAR(err, r.log_area_final, 1e-9);
  EXPECT_LT(err, 0.05);
  for (Index v : r.conformal.loops.at(0).vertices)
    EXPECT_NEAR(std::hypot(back.V(v, 0), back.V(v, 1)), 1.0, 1e-12);
}

TEST(AreaPreserving, SphereFoldsAreUntangledInGnomonicCharts) {
  // the long ellipsoid's centroid map folds where the crowded ends were; kernel moves off
  const SurfaceMesh mesh = long_ellipsoid();
  AreaPreservingOptions o;
  o.untangle_rounds = 0;
  const AreaPreservingResult r = area_preserving_map(mesh, o);
  EXPECT_GT(r.folded_before_repair, 5);
  EXPECT_EQ(r.folded_faces, 0);
  const SurfaceMesh back = written_image(mesh, r);
  const AreaCheck c = check_areas(mesh.V, back.V, back.F, true);
  EXPECT_EQ(c.flips, 0);
  for (Index i = 0; i < back.num_vertices(); ++i) ASSERT_NEAR(back.V.row(i).norm(), 1.0, 1e-9);
}

TEST(AreaPreserving, CircleDomainOfAWarpedAnnulus) {
  SurfaceMesh mesh = make_annulus({.inner_radius = 0.3, .outer_radius = 1.0, .layers = 6});
  for (Index i = 0; i < mesh.num_vertices(); ++i) mesh.V(i, 2) = 0.5 * mesh.V(i, 0) * mesh.V(i, 0);
  const AreaPreservingResult r = area_preserving_map(mesh);
  ASSERT_EQ(r.target, ConformalTarget::CircleDomain);
  EXPECT_LE(r.ot_max_relative_error, 1e-6);
  const AreaCheck c = check_areas(mesh.V, r.image, mesh.F, false);
  EXPECT_EQ(c.flips, 0);
  EXPECT_LT(c.log_area_mean, 0.03);
  ASSERT_EQ(r.loops.size(), r.conformal.loops.size());
  EXPECT_EQ(r.enlarged_holes, 0);  // an uncrowded annulus keeps its conformal circles
  for (const ImageCircle& loop : r.loops)
    for (Index v : loop.vertices)
      EXPECT_NEAR((Vector2d(r.image(v, 0), r.image(v, 1)) - loop.center).norm(), loop.radius,
                  1e-12 * std::max(1.0, loop.radius));
}

/// A sphere with three holes, two of them at the tips of long tapered horns (each horn's
/// hole keeps 60 % of its rim radius): the horn loops are the shorter ones, so they become
/// the inner circles, and the conformal circle domain crowds them far below their natural
/// size (radius ~0.01 against ~0.12), as head's eyes are crowded.
SurfaceMesh horned_sphere(double length) {
  const HoledSphereOptions o{.holes = 3, .subdivisions = 3};
  SurfaceMesh m = make_sphere_with_holes(o);
  const double alpha = sphere_hole_radius(o), reach = 3 * alpha;
  for (Index i = 0; i < m.num_vertices(); ++i) {
    Vector3d p = m.V.row(i).transpose();
    for (Index h = 1; h < 3; ++h) {
      const Vector3d c = sphere_hole_center(h, 3);
      const double phi = std::acos(std::clamp(p.normalized().dot(c), -1.0, 1.0));
      if (!(phi < reach)) continue;
      const double t = std::min(1.0, (reach - phi) / (reach - alpha));  // 1 on the hole
      const Vector3d along = p.dot(c) * c, across = p - along;
      p = along + (1 - 0.4 * t) * across + length * t * t * c;
    }
    m.V.row(i) = p.transpose();
  }
  return m;
}

TEST(AreaPreserving, CircleDomainWithCrowdedHolesFromWrittenFile) {
  const SurfaceMesh mesh = horned_sphere(2.5);
  AreaPreservingOptions o;
  o.target = ConformalTarget::CircleDomain;
  const AreaPreservingResult r = area_preserving_map(mesh, o);
  ASSERT_EQ(r.loops.size(), 3u);
  EXPECT_EQ(r.forced_inversions, 0);
  EXPECT_GE(r.enlarged_holes, 1);  // the crowded circles were given room
  EXPECT_LE(r.ot_max_relative_error, 1e-6);
  const SurfaceMesh back = written_image(mesh, r);
  ASSERT_EQ(back.num_vertices(), mesh.num_vertices());
  // every face positively oriented and the area error, recomputed from the file
  const AreaCheck c = check_areas(mesh.V, back.V, mesh.F, false);
  EXPECT_EQ(c.flips, 0);
  // (horn faces are long and thin: measured 0.041; the OT step with the inner circles fixed
  // as holes of its source bunched the horn loops on one arc, 1 fold and logA 0.068)
  EXPECT_LT(c.log_area_mean, 0.045);
  // every loop on its circle, its vertices spread around it (not bunched on one arc)
  for (const ImageCircle& loop : r.loops) {
    double dev = 0;
    std::vector<double> angle;
    for (Index v : loop.vertices) {
      const Vector2d d = Vector2d(back.V(v, 0), back.V(v, 1)) - loop.center;
      dev = std::max(dev, std::abs(d.norm() - loop.radius) / loop.radius);
      angle.push_back(std::atan2(d.y(), d.x()));
    }
    EXPECT_LE(dev, 1e-4);  // the circle condition (an ear vertex sits 5e-5 inside)
    std::sort(angle.begin(), angle.end());
    double gap = angle.front() + 2 * std::numbers::pi - angle.back();
    for (std::size_t k = 1; k < angle.size(); ++k) gap = std::max(gap, angle[k] - angle[k - 1]);
    EXPECT_LT(gap, std::numbers::pi / 2) << "loop of " << loop.vertices.size() << " vertices";
  }
}

/// An icosphere stretched 8× along z with the face nearest each pole removed: a long body
/// between two punctures whose boundary loops are triangles, as ChineseDragon-10kv's are. Its
/// conformal circle domain crowds exponentially along the body, and its outer loop of three
/// vertices can only span the inscribed triangle of the unit circle.
SurfaceMesh punctured_long_sphere() {
  SurfaceMesh m = make_icosphere({.subdivisions = 3});
  for (Index i = 0; i < m.num_vertices(); ++i) m.V(i, 2) *= 8;
  Index top = 0, bottom = 0;
  double hi = -std::numeric_limits<double>::infinity(), lo = -hi;
  for (Index f = 0; f < m.num_faces(); ++f) {
    const double z = (m.V(m.F(f, 0), 2) + m.V(m.F(f, 1), 2) + m.V(m.F(f, 2), 2)) / 3;
    if (z > hi) hi = z, top = f;
    if (z < lo) lo = z, bottom = f;
  }
  Triangles F(m.num_faces() - 2, 3);
  for (Index f = 0, k = 0; f < m.num_faces(); ++f)
    if (f != top && f != bottom) F.row(k++) = m.F.row(f);
  m.F = F;
  return m;
}

TEST(AreaPreserving, CircleDomainOfALongPuncturedSphereFromWrittenFile) {
  const SurfaceMesh mesh = punctured_long_sphere();
  AreaPreservingOptions o;
  o.target = ConformalTarget::CircleDomain;
  const AreaPreservingResult r = area_preserving_map(mesh, o);
  ASSERT_EQ(r.loops.size(), 2u);
  const AreaCheck conformal = check_areas(mesh.V, r.conformal.image, mesh.F, false);
  EXPECT_GT(conformal.log_area_mean, 2.0);  // crowded along the body
  // the outer triangle's polygon was the OT source (the disk's rim folded faces before:
  // measured with outer_polygon_deficit = 0: 8 folds left, logA 0.47)
  EXPECT_EQ(r.outer_polygon_vertices, 3);
  EXPECT_LE(r.ot_max_relative_error, 1e-6);
  const SurfaceMesh back = written_image(mesh, r);
  ASSERT_EQ(back.num_vertices(), mesh.num_vertices());
  const AreaCheck c = check_areas(mesh.V, back.V, mesh.F, false);
  EXPECT_EQ(c.flips, 0);
  EXPECT_LT(c.log_area_mean, 0.02) << "conformal " << conformal.log_area_mean;
  for (const ImageCircle& loop : r.loops) {
    ASSERT_EQ(loop.vertices.size(), 3u);
    for (Index v : loop.vertices) {
      const Vector2d d = Vector2d(back.V(v, 0), back.V(v, 1)) - loop.center;
      EXPECT_LE(std::abs(d.norm() - loop.radius) / loop.radius, 1e-4);
    }
  }
  // the outer triangle spread around the unit circle, not a sliver of it
  const ImageCircle& outer = r.loops[0].outer ? r.loops[0] : r.loops[1];
  EXPECT_NEAR(outer.radius, 1.0, 1e-12);
  double corner = std::numbers::pi;
  for (std::size_t i = 0; i < 3; ++i) {
    const Vector2d a = Vector2d(back.V(outer.vertices[i], 0), back.V(outer.vertices[i], 1)) - outer.center;
    const Vector2d b =
        Vector2d(back.V(outer.vertices[(i + 1) % 3], 0), back.V(outer.vertices[(i + 1) % 3], 1)) -
        outer.center;
    corner = std::min(corner, std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)));
  }
  EXPECT_GT(corner, std::numbers::pi / 3);
}

double region_share(const Points3& P, const Triangles& F, const std::vector<Index>& region) {
  double in = 0, all = 0;
  std::vector<bool> mark(F.rows(), false);
  for (Index f : region) mark[f] = true;
  for (Index f = 0; f < F.rows(); ++f) {
    const Vector3d p0 = P.row(F(f, 0)), p1 = P.row(F(f, 1)), p2 = P.row(F(f, 2));
    const double a = 0.5 * std::abs((p1 - p0).x() * (p2 - p0).y() - (p1 - p0).y() * (p2 - p0).x());
    all += a;
    if (mark[f]) in += a;
  }
  return in / all;
}

TEST(AreaPreserving, ImportanceRegionGetsKTimesItsShare) {
  const SurfaceMesh mesh = warped_disk(12);
  const std::vector<Index> region = faces_in_ball(mesh, 0, 0.35, BallMetric::Geodesic);
  ASSERT_GT(region.size(), 20u);
  double s = 0, total = 0;
  for (Index f = 0; f < mesh.num_faces(); ++f) {
    const Vector3d v0 = mesh.V.row(mesh.F(f, 0)), v1 = mesh.V.row(mesh.F(f, 1)), v2 = mesh.V.row(mesh.F(f, 2));
    total += 0.5 * (v1 - v0).cross(v2 - v0).norm();
  }
  for (Index f : region) {
    const Vector3d v0 = mesh.V.row(mesh.F(f, 0)), v1 = mesh.V.row(mesh.F(f, 1)), v2 = mesh.V.row(mesh.F(f, 2));
    s += 0.5 * (v1 - v0).cross(v2 - v0).norm();
  }
  s /= total;
  for (double k : {2.0, 4.0}) {
    AreaPreservingOptions o;
    o.face_importance = face_importance_from_region(mesh.num_faces(), region, k);
    const AreaPreservingResult r = area_preserving_map(mesh, o);
    EXPECT_EQ(r.folded_faces, 0);
    const double want = k * s / (k * s + 1 - s);
    const double got = region_share(r.image, mesh.F, region);
    EXPECT_NEAR(got / want, 1.0, 0.02) << "k = " << k << " input share " << s;
    EXPECT_GT(got / s, 0.9 * k / (k * s + 1 - s));
  }
}

TEST(AreaPreserving, RefusesWrongTopology) {
  const SurfaceMesh torus = make_torus({.major_segments = 12, .minor_segments = 6});
  EXPECT_THROW(area_preserving_map(torus), InputError);
  AreaPreservingOptions o;
  o.target = ConformalTarget::Disk;
  EXPECT_THROW(area_preserving_map(make_icosphere({.subdivisions = 1}), o), InputError);
  o.target = ConformalTarget::Sphere;
  EXPECT_THROW(area_preserving_map(make_disk({.rings = 3}), o), InputError);
}

TEST(Importance, TextFilesAndErrors) {
  const SurfaceMesh mesh = make_disk({.rings = 2});
  TempDir dir;
  std::string values;
  for (Index i = 0; i < mesh.num_vertices(); ++i) values += (i == 0 ? "4\n" : "1\n");
  test::write_text(dir / "v.txt", values);
  const VectorXd w = read_importance_file(dir / "v.txt", mesh);
  ASSERT_EQ(w.size(), mesh.num_faces());
  for (Index f = 0; f < mesh.num_faces(); ++f) {
    const bool touches = mesh.F(f, 0) == 0 || mesh.F(f, 1) == 0 || mesh.F(f, 2) == 0;
    EXPECT_DOUBLE_EQ(w[f], touches ? 2.0 : 1.0);
  }
  test::write_text(dir / "f.txt", "# region\nfaces 3\n0 2\n");
  const VectorXd wf = read_importance_file(dir / "f.txt", mesh);
  EXPECT_DOUBLE_EQ(wf[0], 3);
  EXPECT_DOUBLE_EQ(wf[1], 1);
  EXPECT_DOUBLE_EQ(wf[2], 3);
  test::write_text(dir / "b.txt", "ball 0 0.6 2 euclidean\n");
  const VectorXd wb = read_importance_file(dir / "b.txt", mesh);
  EXPECT_EQ((wb.array() == 2).count(), 6);  // the six faces around the centre
  test::write_text(dir / "short.txt", "1 2 3\n");
  EXPECT_THROW(read_importance_file(dir / "short.txt", mesh), InputError);
  test::write_text(dir / "neg.txt", "faces -1 0\n");
  EXPECT_THROW(read_importance_file(dir / "neg.txt", mesh), InputError);
  test::write_text(dir / "bad.txt", "faces 2 x\n");
  EXPECT_THROW(read_importance_file(dir / "bad.txt", mesh), IoError);
  test::write_text(dir / "range.txt", "faces 2 999\n");
  EXPECT_THROW(read_importance_file(dir / "range.txt", mesh), InputError);
}

TEST(Importance, VertexPropertyOfAPlyMesh) {
  SurfaceMesh src = make_disk({.rings = 2});
  const Index n = src.num_vertices();
  EXPECT_THROW(vertex_importance_property(src, n), InputError);  // no property
  src.vertex_properties["quality"] = VectorXd::Constant(n, 3.0);
  EXPECT_TRUE(vertex_importance_property(src, n).isApproxToConstant(3.0));
  src.vertex_properties["importance"] = VectorXd::LinSpaced(n, 1.0, 2.0);
  EXPECT_DOUBLE_EQ(vertex_importance_property(src, n)[n - 1], 2.0);  // "importance" first
  EXPECT_THROW(vertex_importance_property(src, n + 1), InputError);
  src.vertex_properties["importance"][0] = 0;
  EXPECT_THROW(vertex_importance_property(src, n), InputError);
}

#ifdef BRENIER_EXE
TEST(AreaPreservingCli, WritesTexturedObjAndReport) {
  TempDir dir;
  write_surface_mesh(dir / "in.off", warped_disk(8));
  const auto r = test::run_brenier("area-preserving '" + (dir / "in.off").string() + "' -o '" +
                                   (dir / "out.obj").string() + "' --image '" +
                                   (dir / "img.obj").string() + "' --report '" +
                                   (dir / "r.json").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "out.mtl"));
  EXPECT_TRUE(std::filesystem::exists(dir / "out_checker.png"));
  EXPECT_NE(test::read_text(dir / "out.mtl").find("map_Kd out_checker.png"), std::string::npos);
  EXPECT_NE(test::read_text(dir / "out.obj").find("mtllib out.mtl"), std::string::npos);
  const SurfaceMesh out = read_surface_mesh(dir / "out.obj");
  ASSERT_TRUE(out.has_uvs());
  EXPECT_GE(out.UV.minCoeff(), -1e-12);
  EXPECT_LE(out.UV.maxCoeff(), 1 + 1e-12);
  Points3 uv3 = Points3::Zero(out.num_vertices(), 3);
  for (Index f = 0; f < out.num_faces(); ++f)
    for (int k = 0; k < 3; ++k)
      uv3.row(out.F(f, k)) << out.UV(out.FUV(f, k), 0), out.UV(out.FUV(f, k), 1), 0;
  const AreaCheck c = check_areas(out.V, uv3, out.F, false);
  EXPECT_EQ(c.flips, 0);
  EXPECT_LT(c.log_area_mean, 0.03);
  EXPECT_NE(test::read_text(dir / "r.json").find("\"area_preserving\""), std::string::npos);

  // wrong topology: exit 2 with the reason
  write_surface_mesh(dir / "torus.off", make_torus({.major_segments = 12, .minor_segments = 6}));
  const auto t = test::run_brenier("area-preserving '" + (dir / "torus.off").string() + "' -o '" +
                                   (dir / "t.obj").string() + "'");
  EXPECT_EQ(t.exit_code, 2) << t.err;
  EXPECT_NE(t.err.find("genus"), std::string::npos) << t.err;
}
#endif

}  // namespace
}  // namespace brenier
