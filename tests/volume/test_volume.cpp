// Tests of the volume module: tetgen wrapper, boundary maps, harmonic / ACAP / E_s maps.
// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <random>
#include <set>

#include "brenier/check/self_intersections.h"
#include "brenier/core/error.h"
#include "brenier/geometry/areas_volumes.h"
#include "brenier/io/mesh_io.h"
#include "brenier/mesh/generators.h"
#include "brenier/mesh/topology.h"
#include "brenier/metrics/jacobian.h"
#include "brenier/metrics/volume_distortion.h"
#include "brenier/volume/boundary_map.h"
#include "brenier/volume/tetrahedralize.h"
#include "brenier/volume/volumetric_map.h"
#include "test_support.h"

namespace brenier {
namespace {

Eigen::Matrix3d random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> g;
  Eigen::Quaterniond q(g(rng), g(rng), g(rng), g(rng));
  return q.normalized().toRotationMatrix();
}

BoundaryMap affine_boundary(const TetMesh& m, const Eigen::Matrix3d& A, const Eigen::Vector3d& c) {
  BoundaryMap b;
  b.vertices = tet_boundary_vertices(m);
  b.positions.resize(b.vertices.size(), 3);
  for (std::size_t k = 0; k < b.vertices.size(); ++k)
    b.positions.row(k) = (A * m.V.row(b.vertices[k]).transpose() + c).transpose();
  return b;
}

double max_affine_error(const TetMesh& m, const Points3& X, const Eigen::Matrix3d& A,
                        const Eigen::Vector3d& c) {
  double e = 0;
  for (Index v = 0; v < m.num_vertices(); ++v)
    e = std::max(e, (X.row(v).transpose() - (A * m.V.row(v).transpose() + c)).norm());
  return e;
}

TetMesh jittered_cube() {
  TetCubeOptions o;
  o.cells = 4;
  o.jitter = 0.08;
  o.seed = 7;
  return make_tet_cube(o);
}

TEST(Tetrahedralize, KeepsSurfaceVerticesAndTriangles) {
  if (!tetgen_available()) GTEST_SKIP() << "tetgen not installed";
  IcosphereOptions io;
  io.subdivisions = 2;
  SurfaceMesh s = make_icosphere(io);
  // Stretch it so that the surface is not symmetric.
  for (Index i = 0; i < s.V.rows(); ++i) s.V(i, 0) *= 1.7;
  const TetrahedralizeResult r = tetrahedralize(s);
  ASSERT_EQ(r.surface_vertices, s.V.rows());
  ASSERT_GE(r.mesh.V.rows(), s.V.rows());
  for (Index i = 0; i < s.V.rows(); ++i)
    for (int a = 0; a < 3; ++a) ASSERT_EQ(r.mesh.V(i, a), s.V(i, a)) << "vertex " << i;
  // Positively oriented tets, volume close to the enclosed volume (divergence theorem).
  const VectorXd vol = tet_signed_volumes(r.mesh.V, r.mesh.T);
  EXPECT_GT(vol.minCoeff(), 0);
  double enclosed = 0;
  for (Index f = 0; f < s.F.rows(); ++f)
    enclosed += s.V.row(s.F(f, 0)).dot(s.V.row(s.F(f, 1)).cross(s.V.row(s.F(f, 2)))) / 6;
  EXPECT_NEAR(vol.sum(), enclosed, 1e-12 * enclosed);
  // The boundary is exactly the input triangles.
  std::vector<Index> s2t;
  const SurfaceMesh b = boundary_surface(r.mesh, &s2t);
  std::set<std::array<Index, 3>> want, got;
  for (Index f = 0; f < s.F.rows(); ++f) {
    std::array<Index, 3> a = {s.F(f, 0), s.F(f, 1), s.F(f, 2)};
    std::sort(a.begin(), a.end());
    want.insert(a);
  }
  for (Index f = 0; f < b.F.rows(); ++f) {
    std::array<Index, 3> a = {s2t[b.F(f, 0)], s2t[b.F(f, 1)], s2t[b.F(f, 2)]};
    std::sort(a.begin(), a.end());
    got.insert(a);
  }
  EXPECT_EQ(want, got);
}

TEST(Tetrahedralize, SplitsEdgesAcrossAThinSlab) {
  // A disc-like slab (an icosphere squashed to 1/20 of its height): tetgen joins its two
  // faces by edges across it. By default those are split at their midpoints; the surface
  // vertices and the enclosed volume stay, and no tet keeps four surface vertices unless all
  // its edges are surface edges.
  if (!tetgen_available()) GTEST_SKIP() << "tetgen not installed";
  IcosphereOptions io;
  io.subdivisions = 2;
  SurfaceMesh s = make_icosphere(io);
  for (Index i = 0; i < s.V.rows(); ++i) s.V(i, 2) *= 0.05;
  TetrahedralizeOptions keep;
  keep.split_spanning_edges = false;
  const TetrahedralizeResult raw = tetrahedralize(s, keep);
  const TetrahedralizeResult r = tetrahedralize(s);
  const Index n = s.V.rows();
  // Interior edges between two surface vertices, counted here: surface edges are the input's.
  std::set<std::pair<Index, Index>> surface_edges;
  for (Index f = 0; f < s.F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      surface_edges.insert(std::minmax(s.F(f, k), s.F(f, (k + 1) % 3)));
  auto spanning = [&](const TetMesh& M) {
    std::set<std::pair<Index, Index>> out;
    for (Index t = 0; t < M.num_tets(); ++t)
      for (int a = 0; a < 4; ++a)
        for (int b = a + 1; b < 4; ++b) {
          const auto e = std::minmax(M.T(t, a), M.T(t, b));
          if (e.first < n && e.second < n && !surface_edges.count(e)) out.insert(e);
        }
    return out;
  };
  ASSERT_FALSE(spanning(raw.mesh).empty());
  EXPECT_EQ(raw.split.split_edges, 0);
  EXPECT_EQ(r.split.split_edges, static_cast<Index>(spanning(raw.mesh).size()));
  EXPECT_TRUE(spanning(r.mesh).empty());
  EXPECT_EQ(r.steiner_vertices, raw.steiner_vertices + r.split.split_edges);
  EXPECT_EQ(r.mesh.V.topRows(n), s.V);
  const VectorXd v0 = tet_signed_volumes(raw.mesh.V, raw.mesh.T),
                 v1 = tet_signed_volumes(r.mesh.V, r.mesh.T);
  EXPECT_GT(v1.minCoeff(), 0);
  EXPECT_NEAR(v1.sum(), v0.sum(), 1e-12 * v0.sum());
}

TEST(Tetrahedralize, MissingProgramIsAClearError) {
  TetrahedralizeOptions o;
  o.executable = "brenier-no-such-tetgen-program";
  EXPECT_FALSE(tetgen_available(o.executable));
  try {
    tetrahedralize(make_icosphere({1, 1.0}), o);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not found"), std::string::npos) << e.what();
  }
}

TEST(Tetrahedralize, SelfIntersectingSurfaceFails) {
  if (!tetgen_available()) GTEST_SKIP() << "tetgen not installed";
  // Two overlapping spheres in one surface: facets intersect.
  const SurfaceMesh a = make_icosphere({1, 1.0});
  SurfaceMesh s;
  s.V.resize(2 * a.V.rows(), 3);
  s.F.resize(2 * a.F.rows(), 3);
  s.V.topRows(a.V.rows()) = a.V;
  s.V.bottomRows(a.V.rows()) = a.V;
  s.V.bottomRows(a.V.rows()).col(0).array() += 0.7;
  s.F.topRows(a.F.rows()) = a.F;
  s.F.bottomRows(a.F.rows()) = a.F.array() + static_cast<Index>(a.V.rows());
  EXPECT_THROW(tetrahedralize(s), Error);
}

TEST(HarmonicMap, ReproducesAffineBoundaryData) {
  const TetMesh m = jittered_cube();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::Matrix3d A;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) A(i, j) = u(rng) + (i == j ? 2 : 0);
  const Eigen::Vector3d c(0.3, -0.2, 1.1);
  const BoundaryMap b = affine_boundary(m, A, c);
  ASSERT_LT(b.vertices.size(), static_cast<std::size_t>(m.num_vertices()));
  for (VolumeSolver s : {VolumeSolver::Cholmod, VolumeSolver::JacobiCg}) {
    VolumeMapOptions o;
    o.method = VolumeMethod::Harmonic;
    o.solver = s;
    o.pcg.tolerance = 1e-13;
    const VolumeMapResult r = volume_map(m, b, o);
    EXPECT_LT(max_affine_error(m, r.image, A, c), 1e-10) << to_string(s);
  }
}

TEST(VolumeMap, IdentityOfBallGivesTwo) {
  TetBallOptions bo;
  bo.half_cells = 3;
  const TetMesh m = make_tet_ball(bo);
  BoundaryMapOptions opt;
  opt.sphere = SphereMethod::Radial;
  const BoundaryMap b = map_boundary(m, VolumeCodomain::Ball, opt);
  for (VolumeMethod method :
       {VolumeMethod::Harmonic, VolumeMethod::Acap, VolumeMethod::ScaledRotation}) {
    VolumeMapOptions o;
    o.method = method;
    const VolumeMapResult r = volume_map(m, b, o);
    EXPECT_LT(max_affine_error(m, r.image, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()),
              1e-12);
    const VolumeMapMetrics q = volume_map_metrics(m.V, m.T, r.image);
    EXPECT_NEAR(q.e_angle, 2.0, 1e-12) << to_string(method);
    EXPECT_NEAR(q.e_volume, 2.0, 1e-12) << to_string(method);
    EXPECT_EQ(q.inverted_tets, 0);
  }
}

TEST(AcapMap, ReproducesSimilarities) {
  const TetMesh m = jittered_cube();
  std::mt19937 rng(11);
  const Eigen::Matrix3d Q = random_rotation(rng);
  for (double scale : {1.0, 2.5, 0.3}) {
    const Eigen::Matrix3d A = scale * Q;
    const Eigen::Vector3d c(-1, 2, 0.5);
    const BoundaryMap b = affine_boundary(m, A, c);
    for (VolumeSolver s :
         {VolumeSolver::Cholmod, VolumeSolver::JacobiCg, VolumeSolver::LaplacianPcg}) {
      VolumeMapOptions o;
      o.method = VolumeMethod::Acap;
      o.solver = s;
      o.pcg.tolerance = 1e-13;
      for (double omega : {0.5, 0.2, 0.8}) {
        o.omega = omega;
        const VolumeMapResult r = volume_map(m, b, o);
        EXPECT_LT(max_affine_error(m, r.image, A, c), 1e-9 * scale)
            << "scale " << scale << " omega " << omega << " " << to_string(s);
        EXPECT_LT(r.energy, 1e-18 + 1e-20 * scale * scale);
      }
    }
  }
}

// The ACAP energy recomputed independently: Jacobians from the metrics module, volumes from
// geometry, the generalized Cauchy–Riemann residual of R^T J written out by hand.
double reference_energy(const TetMesh& m, const std::vector<Eigen::Matrix3d>& R, double w,
                        const Points3& X) {
  const auto J = tet_jacobians(m.V, m.T, X);
  const VectorXd vol = tet_volumes(m.V, m.T);
  double e = 0;
  for (Index t = 0; t < m.num_tets(); ++t) {
    const Eigen::Matrix3d P = R[t].transpose() * J[t];
    double scaling = 0, orth = 0;
    for (int a = 0; a < 3; ++a) {
      const int b = (a + 1) % 3;
      scaling += std::pow(P(a, a) - P(b, b), 2);
      orth += std::pow(P(a, b) + P(b, a), 2);
    }
    e += vol(t) * (2 * w * scaling + 2 * (1 - w) * orth);
  }
  return e;
}

TEST(AcapOperator, SymmetricPsdAndGradientOfEnergy) {
  const TetMesh m = jittered_cube();
  std::mt19937 rng(5);
  std::vector<Eigen::Matrix3d> R(m.num_tets());
  for (auto& r : R) r = random_rotation(rng);
  const double w = 0.35;
  const SparseMatrix K = acap_operator(m.V, m.T, R, w);
  const Index N = 3 * m.num_vertices();
  ASSERT_EQ(K.rows(), N);
  const Eigen::MatrixXd Kd = Eigen::MatrixXd(K);
  EXPECT_LT((Kd - Kd.transpose()).cwiseAbs().maxCoeff(), 1e-14 * Kd.cwiseAbs().maxCoeff());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Kd);
  EXPECT_GT(es.eigenvalues().minCoeff(), -1e-11 * es.eigenvalues().maxCoeff());
  // Translations are in the kernel.
  for (int a = 0; a < 3; ++a) {
    VectorXd t = VectorXd::Zero(N);
    for (Index v = 0; v < m.num_vertices(); ++v) t(3 * v + a) = 1;
    EXPECT_LT((K * t).norm(), 1e-12 * Kd.norm());
  }
  // Energy and its gradient.
  std::normal_distribution<double> g;
  Points3 X = m.V;
  for (Index v = 0; v < X.rows(); ++v)
    for (int a = 0; a < 3; ++a) X(v, a) += 0.1 * g(rng);
  VectorXd f(N);
  for (Index v = 0; v < X.rows(); ++v) f.segment<3>(3 * v) = X.row(v).transpose();
  const double e_ref = reference_energy(m, R, w, X);
  EXPECT_NEAR(f.dot(K * f), e_ref, 1e-12 * e_ref);
  EXPECT_NEAR(acap_energy(m.V, m.T, R, w, X), e_ref, 1e-12 * e_ref);
  const VectorXd grad = 2 * (K * f);
  const double h = 1e-6;
  double max_err = 0, max_g = grad.cwiseAbs().maxCoeff();
  for (Index d = 0; d < N; d += 7) {
    Points3 Xp = X, Xm = X;
    Xp(d / 3, d % 3) += h;
    Xm(d / 3, d % 3) -= h;
    const double fd = (reference_energy(m, R, w, Xp) - reference_energy(m, R, w, Xm)) / (2 * h);
    max_err = std::max(max_err, std::abs(fd - grad(d)));
  }
  EXPECT_LT(max_err, 1e-6 * max_g);
}

