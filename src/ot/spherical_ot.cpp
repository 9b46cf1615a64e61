// Spherical Laguerre cells (3D power cells restricted to S²) and damped Newton on them.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "brenier/ot/spherical_ot.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Regular_triangulation_3.h>
#include <CGAL/Regular_triangulation_cell_base_3.h>
#include <CGAL/Regular_triangulation_vertex_base_3.h>
#include <CGAL/Triangulation_data_structure_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>

#include "damped_newton.h"
#include "ot_common.h"

namespace brenier {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb0 = CGAL::Regular_triangulation_vertex_base_3<K>;
using Vb = CGAL::Triangulation_vertex_base_with_info_3<Index, K, Vb0>;
using Cb = CGAL::Regular_triangulation_cell_base_3<K>;
using Tds = CGAL::Triangulation_data_structure_3<Vb, Cb>;
using Rt3 = CGAL::Regular_triangulation_3<K, Tds>;
using WPoint3 = K::Weighted_point_3;

using detail::Clock;
using detail::seconds_since;
using Eigen::Vector3d;

constexpr double kTwoPi = 2 * M_PI;
/// Margin of the auxiliary origin point's weight above max w − 1 (see the header).
constexpr double kOriginMargin = 0.25;
constexpr Index kOriginTag = -1, kTriangleTag = -2;

/// Regular triangulation of the weighted targets plus the origin (index n). With
/// stop_if_hidden, a triangulation that hides a target comes back with `hidden` filled and
/// no neighbour lists (a Newton trial that will be rejected needs no more).
PowerDiagram2 build_sphere_diagram(const Points3& y, const VectorXd& w, double origin_weight,
                                   bool stop_if_hidden) {
  const auto t0 = Clock::now();
  const Index n = y.rows();
  PowerDiagram2 d;
  d.num_sites = n;
  d.hidden.assign(n, 1);
  d.offsets.assign(n + 1, 0);
  std::vector<std::pair<WPoint3, Index>> pts;
  pts.reserve(n + 1);
  for (Index i = 0; i < n; ++i)
    pts.emplace_back(WPoint3(K::Point_3(y(i, 0), y(i, 1), y(i, 2)), w[i]), i);
  pts.emplace_back(WPoint3(K::Point_3(0, 0, 0), origin_weight), n);
  Rt3 rt;
  rt.insert(pts.begin(), pts.end());
  Index visible = 0;
  for (auto v = rt.finite_vertices_begin(); v != rt.finite_vertices_end(); ++v)
    if (v->info() < n) {
      d.hidden[v->info()] = 0;
      ++visible;
    }
  if (stop_if_hidden && visible < n) {
    d.seconds = seconds_since(t0);
    return d;
  }
  std::vector<std::pair<Index, Index>> edges;
  edges.reserve(16 * n);
  for (auto e = rt.finite_edges_begin(); e != rt.finite_edges_end(); ++e) {
    const Index a = e->first->vertex(e->second)->info(), b = e->first->vertex(e->third)->info();
    if (a >= n || b >= n) continue;
    edges.emplace_back(a, b);
    edges.emplace_back(b, a);
  }
  detail::neighbors_from_edges(edges, n, d.offsets, d.neighbors);
  d.seconds = seconds_since(t0);
  return d;
}

/// A constraint circle: the region {x ∈ S² : ⟨x, m⟩ ≥ c}, boundary of angular radius acos c
/// around m (s = sin of it); tag = neighbour slot (kOriginTag: the origin point,
/// kTriangleTag: an edge of a triangle of the source mesh); h = 1/(2|a|).
struct Circ {
  Vector3d m;
  double c, s;
  Index tag;
  double h;
};
/// A boundary vertex; the arc from it to the next vertex lies on circles[circ], traversed
/// counter-clockwise about its centre (the region on the left).
struct SVtx {
  Vector3d p;
  int circ;
};

/// A region of S²: the whole sphere, nothing, or the part bounded by one or more loops
/// (a cell with holes has several). Loop l holds vertices v[start[l] .. start[l+1]).
struct Region {
  enum State { Sphere, Boundary, Empty } state = Sphere;
  std::vector<SVtx> v;
  std::vector<int> start{0};
  int loops() const { return static_cast<int>(start.size()) - 1; }
  void clear() {
    v.clear();
    start.assign(1, 0);
  }
};

struct Frame {
  Vector3d e1, e2;
};
Frame frame_at(const Circ& C, const Vector3d& p) {
  Vector3d e1 = p - C.c * C.m;
  const double l = e1.norm();
  e1 = l > 0 ? Vector3d(e1 / l) : C.m.unitOrthogonal();
  return {e1, C.m.cross(e1)};
}

/// Counter-clockwise angle about C.m from the frame's origin to q, in [0, 2π); a tiny
/// negative angle (rounding of a zero-length arc) is 0.
double angle_to(const Frame& f, const Vector3d& q) {
  double a = std::atan2(q.dot(f.e2), q.dot(f.e1));
  if (a < 0) a = a > -1e-10 ? 0.0 : a + kTwoPi;
  return a;
}

struct Scratch {
  std::vector<Circ> circles;
  struct Piece {
    double a;  // start angle on its arc
    bool in;
  };
  std::vector<Piece> pieces;
  std::vector<int> arc_first;  // first piece of each arc (all loops, flattened)
  std::vector<Frame> frames;
  // Chains: runs of the old boundary inside the new cap, from an entry to an exit.
  struct Chain {
    int first, count;  // vertices in `chain_v`
    double entry_angle, exit_angle;
    Vector3d exit;
    int next;
    bool used;
  };
  std::vector<SVtx> chain_v;
  std::vector<Chain> chains;
  Region out;
  // Mesh sources: the cell cut by one triangle, the breadth-first queue over triangles, the
  // cell that last visited each triangle, and the last seed triangle (start of the next walk).
  Region piece;
  std::vector<Index> queue, seen;
  Index hint = 0;
};

/// +1 when the two circles bound the same cap, −1 when opposite caps (same circle, the
/// other side), 0 otherwise (to rounding).
int coincidence(const Circ& a, const Circ& b) {
  constexpr double kTol = 1e-13;
  if ((a.m - b.m).lpNorm<Eigen::Infinity>() <= kTol && std::abs(a.c - b.c) <= kTol) return 1;
  if ((a.m + b.m).lpNorm<Eigen::Infinity>() <= kTol && std::abs(a.c + b.c) <= kTol) return -1;
  return 0;
}

/// Intersects the region with the cap of circles[q] (all loops; exits joined to the next
/// entry counter-clockwise along the new circle, which keeps the region on the left).
void clip(Region& R, int q, Scratch& S) {
  const Circ& N = S.circles[q];
  if (R.state == Region::Empty) return;
  const Vector3d p0 = N.c * N.m + N.s * N.m.unitOrthogonal();
  if (R.state == Region::Sphere) {
    R.state = Region::Boundary;
    R.clear();
    R.v.push_back({p0, q});
    R.start.push_back(1);
    return;
  }
  const Frame fN = frame_at(N, p0);
  const std::size_t nv = R.v.size();
  S.pieces.clear();
  S.arc_first.assign(nv + 1, 0);
  S.frames.resize(nv);
  S.chain_v.clear();
  S.chains.clear();
  S.out.clear();
  bool events = false;
  for (int l = 0; l < R.loops(); ++l) {
    const int b = R.start[l], e = R.start[l + 1], m = e - b;
    bool any_in = false, any_out = false;
    for (int k = b; k < e; ++k) {
      const Circ& C = S.circles[R.v[k].circ];
      const Frame f = frame_at(C, R.v[k].p);
      S.frames[k] = f;
      const int k1 = k + 1 < e ? k + 1 : b;
      S.arc_first[k] = static_cast<int>(S.pieces.size());
      if (const int co = coincidence(C, N)) {
        // The arc lies on the new circle (a cell edge along a triangle edge of a source
        // mesh): inside when the two caps are the same, outside when they are opposite.
        S.pieces.push_back({0.0, co > 0});
        (co > 0 ? any_in : any_out) = true;
        continue;
      }
      // g(φ) = N.c − ⟨x(φ), N.m⟩ = A + B cos φ + Cc sin φ, inside where g ≤ 0.
      const double A = N.c - C.c * C.m.dot(N.m);
      const double B = -C.s * f.e1.dot(N.m), Cc = -C.s * f.e2.dot(N.m);
      const double Rr = std::sqrt(B * B + Cc * Cc);  // |B|, |Cc| ≤ 1: no overflow to guard
      if (std::abs(A) > Rr * (1 + 1e-12)) {
        // The circles do not meet: the arc is all inside or all outside, by the sign of g
        // (most arcs against most circles, so neither its end angle nor g at its middle is
        // computed; the margin keeps the decision the same as g's sign there).
        const bool in = A < 0;
        S.pieces.push_back({0.0, in});
        (in ? any_in : any_out) = true;
        continue;
      }
      const double phib = m == 1 ? kTwoPi : angle_to(f, R.v[k1].p);
      double roots[2];
      int nr = 0;
      if (Rr > std::abs(A)) {
        const double psi = std::atan2(Cc, B), del = std::acos(-A / Rr);
        for (double r : {psi - del, psi + del}) {
          r = std::fmod(r, kTwoPi);
          if (r < 0) r += kTwoPi;
          if (r > 0 && r < phib) roots[nr++] = r;
        }
        if (nr == 2 && roots[0] > roots[1]) std::swap(roots[0], roots[1]);
      }
      double a = 0;
      for (int r = 0; r <= nr; ++r) {
        const double bb = r < nr ? roots[r] : phib;
        const double mid = 0.5 * (a + bb);
        const bool in = A + B * std::cos(mid) + Cc * std::sin(mid) <= 0;
        S.pieces.push_back({a, in});
        (in ? any_in : any_out) = true;
        a = bb;
      }
    }
    S.arc_first[e] = static_cast<int>(S.pieces.size());
    if (!any_out) {  // loop inside the cap: kept
      S.out.v.insert(S.out.v.end(), R.v.begin() + b, R.v.begin() + e);
      S.out.start.push_back(static_cast<int>(S.out.v.size()));
      continue;
    }
    if (!any_in) continue;  // loop outside the cap: dropped
    events = true;
    // Walk the loop's pieces from an entry; emit chains entry … exit.
    auto point_of = [&](int k, int pi) -> Vector3d {
      if (pi == S.arc_first[k]) return R.v[k].p;
      const Circ& C = S.circles[R.v[k].circ];
      const double t = S.pieces[pi].a;
      return C.c * C.m + C.s * (std::cos(t) * S.frames[k].e1 + std::sin(t) * S.frames[k].e2);
    };
    // Flatten (arc, piece) pairs of this loop.
    const int p_begin = S.arc_first[b], p_end = S.arc_first[e], np = p_end - p_begin;
    std::vector<int> arc_of(np);
    for (int k = b; k < e; ++k)
      for (int pi = S.arc_first[k]; pi < S.arc_first[k + 1]; ++pi) arc_of[pi - p_begin] = k;
    int s0 = -1;  // a piece that is inside and whose predecessor is outside
    for (int t = 0; t < np; ++t)
      if (S.pieces[p_begin + t].in && !S.pieces[p_begin + (t + np - 1) % np].in) {
        s0 = t;
        break;
      }
    for (int t = 0; t < np; ++t) {
      const int u = (s0 + t) % np, pi = p_begin + u;
      const bool in = S.pieces[pi].in;
      const bool prev_in = S.pieces[p_begin + (u + np - 1) % np].in;
      const int k = arc_of[u];
      const bool first = pi == S.arc_first[k];
      if (in && !prev_in) {  // entry: a new chain
        const Vector3d p = point_of(k, pi);
        S.chains.push_back({static_cast<int>(S.chain_v.size()), 0, angle_to(fN, p), 0,
                            Vector3d::Zero(), -1, false});
        S.chain_v.push_back({p, R.v[k].circ});
      } else if (in && first) {  // a vertex inside the cap
        S.chain_v.push_back({R.v[k].p, R.v[k].circ});
      } else if (!in && prev_in) {  // exit
        const Vector3d p = point_of(k, pi);
        auto& ch = S.chains.back();
        ch.exit = p;
        ch.exit_angle = angle_to(fN, p);
      }
    }
  }
  if (events) {
    // Chains are contiguous in chain_v, in creation order.
    for (std::size_t c = 0; c < S.chains.size(); ++c)
      S.chains[c].count = (c + 1 < S.chains.size() ? S.chains[c + 1].first
                                                    : static_cast<int>(S.chain_v.size())) -
                          S.chains[c].first;
    // Each exit continues along the new circle to the next entry counter-clockwise.
    const int nc = static_cast<int>(S.chains.size());
    for (int c = 0; c < nc; ++c) {
      double best = INFINITY;
      for (int d = 0; d < nc; ++d) {
        double gap = S.chains[d].entry_angle - S.chains[c].exit_angle;
        if (gap < 0) gap += kTwoPi;
        if (gap < best) {
          best = gap;
          S.chains[c].next = d;
        }
      }
    }
    for (int c = 0; c < nc; ++c) {
      if (S.chains[c].used) continue;
      for (int d = c; !S.chains[d].used; d = S.chains[d].next) {
        auto& ch = S.chains[d];
        ch.used = true;
        S.out.v.insert(S.out.v.end(), S.chain_v.begin() + ch.first,
                       S.chain_v.begin() + ch.first + ch.count);
        S.out.v.push_back({ch.exit, q});
      }
      S.out.start.push_back(static_cast<int>(S.out.v.size()));
    }
  } else {
    // No crossing: the new circle bounds the result iff it lies in the old region, which is
    // the intersection of the caps applied so far (circles are applied in index order).
    // Then all of it is inside, else all of it is outside, up to isolated points where it
    // touches the boundary (a circle through a vertex of the region: sites and source mesh
    // vertices in symmetric position): three points spread on it are tested and the one
    // farthest inside decides. A circle that coincides with an earlier one adds nothing
    // (same cap: the region is inside it) or leaves nothing of positive area (opposite cap).
    bool inside = true;
    for (int j = 0; j < q && inside; ++j)
      if (coincidence(S.circles[j], N) != 0) inside = false;
    if (inside) {
      double best = -INFINITY;
      for (int t = 0; t < 3; ++t) {
        const double a = 0.5 + t * kTwoPi / 3;  // away from p0, often a symmetric point
        const Vector3d x = N.c * N.m + N.s * (std::cos(a) * fN.e1 + std::sin(a) * fN.e2);
        double slack = INFINITY;
        for (int j = 0; j < q; ++j) slack = std::min(slack, x.dot(S.circles[j].m) - S.circles[j].c);
        best = std::max(best, slack);
      }
      inside = best > 1e-15;
    }
    if (inside) {
      S.out.v.push_back({p0, q});
      S.out.start.push_back(static_cast<int>(S.out.v.size()));
    }
  }
  std::swap(R.v, S.out.v);
  std::swap(R.start, S.out.start);
  if (R.v.empty()) R.state = Region::Empty;
}

struct CellSums {
  double area = 0;
  Vector3d first = Vector3d::Zero();
};

/// Closed-form integrals of a clipped region; facet lengths and couplings per slot, times rho
/// (none when facet_side is null).
///
/// Area: per loop, a fan of spherical triangles from its first vertex over the great-circle
/// chords, plus for each arc the signed segment between chord and arc (the sector of its cap,
/// Δφ(1 − c), less the triangle (centre, p, q)); its error is proportional to the area itself.
/// That sum is the area modulo 4π; the branch comes from Gauss–Bonnet (χ = 2 − #loops), which
/// alone would subtract terms near 2π and lose ~1e-16 absolute per cell (summed over 10⁵ cells,
/// more than 1e-12 of 4π). Gauss–Bonnet is kept where the two disagree beyond rounding
/// (nearly antipodal fan vertices). χ = 2 − #loops assumes a connected region; a region known
/// to be smaller than a hemisphere (area_below < 2π: a cell cut by one triangle of a source
/// mesh, which can fall apart into several pieces where a cell edge of negative geodesic
/// curvature crosses the triangle twice) takes the branch of the fan sum in (−2π, 2π]
/// instead, whatever its number of components. First moment: the vector area ½∮ x × dx.
CellSums integrate(const Region& R, const Scratch& S, double rho, double* facet_side,
                   double* coupling_side, bool& origin_active, double area_below = INFINITY) {
  CellSums out;
  if (R.state == Region::Empty) return out;
  if (R.state == Region::Sphere) {
    out.area = 2 * kTwoPi;
    return out;
  }
  double turn = 0, geod = 0, fan = 0;
  Vector3d vec = Vector3d::Zero();
  for (int l = 0; l < R.loops(); ++l) {
    const int b = R.start[l], e = R.start[l + 1], m = e - b;
    const Vector3d& v0 = R.v[b].p;
    for (int k = b; k < e; ++k) {
      const Circ& C = S.circles[R.v[k].circ];
      const Vector3d& p = R.v[k].p;
      const Vector3d& q = R.v[k + 1 < e ? k + 1 : b].p;
      const double dphi = m == 1 ? kTwoPi : angle_to(frame_at(C, p), q);
      geod += C.c * dphi;
      vec += C.s * C.s * dphi * C.m + C.c * C.m.cross(q - p);
      if (C.tag >= 0) {
        if (facet_side) {
          facet_side[C.tag] += rho * C.s * dphi;
          coupling_side[C.tag] += rho * dphi * C.h;
        }
      } else if (C.tag == kOriginTag && dphi > 0) {
        origin_active = true;
      }
      if (m > 1) {
        const Circ& Cp = S.circles[R.v[k > b ? k - 1 : e - 1].circ];
        const Vector3d tin = Cp.m.cross(p), tout = C.m.cross(p);
        turn += std::atan2(p.dot(tin.cross(tout)), tin.dot(tout));
        fan += dphi * (1 - C.c) - detail::signed_spherical_triangle_area(p, q, C.m);
        if (k > b && k + 1 < e) fan += detail::signed_spherical_triangle_area(v0, p, q);
      } else {
        fan += kTwoPi * (1 - C.c);
      }
    }
  }
  constexpr double kFourPi = 2 * kTwoPi;
  if (area_below < kTwoPi) {
    out.area = fan - kFourPi * std::round(fan / kFourPi);
  } else {
    const double gauss_bonnet = kTwoPi * (2 - R.loops()) - turn - geod;
    fan += kFourPi * std::round((gauss_bonnet - fan) / kFourPi);
    out.area = std::abs(fan - gauss_bonnet) <= 1e-10 ? fan : gauss_bonnet;
    // Below −2π: the region has more components than χ = 2 − #loops counts (a circle through
    // a corner of the region to rounding can cut off a corner of ~1e-20 area as a loop of its
    // own: two disks, χ = 2, not an annulus), each extra one 4π too little.
    if (out.area < -kTwoPi) out.area += kFourPi * std::ceil(-out.area / kFourPi);
  }
  out.first = 0.5 * vec;
  return out;
}

/// Integrals of a cell over a triangulated source: the cell (its circles 0 … nc − 1 in
/// S.circles, uniform area cell_area) cut by each triangle it meets, weighted by the
/// triangle's density; facets and couplings weighted likewise. Triangles are visited
/// breadth-first across edges from the one holding `seed` (those whose interior meets the
/// open cell are edge-connected); if the pieces' areas do not add up to the cell's (the seed
/// outside the cell, a cell in several parts), the remaining triangles are all tried.
CellSums integrate_on_mesh(const Region& cell, double cell_area, Index i,
                           const SphericalDomain& dom, const Vector3d& seed, Scratch& S,
                           double* facet_side, double* coupling_side) {
  const Index m = dom.triangles().rows();
  if (static_cast<Index>(S.seen.size()) != m) S.seen.assign(m, -1);
  const int nc = static_cast<int>(S.circles.size());
  const VectorXd& rho = dom.triangle_density();
  CellSums total;
  double covered = 0;
  bool unused = false;
  auto piece = [&](Index t) {
    S.circles.resize(nc);
    for (int k = 0; k < 3; ++k) S.circles.push_back({dom.edge_normal(t, k), 0.0, 1.0, kTriangleTag, 0.0});
    S.piece.state = cell.state;
    S.piece.v = cell.v;
    S.piece.start = cell.start;
    for (int q = nc; q < nc + 3 && S.piece.state != Region::Empty; ++q) clip(S.piece, q, S);
    const CellSums cs = integrate(S.piece, S, rho[t], facet_side, coupling_side, unused,
                                  dom.triangle_area()[t]);
    // Slivers along a shared boundary (a cell edge on a triangle edge) are rounding: dropped,
    // so that a cell over zero-density triangles only has measure 0, not 1e-17.
    if (!(cs.area > 1e-14 * dom.triangle_area()[t])) return false;
    covered += cs.area;
    total.area += rho[t] * cs.area;
    total.first += rho[t] * cs.first;
    return true;
  };
  const Index t0 = dom.locate(seed, S.hint);
  S.hint = t0;
  S.queue.assign(1, t0);
  S.seen[t0] = i;
  for (std::size_t h = 0; h < S.queue.size(); ++h) {
    const Index t = S.queue[h];
    if (!piece(t)) continue;
    for (int k = 0; k < 3; ++k) {
      const Index u = dom.adjacency()(t, k);
      if (S.seen[u] != i) {
        S.seen[u] = i;
        S.queue.push_back(u);
      }
    }
  }
  if (!(std::abs(covered - cell_area) <= 1e-11 * cell_area))
    for (Index t = 0; t < m; ++t)
      if (S.seen[t] != i) {
        S.seen[t] = i;
        piece(t);
      }
  S.circles.resize(nc);
  return total;
}

/// Cuts the cell of target i out of S² into Rg: the constraints of the neighbours
/// nbr[0 .. count) (circle tags slot0 + k) most restrictive first, then, when `origin` is
/// set, the origin's cap (weight W0). Returns false when one constraint alone leaves nothing;
/// `by_neighbour` then says whether a neighbour's did. `origin_applied`: the origin's cap
/// was clipped (a cell it empties may get measure at a lower origin weight).
bool cut_cell(const Points3& y, const VectorXd& w, Index i, const Index* nbr, Index count,
              Index slot0, bool origin, double W0, Scratch& S, Region& Rg, bool& by_neighbour,
              bool& origin_applied) {
  const Vector3d yi = y.row(i).transpose();
  S.circles.clear();
  bool empty = false;
  by_neighbour = false;
  origin_applied = false;
  auto add = [&](const Vector3d& a, double b, Index tag) {
    // half-space ⟨x, a⟩ ≤ b  ⇔  ⟨x, −a/|a|⟩ ≥ −b/|a|
    const double la = a.norm();
    if (!(la > 0)) return;
    const double c = -b / la;
    if (c <= -1) return;  // the whole sphere satisfies it
    if (c >= 1) {
      empty = true;
      if (tag != kOriginTag) by_neighbour = true;
      return;
    }
    S.circles.push_back({-a / la, c, std::sqrt((1 - c) * (1 + c)), tag, 1 / (2 * la)});
  };
  for (Index k = 0; k < count; ++k) {
    const Index j = nbr[k];
    const Vector3d yj = y.row(j).transpose();
    // |yⱼ|² − |yᵢ|² as (yⱼ − yᵢ)·(yⱼ + yᵢ): accurate relative to |yⱼ − yᵢ| (add divides by it).
    const Vector3d a = yj - yi;
    add(a, 0.5 * (a.dot(yj + yi) + w[i] - w[j]), slot0 + k);
  }
  // Most restrictive first: the region shrinks to the cell after a few clips. The origin's
  // cap last: wide (it only keeps the origin's region off the sphere), it rarely cuts a
  // cell, and a cell emptied before it is empty whatever the origin's weight.
  std::sort(S.circles.begin(), S.circles.end(),
            [](const Circ& a, const Circ& b) { return a.c > b.c; });
  if (origin) add(-yi, 0.5 * (-yi.squaredNorm() + w[i] - W0), kOriginTag);
  if (empty) return false;
  Rg.state = Region::Sphere;
  Rg.clear();
  for (int q = 0; q < static_cast<int>(S.circles.size()) && Rg.state != Region::Empty; ++q) {
    clip(Rg, q, S);
    origin_applied |= S.circles[q].tag == kOriginTag;
  }
  return true;
}

/// What a Newton trial's screen needs: the neighbour lists, weights and masses of the last
/// diagram integrated in full (the accepted iterate, or a trial rejected for its masses).
struct SphereScreen {
  std::vector<Index> offsets, neighbors;
  VectorXd w, mass;
  bool ready() const { return !offsets.empty(); }
};

/// Whether the trial weights w certainly empty a cell, judged without a diagram: the cells
/// most at risk (the largest inward shift of a bisector, (Δwⱼ − Δwᵢ)/(2|yᵢ − yⱼ|) with Δ
/// against the screen's weights, over the cell's radius) are cut by their old neighbours'
/// constraints at w. The true cell lies inside what any subset of the other targets leaves,
/// so an empty cut proves an empty cell; a screen that finds none proves nothing.
bool screen_finds_empty_cell(const SphereScreen& sc, const Points3& y, const VectorXd& w) {
  const Index n = y.rows();
  std::vector<std::pair<double, Index>> risk;
  risk.reserve(static_cast<std::size_t>(n));
  for (Index i = 0; i < n; ++i) {
    const double dwi = w[i] - sc.w[i];
    double worst = 0;
    for (Index k = sc.offsets[i]; k < sc.offsets[i + 1]; ++k) {
      const Index j = sc.neighbors[k];
      const double d = (y.row(i) - y.row(j)).norm();
      if (d > 0) worst = std::max(worst, ((w[j] - sc.w[j]) - dwi) / (2 * d));
    }
    const double r = std::sqrt(std::max(sc.mass[i], 1e-300) / M_PI);
    risk.emplace_back(-worst / r, i);
  }
  const std::size_t K = std::min<std::size_t>(risk.size(), std::max<std::size_t>(64, n / 100));
  std::partial_sort(risk.begin(), risk.begin() + static_cast<std::ptrdiff_t>(K), risk.end());
  Scratch S;
  Region Rg;
  for (std::size_t q = 0; q < K; ++q) {
    if (!(risk[q].first < 0)) break;  // no bisector moves inward: nothing shrinks
    const Index i = risk[q].second;
    bool by_neighbour = false, origin_applied = false;
    if (!cut_cell(y, w, i, sc.neighbors.data() + sc.offsets[i], sc.offsets[i + 1] - sc.offsets[i],
                  0, false, 0, S, Rg, by_neighbour, origin_applied))
      return true;  // no origin constraint was added: a neighbour's emptied it
    if (Rg.state == Region::Empty) return true;
    bool active = false;
    const CellSums cs = integrate(Rg, S, 1.0, nullptr, nullptr, active);
    if (!(cs.area > 0)) return true;
  }
  return false;
}

/// The cells; with stop_if_empty (a Newton trial, rejected when a cell is empty), the cells
/// come back unintegrated (mass 0, empty_cells ≥ 1) as soon as one is found empty: a diagram
/// that hides a target, or, the usual case, a cell of a visible target that misses the
/// sphere, which only the clipping reveals.
SphericalPowerCells spherical_cells(const SphericalDomain& domain, const Points3& y,
                                    const VectorXd& w, bool stop_if_empty,
                                    const SphereScreen* screen = nullptr) {
  const bool mesh = domain.kind() == SphericalDomain::Kind::Triangulated;
  const Index n = y.rows();
  if (w.size() != n)
    throw InputError("compute_spherical_power_cells: " + std::to_string(w.size()) +
                     " weights for " + std::to_string(n) + " targets");
  for (Index i = 0; i < n; ++i)
    if (!(std::abs(y.row(i).norm() - 1) <= 1e-9))
      throw InputError("compute_spherical_power_cells: target " + std::to_string(i) +
                       " is not on the unit sphere");
  SphericalPowerCells R;
  std::vector<double> fside, cside;
  const double wmax = n ? w.maxCoeff() : 0.0;
  auto t0 = Clock::now();
  // The origin point must not own any of the sphere; when its constraint shows up on a cell
  // boundary (few or very unevenly spread targets), lower its weight: at W0 ≤ max w − 3 its
  // power distance exceeds every target's on S² (|x − y|² ≤ 4), so the loop ends.
  if (stop_if_empty && screen && screen->ready() && screen_finds_empty_cell(*screen, y, w)) {
    // Rejected before any diagram is built.
    R.mass = VectorXd::Zero(n);
    R.cost = VectorXd::Zero(n);
    R.centroid = Points3::Constant(n, 3, std::numeric_limits<double>::quiet_NaN());
    R.empty_cells = 1;
    R.integration_seconds = seconds_since(t0);
    return R;
  }
  for (int attempt = 0;; ++attempt) {
  const double W0 = wmax - 1 + kOriginMargin - attempt;
  R.diagram = build_sphere_diagram(y, w, W0, stop_if_empty && attempt == 0);
  R.diagram_seconds += R.diagram.seconds;
  auto unintegrated = [&](Index empty) {
    R.mass = VectorXd::Zero(n);
    R.cost = VectorXd::Zero(n);
    R.centroid = Points3::Constant(n, 3, std::numeric_limits<double>::quiet_NaN());
    R.empty_cells = empty;
  };
  if (stop_if_empty && attempt == 0) {
    const Index hidden = R.diagram.num_hidden();
    if (hidden > 0) {
      unintegrated(hidden);
      return R;
    }
  }
  t0 = Clock::now();
  const PowerDiagram2& D = R.diagram;
  R.mass = VectorXd::Zero(n);
  R.cost = VectorXd::Zero(n);
  R.centroid = Points3::Zero(n, 3);
  fside.assign(D.neighbors.size(), 0.0);
  cside.assign(D.neighbors.size(), 0.0);
  std::atomic<bool> origin_active{false}, found_empty{false};
  tbb::enumerable_thread_specific<Scratch> scratch;
  tbb::parallel_for(tbb::blocked_range<Index>(0, n, 128), [&](const auto& range) {
    Scratch& S = scratch.local();
    Region Rg;
    for (Index i = range.begin(); i != range.end(); ++i) {
      if (stop_if_empty && found_empty.load(std::memory_order_relaxed)) return;
      if (D.hidden[i]) continue;
      // An empty cell ends a trial when its neighbours' constraints alone empty it; once the
      // origin's constraint has been applied, a lower origin weight (the next attempt, with
      // other neighbours) may give it measure.
      auto empty_cell = [&](bool maybe_by_origin) {
        if (!maybe_by_origin) found_empty.store(true, std::memory_order_relaxed);
      };
      const Vector3d yi = y.row(i).transpose();
      bool by_neighbour = false, origin_applied = false;
      if (!cut_cell(y, w, i, D.neighbors.data() + D.offsets[i], D.offsets[i + 1] - D.offsets[i],
                    D.offsets[i], true, W0, S, Rg, by_neighbour, origin_applied)) {
        empty_cell(!by_neighbour);
        continue;
      }
      bool active = false;
      CellSums cs = integrate(Rg, S, 1.0, mesh ? nullptr : fside.data(),
                              mesh ? nullptr : cside.data(), active);
      if (active) origin_active = true;
      if (!(cs.area > 0)) {
        empty_cell(origin_applied);
        continue;
      }
      if (mesh) {
        const double l = cs.first.norm();
        const Vector3d seed = l > 0 ? Vector3d(cs.first / l) : yi;
        cs = integrate_on_mesh(Rg, cs.area, i, domain, seed, S, fside.data(), cside.data());
        if (!(cs.area > 0)) {
          empty_cell(active);
          continue;
        }
      }
      R.mass[i] = cs.area;
      R.centroid.row(i) = (cs.first / cs.area).transpose();
      R.cost[i] = cs.area * (1 + yi.squaredNorm()) - 2 * yi.dot(cs.first);
    }
  });
  if (stop_if_empty && found_empty) {
    unintegrated(1);  // at least one
    R.integration_seconds = seconds_since(t0);
    return R;
  }
  if (!origin_active || W0 < wmax - 3) break;
  }
  const PowerDiagram2& D = R.diagram;
  detail::mark_empty_cells(R);
  R.facet = detail::symmetric_means(D.offsets, D.neighbors, fside);
  R.coupling = detail::symmetric_means(D.offsets, D.neighbors, cside);
  R.integration_seconds = seconds_since(t0);
  return R;
}

/// Density continuation (solve_spherical_ot): stage tolerance and iteration limit, and the
/// densities of the stages (none when the source is uniform or its densities differ by
/// less than kContinuationContrast).
constexpr double kContinuationContrast = 2, kStageTolerance = 0.3;
constexpr int kStageIterations = 20;

std::vector<VectorXd> continuation_densities(const SphericalDomain& domain, Index targets) {
  std::vector<VectorXd> out;
  if (domain.kind() != SphericalDomain::Kind::Triangulated) return out;
  const VectorXd& rho = domain.triangle_density();
  const Index m = rho.size();
  double lo = INFINITY, hi = 0;
  for (Index t = 0; t < m; ++t)
    if (rho[t] > 0) lo = std::min(lo, rho[t]), hi = std::max(hi, rho[t]);
  const bool some_zero = (rho.array() <= 0).any();
  if (!(hi > 0) || (!some_zero && hi < kContinuationContrast * lo)) return out;
  // Centroid spacing d̄ of edge-adjacent triangles.
  const Points3& V = domain.vertices();
  const Triangles& F = domain.triangles();
  const Triangles& A = domain.adjacency();
  Points3 c(m, 3);
  for (Index t = 0; t < m; ++t)
    c.row(t) = (V.row(F(t, 0)) + V.row(F(t, 1)) + V.row(F(t, 2))).normalized();
  double dsum = 0;
  for (Index t = 0; t < m; ++t)
    for (int k = 0; k < 3; ++k) dsum += (c.row(t) - c.row(A(t, k))).norm();
  const double dbar = dsum / (3.0 * m);
  const double spacing = std::sqrt(4 * M_PI / static_cast<double>(std::max<Index>(targets, 1)));
  std::vector<double> widths;
  for (double eps = 0.3; eps >= 0.5 * dbar && eps >= 0.25 * spacing; eps /= 3)
    widths.push_back(eps);
  // Lazy random walk ρ ← ½ρ + ⅙Σ_adjacent ρ: after k steps a spread of about d̄√k / 2 per
  // direction; the widest stage first.
  VectorXd cur = rho, nxt(m);
  int done = 0;
  std::vector<VectorXd> by_width;
  for (auto it = widths.rbegin(); it != widths.rend(); ++it) {
    const int steps = static_cast<int>(std::ceil(4 * (*it / dbar) * (*it / dbar)));
    for (; done < steps; ++done) {
      for (Index t = 0; t < m; ++t)
        nxt[t] = 0.5 * cur[t] + (cur[A(t, 0)] + cur[A(t, 1)] + cur[A(t, 2)]) / 6;
      cur.swap(nxt);
    }
    by_width.push_back(cur);
  }
  out.assign(by_width.rbegin(), by_width.rend());
  return out;
}

}  // namespace

