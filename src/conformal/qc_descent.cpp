// Fold-free L-BFGS descent of the area-weighted mean QC of a planar or spherical image.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "qc_descent.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <deque>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "map_common.h"

namespace brenier::conformal_detail {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// Penalty mode threshold on the signed shape 2σ1σ2/(σ1² + σ2²) (K ≈ 100).
constexpr double kQ0 = 0.02;
/// Penalty mode: weight of the linear push (per face, in units of the mean face area).
constexpr double kPenalty = 100.0;

/// Per-face source data: area and the inverse Gram matrix of the edges (p1 − p0, p2 − p0).
struct SourceFace {
  double area = 0, gi11 = 0, gi12 = 0, gi22 = 0;
};

/// Variables: per planar free vertex (x, y); per circle vertex its angle; per sphere vertex
/// (x, y, z) normalized; per inner loop (cx, cy, log r). `offset[v]` is the first variable of
/// v (−1: fixed).
class Layout {
 public:
  Layout(const QcConstraints& c, const Triangles& F, const Points3& P,
         std::vector<Vector2d> center_hint, std::vector<double> radius_hint,
         const std::vector<double>& vertex_weight)
      : c_(c), n_(static_cast<int>(P.rows())), center_hint_(std::move(center_hint)),
        radius_hint_(std::move(radius_hint)) {
    offset_.assign(n_, -1);
    int k = 0;
    nloops_ = static_cast<int>(c.loop_outer.size());
    for (int v = 0; v < n_; ++v) {
      if (!c.fixed.empty() && c.fixed[v]) continue;
      offset_[v] = k;
      k += c.sphere ? 3 : (loop(v) >= 0 ? 1 : 2);
    }
    // The circles themselves stay (their centres and radii are the conformal moduli of the
    // domain, e.g. an annulus' log(R/r)); only the vertices slide on them.
    loop_offset_.assign(nloops_, -1);
    size_ = k;
    // Diagonal preconditioner: squared local length scale of each variable (mean image edge
    // length at the vertex, in the variable's units), so that tiny and large regions of the
    // image (conformal factors spanning decades) descend at the same pace; divided by the
    // vertex's relative input area when vertex_weight is given (the energy weighs each face by
    // its input area, so its curvature at a vertex grows with that area). Measured: with it 25
    // iterations end below the QC of 40 without it on lion-head, mannequin-devil and mushroom
    // (nefertiti: 1.0985 against 1.0981); on the sphere man's QC came out higher with it
    // (1.239 against 1.227 in 25 iterations), so the sphere does not use it.
    std::vector<double> h(n_, 0.0);
    std::vector<int> cnt(n_, 0);
    for (Index f = 0; f < F.rows(); ++f)
      for (int q = 0; q < 3; ++q) {
        const int a = F(f, q), b = F(f, (q + 1) % 3);
        const double l = (P.row(a) - P.row(b)).norm();
        h[a] += l, h[b] += l;
        ++cnt[a], ++cnt[b];
      }
    for (int v = 0; v < n_; ++v) h[v] = cnt[v] ? h[v] / cnt[v] : 1.0;
    if (!vertex_weight.empty())
      for (int v = 0; v < n_; ++v)
        if (vertex_weight[v] > 0) h[v] /= std::sqrt(vertex_weight[v]);
    scale2_.setOnes(size_);
    std::vector<double> loop_h(nloops_, kInf), loop_r(nloops_, 1.0);
    for (int v = 0; v < n_; ++v) {
      if (loop(v) >= 0) loop_h[loop(v)] = std::min(loop_h[loop(v)], h[v]);
    }
    for (int j = 0; j < nloops_; ++j) loop_r[j] = radius_hint_.empty() ? 1.0 : radius_hint_[j];
    for (int v = 0; v < n_; ++v) {
      const int o = offset_[v];
      if (o < 0) continue;
      if (c.sphere) {
        scale2_.segment<3>(o).setConstant(h[v] * h[v]);
      } else if (loop(v) >= 0) {
        const double a = h[v] / loop_r[loop(v)];
        scale2_[o] = a * a;
      } else {
        scale2_.segment<2>(o).setConstant(h[v] * h[v]);
      }
    }
    for (int j = 0; j < nloops_; ++j)
      if (loop_offset_[j] >= 0) {
        const double hh = std::isfinite(loop_h[j]) ? loop_h[j] : 1.0;
        scale2_.segment<2>(loop_offset_[j]).setConstant(hh * hh);
        scale2_[loop_offset_[j] + 2] = (hh / loop_r[j]) * (hh / loop_r[j]);
      }
    scale2_ /= scale2_.maxCoeff();
  }
  const VectorXd& scale2() const { return scale2_; }
  int size() const { return size_; }
  int loop(int v) const { return c_.loop_of.empty() ? -1 : c_.loop_of[v]; }