TEST(AcapMap, MatchesDenseSolveOfTheFullOperator) {
  const TetMesh m = make_tet_ball({2, 1.0});
  const BoundaryMap b = map_boundary(m, VolumeCodomain::Cube);
  VolumeMapOptions o;
  o.omega = 0.4;
  o.polish_passes = 0;  // the linear solve itself
  const VolumeMapResult r = volume_map(m, b, o);
  const auto R = jacobian_rotations(m.V, m.T, r.harmonic_image);
  const Eigen::MatrixXd K = Eigen::MatrixXd(acap_operator(m.V, m.T, R, o.omega));
  std::vector<char> fixed(m.num_vertices(), 0);
  for (Index v : b.vertices) fixed[v] = 1;
  std::vector<Index> free_dofs, fixed_dofs;
  for (Index v = 0; v < m.num_vertices(); ++v)
    for (int a = 0; a < 3; ++a) (fixed[v] ? fixed_dofs : free_dofs).push_back(3 * v + a);
  Eigen::MatrixXd Kff(free_dofs.size(), free_dofs.size()), Kfb(free_dofs.size(), fixed_dofs.size());
  for (std::size_t i = 0; i < free_dofs.size(); ++i) {
    for (std::size_t j = 0; j < free_dofs.size(); ++j) Kff(i, j) = K(free_dofs[i], free_dofs[j]);
    for (std::size_t j = 0; j < fixed_dofs.size(); ++j) Kfb(i, j) = K(free_dofs[i], fixed_dofs[j]);
  }
  VectorXd fb(fixed_dofs.size());
  for (std::size_t j = 0; j < fixed_dofs.size(); ++j)
    fb(j) = r.image(fixed_dofs[j] / 3, fixed_dofs[j] % 3);
  const VectorXd x = Kff.ldlt().solve(-Kfb * fb);
  for (std::size_t i = 0; i < free_dofs.size(); ++i)
    EXPECT_NEAR(r.image(free_dofs[i] / 3, free_dofs[i] % 3), x(i), 1e-12);
}