SphericalPowerCells compute_spherical_power_cells(const Points3& y, const VectorXd& w) {
  return compute_spherical_power_cells(SphericalDomain::uniform(), y, w);
}

SphericalPowerCells compute_spherical_power_cells(const SphericalDomain& domain, const Points3& y,
                                                  const VectorXd& w) {
  return spherical_cells(domain, y, w, false);
}

SphericalOtResult solve_spherical_ot(const Points3& targets, const VectorXd& masses,
                                     const SemiDiscreteOtOptions& opt) {
  return solve_spherical_ot(SphericalDomain::uniform(), targets, masses, opt);
}

SphericalOtResult solve_spherical_ot(const SphericalDomain& domain, const Points3& targets,
                                     const VectorXd& masses, const SemiDiscreteOtOptions& opt) {
  const auto t_start = Clock::now();
  SphericalOtResult R;
  const Index n = targets.rows();
  auto fail = [&](std::string msg) {
    R.status = Status::failure(std::move(msg));
    R.invalid_input = true;
    return R;
  };
  if (n == 0) return fail("no targets");
  if (masses.size() != n)
    return fail(std::to_string(masses.size()) + " masses for " + std::to_string(n) + " targets");
  Points3 y(n, 3);
  for (Index i = 0; i < n; ++i) {
    const double r = targets.row(i).norm();
    if (!std::isfinite(r)) return fail("target " + std::to_string(i) + " has a non-finite coordinate");
    if (!(std::abs(r - 1) <= 1e-6))
      return fail("target " + std::to_string(i) + " is not on the unit sphere (|y| = " +
                  std::to_string(r) + ")");
    y.row(i) = targets.row(i) / r;
    if (!(masses[i] > 0) || !std::isfinite(masses[i]))
      return fail("target " + std::to_string(i) + " has mass " + std::to_string(masses[i]) +
                  " (masses must be positive)");
  }
  if (Index a, b; detail::find_coincident_rows(y, a, b))
    return fail("targets " + std::to_string(a) + " and " + std::to_string(b) + " coincide");
  R.mass_scale = domain.measure() / masses.sum();
  const VectorXd nu = masses * R.mass_scale;
  R.target_mass = nu;
  bool trial = false;  // Newton trials with an empty cell are rejected unintegrated
  const SphericalDomain* source = &domain;  // the density continuation's stage
  // Trials are screened against the last diagram integrated in full: most trials that the
  // line search rejects empty a cell that the old neighbours' constraints already empty,
  // which costs a few hundred cell cuts instead of a 3D triangulation.
  SphereScreen screen;
  auto evaluate = [&](const VectorXd& ww) {
    SphericalPowerCells c = spherical_cells(*source, y, ww, trial, &screen);
    R.diagram_seconds += c.diagram_seconds;
    R.integration_seconds += c.integration_seconds;
    if (c.diagram.num_sites > 0) ++R.diagrams;
    if (c.empty_cells == 0) {
      screen.offsets = c.diagram.offsets;
      screen.neighbors = c.diagram.neighbors;
      screen.w = ww;
      screen.mass = c.mass;
    }
    return c;
  };
  VectorXd w = opt.initial_weights.size() == n ? opt.initial_weights : VectorXd::Zero(n);
  R.start = opt.initial_weights.size() == n ? "given" : "voronoi";
  SphericalPowerCells cells = evaluate(w);
  if (detail::reject_empty_start(
          R, w, cells,
          "the start has " + std::to_string(cells.empty_cells) +
              " empty cells" + (domain.kind() == SphericalDomain::Kind::Triangulated
                                    ? " (targets over triangles of zero density?)"
                                    : ""),
          t_start))
    return R;
  detail::NewtonFigures total;
  bool continued = false;
  if (opt.initial_weights.size() != n) {
    for (const VectorXd& rho : continuation_densities(domain, n)) {
      const SphericalDomain stage = domain.with_density(rho);
      source = &stage;
      trial = false;
      SphericalPowerCells cs = evaluate(w);
      if (cs.empty_cells > 0) break;
      SemiDiscreteOtOptions so = opt;
      so.tolerance = std::max(opt.tolerance, kStageTolerance);
      so.max_iterations = std::min(opt.max_iterations, kStageIterations);
      trial = true;
      VectorXd ws = w;
      const detail::NewtonFigures G = detail::damped_newton(
          VectorXd(masses * (stage.measure() / masses.sum())), ws, cs, evaluate, so, t_start);
      ++R.continuation_stages;
      detail::add_figures(total, G);
      if (G.iterations > 0) {
        w = std::move(ws);
        continued = true;
      }
    }
    source = &domain;
    if (continued) {
      trial = false;
      cells = evaluate(w);
      if (cells.empty_cells > 0) {  // cannot happen with positive densities; be safe
        w.setZero();
        cells = evaluate(w);
      }
      R.start += " + density continuation";
    }
  }
  trial = true;
  const detail::NewtonFigures F = detail::damped_newton(nu, w, cells, evaluate, opt, t_start);
  detail::add_figures(total, F);
  total.status = F.status;
  total.err = F.err;
  detail::fill_result(R, w, cells, total, t_start);
  return R;
}

}  // namespace brenier