  /// x from P (circles given per loop).
  VectorXd pack(const Points3& P, const std::vector<Vector2d>& center,
                const std::vector<double>& radius) const {
    VectorXd x(size_);
    for (int v = 0; v < n_; ++v) {
      const int o = offset_[v];
      if (o < 0) continue;
      if (c_.sphere) {
        x.segment<3>(o) = P.row(v).transpose();
      } else if (loop(v) >= 0) {
        const Vector2d d = P.row(v).head<2>().transpose() - center[loop(v)];
        x[o] = std::atan2(d.y(), d.x());
      } else {
        x.segment<2>(o) = P.row(v).head<2>().transpose();
      }
    }
    for (int j = 0; j < nloops_; ++j)
      if (loop_offset_[j] >= 0) {
        x.segment<2>(loop_offset_[j]) = center[j];
        x[loop_offset_[j] + 2] = std::log(radius[j]);
      }
    return x;
  }

  void circle(const VectorXd& x, int j, Vector2d& c, double& r) const {
    if (loop_offset_[j] < 0) {
      c = center_hint_.empty() ? Vector2d::Zero() : center_hint_[j];
      r = radius_hint_.empty() ? 1.0 : radius_hint_[j];
    } else {
      c = x.segment<2>(loop_offset_[j]);
      r = std::exp(x[loop_offset_[j] + 2]);
    }
  }

  void unpack(const VectorXd& x, Points3& P) const {
    for (int v = 0; v < n_; ++v) {
      const int o = offset_[v];
      if (o < 0) continue;
      if (c_.sphere) {
        P.row(v) = x.segment<3>(o).normalized().transpose();
      } else if (loop(v) >= 0) {
        Vector2d cc;
        double r;
        circle(x, loop(v), cc, r);
        const double rr = r * (1 - (c_.depth.empty() ? 0.0 : c_.depth[v]));
        P(v, 0) = cc.x() + rr * std::cos(x[o]);
        P(v, 1) = cc.y() + rr * std::sin(x[o]);
      } else {
        P(v, 0) = x[o];
        P(v, 1) = x[o + 1];
      }
    }
  }

  /// Gradient with respect to x from the gradient with respect to P.
  void pullback(const VectorXd& x, const Points3& gP, VectorXd& g) const {
    g.setZero(size_);
    for (int v = 0; v < n_; ++v) {
      const int o = offset_[v];
      if (o < 0) continue;
      if (c_.sphere) {
        const Vector3d y = x.segment<3>(o);
        const double ny = y.norm();
        const Vector3d p = y / ny, gp = gP.row(v).transpose();
        g.segment<3>(o) = (gp - p * p.dot(gp)) / ny;
      } else if (loop(v) >= 0) {
        const int j = loop(v);
        Vector2d cc;
        double r;
        circle(x, j, cc, r);
        const double rr = r * (1 - (c_.depth.empty() ? 0.0 : c_.depth[v]));
        const double cs = std::cos(x[o]), sn = std::sin(x[o]);
        const double gx = gP(v, 0), gy = gP(v, 1);
        g[o] += rr * (-sn * gx + cs * gy);
        if (loop_offset_[j] >= 0) {
          g[loop_offset_[j]] += gx;
          g[loop_offset_[j] + 1] += gy;
          g[loop_offset_[j] + 2] += rr * (cs * gx + sn * gy);
        }
      } else {
        g[o] += gP(v, 0);
        g[o + 1] += gP(v, 1);
      }
    }
  }

  /// Sphere: renormalize the position variables (the energy is invariant under scaling).
  void renormalize(VectorXd& x) const {
    if (!c_.sphere) return;
    for (int v = 0; v < n_; ++v)
      if (offset_[v] >= 0) x.segment<3>(offset_[v]).normalize();
  }

 private:
  const QcConstraints& c_;
  int n_ = 0, nloops_ = 0, size_ = 0;
  std::vector<int> offset_, loop_offset_;
  std::vector<Vector2d> center_hint_;
  std::vector<double> radius_hint_;
  VectorXd scale2_;
};

}  // namespace

