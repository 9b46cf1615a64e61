// Area-preserving and importance-driven maps: conformal map, semi-discrete OT centroids,
// mass correction, flip guard (untangling) and local area polish.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "brenier/param/area_preserving.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <iomanip>
#include <sstream>

#include <Eigen/Dense>
#include <Eigen/SparseCholesky>

#include "brenier/core/error.h"
#include "brenier/core/timing.h"
#include "brenier/geometry/face_geometry.h"
#include "brenier/ot/planar_domain.h"
#include "brenier/ot/semi_discrete_ot.h"
#include "brenier/ot/spherical_ot.h"
#include "brenier/untangle/untangle.h"
#include "measure_spread.h"

namespace brenier {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kInf = std::numeric_limits<double>::infinity();

/// Signed area of the image triangle (a, b, c): planar (z ignored) or spherical (the
/// geodesic triangle, negative when det[a, b, c] < 0).
double signed_area(bool sphere, const Vector3d& a, const Vector3d& b, const Vector3d& c) {
  if (!sphere) return 0.5 * ((b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x()));
  // det[a, b, c] = a · ((b − a) × (c − a)) loses less to cancellation on small triangles.
  const double det = a.dot((b - a).cross(c - a));
  const double den = 1.0 + a.dot(b) + b.dot(c) + c.dot(a);
  return 2.0 * std::atan2(det, den);
}

/// Face f of the input mesh isometrically in the plane: the edge matrix [p1 − p0, p2 − p0]
/// with p1 − p0 along the x axis (counter-clockwise, det = 2 × its area).
Eigen::Matrix2d input_triangle_frame(const Points3& V, const Triangles& F, Index f) {
  const Vector3d a = V.row(F(f, 1)) - V.row(F(f, 0));
  const Vector3d b = V.row(F(f, 2)) - V.row(F(f, 0));
  const double la = a.norm();
  const Vector3d ea = la > 0 ? Vector3d(a / la) : Vector3d(1, 0, 0);
  const double bx = b.dot(ea), by = (b - bx * ea).norm();
  Eigen::Matrix2d M;
  M << la, bx, 0, by;
  return M;
}

/// The image being improved, with the constraints of each vertex.
struct Work {
  bool sphere = false;
  const Triangles* F = nullptr;
  Points3 X;                                   // n×3
  std::vector<std::vector<Index>> vfaces;      // faces around each vertex
  std::vector<std::vector<Index>> nbrs;        // neighbours of each vertex
  std::vector<int> loop;                       // loop index per vertex, −1 interior
  std::vector<std::array<Index, 2>> loop_nbrs; // previous / next vertex on its loop
  std::vector<Vector2d> center;                // per loop
  std::vector<double> radius;
  std::vector<bool> outer;                     // per loop: the outer circle
  std::vector<bool> forced;                    // faces with all three corners on one inner loop
  std::vector<Eigen::Matrix2d> shape_inverse;  // per face: inverse of the input edge matrix

  /// Conformal distortion of face f with vertex v at p: the MIPS energy ‖J‖²_F / (2 det J)
  /// − 1 of the linear map from the input triangle to the image triangle (0 iff similar;
  /// sphere: the chord triangle in its own plane); +∞ when folded.
  double mips_with(Index f, Index v, const Vector3d& p) const {
    std::array<Vector3d, 3> c;
    for (int k = 0; k < 3; ++k) {
      const Index u = (*F)(f, k);
      c[k] = u == v ? p : Vector3d(X.row(u).transpose());
    }
    const Vector3d a = c[1] - c[0], b = c[2] - c[0];
    Eigen::Matrix2d E;
    if (sphere) {
      const double la = a.norm();
      if (!(la > 0)) return kInf;
      const Vector3d ea = a / la;
      const double bx = b.dot(ea), by = (b - bx * ea).norm();
      E << la, bx, 0, by;
    } else {
      E << a.x(), b.x(), a.y(), b.y();
    }
    const Eigen::Matrix2d J = E * shape_inverse[f];
    const double det = J.determinant();
    if (!(det > 0)) return kInf;
    return J.squaredNorm() / (2 * det) - 1;
  }

