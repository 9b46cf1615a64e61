// Tests of the area-preserving sphere boundary map of tet meshes (SphereMethod::AreaPreserving)
// and of its use as the Dirichlet data of the volume-preserving map.
// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Geometry>

#include "brenier/mesh/generators.h"
#include "brenier/mesh/topology.h"
#include "brenier/volume/boundary_map.h"
#include "brenier/volume/volume_preserving.h"

namespace brenier {
namespace {

/// A ball stretched `factor`× along x: its conformal sphere map crowds the two ends.
TetMesh stretched_ball(double factor) {
  TetMesh m = make_tet_ball({4, 1.0});
  m.V.col(0) *= factor;
  return m;
}

/// Mean over the boundary faces of |log(normalized image area / normalized input area)|,
/// recomputed from the positions (flat chord triangles on the sphere).
double boundary_log_area(const TetMesh& m, const BoundaryMap& b) {
  std::vector<Index> s2t;
  const SurfaceMesh s = boundary_surface(m, &s2t);
  auto area = [](const Eigen::Vector3d& a, const Eigen::Vector3d& c, const Eigen::Vector3d& d) {
    return 0.5 * (c - a).cross(d - a).norm();
  };
  const Index f = s.F.rows();
  VectorXd a0(f), a1(f);
  for (Index k = 0; k < f; ++k) {
    a0[k] = area(s.V.row(s.F(k, 0)).transpose(), s.V.row(s.F(k, 1)).transpose(),
                 s.V.row(s.F(k, 2)).transpose());
    a1[k] = area(b.positions.row(s.F(k, 0)).transpose(), b.positions.row(s.F(k, 1)).transpose(),
                 b.positions.row(s.F(k, 2)).transpose());
  }
  double sum = 0;
  for (Index k = 0; k < f; ++k) sum += std::abs(std::log((a1[k] / a1.sum()) / (a0[k] / a0.sum())));
  return sum / static_cast<double>(f);
}

/// Boundary faces whose sphere image is oriented against the input (det[a, b, c] of the
/// image against the orientation of the input face seen from the solid's centroid).
Index folded_on_sphere(const TetMesh& m, const BoundaryMap& b) {
  std::vector<Index> s2t;
  const SurfaceMesh s = boundary_surface(m, &s2t);
  const Eigen::Vector3d c = m.V.colwise().mean().transpose();
  Index k = 0;
  for (Index f = 0; f < s.F.rows(); ++f) {
    Eigen::Matrix3d P, Q;
    for (int j = 0; j < 3; ++j) {
      P.col(j) = b.positions.row(s.F(f, j)).transpose();
      Q.col(j) = s.V.row(s.F(f, j)).transpose() - c;
    }
    if (!(P.determinant() * Q.determinant() > 0)) ++k;
  }
  return k;
}

TEST(BoundaryMapArea, StretchedBallAreaPreservingOnTheSphereUnfolded) {
  const TetMesh m = stretched_ball(4.0);
  BoundaryMapOptions o;
  o.sphere = SphereMethod::Conformal;
  const BoundaryMap bc = map_boundary(m, VolumeCodomain::Ball, o);
  o.sphere = SphereMethod::AreaPreserving;
  const BoundaryMap ba = map_boundary(m, VolumeCodomain::Ball, o);
  EXPECT_EQ(ba.sphere_used, SphereMethod::AreaPreserving);
  ASSERT_EQ(ba.vertices, bc.vertices);
  for (Index k = 0; k < ba.positions.rows(); ++k)
    EXPECT_NEAR(ba.positions.row(k).norm(), 1.0, 1e-12);
  EXPECT_EQ(folded_on_sphere(m, ba), 0);
  EXPECT_EQ(ba.sphere_flipped_faces, 0);
  EXPECT_EQ(ba.degenerate_faces, 0);
  const double la = boundary_log_area(m, ba), lc = boundary_log_area(m, bc);
  EXPECT_LT(la, 0.25 * lc) << "conformal " << lc << ", area-preserving " << la;
  EXPECT_NEAR(la, ba.sphere_log_area, 0.05);
  // Auto keeps the conformal map where it collapses nothing.
  o.sphere = SphereMethod::Auto;
  const BoundaryMap bauto = map_boundary(m, VolumeCodomain::Ball, o);
  EXPECT_EQ(bauto.sphere_used, SphereMethod::Conformal);
  EXPECT_EQ(bauto.positions, bc.positions);
}

TEST(BoundaryMapArea, VolumePreservingFromTheAreaPreservingBoundary) {
  const TetMesh m = stretched_ball(4.0);
  VolumePreservingOptions o;
  o.boundary.sphere = SphereMethod::AreaPreserving;
  const VolumePreservingResult r = volume_preserving_map(m, o);
  EXPECT_EQ(r.boundary.sphere_used, SphereMethod::AreaPreserving);
  EXPECT_LE(r.ot_max_relative_error, 1e-6);
  EXPECT_EQ(count_inverted_tets(r.image, r.tets), 0);
  EXPECT_LT(r.log_volume_final, 0.5 * r.log_volume_harmonic);
  for (Index v : r.boundary.vertices) EXPECT_NEAR(r.image.row(v).norm(), 1.0, 1e-12);
}

}  // namespace
}  // namespace brenier
