// Disk and circle-domain maps: flat metric with circular boundary loops, layout, Möbius
// normalization in the unit disk.
// SPDX-License-Identifier: GPL-3.0-or-later
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <Eigen/OrderingMethods>
#include <Eigen/SparseCholesky>

#include <tbb/global_control.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include "brenier/conformal/conformal_map.h"
#include "brenier/core/error.h"
#include "brenier/geometry/face_geometry.h"
#include "brenier/geometry/laplacian.h"
#include "brenier/solve/spd_solver.h"
#include "conformal_flow.h"
#include "map_common.h"
#include "parallel_ldlt.h"
#include "qc_descent.h"

namespace brenier {
namespace {

using namespace conformal_detail;

/// Relative depth of an inner-loop ear vertex inside its circle (the circle condition allows 1e-4).
constexpr double kEarDepth = 5e-5;

/// The cotan Laplacian with the boundary vertices ordered last, L' = [L_II L_IB; L_BI L_BB + εI],
/// factored once (AMD on the interior block, then the boundary): the trailing block of its
/// LDLᵀ factor is the Schur complement S + εI (S = L_BB − L_BI L_II⁻¹ L_IB), and the harmonic
/// extension of boundary values z_B is the interior part of L'⁻¹ [0; (S + εI) z_B]. Eliminating
/// the interior touches, per boundary row, only its path in the elimination tree; forming S as
/// L_IBᵀ (L_II⁻¹ L_IB) took m full solves instead (measured, the whole harmonic system: 198M →
/// 122M instructions on lion-head, m = 36; 416M → 197M on mannequin-devil, m = 64).
/// The shift ε (the mean boundary diagonal) makes L' definite (L is singular: constants) and
/// S + εI well conditioned, so the boundary part of the solve returns z_B to rounding.
class BorderedLaplacian {
 public:
  /// A: the interior block, LIB: interior × boundary, LBB: the boundary block (m×m).
  bool factorize(const SparseMatrix& A, const SparseMatrix& LIB, const SparseMatrix& LBB) {
    n_ = static_cast<int>(A.rows());
    m_ = static_cast<int>(LBB.rows());
    // fill-reducing order of the interior (as SimplicialLDLT orders a matrix by itself)
    Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> pinv;
    symmetric_amd(A, pinv);
    const Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> perm = pinv.inverse();
    position_ = perm.indices();
    eps_ = std::max(LBB.diagonal().cwiseAbs().mean(), 1e-300);
    std::vector<Triplet> trip;
    trip.reserve(A.nonZeros() + 2 * LIB.nonZeros() + LBB.nonZeros() + m_);
    for (int k = 0; k < A.outerSize(); ++k)
      for (SparseMatrix::InnerIterator it(A, k); it; ++it)
        trip.emplace_back(position_[it.row()], position_[it.col()], it.value());
    for (int k = 0; k < LIB.outerSize(); ++k)
      for (SparseMatrix::InnerIterator it(LIB, k); it; ++it) {
        trip.emplace_back(position_[it.row()], n_ + it.col(), it.value());
        trip.emplace_back(n_ + it.col(), position_[it.row()], it.value());
      }
    for (int k = 0; k < LBB.outerSize(); ++k)
      for (SparseMatrix::InnerIterator it(LBB, k); it; ++it)
        trip.emplace_back(n_ + it.row(), n_ + it.col(), it.value());
    for (int k = 0; k < m_; ++k) trip.emplace_back(n_ + k, n_ + k, eps_);
    SparseMatrix M(n_ + m_, n_ + m_);
    M.setFromTriplets(trip.begin(), trip.end());
    ldlt_ = std::make_unique<Ldlt>();
    ldlt_->compute(M);
    if (ldlt_->info() != Eigen::Success) return false;
    const VectorXd& D = ldlt_->vectorD();
    for (Index k = 0; k < D.size(); ++k)
      if (!(D(k) > 0)) return false;
    // S + εI = L₂₂ D₂ L₂₂ᵀ from the trailing block of the unit lower factor
    const SparseMatrix& L = ldlt_->matrixL().nestedExpression();
    Eigen::MatrixXd L22 = Eigen::MatrixXd::Identity(m_, m_);
    for (int k = n_; k < n_ + m_; ++k)
      for (SparseMatrix::InnerIterator it(L, k); it; ++it)
        if (it.row() > k) L22(it.row() - n_, k - n_) = it.value();
    shifted_schur_ = L22 * D.tail(m_).asDiagonal() * L22.transpose();
    return shifted_schur_.allFinite();
  }
  /// S = L_BB − L_BI L_II⁻¹ L_IB (boundary numbering of LBB).
  Eigen::MatrixXd schur() const {
    return shifted_schur_ - eps_ * Eigen::MatrixXd::Identity(m_, m_);
  }
  /// x = −L_II⁻¹ L_IB z_B (n×c for z_B m×c).
  bool harmonic(const Eigen::MatrixXd& zb, Eigen::MatrixXd& x) const {
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n_ + m_, zb.cols());
    rhs.bottomRows(m_) = shifted_schur_ * zb;
    const Eigen::MatrixXd sol = ldlt_->solve(rhs);
    if (!sol.allFinite()) return false;
    x.resize(n_, zb.cols());
    for (int i = 0; i < n_; ++i) x.row(i) = sol.row(position_[i]);
    return true;
  }

