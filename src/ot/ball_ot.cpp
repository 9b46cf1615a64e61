// 3D power diagrams (CGAL regular triangulation), their cells clipped exactly to the unit
// ball, and damped Newton for semi-discrete OT from the uniform measure on B³.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "brenier/ot/ball_ot.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Hidden_point_memory_policy.h>
#include <CGAL/Regular_triangulation_3.h>
#include <CGAL/Regular_triangulation_cell_base_3.h>
#include <CGAL/Regular_triangulation_vertex_base_3.h>
#include <CGAL/Triangulation_cell_base_3.h>
#include <CGAL/Triangulation_data_structure_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>
#include <CGAL/Spatial_sort_traits_adapter_3.h>
#include <CGAL/hilbert_sort.h>
#include <CGAL/property_map.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>
#include <utility>

#include "ball_cell.h"
#include "damped_newton.h"
#include "ot_common.h"

namespace brenier {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb0 = CGAL::Regular_triangulation_vertex_base_3<K>;
using Vb = CGAL::Triangulation_vertex_base_with_info_3<Index, K, Vb0>;
// Hidden points are not kept in the cells: only the combinatorics are wanted.
using Cb = CGAL::Regular_triangulation_cell_base_3<K, CGAL::Triangulation_cell_base_3<K>,
                                                   CGAL::Discard_hidden_points>;
using Tds = CGAL::Triangulation_data_structure_3<Vb, Cb>;
using Rt3 = CGAL::Regular_triangulation_3<K, Tds>;
using WPoint3 = K::Weighted_point_3;

using detail::Clock;
using detail::seconds_since;

constexpr double kBallVolume = 4 * M_PI / 3;
/// Half-width of the box every cell is cut from (any box around B³ gives the same cells ∩ B³).
constexpr double kBox = 1.05;
constexpr double kInf = std::numeric_limits<double>::infinity();

// Mass continuation (solve_ball_ot): the direct Newton gives up after kDirectHalvings step
// halvings; each stage asks every cell to change its mass by at most a factor (starting at
// kContinuationFactor, squared after a stage whose Newton steps were all taken in full,
// square-rooted after a failed one), is
// solved to kStageTolerance in at most kStageIterations iterations; the last stage (the
// wanted masses) to the caller's tolerance and iteration limit. Every stage, the last
// included, takes at most kStageHalvings halvings: a stage that cannot step within them
// fails at once and the next one asks for less (a last stage allowed 40 halvings, each a
// full 3D diagram, spent most of a 40-minute solve on bunny00 failing).
constexpr int kDirectHalvings = 12;
constexpr double kContinuationFactor = 4, kMaxContinuationFactor = 1e8;
constexpr double kStageTolerance = 0.25;
constexpr int kStageIterations = 12, kStageHalvings = 10, kMaxStages = 200;

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

struct CellScratch {
  detail::ClippedPolyhedron poly;
  struct Plane {
    Vector3d n;
    double d, key;
    Index slot;
  };
  std::vector<Plane> planes;
};

}  // namespace