/// Smoothed mean QC (and, with penalty > 0, the fold penalty) with its gradient.
/// Faces are evaluated in parallel (TBB) into per-face terms that are then summed in face
/// order and gathered per vertex in a fixed order: the result does not depend on the number
/// of threads.
class QcObjective {
 public:
  /// smoothing: ε of K = (s + √(s² − 4 + ε))/2 (0: the exact σmax/σmin).
  QcObjective(const SurfaceMesh& mesh, bool sphere, double smoothing = 1e-6)
      : F_(mesh.F), sphere_(sphere), eps_(smoothing) {
    const Index m = mesh.num_faces();
    src_.resize(m);
    total_ = 0;
    for (Index f = 0; f < m; ++f) {
      const Vector3d a = mesh.V.row(F_(f, 0)), b = mesh.V.row(F_(f, 1)), c = mesh.V.row(F_(f, 2));
      const Vector3d d1 = b - a, d2 = c - a;
      const double g11 = d1.dot(d1), g12 = d1.dot(d2), g22 = d2.dot(d2);
      const double det = g11 * g22 - g12 * g12;
      SourceFace& s = src_[f];
      s.area = 0.5 * d1.cross(d2).norm();
      if (!(det > 0) || !(s.area > 0)) {
        s.area = 0;
        continue;
      }
      s.gi11 = g22 / det;
      s.gi12 = -g12 / det;
      s.gi22 = g11 / det;
      total_ += s.area;
    }
    mean_area_ = m > 0 ? total_ / m : 1.0;
    const double s0 = 2 / kQ0;
    k0_ = 0.5 * (s0 + std::sqrt(s0 * s0 - 4));
    // corners of each vertex (3f + k), in face order: the fixed order of the gradient gather
    const Index n = mesh.num_vertices();
    corner_start_.assign(n + 1, 0);
    for (Index f = 0; f < m; ++f)
      for (int k = 0; k < 3; ++k) ++corner_start_[F_(f, k) + 1];
    for (Index v = 0; v < n; ++v) corner_start_[v + 1] += corner_start_[v];
    corners_.resize(3 * m);
    std::vector<int> fill(corner_start_.begin(), corner_start_.end() - 1);
    for (Index f = 0; f < m; ++f)
      for (int k = 0; k < 3; ++k) corners_[fill[F_(f, k)]++] = static_cast<int>(3 * f + k);
    face_energy_.resize(m);
    face_grad_.resize(9 * m);
  }

  /// E(P); grad (n×3) when non-null. `penalty` > 0 adds μ Σ A (q0 − q)₊² over the signed shape
  /// q = 2σ1σ2/(σ1² + σ2²) and does not reject folds; otherwise a fold gives +∞.
  double evaluate(const Points3& P, Points3* grad, double penalty, Index* folded) const {
    const Index m = F_.rows();
    std::atomic<bool> rejected{false};
    std::atomic<Index> nfold{0};
    const bool fast = penalty == 0;
    tbb::parallel_for(tbb::blocked_range<Index>(0, m, 2048), [&](const tbb::blocked_range<Index>& r) {
      Index local_fold = 0;
      for (Index f = r.begin(); f != r.end(); ++f) {
        if (rejected.load(std::memory_order_relaxed)) return;
        double* g = grad ? &face_grad_[9 * f] : nullptr;
        bool fold = false;
        const bool ok = !fast     ? general_term(P, f, g, penalty, face_energy_[f], fold)
                        : sphere_ ? sphere_term(P, f, g, face_energy_[f])
                                  : planar_term(P, f, g, face_energy_[f]);
        if (g) {
          // per corner: ∂E/∂p1 = ∂E/∂e1, ∂E/∂p2 = ∂E/∂e2, ∂E/∂p0 = −(both); g[0..5] → g[0..8]
          for (int k = 0; k < 3; ++k) {
            g[6 + k] = g[3 + k];
            g[3 + k] = g[k];
            g[k] = -(g[3 + k] + g[6 + k]);
          }
        }
        if (fold) ++local_fold;
        if (!ok) {
          rejected = true;
          return;
        }
      }
      nfold += local_fold;
    });
    if (rejected) return kInf;
    double e = 0;
    for (Index f = 0; f < m; ++f) e += face_energy_[f];
    if (folded) *folded = nfold;
    if (grad) {
      const Index n = P.rows();
      grad->resize(n, 3);
      const double inv = 1 / total_;
      tbb::parallel_for(tbb::blocked_range<Index>(0, n, 4096), [&](const tbb::blocked_range<Index>& r) {
        for (Index v = r.begin(); v != r.end(); ++v) {
          double gx = 0, gy = 0, gz = 0;
          for (int q = corner_start_[v]; q < corner_start_[v + 1]; ++q) {
            const double* t = &face_grad_[3 * static_cast<size_t>(corners_[q])];
            gx += t[0], gy += t[1], gz += t[2];
          }
          (*grad)(v, 0) = gx * inv, (*grad)(v, 1) = gy * inv, (*grad)(v, 2) = gz * inv;
        }
      });
    }
    return e / total_;
  }

