// Foldover-free untangling (Garanzha et al. 2021): the ε-regularized energy, L-BFGS, ε update.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "brenier/untangle/untangle.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <numbers>
#include <sstream>
#include <string>

#include <Eigen/Dense>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "brenier/core/error.h"
#include "brenier/core/timing.h"

namespace brenier {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// Steps of tiny relative decrease after which a stage stops although elements stay folded
/// (see UntangleOptions::stop_stage_while_folded).
constexpr int kStalledSteps = 30;

// χ(D, ε) = (D + sqrt(ε² + D²)) / 2, written for D ≤ 0 without cancellation.
inline double chi(double eps, double det) {
  const double r = std::sqrt(eps * eps + det * det);
  return det > 0 ? 0.5 * (det + r) : 0.5 * eps * eps / (r - det);
}

// dχ/dD.
inline double chi_deriv(double eps, double det) {
  return 0.5 + det / (2.0 * std::sqrt(eps * eps + det * det));
}

// Cofactor matrix: d det(J) / dJ.
inline Eigen::Matrix2d cofactor(const Eigen::Matrix2d& J) {
  Eigen::Matrix2d K;
  K << J(1, 1), -J(1, 0), -J(0, 1), J(0, 0);
  return K;
}
inline Eigen::Matrix3d cofactor(const Eigen::Matrix3d& J) {
  Eigen::Matrix3d K;
  K.row(0) = J.row(1).cross(J.row(2));
  K.row(1) = J.row(2).cross(J.row(0));
  K.row(2) = J.row(0).cross(J.row(1));
  return K;
}

// Runs f inside an arena of `threads` threads (0: TBB's default).
template <class F>
void with_threads(int threads, F&& f) {
  if (threads > 0) {
    tbb::task_arena arena(threads);
    arena.execute(f);
  } else {
    f();
  }
}

// Fixed-size blocks so that sums are reduced in the same order whatever the thread count.
constexpr Index kBlock = 2048;

template <int D>
class Untangler {
 public:
  using Mat = Eigen::Matrix<double, D, D>;
  using Grad = Eigen::Matrix<double, D + 1, D>;  // rows: vertices of the element
  using PointsD = Eigen::Matrix<double, Eigen::Dynamic, D, Eigen::RowMajor>;
  using Elements = Eigen::Matrix<Index, Eigen::Dynamic, D + 1, Eigen::RowMajor>;
  using Vec = Eigen::Matrix<double, D, 1>;
  using Tangent = Eigen::Matrix<double, D, D - 1>;

