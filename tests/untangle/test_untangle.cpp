// Tests of the foldover-free untangler: gradient, untangling in 2D and 3D, fixed vertices,
// invalid input, scaled references.
// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <Eigen/Dense>

#include "brenier/core/error.h"
#include "brenier/mesh/generators.h"
#include "brenier/untangle/untangle.h"

namespace brenier {
namespace {

// Independent determinants: 2× signed triangle area, 6× signed tet volume.
double signed_area2(const Points2& X, const Triangles& F, Index t) {
  const Vector2d a = X.row(F(t, 0)), b = X.row(F(t, 1)), c = X.row(F(t, 2));
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}
double signed_volume6(const Points3& X, const Tetrahedra& T, Index t) {
  const Vector3d a = X.row(T(t, 0)), b = X.row(T(t, 1)), c = X.row(T(t, 2)), d = X.row(T(t, 3));
  return (b - a).dot((c - a).cross(d - a));
}

Index count_nonpositive(const Points2& X, const Triangles& F) {
  Index n = 0;
  for (Index t = 0; t < F.rows(); ++t) n += !(signed_area2(X, F, t) > 0);
  return n;
}
Index count_nonpositive(const Points3& X, const Tetrahedra& T) {
  Index n = 0;
  for (Index t = 0; t < T.rows(); ++t) n += !(signed_volume6(X, T, t) > 0);
  return n;
}

std::vector<Eigen::Matrix2d> own_reference(const Points2& X, const Triangles& F) {
  std::vector<Eigen::Matrix2d> R(F.rows());
  for (Index t = 0; t < F.rows(); ++t) {
    R[t].col(0) = (X.row(F(t, 1)) - X.row(F(t, 0))).transpose();
    R[t].col(1) = (X.row(F(t, 2)) - X.row(F(t, 0))).transpose();
  }
  return R;
}
std::vector<Eigen::Matrix3d> own_reference(const Points3& X, const Tetrahedra& T) {
  std::vector<Eigen::Matrix3d> R(T.rows());
  for (Index t = 0; t < T.rows(); ++t)
    for (int i = 0; i < 3; ++i) R[t].col(i) = (X.row(T(t, i + 1)) - X.row(T(t, 0))).transpose();
  return R;
}

struct Planar {
  Points2 X;
  Triangles F;
  std::vector<char> boundary;
};

Planar planar_grid(Index n) {
  GridOptions o;
  o.nx = o.ny = n;
  o.alternate_diagonals = true;
  const SurfaceMesh m = make_grid(o);
  Planar p;
  p.X = m.V.leftCols<2>();
  p.F = m.F;
  p.boundary.assign(m.V.rows(), 0);
  for (Index j = 0; j <= n; ++j)
    for (Index i = 0; i <= n; ++i)
      if (i == 0 || j == 0 || i == n || j == n) p.boundary[j * (n + 1) + i] = 1;
  return p;
}

std::vector<char> tet_boundary(const TetMesh& m, Index n) {
  std::vector<char> b(m.V.rows(), 0);
  for (Index k = 0; k <= n; ++k)
    for (Index j = 0; j <= n; ++j)
      for (Index i = 0; i <= n; ++i)
        if (i == 0 || j == 0 || k == 0 || i == n || j == n || k == n)
          b[(k * (n + 1) + j) * (n + 1) + i] = 1;
  return b;
}

// Energy recomputed from the formula of the paper, term by term.
double reference_energy_2d(const Points2& X, const Triangles& F,
                           const std::vector<Eigen::Matrix2d>& R, double theta, double eps) {
  double E = 0;
  for (Index t = 0; t < F.rows(); ++t) {
    Eigen::Matrix2d Dm;
    Dm.col(0) = (X.row(F(t, 1)) - X.row(F(t, 0))).transpose();
    Dm.col(1) = (X.row(F(t, 2)) - X.row(F(t, 0))).transpose();
    const Eigen::Matrix2d J = Dm * R[t].inverse();
    const double det = J.determinant();
    const double chi = 0.5 * (det + std::sqrt(eps * eps + det * det));
    const double f = J.squaredNorm() / chi, g = (det * det + 1) / chi;
    E += 0.5 * R[t].determinant() * ((1 - theta) * f + theta * g);
  }
  return E;
}

double reference_energy_3d(const Points3& X, const Tetrahedra& T,
                           const std::vector<Eigen::Matrix3d>& R, double theta, double eps) {
  double E = 0;
  for (Index t = 0; t < T.rows(); ++t) {
    Eigen::Matrix3d Dm;
    for (int i = 0; i < 3; ++i) Dm.col(i) = (X.row(T(t, i + 1)) - X.row(T(t, 0))).transpose();
    const Eigen::Matrix3d J = Dm * R[t].inverse();
    const double det = J.determinant();
    const double chi = 0.5 * (det + std::sqrt(eps * eps + det * det));
    const double f = J.squaredNorm() / std::pow(chi, 2.0 / 3.0), g = (det * det + 1) / chi;
    E += R[t].determinant() / 6.0 * ((1 - theta) * f + theta * g);
  }
  return E;
}

TEST(Untangle, GradientMatchesFiniteDifferences2D) {
  Planar p = planar_grid(4);
  const auto R = own_reference(p.X, p.F);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  for (Index v = 0; v < p.X.rows(); ++v) p.X.row(v) += Eigen::RowVector2d(u(rng), u(rng));
  for (double eps : {1.0, 0.05}) {
    const double theta = 0.3;
    Points2 G;
    const double E = untangle_energy(p.X, p.F, R, {}, theta, eps, &G);
    EXPECT_NEAR(E, reference_energy_2d(p.X, p.F, R, theta, eps), 1e-12 * std::abs(E));
    const double h = 1e-6;
    double err = 0, scale = 0;
    for (Index v = 0; v < p.X.rows(); ++v)
      for (int d = 0; d < 2; ++d) {
        Points2 Xp = p.X, Xm = p.X;
        Xp(v, d) += h;
        Xm(v, d) -= h;
        const double fd = (untangle_energy(Xp, p.F, R, {}, theta, eps) -
                           untangle_energy(Xm, p.F, R, {}, theta, eps)) / (2 * h);
        err = std::max(err, std::abs(fd - G(v, d)));
        scale = std::max(scale, std::abs(G(v, d)));
      }
    EXPECT_LT(err, 1e-6 * scale) << "eps " << eps;
  }
}

TEST(Untangle, GradientMatchesFiniteDifferences3D) {
  TetCubeOptions o;
  o.cells = 2;
  TetMesh m = make_tet_cube(o);
  const auto R = own_reference(m.V, m.T);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.15, 0.15);
  for (Index v = 0; v < m.V.rows(); ++v) m.V.row(v) += Eigen::RowVector3d(u(rng), u(rng), u(rng));
  std::vector<double> w(m.T.rows());
  for (size_t t = 0; t < w.size(); ++t) w[t] = 1.0 + 0.1 * static_cast<double>(t % 5);
  for (double eps : {1.0, 0.05}) {
    const double theta = 0.5;
    Points3 G;
    const double E = untangle_energy(m.V, m.T, R, {}, theta, eps, &G);
    EXPECT_NEAR(E, reference_energy_3d(m.V, m.T, R, theta, eps), 1e-12 * std::abs(E));
    Points3 Gw;
    untangle_energy(m.V, m.T, R, w, theta, eps, &Gw);
    const double h = 1e-6;
    double err = 0, scale = 0;
    for (Index v = 0; v < m.V.rows(); ++v)
      for (int d = 0; d < 3; ++d) {
        Points3 Xp = m.V, Xm = m.V;
        Xp(v, d) += h;
        Xm(v, d) -= h;
        const double fd = (untangle_energy(Xp, m.T, R, w, theta, eps) -
                           untangle_energy(Xm, m.T, R, w, theta, eps)) / (2 * h);
        err = std::max(err, std::abs(fd - Gw(v, d)));
        scale = std::max(scale, std::abs(Gw(v, d)));
      }
    EXPECT_LT(err, 1e-6 * scale) << "eps " << eps;
  }
}

TEST(Untangle, ScrambledGridBecomesFoldFree) {
  Planar p = planar_grid(12);
  const auto R = own_reference(p.X, p.F);
  const Points2 original = p.X;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.05, 0.95);
  std::uniform_int_distribution<Index> pick(0, static_cast<Index>(p.X.rows()) - 1);
  int moved = 0;
  while (moved < 12) {
    const Index v = pick(rng);
    if (p.boundary[v]) continue;
    p.X.row(v) = Eigen::RowVector2d(u(rng), u(rng));
    ++moved;
  }
  const Index before = count_nonpositive(p.X, p.F);
  ASSERT_GT(before, 10);
  const UntangleResult r = untangle_triangles(p.X, p.F, R, p.boundary);
  EXPECT_EQ(r.inverted_before, before);
  EXPECT_EQ(r.inverted_after, 0);
  EXPECT_EQ(count_nonpositive(p.X, p.F), 0);
  EXPECT_GT(r.min_det_after, 0);
  EXPECT_TRUE(std::isfinite(r.energy));
  for (Index v = 0; v < p.X.rows(); ++v)
    if (p.boundary[v]) {
      EXPECT_EQ(p.X(v, 0), original(v, 0));
      EXPECT_EQ(p.X(v, 1), original(v, 1));
    }
}