  double face_area(Index f) const {
    return signed_area(sphere, X.row((*F)(f, 0)).transpose(), X.row((*F)(f, 1)).transpose(),
                       X.row((*F)(f, 2)).transpose());
  }
  /// Face area with vertex v at p instead.
  double face_area_with(Index f, Index v, const Vector3d& p) const {
    std::array<Vector3d, 3> c;
    for (int k = 0; k < 3; ++k) {
      const Index u = (*F)(f, k);
      c[k] = u == v ? p : Vector3d(X.row(u).transpose());
    }
    return signed_area(sphere, c[0], c[1], c[2]);
  }
  void project(Index v) {
    if (sphere) {
      const double r = X.row(v).norm();
      if (r > 0) X.row(v) /= r;
    } else if (loop[v] >= 0) {
      const Vector2d c = center[loop[v]];
      Vector2d d(X(v, 0) - c.x(), X(v, 1) - c.y());
      const double r = d.norm();
      if (r > 0) d *= radius[loop[v]] / r;
      else d = Vector2d(radius[loop[v]], 0);
      X(v, 0) = c.x() + d.x(), X(v, 1) = c.y() + d.y();
      X(v, 2) = 0;
    }
  }
  Index folded() const {
    Index k = 0;
    for (Index f = 0; f < F->rows(); ++f)
      if (!forced[f] && !(face_area(f) > 0)) ++k;
    return k;
  }
};

/// logA of image areas a (unsigned, zero faces skipped) against shares q.
double log_area_mean(const Work& w, const VectorXd& q) {
  const Index m = w.F->rows();
  VectorXd a(m);
  double total = 0;
  for (Index f = 0; f < m; ++f) {
    a[f] = std::abs(w.face_area(f));
    if (!w.forced[f] && a[f] > 0 && std::isfinite(a[f])) total += a[f];
  }
  double s = 0, qs = 0;
  Index k = 0;
  for (Index f = 0; f < m; ++f)
    if (!w.forced[f] && a[f] > 0 && std::isfinite(a[f])) qs += q[f];
  for (Index f = 0; f < m; ++f) {
    if (w.forced[f] || !(a[f] > 0) || !std::isfinite(a[f])) continue;
    s += std::abs(std::log((a[f] / total) / (q[f] / qs)));
    ++k;
  }
  return k ? s / k : kInf;
}

/// Barycentric vertex areas of the image, scaled to total `measure`.
VectorXd image_vertex_areas(const Work& w, double measure) {
  VectorXd alpha = VectorXd::Zero(w.X.rows());
  for (Index f = 0; f < w.F->rows(); ++f) {
    const double a = std::max(w.face_area(f), 0.0) / 3;
    for (int k = 0; k < 3; ++k) alpha[(*w.F)(f, k)] += a;
  }
  const double s = alpha.sum();
  if (s > 0) alpha *= measure / s;
  return alpha;
}

/// Moves vertex v to a point where every face of its star has positive area, if one exists
/// with its neighbours fixed: the vertex average of the kernel of its link polygon (planar;
/// on the sphere in the gnomonic chart at v, which keeps the orientation of triangles), or
/// along its circle for a boundary vertex. Returns whether it moved. Never creates a fold.
bool kernel_move(Work& w, Index v) {
  const auto& faces = w.vfaces[v];
  if (faces.empty()) return false;
  const Vector3d x = w.X.row(v).transpose();
  auto min_area_at = [&](const Vector3d& p) {
    double lo = kInf;
    for (Index f : faces)
      if (!w.forced[f]) lo = std::min(lo, w.face_area_with(f, v, p));
    return lo;
  };
  if (!w.sphere && w.loop[v] >= 0) {
    const Vector2d c = w.center[w.loop[v]];
    const double rad = w.radius[w.loop[v]];
    const Index a = w.loop_nbrs[v][0], b = w.loop_nbrs[v][1];
    const double t0 = std::atan2(x.y() - c.y(), x.x() - c.x());
    auto rel = [&](Index u) {
      double t = std::atan2(w.X(u, 1) - c.y(), w.X(u, 0) - c.x()) - t0;
      while (t > std::numbers::pi) t -= 2 * std::numbers::pi;
      while (t < -std::numbers::pi) t += 2 * std::numbers::pi;
      return t;
    };
    double ta = rel(a), tb = rel(b);
    if (ta > tb) std::swap(ta, tb);
    double best = min_area_at(x), best_t = 0;
    for (int k = 1; k < 64; ++k) {
      const double t = ta + (tb - ta) * k / 64.0;
      const Vector3d p(c.x() + rad * std::cos(t0 + t), c.y() + rad * std::sin(t0 + t), 0);
      const double val = min_area_at(p);
      if (val > best) best = val, best_t = t;
    }
    if (!(best > 0) || best_t == 0) return false;
    w.X.row(v) << c.x() + rad * std::cos(t0 + best_t), c.y() + rad * std::sin(t0 + best_t), 0;
    return true;
  }
  // chart: planar coordinates, or gnomonic at x on the sphere
  Vector3d e1(1, 0, 0), e2(0, 1, 0);
  if (w.sphere) e1 = x.unitOrthogonal(), e2 = x.cross(e1).normalized();
  auto chart = [&](const Vector3d& b, Eigen::Vector2d& out) {
    if (!w.sphere) {
      out = Eigen::Vector2d(b.x(), b.y());
      return true;
    }
    const double d = b.dot(x);
    if (!(d > 1e-3)) return false;
    const Vector3d g = b / d - x;
    out = Eigen::Vector2d(g.dot(e1), g.dot(e2));
    return true;
  };
  // half-planes α + g·p > 0, one per star face (v, b, c) counter-clockwise
  std::vector<Eigen::Vector3d> H;  // (gx, gy, α)
  for (Index f : faces) {
    if (w.forced[f]) continue;
    int k = 0;
    while ((*w.F)(f, k) != v) ++k;
    Eigen::Vector2d b, c;
    if (!chart(w.X.row((*w.F)(f, (k + 1) % 3)).transpose(), b) ||
        !chart(w.X.row((*w.F)(f, (k + 2) % 3)).transpose(), c))
      return false;
    const double gx = 0.5 * (b.y() - c.y()), gy = 0.5 * (c.x() - b.x());
    const double al = 0.5 * (b.x() * c.y() - b.y() * c.x());
    const double norm = std::hypot(gx, gy);
    if (!(norm > 0)) return false;
    H.emplace_back(gx / norm, gy / norm, al / norm);
  }
  if (H.size() < 2) return false;
  double scale = 0;
  for (const auto& h : H) scale = std::max(scale, std::abs(h.z()));
  const double tol = 1e-12 * std::max(scale, 1e-300);
  Eigen::Vector2d sum(0, 0);
  int count = 0;
  for (std::size_t i = 0; i < H.size(); ++i)
    for (std::size_t j = i + 1; j < H.size(); ++j) {
      const double det = H[i].x() * H[j].y() - H[i].y() * H[j].x();
      if (std::abs(det) < 1e-14) continue;
      // g_i·p = −α_i, g_j·p = −α_j
      const Eigen::Vector2d p((-H[i].z() * H[j].y() + H[j].z() * H[i].y()) / det,
                              (-H[j].z() * H[i].x() + H[i].z() * H[j].x()) / det);
      bool inside = true;
      for (const auto& h : H)
        if (h.x() * p.x() + h.y() * p.y() + h.z() < -tol) {
          inside = false;
          break;
        }
      if (inside) sum += p, ++count;
    }
  if (count < 3) return false;
  const Eigen::Vector2d p = sum / count;
  Vector3d q = w.sphere ? Vector3d((x + p.x() * e1 + p.y() * e2).normalized())
                        : Vector3d(p.x(), p.y(), 0);
  if (!(min_area_at(q) > 0)) return false;
  w.X.row(v) = q.transpose();
  return true;
}

/// Untangling: kernel moves of the vertices of folded faces, then of growing rings around
/// them when that stalls. The number of folded faces never increases.
long untangle(Work& w, int rounds, int max_rings) {
  const Index n = w.X.rows(), m = w.F->rows();
  long moves = 0;
  Index folded = w.folded();
  int ring = 0;
  for (int r = 0; r < rounds * (max_rings + 1) && folded > 0; ++r) {
    std::vector<char> in(n, 0);
    std::vector<Index> region;
    for (Index f = 0; f < m; ++f)
      if (!w.forced[f] && !(w.face_area(f) > 0))
        for (int k = 0; k < 3; ++k) {
          const Index v = (*w.F)(f, k);
          if (!in[v]) in[v] = 1, region.push_back(v);
        }
    for (int g = 0; g < ring; ++g) {
      const std::vector<Index> old = region;
      for (Index v : old)
        for (Index u : w.nbrs[v])
          if (!in[u]) in[u] = 1, region.push_back(u);
    }
    // outer vertices first, folded ones last, so they see the relaxed neighbourhood
    std::reverse(region.begin(), region.end());
    for (Index v : region)
      if (kernel_move(w, v)) ++moves;
    const Index now = w.folded();
    if (now >= folded) ring = std::min(ring + 1, max_rings);
    folded = now;
  }
  return moves;
}

/// Nonlinear Gauss–Seidel on Σ_f log²(a_f / t_f), one vertex at a time, folds barred.
struct PolishStats {
  long moves = 0;
  int sweeps = 0;
};

/// Mean over faces of log²(a_f / t_f) + λ·mips_f: what the polish lowers.
double polish_energy(const Work& w, const VectorXd& q, double lambda) {
  const Index m = w.F->rows();
  double total = 0, qs = 0;
  for (Index f = 0; f < m; ++f)
    if (!w.forced[f]) total += std::abs(w.face_area(f)), qs += q[f];
  double e = 0;
  for (Index f = 0; f < m; ++f) {
    if (w.forced[f]) continue;
    const double a = w.face_area(f);
    if (!(a > 0)) continue;
    const double l = std::log((a / total) / (q[f] / qs));
    e += l * l;
    if (lambda > 0) {
      const Index v = (*w.F)(f, 0);
      e += lambda * w.mips_with(f, v, w.X.row(v).transpose());
    }
  }
  return e / std::max<Index>(1, m);
}

PolishStats polish(Work& w, const VectorXd& q, int max_sweeps, double tolerance, double lambda) {
  PolishStats st;
  const Index n = w.X.rows(), m = w.F->rows();
  double prev = polish_energy(w, q, lambda);
  for (int sweep = 0; sweep < max_sweeps; ++sweep) {
    double total = 0, qs = 0;
    for (Index f = 0; f < m; ++f)
      if (!w.forced[f]) total += std::abs(w.face_area(f)), qs += q[f];
    for (Index v = 0; v < n; ++v) {
      const auto& faces = w.vfaces[v];
      if (faces.empty()) continue;
      bool ok = true;
      for (Index f : faces)
        if (!w.forced[f] && !(w.face_area(f) > 0)) ok = false;
      if (!ok) continue;  // folded star: left to the untangling
      const Vector3d x = w.X.row(v).transpose();
      // local frame
      Vector3d e1, e2;
      const bool circle = !w.sphere && w.loop[v] >= 0;
      double scale = 0;
      for (Index u : w.nbrs[v]) scale += (w.X.row(u).transpose() - x).norm();
      scale /= std::max<std::size_t>(1, w.nbrs[v].size());
      if (!(scale > 0)) continue;
      if (w.sphere) {
        e1 = x.unitOrthogonal();
        e2 = x.cross(e1).normalized();
      } else {
        e1 = Vector3d(1, 0, 0), e2 = Vector3d(0, 1, 0);
      }
      const Vector2d c = circle ? w.center[w.loop[v]] : Vector2d::Zero();
      const double rad = circle ? w.radius[w.loop[v]] : 0;
      const double theta = circle ? std::atan2(x.y() - c.y(), x.x() - c.x()) : 0;
      auto point = [&](double s, double t) -> Vector3d {
        if (circle) {
          const double a = theta + s / rad;
          return Vector3d(c.x() + rad * std::cos(a), c.y() + rad * std::sin(a), 0);
        }
        Vector3d p = x + s * e1 + t * e2;
        if (w.sphere) p.normalize();
        return p;
      };
      auto energy = [&](const Vector3d& p) {
        double e = 0;
        for (Index f : faces) {
          if (w.forced[f]) continue;
          const double a = w.face_area_with(f, v, p);
          if (!(a > 0)) return kInf;
          const double l = std::log((a / total) / (q[f] / qs));
          e += l * l;
          if (lambda > 0) {
            const double d = w.mips_with(f, v, p);
            if (!std::isfinite(d)) return kInf;
            e += lambda * d;
          }
        }
        return e;
      };
      const double e0 = energy(x);
      const double h = 1e-4 * scale;
      Eigen::Vector2d g;
      Eigen::Matrix2d H;
      if (circle) {
        const double ep = energy(point(h, 0)), em = energy(point(-h, 0));
        if (!std::isfinite(ep) || !std::isfinite(em)) continue;
        const double g1 = (ep - em) / (2 * h), h1 = (ep - 2 * e0 + em) / (h * h);
        g = Eigen::Vector2d(g1, 0);
        H << (h1 > 0 ? h1 : std::abs(g1) / (0.1 * scale) + 1e-300), 0, 0, 1;
      } else {
        const double epx = energy(point(h, 0)), emx = energy(point(-h, 0));
        const double epy = energy(point(0, h)), emy = energy(point(0, -h));
        const double epp = energy(point(h, h)), emm = energy(point(-h, -h));
        const double epm = energy(point(h, -h)), emp = energy(point(-h, h));
        if (!std::isfinite(epx + emx + epy + emy + epp + emm + epm + emp)) continue;
        g = Eigen::Vector2d((epx - emx) / (2 * h), (epy - emy) / (2 * h));
        H(0, 0) = (epx - 2 * e0 + emx) / (h * h);
        H(1, 1) = (epy - 2 * e0 + emy) / (h * h);
        H(0, 1) = H(1, 0) = (epp - epm - emp + emm) / (4 * h * h);
      }
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(H);
      Eigen::Vector2d lam = es.eigenvalues();
      const double floor = std::max(1e-8 * std::abs(lam.maxCoeff()), 1e-300);
      for (int k = 0; k < 2; ++k) lam[k] = std::max(lam[k], floor);
      Eigen::Vector2d d = -es.eigenvectors() * (lam.cwiseInverse().asDiagonal() *
                                                (es.eigenvectors().transpose() * g));
      if (circle) d[1] = 0;
      const double len = d.norm();
      if (!(len > 0) || !std::isfinite(len)) continue;
      if (len > 0.3 * scale) d *= 0.3 * scale / len;
      double step = 1;
      for (int k = 0; k < 12; ++k, step *= 0.5) {
        const Vector3d p = point(step * d[0], step * d[1]);
        if (energy(p) < e0) {
          w.X.row(v) = p.transpose();
          ++st.moves;
          break;
        }
      }
    }
    ++st.sweeps;
    const double cur = polish_energy(w, q, lambda);
    if (prev - cur < tolerance * prev) {
      prev = cur;
      break;
    }
    prev = cur;
  }
  return st;
}

/// Global stage of the polish: limited-memory BFGS on the same energy Σ_f log²(a_f / t_f) +
/// λ·MIPS_f, all vertices at once (the Gauss–Seidel sweeps above remove the face-to-face
/// error quickly but the smooth, long-range part of it only slowly; on long limbs that part
/// dominates). Exact gradients: the planar or spherical (Van Oosterom–Strackee) area, and the
/// MIPS term through ‖J‖²/(2 det J) = Σ_i cot θ_i |e′_i|² / (4 A′) (θ_i the input angles,
/// e′_i the image edges opposite them, A′ the image (chord) triangle's area). Each vertex
/// moves in its tangent space (the plane; the tangent of its circle; the tangent plane of S²,
/// then back onto it); vertices of folded faces stay. A step is kept only when no face folds
/// and the energy drops (Armijo); the initial inverse Hessian is the Gauss–Newton diagonal
/// of the area term. Returns the iterations taken.
struct LbfgsStats {
  int iterations = 0;
  double energy_start = 0, energy_end = 0;
};

LbfgsStats polish_lbfgs(Work& w, const Points3& V, const VectorXd& q, int max_iterations,
                        double tolerance, double lambda) {
  LbfgsStats st;
  const Index n = w.X.rows(), m = w.F->rows();
  const Triangles& F = *w.F;
  if (max_iterations <= 0 || n == 0) return st;
  // active faces: positive now and not forced; vertices of the others are frozen
  std::vector<char> active(m, 0), frozen(n, 0);
  double total = 0, qs = 0;
  for (Index f = 0; f < m; ++f) {
    if (w.forced[f]) continue;
    const double a = w.face_area(f);
    if (a > 0) {
      active[f] = 1, total += a, qs += q[f];
    } else {
      for (int k = 0; k < 3; ++k) frozen[F(f, k)] = 1;
    }
  }
  if (!(total > 0) || !(qs > 0)) return st;
  VectorXd target(m);
  for (Index f = 0; f < m; ++f) target[f] = q[f] / qs * total;
  // cot of the input angle at each corner (opposite the edge between the other two)
  Eigen::MatrixXd cot(m, 3);
  for (Index f = 0; f < m; ++f)
    for (int k = 0; k < 3; ++k) {
      const Vector3d a = V.row(F(f, k)), b = V.row(F(f, (k + 1) % 3)), c = V.row(F(f, (k + 2) % 3));
      const Vector3d u = b - a, v = c - a;
      const double s = u.cross(v).norm();
      cot(f, k) = s > 0 ? u.dot(v) / s : 0;
    }
  for (Index i = 0; i < n; ++i)
    if (w.vfaces[i].empty()) frozen[i] = 1;
  const bool sphere = w.sphere;
  // energy and (projected) gradient at X; +∞ when an active face folds
  auto evaluate = [&](const Points3& X, Points3* G, VectorXd* diag) {
    if (G) G->setZero(n, 3);
    if (diag) diag->setZero(n);
    double e = 0;
    for (Index f = 0; f < m; ++f) {
      if (!active[f]) continue;
      const Index i0 = F(f, 0), i1 = F(f, 1), i2 = F(f, 2);
      const Vector3d p0 = X.row(i0), p1 = X.row(i1), p2 = X.row(i2);
      double a;
      Vector3d g0, g1, g2;  // ∂a/∂p
      if (sphere) {
        const double N = p0.dot(p1.cross(p2));
        const double D = 1 + p0.dot(p1) + p1.dot(p2) + p2.dot(p0);
        a = 2 * std::atan2(N, D);
        const double s = 2 / (N * N + D * D);
        g0 = s * (D * p1.cross(p2) - N * (p1 + p2));
        g1 = s * (D * p2.cross(p0) - N * (p2 + p0));
        g2 = s * (D * p0.cross(p1) - N * (p0 + p1));
      } else {
        a = 0.5 * ((p1.x() - p0.x()) * (p2.y() - p0.y()) - (p1.y() - p0.y()) * (p2.x() - p0.x()));
        g0 = 0.5 * Vector3d(p1.y() - p2.y(), p2.x() - p1.x(), 0);
        g1 = 0.5 * Vector3d(p2.y() - p0.y(), p0.x() - p2.x(), 0);
        g2 = 0.5 * Vector3d(p0.y() - p1.y(), p1.x() - p0.x(), 0);
      }
      if (!(a > 0)) return kInf;
      const double l = std::log(a / target[f]);
      e += l * l;
      if (G) {
        const double c = 2 * l / a;
        G->row(i0) += c * g0.transpose(), G->row(i1) += c * g1.transpose(),
            G->row(i2) += c * g2.transpose();
      }
      if (diag) {
        const double c = 2 / (a * a);
        (*diag)[i0] += c * g0.squaredNorm(), (*diag)[i1] += c * g1.squaredNorm(),
            (*diag)[i2] += c * g2.squaredNorm();
      }
      if (lambda > 0) {
        // chord triangle: A′ and ∂A′/∂p = ½ n̂ × (opposite edge, counter-clockwise)
        const Vector3d nrm = (p1 - p0).cross(p2 - p0);
        const double A2 = nrm.norm();
        if (!(A2 > 0)) return kInf;
        const Vector3d nh = nrm / A2;
        const Vector3d e0 = p2 - p1, e1 = p0 - p2, e2 = p1 - p0;  // opposite corners 0, 1, 2
        const double S = cot(f, 0) * e0.squaredNorm() + cot(f, 1) * e1.squaredNorm() +
                         cot(f, 2) * e2.squaredNorm();
        const double A = 0.5 * A2;
        const double mips = S / (4 * A);
        e += lambda * (mips - 1);
        if (G) {
          // ∂S: corner k's edge e_k runs from p_{k+1} to p_{k+2}
          Vector3d dS0 = 2 * (cot(f, 1) * e1 - cot(f, 2) * e2);
          Vector3d dS1 = 2 * (cot(f, 2) * e2 - cot(f, 0) * e0);
          Vector3d dS2 = 2 * (cot(f, 0) * e0 - cot(f, 1) * e1);
          const Vector3d dA0 = 0.5 * nh.cross(e0), dA1 = 0.5 * nh.cross(e1),
                         dA2 = 0.5 * nh.cross(e2);
          const double u = lambda / (4 * A), v = lambda * S / (4 * A * A);
          G->row(i0) += (u * dS0 - v * dA0).transpose();
          G->row(i1) += (u * dS1 - v * dA1).transpose();
          G->row(i2) += (u * dS2 - v * dA2).transpose();
        }
      }
    }
    if (G)
      for (Index i = 0; i < n; ++i) {
        Vector3d g = G->row(i).transpose();
        const Vector3d x = X.row(i).transpose();
        if (frozen[i]) {
          g.setZero();
        } else if (sphere) {
          g -= g.dot(x) * x;
        } else if (w.loop[i] >= 0) {
          const Vector2d c = w.center[w.loop[i]];
          Vector3d t(-(x.y() - c.y()), x.x() - c.x(), 0);
          const double tn = t.norm();
          g = tn > 0 ? Vector3d(g.dot(t) / (tn * tn) * t) : Vector3d::Zero();
        } else {
          g.z() = 0;
        }
        G->row(i) = g.transpose();
      }
    return e;
  };
  auto retract = [&](Points3& X) {
    std::swap(w.X, X);
    for (Index i = 0; i < n; ++i)
      if (!frozen[i]) w.project(i);
    std::swap(w.X, X);
  };
  Points3 G, Gn, Xn;
  VectorXd diag;
  double e = evaluate(w.X, &G, &diag);
  st.energy_start = st.energy_end = e;
  if (!std::isfinite(e)) return st;
  // preconditioner: the inverse Gauss–Newton diagonal (floored)
  VectorXd pre(n);
  auto set_pre = [&]() {
    const double mean = diag.sum() / std::max<Index>(1, n);
    for (Index i = 0; i < n; ++i) pre[i] = 1.0 / std::max(diag[i], 1e-6 * mean + 1e-300);
  };
  set_pre();
  // local scale per vertex (shortest incident image edge) caps each step
  auto min_edge = [&](const Points3& X) {
    VectorXd h = VectorXd::Constant(n, kInf);
    for (Index f = 0; f < m; ++f)
      for (int k = 0; k < 3; ++k) {
        const Index a = F(f, k), b = F(f, (k + 1) % 3);
        const double d = (X.row(a) - X.row(b)).norm();
        h[a] = std::min(h[a], d), h[b] = std::min(h[b], d);
      }
    return h;
  };
  VectorXd h = min_edge(w.X);
  const int mem = 8;
  std::vector<Points3> S, Y;
  std::vector<double> rho;
  double window_start = e;
  for (int it = 0; it < max_iterations; ++it) {
    // two-loop recursion with the diagonal initial inverse Hessian
    Points3 d = -G;
    std::vector<double> alpha(S.size());
    for (int k = static_cast<int>(S.size()) - 1; k >= 0; --k) {
      alpha[k] = rho[k] * (S[k].cwiseProduct(d)).sum();
      d -= alpha[k] * Y[k];
    }
    double gamma = 1;
    if (!S.empty()) {
      const Points3& y = Y.back();
      double yhy = 0;
      for (Index i = 0; i < n; ++i) yhy += pre[i] * y.row(i).squaredNorm();
      gamma = yhy > 0 ? 1.0 / (rho.back() * yhy) : 1.0;
    }
    for (Index i = 0; i < n; ++i) d.row(i) *= gamma * pre[i];
    for (std::size_t k = 0; k < S.size(); ++k) {
      const double beta = rho[k] * (Y[k].cwiseProduct(d)).sum();
      d += (alpha[k] - beta) * S[k];
    }
    double slope = (G.cwiseProduct(d)).sum();
    if (!(slope < 0)) {  // not a descent direction: restart from the preconditioned gradient
      S.clear(), Y.clear(), rho.clear();
      for (Index i = 0; i < n; ++i) d.row(i) = -pre[i] * G.row(i);
      slope = (G.cwiseProduct(d)).sum();
      if (!(slope < 0)) break;
    }
    double step = 1;
    for (Index i = 0; i < n; ++i) {
      const double len = d.row(i).norm();
      if (len > 0 && std::isfinite(h[i])) step = std::min(step, 0.3 * h[i] / len);
    }
    bool accepted = false;
    double en = kInf;
    for (int k = 0; k < 30; ++k, step *= 0.5) {
      Xn = w.X + step * d;
      retract(Xn);
      en = evaluate(Xn, nullptr, nullptr);
      if (en <= e + 1e-4 * step * slope) {
        accepted = true;
        break;
      }
    }
    if (!accepted) {
      if (S.empty()) break;
      S.clear(), Y.clear(), rho.clear();
      continue;
    }
    // the Gauss–Newton diagonal is only needed where the preconditioner is refreshed
    const bool refresh = (st.iterations + 1) % 10 == 0;
    VectorXd dn;
    en = evaluate(Xn, &Gn, refresh ? &dn : nullptr);
    Points3 s = Xn - w.X, y = Gn - G;
    const double sy = (s.cwiseProduct(y)).sum();
    if (sy > 1e-300) {
      if (static_cast<int>(S.size()) == mem) S.erase(S.begin()), Y.erase(Y.begin()), rho.erase(rho.begin());
      S.push_back(std::move(s)), Y.push_back(std::move(y)), rho.push_back(1.0 / sy);
    }
    w.X = Xn, G = Gn, e = en;
    ++st.iterations;
    if (refresh) {
      diag = std::move(dn);
      set_pre();
      h = min_edge(w.X);
      if (window_start - e < tolerance * window_start) break;
      window_start = e;
    }
  }
  st.energy_end = e;
  return st;
}

/// Crowding clusters: vertices joined by image edges shorter than `delta` or sharing one
/// position exactly (union–find). cluster[i] ∈ [0, count); `crowded` = vertices in clusters
/// of two or more.
struct Clusters {
  std::vector<Index> of;  // cluster per vertex
  Index count = 0;
  Index crowded = 0;
  std::vector<Index> size;
};

Clusters crowd_clusters(const Work& w, double delta, Index min_size = 1) {
  const Index n = w.X.rows();
  std::vector<Index> parent(n);
  for (Index i = 0; i < n; ++i) parent[i] = i;
  auto find = [&](Index i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  auto unite = [&](Index a, Index b) {
    a = find(a), b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  };
  for (Index v = 0; v < n; ++v)
    for (Index u : w.nbrs[v])
      if (u > v && !((w.X.row(u) - w.X.row(v)).norm() >= delta)) unite(u, v);
  std::map<std::array<double, 3>, Index> seen;
  for (Index i = 0; i < n; ++i) {
    auto [it, fresh] = seen.emplace(std::array<double, 3>{w.X(i, 0), w.X(i, 1), w.X(i, 2)}, i);
    if (!fresh) unite(i, it->second);
  }
  // clusters smaller than min_size (a few short input edges, not crowding) are split
  // again, except for points at one exact position
  if (min_size > 2) {
    std::vector<Index> size(n, 0);
    for (Index i = 0; i < n; ++i) ++size[find(i)];
    std::vector<Index> root(n);
    for (Index i = 0; i < n; ++i) root[i] = find(i);
    std::map<std::array<double, 3>, Index> exact;
    for (Index i = 0; i < n; ++i) {
      if (size[root[i]] >= min_size) continue;
      auto [it, fresh] =
          exact.emplace(std::array<double, 3>{w.X(i, 0), w.X(i, 1), w.X(i, 2)}, i);
      parent[i] = fresh ? i : it->second;
    }
    for (Index i = 0; i < n; ++i)
      if (size[root[i]] >= min_size) parent[i] = root[i];
  }
  Clusters c;
  c.of.assign(n, -1);
  std::vector<Index> id(n, -1);
  for (Index i = 0; i < n; ++i) {
    const Index r = find(i);
    if (id[r] < 0) id[r] = c.count++, c.size.push_back(0);
    c.of[i] = id[r];
    ++c.size[id[r]];
  }
  for (Index i = 0; i < n; ++i)
    if (c.size[c.of[i]] > 1) ++c.crowded;
  return c;
}

/// Re-embeds the vertices with is_free set: boundary vertices among them are spread along
/// their circle between their fixed loop neighbours (by input edge length), the others are
/// placed by the uniform-Laplacian (Tutte) harmonic extension of the fixed vertices (sphere:
/// in R³, then projected onto S²). A free component without a fixed neighbour stays.
void harmonic_fill(Work& w, const Points3& V, std::vector<char> is_free) {
  const Index n = w.X.rows();
  if (!w.sphere) {
    for (std::size_t l = 0; l < w.center.size(); ++l) {
      // the loop's vertices in order
      std::vector<Index> loop;
      Index start = -1;
      for (Index v = 0; v < n; ++v)
        if (w.loop[v] == static_cast<int>(l)) {
          start = v;
          if (!is_free[v]) break;
        }
      if (start < 0) continue;
      for (Index v = start;;) {
        loop.push_back(v);
        v = w.loop_nbrs[v][1];
        if (v == start || v < 0 || loop.size() > static_cast<std::size_t>(n)) break;
      }
      const std::size_t k = loop.size();
      const Vector2d c = w.center[l];
      const double rad = w.radius[l];
      auto angle = [&](Index v) { return std::atan2(w.X(v, 1) - c.y(), w.X(v, 0) - c.x()); };
      auto len = [&](Index a, Index b) { return (V.row(a) - V.row(b)).norm(); };
      const bool all_free = is_free[loop[0]] != 0;
      // runs of free vertices between fixed ones (or the whole loop, starting at loop[0])
      std::size_t i = 0;
      while (i < k) {
        if (!all_free && !is_free[loop[i]]) {
          ++i;
          continue;
        }
        const std::size_t a = all_free ? 0 : i - 1;  // fixed vertex before the run (index)
        std::size_t b = all_free ? 0 : i;
        if (!all_free)
          while (is_free[loop[b % k]]) ++b;
        const std::size_t end = all_free ? k : b;  // run = (a, end) exclusive, end mod k fixed
        double total = 0;
        for (std::size_t j = a; j < end; ++j) total += len(loop[j % k], loop[(j + 1) % k]);
        // outer loop counter-clockwise, inner loops clockwise (surface on the left)
        const double dir = w.outer[l] ? 1.0 : -1.0;
        const double t0 = angle(loop[a % k]);
        double span = 2 * std::numbers::pi;
        if (!all_free) {
          span = dir * (angle(loop[end % k]) - t0);
          while (span <= 0) span += 2 * std::numbers::pi;
          while (span > 2 * std::numbers::pi) span -= 2 * std::numbers::pi;
        }
        span *= dir;
        double acc = 0;
        for (std::size_t j = a + 1; j < end; ++j) {
          acc += len(loop[(j - 1) % k], loop[j % k]);
          const double t = t0 + span * (total > 0 ? acc / total : double(j - a) / (end - a));
          const Index v = loop[j % k];
          w.X.row(v) << c.x() + rad * std::cos(t), c.y() + rad * std::sin(t), 0;
          is_free[v] = 0;
        }
        if (all_free) is_free[loop[0]] = 0;
        i = end;
      }
    }
  }
  // one connected free component at a time; on the sphere in the stereographic chart from
  // the point opposite its ring's centre (caps beyond a hemisphere stay fold-free there)
  std::vector<Index> comp(n, -1);
  for (Index s = 0; s < n; ++s) {
    if (!is_free[s] || comp[s] >= 0 || w.nbrs[s].empty()) continue;
    std::vector<Index> verts{s}, ring;
    comp[s] = s;
    for (std::size_t h = 0; h < verts.size(); ++h)
      for (Index u : w.nbrs[verts[h]]) {
        if (is_free[u] && comp[u] < 0) comp[u] = s, verts.push_back(u);
        else if (!is_free[u]) ring.push_back(u);
      }
    if (ring.empty()) continue;  // nothing to extend from
    std::sort(ring.begin(), ring.end());
    ring.erase(std::unique(ring.begin(), ring.end()), ring.end());
    Vector3d c = Vector3d::Zero();
    for (Index u : ring) c += w.X.row(u).transpose();
    if (w.sphere) {
      if (!(c.norm() > 0)) c = w.X.row(ring[0]).transpose();
      c.normalize();
    }
    const Vector3d e1 = w.sphere ? Vector3d(c.unitOrthogonal()) : Vector3d(1, 0, 0);
    const Vector3d e2 = w.sphere ? Vector3d(c.cross(e1)) : Vector3d(0, 1, 0);
    auto chart = [&](Index u) -> Eigen::Vector2d {
      const Vector3d x = w.X.row(u).transpose();
      if (!w.sphere) return Eigen::Vector2d(x.x(), x.y());
      const double d = 1 + x.dot(c);  // projection from −c onto the plane at c
      const double k = d > 1e-12 ? 2 / d : 2e12;
      return Eigen::Vector2d(k * x.dot(e1), k * x.dot(e2));
    };
    std::map<Index, Index> idx;
    for (Index v : verts) idx.emplace(v, static_cast<Index>(idx.size()));
    const Index nf = static_cast<Index>(verts.size());
    std::vector<Triplet> T;
    Eigen::MatrixXd b = Eigen::MatrixXd::Zero(nf, 2);
    for (Index v : verts) {
      const Index i = idx[v];
      T.emplace_back(i, i, static_cast<double>(w.nbrs[v].size()));
      for (Index u : w.nbrs[v]) {
        if (is_free[u]) T.emplace_back(i, idx[u], -1.0);
        else b.row(i) += chart(u).transpose();
      }
    }
    SparseMatrix L(nf, nf);
    L.setFromTriplets(T.begin(), T.end());
    Eigen::SimplicialLDLT<SparseMatrix> ldlt(L);
    if (ldlt.info() != Eigen::Success) continue;
    const Eigen::MatrixXd x = ldlt.solve(b);
    if (!x.allFinite()) continue;
    for (Index v : verts) {
      const Eigen::Vector2d z = x.row(idx[v]).transpose();
      if (w.sphere) {
        // inverse of the chart: the sphere point whose projection from −c is z
        const double r2 = z.squaredNorm() / 4;
        const Vector3d p = ((1 - r2) * c + z.x() * e1 + z.y() * e2) / (1 + r2);
        w.X.row(v) = p.normalized().transpose();
      } else {
        w.X.row(v) << z.x(), z.y(), 0;
      }
    }
  }
}

/// Folded faces (signed area ≤ 0, forced faces aside) among `faces`.
Index folded_among(const Work& w, const std::vector<Index>& faces) {
  Index k = 0;
  for (Index f : faces)
    if (!w.forced[f] && !(w.face_area(f) > 0)) ++k;
  return k;
}

/// seed[v] = 1 for the vertices of folded faces; false when no face is folded.
bool mark_folded_vertices(const Work& w, std::vector<char>& seed) {
  const Triangles& F = *w.F;
  seed.assign(w.X.rows(), 0);
  bool any = false;
  for (Index f = 0; f < F.rows(); ++f)
    if (!w.forced[f] && !(w.face_area(f) > 0)) {
      any = true;
      for (int k = 0; k < 3; ++k) seed[F(f, k)] = 1;
    }
  return any;
}

/// The group of seed s: the seed vertices joined to it by mesh edges (marked done), when it
/// still touches a folded face (an earlier group's patch may have repaired it); else empty.
std::vector<Index> folded_group(const Work& w, const std::vector<char>& seed,
                                std::vector<char>& done, Index s) {
  if (!seed[s] || done[s]) return {};
  std::vector<Index> group{s};
  done[s] = 1;
  for (std::size_t h = 0; h < group.size(); ++h)
    for (Index u : w.nbrs[group[h]])
      if (seed[u] && !done[u]) done[u] = 1, group.push_back(u);
  std::vector<Index> gfaces;
  for (Index v : group) gfaces.insert(gfaces.end(), w.vfaces[v].begin(), w.vfaces[v].end());
  if (folded_among(w, gfaces) == 0) return {};
  return group;
}

/// Tutte patch repair, for what the barrier patches leave (heavily tangled images): each connected group of vertices of
/// folded faces, grown by r = 1, 2, … rings, is re-embedded by the Tutte (uniform-Laplacian)
/// extension of the ring of fixed vertices around it (harmonic_fill); a re-embedding is kept
/// only when no face it touches is folded (Tutte's theorem: fold-free when the ring is
/// convex in the chart, which growing rings approach). The number of folded faces never
/// increases. Returns the vertices re-placed.
long tutte_patch_repair(Work& w, const Points3& V, int max_rings) {
  const Index n = w.X.rows();
  long moved = 0;
  for (int pass = 0; pass < 3; ++pass) {
    std::vector<char> seed;
    if (!mark_folded_vertices(w, seed)) break;
    std::vector<char> done(n, 0);
    bool progress = false;
    for (Index s = 0; s < n; ++s) {
      const std::vector<Index> group = folded_group(w, seed, done, s);
      if (group.empty()) continue;
      std::vector<char> in(n, 0);
      std::vector<Index> region = group;
      for (Index v : region) in[v] = 1;
      for (int r = 1; r <= max_rings; ++r) {
        const std::size_t old = region.size();
        for (std::size_t h = 0; h < old; ++h)
          for (Index u : w.nbrs[region[h]])
            if (!in[u]) in[u] = 1, region.push_back(u);
        if (region.size() == old || region.size() * 2 > static_cast<std::size_t>(n)) break;
        std::vector<Index> faces;
        for (Index v : region) faces.insert(faces.end(), w.vfaces[v].begin(), w.vfaces[v].end());
        std::sort(faces.begin(), faces.end());
        faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
        const Index before = folded_among(w, faces);
        Points3 keep(static_cast<Index>(region.size()), 3);
        for (std::size_t i = 0; i < region.size(); ++i)
          keep.row(static_cast<Index>(i)) = w.X.row(region[i]);
        std::vector<char> is_free(n, 0);
        for (Index v : region) is_free[v] = 1;
        harmonic_fill(w, V, is_free);
        if (w.X.allFinite() && folded_among(w, faces) == 0) {
          moved += static_cast<long>(region.size());
          progress = progress || before > 0;
          break;
        }
        for (std::size_t i = 0; i < region.size(); ++i)
          w.X.row(region[i]) = keep.row(static_cast<Index>(i));
      }
    }
    if (!progress) break;
  }
  return moved;
}

/// How barrier_patch treats the region's vertices on a circle of the domain: fixed where they
/// are; first spread along their arc between fixed loop vertices (by input length), then
/// fixed; or sliding along their circle as unknowns of the untangling.
enum class LoopMode { Fixed, Spread, Slide };

/// Untangles the faces around `region` (its vertices free, every other vertex fixed) with the
/// foldover-free barrier of untangle_triangles (Garanzha et al. 2021): planar images directly,
/// sphere images in the gnomonic chart centred on the patch (great-circle triangles are
/// straight there and keep their orientation; the patch must lie well inside the hemisphere).
/// Reference triangles: the input triangles, scaled to their wanted share q_f of the patch's
/// area (in the chart: divided by the gnomonic area factor cos³ at the face). The region's
/// vertices on a circle of the domain are treated as `mode` says (LoopMode). The patch is
/// kept only when every face it touches is positive in the
/// image's own orientation test; otherwise the positions are restored. Returns whether kept.
bool barrier_patch(Work& w, const Points3& V, const VectorXd& q, const std::vector<Index>& region,
                   const UntangleOptions& options, LoopMode mode, std::vector<Index>& local) {
  const Triangles& F = *w.F;
  std::vector<Index> faces;
  for (Index v : region)
    for (Index f : w.vfaces[v])
      if (!w.forced[f]) faces.push_back(f);
  std::sort(faces.begin(), faces.end());
  faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
  if (faces.empty()) return false;
  // local numbering: the vertices of the patch faces
  std::vector<Index> verts;
  for (Index f : faces)
    for (int k = 0; k < 3; ++k)
      if (local[F(f, k)] < 0) local[F(f, k)] = static_cast<Index>(verts.size()), verts.push_back(F(f, k));
  const auto clear_local = [&] {
    for (Index v : verts) local[v] = -1;
  };
  std::vector<char> is_region(verts.size(), 0);
  for (Index v : region)
    if (local[v] >= 0) is_region[local[v]] = 1;
  Points3 keep(static_cast<Index>(verts.size()), 3);
  for (std::size_t i = 0; i < verts.size(); ++i) keep.row(static_cast<Index>(i)) = w.X.row(verts[i]);
  const auto restore = [&] {
    for (std::size_t i = 0; i < verts.size(); ++i) w.X.row(verts[i]) = keep.row(static_cast<Index>(i));
  };

  // circle vertices of the region: spread along their arcs, then fixed
  std::vector<char> fixed(verts.size(), 1);
  if (!w.sphere && mode == LoopMode::Spread) {
    std::vector<char> on_loop(w.X.rows(), 0);
    bool any = false;
    for (std::size_t i = 0; i < verts.size(); ++i)
      if (is_region[i] && w.loop[verts[i]] >= 0) on_loop[verts[i]] = 1, any = true;
    if (any) harmonic_fill(w, V, on_loop);
  }
  SlidingConstraints sliding;
  for (std::size_t i = 0; i < verts.size(); ++i) {
    const bool on_loop = !w.sphere && w.loop[verts[i]] >= 0;
    fixed[i] = !is_region[i] || (on_loop && mode != LoopMode::Slide);
    if (mode == LoopMode::Slide && on_loop && is_region[i]) {
      if (sliding.on.empty()) {
        sliding.on.assign(verts.size(), -1);
        for (std::size_t l = 0; l < w.center.size(); ++l) {
          sliding.center.emplace_back(w.center[l].x(), w.center[l].y(), 0.0);
          sliding.radius.push_back(w.radius[l]);
        }
      }
      sliding.on[i] = w.loop[verts[i]];
    }
  }

  // chart
  Vector3d c = Vector3d::Zero(), e1(1, 0, 0), e2(0, 1, 0);
  if (w.sphere) {
    for (Index v : verts) c += w.X.row(v).transpose();
    if (!(c.norm() > 0)) return clear_local(), false;
    c.normalize();
    e1 = c.unitOrthogonal(), e2 = c.cross(e1);
    for (Index v : verts)
      if (!(w.X.row(v).dot(c) > 0.2)) return clear_local(), false;  // too wide for the chart
  }
  const Index nl = static_cast<Index>(verts.size()), ml = static_cast<Index>(faces.size());
  Points2 P(nl, 2);
  for (Index i = 0; i < nl; ++i) {
    const Vector3d x = w.X.row(verts[i]).transpose();
    if (w.sphere) {
      const Vector3d g = x / x.dot(c);
      P(i, 0) = g.dot(e1), P(i, 1) = g.dot(e2);
    } else {
      P(i, 0) = x.x(), P(i, 1) = x.y();
    }
  }
  Triangles Fl(ml, 3);
  for (Index t = 0; t < ml; ++t)
    for (int k = 0; k < 3; ++k) Fl(t, k) = local[F(faces[t], k)];
  clear_local();
  // wanted chart areas: q_f (over the gnomonic factor), scaled to the patch's area, which the
  // fixed vertices determine
  std::vector<double> target(ml);
  double patch_area = 0, wanted = 0;
  for (Index t = 0; t < ml; ++t) {
    const Vector2d a = P.row(Fl(t, 0)), b = P.row(Fl(t, 1)), d = P.row(Fl(t, 2));
    patch_area += 0.5 * ((b - a).x() * (d - a).y() - (b - a).y() * (d - a).x());
    double factor = 1;
    if (w.sphere) {
      const Vector3d mid = (w.X.row(F(faces[t], 0)) + w.X.row(F(faces[t], 1)) + w.X.row(F(faces[t], 2))).transpose();
      const double cs = mid.normalized().dot(c);
      factor = 1.0 / (cs * cs * cs);
    }
    target[t] = q[faces[t]] * factor;
    wanted += target[t];
  }
  if (!(patch_area > 0) || !(wanted > 0)) return restore(), false;
  for (double& a : target) a *= patch_area / wanted;
  // reference shapes: the input triangles, as a soup of planar triangles
  Points2 soup(3 * ml, 2);
  Triangles Fs(ml, 3);
  for (Index t = 0; t < ml; ++t) {
    const Eigen::Matrix2d M = input_triangle_frame(V, F, faces[t]);
    soup.row(3 * t).setZero();
    soup.row(3 * t + 1) = M.col(0).transpose();
    soup.row(3 * t + 2) = M.col(1).transpose();
    Fs.row(t) << 3 * t, 3 * t + 1, 3 * t + 2;
  }
  const std::vector<Eigen::Matrix2d> ref = scaled_reference_triangles(soup, Fs, target);
  untangle_triangles(P, Fl, ref, fixed, {}, options, sliding);
  if (!P.allFinite()) return restore(), false;
  for (Index i = 0; i < nl; ++i) {
    if (fixed[i]) continue;
    if (w.sphere) w.X.row(verts[i]) = (c + P(i, 0) * e1 + P(i, 1) * e2).normalized().transpose();
    else w.X.row(verts[i]) << P(i, 0), P(i, 1), 0;
    w.project(verts[i]);  // a sliding vertex back onto its circle (exactly)
  }
  if (folded_among(w, faces) > 0) return restore(), false;
  return true;
}

/// Patch repair with the barrier: each connected group of vertices of folded faces, grown by
/// r rings (r = 1, 2, 4, …, max_rings; groups whose rings meet are merged), is untangled by
/// barrier_patch with its ring fixed; the first r that leaves no face of the patch folded is
/// kept. Planar images: a last patch takes every vertex off the domain's circles. The number
/// of folded faces never increases. Returns the vertices re-placed.
long barrier_repair(Work& w, const Points3& V, const VectorXd& q, int max_rings, double theta) {
  const Index n = w.X.rows();
  UntangleOptions uo;
  uo.theta = theta;
  std::vector<Index> local(n, -1);
  long moved = 0;
  for (int pass = 0; pass < 3; ++pass) {
    std::vector<char> seed;
    if (!mark_folded_vertices(w, seed)) return moved;
    std::vector<char> done(n, 0);
    bool progress = false;
    for (Index s = 0; s < n; ++s) {
      const std::vector<Index> group = folded_group(w, seed, done, s);
      if (group.empty()) continue;
      for (int r = 1; r <= max_rings; r = r < 2 ? r + 1 : 2 * r) {
        // ball of r rings around the group; seeds it reaches join the group
        std::vector<char> in(n, 0);
        std::vector<Index> region;
        const auto grow = [&](std::vector<Index> from) {
          for (Index v : from)
            if (!in[v]) in[v] = 1, region.push_back(v);
          std::size_t begin = 0;
          for (int k = 0; k < r; ++k) {
            const std::size_t end = region.size();
            for (std::size_t h = begin; h < end; ++h)
              for (Index u : w.nbrs[region[h]])
                if (!in[u]) in[u] = 1, region.push_back(u);
            begin = end;
          }
        };
        grow(group);
        for (bool more = true; more;) {
          more = false;
          std::vector<Index> extra;
          for (std::size_t h = 0; h < region.size(); ++h)
            for (Index u : w.nbrs[region[h]])
              if (seed[u] && !in[u]) extra.push_back(u);
          if (!extra.empty()) {
            for (Index u : extra) done[u] = 1;
            std::sort(extra.begin(), extra.end());
            extra.erase(std::unique(extra.begin(), extra.end()), extra.end());
            grow(extra);
            more = true;
          }
        }
        if (region.size() * 2 > static_cast<std::size_t>(n)) break;
        const bool on_circle = std::any_of(region.begin(), region.end(),
                                           [&](Index v) { return w.loop[v] >= 0; });
        if (barrier_patch(w, V, q, region, uo, LoopMode::Fixed, local) ||
            (on_circle && (barrier_patch(w, V, q, region, uo, LoopMode::Spread, local) ||
                           barrier_patch(w, V, q, region, uo, LoopMode::Slide, local)))) {
          moved += static_cast<long>(region.size());
          progress = true;
          break;
        }
      }
    }
    if (!progress) break;
  }
  std::vector<char> seed;
  if (!w.sphere && mark_folded_vertices(w, seed)) {
    // the whole image, the circles fixed; failing that, every vertex with the circle
    // vertices sliding along their circles
    std::vector<Index> region, all;
    for (Index v = 0; v < n; ++v)
      if (!w.vfaces[v].empty()) {
        all.push_back(v);
        if (w.loop[v] < 0) region.push_back(v);
      }
    if (barrier_patch(w, V, q, region, uo, LoopMode::Fixed, local) ||
        barrier_patch(w, V, q, all, uo, LoopMode::Slide, local))
      moved += static_cast<long>(region.size());
  }
  return moved;
}

/// Circle domain: the ear vertex of each face with all three corners on one inner circle (the
/// vertex whose two loop neighbours are its face's other corners) is moved radially 5e-5 ×
/// the radius off its circle to the other side of the chord (the deviation the conformal map
/// keeps too; the circle condition allows 1e-4), kept only when that orients every face of
/// the vertex positively. Returns the faces so repaired.
Index lift_ear_faces(Work& w) {
  if (w.sphere) return 0;
  const Triangles& F = *w.F;
  Index fixed = 0;
  for (Index f = 0; f < F.rows(); ++f) {
    if (!w.forced[f] || w.face_area(f) > 0) continue;
    for (int k = 0; k < 3; ++k) {
      const Index b = F(f, k), a = F(f, (k + 2) % 3), c = F(f, (k + 1) % 3);
      const auto& nb = w.loop_nbrs[b];
      if (!((nb[0] == a && nb[1] == c) || (nb[0] == c && nb[1] == a))) continue;
      const int l = w.loop[b];
      const Vector2d ctr = w.center[l];
      const Vector3d keep = w.X.row(b).transpose();
      const Vector2d d = Vector2d(keep.x(), keep.y()) - ctr;
      if (!(d.norm() > 0)) break;
      const Vector2d p = ctr + d / d.norm() * (w.radius[l] * (1 - 5e-5));
      w.X(b, 0) = p.x(), w.X(b, 1) = p.y();
      bool ok = true;
      for (Index g : w.vfaces[b]) ok = ok && w.face_area(g) > 0;
      if (ok) ++fixed;
      else w.X.row(b) = keep.transpose();
      break;
    }
  }
  return fixed;
}

/// Circle domain: the inner circles `holes` moved (towards the outer circle's centre, then
/// apart) until each keeps a gap of 2 % of its radius to the outer circle and the others.
void keep_holes_apart(Work& w, const std::vector<std::size_t>& holes, std::size_t outer) {
  const Vector2d o = w.center[outer];
  const double R = w.radius[outer];
  for (int it = 0; it < 50; ++it) {
    bool moved = false;
    for (std::size_t a : holes) {
      const double ra = 1.02 * w.radius[a];
      Vector2d d = w.center[a] - o;
      if (d.norm() + ra > R) {
        w.center[a] = o + d * ((R - ra) / std::max(d.norm(), 1e-300)), moved = true;
      }
      for (std::size_t b : holes) {
        if (b <= a) continue;
        const Vector2d e = w.center[b] - w.center[a];
        const double need = ra + 1.02 * w.radius[b], len = e.norm();
        if (len >= need) continue;
        const Vector2d u = len > 0 ? Vector2d(e / len) : Vector2d(1, 0);
        const double push = 0.5 * (need - len);
        w.center[a] -= push * u, w.center[b] += push * u, moved = true;
      }
    }
    if (!moved) break;
  }
}

/// Circle domain: image vertices off the circles that lie inside an inner circle (where the
/// OT domain, the image triangulation, still covered an enlarged hole) are reflected radially
/// through that circle, ρ ↦ r + κ (r − ρ) (κ ≤ 1 keeps them clear of the other circles): the
/// faces around the hole, inside out there, come out with their orientation restored.
void reflect_out_of_holes(Work& w) {
  if (w.sphere) return;
  for (std::size_t l = 0; l < w.center.size(); ++l) {
    if (w.outer[l]) continue;
    const Vector2d c = w.center[l];
    const double r = w.radius[l];
    double room = kInf;
    for (std::size_t k = 0; k < w.center.size(); ++k) {
      if (k == l) continue;
      const double d = (w.center[k] - c).norm();
      room = std::min(room, w.outer[k] ? w.radius[k] - d - r : d - w.radius[k] - r);
    }
    const double kappa = std::clamp(0.5 * room / r, 0.0, 1.0);
    for (Index v = 0; v < w.X.rows(); ++v) {
      if (w.loop[v] >= 0) continue;
      const Vector2d d(w.X(v, 0) - c.x(), w.X(v, 1) - c.y());
      const double rho = d.norm();
      if (!(rho < r) || !(rho > 0)) continue;
      const Vector2d p = c + d / rho * (r + kappa * (r - rho));
      w.X(v, 0) = p.x(), w.X(v, 1) = p.y();
    }
  }
}


/// Flip guard: kernel moves (untangle), then barrier patches for what they leave, Tutte patch
/// re-embeddings for what those leave (heavily tangled images), and the barrier again.
long repair_folds(Work& w, const Points3& V, const VectorXd& q, const AreaPreservingOptions& options) {
  reflect_out_of_holes(w);
  long moves = untangle(w, options.untangle_rounds, options.untangle_max_rings);
  if (w.folded() > 0 && options.patch_max_rings > 0) {
    moves += barrier_repair(w, V, q, options.patch_max_rings, options.untangle_theta);
    if (w.folded() > 0) {
      moves += tutte_patch_repair(w, V, options.patch_max_rings);
      if (w.folded() > 0) moves += barrier_repair(w, V, q, options.patch_max_rings, options.untangle_theta);
    }
    if (w.folded() > 0) moves += untangle(w, options.untangle_rounds, options.untangle_max_rings);
  }
  return moves;
}

/// Circle domain: the natural radius of each inner circle (circumference = the loop's input
/// length scaled by √(|Ω| / input area)), |Ω| the unit disk minus the inner disks, those below
/// `threshold` × their natural radius counted at the natural radius (fixed point); 0 for the
/// outer circle and when the input has no area.
std::vector<double> natural_radii(const SurfaceMesh& mesh, const std::vector<ImageCircle>& loops,
                                  double threshold) {
  std::vector<double> natural(loops.size(), 0);
  const double area = face_areas(mesh.V, mesh.F).sum();
  if (!(area > 0)) return natural;
  double domain = std::numbers::pi;
  for (const auto& c : loops)
    if (!c.outer) domain -= std::numbers::pi * c.radius * c.radius;
  for (int it = 0; it < 20; ++it) {
    const double scale = std::sqrt(std::max(domain, 1e-3) / area);
    double d = std::numbers::pi;
    for (std::size_t l = 0; l < loops.size(); ++l) {
      if (loops[l].outer) continue;
      natural[l] = loops[l].input_length * scale / (2 * std::numbers::pi);
      const double r = loops[l].radius < threshold * natural[l] ? natural[l] : loops[l].radius;
      d -= std::numbers::pi * r * r;
    }
    domain = d;
  }
  return natural;
}

/// Circle domain: groups of crowded inner circles (radius below hole_enlargement_threshold ×
/// natural; circles whose gap is below the natural radius of a crowded one form a group) are
/// magnified with the conformal image around them by a radial map about the group's centre c,
/// z ↦ c + (z − c)·h(ρ)/ρ, ρ = |z − c|, which keeps every direction from c and the order of
/// radii (a homeomorphism):
///   ρ ≤ ρ0 (the group's extent): h = s·ρ, a similarity, so the group's circles stay circles,
///     s× larger (s = min over its crowded circles of natural / conformal radius, capped so
///     that s·ρ0 ≤ ρ1 / 2);
///   ρ0 < ρ < ρ1 (ρ1: the nearest circle outside the group): radial equalization of the wanted
///     measure, π(h² − (sρ0)²) / π(ρ1² − (sρ0)²) = the wanted-mass fraction of the image
///     points of that annulus inside radius ρ (vertex masses, midpoint rule): a 1-D transport
///     along the radius that removes the radial crowding of the conformal image around a tiny
///     hole (a tube of the input, ChineseDragon's punctures, head's eyes);
///   ρ ≥ ρ1: the identity.
/// The OT then starts from an image whose crowded holes have room for their boundary faces
/// and whose areas are right along the radius. Updates R.loops and the image X (n×3, z = 0);
/// the magnified circles are counted in R.enlarged_holes.
void magnify_crowded_holes(const SurfaceMesh& mesh, const VectorXd& q, AreaPreservingResult& R,
                           Points3& X, const AreaPreservingOptions& options) {
  const double threshold = options.hole_enlargement_threshold;
  if (!(threshold > 0)) return;
  auto& loops = R.loops;
  const std::size_t nl = loops.size();
  const std::vector<double> natural = natural_radii(mesh, loops, threshold);
  std::vector<char> crowded(nl, 0);
  bool any = false;
  for (std::size_t l = 0; l < nl; ++l)
    if (!loops[l].outer && loops[l].radius > 0 && loops[l].radius < threshold * natural[l])
      crowded[l] = 1, any = true;
  if (!any) return;
  const Index n = X.rows();
  VectorXd mass = VectorXd::Zero(n);
  for (Index f = 0; f < mesh.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) mass[mesh.F(f, k)] += q[f] / 3;
  std::vector<char> on_loop(n, 0);
  for (const ImageCircle& c : loops)
    for (Index v : c.vertices) on_loop[v] = 1;
  // groups: union of inner circles closer than the natural radius of a crowded one
  std::vector<std::size_t> group(nl);
  for (std::size_t l = 0; l < nl; ++l) group[l] = l;
  const auto find = [&](std::size_t l) {
    while (group[l] != l) l = group[l] = group[group[l]];
    return l;
  };
  for (std::size_t a = 0; a < nl; ++a)
    for (std::size_t b = a + 1; b < nl; ++b) {
      if (loops[a].outer || loops[b].outer || !(crowded[a] || crowded[b])) continue;
      const double gap =
          (loops[a].center - loops[b].center).norm() - loops[a].radius - loops[b].radius;
      const double reach = std::max(crowded[a] ? natural[a] : 0.0, crowded[b] ? natural[b] : 0.0);
      if (gap < reach) group[find(a)] = find(b);
    }
  for (std::size_t g = 0; g < nl; ++g) {
    if (loops[g].outer || find(g) != g) continue;
    std::vector<std::size_t> members;
    bool has_crowded = false;
    for (std::size_t l = 0; l < nl; ++l)
      if (!loops[l].outer && find(l) == g) members.push_back(l), has_crowded |= crowded[l] != 0;
    if (!has_crowded) continue;
    Vector2d c = Vector2d::Zero();
    for (std::size_t l : members) c += loops[l].center;
    c /= static_cast<double>(members.size());
    double rho0 = 0, rho1 = kInf, s = kInf;
    for (std::size_t l : members) {
      rho0 = std::max(rho0, (loops[l].center - c).norm() + loops[l].radius);
      if (crowded[l]) s = std::min(s, natural[l] / loops[l].radius);
    }
    for (std::size_t l = 0; l < nl; ++l) {
      if (!loops[l].outer && find(l) == g) continue;
      const double d = (loops[l].center - c).norm();
      rho1 = std::min(rho1, loops[l].outer ? loops[l].radius - d : d - loops[l].radius);
    }
    if (!(rho0 > 0) || !(rho1 > 2 * rho0)) continue;
    s = std::min(s, 0.5 * rho1 / rho0);
    if (!(s > 1.01)) continue;
    // the annulus ρ0 < ρ < ρ1: vertices by radius, their wanted-mass fractions
    std::vector<std::pair<double, Index>> zone;
    for (Index v = 0; v < n; ++v) {
      const double rho = (Vector2d(X(v, 0), X(v, 1)) - c).norm();
      if (rho > rho0 && rho < rho1 && !(on_loop[v] && rho < rho0 * (1 + 1e-9)))
        zone.emplace_back(rho, v);
    }
    std::sort(zone.begin(), zone.end());
    double total = 0;
    for (const auto& [rho, v] : zone) total += mass[v];
    const double a0 = s * rho0;
    double acc = 0;
    Points3 Y = X;
    for (const auto& [rho, v] : zone) {
      const double frac = total > 0 ? (acc + 0.5 * mass[v]) / total : 0.5;
      acc += mass[v];
      const double h = std::sqrt(a0 * a0 + (rho1 * rho1 - a0 * a0) * frac);
      const Vector2d d = Vector2d(X(v, 0), X(v, 1)) - c;
      Y(v, 0) = c.x() + d.x() * h / rho, Y(v, 1) = c.y() + d.y() * h / rho;
    }
    for (Index v = 0; v < n; ++v) {
      const Vector2d d = Vector2d(X(v, 0), X(v, 1)) - c;
      if (!(d.norm() <= rho0 * (1 + 1e-9))) continue;
      Y(v, 0) = c.x() + s * d.x(), Y(v, 1) = c.y() + s * d.y();
    }
    X = Y;
    for (std::size_t l : members) {
      ImageCircle& ci = loops[l];
      R.warnings.push_back("inner circle " + std::to_string(l) + " of conformal radius " +
                           std::to_string(ci.radius) + (crowded[l] ? " (crowded)" : "") +
                           " magnified by " + std::to_string(s) + " to radius " +
                           std::to_string(s * ci.radius) +
                           ", the image around it equalized along the radius");
      ci.center = c + s * (ci.center - c);
      ci.radius *= s;
      ++R.enlarged_holes;
    }
  }
}

/// Circle domain: the outer loop's image polygon when it is coarse. The mesh can only cover
/// the polygon of its outer loop's image vertices; when that polygon lacks more than
/// `deficit` of the disk's area (a loop of a few vertices: ChineseDragon's outer loop is a
/// triangle), its vertices are re-placed along the circle by the loop's input edge lengths
/// (the rotation kept: the mean angular change is 0), so that the polygon is as large and as
/// true to the input as the loop allows: the new positions, in loop order (counter-clockwise),
/// are returned, the OT source then. Empty otherwise (the disk is the source, its arcs exact).
Points2 coarse_outer_polygon(const SurfaceMesh& mesh, const ImageCircle& c, const Points3& X,
                             double deficit) {
  const std::size_t k = c.vertices.size();
  if (!(deficit > 0) || k < 3 || !(c.radius > 0)) return {};
  auto polygon_area = [&](const Points3& P) {
    double a = 0;
    for (std::size_t i = 0; i < k; ++i) {
      const Index u = c.vertices[i], v = c.vertices[(i + 1) % k];
      a += 0.5 * ((P(u, 0) - c.center.x()) * (P(v, 1) - c.center.y()) -
                  (P(v, 0) - c.center.x()) * (P(u, 1) - c.center.y()));
    }
    return a;
  };
  const double disk = std::numbers::pi * c.radius * c.radius;
  if (polygon_area(X) >= (1 - deficit) * disk) return {};
  // cumulative input length along the loop → angle, then the rotation that keeps the mean
  std::vector<double> t(k, 0);
  double length = 0;
  for (std::size_t i = 0; i < k; ++i) {
    t[i] = length;
    length += (mesh.V.row(c.vertices[(i + 1) % k]) - mesh.V.row(c.vertices[i])).norm();
  }
  if (!(length > 0)) return {};
  const double two_pi = 2 * std::numbers::pi;
  double shift_sin = 0, shift_cos = 0;
  for (std::size_t i = 0; i < k; ++i) {
    const Index v = c.vertices[i];
    const double old = std::atan2(X(v, 1) - c.center.y(), X(v, 0) - c.center.x());
    const double d = old - two_pi * t[i] / length;
    shift_sin += std::sin(d), shift_cos += std::cos(d);
  }
  const double shift = std::atan2(shift_sin, shift_cos);
  Points2 P(static_cast<Index>(k), 2);
  for (std::size_t i = 0; i < k; ++i) {
    const double a = shift + two_pi * t[i] / length;
    P.row(static_cast<Index>(i)) << c.center.x() + c.radius * std::cos(a),
        c.center.y() + c.radius * std::sin(a);
  }
  return P;
}

/// Circle domain: inner circles still far smaller than their natural radius (after
/// magnify_crowded_holes) are enlarged to it, keeping their centre, as far as the outer
/// circle and the other holes leave room (90 % of the gap).
void enlarge_crowded_holes(const SurfaceMesh& mesh, AreaPreservingResult& R,
                           const AreaPreservingOptions& options) {
  if (!(options.hole_enlargement_threshold > 0)) return;
  auto& loops = R.loops;
  const std::vector<double> natural =
      natural_radii(mesh, loops, options.hole_enlargement_threshold);
  for (std::size_t l = 0; l < loops.size(); ++l) {
    ImageCircle& c = loops[l];
    if (c.outer || !(c.radius < options.hole_enlargement_threshold * natural[l])) continue;
    double room = 1 - c.center.norm();
    for (std::size_t k = 0; k < loops.size(); ++k)
      if (k != l && !loops[k].outer)
        room = std::min(room, (loops[k].center - c.center).norm() - loops[k].radius);
    const double r = std::min(natural[l], 0.9 * room);
    if (r > c.radius) {
      R.warnings.push_back("inner circle " + std::to_string(l) + " of conformal radius " +
                           std::to_string(c.radius) + " (crowded) enlarged to " +
                           std::to_string(r));
      c.radius = r;
      ++R.enlarged_holes;
    }
  }
}

}  // namespace

VectorXd wanted_face_shares(const Points3& V, const Triangles& F, const VectorXd& face_importance) {
  VectorXd A = face_areas(V, F);
  if (face_importance.size() > 0) {
    if (face_importance.size() != F.rows())
      throw InputError("importance: " + std::to_string(face_importance.size()) +
                       " face weights for " + std::to_string(F.rows()) + " faces");
    for (Index f = 0; f < F.rows(); ++f)
      if (!std::isfinite(face_importance[f]) || !(face_importance[f] > 0))
        throw InputError("importance: weight of face " + std::to_string(f) +
                         " is not a finite positive number");
    A = A.cwiseProduct(face_importance);
  }
  const double s = A.sum();
  if (!(s > 0) || !std::isfinite(s)) throw InputError("mesh has zero total area");
  return A / s;
}

Index count_folded_faces(const Points2& P, const Triangles& F) {
  const VectorXd a = signed_face_areas(P, F);
  return static_cast<Index>((a.array() <= 0).count());
}

Index count_folded_faces_on_sphere(const Points3& P, const Triangles& F) {
  Index k = 0;
  for (Index f = 0; f < F.rows(); ++f) {
    const Vector3d a = P.row(F(f, 0)), b = P.row(F(f, 1)), c = P.row(F(f, 2));
    if (!(a.dot((b - a).cross(c - a)) > 0)) ++k;
  }
  return k;
}

AreaPreservingResult area_preserving_map(const SurfaceMesh& mesh,
                                         const AreaPreservingOptions& options) {
  const auto t0 = Clock::now();
  validate(mesh, "area-preserving map input");
  const ConformalTopology topo = conformal_topology(mesh);
  ConformalTarget target =
      options.target == ConformalTarget::Auto ? choose_conformal_target(topo) : options.target;
  check_conformal_topology(topo, target);
  const Index n = mesh.num_vertices(), m = mesh.num_faces();
  const Triangles& F = mesh.F;

  AreaPreservingResult R;
  R.target = target;
  R.face_share = wanted_face_shares(mesh.V, F, options.face_importance);
  const VectorXd& q = R.face_share;

  auto tc = Clock::now();
  R.conformal = conformal_map(mesh, target, options.conformal);
  const ConformalResult& C = R.conformal;
  if (!C.image.allFinite() || C.image.rows() != n)
    throw NumericalError("conformal map produced non-finite positions");
  const bool sphere = target == ConformalTarget::Sphere;

  Work w;
  w.sphere = sphere;
  w.F = &F;
  w.X = C.image;
  if (!sphere) w.X.col(2).setZero();
  w.vfaces.assign(n, {});
  w.nbrs.assign(n, {});
  for (Index f = 0; f < m; ++f)
    for (int k = 0; k < 3; ++k) {
      const Index a = F(f, k), b = F(f, (k + 1) % 3);
      w.vfaces[a].push_back(f);
      w.nbrs[a].push_back(b);
      w.nbrs[b].push_back(a);
    }
  for (auto& nb : w.nbrs) {
    std::sort(nb.begin(), nb.end());
    nb.erase(std::unique(nb.begin(), nb.end()), nb.end());
  }
  w.loop.assign(n, -1);
  w.loop_nbrs.assign(n, {-1, -1});
  w.forced.assign(m, false);
  Points2 outer_polygon;  // circle domain: the coarse outer loop's polygon (empty: the disk)
  const std::vector<Index>* outer_corners = nullptr;  // its vertices, in order
  // a coarse outer loop's vertices at their polygon's corners
  const auto place_outer_corners = [&](Points3& P) {
    if (!outer_corners || P.rows() != n || outer_polygon.rows() != Index(outer_corners->size()))
      return;
    for (std::size_t i = 0; i < outer_corners->size(); ++i)
      P.row((*outer_corners)[i]) << outer_polygon(Index(i), 0), outer_polygon(Index(i), 1), 0;
  };
  std::vector<double> magnified_radius;  // circle domain: radii after the magnification
  double magnified_stage_seconds = -1;
  Points3 X_magnified;
  if (!sphere) {
    R.loops = C.loops;
    if (target == ConformalTarget::CircleDomain)
      for (const ImageCircle& c : R.loops)
        if (c.outer) {
          outer_polygon = coarse_outer_polygon(mesh, c, w.X, options.outer_polygon_deficit);
          outer_corners = &c.vertices;
          if (outer_polygon.rows() > 0) {
            R.outer_polygon_vertices = outer_polygon.rows();
            R.warnings.push_back(
                "the outer loop has " + std::to_string(outer_polygon.rows()) +
                " vertices: the image covers their inscribed polygon, its vertices spread "
                "along the circle by input length, and the OT source is that polygon");
          }
        }
    if (target == ConformalTarget::CircleDomain) {
      const auto tm = Clock::now();
      X_magnified = w.X;
      magnify_crowded_holes(mesh, q, R, X_magnified, options);
      if (R.enlarged_holes > 0) magnified_stage_seconds = elapsed_seconds(tm);
      for (const ImageCircle& c : R.loops) magnified_radius.push_back(c.radius);
      enlarge_crowded_holes(mesh, R, options);
    }
    for (std::size_t l = 0; l < R.loops.size(); ++l) {
      const ImageCircle& c = R.loops[l];
      w.center.push_back(c.center);
      w.radius.push_back(c.radius);
      w.outer.push_back(c.outer);
      const std::size_t k = c.vertices.size();
      for (std::size_t i = 0; i < k; ++i) {
        const Index v = c.vertices[i];
        w.loop[v] = static_cast<int>(l);
        w.loop_nbrs[v] = {c.vertices[(i + k - 1) % k], c.vertices[(i + 1) % k]};
      }
    }
    for (Index f = 0; f < m; ++f) {
      const int l = w.loop[F(f, 0)];
      if (l >= 0 && !R.loops[l].outer && w.loop[F(f, 1)] == l && w.loop[F(f, 2)] == l)
        w.forced[f] = true;
    }
  }
  R.forced_inversions = static_cast<Index>(std::count(w.forced.begin(), w.forced.end(), true));
  R.stages.push_back({"conformal", log_area_mean(w, q), w.folded(), 0, 0, elapsed_seconds(tc)});
  // (after the conformal stage's figures; the magnification keeps the outer loop)
  place_outer_corners(w.X);
  place_outer_corners(X_magnified);
  if (magnified_stage_seconds >= 0) {
    w.X = X_magnified;
    R.stages.push_back({"hole magnification", log_area_mean(w, q), w.folded(), 0, 0,
                        magnified_stage_seconds});
  }
  bool enlarged_in_place = false;
  for (std::size_t l = 0; l < magnified_radius.size(); ++l)
    enlarged_in_place |= R.loops[l].radius > magnified_radius[l];
  if (enlarged_in_place) {
    // An enlarged circle covers part of the conformal image: its loop is spread along the
    // new circle and the vertices it covers are placed by the harmonic extension, so that
    // the image (the OT domain of the circle domain) leaves the enlarged hole empty.
    std::vector<char> free(n, 0);
    for (std::size_t l = 0; l < R.loops.size(); ++l) {
      if (R.loops[l].outer || !(R.loops[l].radius > magnified_radius[l])) continue;
      for (Index v : R.loops[l].vertices) free[v] = 1;
      for (Index v = 0; v < n; ++v)
        if (w.loop[v] < 0 && (Vector2d(w.X(v, 0), w.X(v, 1)) - R.loops[l].center).norm() <
                                 R.loops[l].radius)
          free[v] = 1;
    }
    const auto th = Clock::now();
    const Points3 before = w.X;
    const Index folded_before = w.folded();
    harmonic_fill(w, mesh.V, free);
    if (w.folded() > folded_before) {
      // The harmonic extension of a loop spread far beyond its crowded conformal circle folds
      // the faces around it; the barrier untangles them with the loops on their new circles
      // fixed: the covered vertices and two rings around them move.
      std::vector<char> in(n, 0);
      std::vector<Index> region;
      for (Index v = 0; v < n; ++v)
        if (free[v]) in[v] = 1;
      for (int ring = 0; ring < 2; ++ring) {
        std::vector<char> next = in;
        for (Index f = 0; f < mesh.F.rows(); ++f)
          if (in[mesh.F(f, 0)] || in[mesh.F(f, 1)] || in[mesh.F(f, 2)])
            for (int k = 0; k < 3; ++k) next[mesh.F(f, k)] = 1;
        in.swap(next);
      }
      for (Index v = 0; v < n; ++v)
        if (in[v] && w.loop[v] < 0) region.push_back(v);
      UntangleOptions uo;
      uo.theta = options.untangle_theta;
      std::vector<Index> local(n, -1);
      if (!region.empty()) barrier_patch(w, mesh.V, q, region, uo, LoopMode::Fixed, local);
    }
    if (w.folded() > folded_before) {
      // kept only when it folds nothing (the covered vertices then follow the OT instead)
      R.warnings.push_back("hole fill folded " + std::to_string(w.folded() - folded_before) +
                           " faces; not used");
      w.X = before;
    }
    R.stages.push_back({"hole fill", log_area_mean(w, q), w.folded(), 0, 0, elapsed_seconds(th)});
  }

  // --- crowding-robust spread: OT from the wanted measure on the image to uniform samples
  Points3 X_spread;
  double spread_log = kInf;
  Index spread_folded = 0;
  bool spread_converged = false;
  if (options.spread) {
    const auto tsp = Clock::now();
    const Index samples = std::max<Index>(
        16, static_cast<Index>(std::llround(options.spread_samples_per_vertex * n)));
    std::vector<detail::SpreadCircle> holes;
    for (const ImageCircle& c : R.loops)
      if (!c.outer) holes.push_back({c.center, c.radius});
    for (int pass = 0; pass < std::max(1, options.spread_passes); ++pass) {
      const auto tp = Clock::now();
      // each pass starts from the best image so far (the conformal one first)
      const Points3 from = X_spread.rows() == n ? X_spread : w.X;
      // the first pass (from the crowded conformal image, the hard one) is capped; the next
      // pass starts from a spread image and converges in a few Newton steps
      SemiDiscreteOtOptions so = options.ot;
      if (pass == 0 && options.spread_passes > 1)
        so.max_iterations = std::min(so.max_iterations, options.spread_first_pass_iterations);
      const detail::SpreadResult S =
          sphere ? detail::spread_sphere(from, F, q, samples, so)
                 : detail::spread_planar(Points2(from.leftCols<2>()), F, q, holes, samples, so);
      R.ot_iterations += S.ot_iterations;
      R.ot_seconds += S.ot_seconds;
      ++R.ot_solves;
      if (!S.ok) {
        R.warnings.push_back("spread pass " + std::to_string(pass + 1) + " failed: " + S.message);
        break;
      }
      const bool converged = S.message.empty();
      if (!converged && pass + 1 >= options.spread_passes)
        R.warnings.push_back("spread OT stopped at max relative mass error " +
                             std::to_string(S.ot_max_relative_error) + ": " + S.message);
      const Points3 keep = w.X;
      w.X = S.X;
      for (Index i = 0; i < n; ++i) w.project(i);
      const double la = log_area_mean(w, q);
      const Index fo = w.folded();
      R.stages.push_back({"spread " + std::to_string(pass + 1) + " (" + std::to_string(S.samples) +
                              " samples)",
                          la, fo, S.ot_max_relative_error, S.ot_iterations, elapsed_seconds(tp)});
      // a converged pass replaces an unconverged one; otherwise the lower logA wins
      const bool replaces = std::isfinite(la) &&
                            (la < spread_log || (converged && !spread_converged));
      if (replaces) {
        spread_converged = converged;
        X_spread = w.X, spread_log = la, spread_folded = fo;
        R.spread_samples = S.samples;
        R.spread_ot_max_relative_error = S.ot_max_relative_error;
        R.spread_ot_iterations = S.ot_iterations;
      } else {
        w.X = keep;
        if (spread_converged) break;  // no further gain
      }
    }
    if (X_spread.rows() == n) w.X = X_spread;
    R.spread_seconds = elapsed_seconds(tsp);
  }
  const bool spread_ok = X_spread.rows() == n;

  // The OT source domain: the unit disk, or the positively oriented faces of the current
  // planar image (circle domain, density 1).
  auto make_domain = [&]() {
    if (target != ConformalTarget::CircleDomain) return PlanarDomain::disk();
    std::vector<Index> keep;
    const VectorXd a = signed_face_areas(Points2(w.X.leftCols<2>()), F);
    for (Index f = 0; f < m; ++f)
      if (a[f] > 0) keep.push_back(f);
    Triangles DF(static_cast<Index>(keep.size()), 3);
    for (std::size_t i = 0; i < keep.size(); ++i) DF.row(i) = F.row(keep[i]);
    return PlanarDomain::triangulated(Points2(w.X.leftCols<2>()), DF);
  };

  // --- crowding rounds: clusters of image points closer than double precision can resolve
  // (edges shorter than crowding_length × the mean spacing) become one OT target each, with
  // their summed mass; every vertex moves to its cell's centroid and the vertices of each
  // cluster are spread over the cluster's (now large) cell by the harmonic extension of the
  // ring around it. Each round resolves another stretch of a crowded limb.
  const double spacing =
      std::sqrt((sphere ? 4.0 : 1.0) * std::numbers::pi / std::max<Index>(1, n));
  if (!spread_ok && options.crowding_rounds > 0 &&
      crowd_clusters(w, options.crowding_trigger_length * spacing, 4).crowded > 0) {
    const double delta = options.crowding_length * spacing;
    VectorXd qv = VectorXd::Zero(n);
    for (Index f = 0; f < m; ++f)
      for (int k = 0; k < 3; ++k) qv[F(f, k)] += q[f] / 3;
    for (Index i = 0; i < n; ++i)
      if (!(qv[i] > 0)) qv[i] = 1e-300;
    SemiDiscreteOtOptions ro = options.ot;
    ro.coincident = CoincidentTargets::Refuse;
    ro.tolerance = std::max(ro.tolerance, options.crowding_ot_tolerance);
    // OT from the domain's uniform measure to targets Y with masses mu: the cells' centroids
    // (as rows of Points3, z = 0 in the plane), or no rows where the solve gave none.
    auto centroids_of = [&](const Points3& Y, const VectorXd& mu, std::string& why,
                            double& err, int& iters) {
      Points3 cent(Y.rows(), 3);
      if (sphere) {
        const SphericalOtResult ot = solve_spherical_ot(Y, mu, ro);
        why = ot.status.message, err = ot.max_relative_error;
        iters = ot.iterations, R.ot_seconds += ot.seconds;
        cent = ot.centroid;
      } else {
        const SemiDiscreteOtResult ot =
            solve_semi_discrete_ot(make_domain(), Points2(Y.leftCols<2>()), mu, ro);
        why = ot.status.message, err = ot.max_relative_error;
        iters = ot.iterations, R.ot_seconds += ot.seconds;
        if (ot.centroid.rows() == Y.rows()) {
          cent.leftCols<2>() = ot.centroid;
          cent.col(2).setZero();
        } else {
          cent.resize(0, 3);
        }
      }
      ++R.ot_solves;
      R.ot_iterations += iters;
      return cent;
    };
    // A solve gave every cluster a finite centroid: each vertex moves to its cluster's.
    auto move_to_centroids = [&](const Points3& cent, const Clusters& cl, double err) {
      if (cent.rows() != cl.count || !cent.allFinite() || !(err < 1)) return false;
      for (Index i = 0; i < n; ++i) {
        w.X.row(i) = cent.row(cl.of[i]);
        w.project(i);
      }
      return true;
    };
    for (int round = 0; round < options.crowding_rounds; ++round) {
      const auto tr = Clock::now();
      const Clusters cl = crowd_clusters(w, delta, 4);
      if (round == 0) R.crowded_vertices = cl.crowded;
      // a few short edges left (short input edges, not crowding): the classic step takes
      // them; further rounds would only blur the map (each is a full centroid step)
      if (cl.crowded == 0 ||
          (round > 0 && cl.crowded <= std::max<Index>(8, static_cast<Index>(
                                                             options.crowding_stop_fraction * n))))
        break;
      Points3 Y = Points3::Zero(cl.count, 3);
      VectorXd mu = VectorXd::Zero(cl.count);
      for (Index i = 0; i < n; ++i) Y.row(cl.of[i]) += w.X.row(i), mu[cl.of[i]] += qv[i];
      for (Index c = 0; c < cl.count; ++c) {
        Y.row(c) /= static_cast<double>(cl.size[c]);
        if (sphere) Y.row(c).normalize();
      }
      std::string why;
      double err = 0;
      int iters = 0;
      const Points3 cent = centroids_of(Y, mu, why, err, iters);
      if (!move_to_centroids(cent, cl, err)) {
        R.warnings.push_back("crowding round " + std::to_string(round + 1) +
                             " stopped: OT failed: " + why);
        break;
      }
      std::vector<char> free(n, 0);
      for (Index i = 0; i < n; ++i) free[i] = cl.size[cl.of[i]] > 1;
      harmonic_fill(w, mesh.V, free);
      if (w.folded() > 0)
        R.untangle_moves += repair_folds(w, mesh.V, q, options);
      R.crowding_rounds = round + 1;
      R.stages.push_back({"crowding round " + std::to_string(round + 1) + " (" +
                              std::to_string(cl.crowded) + " crowded vertices in " +
                              std::to_string(cl.count - (n - cl.crowded)) + " clusters)",
                          log_area_mean(w, q), w.folded(), err, iters, elapsed_seconds(tr)});
    }
    // Mass continuation with moving targets: OT to the current image points with masses
    // α^(1−s) ν^s (α the image's own vertex areas, s as large as keeps every ratio to α
    // within continuation_ratio), every vertex moved to its cell's centroid, repeated with
    // the new points until s = 1 and logA stops improving. Each solve starts near its
    // solution, and no cell is ever asked to grow by more than the ratio at once.
    if (R.crowding_rounds > 0) {
      double last = kInf;
      int full = 0;
      for (int step = 0; step < options.continuation_steps; ++step) {
        const auto tk = Clock::now();
        const VectorXd alpha = image_vertex_areas(w, 1.0);
        double worst = 0;
        for (Index i = 0; i < n; ++i)
          if (alpha[i] > 0) worst = std::max(worst, std::abs(std::log(qv[i] / alpha[i])));
        const double t =
            worst > 0 ? std::min(1.0, std::log(options.continuation_ratio) / worst) : 1.0;
        const Clusters cl = crowd_clusters(w, 0.0);  // exact duplicates only
        Points3 Y = Points3::Zero(cl.count, 3);
        VectorXd mu = VectorXd::Zero(cl.count);
        for (Index i = 0; i < n; ++i) {
          Y.row(cl.of[i]) = w.X.row(i);
          mu[cl.of[i]] += alpha[i] > 0 ? std::pow(alpha[i], 1 - t) * std::pow(qv[i], t) : qv[i];
        }
        std::string why;
        double err = 0;
        int iters = 0;
        const Points3 keep = w.X;
        const Points3 cent = centroids_of(Y, mu, why, err, iters);
        if (!move_to_centroids(cent, cl, err)) {
          R.warnings.push_back("mass continuation step " + std::to_string(step + 1) +
                               " stopped: OT failed: " + why);
          break;
        }
        if (w.folded() > 0)
          R.untangle_moves += repair_folds(w, mesh.V, q, options);
        const double la = log_area_mean(w, q);
        std::ostringstream name;
        name << "mass continuation " << step + 1 << " (s = " << std::setprecision(3) << t << ")";
        R.stages.push_back({name.str(), la, w.folded(), err, iters, elapsed_seconds(tk)});
        if (t >= 1) {
          if (!(la < last * (1 - options.continuation_tolerance)) && ++full >= 2) {
            if (la > last) w.X = keep;
            break;
          }
        }
        last = std::min(last, la);
      }
    }
    if (R.crowding_rounds > 0)
      R.warnings.push_back(std::to_string(R.crowded_vertices) +
                           " conformal image points crowded beyond double precision; " +
                           std::to_string(R.crowding_rounds) +
                           " crowding rounds (cluster OT + harmonic fill) spread them");
  }

  // Circle domain with hole targets: the OT source is the outer disk, each inner circle's
  // disk one more target of mass π r² at its centre (see AreaPreservingOptions::hole_targets).
  std::vector<std::size_t> hole_loops;
  std::size_t outer_loop = 0;
  if (target == ConformalTarget::CircleDomain && options.hole_targets)
    for (std::size_t l = 0; l < w.center.size(); ++l) {
      if (w.outer[l]) outer_loop = l;
      else hole_loops.push_back(l);
    }
  const Index nh = static_cast<Index>(hole_loops.size());
  const bool polygon_source = nh > 0 && outer_polygon.rows() >= 3;
  const PlanarDomain domain =
      polygon_source ? PlanarDomain::convex_polygon(outer_polygon)
      : nh > 0       ? PlanarDomain::disk(w.center[outer_loop], w.radius[outer_loop])
                     : make_domain();
  R.domain_measure = sphere ? 4 * std::numbers::pi : domain.measure();
  std::vector<Vector2d> hole_start;  // the hole targets (fixed over the solves)
  for (std::size_t l : hole_loops) {
    R.domain_measure -= std::numbers::pi * w.radius[l] * w.radius[l];
    hole_start.push_back(w.center[l]);
  }

  VectorXd nu0 = VectorXd::Zero(n);
  for (Index f = 0; f < m; ++f)
    for (int k = 0; k < 3; ++k) nu0[F(f, k)] += q[f] / 3 * R.domain_measure;
  for (Index i = 0; i < n; ++i)
    if (!(nu0[i] > 0)) nu0[i] = 1e-300;  // unreferenced vertex (validate allows it)

  // --- OT targets from the points P (exact duplicates merged: each copy keeps its mass).
  std::vector<Index> rep(n);
  std::vector<Index> uniq;
  Index nu = 0;
  Points2 Y2;
  Points3 Y3;
  auto build_targets = [&](const Points3& P) {
    uniq.clear();
    std::map<std::array<double, 3>, Index> seen;
    for (Index i = 0; i < n; ++i) {
      const std::array<double, 3> key{P(i, 0), P(i, 1), P(i, 2)};
      auto [it, fresh] = seen.emplace(key, static_cast<Index>(uniq.size()));
      if (fresh) uniq.push_back(i);
      rep[i] = it->second;
    }
    nu = static_cast<Index>(uniq.size());
    Y2.resize(nu, 2);
    Y3.resize(nu, 3);
    for (Index j = 0; j < nu; ++j) {
      Y3.row(j) = P.row(uniq[j]);
      Y2.row(j) = P.row(uniq[j]).leftCols<2>();
    }
  };
  build_targets(w.X);
  R.ot_merged_targets = n - nu;
  if (R.ot_merged_targets > 0)
    R.warnings.push_back(std::to_string(R.ot_merged_targets) +
                         " conformal image points coincide in double precision (conformal "
                         "crowding); merged for the OT, separated by the untangling");
  // Relaxed targets for a conformal image too crowded for the OT to start: uniform-Laplacian
  // Gauss–Seidel sweeps from φ (boundary fixed, sphere points renormalized).
  auto relaxed = [&](const Points3& P0, int sweeps) {
    Points3 P = P0;
    for (int k = 0; k < sweeps; ++k)
      for (Index v = 0; v < n; ++v) {
        if (w.loop[v] >= 0 || w.nbrs[v].empty()) continue;
        Vector3d c = Vector3d::Zero();
        for (Index u : w.nbrs[v]) c += P.row(u).transpose();
        c /= static_cast<double>(w.nbrs[v].size());
        if (sphere) c.normalize();
        P.row(v) = c.transpose();
      }
    return P;
  };
  SemiDiscreteOtOptions oto = options.ot;
  oto.coincident = CoincidentTargets::Refuse;
  VectorXd weights;  // warm start across solves
  VectorXd nu_k = nu0;
  Points3 best_X;
  std::vector<Vector2d> best_centers = w.center;
  double best_log = kInf;
  Index best_folded = std::numeric_limits<Index>::max();
  if (spread_ok) {
    best_X = X_spread, best_log = spread_log, best_folded = spread_folded;
    R.ot_max_relative_error = R.spread_ot_max_relative_error;
    R.ot_start = "spread";
  }
  const int solves =
      spread_ok && !options.classic_after_spread ? 0 : 1 + std::max(0, options.mass_corrections);
  const Points3 X_conformal = w.X;
  int relax_attempts = 0;
  for (int s = 0; s < solves; ++s) {
    const auto ts = Clock::now();
    VectorXd mu = VectorXd::Zero(nu + nh);
    for (Index i = 0; i < n; ++i) mu[rep[i]] += nu_k[i];
    oto.initial_weights = weights;
    Points3 cent(nu + nh, 3);
    double err = 0, rms = 0;
    int iters = 0;
    std::string start;
    bool ok = true;
    std::string why;
    if (sphere) {
      const SphericalOtResult ot = solve_spherical_ot(Y3, mu, oto);
      ok = ot.status.ok;
      why = ot.status.message;
      cent = ot.centroid;
      err = ot.max_relative_error, rms = ot.rms_relative_error, iters = ot.iterations;
      weights = ot.weights;
      start = ot.start;
      R.ot_seconds += ot.seconds;
    } else {
      Points2 Y = Y2;
      if (nh > 0) {
        Y.conservativeResize(nu + nh, 2);
        for (Index k = 0; k < nh; ++k) {
          Y.row(nu + k) = hole_start[k].transpose();
          const double r = w.radius[hole_loops[k]];
          mu[nu + k] = std::numbers::pi * r * r;
        }
      }
      const SemiDiscreteOtResult ot = solve_semi_discrete_ot(domain, Y, mu, oto);
      ok = ot.status.ok;
      why = ot.status.message;
      if (ot.centroid.rows() == nu + nh) {
        cent.leftCols<2>() = ot.centroid;
        cent.col(2).setZero();
      } else {
        cent.resize(0, 3);
      }
      err = ot.max_relative_error, rms = ot.rms_relative_error, iters = ot.iterations;
      weights = ot.weights;
      start = ot.start;
      R.ot_seconds += ot.seconds;
    }
    ++R.ot_solves;
    R.ot_iterations += iters;
    if (!ok && s == 0 && cent.rows() == nu + nh && cent.allFinite() && err < 1e-2 && err > 0) {
      // keep the best iterate, say so
      R.warnings.push_back("OT stopped at max relative mass error " + std::to_string(err) + ": " + why);
      ok = true;
    }
    if ((!ok || cent.rows() != nu + nh || !cent.allFinite()) && s == 0 && relax_attempts < 3 &&
        !spread_ok) {
      const int sweeps = 20 << (2 * relax_attempts);
      ++relax_attempts;
      R.warnings.push_back("OT to the conformal image points failed (" + why +
                           "); retrying with targets relaxed by " + std::to_string(sweeps) +
                           " Laplacian sweeps");
      R.relaxed_target_sweeps = sweeps;
      build_targets(relaxed(X_conformal, sweeps));
      R.ot_merged_targets = n - nu;
      weights = VectorXd();
      s = -1;
      continue;
    }
    if ((!ok || cent.rows() != nu + nh || !cent.allFinite()) && spread_ok) {
      R.warnings.push_back("classic OT step from the spread image failed (" + why +
                           "); the spread map is kept");
      break;
    }
    if (!ok || cent.rows() != nu + nh || !cent.allFinite()) {
      if (s == 0)
        throw NumericalError("semi-discrete OT to the conformal image failed: " + why +
                             " (max relative mass error " + std::to_string(err) + ")");
      R.warnings.push_back("mass correction " + std::to_string(s) + " stopped: OT failed: " + why);
      break;
    }
    // each hole to its cell's centroid (kept clear of the outer circle and the other holes)
    for (Index k = 0; k < nh; ++k) w.center[hole_loops[k]] = cent.row(nu + k).head<2>().transpose();
    if (nh > 0) keep_holes_apart(w, hole_loops, outer_loop);
    for (Index i = 0; i < n; ++i) {
      w.X.row(i) = cent.row(rep[i]);
      w.project(i);
    }
    if (polygon_source) place_outer_corners(w.X);  // the corners stay where the source has them
    const double la = log_area_mean(w, q);
    const Index fo = w.folded();
    R.stages.push_back({s == 0 ? "ot" : "ot+correction " + std::to_string(s), la, fo, err, iters,
                        elapsed_seconds(ts)});
    // the lowest logA wins (folds are repaired below; their count breaks ties)
    if (la < best_log || (la == best_log && fo < best_folded)) {
      best_folded = fo, best_log = la, best_X = w.X, best_centers = w.center;
      R.ot_max_relative_error = err, R.ot_rms_relative_error = rms;
      R.ot_start = start;
    }
    if (s + 1 < solves) {
      const VectorXd alpha = image_vertex_areas(w, R.domain_measure);
      for (Index i = 0; i < n; ++i)
        if (alpha[i] > 0) nu_k[i] *= std::pow(nu0[i] / alpha[i], options.correction_exponent);
      nu_k *= R.domain_measure / nu_k.sum();
    }
  }
  w.X = best_X;
  w.center = best_centers;
  R.folded_before_repair = best_folded;
  if (best_folded > 0) {
    const auto tu = Clock::now();
    R.untangle_moves = repair_folds(w, mesh.V, q, options);
    R.stages.push_back({"untangle", log_area_mean(w, q), w.folded(), 0, 0, elapsed_seconds(tu)});
  }
  R.log_area_ot = log_area_mean(w, q);
  R.image_before_polish = w.X;
  if (options.polish_sweeps > 0) {
    const auto tp = Clock::now();
    w.shape_inverse.resize(m);
    for (Index f = 0; f < m; ++f) {
      const Eigen::Matrix2d M = input_triangle_frame(mesh.V, F, f);
      w.shape_inverse[f] = std::abs(M.determinant()) > 0 ? Eigen::Matrix2d(M.inverse())
                                                         : Eigen::Matrix2d::Identity();
    }
    const PolishStats ps =
        polish(w, q, options.polish_sweeps, options.polish_tolerance, options.polish_angle_weight);
    R.polish_moves = ps.moves;
    R.stages.push_back({"polish (" + std::to_string(ps.sweeps) + " sweeps)", log_area_mean(w, q),
                        w.folded(), 0, 0, elapsed_seconds(tp)});
    if (options.polish_lbfgs_iterations > 0) {
      const auto tl = Clock::now();
      const int cap = R.outer_polygon_vertices > 0
                          ? std::max(options.polish_lbfgs_iterations,
                                     options.polish_lbfgs_iterations_polygon)
                          : options.polish_lbfgs_iterations;
      const LbfgsStats ls = polish_lbfgs(w, mesh.V, q, cap,
                                         options.polish_lbfgs_tolerance, options.polish_angle_weight);
      R.polish_lbfgs_iterations = ls.iterations;
      R.stages.push_back({"polish, L-BFGS (" + std::to_string(ls.iterations) + " iterations)",
                          log_area_mean(w, q), w.folded(), 0, 0, elapsed_seconds(tl)});
    }
  }
  if (R.forced_inversions > 0) {
    lift_ear_faces(w);
    R.forced_inversions = 0;
    for (Index f = 0; f < m; ++f) R.forced_inversions += w.forced[f] && !(w.face_area(f) > 0);
  }
  R.folded_faces = w.folded();
  R.log_area_final = log_area_mean(w, q);
  if (R.folded_faces > 0)
    R.warnings.push_back(std::to_string(R.folded_faces) +
                         " folded faces remain after untangling (signed area <= 0)");
  R.image = w.X;
  for (std::size_t l = 0; l < R.loops.size() && !sphere; ++l) R.loops[l].center = w.center[l];
  R.uv.resize(n, 2);
  for (Index i = 0; i < n; ++i) {
    if (sphere) {
      R.uv(i, 0) = std::atan2(w.X(i, 1), w.X(i, 0)) / (2 * std::numbers::pi) + 0.5;
      R.uv(i, 1) = 0.5 * (std::clamp(w.X(i, 2), -1.0, 1.0) + 1);
    } else {
      R.uv(i, 0) = w.X(i, 0), R.uv(i, 1) = w.X(i, 1);
    }
  }
  (void)X_conformal;
  R.seconds = elapsed_seconds(t0);
  return R;
}

}  // namespace brenier