  Untangler(PointsD& X, const Elements& E, const std::vector<Mat>& reference,
            const std::vector<char>& fixed, const std::vector<double>& weight,
            const UntangleOptions& options, const SlidingConstraints& sliding = {})
      : X_(X), E_(E), fixed_(fixed), options_(options) {
    validate(reference, weight, sliding);
    const Index n = static_cast<Index>(X.rows());
    m_user_ = static_cast<Index>(E.rows());
    // Free vertices are the unknowns (D coordinates each, D − 1 tangent coordinates for one
    // sliding on a sphere); elements with a free vertex are the active ones.
    free_of_vertex_.assign(n, -1);
    dof_start_.assign(1, 0);
    for (Index v = 0; v < n; ++v) {
      if (!fixed_[v]) {
        free_of_vertex_[v] = static_cast<Index>(free_.size());
        free_.push_back(v);
        const int s = sliding.on.empty() ? -1 : sliding.on[v];
        slide_.push_back(s);
        dof_start_.push_back(dof_start_.back() + (s >= 0 ? D - 1 : D));
        if (s >= 0) {
          // onto the sphere, radially from its centre
          const Vec c = sliding.center[s].template head<D>();
          const Vec p = X_.row(v).transpose() - c;
          X_.row(v) = (c + sliding.radius[s] * p / p.norm()).transpose();
        }
      }
    }
    sphere_center_.resize(sliding.center.size());
    for (std::size_t s = 0; s < sliding.center.size(); ++s)
      sphere_center_[s] = sliding.center[s].template head<D>();
    sphere_radius_ = sliding.radius;
    base_.assign(free_.size(), Vec::Zero());
    tangent_.assign(free_.size(), Tangent::Zero());

    // The spheres' centres become fixed vertices n, n+1, … of P_, apexes of the order elements.
    const Index ns = static_cast<Index>(sphere_center_.size());
    P_.resize(n + ns, D);
    P_.topRows(n) = X_;
    for (Index s = 0; s < ns; ++s) P_.row(n + s) = sphere_center_[s].transpose();
    fixed_.resize(n + ns, 1);
    free_of_vertex_.resize(n + ns, -1);
    std::vector<Mat> refs = reference;
    std::vector<double> weights = weight;
    if (!sliding.on.empty()) add_order_elements(sliding, refs, weights);
    const Index m = static_cast<Index>(E_.rows());

    for (Index t = 0; t < m; ++t) {
      bool any_free = false;
      for (int i = 0; i <= D; ++i) any_free = any_free || !fixed_[E_(t, i)];
      if (any_free) active_.push_back(t);
    }
    const Index na = static_cast<Index>(active_.size());
    ref_det_.resize(m);
    for (Index t = 0; t < m; ++t) ref_det_[t] = refs[t].determinant();

    // Basis-function gradients B R⁻¹ with B = [−1ᵀ; I], so that J = X_localᵀ G.
    grad_basis_.resize(na);
    weight_.resize(na);
    length_.resize(na);
    for (Index a = 0; a < na; ++a) {
      const Index t = active_[a];
      const Mat& R = refs[t];
      const double detR = R.determinant();
      Eigen::Matrix<double, D + 1, D> B = Eigen::Matrix<double, D + 1, D>::Zero();
      B.row(0).setConstant(-1.0);
      B.template bottomRows<D>().setIdentity();
      grad_basis_[a] = B * R.inverse();
      const double measure = detR / (D == 2 ? 2.0 : 6.0);
      weight_[a] = weights.empty() ? measure : weights[t];
      length_[a] = std::pow(detR, 1.0 / D);
    }

    // Vertex → (active element, local corner) incidences, in element order (deterministic sums),
    // and each free vertex's stiffness Σ w_t / ℓ_t (the gradient scale of the stopping test).
    const Index nf = static_cast<Index>(free_.size());
    incidence_start_.assign(nf + 1, 0);
    for (Index a = 0; a < na; ++a)
      for (int i = 0; i <= D; ++i) {
        const Index f = free_of_vertex_[E_(active_[a], i)];
        if (f >= 0) ++incidence_start_[f + 1];
      }
    for (Index f = 0; f < nf; ++f) incidence_start_[f + 1] += incidence_start_[f];
    incidence_.resize(incidence_start_[nf]);
    std::vector<Index> cursor(incidence_start_.begin(), incidence_start_.end() - 1);
    stiffness_.assign(nf, 0.0);
    for (Index a = 0; a < na; ++a)
      for (int i = 0; i <= D; ++i) {
        const Index f = free_of_vertex_[E_(active_[a], i)];
        if (f < 0) continue;
        incidence_[cursor[f]++] = a * (D + 1) + i;
        stiffness_[f] += weight_[a] / length_[a];
      }
    for (double& s : stiffness_) s = std::max(s, std::numeric_limits<double>::min());

    det_.assign(na, 0.0);
    energy_.assign(na, 0.0);
    elem_grad_.resize(na);
  }

  // E_ε at the current positions and its gradient (rows of the free vertices; fixed rows 0).
  // Every vertex is free here (no sliding), so the unknowns are the coordinates.
  double energy_at(double eps, PointsD* gradient) {
    const Index nf = static_cast<Index>(free_.size());
    VectorXd x, g;
    variables_from(X_, x);
    eps_ = eps;
    const double E = evaluate(x, g);
    if (gradient) {
      gradient->setZero(X_.rows(), D);
      if (g.size() == nf * D)
        for (Index f = 0; f < nf; ++f)
          for (int d = 0; d < D; ++d) (*gradient)(free_[f], d) = g[f * D + d];
    }
    return E;
  }

  UntangleResult run() {
    const auto t0 = std::chrono::steady_clock::now();
    UntangleResult result;
    count_inverted(X_, result.inverted_before, result.min_det_before, nullptr);

    const Index nf = static_cast<Index>(free_.size());
    if (nf == 0 || active_.empty()) {
      result.inverted_after = result.inverted_before;
      count_inverted(X_, result.inverted_after, result.min_det_after, &result.inverted_fixed);
      result.seconds = elapsed_seconds(t0);
      return result;
    }

    VectorXd x;
    variables_from(X_, x);

    // ε⁰ = 1 as in the paper's reference code (det J is relative to the reference, ~1 at rest).
    // A fold-free start needs no regularization: ε starts at its floor, and the energy is then
    // the barrier itself, so every accepted step stays fold-free.
    eps_ = active_min_det(x) > 0 ? kMinEpsilon : 1.0;
    VectorXd g(x.size());
    double E = 0;
    for (int outer = 0; outer < options_.max_outer_iterations; ++outer) {
      // sliding vertices: tangent coordinates about their current positions, anew each stage
      scatter(x);
      variables_from(P_, x);
      const double E_prev = evaluate(x, g);
      if (!std::isfinite(E_prev)) break;  // cannot happen for ε > 0 and finite positions
      result.lbfgs_iterations += lbfgs(x, g, E_prev);
      E = evaluate(x, g);
      ++result.outer_iterations;
      const double det_min = active_min_det_cached();
      // The paper's ε update from the stage's relative decrease σ and the min det.
      const double sigma = std::max(1.0 - E / E_prev, 0.1);
      const double mu = (1.0 - sigma) * chi(eps_, det_min);
      eps_ = det_min < mu ? std::max(kMinEpsilon, 2.0 * std::sqrt(mu * (mu - det_min)))
                          : kMinEpsilon;
      if (det_min > 0 && std::abs(E_prev - E) / E < options_.energy_tolerance) break;
    }
    scatter(x);
    for (Index v : free_) X_.row(v) = P_.row(v);
    result.energy = E;
    result.epsilon = eps_;
    result.evaluations = evaluations_;
    count_inverted(X_, result.inverted_after, result.min_det_after, &result.inverted_fixed);
    result.order_inverted_after = order_inverted();
    result.seconds = elapsed_seconds(t0);
    return result;
  }