TEST(VolumeMap, CubeCodomainAcapBeatsHarmonic) {
  TetBallOptions bo;
  bo.half_cells = 4;
  const TetMesh m = make_tet_ball(bo);
  const BoundaryMap b = map_boundary(m, VolumeCodomain::Cube);
  EXPECT_EQ(b.conflicts, 0);
  EXPECT_EQ(b.degenerate_faces, 0);
  // On the cube surface, with exactly one vertex at each corner.
  Index corners = 0;
  for (Index k = 0; k < b.positions.rows(); ++k) {
    EXPECT_DOUBLE_EQ(b.positions.row(k).cwiseAbs().maxCoeff(), 1.0);
    if ((b.positions.row(k).cwiseAbs().array() == 1.0).all()) ++corners;
  }
  EXPECT_EQ(corners, 8);
  VolumeMapOptions o;
  o.method = VolumeMethod::Harmonic;
  const VolumeMapResult h = volume_map(m, b, o);
  o.method = VolumeMethod::Acap;
  const VolumeMapResult a = volume_map(m, b, o);
  o.solver = VolumeSolver::JacobiCg;
  const VolumeMapResult acg = volume_map(m, b, o);
  EXPECT_LT((a.image - acg.image).cwiseAbs().maxCoeff(), 1e-7);
  o.solver = VolumeSolver::LaplacianPcg;
  const VolumeMapResult apc = volume_map(m, b, o);
  EXPECT_LT((a.image - apc.image).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_LT(apc.acap.iterations, acg.acap.iterations);
  const auto qh = volume_map_metrics(m.V, m.T, h.image);
  const auto qa = volume_map_metrics(m.V, m.T, a.image);
  EXPECT_LT(qa.e_angle, qh.e_angle);
  EXPECT_LT(qa.e_volume, qh.e_volume);
  EXPECT_LT(a.energy, a.initial_energy);
  o.method = VolumeMethod::ScaledRotation;
  o.solver = VolumeSolver::Cholmod;
  const VolumeMapResult s = volume_map(m, b, o);
  EXPECT_LT(s.energy, s.initial_energy);
  EXPECT_GE(s.es_iterations, 1);
}

TEST(VolumeMap, EllipsoidInBallThroughTetgen) {
  if (!tetgen_available()) GTEST_SKIP() << "tetgen not installed";
  SurfaceMesh s = make_icosphere({3, 1.0});
  for (Index i = 0; i < s.V.rows(); ++i) {
    s.V(i, 0) *= 1.6;
    s.V(i, 2) *= 0.8;
  }
  const TetMesh m = tetrahedralize(s).mesh;
  const BoundaryMap b = map_boundary(m, VolumeCodomain::Ball);
  EXPECT_EQ(b.sphere_used, SphereMethod::Conformal);
  for (Index k = 0; k < b.positions.rows(); ++k)
    EXPECT_NEAR(b.positions.row(k).norm(), 1.0, 1e-12);
  VolumeMapOptions o;
  o.method = VolumeMethod::Harmonic;
  const VolumeMapResult h = volume_map(m, b, o);
  o.method = VolumeMethod::Acap;
  const VolumeMapResult a = volume_map(m, b, o);
  for (Index k = 0; k < b.positions.rows(); ++k)
    EXPECT_EQ(a.image.row(b.vertices[k]), b.positions.row(k));
  const auto qh = volume_map_metrics(m.V, m.T, h.image);
  const auto qa = volume_map_metrics(m.V, m.T, a.image);
  EXPECT_LT(qa.e_angle, qh.e_angle);
  EXPECT_LT(qa.e_volume, qh.e_volume);
}

TEST(BoundaryMap, CorrespondenceFileRoundTrip) {
  const TetMesh m = jittered_cube();
  const BoundaryMap b = affine_boundary(m, 1.5 * Eigen::Matrix3d::Identity(), Eigen::Vector3d(1, 2, 3));
  test::TempDir tmp;
  write_boundary_correspondence(tmp / "corr.txt", b);
  const BoundaryMap r = read_boundary_correspondence(tmp / "corr.txt", m);
  EXPECT_EQ(r.vertices, b.vertices);
  EXPECT_EQ(r.positions, b.positions);
  test::write_text(tmp / "bad.txt", "0 1 2 3\n");
  EXPECT_THROW(read_boundary_correspondence(tmp / "bad.txt", m), InputError);
}

// ---- Trimmed energies (the paper's convention: drop the largest values up to 0.3 % volume)

TEST(VolumeMetricsTrimmed, DropsTheLargestValuesUpToTheVolumeFraction) {
  // [0,1]³ in 4³ cells (equal tet volumes): x ↦ x on x ≤ ½, stretched ×3 beyond.
  const TetMesh b = make_tet_cube({4, 1.0, 0.0, 1});
  Points3 img = b.V;
  for (Index i = 0; i < img.rows(); ++i)
    if (img(i, 0) > 0.5) img(i, 0) = 0.5 + 3 * (img(i, 0) - 0.5);
  const double e_stretch = 3 + 1.0 / 3;  // σ1/σ3 + σ3/σ1 with σ = (3, 1, 1)
  VolumeMetricsOptions o;
  o.trim_volume_fraction = 0.5 + 1e-9;  // the whole stretched half
  VolumeMapMetrics m = volume_map_metrics(b.V, b.T, img, o);
  EXPECT_NEAR(m.e_angle_trimmed, 2, 1e-12);
  EXPECT_NEAR(m.e_angle_trimmed_volume_fraction, 0.5, 1e-12);
  EXPECT_EQ(m.e_angle_trimmed_tets, b.T.rows() / 2);
  EXPECT_NEAR(m.e_angle_trim_value, e_stretch, 1e-12);
  // A quarter of the volume: 48 of the 96 stretched tets (volume 1/384 each) go.
  o.trim_volume_fraction = 0.25;
  m = volume_map_metrics(b.V, b.T, img, o);
  const double tet = 1.0 / 384;
  EXPECT_LE(m.e_angle_trimmed_volume_fraction, 0.25 + 1e-12);
  EXPECT_GT(m.e_angle_trimmed_volume_fraction, 0.25 - tet);
  const double kept = 1 - m.e_angle_trimmed_volume_fraction;
  EXPECT_NEAR(m.e_angle_trimmed, (0.5 * 2 + (kept - 0.5) * e_stretch) / kept, 1e-11);
  EXPECT_NEAR(m.e_angle_trimmed_tets * tet, m.e_angle_trimmed_volume_fraction, 1e-12);
  // The default (0.3 %) drops one tet (1/384 ≈ 0.26 % of the volume), a stretched one.
  m = volume_map_metrics(b.V, b.T, img);
  EXPECT_EQ(m.e_angle_trimmed_tets, 1);
  EXPECT_NEAR(m.e_angle_trimmed_volume_fraction, tet, 1e-15);
  EXPECT_NEAR(m.e_angle_trim_value, e_stretch, 1e-12);
  nlohmann::json j = m;
  EXPECT_NEAR(j["e_volume"]["trimmed"]["volume_fraction"].get<double>(), 0.003, 0);
  // Less than one tet's volume: nothing dropped, trim value +∞ (null in JSON).
  o.trim_volume_fraction = 0.001;
  m = volume_map_metrics(b.V, b.T, img, o);
  EXPECT_EQ(m.e_angle_trimmed_tets, 0);
  EXPECT_NEAR(m.e_angle_trimmed, m.e_angle, 1e-13);  // summed in another order
  EXPECT_TRUE(std::isinf(m.e_angle_trim_value));
  j = m;
  EXPECT_TRUE(j["e_angle"]["trimmed"]["value"].is_null());
}

// ---- ACAP inversion guard

TEST(InversionGuard, BlendsOnlyAroundNewFolds) {
  const TetMesh m = make_tet_cube({5, 1.0, 0.0, 1});
  const Points3 ref = m.V;
  // Unchanged target: nothing to do.
  InversionGuardFigures g;
  EXPECT_EQ(blend_out_new_inversions(m.V, m.T, ref, ref, &g), ref);
  EXPECT_EQ(g.new_inverted_tets, 0);
  // Target: a smooth shift everywhere plus one vertex pushed through its neighbours.
  Points3 target = ref;
  for (Index i = 0; i < target.rows(); ++i) target(i, 1) += 0.02 * std::sin(3 * ref(i, 0));
  const Index v = (2 * 6 + 2) * 6 + 2;  // grid vertex (2, 2, 2)
  target.row(v) += Eigen::RowVector3d(0.45, 0.1, 0.0);
  auto inverted = [&](const Points3& X) {
    Index c = 0;
    const VectorXd vol = tet_signed_volumes(X, m.T);
    for (Index t = 0; t < vol.size(); ++t) c += vol(t) <= 0;
    return c;
  };
  const Index before = inverted(target);
  ASSERT_GT(before, 0);
  // Untangling alone (the default) resolves a single pushed vertex without any blend.
  const Points3 U = blend_out_new_inversions(m.V, m.T, ref, target, &g);
  EXPECT_EQ(inverted(U), 0);
  EXPECT_EQ(g.after_untangling, 0);
  EXPECT_GE(g.untangled_vertices, 1);
  for (Index i = 0; i < U.rows(); ++i)
    if ((ref.row(i) - ref.row(v)).norm() > 0.75) EXPECT_EQ(U.row(i), target.row(i));
  // The blend alone (no untangling): positions on the reference–target segments.
  const Points3 X = blend_out_new_inversions(m.V, m.T, ref, target, &g, 0);
  EXPECT_EQ(inverted(X), 0);
  EXPECT_EQ(g.new_inverted_tets, before);
  EXPECT_GE(g.rounds, 1);
  EXPECT_GE(g.blended_vertices, 1);
  // Every vertex is on the segment between reference and target; far away it is the target.
  Index kept = 0;
  for (Index i = 0; i < X.rows(); ++i) {
    const Eigen::RowVector3d d = target.row(i) - ref.row(i);
    const Eigen::RowVector3d e = X.row(i) - ref.row(i);
    if (d.norm() == 0) {
      EXPECT_EQ(X.row(i), ref.row(i));
      continue;
    }
    const double lambda = e.dot(d) / d.squaredNorm();
    EXPECT_NEAR((e - lambda * d).norm(), 0, 1e-14);
    EXPECT_GE(lambda, 0);
    EXPECT_LE(lambda, 1);
    if ((ref.row(i) - ref.row(v)).norm() > 0.75) {
      EXPECT_EQ(X.row(i), target.row(i));
      ++kept;
    }
  }
  EXPECT_GT(kept, 0);
}

// ---- Distortion polish

TEST(DistortionPolish, ParetoDescentOnlyWhereWorseThanTheReference) {
  const TetMesh m = make_tet_cube({4, 1.0, 0.0, 1});
  const std::vector<Index> fixed = tet_boundary_vertices(m);
  std::vector<char> is_fixed(m.num_vertices(), 0);
  for (Index v : fixed) is_fixed[v] = 1;
  const Points3 ref = m.V;  // the identity: e_angle = e_volume = 2 on every tet
  DistortionPolishFigures f;
  EXPECT_EQ(polish_against_reference(m.V, m.T, ref, ref, fixed, &f), ref);
  EXPECT_EQ(f.worse_tets, 0);
  EXPECT_EQ(f.moves, 0);
  // Seeded interior noise, small enough to invert nothing: the boundary (and so the total
  // image volume and the metrics' scale) is unchanged.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.04, 0.04);
  Points3 target = ref;
  for (Index v = 0; v < m.num_vertices(); ++v)
    if (!is_fixed[v]) target.row(v) += Eigen::RowVector3d(u(rng), u(rng), u(rng));
  const VolumeMapMetrics q0 = volume_map_metrics(m.V, m.T, target);
  ASSERT_EQ(q0.inverted_tets, 0);
  // At the default level (10) with no seed, such mild distortion is left alone.
  EXPECT_EQ(polish_against_reference(m.V, m.T, ref, target, fixed, &f), target);
  EXPECT_EQ(f.worse_tets, 0);
  // Level 0: every tet worse than the reference is polished.
  const Points3 X = polish_against_reference(m.V, m.T, ref, target, fixed, &f, 20, 0.0);
  const VolumeMapMetrics q1 = volume_map_metrics(m.V, m.T, X);
  EXPECT_GT(f.worse_tets, 0);
  EXPECT_GT(f.moves, 0);
  EXPECT_GE(f.passes, 1);
  EXPECT_EQ(q1.inverted_tets, 0);
  // Both raw means decrease (recomputed by the metrics), toward the reference's 2.
  EXPECT_LT(q1.e_angle, q0.e_angle);
  EXPECT_LT(q1.e_volume, q0.e_volume);
  EXPECT_GE(q1.e_angle, 2 - 1e-12);
  Index moved = 0;
  for (Index v = 0; v < m.num_vertices(); ++v) {
    if (is_fixed[v]) EXPECT_EQ(X.row(v), target.row(v)) << v;
    moved += X.row(v) != target.row(v);
  }
  EXPECT_EQ(moved, f.moved_vertices);
}

// ---- Cube boundary by patches

void expect_cube_patches(const TetMesh& m) {
  const BoundaryMap b = map_boundary(m, VolumeCodomain::Cube);
  EXPECT_EQ(b.cube_used, CubeMethod::Patches) << b.method;
  EXPECT_EQ(b.degenerate_faces, 0);
  EXPECT_EQ(b.inverted_faces, 0);
  std::vector<Index> s2t;
  const SurfaceMesh s = boundary_surface(m, &s2t);
  std::vector<Index> slot(m.num_vertices(), -1);
  for (std::size_t k = 0; k < b.vertices.size(); ++k) slot[b.vertices[k]] = static_cast<Index>(k);
  Index corners = 0;
  for (Index k = 0; k < b.positions.rows(); ++k) {
    EXPECT_EQ(b.positions.row(k).cwiseAbs().maxCoeff(), 1.0);
    corners += (b.positions.row(k).cwiseAbs().array() == 1.0).all();
  }
  EXPECT_EQ(corners, 8);
  // Recomputed: each triangle lies in one face (a shared coordinate ±1) with area > 0, and
  // the total area is the cube's 24.
  double area = 0, min_area = 1e300;
  for (Index f = 0; f < s.F.rows(); ++f) {
    Eigen::Matrix3d P;
    for (int k = 0; k < 3; ++k) P.row(k) = b.positions.row(slot[s2t[s.F(f, k)]]);
    bool on_face = false;
    for (int a = 0; a < 3; ++a)
      on_face |= std::abs(P(0, a)) == 1 && P(0, a) == P(1, a) && P(1, a) == P(2, a);
    EXPECT_TRUE(on_face) << "face " << f;
    const double ar = 0.5 * (P.row(1) - P.row(0)).cross(P.row(2) - P.row(0)).norm();
    area += ar;
    min_area = std::min(min_area, ar);
  }
  EXPECT_GT(min_area, 0);
  EXPECT_NEAR(area, 24, 1e-9);
}

TEST(BoundaryMap, CubePatchesFlattenNoTriangle) {
  TetBallOptions bo;
  bo.half_cells = 4;
  expect_cube_patches(make_tet_ball(bo));
  if (!tetgen_available()) GTEST_SKIP() << "tetgen not installed";
  SurfaceMesh s = make_icosphere({3, 1.0});
  for (Index i = 0; i < s.V.rows(); ++i) {
    s.V(i, 0) *= 1.6;
    s.V(i, 2) *= 0.7;
  }
  expect_cube_patches(tetrahedralize(s).mesh);
}

// ---- Self-intersections

}  // namespace

