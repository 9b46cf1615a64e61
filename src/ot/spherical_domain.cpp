// Spherical source measures: uniform on S², or a per-triangle density on a spherical mesh.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "brenier/ot/spherical_domain.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "brenier/core/error.h"
#include "ot_common.h"

namespace brenier {
namespace {

void neumaier_add(double& s, double& c, double v) {
  const double t = s + v;
  c += std::abs(s) >= std::abs(v) ? (s - t) + v : (v - t) + s;
  s = t;
}

/// μ = Σ density_t · area_t (compensated); InputError on a negative or non-finite density or
/// a zero total.
double checked_measure(const VectorXd& density, const VectorXd& area, const std::string& what) {
  double meas = 0, meas_c = 0;
  for (Index t = 0; t < density.size(); ++t) {
    const double rho = density[t];
    if (!(rho >= 0) || !std::isfinite(rho))
      throw InputError(what + "triangle " + std::to_string(t) + " has an invalid density " +
                       std::to_string(rho));
    neumaier_add(meas, meas_c, rho * area[t]);
  }
  const double measure = meas + meas_c;
  if (!(measure > 0)) throw InputError(what + "total measure is zero");
  return measure;
}

}  // namespace

SphericalDomain SphericalDomain::uniform() {
  SphericalDomain d;
  d.kind_ = Kind::Uniform;
  d.measure_ = 4 * M_PI;
  return d;
}

SphericalDomain SphericalDomain::triangulated(const Points3& V, const Triangles& F,
                                              const VectorXd& density) {
  const std::string what = "spherical triangulation: ";
  const Index nv = V.rows(), m = F.rows();
  if (m < 4) throw InputError(what + "needs at least 4 triangles, got " + std::to_string(m));
  if (density.size() != 0 && density.size() != m)
    throw InputError(what + std::to_string(density.size()) + " density values for " +
                     std::to_string(m) + " triangles");
  SphericalDomain d;
  d.kind_ = Kind::Triangulated;
  d.V_.resize(nv, 3);
  for (Index i = 0; i < nv; ++i) {
    const double r = V.row(i).norm();
    if (!std::isfinite(r) || !(std::abs(r - 1) <= 1e-6))
      throw InputError(what + "vertex " + std::to_string(i) +
                       " is not on the unit sphere (|v| = " + std::to_string(r) + ")");
    d.V_.row(i) = V.row(i) / r;
  }
  d.F_ = F;
  d.density_ = density.size() ? density : VectorXd::Ones(m);
  // Orientation: all triangles the same way (outward normals after a global flip).
  Index positive = 0, negative = 0;
  for (Index t = 0; t < m; ++t) {
    for (int k = 0; k < 3; ++k)
      if (F(t, k) < 0 || F(t, k) >= nv)
        throw InputError(what + "triangle " + std::to_string(t) + " has an invalid vertex index " +
                         std::to_string(F(t, k)));
    const Vector3d a = d.V_.row(F(t, 0)), b = d.V_.row(F(t, 1)), c = d.V_.row(F(t, 2));
    const double det = a.dot((b - a).cross(c - a));
    if (det > 0) ++positive;
    else if (det < 0) ++negative;
    else throw InputError(what + "triangle " + std::to_string(t) + " is degenerate");
  }
  if (positive && negative)
    throw InputError(what + std::to_string(std::min(positive, negative)) +
                     " triangles are oriented against the others (folds or overlaps)");
  if (negative) d.F_.col(1).swap(d.F_.col(2));
  // Adjacency: each directed edge once, its reverse once.
  std::vector<std::pair<std::pair<Index, Index>, Index>> edges;  // ((a, b), 3t + k)
  edges.reserve(3 * m);
  for (Index t = 0; t < m; ++t)
    for (int k = 0; k < 3; ++k) edges.push_back({{d.F_(t, k), d.F_(t, (k + 1) % 3)}, 3 * t + k});
  std::sort(edges.begin(), edges.end());
  for (std::size_t e = 1; e < edges.size(); ++e)
    if (edges[e].first == edges[e - 1].first)
      throw InputError(what + "edge " + std::to_string(edges[e].first.first) + "-" +
                       std::to_string(edges[e].first.second) +
                       " is used twice in the same direction (not a manifold tiling)");
  d.adjacent_.resize(m, 3);
  for (const auto& [ab, slot] : edges) {
    const std::pair<Index, Index> ba{ab.second, ab.first};
    const auto it = std::lower_bound(edges.begin(), edges.end(),
                                     std::make_pair(ba, Index(-1)));
    if (it == edges.end() || it->first != ba)
      throw InputError(what + "edge " + std::to_string(ab.first) + "-" +
                       std::to_string(ab.second) + " has one triangle only (not closed)");
    d.adjacent_(slot / 3, static_cast<int>(slot % 3)) = it->second / 3;
  }
  // Areas, measure (compensated sums), edge normals.
  d.area_.resize(m);
  d.edge_normal_.resize(3 * m, 3);
  double total = 0, total_c = 0;
  for (Index t = 0; t < m; ++t) {
    const Vector3d p[3] = {d.V_.row(d.F_(t, 0)), d.V_.row(d.F_(t, 1)), d.V_.row(d.F_(t, 2))};
    const double A = detail::signed_spherical_triangle_area(p[0], p[1], p[2]);
    d.area_[t] = A;
    neumaier_add(total, total_c, A);
    for (int k = 0; k < 3; ++k)
      d.edge_normal_.row(3 * t + k) = p[k].cross(p[(k + 1) % 3] - p[k]).normalized().transpose();
  }
  total += total_c;
  if (!(std::abs(total - 4 * M_PI) <= 1e-9 * 4 * M_PI))
    throw InputError(what + "the spherical triangles cover " + std::to_string(total) +
                     ", not 4π (overlapping or missing triangles)");
  d.measure_ = checked_measure(d.density_, d.area_, what);
  return d;
}

SphericalDomain SphericalDomain::with_density(const VectorXd& density) const {
  const std::string what = "spherical triangulation: ";
  if (kind_ != Kind::Triangulated || density.size() != F_.rows())
    throw InputError(what + std::to_string(density.size()) + " density values for " +
                     std::to_string(F_.rows()) + " triangles");
  SphericalDomain d = *this;
  d.density_ = density;
  d.measure_ = checked_measure(density, area_, what);
  return d;
}

Index SphericalDomain::locate(const Vector3d& x, Index start) const {
  const Index m = F_.rows();
  if (m == 0) return -1;
  Index t = start >= 0 && start < m ? start : 0;
  const Index max_steps = 64 + 8 * static_cast<Index>(std::sqrt(static_cast<double>(m)));
  for (Index step = 0; step < max_steps; ++step) {
    int worst = -1;
    double most = 0;
    for (int k = 0; k < 3; ++k) {
      const double s = edge_normal_.row(3 * t + k).dot(x.transpose());
      if (s < most) {
        most = s;
        worst = k;
      }
    }
    if (worst < 0) return t;
    t = adjacent_(t, worst);
  }
  // The walk did not end (a badly shaped mesh): the triangle with the least violation.
  Index best = 0;
  double best_s = -INFINITY;
  for (Index u = 0; u < m; ++u) {
    double s = INFINITY;
    for (int k = 0; k < 3; ++k) s = std::min(s, edge_normal_.row(3 * u + k).dot(x.transpose()));
    if (s > best_s) {
      best_s = s;
      best = u;
    }
  }
  return best;
}

void subdivided_octahedron(int levels, Points3& V, Triangles& F) {
  std::vector<Vector3d> v{{1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  std::vector<std::array<int, 3>> f;
  for (int k = 0; k < 4; ++k) {
    f.push_back({k, (k + 1) % 4, 4});
    f.push_back({(k + 1) % 4, k, 5});
  }
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return mid[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<std::array<int, 3>> g;
    g.reserve(4 * f.size());
    for (const auto& t : f) {
      const int ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
      g.push_back({t[0], ab, ca});
      g.push_back({ab, t[1], bc});
      g.push_back({ca, bc, t[2]});
      g.push_back({ab, bc, ca});
    }
    f.swap(g);
  }
  V.resize(static_cast<Index>(v.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i) V.row(static_cast<Index>(i)) = v[i].transpose();
  F.resize(static_cast<Index>(f.size()), 3);
  for (std::size_t t = 0; t < f.size(); ++t)
    F.row(static_cast<Index>(t)) << f[t][0], f[t][1], f[t][2];
}

}  // namespace brenier