 private:
  // Order elements with det ≤ 0 at the positions in P_.
  Index order_inverted() const {
    Index k = 0;
    for (Index t = m_user_; t < static_cast<Index>(E_.rows()); ++t) {
      Mat Dm;
      for (int i = 0; i < D; ++i) Dm.col(i) = (P_.row(E_(t, i + 1)) - P_.row(E_(t, 0))).transpose();
      k += !(Dm.determinant() > 0);
    }
    return k;
  }

  // The paper's reference code floors ε at 1e-9 (2D) and 1e-10 (3D).
  static constexpr double kMinEpsilon = D == 2 ? 1e-9 : 1e-10;

  void validate(const std::vector<Mat>& reference, const std::vector<double>& weight,
                const SlidingConstraints& sliding) const {
    const Index n = static_cast<Index>(X_.rows());
    const Index m = static_cast<Index>(E_.rows());
    const char* what = D == 2 ? "untangle_triangles" : "untangle_tetrahedra";
    auto fail = [&](const std::string& msg) { throw InputError(std::string(what) + ": " + msg); };
    if (static_cast<Index>(reference.size()) != m)
      fail(std::to_string(reference.size()) + " reference matrices for " + std::to_string(m) +
           " elements");
    if (static_cast<Index>(fixed_.size()) != n)
      fail(std::to_string(fixed_.size()) + " fixed flags for " + std::to_string(n) + " vertices");
    if (!weight.empty() && static_cast<Index>(weight.size()) != m)
      fail(std::to_string(weight.size()) + " weights for " + std::to_string(m) + " elements");
    for (Index v = 0; v < n; ++v)
      if (!X_.row(v).allFinite())
        fail("vertex " + std::to_string(v) + " has a non-finite coordinate");
    for (Index t = 0; t < m; ++t) {
      for (int i = 0; i <= D; ++i)
        if (E_(t, i) < 0 || E_(t, i) >= n)
          fail("element " + std::to_string(t) + " refers to vertex " + std::to_string(E_(t, i)) +
               " of " + std::to_string(n));
      const double det = reference[t].determinant();
      if (!(det > 0) || !std::isfinite(det) || !reference[t].allFinite()) {
        std::ostringstream os;
        os << "reference of element " << t << " has determinant " << det << " (must be > 0)";
        fail(os.str());
      }
      if (!weight.empty() && !(weight[t] >= 0 && std::isfinite(weight[t])))
        fail("weight of element " + std::to_string(t) + " is not a finite number >= 0");
    }
    if (sliding.on.empty()) return;
    const std::size_t ns = sliding.center.size();
    if (static_cast<Index>(sliding.on.size()) != n)
      fail(std::to_string(sliding.on.size()) + " sliding entries for " + std::to_string(n) +
           " vertices");
    if (sliding.radius.size() != ns)
      fail(std::to_string(sliding.radius.size()) + " sliding radii for " + std::to_string(ns) +
           " centres");
    for (std::size_t s = 0; s < ns; ++s)
      if (!sliding.center[s].allFinite() || !(sliding.radius[s] > 0) ||
          !std::isfinite(sliding.radius[s]))
        fail("sliding sphere " + std::to_string(s) + " needs a finite centre and a radius > 0");
    for (Index v = 0; v < n; ++v) {
      const int s = sliding.on[v];
      if (s < -1 || s >= static_cast<int>(ns))
        fail("vertex " + std::to_string(v) + " slides on sphere " + std::to_string(s) + " of " +
             std::to_string(ns));
      if (s >= 0 && !fixed_[v] &&
          !((X_.row(v).transpose() - sliding.center[s].template head<D>()).norm() > 0))
        fail("vertex " + std::to_string(v) + " sits at the centre of its sliding sphere " +
             std::to_string(s));
    }
  }