PowerDiagram3 build_power_diagram_3(const Points3& sites, const VectorXd& weights,
                                    bool sites_spatially_sorted) {
  const auto t0 = Clock::now();
  const Index n = sites.rows();
  if (weights.size() != n)
    throw InputError("build_power_diagram_3: " + std::to_string(weights.size()) +
                     " weights for " + std::to_string(n) + " sites");
  PowerDiagram3 d;
  d.num_sites = n;
  d.hidden.assign(n, 1);
  d.offsets.assign(n + 1, 0);
  if (n == 0) return d;
  Rt3 rt;
  if (sites_spatially_sorted) {
    // In index order, each point located from the cell of the previous one.
    Rt3::Cell_handle hint;
    for (Index i = 0; i < n; ++i) {
      const auto v =
          rt.insert(WPoint3(K::Point_3(sites(i, 0), sites(i, 1), sites(i, 2)), weights[i]), hint);
      if (v != Rt3::Vertex_handle()) {
        v->info() = i;
        hint = v->cell();
      }
    }
  } else {
    std::vector<std::pair<WPoint3, Index>> pts;
    pts.reserve(n);
    for (Index i = 0; i < n; ++i)
      pts.emplace_back(WPoint3(K::Point_3(sites(i, 0), sites(i, 1), sites(i, 2)), weights[i]), i);
    rt.insert(pts.begin(), pts.end());  // spatially sorted insertion
  }
  for (auto v = rt.finite_vertices_begin(); v != rt.finite_vertices_end(); ++v)
    d.hidden[v->info()] = 0;
  // Neighbours: the finite edges (the infinite vertex is no site). In dimension 3 they are
  // gathered from the finite cells (every finite edge lies on one), which is much cheaper
  // than CGAL's edge iterator; each pair a < b once per row after removing repeats.
  std::vector<Index> up_offsets(n + 1, 0), up;
  if (rt.dimension() == 3) {
    static constexpr int kEdge[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
    auto pair_of = [](const auto& c, int e) {
      const Index a = c->vertex(kEdge[e][0])->info(), b = c->vertex(kEdge[e][1])->info();
      return a < b ? std::pair(a, b) : std::pair(b, a);
    };
    for (auto c = rt.finite_cells_begin(); c != rt.finite_cells_end(); ++c)
      for (int e = 0; e < 6; ++e) ++up_offsets[pair_of(c, e).first + 1];
    for (Index i = 0; i < n; ++i) up_offsets[i + 1] += up_offsets[i];
    up.resize(up_offsets[n]);
    std::vector<Index> fill(up_offsets.begin(), up_offsets.end() - 1);
    for (auto c = rt.finite_cells_begin(); c != rt.finite_cells_end(); ++c)
      for (int e = 0; e < 6; ++e) {
        const auto [a, b] = pair_of(c, e);
        up[fill[a]++] = b;
      }
  } else {
    // Lower dimensions (fewer than four sites, or all coplanar): CGAL's edges, unique.
    std::vector<std::pair<Index, Index>> tmp;
    for (auto e = rt.finite_edges_begin(); e != rt.finite_edges_end(); ++e) {
      const Index a = e->first->vertex(e->second)->info(), b = e->first->vertex(e->third)->info();
      tmp.emplace_back(std::min(a, b), std::max(a, b));
    }
    std::sort(tmp.begin(), tmp.end());
    for (const auto& [a, b] : tmp) {
      up.push_back(b);
      ++up_offsets[a + 1];
    }
    for (Index i = 0; i < n; ++i) up_offsets[i + 1] += up_offsets[i];
  }
  // Sort and deduplicate each row (in place, rows shrink), then count both directions.
  std::vector<Index> up_count(n, 0);
  tbb::parallel_for(tbb::blocked_range<Index>(0, n, 4096), [&](const auto& range) {
    for (Index a = range.begin(); a != range.end(); ++a) {
      const auto b = up.begin() + up_offsets[a], e = up.begin() + up_offsets[a + 1];
      std::sort(b, e);
      up_count[a] = static_cast<Index>(std::unique(b, e) - b);
    }
  });
  for (Index a = 0; a < n; ++a)
    for (Index k = 0; k < up_count[a]; ++k) {
      ++d.offsets[a + 1];
      ++d.offsets[up[up_offsets[a] + k] + 1];
    }
  for (Index i = 0; i < n; ++i) d.offsets[i + 1] += d.offsets[i];
  d.neighbors.resize(d.offsets[n]);
  std::vector<Index> fill(d.offsets.begin(), d.offsets.end() - 1);
  // Rows come out sorted: a's lower neighbours arrive in increasing order of the source row,
  // before its own (sorted, larger) upper neighbours.
  for (Index a = 0; a < n; ++a)
    for (Index k = 0; k < up_count[a]; ++k) {
      const Index b = up[up_offsets[a] + k];
      d.neighbors[fill[b]++] = a;
    }
  for (Index a = 0; a < n; ++a)
    for (Index k = 0; k < up_count[a]; ++k) d.neighbors[fill[a]++] = up[up_offsets[a] + k];
  d.seconds = seconds_since(t0);
  return d;
}

namespace {

/// The cells of the diagram D of (y, w) clipped to B³ and integrated (see
/// compute_ball_power_cells). lo: the low-order parts of the weights (null = zero), used in
/// the planes' offsets (damped_newton.h: targets 1e-8 apart need them to reach 1e-6).
BallPowerCells integrate_ball_cells(const Points3& y, const VectorXd& w, const double* lo,
                                    PowerDiagram3&& diagram) {
  const Index n = y.rows();
  BallPowerCells R;
  R.diagram = std::move(diagram);
  R.diagram_seconds = R.diagram.seconds;
  const auto t0 = Clock::now();
  const PowerDiagram3& D = R.diagram;
  R.mass = VectorXd::Zero(n);
  R.cost = VectorXd::Zero(n);
  R.centroid = Points3::Zero(n, 3);
  std::vector<double> fside(D.neighbors.size(), 0.0);
  tbb::enumerable_thread_specific<CellScratch> scratch;
  tbb::parallel_for(tbb::blocked_range<Index>(0, n, 64), [&](const auto& range) {
    CellScratch& S = scratch.local();
    for (Index i = range.begin(); i != range.end(); ++i) {
      if (D.hidden[i]) continue;
      const Vector3d yi = y.row(i).transpose();
      // Half-spaces 2x·(yⱼ − yᵢ) ≤ |yⱼ|² − |yᵢ|² − (wⱼ − wᵢ), as n·x ≤ d with |n| = 1. The
      // offset from yᵢ, (|a|² + wᵢ − wⱼ)/(2|a|) with a = yⱼ − yᵢ, is computed from a itself:
      // the difference of the squared norms has an absolute error of ~1e-16, which the
      // division by |a| turns into a plane shift of 1e-8 for targets 1e-8 apart.
      S.planes.clear();
      bool empty = false;
      for (Index k = D.offsets[i]; k < D.offsets[i + 1] && !empty; ++k) {
        const Index j = D.neighbors[k];
        const Vector3d yj = y.row(j).transpose();
        const Vector3d a = yj - yi;
        const double la = a.norm();
        if (!(la > 0)) continue;
        const double dw = lo ? (w[i] - w[j]) + (lo[i] - lo[j]) : w[i] - w[j];
        const double key = 0.5 * (la * la + dw) / la;
        const Vector3d nn = a / la;
        const double dd = key + nn.dot(yi);
        if (dd >= 1) continue;  // the whole ball is on the inner side
        if (dd <= -1) {         // none of it is
          empty = true;
          break;
        }
        S.planes.push_back({nn, dd, key, k});
      }
      if (empty) continue;
      // The nearest planes first: the polyhedron shrinks to the cell after a few cuts.
      std::sort(S.planes.begin(), S.planes.end(),
                [](const auto& p, const auto& q) { return p.key < q.key; });
      // A plane at distance key ≥ R from yᵢ, R the farthest vertex of the polyhedron from yᵢ,
      // cuts nothing, and neither do the farther ones after it (security radius).
      S.poly.reset_box(kBox);
      double radius = kInf;
      for (const auto& p : S.planes) {
        if (p.key >= radius) break;
        if (!S.poly.clip(p.n, p.d, p.slot)) break;
        double r2 = 0;
        for (const Vector3d& v : S.poly.vertices()) r2 = std::max(r2, (v - yi).squaredNorm());
        radius = std::sqrt(r2) * (1 + 1e-12);
      }
      if (S.poly.empty()) continue;
      const detail::BallMoments M = detail::ball_moments(S.poly, fside.data());
      if (!(M.volume > 0)) continue;
      R.mass[i] = M.volume;
      R.centroid.row(i) = (M.first / M.volume).transpose();
      R.cost[i] = M.second - 2 * yi.dot(M.first) + yi.squaredNorm() * M.volume;
    }
  });
  detail::mark_empty_cells(R);
  // Both cells measure their common face; the Hessian uses the mean (exactly symmetric).
  R.facet = detail::symmetric_means(D.offsets, D.neighbors, fside);
  R.coupling.assign(D.neighbors.size(), 0.0);
  tbb::parallel_for(tbb::blocked_range<Index>(0, n, 1024), [&](const auto& range) {
    for (Index i = range.begin(); i != range.end(); ++i)
      for (Index k = D.offsets[i]; k < D.offsets[i + 1]; ++k) {
        const double dist = (y.row(i) - y.row(D.neighbors[k])).norm();
        R.coupling[k] = dist > 0 ? R.facet[k] / (2 * dist) : 0.0;
      }
  });
  R.integration_seconds = seconds_since(t0);
  return R;
}

}  // namespace

BallPowerCells compute_ball_power_cells(const Points3& y, const VectorXd& w) {
  const Index n = y.rows();
  if (w.size() != n)
    throw InputError("compute_ball_power_cells: " + std::to_string(w.size()) + " weights for " +
                     std::to_string(n) + " sites");
  for (Index i = 0; i < n; ++i)
    if (!std::isfinite(y(i, 0)) || !std::isfinite(y(i, 1)) || !std::isfinite(y(i, 2)) ||
        !std::isfinite(w[i]))
      throw InputError("compute_ball_power_cells: site " + std::to_string(i) +
                       " has a non-finite coordinate or weight");
  return integrate_ball_cells(y, w, nullptr, build_power_diagram_3(y, w));
}

namespace {

/// A permutation of the points along a Hilbert curve (order[k] = index of the k-th point).
std::vector<Index> spatial_sort_order_3(const Points3& p) {
  const Index n = p.rows();
  std::vector<K::Point_3> pts;
  pts.reserve(n);
  for (Index i = 0; i < n; ++i) pts.emplace_back(p(i, 0), p(i, 1), p(i, 2));
  std::vector<std::size_t> idx(n);
  std::iota(idx.begin(), idx.end(), std::size_t{0});
  using Pmap = CGAL::Pointer_property_map<K::Point_3>::type;
  const Pmap pmap = CGAL::make_property_map(pts);
  CGAL::hilbert_sort(idx.begin(), idx.end(), CGAL::Spatial_sort_traits_adapter_3<K, Pmap>(pmap));
  return std::vector<Index>(idx.begin(), idx.end());
}

/// solve_ball_ot on validated targets in a spatial order (diagrams built without a new
/// spatial sort); R has the input checks' figures.
void solve_ball_sorted(const Points3& targets, const VectorXd& masses,
                       const SemiDiscreteOtOptions& opt, Clock::time_point t_start,
                       BallOtResult& R) {
  const Index n = targets.rows();
  R.mass_scale = kBallVolume / masses.sum();
  const VectorXd nu = masses * R.mass_scale;
  R.target_mass = nu;
  auto evaluate = [&](const VectorXd& ww) {
    BallPowerCells c =
        integrate_ball_cells(targets, ww, nullptr, build_power_diagram_3(targets, ww, true));
    R.diagram_seconds += c.diagram_seconds;
    R.integration_seconds += c.integration_seconds;
    ++R.diagrams;
    return c;
  };
  // Trial weights of the line search: a diagram with hidden sites has empty cells and is
  // rejected whatever its integrals, so they are only computed for diagrams without.
  auto evaluate_trial = [&](const VectorXd& ww, const VectorXd& lo) {
    PowerDiagram3 d = build_power_diagram_3(targets, ww, true);
    R.diagram_seconds += d.seconds;
    ++R.diagrams;
    const auto hidden = std::count(d.hidden.begin(), d.hidden.end(), 1);
    if (hidden > 0) {
      BallPowerCells c;
      c.diagram = std::move(d);
      c.mass = VectorXd::Zero(n);
      c.empty_cells = static_cast<Index>(hidden);
      return c;
    }
    BallPowerCells c = integrate_ball_cells(targets, ww, lo.data(), std::move(d));
    R.integration_seconds += c.integration_seconds;
    return c;
  };
  VectorXd w;
  BallPowerCells cells;
  if (opt.initial_weights.size() == n) {
    w = opt.initial_weights;
    cells = evaluate(w);
    R.start = "given";
  } else {
    w = VectorXd::Zero(n);
    cells = evaluate(w);
    R.start = "voronoi";
    if (cells.empty_cells > 0) {
      // The power diagram of w = (1 − s)|y|² is the Voronoi diagram of the points s·y; with
      // all of them inside the ball every cell meets the ball with positive volume.
      double far = 0;
      for (Index i = 0; i < n; ++i) far = std::max(far, targets.row(i).norm());
      double s = far > 0 ? std::min(1.0, 0.9 / far) : 1.0;
      for (int attempt = 0; attempt < 8 && cells.empty_cells > 0 && s > 0; ++attempt) {
        for (Index i = 0; i < n; ++i) w[i] = (1 - s) * targets.row(i).squaredNorm();
        cells = evaluate(w);
        R.start = "scaled voronoi (s = " + fmt(s) + ")";
        s *= 0.5;
      }
    }
  }
  if (detail::reject_empty_start(
          R, w, cells, "solve_ball_ot: the start has " + std::to_string(cells.empty_cells) +
                           " empty cells", t_start))
    return;
  // Direct damped Newton; when it stalls (crowded targets: a cluster of nearly coincident
  // targets that must take a large share of the ball makes the line search fail long before
  // the cells have grown), mass continuation from where it stopped.
  SemiDiscreteOtOptions direct = opt;
  direct.max_step_halvings = std::min(opt.max_step_halvings, kDirectHalvings);
  // One preconditioner (factor or AMG hierarchy) for the direct run and every stage.
  detail::NewtonLinearSolver linear;
  // The record of one Newton run that started `t0` with `diagrams0` diagrams built.
  auto record = [&](const detail::NewtonFigures& G, double factor, double spread, double alpha,
                    int diagrams0, Clock::time_point t0) {
    BallOtStage st;
    st.factor = factor, st.spread = spread, st.alpha = alpha;
    st.iterations = G.iterations;
    for (std::size_t k = 1; k < G.history.size(); ++k) st.halvings += G.history[k].halvings;
    st.diagrams = R.diagrams - diagrams0;
    st.max_relative_error = detail::mass_errors(cells.mass, nu).max_rel;
    st.seconds = seconds_since(t0);
    st.status = G.status.ok ? "ok" : G.status.message;
    R.stages.push_back(st);
  };
  int diagrams0 = R.diagrams;
  auto t0 = Clock::now();
  // Weights in compensated form (w + w_low), carried through every stage.
  VectorXd w_low = VectorXd::Zero(n);
  detail::NewtonFigures F =
      detail::damped_newton(nu, w, cells, evaluate_trial, direct, t_start, &w_low, &linear);
  record(F, 0, 0, 1, diagrams0, t0);
  detail::NewtonFigures total = F;
  const bool stalled = !F.status.ok && F.status.message.rfind("no admissible", 0) == 0;
  if (stalled && opt.max_step_halvings > kDirectHalvings) {
    R.continuation_stages = 0;
    double factor = kContinuationFactor;
    int remaining = opt.max_iterations - F.iterations;
    while (true) {
      // ν_s ∝ μ^(1−α) ν^α with α = 1 once no cell has to change its mass by more than
      // `factor`; every ν_s is reached from the current cells by damped Newton.
      VectorXd log_ratio(n);
      for (Index i = 0; i < n; ++i) log_ratio[i] = std::log(nu[i] / cells.mass[i]);
      const double spread = log_ratio.cwiseAbs().maxCoeff();
      const double alpha = spread > 0 ? std::min(1.0, std::log(factor) / spread) : 1.0;
      const bool last = alpha >= 1;
      VectorXd nu_s = nu;
      if (!last) {
        for (Index i = 0; i < n; ++i) nu_s[i] = cells.mass[i] * std::exp(alpha * log_ratio[i]);
        nu_s *= kBallVolume / nu_s.sum();
      }
      SemiDiscreteOtOptions so = opt;
      so.tolerance = last ? opt.tolerance : kStageTolerance;
      so.max_iterations = last ? std::max(remaining, 1) : std::min(remaining, kStageIterations);
      so.max_step_halvings = kStageHalvings;
      VectorXd ws = w, los = w_low;
      BallPowerCells cs = cells;
      diagrams0 = R.diagrams;
      t0 = Clock::now();
      detail::NewtonFigures G =
          detail::damped_newton(nu_s, ws, cs, evaluate_trial, so, t_start, &los, &linear);
      ++R.continuation_stages;
      remaining -= G.iterations;
      detail::add_figures(total, G);
      // Any iterate the loop accepted has no empty cells: progress is kept either way.
      if (G.iterations > 0) {
        w = std::move(ws);
        w_low = std::move(los);
        cells = std::move(cs);
      }
      record(G, factor, spread, alpha, diagrams0, t0);
      if (G.status.ok && last) {
        total.status = G.status;
        total.err = G.err;
        break;
      }
      if (G.status.ok) {
        // Every step taken in full: the next stage may ask for much more.
        bool full_steps = true;
        for (std::size_t k = 1; k < G.history.size(); ++k)
          if (G.history[k].halvings > 0) full_steps = false;
        if (full_steps) factor = std::min(factor * factor, kMaxContinuationFactor);
      } else {
        // Ask for less than this stage did: a stage with α = 1 asked for the spread only, so
        // a smaller factor that still exceeds exp(spread) would repeat it (on bunny00 nine
        // repeats of a last stage stuck at 1.1e-6, 12 diagrams each).
        factor = std::sqrt(std::min(factor, std::exp(spread)));
      }
      total.err = detail::mass_errors(cells.mass, nu);
      if (factor < 1.01 || remaining <= 0 || R.continuation_stages >= kMaxStages) {
        total.status = Status::failure(
            "mass continuation stopped after " + std::to_string(R.continuation_stages) +
            " stages (" + (G.status.ok ? std::string("stage limit") : G.status.message) + ")");
        break;
      }
    }
    R.start += " + mass continuation";
  }
  detail::fill_result(R, w, cells, total, t_start);
  R.weights_low = w_low;
}

}  // namespace

BallOtResult solve_ball_ot(const Points3& targets, const VectorXd& masses,
                           const SemiDiscreteOtOptions& opt) {
  const auto t_start = Clock::now();
  BallOtResult R;
  const Index n = targets.rows();
  auto fail = [&](std::string msg) {
    R.status = Status::failure("solve_ball_ot: " + std::move(msg));
    R.invalid_input = true;
    R.seconds = seconds_since(t_start);
    return R;
  };
  if (n == 0) return fail("no targets");
  if (masses.size() != n)
    return fail(std::to_string(masses.size()) + " masses for " + std::to_string(n) + " targets");
  for (Index i = 0; i < n; ++i) {
    if (!std::isfinite(targets(i, 0)) || !std::isfinite(targets(i, 1)) ||
        !std::isfinite(targets(i, 2)))
      return fail("target " + std::to_string(i) + " has a non-finite coordinate");
    if (!(masses[i] > 0) || !std::isfinite(masses[i]))
      return fail("target " + std::to_string(i) + " has mass " + fmt(masses[i]) +
                  " (masses must be positive and finite)");
  }
  if (opt.initial_weights.size() != 0) {
    if (opt.initial_weights.size() != n) return fail("initial_weights has the wrong size");
    if (!opt.initial_weights.allFinite()) return fail("initial_weights has a non-finite entry");
  }
  if (Index a, b; detail::find_coincident_rows(targets, a, b))
    return fail("targets " + std::to_string(a) + " and " + std::to_string(b) + " coincide at (" +
                fmt(targets(a, 0)) + ", " + fmt(targets(a, 1)) + ", " + fmt(targets(a, 2)) +
                "); merge them (summing their masses) first");
  // Renumbered along a Hilbert curve (memory locality of the cells, and each diagram built
  // in that order without a new spatial sort); results back in input order.
  const std::vector<Index> order = spatial_sort_order_3(targets);
  Points3 y;
  VectorXd m;
  SemiDiscreteOtOptions o;
  detail::sort_problem(order, targets, masses, opt, y, m, o);
  solve_ball_sorted(y, m, o, t_start, R);
  detail::unsort_result(R, order);
  detail::unsort_vector(R.weights_low, order);
  R.seconds = seconds_since(t_start);
  return R;
}

}  // namespace brenier