 private:
  int n_ = 0, m_ = 0;
  double eps_ = 0;
  Eigen::VectorXi position_;  ///< interior vertex (interior numbering) → row of L'
  using Ldlt = Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower, Eigen::NaturalOrdering<int>>;
  std::unique_ptr<Ldlt> ldlt_;
  Eigen::MatrixXd shifted_schur_;
};

/// Interior refinement of a planar circle map (the boundary loops stay on their circles).
/// Candidates, the one with the smallest area-weighted QC and every face positively oriented
/// wins (the discrete conformal layout itself is always a candidate):
///  * z(t) = (1 − t) z_dce + t z_harm, t ∈ {1, ¾, ½, ¼}: z_harm the cotan-harmonic extension of
///    the boundary (the interior of Boundary First Flattening);
///  * disk only: the harmonic extension of boundary points slid along the circle to minimize
///    the discrete conformal energy E_D − A (Dirichlet energy minus signed area; Lévy et al.
///    2002, Mullen et al. 2008) by Newton's method on the boundary angles with the Schur
///    complement of the cotan Laplacian; the three Möbius directions are projected out.
/// What refine_harmonic solves with: the input's cotan Laplacian, its interior/boundary
/// blocks and the interior block factored. It depends on the input alone, so it is built
/// beside the flow (a parallel task).
/// For the disk's boundary slide it also holds the Schur complement S = L_BB − L_IBᵀ L_II⁻¹ L_IB
/// of the input alone: on one thread from the whole Laplacian factored with the boundary last
/// (BorderedLaplacian, which also gives the harmonic extensions); on more, from
/// Y = L_II⁻¹ L_IB (m solves; then every harmonic extension is the product −Y z_B).
struct HarmonicSystem {
  SparseMatrix L, LIB;
  std::vector<int> index, bindex;  ///< interior / boundary numbering of the vertices (−1: other)
  int n = 0, m = 0;
  ParallelLdlt solver;  ///< L_II, unless have_bordered
  bool ok = false;  ///< factored (and n > 0)
  BorderedLaplacian bordered;  ///< when have_bordered
  Eigen::MatrixXd Y;  ///< L_II⁻¹ L_IB (n×m) when have_schur but not have_bordered
  Eigen::MatrixXd S;  ///< m×m (boundary numbering bindex); empty unless have_schur
  bool have_schur = false, have_bordered = false;
};

/// Boundary slide (refine_harmonic): one loop of at most this many vertices (S is dense).
constexpr int kMaxSlideVertices = 2000;

HarmonicSystem harmonic_system(const SurfaceMesh& mesh, const std::vector<char>& used,
                               const std::vector<char>& boundary, bool schur) {
  HarmonicSystem h;
  const int nv = mesh.num_vertices();
  h.L = cotan_laplacian(mesh.V, mesh.F);
  h.index.assign(nv, -1);
  h.bindex.assign(nv, -1);
  for (int v = 0; v < nv; ++v)
    if (used[v] && !boundary[v]) h.index[v] = h.n++;
  if (h.n == 0) return h;
  for (int v = 0; v < nv; ++v)
    if (used[v] && boundary[v]) h.bindex[v] = h.m++;
  std::vector<Triplet> trip, tripB, tripBB;
  for (int k = 0; k < h.L.outerSize(); ++k)
    for (SparseMatrix::InnerIterator it(h.L, k); it; ++it) {
      const int i = static_cast<int>(it.row()), j = static_cast<int>(it.col());
      if (h.index[i] < 0) {
        if (h.bindex[i] >= 0 && h.bindex[j] >= 0)
          tripBB.emplace_back(h.bindex[i], h.bindex[j], it.value());
        continue;
      }
      if (h.index[j] >= 0)
        trip.emplace_back(h.index[i], h.index[j], it.value());
      else if (h.bindex[j] >= 0)
        tripB.emplace_back(h.index[i], h.bindex[j], it.value());
    }
  SparseMatrix A(h.n, h.n);
  h.LIB.resize(h.n, h.m);
  A.setFromTriplets(trip.begin(), trip.end());
  h.LIB.setFromTriplets(tripB.begin(), tripB.end());
  // With one thread the bordered factorization is the cheaper way to S (less work); with
  // more, this task runs beside the flow, and the m solves with L_II (parallel in ParallelLdlt)
  // finish sooner than the one sequential bordered factorization (mannequin-devil, 2 threads:
  // 0.16 s per map against 0.185 s).
  const bool one_thread =
      std::min<std::size_t>(tbb::this_task_arena::max_concurrency(),
                            tbb::global_control::active_value(
                                tbb::global_control::max_allowed_parallelism)) <= 1;
  if (schur && h.m <= kMaxSlideVertices && one_thread) {
    SparseMatrix LBB(h.m, h.m);
    LBB.setFromTriplets(tripBB.begin(), tripBB.end());
    if (h.bordered.factorize(A, h.LIB, LBB)) {
      h.S = h.bordered.schur();
      h.have_schur = h.have_bordered = h.ok = true;
      return h;
    }
  }
  h.ok = static_cast<bool>(h.solver.factorize(A));
  if (h.ok && schur && h.m <= kMaxSlideVertices) {
    if (h.solver.solve(Eigen::MatrixXd(h.LIB), h.Y)) {
      h.S = -(h.LIB.transpose() * h.Y);
      for (const Triplet& t : tripBB) h.S(t.row(), t.col()) += t.value();
      h.have_schur = true;
    } else {
      h.Y.resize(0, 0);
    }
  }
  return h;
}

void refine_harmonic(const SurfaceMesh& mesh, const HarmonicSystem& hs, const MeanQc& measure,
                     const std::vector<std::vector<int>>& loops, std::vector<Complex>& z,
                     ConformalResult& res) {
  if (!hs.ok) return;
  const int nv = mesh.num_vertices();
  const SparseMatrix& LIB = hs.LIB;
  const std::vector<int>& index = hs.index;
  const std::vector<int>& bindex = hs.bindex;
  const int m = hs.m;
  const ParallelLdlt& solver = hs.solver;
  // harmonic interior for boundary positions zb (m×2)
  auto harmonic = [&](const Eigen::MatrixXd& zb, std::vector<Complex>& out) {
    Eigen::MatrixXd x;
    if (hs.have_bordered) {
      if (!hs.bordered.harmonic(zb, x)) return false;
    } else if (hs.have_schur) {
      x = -(hs.Y * zb);
    } else {
      const Eigen::MatrixXd rhs = -(LIB * zb);
      if (!solver.solve(rhs, x)) return false;
    }
    out = z;
    for (int v = 0; v < nv; ++v) {
      if (index[v] >= 0) out[v] = Complex(x(index[v], 0), x(index[v], 1));
      if (bindex[v] >= 0) out[v] = Complex(zb(bindex[v], 0), zb(bindex[v], 1));
    }
    return true;
  };
  std::vector<char> pinned(nv, 0);
  for (int v = 0; v < nv; ++v) pinned[v] = bindex[v] >= 0 ? 1 : 0;
  // QC of a candidate (+∞ when a face is not positively oriented); a few inverted faces are
  // first repaired locally (the candidate is updated), many make it inadmissible.
  Points3 P = Points3::Zero(nv, 3);
  auto evaluate = [&](std::vector<Complex>& zt) {
    for (int v = 0; v < nv; ++v) {
      P(v, 0) = static_cast<double>(zt[v].real());
      P(v, 1) = static_cast<double>(zt[v].imag());
    }
    double q = measure(P);
    if (std::isfinite(q)) return q;
    if (untangle_inverted_faces(mesh, P, false, pinned) == 0) return q;
    q = measure(P);
    if (std::isfinite(q))
      for (int v = 0; v < nv; ++v) zt[v] = Complex(P(v, 0), P(v, 1));
    return q;
  };
  Eigen::MatrixXd zb0(m, 2);
  for (int v = 0; v < nv; ++v)
    if (bindex[v] >= 0) zb0.row(bindex[v]) << static_cast<double>(z[v].real()), static_cast<double>(z[v].imag());
  std::vector<Complex> zh, zt, best_z = z;
  double best = std::numeric_limits<double>::infinity();
  {
    std::vector<Complex> z0 = z;
    best = evaluate(z0);
    best_z = z0;
  }
  if (!harmonic(zb0, zh)) return;
  for (double t : {1.0, 0.75, 0.5, 0.25}) {
    zt = z;
    for (int v = 0; v < nv; ++v)
      if (index[v] >= 0) zt[v] = static_cast<long double>(1 - t) * z[v] + static_cast<long double>(t) * zh[v];
    const double q = evaluate(zt);
    if (q < best) {
      best = q;
      best_z = zt;
      res.harmonic_blend = t;
    }
  }

  if (loops.size() == 1 && hs.have_schur) {
    // Schur complement S = L_BB − L_BI L_II⁻¹ L_IB in loop order.
    const std::vector<int>& loop = loops[0];
    {
      const Eigen::MatrixXd& S = hs.S;
      // reorder to loop order
      Eigen::MatrixXd Sl(m, m);
      for (int a2 = 0; a2 < m; ++a2)
        for (int b2 = 0; b2 < m; ++b2) Sl(a2, b2) = S(bindex[loop[a2]], bindex[loop[b2]]);
      VectorXd phi(m);
      for (int k = 0; k < m; ++k) phi[k] = std::atan2(zb0(bindex[loop[k]], 1), zb0(bindex[loop[k]], 0));
      auto energy = [&](const VectorXd& p) {
        const VectorXd c = p.array().cos(), s2 = p.array().sin();
        double e = 0.5 * (c.dot(Sl * c) + s2.dot(Sl * s2));
        for (int k = 0; k < m; ++k) e -= 0.5 * std::sin(p[(k + 1) % m] - p[k]);
        return e;
      };
      double e = energy(phi);
      for (int it = 0; it < 30; ++it) {
        const VectorXd c = phi.array().cos(), s2 = phi.array().sin();
        const VectorXd Sc = Sl * c, Ss = Sl * s2;
        VectorXd g(m);
        Eigen::MatrixXd H(m, m);
        for (int a2 = 0; a2 < m; ++a2) {
          // ∂/∂φ_a of ½ Σ S_ab cos(φ_a − φ_b) (both a and b terms) = −Σ_b S_ab sin(φ_a − φ_b)
          g[a2] = -(s2[a2] * Sc[a2] - c[a2] * Ss[a2]);
          for (int b2 = 0; b2 < m; ++b2) H(a2, b2) = Sl(a2, b2) * (c[a2] * c[b2] + s2[a2] * s2[b2]);
          H(a2, a2) -= c[a2] * Sc[a2] + s2[a2] * Ss[a2];
        }
        for (int k = 0; k < m; ++k) {
          const int kp = (k + 1) % m;
          const double d = phi[kp] - phi[k];
          // −½ sin(φ_{k+1} − φ_k)
          g[kp] -= 0.5 * std::cos(d);
          g[k] += 0.5 * std::cos(d);
          H(kp, kp) += 0.5 * std::sin(d);
          H(k, k) += 0.5 * std::sin(d);
          H(k, kp) -= 0.5 * std::sin(d);
          H(kp, k) -= 0.5 * std::sin(d);
        }
        // Möbius directions (rotation, two hyperbolic translations) projected out
        Eigen::MatrixXd Q(m, 3);
        Q.col(0).setOnes();
        Q.col(1) = s2;
        Q.col(2) = -c;
        Eigen::HouseholderQR<Eigen::MatrixXd> qr(Q);
        const Eigen::MatrixXd Qo = qr.householderQ() * Eigen::MatrixXd::Identity(m, 3);
        // P = I − Qo Qoᵀ through Qo (m×3), O(m²):
        // P H P + μ Qo Qoᵀ = H − Qo (Qoᵀ H) − (H Qo) Qoᵀ + Qo (Qoᵀ H Qo + μ I) Qoᵀ
        auto project = [&Qo](const VectorXd& v) { return VectorXd(v - Qo * (Qo.transpose() * v)); };
        const Eigen::MatrixXd QtH = Qo.transpose() * H, HQ = H * Qo;
        Eigen::Matrix3d C = QtH * Qo;
        C += Eigen::Matrix3d::Identity() * H.diagonal().cwiseAbs().mean();
        Eigen::MatrixXd Hp = H;
        Hp.noalias() -= Qo * QtH;
        Hp.noalias() -= HQ * Qo.transpose();
        Hp.noalias() += (Qo * C) * Qo.transpose();
        const VectorXd gp = project(g);
        if (gp.norm() < 1e-12 * std::max(1.0, std::abs(e))) break;
        VectorXd step = -Hp.ldlt().solve(gp);
        if (!step.allFinite() || step.dot(gp) >= 0) step = -gp;
        step = project(step);
        double t = 1;
        const double mx = step.cwiseAbs().maxCoeff();
        if (mx * t > 0.2) t = 0.2 / mx;
        bool ok = false;
        for (int ls = 0; ls < 30; ++ls) {
          const VectorXd trial = phi + t * step;
          // keep the boundary order (no point passes its neighbour)
          bool ordered = true;
          for (int k = 0; k < m && ordered; ++k) {
            double d = std::remainder(trial[(k + 1) % m] - trial[k], 2 * M_PI);
            ordered = d > 0;
          }
          const double et = ordered ? energy(trial) : std::numeric_limits<double>::infinity();
          if (et < e) {
            phi = trial;
            e = et;
            ok = true;
            break;
          }
          t *= 0.5;
        }
        if (!ok) break;
      }
      // candidates: harmonic interiors for boundaries between the DCE one and the optimum
      VectorXd phi0(m);
      for (int k = 0; k < m; ++k) phi0[k] = std::atan2(zb0(bindex[loop[k]], 1), zb0(bindex[loop[k]], 0));
      for (double s3 : {1.0, 0.5}) {
        Eigen::MatrixXd zb(m, 2);
        for (int k = 0; k < m; ++k) {
          const double d = std::remainder(phi[k] - phi0[k], 2 * M_PI);
          const double ang = phi0[k] + s3 * d;
          zb.row(bindex[loop[k]]) << std::cos(ang), std::sin(ang);
        }
        if (!harmonic(zb, zt)) break;
        const double q = evaluate(zt);
        if (q < best) {
          best = q;
          best_z = zt;
          res.harmonic_blend = 1.0;
          res.boundary_slide = s3;
        }
      }
    }
  }
  z = best_z;
}

}  // namespace