 private:
  /// Face f of a planar image without penalty (the common case, in 2D arithmetic): energy and,
  /// when g is non-null, the gradient with respect to e1 = p1 − p0 and e2 = p2 − p0 (g[0..2],
  /// g[3..5]). False when the face is not positively oriented.
  bool planar_term(const Points3& P, Index f, double* g, double& energy) const {
    const SourceFace& s = src_[f];
    energy = 0;
    if (g) std::fill(g, g + 6, 0.0);
    if (s.area == 0) return true;
    const int i0 = F_(f, 0), i1 = F_(f, 1), i2 = F_(f, 2);
    const double x0 = P(i0, 0), y0 = P(i0, 1);
    const double ax = P(i1, 0) - x0, ay = P(i1, 1) - y0;  // e1
    const double bx = P(i2, 0) - x0, by = P(i2, 1) - y0;  // e2
    const double nz = ax * by - ay * bx;
    if (!(nz > 0)) return false;
    const double T = s.gi11 * (ax * ax + ay * ay) + 2 * s.gi12 * (ax * bx + ay * by) +
                     s.gi22 * (bx * bx + by * by);
    const double sq = 2 * s.area / nz;  // 1/√Δ
    const double sv = T * sq;            // K + 1/K
    const double root = std::sqrt(std::max(0.0, sv * sv - 4) + eps_);
    energy = s.area * 0.5 * (sv + root);
    if (g) {
      const double dK = 0.5 * (1 + sv / root);
      const double dT2 = 2 * s.area * dK * sq, dn = -s.area * dK * sv / nz;
      // ∂n_z/∂e1 = (e2.y, −e2.x), ∂n_z/∂e2 = (−e1.y, e1.x)
      g[0] = dT2 * (s.gi11 * ax + s.gi12 * bx) + dn * by;
      g[1] = dT2 * (s.gi11 * ay + s.gi12 * by) - dn * bx;
      g[3] = dT2 * (s.gi12 * ax + s.gi22 * bx) - dn * ay;
      g[4] = dT2 * (s.gi12 * ay + s.gi22 * by) + dn * ax;
    }
    return true;
  }