TEST(Untangle, ScrambledDiskWithAreaWeightBecomesFoldFree) {
  DiskOptions o;
  o.rings = 10;
  const SurfaceMesh m = make_disk(o);
  Points2 X = m.V.leftCols<2>();
  const auto R = own_reference(X, m.F);
  std::vector<char> fixed(X.rows(), 0);
  for (Index v = X.rows() - 6 * o.rings; v < X.rows(); ++v) fixed[v] = 1;
  // Fold a whole region: interior vertices of rings 3..6 reflected through the centre line.
  for (Index v = 0; v < X.rows(); ++v)
    if (!fixed[v] && X.row(v).norm() > 0.3 && X.row(v).norm() < 0.6 && X(v, 0) > 0)
      X(v, 0) = -X(v, 0);
  ASSERT_GT(count_nonpositive(X, m.F), 10);
  UntangleOptions opt;
  opt.theta = 0.9;
  const UntangleResult r = untangle_triangles(X, m.F, R, fixed, {}, opt);
  EXPECT_EQ(r.inverted_after, 0);
  EXPECT_EQ(count_nonpositive(X, m.F), 0);
}

TEST(Untangle, ScrambledTetCubeBecomesFoldFree) {
  TetCubeOptions o;
  o.cells = 5;
  TetMesh m = make_tet_cube(o);
  const auto R = own_reference(m.V, m.T);
  const auto fixed = tet_boundary(m, o.cells);
  const Points3 original = m.V;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.1, 0.9);
  int moved = 0;
  for (Index v = 0; v < m.V.rows() && moved < 10; v += 3)
    if (!fixed[v]) {
      m.V.row(v) = Eigen::RowVector3d(u(rng), u(rng), u(rng));
      ++moved;
    }
  const Index before = count_nonpositive(m.V, m.T);
  ASSERT_GT(before, 10);
  const UntangleResult r = untangle_tetrahedra(m.V, m.T, R, fixed);
  EXPECT_EQ(r.inverted_before, before);
  EXPECT_EQ(r.inverted_after, 0);
  EXPECT_EQ(count_nonpositive(m.V, m.T), 0);
  for (Index v = 0; v < m.V.rows(); ++v)
    if (fixed[v]) {
      for (int d = 0; d < 3; ++d) EXPECT_EQ(m.V(v, d), original(v, d));
    }
}

