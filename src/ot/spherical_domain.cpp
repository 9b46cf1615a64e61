// Spherical source measures: uniform on S², or a per-triangle density on a spherical mesh.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "brenier/ot/spherical_domain.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "brenier/core/error.h"
#include "ot_common.h"

namespace brenier {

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
    const double rho = d.density_[t];
    if (!(rho >= 0) || !std::isfinite(rho))
      throw InputError(what + "triangle " + std::to_string(t) + " has an invalid density " +
                       std::to_string(rho));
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
  double total = 0, total_c = 0, meas = 0, meas_c = 0;
  auto add = [](double& s, double& c, double v) {  // Neumaier
    const double t = s + v;
    c += std::abs(s) >= std::abs(v) ? (s - t) + v : (v - t) + s;
    s = t;
  };
  for (Index t = 0; t < m; ++t) {
    const Vector3d p[3] = {d.V_.row(d.F_(t, 0)), d.V_.row(d.F_(t, 1)), d.V_.row(d.F_(t, 2))};
    const double A = detail::signed_spherical_triangle_area(p[0], p[1], p[2]);
    d.area_[t] = A;
    add(total, total_c, A);
    add(meas, meas_c, d.density_[t] * A);
    for (int k = 0; k < 3; ++k)
      d.edge_normal_.row(3 * t + k) = p[k].cross(p[(k + 1) % 3] - p[k]).normalized().transpose();
  }
  total += total_c;
  if (!(std::abs(total - 4 * M_PI) <= 1e-9 * 4 * M_PI))
    throw InputError(what + "the spherical triangles cover " + std::to_string(total) +
                     ", not 4π (overlapping or missing triangles)");
  d.measure_ = meas + meas_c;
  if (!(d.measure_ > 0)) throw InputError(what + "total measure is zero");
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

}  // namespace brenier