  /// Face f of a sphere image without penalty: planar_term's formulas with the normal
  /// n = e1 × e2 (orientation: n · (p0 + p1 + p2) > 0), in plain 3D arithmetic.
  bool sphere_term(const Points3& P, Index f, double* g, double& energy) const {
    const SourceFace& s = src_[f];
    energy = 0;
    if (g) std::fill(g, g + 6, 0.0);
    if (s.area == 0) return true;
    const double* p0 = &P(F_(f, 0), 0);
    const double* p1 = &P(F_(f, 1), 0);
    const double* p2 = &P(F_(f, 2), 0);
    const double a0 = p1[0] - p0[0], a1 = p1[1] - p0[1], a2 = p1[2] - p0[2];  // e1
    const double b0 = p2[0] - p0[0], b1 = p2[1] - p0[1], b2 = p2[2] - p0[2];  // e2
    const double n0 = a1 * b2 - a2 * b1, n1 = a2 * b0 - a0 * b2, n2 = a0 * b1 - a1 * b0;
    const double orient = n0 * (p0[0] + p1[0] + p2[0]) + n1 * (p0[1] + p1[1] + p2[1]) +
                          n2 * (p0[2] + p1[2] + p2[2]);
    const double nn = std::sqrt(n0 * n0 + n1 * n1 + n2 * n2);
    if (!(orient > 0) || !(nn > 0)) return false;
    const double T = s.gi11 * (a0 * a0 + a1 * a1 + a2 * a2) +
                     2 * s.gi12 * (a0 * b0 + a1 * b1 + a2 * b2) +
                     s.gi22 * (b0 * b0 + b1 * b1 + b2 * b2);
    const double inv_nn = 1 / nn;
    const double sq = 2 * s.area * inv_nn;  // 1/√Δ
    const double sv = T * sq;               // K + 1/K
    const double root = std::sqrt(std::max(0.0, sv * sv - 4) + eps_);
    energy = s.area * 0.5 * (sv + root);
    if (g) {
      const double dK = 0.5 * (1 + sv / root);
      const double dT2 = 2 * s.area * dK * sq, dn = -s.area * dK * sv * inv_nn;
      const double h0 = n0 * inv_nn, h1 = n1 * inv_nn, h2 = n2 * inv_nn;  // n̂
      // ∂|n|/∂e1 = e2 × n̂, ∂|n|/∂e2 = n̂ × e1
      g[0] = dT2 * (s.gi11 * a0 + s.gi12 * b0) + dn * (b1 * h2 - b2 * h1);
      g[1] = dT2 * (s.gi11 * a1 + s.gi12 * b1) + dn * (b2 * h0 - b0 * h2);
      g[2] = dT2 * (s.gi11 * a2 + s.gi12 * b2) + dn * (b0 * h1 - b1 * h0);
      g[3] = dT2 * (s.gi12 * a0 + s.gi22 * b0) + dn * (h1 * a2 - h2 * a1);
      g[4] = dT2 * (s.gi12 * a1 + s.gi22 * b1) + dn * (h2 * a0 - h0 * a2);
      g[5] = dT2 * (s.gi12 * a2 + s.gi22 * b2) + dn * (h0 * a1 - h1 * a0);
    }
    return true;
  }

  /// Face f in penalty mode (penalty > 0: planar_term / sphere_term serve penalty 0); folds and
  /// degenerate faces are accepted (true), `fold` reports a face not positively oriented.
  bool general_term(const Points3& P, Index f, double* g, double penalty, double& energy,
                    bool& fold) const {
    const SourceFace& s = src_[f];
    energy = 0;
    if (g) std::fill(g, g + 6, 0.0);
    if (s.area == 0) return true;
    const double q0 = kQ0;
    const int i0 = F_(f, 0), i1 = F_(f, 1), i2 = F_(f, 2);
    const Vector3d p0 = P.row(i0), p1 = P.row(i1), p2 = P.row(i2);
    const Vector3d e1 = p1 - p0, e2 = p2 - p0;
    const Vector3d n = e1.cross(e2);
    const double nn = n.norm();
    double orient;
    Vector3d ref = Vector3d::UnitZ();
    if (sphere_) {
      ref = (p0 + p1 + p2).normalized();
      orient = n.dot(ref);
    } else {
      orient = n.z();
    }
    fold = !(orient > 0);
    if (!(nn > 0)) return true;
    const double T = s.gi11 * e1.dot(e1) + 2 * s.gi12 * e1.dot(e2) + s.gi22 * e2.dot(e2);
    const double sq = 2 * s.area / nn;  // 1/√Δ
    const double sv = T * sq;            // K + 1/K
    double dT = 0, dn = 0;               // ∂E/∂T, ∂E/∂|n|
    Vector3d gnz = Vector3d::Zero();     // ∂E/∂(n·ref) (penalty)
    // Penalty mode: below the shape q0 (K ≳ 2/q0, folded faces included) the face's QC is
    // replaced by a constant plus a linear push of the signed shape q = 2σ1σ2/(σ1² + σ2²)
    // (same weight for every face): no barrier at the degenerate shape between folded and
    // unfolded.
    const double q = orient / (s.area * T);
    if (q < q0) {
      energy = s.area * k0_ + penalty * mean_area_ * (q0 - q);
      if (g) {
        const double dq = -penalty * mean_area_;
        dT += dq * (-orient / (s.area * T * T));
        gnz = ref * (dq / (s.area * T));
      }
    } else {
      const double root = std::sqrt(std::max(0.0, sv * sv - 4) + eps_);
      energy = s.area * 0.5 * (sv + root);
      if (g) {
        const double dK = 0.5 * (1 + sv / root);
        dT = s.area * dK * sq;
        dn = -s.area * dK * sv / nn;
      }
    }
    if (g) {
      const Vector3d nh = n / nn;
      // ∂|n|/∂e1 = e2 × n̂, ∂|n|/∂e2 = n̂ × e1; ∂(n·r)/∂e1 = e2 × r, ∂(n·r)/∂e2 = r × e1
      // (r held fixed: the sphere's face direction changes slowly; penalty is planar-only)
      Vector3d ge1 = dT * 2 * (s.gi11 * e1 + s.gi12 * e2) + dn * e2.cross(nh);
      Vector3d ge2 = dT * 2 * (s.gi12 * e1 + s.gi22 * e2) + dn * nh.cross(e1);
      if (q < q0) {
        ge1 += e2.cross(gnz);
        ge2 += gnz.cross(e1);
      }
      for (int k = 0; k < 3; ++k) g[k] = ge1[k], g[3 + k] = ge2[k];
    }
    return true;
  }

