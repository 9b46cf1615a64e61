// Power cells clipped to planar domains: exact integrals (disk arcs in closed form), facet
// measures for the OT Hessian, TBB-parallel over cells or domain triangles.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "brenier/ot/power_cells.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>

#include "brenier/core/error.h"
#include "ot_common.h"

namespace brenier {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

inline double cross(const Vector2d& a, const Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

/// A polygon vertex and the tag of the edge that starts at it: a facet slot (≥ 0, index into
/// PowerDiagram2::neighbors) or −1 for the domain boundary.
struct PVertex {
  Vector2d p;
  Index tag;
};
using Poly = std::vector<PVertex>;

/// Sutherland–Hodgman: keeps {u : ⟨u, d⟩ ≤ b}; the new edge gets `tag`.
void clip_half_plane(const Poly& in, Poly& out, const Vector2d& d, double b, Index tag) {
  out.clear();
  const std::size_t m = in.size();
  if (m == 0) return;
  double sa = in[m - 1].p.dot(d) - b;
  for (std::size_t k = 0; k < m; ++k) {
    const PVertex& A = in[(k + m - 1) % m];
    const PVertex& B = in[k];
    const double sb = B.p.dot(d) - b;
    // edge A -> B with tag A.tag
    if (sa <= 0) {
      if (sb > 0) {
        const double t = sa / (sa - sb);
        out.push_back({A.p + t * (B.p - A.p), tag});
      }
    } else if (sb <= 0) {
      const double t = sa / (sa - sb);
      out.push_back({A.p + t * (B.p - A.p), A.tag});
    }
    if (sb <= 0) out.push_back(B);
    sa = sb;
  }
  // out is built with each vertex carrying the tag of its outgoing edge only if the
  // vertex order is consistent; the loop above emits, for edge A->B: [entry/exit point], B.
  // B's tag is its original outgoing tag, the exit point carries the clip tag and the entry
  // point the tag of the edge it lies on. Degenerate outputs (fewer than 3 vertices) vanish.
  if (out.size() < 3) out.clear();
}

/// Integrals of a polygon (coordinates relative to a reference point o) :
/// area, first moment ∫u, second moment ∫|u|².
struct Moments {
  double area = 0;
  Vector2d first = Vector2d::Zero();
  double second = 0;
  void add_triangle(const Vector2d& p, const Vector2d& q) {  // signed triangle (0, p, q)
    const double c = cross(p, q);
    area += c / 2;
    first += c * (p + q) / 6;
    second += c * (p.squaredNorm() + p.dot(q) + q.squaredNorm()) / 12;
  }
};

/// Scratch buffers of one thread.
struct Scratch {
  Poly a, b;
  std::vector<int> stamp;  // triangulated domains: last triangle that visited each cell
  std::vector<Index> queue;
};

/// Clips `poly` (local coordinates, relative to site i) by all half-planes of i's neighbours.
/// lo: the low-order parts of the weights (null = zero).
void clip_cell(const PowerDiagram2& D, const Points2& y, const VectorXd& w, const double* lo,
               Index i, Scratch& s) {
  const Vector2d yi = y.row(i);
  for (Index k = D.offsets[i]; k < D.offsets[i + 1] && !s.a.empty(); ++k) {
    const Index j = D.neighbors[k];
    const Vector2d d = y.row(j).transpose() - yi;
    const double dw = lo ? (w[i] - w[j]) + (lo[i] - lo[j]) : w[i] - w[j];
    const double b = 0.5 * (d.squaredNorm() + dw);
    clip_half_plane(s.a, s.b, d, b, k);
    std::swap(s.a, s.b);
  }
}

struct CellOut {
  double mass = 0;
  Vector2d first = Vector2d::Zero();  // ∫ (x − y_i) dμ
  double second = 0;                  // ∫ |x − y_i|² dμ
};

/// Polygon (relative to y_i) with uniform density rho: integrals and facet lengths.
void integrate_polygon(const Poly& P, double rho, CellOut& out, double* facet_side) {
  Moments m;
  const std::size_t n = P.size();
  for (std::size_t k = 0; k < n; ++k) {
    const PVertex& A = P[k];
    const Vector2d& q = P[(k + 1) % n].p;
    m.add_triangle(A.p, q);
    if (A.tag >= 0) facet_side[A.tag] += rho * (q - A.p).norm();
  }
  out.mass = rho * m.area;
  out.first = rho * m.first;
  out.second = rho * m.second;
}

/// Polygon P (coordinates relative to y_i, convex, counter-clockwise) intersected with the
/// disk (c, r), exactly: fan of signed triangles from the centre for the polygon edges inside
/// the disk, circular sectors for the arcs between each exit of the boundary and the next
/// entry (Green's formula). Tags of edges give the facet lengths inside the disk.
void integrate_polygon_disk(const Poly& P, const Vector2d& yi, const Vector2d& c, double r,
                            double rho, CellOut& out, double* facet_side,
                            std::vector<Vector2d>* drawing, double arc_step) {
  const std::size_t n = P.size();
  const Vector2d shift = (yi - c) / r;  // unit-disk coordinates z = (x − c)/r
  struct Event {
    bool exit;
    Vector2d z;
  };
  Moments m;
  Event ev[64];
  std::vector<Event> ev_big;
  std::size_t nev = 0;
  bool any_inside = false;
  auto push_event = [&](bool exit, const Vector2d& z) {
    if (nev < 64) ev[nev] = {exit, z};
    else {
      if (ev_big.empty()) ev_big.assign(ev, ev + 64);
      ev_big.push_back({exit, z});
    }
    ++nev;
  };
  for (std::size_t k = 0; k < n; ++k) {
    const Vector2d a = P[k].p / r + shift;
    const Vector2d bb = P[(k + 1) % n].p / r + shift;
    const Vector2d e = bb - a;
    const double ee = e.squaredNorm();
    if (!(ee > 0)) continue;
    const double ae = a.dot(e), aa1 = a.squaredNorm() - 1;
    const double disc = ae * ae - ee * aa1;
    if (!(disc > 0)) continue;
    const double sq = std::sqrt(disc);
    const double q = -(ae + (ae >= 0 ? sq : -sq));
    double t0, t1;
    if (q != 0) {
      t0 = q / ee;
      t1 = aa1 / q;
    } else {
      t0 = t1 = 0;
    }
    if (t0 > t1) std::swap(t0, t1);
    const double lo = std::max(t0, 0.0), hi = std::min(t1, 1.0);
    if (!(lo < hi)) continue;
    any_inside = true;
    const Vector2d p = a + lo * e, qq = a + hi * e;
    m.add_triangle(p, qq);
    if (P[k].tag >= 0) facet_side[P[k].tag] += rho * r * (hi - lo) * std::sqrt(ee);
    if (lo > 0) push_event(false, p);
    if (hi < 1) push_event(true, qq);
  }
  const Event* E = nev <= 64 ? ev : ev_big.data();
  double arcs = 0;  // total arc angle
  if (nev == 0) {
    if (!any_inside) {
      // No crossing and no edge inside: the disk is inside the polygon or disjoint from it.
      bool origin_inside = true;
      for (std::size_t k = 0; k < n && origin_inside; ++k) {
        const Vector2d a = P[k].p / r + shift, bb = P[(k + 1) % n].p / r + shift;
        if (cross(bb - a, -a) < 0) origin_inside = false;
      }
      if (origin_inside) {
        m.area += M_PI;
        m.second += M_PI / 2;
        arcs = 2 * M_PI;
      }
    }
  } else {
    std::size_t first_exit = nev;
    for (std::size_t k = 0; k < nev; ++k)
      if (E[k].exit) {
        first_exit = k;
        break;
      }
    if (first_exit < nev) {
      const Event* pending = nullptr;
      for (std::size_t s = 0; s < nev; ++s) {
        const Event& x = E[(first_exit + s) % nev];
        if (x.exit) {
          pending = &x;
        } else if (pending) {
          const Vector2d ua = pending->z.normalized(), ub = x.z.normalized();
          double delta = std::atan2(cross(ua, ub), ua.dot(ub));
          if (delta < 0) delta = delta > -1e-9 ? 0.0 : delta + 2 * M_PI;
          m.area += delta / 2;
          m.first += Vector2d(ub.y() - ua.y(), ua.x() - ub.x()) / 3;
          m.second += delta / 4;
          arcs += delta;
          pending = nullptr;
        }
      }
    }
  }
  // Back to x coordinates, moments relative to the centre, then relative to y_i.
  const double A = r * r * m.area;
  const Vector2d Mc = r * r * r * m.first;
  const double Sc = r * r * r * r * m.second;
  const Vector2d e = c - yi;
  out.mass = rho * A;
  out.first = rho * (Mc + e * A);
  out.second = rho * (Sc + 2 * e.dot(Mc) + e.squaredNorm() * A);

  if (drawing) {
    drawing->clear();
    if (arcs == 0 && !any_inside) return;
    // For drawing only: clip by a fine regular polygon circumscribed to the disk.
    Poly a = P, b;
    const int sides = std::max(16, static_cast<int>(std::ceil(2 * M_PI / arc_step)));
    for (int k = 0; k < sides && !a.empty(); ++k) {
      const double t = 2 * M_PI * k / sides;
      const Vector2d nrm(std::cos(t), std::sin(t));
      // {x : ⟨x − c, nrm⟩ ≤ r} in local coordinates u = x − y_i
      clip_half_plane(a, b, nrm, r + nrm.dot(c - yi), -1);
      std::swap(a, b);
    }
    for (const auto& v : a) drawing->push_back(v.p + yi);
  }
}

void fill_square(Poly& poly, const Vector2d& lo, const Vector2d& hi, const Vector2d& yi) {
  poly.clear();
  poly.push_back({Vector2d(lo.x(), lo.y()) - yi, -1});
  poly.push_back({Vector2d(hi.x(), lo.y()) - yi, -1});
  poly.push_back({Vector2d(hi.x(), hi.y()) - yi, -1});
  poly.push_back({Vector2d(lo.x(), hi.y()) - yi, -1});
}

inline void atomic_add(double& target, double v) {
  std::atomic_ref<double>(target).fetch_add(v, std::memory_order_relaxed);
}

}  // namespace

PowerCells compute_power_cells(const PlanarDomain& domain, const Points2& y, const VectorXd& w,
                               const PowerCellOptions& options) {
  return compute_power_cells(domain, y, w, VectorXd(), options);
}

PowerCells compute_power_cells(const PlanarDomain& domain, const Points2& y, const VectorXd& w,
                               const VectorXd& w_low, const PowerCellOptions& options) {
  const Index n = y.rows();
  if (w.size() != n || (w_low.size() != 0 && w_low.size() != n))
    throw InputError("compute_power_cells: " + std::to_string(w.size()) + " weights (" +
                     std::to_string(w_low.size()) + " low parts) for " + std::to_string(n) +
                     " sites");
  const double* wlo = w_low.size() == n ? w_low.data() : nullptr;
  PowerCells R;
  R.diagram = PowerDiagram2::build(y, w, options.sites_spatially_sorted, options.stop_if_hidden);
  R.diagram_seconds = R.diagram.seconds;
  const auto t0 = Clock::now();
  const PowerDiagram2& D = R.diagram;
  R.mass = VectorXd::Zero(n);
  R.cost = VectorXd::Zero(n);
  if (options.stop_if_hidden) {
    const Index hidden = D.num_hidden();
    if (hidden > 0) {
      R.empty_cells = hidden;
      R.centroid = Points2::Constant(n, 2, std::numeric_limits<double>::quiet_NaN());
      R.facet.assign(D.neighbors.size(), 0.0);
      R.coupling.assign(D.neighbors.size(), 0.0);
      R.integration_seconds = seconds_since(t0);
      return R;
    }
  }
  Points2 first = Points2::Zero(n, 2);
  std::vector<double> side(D.neighbors.size(), 0.0);
  if (options.keep_polygons) R.polygons.assign(n, {});

  tbb::enumerable_thread_specific<Scratch> scratch;
  const auto kind = domain.kind();
  if (kind == PlanarDomain::Kind::Disk || kind == PlanarDomain::Kind::ConvexPolygon) {
    const double rho = domain.uniform_density();
    const Vector2d c = domain.center();
    const double r = domain.radius();
    // Start polygon for the disk: a square 10 % larger than the disk (no tangencies).
    const Vector2d lo = c - Vector2d(1.1 * r, 1.1 * r), hi = c + Vector2d(1.1 * r, 1.1 * r);
    const Points2& PV = domain.vertices();
    tbb::parallel_for(tbb::blocked_range<Index>(0, n, 256), [&](const auto& range) {
      Scratch& s = scratch.local();
      for (Index i = range.begin(); i != range.end(); ++i) {
        if (D.hidden[i]) continue;
        const Vector2d yi = y.row(i);
        if (kind == PlanarDomain::Kind::Disk) {
          fill_square(s.a, lo, hi, yi);
        } else {
          s.a.clear();
          for (Index k = 0; k < PV.rows(); ++k) s.a.push_back({PV.row(k).transpose() - yi, -1});
        }
        clip_cell(D, y, w, wlo, i, s);
        if (s.a.empty()) continue;
        CellOut out;
        if (kind == PlanarDomain::Kind::Disk) {
          integrate_polygon_disk(s.a, yi, c, r, rho, out, side.data(),
                                 options.keep_polygons ? &R.polygons[i] : nullptr,
                                 options.arc_step);
        } else {
          integrate_polygon(s.a, rho, out, side.data());
          if (options.keep_polygons)
            for (const auto& v : s.a) R.polygons[i].push_back(v.p + yi);
        }
        R.mass[i] = out.mass;
        first.row(i) = out.first.transpose();
        R.cost[i] = out.second;
      }
    });
  } else {
    const Points2& V = domain.vertices();
    const Triangles& F = domain.triangles();
    const VectorXd& rho = domain.triangle_density();
    const Index m = F.rows();
    tbb::parallel_for(tbb::blocked_range<Index>(0, m, 64), [&](const auto& range) {
      Scratch& s = scratch.local();
      if (s.stamp.size() != static_cast<std::size_t>(n)) s.stamp.assign(n, -1);
      Index hint = -1;
      for (Index f = range.begin(); f != range.end(); ++f) {
        if (!(rho[f] > 0)) continue;
        const Vector2d A = V.row(F(f, 0)), B = V.row(F(f, 1)), C = V.row(F(f, 2));
        if (!(cross(B - A, C - A) > 0)) continue;
        hint = D.locate(y, w, (A + B + C) / 3, hint);
        if (hint < 0) break;
        s.queue.clear();
        s.queue.push_back(hint);
        s.stamp[hint] = f;
        for (std::size_t qi = 0; qi < s.queue.size(); ++qi) {
          const Index i = s.queue[qi];
          const Vector2d yi = y.row(i);
          s.a.clear();
          s.a.push_back({A - yi, -1});
          s.a.push_back({B - yi, -1});
          s.a.push_back({C - yi, -1});
          clip_cell(D, y, w, wlo, i, s);
          if (s.a.empty()) continue;
          Moments mo;
          const std::size_t np = s.a.size();
          for (std::size_t k = 0; k < np; ++k) {
            const PVertex& P = s.a[k];
            const Vector2d& q = s.a[(k + 1) % np].p;
            mo.add_triangle(P.p, q);
            if (P.tag >= 0) {
              const double len = (q - P.p).norm();
              if (len > 0) {
                atomic_add(side[P.tag], rho[f] * len);
                const Index j = D.neighbors[P.tag];
                if (s.stamp[j] != f) {
                  s.stamp[j] = f;
                  s.queue.push_back(j);
                }
              }
            }
          }
          atomic_add(R.mass[i], rho[f] * mo.area);
          atomic_add(first(i, 0), rho[f] * mo.first.x());
          atomic_add(first(i, 1), rho[f] * mo.first.y());
          atomic_add(R.cost[i], rho[f] * mo.second);
        }
      }
    });
    if (options.keep_polygons) {
      // For drawing: each cell clipped to the domain's bounding box (holes are not cut out).
      tbb::parallel_for(tbb::blocked_range<Index>(0, n, 256), [&](const auto& range) {
        Scratch& s = scratch.local();
        for (Index i = range.begin(); i != range.end(); ++i) {
          if (D.hidden[i] || !(R.mass[i] > 0)) continue;
          const Vector2d yi = y.row(i);
          fill_square(s.a, domain.box_min(), domain.box_max(), yi);
          clip_cell(D, y, w, wlo, i, s);
          for (const auto& v : s.a) R.polygons[i].push_back(v.p + yi);
        }
      });
    }
  }

  // Centroids, empty cells, symmetric facets.
  R.centroid.resize(n, 2);
  R.empty_cells = 0;
  for (Index i = 0; i < n; ++i) {
    if (R.mass[i] > 0) {
      R.centroid.row(i) = y.row(i) + first.row(i) / R.mass[i];
    } else {
      R.centroid.row(i).setConstant(std::numeric_limits<double>::quiet_NaN());
      ++R.empty_cells;
    }
  }
  R.facet = detail::symmetric_means(D.offsets, D.neighbors, side);
  R.coupling.assign(D.neighbors.size(), 0.0);
  tbb::parallel_for(tbb::blocked_range<Index>(0, n, 1024), [&](const auto& range) {
    for (Index i = range.begin(); i != range.end(); ++i)
      for (Index k = D.offsets[i]; k < D.offsets[i + 1]; ++k)
        R.coupling[k] = R.facet[k] / (2 * (y.row(i) - y.row(D.neighbors[k])).norm());
  });
  R.integration_seconds = seconds_since(t0);
  return R;
}

}  // namespace brenier