namespace test {
// An icosphere (`subdivisions`) with one vertex pushed `push` mean edge lengths sideways
// across its one-ring, so that its fan folds over its neighbours' (also used by the CLI tests).
SurfaceMesh folded_sphere(Index* moved, double push, Index subdivisions) {
  SurfaceMesh s = make_icosphere({subdivisions, 1.0});
  // Push one vertex sideways across its one-ring: its fan folds over its neighbours'.
  const Index v = 17;
  Eigen::RowVector3d far = Eigen::RowVector3d::Zero();
  double len = 0;
  Index deg = 0;
  for (Index f = 0; f < s.F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (s.F(f, k) == v) {
        len += (s.V.row(s.F(f, (k + 1) % 3)) - s.V.row(v)).norm();
        far = s.V.row(s.F(f, (k + 1) % 3));
        ++deg;
      }
  len /= static_cast<double>(deg);
  const Eigen::RowVector3d dir = (far - s.V.row(v)).normalized();
  s.V.row(v) += push * len * dir;
  if (moved) *moved = v;
  return s;
}
}  // namespace test

namespace {
using test::folded_sphere;

TEST(SelfIntersections, FoundRepairedAndMeshed) {
  EXPECT_EQ(find_self_intersections(make_icosphere({3, 1.0})).intersecting_pairs, 0);
  Index v = -1;
  const SurfaceMesh s = folded_sphere(&v, 1.8, 3);
  const SelfIntersectionReport found = find_self_intersections(s);
  ASSERT_GT(found.intersecting_pairs, 0);
  EXPECT_EQ(static_cast<Index>(found.pairs.size()), found.intersecting_pairs);
  // The folded vertex must travel about 1.8 edge lengths back: allow 5 % of the diagonal.
  SelfIntersectionRepairOptions ro;
  ro.max_displacement = 0.05;
  const SelfIntersectionRepair r = repair_self_intersections(s, ro);
  EXPECT_TRUE(r.repaired) << r.message;
  EXPECT_EQ(r.initial_pairs, found.intersecting_pairs);
  EXPECT_EQ(r.final_pairs, 0);
  EXPECT_EQ(r.mesh.F, s.F);
  ASSERT_EQ(r.mesh.V.rows(), s.V.rows());
  EXPECT_EQ(find_self_intersections(r.mesh).intersecting_pairs, 0);  // checked again
  // Local: vertices far from the fold have not moved; the largest move is bounded.
  Index moved = 0;
  double max_move = 0;
  for (Index i = 0; i < s.V.rows(); ++i) {
    const double d = (r.mesh.V.row(i) - s.V.row(i)).norm();
    moved += d > 0;
    max_move = std::max(max_move, d);
    if ((s.V.row(i) - s.V.row(v)).norm() > 0.8) EXPECT_EQ(d, 0) << "vertex " << i;
  }
  EXPECT_EQ(moved, r.moved_vertices);
  EXPECT_NEAR(max_move, r.max_displacement, 1e-15);
  EXPECT_LE(r.max_displacement_relative, ro.max_displacement);
  if (!tetgen_available()) return;
  // tetrahedralize repairs by default, and refuses clearly when told not to.
  TetrahedralizeOptions yes;
  yes.repair = ro;
  const TetrahedralizeResult t = tetrahedralize(s, yes);
  EXPECT_EQ(t.repair.initial_pairs, found.intersecting_pairs);
  EXPECT_EQ(t.surface_vertices, s.V.rows());
  EXPECT_EQ(t.mesh.V.topRows(s.V.rows()), r.mesh.V);
  TetrahedralizeOptions no = yes;
  no.repair_self_intersections = false;
  try {
    tetrahedralize(s, no);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("self-intersects"), std::string::npos) << e.what();
  }
}

TEST(SelfIntersections, RealManMeshIsRepairedAndMapped) {
  BRENIER_REAL_MESH(path, "man.off");
  if (!tetgen_available()) GTEST_SKIP() << "tetgen not installed";
  const SurfaceMesh s = read_surface_mesh(path);
  const SelfIntersectionReport found = find_self_intersections(s);
  ASSERT_GT(found.intersecting_pairs, 0);
  const TetrahedralizeResult t = tetrahedralize(s);
  EXPECT_TRUE(t.repair.repaired) << t.repair.message;
  EXPECT_EQ(t.surface_vertices, s.V.rows());
  SurfaceMesh repaired = s;
  repaired.V = t.mesh.V.topRows(s.V.rows());
  EXPECT_EQ(find_self_intersections(repaired).intersecting_pairs, 0);
  EXPECT_LE(t.repair.max_displacement_relative, SelfIntersectionRepairOptions{}.max_displacement);
}

}  // namespace
}  // namespace brenier