  const Triangles& F_;
  bool sphere_;
  double eps_;
  std::vector<SourceFace> src_;
  double total_ = 0, mean_area_ = 1, k0_ = 0;
  std::vector<int> corner_start_, corners_;
  mutable std::vector<double> face_energy_, face_grad_;  // scratch of evaluate() (per corner)
};

namespace {

/// L-BFGS with a backtracking (Armijo) line search on x; returns iterations done. With
/// penalty > 0 stops as soon as no face is folded.
int lbfgs(const Layout& L, const QcObjective& obj, VectorXd& x, Points3& P, double penalty,
          int max_iterations, const QcDescentOptions& o, bool& folded_at_exit) {
  Points3 gP(P.rows(), 3);
  VectorXd g, gn, xn;
  L.unpack(x, P);
  Index nfold = 0;
  double e = obj.evaluate(P, &gP, penalty, &nfold);
  folded_at_exit = nfold > 0;
  if (!std::isfinite(e)) return 0;
  if (penalty > 0 && nfold == 0) return 0;
  L.pullback(x, gP, g);
  std::deque<VectorXd> S, Y;
  std::deque<double> rho;
  std::deque<double> history{e};
  Points3 Pn = P;
  VectorXd d, s, y;
  std::vector<double> alpha;
  int it = 0;
  for (; it < max_iterations; ++it) {
    // two-loop recursion
    d = -g;
    alpha.resize(S.size());
    for (int k = static_cast<int>(S.size()) - 1; k >= 0; --k) {
      alpha[k] = rho[k] * S[k].dot(d);
      d -= alpha[k] * Y[k];
    }
    const VectorXd& D = L.scale2();
    if (!S.empty()) {
      d = d.cwiseProduct(D) * (S.back().dot(Y.back()) / Y.back().dot(Y.back().cwiseProduct(D)));
    } else {
      d = d.cwiseProduct(D);
      d *= 1e-3 / std::max(1e-300, d.cwiseAbs().maxCoeff());
    }
    for (size_t k = 0; k < S.size(); ++k) {
      const double b = rho[k] * Y[k].dot(d);
      d += (alpha[k] - b) * S[k];
    }
    double slope = d.dot(g);
    if (!(slope < 0)) {
      S.clear(), Y.clear(), rho.clear();
      d = -g.cwiseProduct(L.scale2());
      d *= 1e-3 / std::max(1e-300, d.cwiseAbs().maxCoeff());
      slope = d.dot(g);
      if (!(slope < 0)) break;
    }
    double t = 1;
    bool ok = false;
    double en = kInf;
    for (int ls = 0; ls < 40; ++ls) {
      xn = x + t * d;
      L.unpack(xn, Pn);  // (fixed vertices of Pn equal those of P)
      en = obj.evaluate(Pn, &gP, penalty, &nfold);
      if (std::isfinite(en) && en <= e + 1e-4 * t * slope) {
        ok = true;
        break;
      }
      t *= 0.5;
    }
    if (!ok) break;
    L.renormalize(xn);
    L.pullback(xn, gP, gn);
    s = xn - x;
    y = gn - g;
    const double sy = s.dot(y);
    if (sy > 1e-16 * s.norm() * y.norm()) {
      if (static_cast<int>(S.size()) >= o.memory) {  // recycle the oldest pair's storage
        S.push_back(std::move(S.front()));
        Y.push_back(std::move(Y.front()));
        S.pop_front(), Y.pop_front(), rho.pop_front();
        S.back().swap(s);
        Y.back().swap(y);
      } else {
        S.push_back(s);
        Y.push_back(y);
      }
      rho.push_back(1 / sy);
    }
    x.swap(xn);
    P.swap(Pn);
    g.swap(gn);
    e = en;
    folded_at_exit = nfold > 0;
    if (penalty > 0 && nfold == 0) return it + 1;
    history.push_back(e);
    if (history.size() > 10) {
      const double old = history.front();
      history.pop_front();
      if (penalty == 0 && old - e < o.relative_tolerance * std::abs(e)) {
        ++it;
        break;
      }
    }
  }
  return it;
}

}  // namespace