TEST(Untangle, ScrambledTetBallBecomesFoldFree) {
  TetBallOptions o;
  o.half_cells = 3;
  TetMesh m = make_tet_ball(o);
  const auto R = own_reference(m.V, m.T);
  std::vector<char> fixed(m.V.rows(), 0);
  for (Index v = 0; v < m.V.rows(); ++v) fixed[v] = m.V.row(v).norm() > 1 - 1e-9;
  std::mt19937 rng(9);
  std::normal_distribution<double> nd(0.0, 0.25);
  for (Index v = 0; v < m.V.rows(); ++v)
    if (!fixed[v] && v % 4 == 0) m.V.row(v) = Eigen::RowVector3d(nd(rng), nd(rng), nd(rng));
  ASSERT_GT(count_nonpositive(m.V, m.T), 10);
  const UntangleResult r = untangle_tetrahedra(m.V, m.T, R, fixed);
  EXPECT_EQ(r.inverted_after, 0);
  EXPECT_EQ(count_nonpositive(m.V, m.T), 0);
}

TEST(Untangle, ReferenceConfigurationStaysPut) {
  Planar p = planar_grid(6);
  GridOptions go;
  go.nx = go.ny = 6;
  go.jitter = 0.15;
  go.alternate_diagonals = true;
  p.X = make_grid(go).V.leftCols<2>();
  const auto R = own_reference(p.X, p.F);
  const Points2 start = p.X;
  const UntangleResult r = untangle_triangles(p.X, p.F, R, p.boundary);
  EXPECT_EQ(r.inverted_after, 0);
  EXPECT_LT((p.X - start).cwiseAbs().maxCoeff(), 1e-6);

  TetCubeOptions o;
  o.cells = 3;
  o.jitter = 0.08;
  TetMesh m = make_tet_cube(o);
  const auto R3 = own_reference(m.V, m.T);
  const Points3 start3 = m.V;
  untangle_tetrahedra(m.V, m.T, R3, tet_boundary(m, o.cells));
  EXPECT_LT((m.V - start3).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(Untangle, InvertedElementsWithEveryVertexFixedAreCounted) {
  Planar p = planar_grid(6);
  const auto R = own_reference(p.X, p.F);
  // Fix interior vertex 8 = (1, 1) too and move it out of the square: the faces it shares
  // with the boundary corner are inverted with every vertex fixed.
  p.boundary[8] = 1;
  p.X.row(8) = Eigen::RowVector2d(-0.05, -0.05);
  // And scramble a free vertex far from it.
  p.X.row(24) = Eigen::RowVector2d(0.9, 0.1);
  const Index fixed_inverted = [&] {
    Index n = 0;
    for (Index t = 0; t < p.F.rows(); ++t) {
      bool all = p.boundary[p.F(t, 0)] && p.boundary[p.F(t, 1)] && p.boundary[p.F(t, 2)];
      n += all && !(signed_area2(p.X, p.F, t) > 0);
    }
    return n;
  }();
  ASSERT_GT(fixed_inverted, 0);
  const UntangleResult r = untangle_triangles(p.X, p.F, R, p.boundary);
  EXPECT_EQ(r.inverted_fixed, fixed_inverted);
  EXPECT_EQ(r.inverted_after, count_nonpositive(p.X, p.F));
  EXPECT_GE(r.inverted_after, r.inverted_fixed);
  // The free vertex far from the fixed fold is untangled.
  for (Index t = 0; t < p.F.rows(); ++t) {
    const bool touches = p.F(t, 0) == 24 || p.F(t, 1) == 24 || p.F(t, 2) == 24;
    if (touches) EXPECT_GT(signed_area2(p.X, p.F, t), 0);
  }
}

TEST(Untangle, InvalidInputThrows) {
  Planar p = planar_grid(3);
  auto R = own_reference(p.X, p.F);
  auto expect_error = [](auto&& f, const char* word) {
    try {
      f();
      ADD_FAILURE() << "no exception";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
    }
  };
  expect_error([&] {
    auto R2 = R;
    R2.pop_back();
    untangle_triangles(p.X, p.F, R2, p.boundary);
  }, "reference");
  expect_error([&] {
    std::vector<char> f(p.X.rows() - 1, 0);
    untangle_triangles(p.X, p.F, R, f);
  }, "fixed");
  expect_error([&] {
    auto R2 = R;
    R2[2].col(0).swap(R2[2].col(1));
    untangle_triangles(p.X, p.F, R2, p.boundary);
  }, "determinant");
  expect_error([&] {
    Points2 X = p.X;
    X(5, 1) = std::nan("");
    untangle_triangles(X, p.F, R, p.boundary);
  }, "non-finite");
  expect_error([&] {
    std::vector<double> w(3, 1.0);
    untangle_triangles(p.X, p.F, R, p.boundary, w);
  }, "weights");
  expect_error([&] { scaled_reference_triangles(p.X, p.F, std::vector<double>(p.F.rows(), -1.0)); },
               "target area");
  TetMesh m = make_tet_cube({});
  auto R3 = own_reference(m.V, m.T);
  R3[0] = -R3[0];
  expect_error([&] { untangle_tetrahedra(m.V, m.T, R3, std::vector<char>(m.V.rows(), 0)); },
               "determinant");
}

TEST(Untangle, ScaledReferencesHaveTargetMeasuresAndShapeAngles) {
  GridOptions go;
  go.nx = go.ny = 4;
  go.jitter = 0.15;
  const SurfaceMesh g = make_grid(go);
  Points2 S = g.V.leftCols<2>();
  // Fold one vertex so that some faces of the shape are inverted.
  S.row(6) = S.row(0);
  std::vector<double> area(g.F.rows());
  for (size_t t = 0; t < area.size(); ++t) area[t] = 0.01 * (1 + static_cast<double>(t % 7));
  const auto R = scaled_reference_triangles(S, g.F, area);
  auto angle = [](const Vector2d& a, const Vector2d& b) {
    return std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b));
  };
  for (Index t = 0; t < g.F.rows(); ++t) {
    EXPECT_NEAR(0.5 * R[t].determinant(), area[t], 1e-14);
    const Vector2d e1 = (S.row(g.F(t, 1)) - S.row(g.F(t, 0))).transpose();
    const Vector2d e2 = (S.row(g.F(t, 2)) - S.row(g.F(t, 0))).transpose();
    const double shape_area = 0.5 * (e1.x() * e2.y() - e1.y() * e2.x());
    const double ref_angle = angle(R[t].col(0), R[t].col(1));
    if (shape_area > 1e-9) {
      EXPECT_NEAR(ref_angle, angle(e1, e2), 1e-12);
      const double ratio = R[t].col(0).norm() / e1.norm();
      EXPECT_NEAR(R[t].col(1).norm() / e2.norm(), ratio, 1e-12 * ratio);
    } else {
      // Equilateral: every angle 60°.
      EXPECT_NEAR(ref_angle, M_PI / 3, 1e-12);
      EXPECT_NEAR(R[t].col(0).norm(), R[t].col(1).norm(), 1e-12);
    }
  }

  TetCubeOptions o;
  o.cells = 2;
  o.jitter = 0.08;
  TetMesh m = make_tet_cube(o);
  m.V.row(13) = m.V.row(0);  // degenerate/inverted tets around vertex 13
  std::vector<double> vol(m.T.rows());
  for (size_t t = 0; t < vol.size(); ++t) vol[t] = 0.002 * (1 + static_cast<double>(t % 3));
  const auto R3 = scaled_reference_tetrahedra(m.V, m.T, vol);
  int regular = 0;
  for (Index t = 0; t < m.T.rows(); ++t) {
    EXPECT_NEAR(R3[t].determinant() / 6.0, vol[t], 1e-14);
    Eigen::Matrix3d Dm;
    for (int i = 0; i < 3; ++i) Dm.col(i) = (m.V.row(m.T(t, i + 1)) - m.V.row(m.T(t, 0))).transpose();
    if (Dm.determinant() > 1e-9) {
      // Uniform scaling: R = s·Dm.
      const double s = std::cbrt(vol[t] / (Dm.determinant() / 6.0));
      EXPECT_LT((R3[t] - s * Dm).norm(), 1e-12 * s * Dm.norm());
    } else {
      ++regular;
      // Regular tetrahedron: all six edges equal.
      std::vector<Vector3d> p = {Vector3d::Zero(), R3[t].col(0), R3[t].col(1), R3[t].col(2)};
      const double e = (p[1] - p[0]).norm();
      for (int i = 0; i < 4; ++i)
        for (int j = i + 1; j < 4; ++j) EXPECT_NEAR((p[i] - p[j]).norm(), e, 1e-12 * e);
    }
  }
  EXPECT_GT(regular, 0);
}