namespace conformal_detail {

ConformalResult planar_circle_map(const SurfaceMesh& mesh, const ConformalOptions& opt,
                                  ConformalTarget kind, bool topology_checked) {
  const auto t0 = Clock::now();
  if (!topology_checked) {
    validate(mesh, "conformal map input");
    check_conformal_topology(conformal_topology(mesh), kind);
  }
  ConformalResult res;
  res.target = kind;

  IntrinsicTriangulation T(mesh.V, mesh.F);
  std::vector<std::vector<int>> loop_edges;
  const std::vector<std::vector<int>> loops = T.boundary_loops(&loop_edges);
  const int nloops = static_cast<int>(loops.size());
  std::vector<double> input_length(nloops, 0.0);
  for (int j = 0; j < nloops; ++j)
    for (int e : loop_edges[j]) input_length[j] += std::exp(T.log_length(e));
  int outer = static_cast<int>(std::max_element(input_length.begin(), input_length.end()) -
                               input_length.begin());
  if (opt.outer_loop >= 0) {
    if (opt.outer_loop >= nloops)
      throw InputError("conformal map: outer loop " + std::to_string(opt.outer_loop) +
                       " requested, the mesh has " + std::to_string(nloops) + " boundary loops");
    outer = static_cast<int>(opt.outer_loop);
  }

  const int nv = T.num_vertices();
  // The harmonic refinement's system depends on the input only: it is built and factored in
  // a parallel task while the flow runs (joined before the refinement, or on the way out).
  HarmonicSystem harmonic;
  tbb::task_group harmonic_task;
  struct Join {
    tbb::task_group& g;
    ~Join() {
      try {
        g.wait();
      } catch (...) {
      }
    }
  } join_harmonic{harmonic_task};
  if (opt.harmonic_refinement) {
    std::vector<char> used(nv), boundary(nv);
    for (int v = 0; v < nv; ++v) {
      used[v] = T.is_used_vertex(v) ? 1 : 0;
      boundary[v] = T.is_boundary_vertex(v) ? 1 : 0;
    }
    const bool slide = nloops == 1;  // the disk's boundary slide needs the Schur complement
    harmonic_task.run([&harmonic, &mesh, slide, used = std::move(used),
                       boundary = std::move(boundary)] {
      harmonic = harmonic_system(mesh, used, boundary, slide);
    });
  }
  // Ears of inner loops: vertex b whose face (a, b, c) has both edges a→b, b→c on the loop.
  // With a, b, c on the hole's circle that face lies inside the hole, inverted; b is kept at
  // a relative depth kEarDepth inside the circle instead (see descend_qc).
  std::vector<int> loop_of(nv, -1);
  for (int j = 0; j < nloops; ++j)
    for (int v : loops[j]) loop_of[v] = j;
  std::vector<int> ear;
  std::vector<Index> ear_face;
  {
    std::vector<int> next_on_loop(nv, -1);
    for (int j = 0; j < nloops; ++j)
      for (size_t q = 0; q < loops[j].size(); ++q)
        next_on_loop[loops[j][q]] = loops[j][(q + 1) % loops[j].size()];
    for (Index f = 0; f < mesh.num_faces(); ++f) {
      int on = 0;
      for (int k = 0; k < 3; ++k) {
        const int a = mesh.F(f, k), b = mesh.F(f, (k + 1) % 3);
        if (loop_of[a] >= 0 && loop_of[a] != outer && next_on_loop[a] == b) ++on;
      }
      if (on != 2) continue;
      // the ear: the vertex where the two loop edges meet
      for (int k = 0; k < 3; ++k) {
        const int a = mesh.F(f, (k + 2) % 3), b = mesh.F(f, k), c = mesh.F(f, (k + 1) % 3);
        if (next_on_loop[a] == b && next_on_loop[b] == c) {
          ear.push_back(b);
          ear_face.push_back(f);
        }
      }
    }
  }
  res.ear_faces = static_cast<Index>(ear.size());
  std::vector<char> is_ear(nv, 0);
  for (int v : ear) is_ear[v] = 1;
  std::vector<double> target(nv, 2 * M_PI);
  std::vector<char> fixed(nv, 0);
  // gauge and layout root: the vertex farthest (in edges) from the boundary
  std::vector<int> boundary_vertices;
  for (const auto& loop : loops)
    boundary_vertices.insert(boundary_vertices.end(), loop.begin(), loop.end());
  const int pin = farthest_vertex(mesh.F, mesh.num_vertices(), boundary_vertices);
  fixed[pin] = 1;

  // Boundary vertices in loop order; x = their angle-sum targets.
  std::vector<int> bverts;
  for (const auto& loop : loops) bverts.insert(bverts.end(), loop.begin(), loop.end());
  const int nb = static_cast<int>(bverts.size());
  // G: the targets that make every loop inscribed in a circle for the current lengths.
  // A loop of three vertices lies on a circle whatever its shape: its targets stay those of
  // the input triangle (the circle condition adds nothing there, and refreshing them would
  // leave the energy without a minimum).
  VectorXd initial_targets;
  auto circle_targets = [&]() {
    VectorXd g(nb);
    int pos = 0;
    for (int j = 0; j < nloops; ++j) {
      if (loops[j].size() <= 3 && initial_targets.size() == nb) {
        for (size_t k = 0; k < loops[j].size(); ++k, ++pos) g[pos] = initial_targets[pos];
        continue;
      }
      std::vector<double> ll;
      ll.reserve(loop_edges[j].size());
      for (int e : loop_edges[j]) ll.push_back(T.log_length(e));
      const std::vector<double> alpha = inscribed_central_angles(ll);
      const double sign = j == outer ? 1.0 : -1.0;
      const size_t m = loops[j].size();
      for (size_t k = 0; k < m; ++k)
        g[pos++] = M_PI - sign * 0.5 * (alpha[(k + m - 1) % m] + alpha[k]);
    }
    return g;
  };
  auto set_targets = [&](const VectorXd& x) {
    for (int i = 0; i < nb; ++i) target[bverts[i]] = x[i];
  };

  // Fixed point x = G(x) with Anderson acceleration (type II, memory 6): each evaluation of
  // G solves the flow for targets x, then reads the circle targets of the solution.
  FlowOptions fo;
  FlowWorkspace workspace(opt.solver);
  fo.max_iterations = opt.max_newton_iterations;
  const int memory = 6;
  std::vector<VectorXd> dX, dF;
  initial_targets = circle_targets();
  VectorXd x = initial_targets, x_prev, f_prev;
  double change = std::numeric_limits<double>::infinity();
  for (int it = 0;; ++it) {
    set_targets(x);
    const bool final_pass = change <= opt.circle_tolerance;
    // Inexact inner solves: the flow only has to be accurate to a fraction of the targets'
    // current change (measured: 5 % keeps one Newton step per refresh and the same fixed point).
    // Capped at 1e-2 rad (the first solve, whose change is unknown, and any while the targets
    // move by more than 0.2 rad): measured one Newton step fewer than a 1e-3 cap on lion-head,
    // mushroom and nefertiti, the same refreshes, fixed point and QC.
    fo.tolerance = final_pass ? opt.curvature_tolerance
                              : std::max(opt.curvature_tolerance, std::min(1e-2, 0.05 * change));
    const FlowStats st = solve_flow(T, target, fixed, fo, workspace);
    res.newton_iterations += st.iterations;
    if (!st.status)
      throw NumericalError("conformal " + std::string(to_string(kind)) + " map: " +
                           st.status.message + " (boundary iteration " + std::to_string(it) + ")");
    const VectorXd g = circle_targets();
    const VectorXd f = g - x;
    change = f.cwiseAbs().maxCoeff();
    if (final_pass && change <= opt.circle_tolerance && st.max_error <= opt.curvature_tolerance)
      break;
    if (it >= opt.max_boundary_iterations) {
      res.warnings.push_back("boundary targets still changing by " + std::to_string(change) +
                             " rad after " + std::to_string(it) + " refreshes");
      break;
    }
    ++res.boundary_iterations;
    if (change <= opt.circle_tolerance) continue;  // one more solve at full accuracy
    if (f_prev.size() == nb) {
      dX.push_back(x - x_prev);
      dF.push_back(f - f_prev);
      if (static_cast<int>(dX.size()) > memory) {
        dX.erase(dX.begin());
        dF.erase(dF.begin());
      }
    }
    x_prev = x;
    f_prev = f;
    VectorXd xn = x + f;
    if (!dF.empty()) {
      Eigen::MatrixXd Fm(nb, dF.size()), Xm(nb, dX.size());
      for (size_t k = 0; k < dF.size(); ++k) {
        Fm.col(k) = dF[k];
        Xm.col(k) = dX[k];
      }
      const VectorXd gamma = Fm.colPivHouseholderQr().solve(f);
      if (gamma.allFinite()) xn = x + f - (Xm + Fm) * gamma;
    }
    // Safeguard: angle-sum targets stay in (0, 2π).
    bool sane = xn.allFinite();
    for (int i = 0; sane && i < nb; ++i) sane = xn[i] > 1e-3 && xn[i] < 2 * M_PI - 1e-3;
    x = sane ? xn : VectorXd(x + f);
    if (!sane) {
      dX.clear();
      dF.clear();
    }
  }
  res.intrinsic_flips = T.total_flips();
  res.curvature_error = angle_error(T, target, fixed, true);
  const MeanQc measure(mesh, false);  // the QC of the candidate images below

  // Layout from a face at the pinned (deepest) vertex.
  int root = 0;
  for (int h = 0; h < 3 * T.num_faces(); ++h)
    if (T.vertex(h) == pin) {
      root = h / 3;
      break;
    }
  const double log_scale = T.log_length(T.edge(3 * root));
  std::vector<Complex> z = T.layout(root, log_scale);
  std::vector<long double> lambda(nv);
  for (int v = 0; v < nv; ++v) lambda[v] = T.u()[v] - log_scale;

  // Outer circle → unit circle.
  auto loop_points = [&](int j) {
    std::vector<Complex> p;
    for (int v : loops[j]) p.push_back(z[v]);
    return p;
  };
  {
    Complex c;
    long double R;
    fit_circle(loop_points(outer), c, R);
    for (int v = 0; v < nv; ++v) z[v] = (z[v] - c) / R;
    for (int v = 0; v < nv; ++v) lambda[v] -= std::log(R);
  }
  // Circles of every loop; project loop vertices onto them. The first call records how far
  // the layout was from round; later calls (after Möbius maps, exact up to rounding) refresh
  // centers and radii.
  auto snap_loops = [&](bool record) {
    if (record) res.loops.clear();
    for (int j = 0; j < nloops; ++j) {
      Complex c(0, 0);
      long double R = 1;
      if (j != outer) {
        std::vector<Complex> p;
        for (int v : loops[j])
          if (record || !is_ear[v]) p.push_back(z[v]);
        fit_circle(p, c, R);
      }
      long double dev = 0;
      for (int v : loops[j]) dev = std::max(dev, std::abs(std::abs(z[v] - c) - R) / R);
      for (int v : loops[j])
        if (record || !is_ear[v]) z[v] = c + R * (z[v] - c) / std::abs(z[v] - c);
      long double final_dev = 0;
      for (int v : loops[j]) final_dev = std::max(final_dev, std::abs(std::abs(z[v] - c) - R) / R);
      if (record) {
        ImageCircle ic;
        ic.outer = j == outer;
        ic.input_length = input_length[j];
        ic.vertices.assign(loops[j].begin(), loops[j].end());
        ic.max_relative_deviation = static_cast<double>(dev);
        res.circle_error = std::max(res.circle_error, ic.max_relative_deviation);
        res.loops.push_back(std::move(ic));
      }
      res.loops[j].final_relative_deviation = static_cast<double>(final_dev);
      res.loops[j].center = Vector2d(static_cast<double>(c.real()), static_cast<double>(c.imag()));
      res.loops[j].radius = static_cast<double>(R);
    }
  };
  res.circle_error = 0;
  snap_loops(true);
  if (res.circle_error > 1e-6)
    res.warnings.push_back("boundary loops deviate from circles by " +
                           std::to_string(res.circle_error) + " (relative) before projection");

  if (opt.harmonic_refinement) {
    harmonic_task.wait();
    refine_harmonic(mesh, harmonic, measure, loops, z, res);
    if (res.harmonic_blend > 0) {
      // the interior moved: conformal factors from the image areas of the vertex stars
      const VectorXd A = face_areas(mesh.V, mesh.F);
      std::vector<long double> a_in(nv, 0), a_out(nv, 0);
      for (Index f = 0; f < mesh.num_faces(); ++f) {
        const Complex p = z[mesh.F(f, 0)], q = z[mesh.F(f, 1)], r = z[mesh.F(f, 2)];
        const long double ai = 0.5L * std::abs(std::imag(std::conj(q - p) * (r - p)));
        for (int k = 0; k < 3; ++k) {
          a_in[mesh.F(f, k)] += A[f];
          a_out[mesh.F(f, k)] += ai;
        }
      }
      for (int v = 0; v < nv; ++v)
        if (a_in[v] > 0 && a_out[v] > 0) lambda[v] = 0.5L * std::log(a_out[v] / a_in[v]);
    }
  }

  auto apply = [&](const Mobius& M) {
    for (int v = 0; v < nv; ++v)
      if (T.is_used_vertex(v)) {
        lambda[v] += M.log_derivative(z[v]);
        z[v] = M(z[v]);
      }
  };
  auto disk_automorphism = [](Complex a) {  // z ↦ (z − a)/(1 − ā z)
    return Mobius{Complex(1, 0), -a, -std::conj(a), Complex(1, 0)};
  };
  auto normalize = [&]() {
    if (opt.center_vertex >= 0) {
      if (opt.center_vertex >= nv || T.is_boundary_vertex(static_cast<int>(opt.center_vertex)) ||
          !T.is_used_vertex(static_cast<int>(opt.center_vertex)))
        throw InputError("conformal map: center vertex " + std::to_string(opt.center_vertex) +
                         " must be an interior vertex");
      apply(disk_automorphism(z[opt.center_vertex]));
    } else if (nloops == 2) {
      // Annulus: the disk automorphism that makes the two circles concentric (its center a is
      // the limit point of the coaxial family inside the disk: inverse to 1/ā in both circles).
      const int inner = 1 - outer;
      Complex c;
      long double r;
      fit_circle(loop_points(inner), c, r);
      const long double d = std::abs(c);
      if (d > 0) {
        const long double b = 1 + d * d - r * r;
        const long double t = (b - std::sqrt(std::max<long double>(0, b * b - 4 * d * d))) / (2 * d);
        apply(disk_automorphism(c / d * t));
      }
    } else {
      // Each step moves the area centroid c to 0 by z ↦ (z − c)/(1 − c̄ z); the conformal
      // factors take the composite's log |M'| once at the end.
      const VectorXd A = face_areas(mesh.V, mesh.F);
      const std::vector<Complex> z_start = z;
      Mobius total;
      for (int it = 0; it < 200; ++it) {
        Complex c(0, 0);
        long double wsum = 0;
        for (Index f = 0; f < mesh.num_faces(); ++f) {
          const Complex g = (z[mesh.F(f, 0)] + z[mesh.F(f, 1)] + z[mesh.F(f, 2)]) / 3.0L;
          c += g * static_cast<long double>(A[f]);
          wsum += A[f];
        }
        c /= wsum;
        if (std::abs(c) < 1e-16L) break;
        if (std::abs(c) > 0.9L) c *= 0.9L / std::abs(c);
        const Mobius step = disk_automorphism(c);
        for (int v = 0; v < nv; ++v)
          if (T.is_used_vertex(v)) z[v] = step(z[v]);
        total = step * total;
        const long double s = std::sqrt(std::abs(total.a * total.d - total.b * total.c));
        total.a /= s, total.b /= s, total.c /= s, total.d /= s;
      }
      for (int v = 0; v < nv; ++v)
        if (T.is_used_vertex(v)) lambda[v] += total.log_derivative(z_start[v]);
    }
    {
      int av = loops[outer][0];
      if (opt.angle_vertex >= 0) {
        const auto& lo = loops[outer];
        if (std::find(lo.begin(), lo.end(), static_cast<int>(opt.angle_vertex)) == lo.end())
          throw InputError("conformal map: angle vertex " + std::to_string(opt.angle_vertex) +
                           " is not on the outer boundary loop");
        av = static_cast<int>(opt.angle_vertex);
      }
      const Complex rot = std::conj(z[av]) / std::abs(z[av]);
      for (int v = 0; v < nv; ++v) z[v] *= rot;
    }
  };
  normalize();

  // Fold-free descent of the PL QC under the circle boundary condition (ear vertices of inner
  // loops kept just inside their circle), then the normalization again (a small correction).
  if (opt.qc_descent && opt.qc_descent_iterations > 0) {
    QcConstraints qc;
    qc.loop_of = loop_of;
    qc.loop_outer.assign(nloops, 0);
    qc.loop_outer[outer] = 1;
    qc.depth.assign(nv, 0.0);
    for (int v : ear) qc.depth[v] = kEarDepth;
    Points3 P = Points3::Zero(nv, 3);
    for (int v = 0; v < nv; ++v) {
      P(v, 0) = static_cast<double>(z[v].real());
      P(v, 1) = static_cast<double>(z[v].imag());
    }
    QcDescentOptions qo;
    qo.max_iterations = opt.qc_descent_iterations;
    res.qc_mean_before_descent = reported_qc_mean(mesh, P, false, measure(P));
    const QcDescentStats qs = descend_qc(mesh, qc, P, qo);
    res.qc_descent_iterations = qs.iterations + qs.penalty_iterations;
    if (qs.fold_free) {
      for (int v = 0; v < nv; ++v) z[v] = Complex(P(v, 0), P(v, 1));
      if (!ear.empty() || qs.iterations > 0) normalize();
    } else if (!ear.empty()) {
      res.warnings.push_back("ear faces of inner loops could not be made positively oriented");
    }
  }
  snap_loops(false);
  // The outer loop first in the result.
  std::stable_partition(res.loops.begin(), res.loops.end(),
                        [](const ImageCircle& c) { return c.outer; });


  res.image = Points3::Zero(nv, 3);
  res.uv = Points2::Zero(nv, 2);
  res.vertex_log_factor = VectorXd::Zero(nv);
  for (int v = 0; v < nv; ++v) {
    res.uv(v, 0) = res.image(v, 0) = static_cast<double>(z[v].real());
    res.uv(v, 1) = res.image(v, 1) = static_cast<double>(z[v].imag());
    res.vertex_log_factor[v] = static_cast<double>(lambda[v]);
  }
  {
    std::vector<char> pinned(nv, 0);
    for (int v = 0; v < nv; ++v) pinned[v] = T.is_boundary_vertex(v) ? 1 : 0;
    res.untangled_vertex_moves = untangle_inverted_faces(mesh, res.image, false, pinned);
    if (res.untangled_vertex_moves > 0) {
      res.warnings.push_back("untangled inverted faces by local averaging (" +
                             std::to_string(res.untangled_vertex_moves) + " vertex moves)");
      res.uv = res.image.leftCols<2>();
    }
  }
  finish_figures(mesh, res, false);
  {
    // ear faces still inverted (the descent could not place their ear vertex)
    for (size_t k = 0; k < ear.size(); ++k) {
      const Index f = ear_face[k];
      const Vector3d p = res.image.row(mesh.F(f, 0)), q = res.image.row(mesh.F(f, 1)),
                     r = res.image.row(mesh.F(f, 2));
      if (!((q - p).x() * (r - p).y() - (q - p).y() * (r - p).x() > 0)) ++res.forced_inversions;
    }
    if (res.forced_inversions > 0)
      res.warnings.push_back(std::to_string(res.forced_inversions) +
                             " faces with two edges on an inner boundary loop stay inverted: "
                             "with all three vertices on the hole's circle they lie inside the "
                             "hole (split those faces to avoid it)");
  }
  res.seconds = seconds_since(t0);
  return res;
}

}  // namespace conformal_detail

ConformalResult conformal_disk_map(const SurfaceMesh& mesh, const ConformalOptions& options) {
  return planar_circle_map(mesh, options, ConformalTarget::Disk, false);
}

ConformalResult circle_domain_map(const SurfaceMesh& mesh, const ConformalOptions& options) {
  return planar_circle_map(mesh, options, ConformalTarget::CircleDomain, false);
}

}  // namespace brenier