double mean_qc(const SurfaceMesh& mesh, const Points3& P, bool sphere) {
  return MeanQc(mesh, sphere)(P);
}

MeanQc::MeanQc(const SurfaceMesh& mesh, bool sphere)
    : objective_(std::make_unique<QcObjective>(mesh, sphere, 0.0)) {}
MeanQc::~MeanQc() = default;
double MeanQc::operator()(const Points3& P) const {
  return objective_->evaluate(P, nullptr, 0, nullptr);
}

Index count_folded_faces(const Triangles& F, const Points3& P, bool sphere) {
  Index n = 0;
  for (Index f = 0; f < F.rows(); ++f) {
    const Vector3d a = P.row(F(f, 0)), b = P.row(F(f, 1)), c = P.row(F(f, 2));
    const Vector3d nrm = (b - a).cross(c - a);
    const double o = sphere ? nrm.dot(a + b + c) : nrm.z();
    if (!(o > 0)) ++n;
  }
  return n;
}

QcDescentStats descend_qc(const SurfaceMesh& mesh, const QcConstraints& c, Points3& P,
                          const QcDescentOptions& options) {
  QcDescentStats st;
  const QcObjective obj(mesh, c.sphere);
  // current circles of the loops (from the vertices on them)
  const int nloops = static_cast<int>(c.loop_outer.size());
  std::vector<Vector2d> center(nloops, Vector2d::Zero());
  std::vector<double> radius(nloops, 1.0);
  for (int j = 0; j < nloops; ++j) {
    if (c.loop_outer[j]) continue;
    std::vector<Complex> pts;
    for (Index v = 0; v < mesh.num_vertices(); ++v)
      if (c.loop_of[v] == j && (c.depth.empty() || c.depth[v] == 0))
        pts.emplace_back(P(v, 0), P(v, 1));
    Complex cc;
    long double r;
    fit_circle(pts, cc, r);
    center[j] = Vector2d(static_cast<double>(cc.real()), static_cast<double>(cc.imag()));
    radius[j] = static_cast<double>(r);
  }
  // Planar: the preconditioner also divides by each vertex's share of the input area (the
  // energy's weight there), see Layout.
  std::vector<double> weight;
  if (!c.sphere) {
    const VectorXd A = vertex_areas(mesh);
    const Index used = (A.array() > 0).count();
    const double mean = used > 0 ? A.sum() / static_cast<double>(used) : 1.0;
    weight.resize(A.size());
    for (Index v = 0; v < A.size(); ++v) weight[v] = A[v] / mean;
  }
  const Layout L(c, mesh.F, P, center, radius, weight);
  VectorXd x = L.pack(P, center, radius);
  Points3 Q = P;
  L.unpack(x, Q);  // ears moved to their depth, loop vertices onto their circles
  const Index folded0 = count_folded_faces(mesh.F, Q, c.sphere);
  st.started_folded = folded0 > 0;
  st.energy_before = obj.evaluate(Q, nullptr, st.started_folded ? 1.0 : 0.0, nullptr);
  bool folded = st.started_folded;
  if (folded) {
    if (c.sphere) return st;
    st.penalty_iterations = lbfgs(L, obj, x, Q, kPenalty, options.penalty_iterations, options, folded);
    if (folded) return st;
    st.energy_before = obj.evaluate(Q, nullptr, 0, nullptr);
  }
  st.iterations = lbfgs(L, obj, x, Q, 0, options.max_iterations, options, folded);
  st.energy_after = obj.evaluate(Q, nullptr, 0, nullptr);
  st.fold_free = count_folded_faces(mesh.F, Q, c.sphere) == 0;
  if (st.fold_free) P = Q;
  return st;
}

}  // namespace brenier::conformal_detail