TEST(Untangle, ResultDoesNotDependOnThreadCount) {
  Planar p = planar_grid(10);
  const auto R = own_reference(p.X, p.F);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(0.1, 0.9);
  for (Index v : {25, 40, 57, 70}) p.X.row(v) = Eigen::RowVector2d(u(rng), u(rng));
  Points2 A = p.X, B = p.X;
  UntangleOptions o1, o2;
  o1.threads = 1;
  o2.threads = 2;
  untangle_triangles(A, p.F, R, p.boundary, {}, o1);
  untangle_triangles(B, p.F, R, p.boundary, {}, o2);
  EXPECT_EQ((A - B).cwiseAbs().maxCoeff(), 0.0);
}

// A hole's loop bunched on one arc of its circle (as an OT centroid step can leave it) folds
// the faces around it; sliding on the circle spreads it again, each vertex staying on it.
TEST(Untangle, LoopSlidingOnItsCircleUnfolds) {
  AnnulusOptions o;
  o.inner_radius = 0.3;
  o.layers = 5;
  o.segments = 24;
  const SurfaceMesh m = make_annulus(o);
  const Points2 rest = m.V.leftCols<2>();
  const auto R = own_reference(rest, m.F);
  const Index seg = o.segments, n = rest.rows();
  std::vector<char> fixed(n, 0);
  SlidingConstraints sliding;
  sliding.on.assign(n, -1);
  sliding.center = {Vector3d::Zero()};
  sliding.radius = {o.inner_radius};
  for (Index s = 0; s < seg; ++s) {
    fixed[o.layers * seg + s] = 1;  // outer circle
    sliding.on[s] = 0;               // inner circle
  }
  // The inner loop bunched towards one point of its circle (angles 2π (s/24)³, still once
  // around), off it by 5 % radially.
  Points2 X = rest;
  const double a0 = std::atan2(rest(0, 1), rest(0, 0));
  for (Index s = 0; s < seg; ++s) {
    const double a = a0 + 2 * std::numbers::pi * std::pow(static_cast<double>(s) / seg, 3);
    X.row(s) = 1.05 * o.inner_radius * Eigen::RowVector2d(std::cos(a), std::sin(a));
  }
  ASSERT_GT(count_nonpositive(X, m.F), 5);
  const UntangleResult r = untangle_triangles(X, m.F, R, fixed, {}, {}, sliding);
  EXPECT_GT(r.inverted_before, 0);
  EXPECT_EQ(r.inverted_after, 0);
  EXPECT_EQ(r.order_inverted_after, 0);
  EXPECT_EQ(count_nonpositive(X, m.F), 0);
  // on the circle, in their original cyclic order, the outer circle untouched
  std::vector<double> angle(seg);
  for (Index s = 0; s < seg; ++s) {
    EXPECT_NEAR(X.row(s).norm(), o.inner_radius, 1e-12);
    angle[s] = std::atan2(X(s, 1), X(s, 0));
  }
  // once around, spread again: every gap near the even one (the reference's)
  const double even = 2 * std::numbers::pi / seg;
  double total = 0;
  for (Index s = 0; s < seg; ++s) {
    double d = angle[(s + 1) % seg] - angle[s];
    while (d <= -std::numbers::pi) d += 2 * std::numbers::pi;
    while (d > std::numbers::pi) d -= 2 * std::numbers::pi;
    EXPECT_GT(d, 0.5 * even) << "loop vertex " << s;
    EXPECT_LT(d, 1.5 * even) << "loop vertex " << s;
    total += d;
  }
  EXPECT_NEAR(total, 2 * std::numbers::pi, 1e-9);
  for (Index s = 0; s < seg; ++s) {
    EXPECT_EQ(X(o.layers * seg + s, 0), rest(o.layers * seg + s, 0));
    EXPECT_EQ(X(o.layers * seg + s, 1), rest(o.layers * seg + s, 1));
  }
}

