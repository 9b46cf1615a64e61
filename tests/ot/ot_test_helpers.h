// Test helpers for brenier::ot: generated domains (planar grids, subdivided octahedra on S²)
// and brute-force quadrature of power cells.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <functional>
#include <map>
#include <random>
#include <vector>

#include "brenier/core/types.h"
#include "brenier/ot/spherical_domain.h"
#include "brenier/ot/planar_domain.h"

namespace brenier::test {

/// Spherical triangulation: the subdivided octahedron of spherical_domain.h (8·4^levels
/// triangles, outward, the equator made of edges).
inline void octasphere(int levels, Points3& V, Triangles& F) { subdivided_octahedron(levels, V, F); }

/// Density `north` on the triangles of z > 0, `south` on the others.
inline VectorXd hemisphere_density(const Points3& V, const Triangles& F, double north, double south) {
  VectorXd rho(F.rows());
  for (Index t = 0; t < F.rows(); ++t) {
    const double z = V(F(t, 0), 2) + V(F(t, 1), 2) + V(F(t, 2), 2);
    rho[t] = z > 0 ? north : south;
  }
  return rho;
}

/// [0,1]² split into k×k squares, two triangles each; squares for which `keep(ix, iy)` is
/// false are left out (holes, notches). Density of triangle (ix, iy, t) from `rho`.
inline PlanarDomain grid_domain(int k, const std::function<bool(int, int)>& keep,
                                const std::function<double(int, int, int)>& rho) {
  Points2 V((k + 1) * (k + 1), 2);
  for (int j = 0; j <= k; ++j)
    for (int i = 0; i <= k; ++i) V.row(j * (k + 1) + i) << double(i) / k, double(j) / k;
  std::vector<std::array<int, 3>> tris;
  std::vector<double> dens;
  for (int j = 0; j < k; ++j)
    for (int i = 0; i < k; ++i) {
      if (!keep(i, j)) continue;
      const int a = j * (k + 1) + i, b = a + 1, c = a + k + 2, d = a + k + 1;
      tris.push_back({a, b, c});
      dens.push_back(rho(i, j, 0));
      tris.push_back({a, c, d});
      dens.push_back(rho(i, j, 1));
    }
  Triangles F(tris.size(), 3);
  VectorXd D(tris.size());
  for (std::size_t t = 0; t < tris.size(); ++t) {
    F.row(t) << tris[t][0], tris[t][1], tris[t][2];
    D[t] = dens[t];
  }
  return PlanarDomain::triangulated(V, F, D);
}

/// Density of grid_domain at x (0 outside): the triangle containing x is found analytically.
inline double grid_density(int k, const std::function<bool(int, int)>& keep,
                           const std::function<double(int, int, int)>& rho, const Vector2d& x) {
  if (x.x() < 0 || x.x() >= 1 || x.y() < 0 || x.y() >= 1) return 0;
  const int i = std::min(k - 1, int(x.x() * k)), j = std::min(k - 1, int(x.y() * k));
  if (!keep(i, j)) return 0;
  const double u = x.x() * k - i, v = x.y() * k - j;
  return rho(i, j, u >= v ? 0 : 1);
}

/// Midpoint-rule quadrature of the cells on a g×g grid over [lo, hi]²: mass and first
/// moment of each cell, assigning each sample to its smallest power distance.
struct GridCells {
  VectorXd mass;
  Points2 first;
  double total = 0;
};

inline GridCells grid_cells(const Points2& y, const VectorXd& w, const Vector2d& lo,
                            const Vector2d& hi, int g,
                            const std::function<double(const Vector2d&)>& density) {
  const Index n = y.rows();
  GridCells G;
  G.mass = VectorXd::Zero(n);
  G.first = Points2::Zero(n, 2);
  const double hx = (hi.x() - lo.x()) / g, hy = (hi.y() - lo.y()) / g;
  for (int a = 0; a < g; ++a)
    for (int b = 0; b < g; ++b) {
      const Vector2d x(lo.x() + (a + 0.5) * hx, lo.y() + (b + 0.5) * hy);
      const double rho = density(x);
      if (rho == 0) continue;
      Index best = 0;
      double pb = INFINITY;
      for (Index i = 0; i < n; ++i) {
        const double p = (x - y.row(i).transpose()).squaredNorm() - w[i];
        if (p < pb) {
          pb = p;
          best = i;
        }
      }
      const double m = rho * hx * hy;
      G.mass[best] += m;
      G.first.row(best) += m * x.transpose();
      G.total += m;
    }
  return G;
}

/// n points uniform on the unit sphere (normalized Gaussian vectors).
inline Points3 random_on_sphere(int n, std::mt19937& rng) {
  std::normal_distribution<double> N(0, 1);
  Points3 P(n, 3);
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d v(N(rng), N(rng), N(rng));
    P.row(i) = v.normalized().transpose();
  }
  return P;
}

inline Points2 random_points(int n, std::mt19937& rng, double lo, double hi) {
  std::uniform_real_distribution<double> U(lo, hi);
  Points2 P(n, 2);
  for (int i = 0; i < n; ++i) P.row(i) << U(rng), U(rng);
  return P;
}

inline Points2 random_in_disk(int n, std::mt19937& rng, double radius = 1.0) {
  std::uniform_real_distribution<double> U(-1, 1);
  Points2 P(n, 2);
  for (int i = 0; i < n;) {
    const Vector2d p(U(rng), U(rng));
    if (p.squaredNorm() < 1) P.row(i++) = radius * p.transpose();
  }
  return P;
}

/// n targets uniform in the unit disk with the benchmark's non-uniform masses
/// (1 + 5|y|²) · U(0.5, 1.5), drawn point then mass.
inline void nonuniform_disk_targets(int n, std::mt19937& rng, Points2& y, VectorXd& nu) {
  std::uniform_real_distribution<double> U(-1, 1), U01(0, 1);
  y.resize(n, 2);
  nu.resize(n);
  for (int i = 0; i < n;) {
    const Vector2d p(U(rng), U(rng));
    if (p.squaredNorm() >= 1) continue;
    y.row(i) = p.transpose();
    nu[i] = (1 + 5 * p.squaredNorm()) * (0.5 + U01(rng));
    ++i;
  }
}

/// The Newton matrix of the power cells cells_of(w) (H_ij = −coupling_ij, H_ii = Σ_j
/// coupling_ij) as a dense matrix, and the largest gap between its columns and central
/// differences (step h) of the cell masses: an independent check of the exact Hessian.
struct HessianCheck {
  Eigen::MatrixXd H;
  double worst = 0;
};
template <class CellsOf>
HessianCheck hessian_vs_differences(CellsOf&& cells_of, const VectorXd& w, double h = 1e-6) {
  const Index n = w.size();
  const auto C = cells_of(w);
  HessianCheck R{Eigen::MatrixXd::Zero(n, n), 0.0};
  for (Index i = 0; i < n; ++i)
    for (Index k = C.diagram.offsets[i]; k < C.diagram.offsets[i + 1]; ++k) {
      R.H(i, C.diagram.neighbors[k]) = -C.coupling[k];
      R.H(i, i) += C.coupling[k];
    }
  for (Index j = 0; j < n; ++j) {
    VectorXd wp = w, wm = w;
    wp[j] += h;
    wm[j] -= h;
    const VectorXd fd = (cells_of(wp).mass - cells_of(wm).mass) / (2 * h);
    R.worst = std::max(R.worst, (fd - R.H.col(j)).cwiseAbs().maxCoeff());
  }
  return R;
}

}  // namespace brenier::test