  // Order elements: each boundary facet (2D: edge, 3D: triangle) whose vertices all lie on
  // sliding sphere s, one of them free, joined to the sphere's centre (vertex n + s of P_).
  // Oriented as most of the sphere's facets are at the start, with the reference of an evenly
  // spread boundary and a weight of order_weight × the mean element weight: their barrier keeps
  // the boundary's central projection onto its sphere locally injective (vertices cannot pass
  // one another along it), so a fold-free result covers the sphere once.
  void add_order_elements(const SlidingConstraints& sliding, std::vector<Mat>& refs,
                          std::vector<double>& weights) {
    const Index n = static_cast<Index>(X_.rows());
    const Index ns = static_cast<Index>(sphere_center_.size());
    using Facet = std::array<Index, D>;
    // boundary facets: oriented facets of the elements whose reverse is not another's
    std::map<std::array<Index, D>, Facet> facets;  // sorted vertices → oriented facet
    for (Index t = 0; t < m_user_; ++t)
      for (int k = 0; k <= D; ++k) {
        Facet f;
        if constexpr (D == 2) {
          f = {E_(t, (k + 1) % 3), E_(t, (k + 2) % 3)};
        } else {
          // face opposite corner k, oriented outward for a positive tet
          static constexpr int face[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
          f = {E_(t, face[k][0]), E_(t, face[k][1]), E_(t, face[k][2])};
        }
        std::array<Index, D> key = f;
        std::sort(key.begin(), key.end());
        auto [it, inserted] = facets.emplace(key, f);
        if (!inserted) it->second[0] = -1;  // interior: shared by two elements
      }
    std::vector<std::vector<Facet>> by_sphere(ns);
    for (const auto& [key, f] : facets) {
      if (f[0] < 0) continue;
      const int s = sliding.on[f[0]];
      if (s < 0) continue;
      bool same = true, any_free = false;
      for (Index v : f) same = same && sliding.on[v] == s, any_free = any_free || !fixed_[v];
      if (same && any_free) by_sphere[s].push_back(f);
    }
    double mean_weight = 0;
    for (Index t = 0; t < m_user_; ++t)
      mean_weight += weights.empty() ? refs[t].determinant() / (D == 2 ? 2.0 : 6.0) : weights[t];
    mean_weight /= std::max<Index>(1, m_user_);
    if (weights.empty() && sliding.order_weight > 0) {
      weights.resize(m_user_);
      for (Index t = 0; t < m_user_; ++t) weights[t] = refs[t].determinant() / (D == 2 ? 2.0 : 6.0);
    }
    for (Index s = 0; s < ns; ++s) {
      const auto& list = by_sphere[s];
      if (list.empty() || !(sliding.order_weight > 0)) continue;
      // det of the element (f…, centre)
      auto det_of = [&](const Facet& f) {
        Mat Dm;
        for (int i = 0; i < D; ++i)
          Dm.col(i) = (P_.row(i + 1 < D ? f[i + 1] : n + s) - P_.row(f[0])).transpose();
        return Dm.determinant();
      };
      Index positive = 0;
      for (const Facet& f : list) positive += det_of(f) > 0;
      const bool flip = 2 * positive < static_cast<Index>(list.size());
      // the reference: an evenly spread facet and the centre, edge matrix from the facet's
      // first corner (a mirror image where that is negative)
      const double r = sphere_radius_[s];
      Mat R;
      if constexpr (D == 2) {
        const double alpha = 2 * std::numbers::pi / static_cast<double>(list.size());
        // a = (r, 0), b = r (cos α, sin α), centre 0: [b − a, −a]
        R << r * std::cos(alpha) - r, -r, r * std::sin(alpha), 0;
      } else {
        // equilateral facet of area 4πr² / facets, the centre at distance h below its centroid
        const double area = 4 * std::numbers::pi * r * r / static_cast<double>(list.size());
        const double side = std::sqrt(4 * area / std::sqrt(3.0));
        const double h = std::sqrt(std::max(r * r - side * side / 3, 0.25 * r * r));
        R << side, 0.5 * side, 0.5 * side, 0, 0.5 * std::sqrt(3.0) * side,
            side / (2 * std::sqrt(3.0)), 0, 0, -h;
      }
      if (R.determinant() < 0) R.row(1) *= -1;
      for (const Facet& f : list) {
        const Index row = E_.rows();
        E_.conservativeResize(row + 1, Eigen::NoChange);
        for (int i = 0; i < D; ++i) E_(row, i) = f[i];
        if (flip) std::swap(E_(row, 0), E_(row, 1));
        E_(row, D) = n + s;
        refs.push_back(R);
        weights.push_back(sliding.order_weight * mean_weight);
      }
    }
  }

  // The unknowns x for positions P: the coordinates of each free vertex; for a sliding vertex,
  // 0 in the tangent space of its sphere at P (base_ and tangent_ are set to that point).
  void variables_from(const PointsD& P, VectorXd& x) {
    const Index nf = static_cast<Index>(free_.size());
    x.resize(dof_start_[nf]);
    for (Index f = 0; f < nf; ++f) {
      const Index v = free_[f], k = dof_start_[f];
      const int s = slide_[f];
      if (s < 0) {
        for (int d = 0; d < D; ++d) x[k + d] = P(v, d);
        continue;
      }
      const Vec y = (P.row(v).transpose() - sphere_center_[s]).normalized();
      base_[f] = y;
      if constexpr (D == 2) {
        tangent_[f] << -y.y(), y.x();
      } else {
        int axis = 0;  // the axis least aligned with y
        for (int d = 1; d < 3; ++d)
          if (std::abs(y[d]) < std::abs(y[axis])) axis = d;
        const Vec t1 = y.cross(Vec::Unit(axis)).normalized();
        tangent_[f].col(0) = t1;
        tangent_[f].col(1) = y.cross(t1);
      }
      x.segment<D - 1>(k).setZero();
    }
  }

  // Sliding vertex f at tangent coordinates u: y = base + T u, position c + r y / |y|.
  Vec sliding_position(Index f, const VectorXd& x, Vec* y_out = nullptr) const {
    const int s = slide_[f];
    const Vec y = base_[f] + tangent_[f] * x.segment<D - 1>(dof_start_[f]);
    if (y_out) *y_out = y;
    return sphere_center_[s] + sphere_radius_[s] * y / y.norm();
  }

  // Positions of all vertices with the free ones taken from x (into P_).
  void scatter(const VectorXd& x) {
    const Index nf = static_cast<Index>(free_.size());
    for (Index f = 0; f < nf; ++f) {
      if (slide_[f] >= 0) {
        P_.row(free_[f]) = sliding_position(f, x).transpose();
      } else {
        for (int d = 0; d < D; ++d) P_(free_[f], d) = x[dof_start_[f] + d];
      }
    }
  }

  Mat jacobian(const PointsD& P, Index a) const {
    const Index t = active_[a];
    Eigen::Matrix<double, D, D + 1> Xl;
    for (int i = 0; i <= D; ++i) Xl.col(i) = P.row(E_(t, i)).transpose();
    return Xl * grad_basis_[a];
  }

  // E_ε(x) and its gradient g; +∞ when a term is not finite.
  double evaluate(const VectorXd& x, VectorXd& g) {
    ++evaluations_;
    scatter(x);
    const Index na = static_cast<Index>(active_.size());
    const double theta = options_.theta;
    const double eps = eps_;
    with_threads(options_.threads, [&] {
      tbb::parallel_for(tbb::blocked_range<Index>(0, na, 1024), [&](const tbb::blocked_range<Index>& r) {
        for (Index a = r.begin(); a < r.end(); ++a) {
          const Mat J = jacobian(P_, a);
          const double det = J.determinant();
          const Mat K = cofactor(J);
          const double c1 = chi(eps, det);
          const double c3 = chi_deriv(eps, det);
          const double c2 = D == 2 ? c1 : [c1] { const double r = std::cbrt(c1); return r * r; }();
          const double f = J.squaredNorm() / c2;
          const double gg = (1.0 + det * det) / c1;
          det_[a] = det;
          energy_[a] = weight_[a] * ((1.0 - theta) * f + theta * gg);
          // d f / dJ = 2J/c2 − (2/D) f χ'/χ K,  d g / dJ = (2 det − g χ') / χ K.
          const Mat dfdJ = (2.0 / c2) * J - ((2.0 / D) * f * c3 / c1) * K;
          const Mat dgdJ = ((2.0 * det - gg * c3) / c1) * K;
          const Mat dE = weight_[a] * ((1.0 - theta) * dfdJ + theta * dgdJ);
          elem_grad_[a] = grad_basis_[a] * dE.transpose();
        }
      });
    });
    const double E = blocked_sum(energy_);
    if (!std::isfinite(E)) return kInf;
    const Index nf = static_cast<Index>(free_.size());
    g.resize(dof_start_[nf]);
    with_threads(options_.threads, [&] {
      tbb::parallel_for(tbb::blocked_range<Index>(0, nf, 2048), [&](const tbb::blocked_range<Index>& r) {
        for (Index f = r.begin(); f < r.end(); ++f) {
          Eigen::Matrix<double, 1, D> s = Eigen::Matrix<double, 1, D>::Zero();
          for (Index k = incidence_start_[f]; k < incidence_start_[f + 1]; ++k) {
            const Index code = incidence_[k];
            s += elem_grad_[code / (D + 1)].row(code % (D + 1));
          }
          const Index k0 = dof_start_[f];
          if (slide_[f] < 0) {
            for (int d = 0; d < D; ++d) g[k0 + d] = s[d];
          } else {
            // chain rule through x = c + r ŷ: dx/du = (r / |y|) (I − ŷŷᵀ) T
            Vec y;
            sliding_position(f, x, &y);
            const double ny = y.norm();
            const Vec yh = y / ny;
            const Vec gs = s.transpose();
            const Vec proj = gs - yh * yh.dot(gs);
            g.segment<D - 1>(k0) = (sphere_radius_[slide_[f]] / ny) * tangent_[f].transpose() * proj;
          }
        }
      });
    });
    if (!g.allFinite()) return kInf;
    return E;
  }

  // Σ values, summed in fixed blocks then in block order (the same result on any thread count).
  double blocked_sum(const std::vector<double>& values) const {
    const Index n = static_cast<Index>(values.size());
    const Index nb = (n + kBlock - 1) / kBlock;
    std::vector<double> partial(nb, 0.0);
    with_threads(options_.threads, [&] {
      tbb::parallel_for(tbb::blocked_range<Index>(0, nb, 1), [&](const tbb::blocked_range<Index>& r) {
        for (Index b = r.begin(); b < r.end(); ++b) {
          double s = 0;
          const Index end = std::min(n, (b + 1) * kBlock);
          for (Index i = b * kBlock; i < end; ++i) s += values[i];
          partial[b] = s;
        }
      });
    });
    double s = 0;
    for (double p : partial) s += p;
    return s;
  }

  // min det J over the active elements, at x (recomputed).
  double active_min_det(const VectorXd& x) {
    scatter(x);
    const Index na = static_cast<Index>(active_.size());
    with_threads(options_.threads, [&] {
      tbb::parallel_for(tbb::blocked_range<Index>(0, na, 1024), [&](const tbb::blocked_range<Index>& r) {
        for (Index a = r.begin(); a < r.end(); ++a) det_[a] = jacobian(P_, a).determinant();
      });
    });
    return active_min_det_cached();
  }
  // min det J over the active elements, from the last evaluation.
  double active_min_det_cached() const {
    double m = kInf;
    for (double d : det_) m = std::min(m, d);
    return m;
  }

  // Counts det J ≤ 0 over all elements of positions P (and those with every vertex fixed).
  void count_inverted(const PointsD& P, Index& inverted, double& min_det, Index* inverted_fixed) const {
    inverted = 0;
    min_det = kInf;
    Index all_fixed = 0;
    const Index m = m_user_;
    for (Index t = 0; t < m; ++t) {
      Mat Dm;
      for (int i = 0; i < D; ++i) Dm.col(i) = (P.row(E_(t, i + 1)) - P.row(E_(t, 0))).transpose();
      const double det = Dm.determinant() / ref_det_[t];
      min_det = std::min(min_det, det);
      if (!(det > 0)) {
        ++inverted;
        bool every_fixed = true;
        for (int i = 0; i <= D; ++i) every_fixed = every_fixed && fixed_[E_(t, i)];
        all_fixed += every_fixed;
      }
    }
    if (inverted_fixed) *inverted_fixed = all_fixed;
    if (m == 0) min_det = 0;
  }

  // L-BFGS from x (energy E, gradient g); returns the iterations done. x, g end at the last
  // accepted point. Weak-Wolfe line search (bisection / doubling); a non-finite energy counts as
  // a failed sufficient-decrease test, so a step can never leave the domain where E_ε is finite.
  int lbfgs(VectorXd& x, VectorXd& g, double E) {
    const int mem = std::max(1, options_.lbfgs_memory);
    const Index N = x.size();
    std::vector<VectorXd> S, Y;
    std::vector<double> rho;
    VectorXd d(N), x_new(N), g_new(N), q(N);
    std::vector<double> alpha_k(mem);
    int iter = 0, stalled = 0;
    for (; iter < options_.lbfgs_iterations; ++iter) {
      if (gradient_small(g)) break;
      // Two-loop recursion.
      q = -g;
      const int k = static_cast<int>(S.size());
      for (int i = k - 1; i >= 0; --i) {
        alpha_k[i] = rho[i] * S[i].dot(q);
        q -= alpha_k[i] * Y[i];
      }
      double step0 = 1.0;
      if (k > 0) {
        q *= S[k - 1].dot(Y[k - 1]) / Y[k - 1].squaredNorm();
      } else {
        // First step: move the most-pushed vertex by a tenth of its elements' size.
        double worst = 0;
        for (Index f = 0; f < static_cast<Index>(free_.size()); ++f)
          for (Index k = dof_start_[f]; k < dof_start_[f + 1]; ++k)
            worst = std::max(worst, std::abs(g[k]) / stiffness_[f]);
        step0 = worst > 0 ? 0.1 / worst : 1.0;
      }
      for (int i = 0; i < k; ++i) {
        const double beta = rho[i] * Y[i].dot(q);
        q += (alpha_k[i] - beta) * S[i];
      }
      d = q;
      double dg0 = d.dot(g);
      if (!(dg0 < 0)) {  // not a descent direction: restart from steepest descent
        S.clear(); Y.clear(); rho.clear();
        d = -g;
        dg0 = d.dot(g);
        if (!(dg0 < 0)) break;
      }
      // Weak Wolfe line search.
      constexpr double c1 = 1e-4, c2 = 0.9;
      double lo = 0, hi = kInf, a = step0, E_new = kInf;
      double best_a = 0, best_E = E;
      bool accepted = false;
      for (int ls = 0; ls < 60; ++ls) {
        x_new = x + a * d;
        E_new = evaluate(x_new, g_new);
        if (!std::isfinite(E_new) || E_new > E + c1 * a * dg0) {
          hi = a;
        } else {
          if (E_new < best_E) { best_E = E_new; best_a = a; }
          if (g_new.dot(d) < c2 * dg0) {
            lo = a;
          } else {
            accepted = true;
            break;
          }
        }
        a = std::isinf(hi) ? 2.0 * a : 0.5 * (lo + hi);
        if (!std::isinf(hi) && hi - lo <= 1e-16 * std::max(1.0, hi)) break;
      }
      if (!accepted) {
        if (best_a <= 0) break;  // no decrease along d: the stage is done
        x_new = x + best_a * d;
        E_new = evaluate(x_new, g_new);
        if (!std::isfinite(E_new)) break;
      }
      VectorXd s = x_new - x, y = g_new - g;
      const double sy = s.dot(y);
      const double E_old = E;
      x.swap(x_new);
      g.swap(g_new);
      E = E_new;
      if (sy > 1e-14 * s.norm() * y.norm()) {
        if (static_cast<int>(S.size()) == mem) {
          S.erase(S.begin()); Y.erase(Y.begin()); rho.erase(rho.begin());
        }
        S.push_back(std::move(s));
        Y.push_back(std::move(y));
        rho.push_back(1.0 / sy);
      }
      // Unless stop_stage_while_folded: not on a stage's first step (its length is a guess: a
      // short one lowers E little), nor while an element is folded (on a large mesh the few
      // folded elements weigh little in E; a stage stopped on E's relative decrease would
      // leave them as they are).
      // A stage whose folded elements have not unfolded after kStalledSteps steps of tiny
      // decrease stops too (ε shrinks, or the caller's next pass takes over): running it to
      // lbfgs_iterations made ring runs of armadillo cost minutes.
      const bool tiny = E_old - E <= options_.stage_tolerance * std::abs(E);
      stalled = tiny ? stalled + 1 : 0;
      const bool may_stop = options_.stop_stage_while_folded ||
                            (iter > 0 && (stalled >= kStalledSteps || active_min_det_cached() > 0));
      if (may_stop && tiny) {
        ++iter;
        break;
      }
    }
    return iter;
  }

  // Every free vertex's gradient, relative to its elements' stiffness, below the tolerance.
  bool gradient_small(const VectorXd& g) const {
    const Index nf = static_cast<Index>(free_.size());
    for (Index f = 0; f < nf; ++f)
      for (Index k = dof_start_[f]; k < dof_start_[f + 1]; ++k)
        if (std::abs(g[k]) > options_.gradient_tolerance * stiffness_[f]) return false;
    return true;
  }

  PointsD& X_;
  Elements E_;                 // the user's elements, then the order elements
  Index m_user_ = 0;           // the user's elements
  std::vector<char> fixed_;    // per vertex of P_ (the spheres' centres: fixed)
  UntangleOptions options_;

  std::vector<Index> free_, free_of_vertex_, active_;
  std::vector<Index> dof_start_;   // per free vertex: its first unknown (and one past the last)
  std::vector<int> slide_;         // per free vertex: its sphere, or −1
  std::vector<Vec> sphere_center_;
  std::vector<double> sphere_radius_;
  std::vector<Vec> base_;          // per sliding vertex: unit direction of the stage's base point
  std::vector<Tangent> tangent_;   // per sliding vertex: orthonormal tangent basis there
  std::vector<Grad> grad_basis_;
  std::vector<double> ref_det_;  // det R_t of every element
  std::vector<double> weight_, length_, stiffness_;
  std::vector<Index> incidence_start_, incidence_;
  PointsD P_;
  std::vector<double> det_, energy_;
  std::vector<Grad> elem_grad_;
  double eps_ = 1.0;
  long evaluations_ = 0;
};

template <int D, class PointsD, class Elements, class Mat>
UntangleResult untangle_impl(PointsD& X, const Elements& E, const std::vector<Mat>& reference,
                             const std::vector<char>& fixed, const std::vector<double>& weight,
                             const UntangleOptions& options, const SlidingConstraints& sliding) {
  return Untangler<D>(X, E, reference, fixed, weight, options, sliding).run();
}

// E_ε of X with every vertex free (the energy the untanglers minimize).
template <int D, class PointsD, class Elements, class Mat>
double energy_impl(const PointsD& X, const Elements& E, const std::vector<Mat>& reference,
                   const std::vector<double>& weight, double theta, double epsilon,
                   PointsD* gradient) {
  PointsD P = X;
  UntangleOptions options;
  options.theta = theta;
  const std::vector<char> fixed(X.rows(), 0);
  return Untangler<D>(P, E, reference, fixed, weight, options).energy_at(epsilon, gradient);
}

}  // namespace

double untangle_energy(const Points2& X, const Triangles& F,
                       const std::vector<Eigen::Matrix2d>& reference,
                       const std::vector<double>& weight, double theta, double epsilon,
                       Points2* gradient) {
  return energy_impl<2>(X, F, reference, weight, theta, epsilon, gradient);
}

double untangle_energy(const Points3& X, const Tetrahedra& T,
                       const std::vector<Eigen::Matrix3d>& reference,
                       const std::vector<double>& weight, double theta, double epsilon,
                       Points3* gradient) {
  return energy_impl<3>(X, T, reference, weight, theta, epsilon, gradient);
}

UntangleResult untangle_triangles(Points2& X, const Triangles& F,
                                  const std::vector<Eigen::Matrix2d>& reference,
                                  const std::vector<char>& fixed, const std::vector<double>& weight,
                                  const UntangleOptions& options,
                                  const SlidingConstraints& sliding) {
  return untangle_impl<2>(X, F, reference, fixed, weight, options, sliding);
}

UntangleResult untangle_tetrahedra(Points3& X, const Tetrahedra& T,
                                   const std::vector<Eigen::Matrix3d>& reference,
                                   const std::vector<char>& fixed, const std::vector<double>& weight,
                                   const UntangleOptions& options,
                                   const SlidingConstraints& sliding) {
  return untangle_impl<3>(X, T, reference, fixed, weight, options, sliding);
}

namespace {

// The edge matrix of the regular D-simplex of measure 1 (equilateral triangle, regular
// tetrahedron).
template <int D>
Eigen::Matrix<double, D, D> unit_regular_simplex() {
  Eigen::Matrix<double, D, D> S;
  if constexpr (D == 2) {
    S << 1.0, 0.5, 0.0, 0.5 * std::sqrt(3.0);  // edge 1: area √3/4
  } else {
    S << 1.0, 0.5, 0.5, 0.0, 0.5 * std::sqrt(3.0), std::sqrt(3.0) / 6.0, 0.0, 0.0,
        std::sqrt(2.0 / 3.0);  // edge 1: volume 1/(6√2)
  }
  return S / std::pow(S.determinant() / (D == 2 ? 2.0 : 6.0), 1.0 / D);
}

// Element t of `shape` scaled uniformly to measure target[t]; a degenerate or inverted element
// (measure ≤ 1e-12 of its longest edge to the power D) gets the regular simplex of that measure.
template <int D, class Points, class Elements>
std::vector<Eigen::Matrix<double, D, D>> scaled_references(const char* name, const char* element,
                                                           const char* elements,
                                                           const char* measure_name,
                                                           const Points& shape, const Elements& E,
                                                           const std::vector<double>& target) {
  using Mat = Eigen::Matrix<double, D, D>;
  const Index m = static_cast<Index>(E.rows());
  const double factorial = D == 2 ? 2.0 : 6.0;
  if (static_cast<Index>(target.size()) != m)
    throw InputError(std::string(name) + ": " + std::to_string(target.size()) + " target " +
                     measure_name + "s for " + std::to_string(m) + " " + elements);
  const Mat unit = unit_regular_simplex<D>();
  std::vector<Mat> R(m);
  for (Index t = 0; t < m; ++t) {
    const double A = target[t];
    if (!(A > 0) || !std::isfinite(A))
      throw InputError(std::string(name) + ": target " + measure_name + " of " + element + " " +
                       std::to_string(t) + " is not a finite number > 0");
    for (int i = 0; i <= D; ++i)
      if (E(t, i) < 0 || E(t, i) >= shape.rows())
        throw InputError(std::string(name) + ": " + element + " " + std::to_string(t) +
                         " refers to vertex " + std::to_string(E(t, i)) + " of " +
                         std::to_string(shape.rows()));
    Mat Dm;
    for (int i = 0; i < D; ++i) Dm.col(i) = (shape.row(E(t, i + 1)) - shape.row(E(t, 0))).transpose();
    const double measure = Dm.determinant() / factorial;
    double lmax = 0;
    for (int i = 0; i <= D; ++i)
      for (int j = i + 1; j <= D; ++j)
        lmax = std::max(lmax, (shape.row(E(t, i)) - shape.row(E(t, j))).norm());
    if (Dm.allFinite() && std::isfinite(measure) && measure > 1e-12 * std::pow(lmax, D))
      R[t] = std::pow(A / measure, 1.0 / D) * Dm;
    else
      R[t] = std::pow(A, 1.0 / D) * unit;
  }
  return R;
}

}  // namespace

std::vector<Eigen::Matrix2d> scaled_reference_triangles(const Points2& shape, const Triangles& F,
                                                        const std::vector<double>& target_area) {
  return scaled_references<2>("scaled_reference_triangles", "triangle", "triangles", "area", shape, F,
                              target_area);
}

std::vector<Eigen::Matrix3d> scaled_reference_tetrahedra(const Points3& shape, const Tetrahedra& T,
                                                         const std::vector<double>& target_volume) {
  return scaled_references<3>("scaled_reference_tetrahedra", "tetrahedron", "tetrahedra", "volume", shape, T,
                              target_volume);
}

}  // namespace brenier