// A map already at its reference stays put with its loops sliding (the tangent-coordinate
// gradient vanishes there) and with the order elements added.
TEST(Untangle, SlidingReferenceConfigurationStaysPut) {
  AnnulusOptions o;
  o.inner_radius = 0.4;
  o.layers = 4;
  o.segments = 20;
  o.jitter = 0.1;
  const SurfaceMesh m = make_annulus(o);
  Points2 X = m.V.leftCols<2>();
  const auto R = own_reference(X, m.F);
  const Points2 start = X;
  std::vector<char> fixed(X.rows(), 0);
  SlidingConstraints sliding;
  sliding.on.assign(X.rows(), -1);
  sliding.center = {Vector3d::Zero(), Vector3d::Zero()};
  sliding.radius = {o.inner_radius, 1.0};
  for (Index s = 0; s < o.segments; ++s) {
    sliding.on[s] = 0;
    sliding.on[o.layers * o.segments + s] = 1;
  }
  sliding.order_weight = 0;  // the order elements' even spread is not this jittered rest
  const UntangleResult r = untangle_triangles(X, m.F, R, fixed, {}, {}, sliding);
  EXPECT_EQ(r.inverted_after, 0);
  EXPECT_LT((X - start).cwiseAbs().maxCoeff(), 1e-6);
}

// The boundary of a ball crowded towards its north pole inverts tets under the cap; with the
// boundary vertices sliding on the sphere the untangler unfolds them, keeping |x| = 1.
TEST(Untangle, BoundarySlidingOnTheSphereUnfoldsABall) {
  TetBallOptions o;
  o.half_cells = 3;
  TetMesh m = make_tet_ball(o);
  const auto R = own_reference(m.V, m.T);
  const Index n = m.V.rows();
  std::vector<char> fixed(n, 0);
  SlidingConstraints sliding;
  sliding.on.assign(n, -1);
  sliding.center = {Vector3d::Zero()};
  sliding.radius = {1.0};
  for (Index v = 0; v < n; ++v) {
    const Vector3d p = m.V.row(v);
    if (p.norm() < 1 - 1e-9) continue;
    sliding.on[v] = 0;
    if (p.z() > 0) {  // polar angle halved: the upper hemisphere bunched at the pole
      const double phi = std::acos(std::clamp(p.z(), -1.0, 1.0)), lon = std::atan2(p.y(), p.x());
      const double q = 0.4 * phi;
      m.V.row(v) = Eigen::RowVector3d(std::sin(q) * std::cos(lon), std::sin(q) * std::sin(lon),
                                      std::cos(q));
    }
  }
  ASSERT_GT(count_nonpositive(m.V, m.T), 5);
  const UntangleResult r = untangle_tetrahedra(m.V, m.T, R, fixed, {}, {}, sliding);
  EXPECT_EQ(r.inverted_after, 0);
  EXPECT_EQ(r.order_inverted_after, 0);
  EXPECT_EQ(count_nonpositive(m.V, m.T), 0);
  for (Index v = 0; v < n; ++v)
    if (sliding.on[v] == 0) EXPECT_NEAR(m.V.row(v).norm(), 1.0, 1e-12) << "vertex " << v;
}

// Mean |log(v_t / τ_t)| of X against the reference volumes τ_t = det R_t / 6, recomputed.
double mean_log_volume_error(const Points3& X, const Tetrahedra& T,
                             const std::vector<Eigen::Matrix3d>& R) {
  double s = 0;
  for (Index t = 0; t < T.rows(); ++t) s += std::abs(std::log(signed_volume6(X, T, t) / R[t].determinant()));
  return s / static_cast<double>(T.rows());
}

// The whole-ball stage of the volume-preserving map: references of prescribed volumes (here
// graded along x by a factor 3 across the ball, shapes those of the input), the boundary
// sliding on the sphere from a start whose cap is bunched at the pole. θ weighted toward
// volume ends fold-free with the volumes close to their targets, far closer than the
// untangling default θ = 1/128.
TEST(Untangle, VolumeWeightedThetaMatchesTargetVolumesWhileSliding) {
  TetBallOptions o;
  o.half_cells = 3;
  const TetMesh ball = make_tet_ball(o);
  const Index n = ball.V.rows(), m = ball.T.rows();
  // target volumes ∝ input volume × (1 + x̄) (x̄ the tet centroid's x), Σ = the input's
  std::vector<double> target(m);
  double sum_in = 0, sum_t = 0;
  for (Index t = 0; t < m; ++t) {
    double cx = 0;
    for (int k = 0; k < 4; ++k) cx += ball.V(ball.T(t, k), 0) / 4;
    const double v = signed_volume6(ball.V, ball.T, t) / 6;
    ASSERT_GT(v, 0);
    target[t] = v * (2 + cx);
    sum_in += v, sum_t += target[t];
  }
  for (double& v : target) v *= sum_in / sum_t;
  const auto R = scaled_reference_tetrahedra(ball.V, ball.T, target);
  Points3 start = ball.V;
  SlidingConstraints sliding;
  sliding.on.assign(n, -1);
  sliding.center = {Vector3d::Zero()};
  sliding.radius = {1.0};
  for (Index v = 0; v < n; ++v) {
    const Vector3d p = ball.V.row(v);
    if (p.norm() < 1 - 1e-9) continue;
    sliding.on[v] = 0;
    if (p.z() > 0) {
      const double phi = std::acos(std::clamp(p.z(), -1.0, 1.0)), lon = std::atan2(p.y(), p.x());
      const double q = 0.4 * phi;
      start.row(v) = Eigen::RowVector3d(std::sin(q) * std::cos(lon), std::sin(q) * std::sin(lon),
                                        std::cos(q));
    }
  }
  ASSERT_GT(count_nonpositive(start, ball.T), 5);
  const std::vector<char> fixed(n, 0);
  double error[2];
  for (int k = 0; k < 2; ++k) {
    UntangleOptions uo;
    uo.theta = k == 0 ? 1.0 / 128 : 0.99;
    uo.max_outer_iterations = 100;
    uo.lbfgs_iterations = 300;
    Points3 X = start;
    const UntangleResult r = untangle_tetrahedra(X, ball.T, R, fixed, {}, uo, sliding);
    EXPECT_EQ(r.inverted_after, 0) << "theta " << uo.theta;
    EXPECT_EQ(r.order_inverted_after, 0);
    ASSERT_EQ(count_nonpositive(X, ball.T), 0);
    for (Index v = 0; v < n; ++v)
      if (sliding.on[v] == 0) EXPECT_NEAR(X.row(v).norm(), 1.0, 1e-12);
    error[k] = mean_log_volume_error(X, ball.T, R);
  }
  // the start: the input volumes against the graded targets
  const double input_error = mean_log_volume_error(ball.V, ball.T, R);
  EXPECT_LT(error[1], 0.5 * error[0]) << "theta 1/128: " << error[0];
  EXPECT_LT(error[1], 0.5 * input_error);
}

TEST(Untangle, InvalidSlidingThrows) {
  Planar p = planar_grid(3);
  const auto R = own_reference(p.X, p.F);
  const Index n = p.X.rows();
  auto attempt = [&](const SlidingConstraints& s) {
    Points2 X = p.X;
    untangle_triangles(X, p.F, R, p.boundary, {}, {}, s);
  };
  SlidingConstraints s;
  s.on.assign(n - 1, -1);
  s.center = {Vector3d::Zero()};
  s.radius = {1.0};
  EXPECT_THROW(attempt(s), InputError);  // one entry short
  s.on.assign(n, -1);
  s.on[5] = 1;
  EXPECT_THROW(attempt(s), InputError);  // no sphere 1
  s.on[5] = 0;
  s.radius = {0.0};
  EXPECT_THROW(attempt(s), InputError);  // radius 0
  s.radius = {1.0};
  s.center = {Vector3d(p.X(5, 0), p.X(5, 1), 0)};
  EXPECT_THROW(attempt(s), InputError);  // vertex at the centre
}

}  // namespace
}  // namespace brenier
