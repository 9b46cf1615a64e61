// Volume-preserving and importance-driven maps of solids onto the ball: harmonic map,
// semi-discrete OT centroids in B³, mass correction, repair of inverted tets, volume polish.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "brenier/volume/volume_preserving.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>

#include <Eigen/Dense>

#include "brenier/core/error.h"
#include "brenier/core/timing.h"
#include "brenier/geometry/areas_volumes.h"
#include "brenier/mesh/surface_mesh.h"
#include "brenier/mesh/topology.h"
#include "brenier/ot/ball_ot.h"
#include "brenier/untangle/untangle.h"
#include "brenier/volume/volume_importance.h"

namespace brenier {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kBallVolume = 4.0 / 3.0 * std::numbers::pi;
/// OT retries from relaxed targets (20·4^k Laplacian sweeps, k < kRelaxAttempts).
constexpr int kRelaxAttempts = 5;
/// Rounds of repair passes b–d (volume_preserving.h, step 5), while each repairs something.
constexpr int kRepairRounds = 6;

/// For the vertex in slot k of a tet, the other slots (i, j, l) such that (k, i, j, l) is an
/// even permutation of (0, 1, 2, 3): 6·vol = (x_l − p)·((x_i − x_l) × (x_j − x_l)) with p the
/// vertex in slot k, so the volume is affine in p.
constexpr int kOthers[4][3] = {{1, 2, 3}, {0, 3, 2}, {3, 0, 1}, {2, 1, 0}};

double signed_volume(const Points3& X, const Tetrahedra& T, Index t) {
  const Vector3d a = X.row(T(t, 0)), b = X.row(T(t, 1)), c = X.row(T(t, 2)), d = X.row(T(t, 3));
  return (b - a).dot((c - a).cross(d - a)) / 6;
}

/// One tet of a vertex star as an affine function of the vertex position p:
/// vol(p) = a·(p − anchor).
struct StarTet {
  Index tet;
  Vector3d a, anchor;
};

/// Boundary faces folded over on S²: det[a, b, c] ≤ 0 for the outward face (a, b, c). A map
/// with every tet positive can still fold its boundary over itself along the sphere (an
/// interior vertex in the thin cap between a flipped face's plane and S²); such a map is not
/// injective, so these are counted and never created by the polish.
bool folded_on_sphere(const Points3& X, const std::array<Index, 3>& f) {
  return !(Vector3d(X.row(f[0])).dot(Vector3d(X.row(f[1])).cross(Vector3d(X.row(f[2])))) > 0);
}
Index folded_boundary_faces(const Points3& X, const std::vector<std::array<Index, 3>>& faces) {
  Index k = 0;
  for (const auto& f : faces) k += folded_on_sphere(X, f);
  return k;
}

/// The image being repaired and polished.
struct Work {
  const Tetrahedra* T = nullptr;
  Points3 X;
  std::vector<std::vector<std::pair<Index, int>>> vtets;  // (tet, slot) around each vertex
  std::vector<std::vector<Index>> nbrs;
  std::vector<char> boundary;
  /// Boundary faces (tet-vertex indices, outward): face (a, b, c) keeps its orientation on
  /// S² while det[a, b, c] > 0.
  std::vector<std::array<Index, 3>> faces;
  /// Per boundary vertex v, the other two corners (u, w) of each boundary face (v, u, w), in
  /// the face's outward order.
  std::vector<std::vector<std::array<Index, 2>>> fan;

  void star(Index v, std::vector<StarTet>& out) const {
    out.clear();
    for (auto [t, k] : vtets[v]) {
      const Vector3d xi = X.row((*T)(t, kOthers[k][0])), xj = X.row((*T)(t, kOthers[k][1]));
      const Vector3d xl = X.row((*T)(t, kOthers[k][2]));
      out.push_back({t, -(xi - xl).cross(xj - xl) / 6, xl});
    }
  }
  Index inverted() const {
    Index k = 0;
    for (Index t = 0; t < T->rows(); ++t)
      if (!(signed_volume(X, *T, t) > 0)) ++k;
    return k;
  }
  Index folded() const { return folded_boundary_faces(X, faces); }
  /// What the repair must bring to 0: inverted tets and boundary faces folded over on S².
  Index defects() const { return inverted() + folded(); }
};

/// Point of the boundary chart at x (on S²): normalize(x + u₀e₁ + u₁e₂).
struct SphereChart {
  Vector3d x, e1, e2;
  explicit SphereChart(const Vector3d& p) : x(p.normalized()) {
    e1 = x.unitOrthogonal();
    e2 = x.cross(e1).normalized();
  }
  Vector3d point(const Eigen::Vector2d& u) const { return (x + u[0] * e1 + u[1] * e2).normalized(); }
  /// Gradient in u of g·point(u).
  Eigen::Vector2d pull(const Eigen::Vector2d& u, const Vector3d& g) const {
    const Vector3d q = x + u[0] * e1 + u[1] * e2;
    const double r = q.norm();
    const Vector3d p = q / r;
    const Vector3d gt = (g - p * p.dot(g)) / r;
    return {gt.dot(e1), gt.dot(e2)};
  }
};

/// Smallest normalized height of the star at p (the distance of p above the planes of the
/// faces opposite it), and for interior vertices the distance to the sphere, with the
/// gradient of the active term.
double star_height(const std::vector<StarTet>& S, bool interior, const Vector3d& p, Vector3d* grad) {
  double lo = kInf;
  Vector3d g = Vector3d::Zero();
  for (const StarTet& s : S) {
    const double an = s.a.norm();
    if (!(an > 0)) continue;  // opposite face degenerate: no position of p helps
    const double h = s.a.dot(p - s.anchor) / an;
    if (h < lo) lo = h, g = s.a / an;
  }
  if (interior) {
    const double r = p.norm();
    if (1 - r < lo) {
      lo = 1 - r;
      g = r > 0 ? Vector3d(-p / r) : Vector3d::Zero();
    }
  }
  if (grad) *grad = g;
  return lo;
}

/// Untangling objective of the star at p: −Σ_t max(0, β − h_t(p)) over the normalized heights
/// h_t (and, for interior vertices, the distance to the sphere), concave; its gradient.
double star_untangle(const std::vector<StarTet>& S, bool interior, double beta, const Vector3d& p,
                     Vector3d* grad) {
  double f = 0;
  Vector3d g = Vector3d::Zero();
  for (const StarTet& s : S) {
    const double an = s.a.norm();
    if (!(an > 0)) continue;
    const double h = s.a.dot(p - s.anchor) / an;
    if (h < beta) f -= beta - h, g += s.a / an;
  }
  if (interior) {
    const double r = p.norm();
    if (1 - r < beta) {
      f -= beta - (1 - r);
      if (r > 0) g -= p / r;
    }
  }
  if (grad) *grad = g;
  return f;
}

Index star_inverted(const std::vector<StarTet>& S, const Vector3d& p) {
  Index k = 0;
  for (const StarTet& s : S)
    if (!(s.a.dot(p - s.anchor) > 0)) ++k;
  return k;
}

/// Maximizes a concave function of u ∈ R^D (value and a supergradient) by the ellipsoid
/// method from the ball of radius r0 around c; returns the best point seen and its value.
template <int D, class F>
std::pair<Eigen::Matrix<double, D, 1>, double> ellipsoid_max(const F& f,
                                                             Eigen::Matrix<double, D, 1> c,
                                                             double r0, int iterations) {
  using Vec = Eigen::Matrix<double, D, 1>;
  using Mat = Eigen::Matrix<double, D, D>;
  Mat P = r0 * r0 * Mat::Identity();
  Vec best = c;
  double fbest = -kInf;
  constexpr double n = D;
  for (int it = 0; it < iterations; ++it) {
    Vec g;
    const double val = f(c, &g);
    if (val > fbest) fbest = val, best = c;
    const Vec Pg = P * g;
    const double gPg = g.dot(Pg);
    if (!(gPg > 1e-30 * r0 * r0)) break;  // zero supergradient: c is a maximizer
    c += Pg / ((n + 1) * std::sqrt(gPg));
    P = n * n / (n * n - 1) * (P - 2 / (n + 1) * Pg * Pg.transpose() / gPg);
  }
  return {best, fbest};
}

/// One repair move of vertex v with its neighbours fixed. A star with inverted tets: the
/// position maximizing the untangling objective (margin β = 1 % of the star's size), kept
/// only if it inverts fewer of the star's tets, or as many with a better objective. Then (a
/// star with all tets positive) towards the Chebyshev centre of the kernel of the star (max
/// of the smallest normalized height, with the sphere for interior vertices), stopping where
/// the height reaches half the centre's, which raises the smallest height. Interior vertices
/// move in space, boundary vertices on S² in a tangent chart. Returns whether v moved.
bool kernel_move(Work& w, Index v, std::vector<StarTet>& S) {
  w.star(v, S);
  if (S.empty() || w.nbrs[v].empty()) return false;
  const bool interior = !w.boundary[v];
  const Vector3d x0 = w.X.row(v).transpose();
  Vector3d mean = Vector3d::Zero();
  for (Index u : w.nbrs[v]) mean += w.X.row(u).transpose();
  mean /= static_cast<double>(w.nbrs[v].size());
  double r0 = (x0 - mean).norm();
  for (Index u : w.nbrs[v]) r0 = std::max(r0, (w.X.row(u).transpose() - mean).norm());
  r0 *= 1.5;
  if (!(r0 > 0)) return false;
  const double beta = 0.01 * r0;
  const SphereChart chart(x0);
  // Position of a parameter point: itself (interior) or the chart point (boundary).
  auto place3 = [&](const Vector3d& u) { return u; };
  auto place2 = [&](const Eigen::Vector2d& u) { return chart.point(u); };
  Eigen::Vector2d mean2;
  {
    const Vector3d m = mean - chart.x * chart.x.dot(mean);
    mean2 = Eigen::Vector2d(m.dot(chart.e1), m.dot(chart.e2));
  }
  // Runs both steps in parameter space of dimension D.
  auto run = [&](auto dim, auto place, auto start, auto centre, auto pull) {
    constexpr int D = decltype(dim)::value;
    using Vec = Eigen::Matrix<double, D, 1>;
    Vec u = start;
    bool moved = false;
    Vector3d x = place(u);
    Index inv = star_inverted(S, x);
    if (inv > 0) {
      auto obj = [&](const Vec& p, Vec* g) {
        Vector3d g3;
        const Vector3d q = place(p);
        const double val = star_untangle(S, interior, beta, q, &g3);
        *g = pull(p, g3);
        return val;
      };
      const auto [ub, fb] = ellipsoid_max<D>(obj, centre, r0, D == 3 ? 160 : 100);
      const Vector3d xb = place(ub);
      const Index inv_b = star_inverted(S, xb);
      Vec dummy;
      if (inv_b < inv || (inv_b == inv && fb > obj(u, &dummy))) {
        u = ub, x = xb, inv = inv_b, moved = true;
      }
    }
    if (inv == 0) {
      const double fx = star_height(S, interior, x, nullptr);
      auto obj = [&](const Vec& p, Vec* g) {
        Vector3d g3;
        const double val = star_height(S, interior, place(p), &g3);
        *g = pull(p, g3);
        return val;
      };
      const auto [ub, fb] = ellipsoid_max<D>(obj, centre, r0, D == 3 ? 160 : 100);
      if (fb > fx && fb > 0) {
        // f is concave along [u, ub] (interior; nearly so in the chart): the points where it
        // reaches ½·fb form an interval ending at ub; take its start.
        double lo = 0, hi = 1;
        for (int k = 0; k < 40; ++k) {
          const double mid = 0.5 * (lo + hi);
          if (star_height(S, interior, place(Vec(u + mid * (ub - u))), nullptr) >= 0.5 * fb) hi = mid;
          else lo = mid;
        }
        Vec t = u + hi * (ub - u);
        if (!(star_height(S, interior, place(t), nullptr) > fx)) t = ub;
        u = t, x = place(t), moved = true;
      }
    }
    if (moved) w.X.row(v) = x.transpose();
    return moved;
  };
  if (interior)
    return run(std::integral_constant<int, 3>{}, place3, x0, mean,
               [](const Vector3d&, const Vector3d& g) { return g; });
  return run(std::integral_constant<int, 2>{}, place2, Eigen::Vector2d(0, 0), mean2,
             [&](const Eigen::Vector2d& u, const Vector3d& g) { return chart.pull(u, g); });
}

struct RepairStats {
  long moves = 0;
  int rings = 0;
};

/// Untangling: rounds of kernel moves over the vertices of inverted tets grown by `ring`
/// rings, the ring grown when `rounds` rounds did not repair everything.
RepairStats untangle(Work& w, int rounds, int max_rings) {
  RepairStats st;
  const Index n = w.X.rows(), m = w.T->rows();
  std::vector<StarTet> S;
  std::vector<char> in(n);
  for (int ring = 0; ring <= max_rings; ++ring) {
    st.rings = ring;
    for (int r = 0; r < rounds; ++r) {
      std::fill(in.begin(), in.end(), 0);
      std::vector<Index> set;
      for (Index t = 0; t < m; ++t)
        if (!(signed_volume(w.X, *w.T, t) > 0))
          for (int k = 0; k < 4; ++k)
            if (!in[(*w.T)(t, k)]) in[(*w.T)(t, k)] = 1, set.push_back((*w.T)(t, k));
      if (set.empty()) return st;
      for (int g = 0; g < ring; ++g) {
        const std::size_t end = set.size();
        for (std::size_t i = 0; i < end; ++i)
          for (Index u : w.nbrs[set[i]])
            if (!in[u]) in[u] = 1, set.push_back(u);
      }
      long moved = 0;
      for (Index v : set)
        if (kernel_move(w, v, S)) ++moved;
      st.moves += moved;
      if (moved == 0) break;
    }
    if (w.inverted() == 0) return st;
  }
  return st;
}

/// Inverted tets of (X, T) whose four vertices are all on the boundary.
Index inverted_boundary_tets(const Points3& X, const Tetrahedra& T,
                             const std::vector<char>& boundary) {
  Index k = 0;
  for (Index t = 0; t < T.rows(); ++t)
    if (boundary[T(t, 0)] && boundary[T(t, 1)] && boundary[T(t, 2)] && boundary[T(t, 3)] &&
        !(signed_volume(X, T, t) > 0))
      ++k;
  return k;
}

/// Boundary pass of the repair, for inverted tets with all four vertices on S²: such a tet
/// keeps its sign whatever the interior does (with vertices on S² it is positive iff its
/// fourth vertex lies outside the spherical circumcircle of a boundary face, a Delaunay-like
/// condition on the sphere's triangulation). The boundary vertices are moved on S² by the
/// kernel moves of `untangle` against the constraints that involve boundary vertices only:
/// the tets with all four vertices on the boundary, and for each boundary face the cone tet
/// with the origin in place of its tet's fourth vertex (positive iff the face keeps its
/// orientation on the sphere). Interior tets are ignored here (the interior pass follows).
RepairStats slide_boundary(Work& w, int rounds, int max_rings) {
  const Tetrahedra& T = *w.T;
  const Index n = w.X.rows(), m = T.rows();
  std::vector<std::array<Index, 4>> ext;
  for (const auto& f : w.faces) ext.push_back({n, f[0], f[1], f[2]});  // n: the origin
  for (Index t = 0; t < m; ++t)
    if (w.boundary[T(t, 0)] && w.boundary[T(t, 1)] && w.boundary[T(t, 2)] && w.boundary[T(t, 3)])
      ext.push_back({T(t, 0), T(t, 1), T(t, 2), T(t, 3)});
  Tetrahedra TE(static_cast<Index>(ext.size()), 4);
  for (std::size_t i = 0; i < ext.size(); ++i)
    for (int k = 0; k < 4; ++k) TE(static_cast<Index>(i), k) = ext[i][k];

  Work bw;
  bw.T = &TE;
  bw.X.resize(n + 1, 3);
  bw.X.topRows(n) = w.X;
  bw.X.row(n).setZero();
  bw.vtets.assign(n + 1, {});
  bw.nbrs.assign(n + 1, {});
  for (Index t = 0; t < TE.rows(); ++t)
    for (int k = 0; k < 4; ++k) {
      if (TE(t, k) == n) continue;
      bw.vtets[TE(t, k)].push_back({t, k});
      for (int j = 0; j < 4; ++j)
        if (j != k && TE(t, j) != n) bw.nbrs[TE(t, k)].push_back(TE(t, j));
    }
  for (auto& nb : bw.nbrs) {
    std::sort(nb.begin(), nb.end());
    nb.erase(std::unique(nb.begin(), nb.end()), nb.end());
  }
  bw.boundary.assign(n + 1, 1);
  bw.boundary[n] = 0;  // the origin: no neighbours, never moved
  const RepairStats st = untangle(bw, rounds, max_rings);
  for (Index v = 0; v < n; ++v)
    if (w.boundary[v]) w.X.row(v) = bw.X.row(v);
  return st;
}

/// Pass c of the repair: the foldover-free untangler (untangle/untangle.h) on the vertices
/// within `rings` rings of the inverted tets (all vertices when rings < 0), every other vertex
/// fixed, the tets that touch a free vertex as its mesh. Boundary vertices of that region are
/// fixed too unless `slide`: then they slide on S² (SlidingConstraints), which is what an
/// inverted tet with three corners on a face folded on the sphere needs. Reference of tet t:
/// tet t of `shape` scaled to the volume target_t.
struct InteriorUntangle {
  Index free_vertices = 0, sliding_vertices = 0, tets = 0;
  UntangleResult result;
};
InteriorUntangle untangle_interior(Work& w, const Points3& shape, const VectorXd& target,
                                   int rings, bool slide, bool current_reference,
                                   const UntangleOptions& options, double order_weight,
                                   bool keep_only_if_better = true) {
  const Tetrahedra& T = *w.T;
  const Index n = w.X.rows(), m = T.rows();
  InteriorUntangle out;
  std::vector<char> freev(n, 0);
  std::vector<Index> set;
  auto movable = [&](Index v) { return slide || !w.boundary[v]; };
  if (rings < 0) {
    for (Index v = 0; v < n; ++v)
      if (movable(v) && !w.vtets[v].empty()) freev[v] = 1, set.push_back(v);
  } else {
    auto seed = [&](Index v) {
      if (movable(v) && !freev[v]) freev[v] = 1, set.push_back(v);
    };
    for (Index t = 0; t < m; ++t)
      if (!(signed_volume(w.X, T, t) > 0))
        for (int k = 0; k < 4; ++k) seed(T(t, k));
    // a boundary face folded over on S² (its tets may all be positive): its corners, which
    // the order elements of the sliding boundary unfold
    if (slide)
      for (const auto& f : w.faces)
        if (folded_on_sphere(w.X, f))
          for (Index v : f) seed(v);
    for (int g = 0; g < rings; ++g) {
      const std::size_t end = set.size();
      for (std::size_t i = 0; i < end; ++i)
        for (Index u : w.nbrs[set[i]])
          if (movable(u) && !freev[u]) freev[u] = 1, set.push_back(u);
    }
  }
  if (set.empty()) return out;
  // The local mesh: tets with a free vertex, their vertices renumbered.
  std::vector<Index> local(n, -1), global;
  std::vector<Index> tets;
  for (Index t = 0; t < m; ++t) {
    bool touches = false;
    for (int k = 0; k < 4; ++k) touches = touches || freev[T(t, k)];
    if (!touches) continue;
    tets.push_back(t);
    for (int k = 0; k < 4; ++k)
      if (local[T(t, k)] < 0) {
        local[T(t, k)] = static_cast<Index>(global.size());
        global.push_back(T(t, k));
      }
  }
  const Index nl = static_cast<Index>(global.size()), ml = static_cast<Index>(tets.size());
  Points3 X(nl, 3), S(nl, 3);
  std::vector<char> fixed(nl);
  for (Index i = 0; i < nl; ++i) {
    X.row(i) = w.X.row(global[i]);
    S.row(i) = shape.row(global[i]);
    fixed[i] = !freev[global[i]];
  }
  Tetrahedra TL(ml, 4);
  std::vector<double> vol(ml);
  for (Index i = 0; i < ml; ++i) {
    for (int k = 0; k < 4; ++k) TL(i, k) = local[T(tets[i], k)];
    vol[i] = target[tets[i]];
  }
  std::vector<Eigen::Matrix3d> ref = scaled_reference_tetrahedra(S, TL, vol);
  if (current_reference)
    for (Index i = 0; i < ml; ++i) {
      Eigen::Matrix3d D;
      for (int k = 0; k < 3; ++k) D.col(k) = (X.row(TL(i, k + 1)) - X.row(TL(i, 0))).transpose();
      if (D.determinant() > 1e-3 * 6 * vol[i]) ref[i] = D;
    }
  SlidingConstraints sliding;
  if (slide) {
    sliding.on.assign(nl, -1);
    sliding.center.push_back(Vector3d::Zero());
    sliding.radius.push_back(1.0);
    sliding.order_weight = order_weight;
    for (Index i = 0; i < nl; ++i)
      if (!fixed[i] && w.boundary[global[i]]) sliding.on[i] = 0, ++out.sliding_vertices;
  }
  const Index before = w.defects();
  out.result = untangle_tetrahedra(X, TL, ref, fixed, {}, options, sliding);
  out.free_vertices = static_cast<Index>(set.size());
  out.tets = ml;
  // Sliding vertices exactly on S² (the untangler keeps them there up to rounding).
  for (Index i = 0; i < nl; ++i)
    if (slide && sliding.on[i] == 0) {
      const double r = X.row(i).norm();
      if (r > 0) X.row(i) /= r;
    }
  // Kept only if it leaves fewer inverted tets and folded boundary faces (the untangler
  // returns its best state, which need not beat the start when it cannot untangle), unless
  // the caller judges it after further moves.
  if (!X.allFinite()) return out;
  const Points3 keep = w.X;
  for (Index i = 0; i < nl; ++i)
    if (!fixed[i]) w.X.row(global[i]) = X.row(i);
  if (keep_only_if_better && w.defects() >= before) w.X = keep;
  return out;
}

struct PolishStats {
  long moves = 0;
  int sweeps = 0;
};

/// Newton step −H⁻¹g with H's eigenvalues floored at 1e-8 of the largest (H positive
/// semidefinite: Gauss–Newton).
template <int N>
Eigen::Matrix<double, N, 1> floored_newton_step(const Eigen::Matrix<double, N, N>& H,
                                                const Eigen::Matrix<double, N, 1>& g) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> es(H);
  Eigen::Matrix<double, N, 1> lam = es.eigenvalues();
  const double floor = std::max(1e-8 * std::abs(lam.maxCoeff()), 1e-300);
  for (int k = 0; k < N; ++k) lam[k] = std::max(lam[k], floor);
  return -es.eigenvectors() * (lam.cwiseInverse().asDiagonal() * (es.eigenvectors().transpose() * g));
}

/// Nonlinear Gauss–Seidel on Σ_t log²(v_t/τ_t), τ_t = target_t·(image volume at the start of
/// the sweep): interior vertices move in space (their star keeps its volume), boundary vertices
/// (when `move_boundary`) on S² in a tangent chart (see the header).
PolishStats polish(Work& w, const VectorXd& target, int sweeps, double tolerance,
                   bool move_boundary) {
  PolishStats st;
  const Index n = w.X.rows(), m = w.T->rows();
  auto image_volume = [&] {
    double total = 0;
    for (Index t = 0; t < m; ++t) total += signed_volume(w.X, *w.T, t);
    return total;
  };
  double total = image_volume();
  if (!(total > 0)) return st;
  std::vector<StarTet> S;
  std::vector<std::array<Index, 2>> keep;  // per vertex: its unfolded boundary faces
  double prev = log_volume_deviation(w.X, *w.T, target);
  // Active set: a sweep visits the vertices that moved in the last sweep or have a neighbour
  // that did (a vertex with an unchanged star would find the same step, or none, again).
  std::vector<char> active(n, 1), next(n, 0);
  for (int sw = 0; sw < sweeps; ++sw) {
    for (Index v = 0; v < n; ++v) {
      const bool on_boundary = w.boundary[v];
      if (!active[v] || (on_boundary && !move_boundary) || w.vtets[v].empty()) continue;
      w.star(v, S);
      const Vector3d x = w.X.row(v).transpose();
      bool ok = true;
      for (const StarTet& s : S)
        if (!(s.a.dot(x - s.anchor) > 0)) ok = false;
      if (!ok) continue;  // inverted star: left as reported
      // Boundary faces around v that are unfolded on S² stay so (folded ones are left).
      keep.clear();
      if (on_boundary)
        for (const auto& [a, b] : w.fan[v])
          if (x.dot(Vector3d(w.X.row(a)).cross(Vector3d(w.X.row(b)))) > 0) keep.push_back({a, b});
      double scale = 0;
      for (Index u : w.nbrs[v]) scale += (w.X.row(u).transpose() - x).norm();
      scale /= static_cast<double>(w.nbrs[v].size());
      // A tet stays above a height of 1e-12 of the star's size, far above the rounding of
      // its volume (at height 0 the two volume formulas may disagree in sign).
      auto energy = [&](const Vector3d& p) {
        if (!on_boundary && !(p.norm() < 1)) return kInf;
        for (const auto& [a, b] : keep)
          if (!(p.dot(Vector3d(w.X.row(a)).cross(Vector3d(w.X.row(b)))) > 0)) return kInf;
        double e = 0;
        for (const StarTet& s : S) {
          const double vol = s.a.dot(p - s.anchor);
          if (!(vol > 1e-12 * scale * s.a.norm())) return kInf;
          if (!(target[s.tet] > 0)) continue;
          const double l = std::log(vol / (target[s.tet] * total));
          e += l * l;
        }
        return e;
      };
      const double e0 = energy(x);
      if (!std::isfinite(e0)) continue;
      Vector3d g = Vector3d::Zero();
      Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
      for (const StarTet& s : S) {
        if (!(target[s.tet] > 0)) continue;
        const double vol = s.a.dot(x - s.anchor);
        const double l = std::log(vol / (target[s.tet] * total));
        g += 2 * l / vol * s.a;
        H += 2 / (vol * vol) * s.a * s.a.transpose();
      }
      // Gauss–Newton step in the vertex's parameters: space (3) or the sphere's tangent
      // plane at x (2; the chart's derivative at u = 0 is [e1 e2] since |x| = 1).
      std::optional<SphereChart> chart;
      Eigen::Vector2d d2 = Eigen::Vector2d::Zero();
      Vector3d d3 = Vector3d::Zero();
      double len = 0;
      if (on_boundary) {
        chart.emplace(x);
        Eigen::Matrix<double, 3, 2> E;
        E << chart->e1, chart->e2;
        d2 = floored_newton_step<2>(E.transpose() * H * E, E.transpose() * g);
        len = d2.norm();
      } else {
        d3 = floored_newton_step<3>(H, g);
        len = d3.norm();
      }
      if (!(len > 0) || !std::isfinite(len)) continue;
      if (len > 0.3 * scale) {
        d2 *= 0.3 * scale / len;
        d3 *= 0.3 * scale / len;
      }
      auto trial = [&](double step) {
        return on_boundary ? chart->point(step * d2) : Vector3d(x + step * d3);
      };
      double step = 1;
      for (int k = 0; k < 12; ++k, step *= 0.5) {
        const Vector3d p = trial(step);
        const double e1 = energy(p);
        if (e1 < e0) {
          w.X.row(v) = p.transpose();
          ++st.moves;
          // A move that lowers the star's energy by more than 0.1 % keeps the vertex and its
          // neighbours active (on hand: 2/3 of the polish time for +1 % logV against 1e-9).
          if (e0 - e1 > 1e-3 * e0) {
            next[v] = 1;
            for (Index u : w.nbrs[v]) next[u] = 1;
          }
          break;
        }
      }
    }
    ++st.sweeps;
    active.swap(next);
    std::fill(next.begin(), next.end(), 0);
    if (std::find(active.begin(), active.end(), 1) == active.end()) break;
    total = image_volume();
    const double cur = log_volume_deviation(w.X, *w.T, target);
    if (prev - cur < tolerance) break;
    prev = cur;
  }
  return st;
}

/// Tets grouped by importance weight: one group per distinct weight when there are at most
/// kMaxWeightGroups of them (regions), else kWeightBins groups of about equal tet counts in
/// the order of the weights (a continuous field). No groups when all weights are equal.
struct ImportanceGroups {
  std::vector<int> of;  // group of each tet
  std::vector<ImportanceGroupShare> shares;  // weight range and tet count filled in
  bool empty() const { return shares.empty(); }
};
constexpr std::size_t kMaxWeightGroups = 32;
constexpr Index kWeightBins = 16;

ImportanceGroups importance_groups(const VectorXd& importance) {
  ImportanceGroups G;
  const Index m = importance.size();
  if (m == 0) return G;
  std::vector<double> vals(importance.data(), importance.data() + m);
  std::sort(vals.begin(), vals.end());
  vals.erase(std::unique(vals.begin(), vals.end()), vals.end());
  if (vals.size() < 2) return G;
  G.of.assign(m, 0);
  if (vals.size() <= kMaxWeightGroups) {
    G.shares.resize(vals.size());
    for (std::size_t g = 0; g < vals.size(); ++g) G.shares[g].weight_min = G.shares[g].weight_max = vals[g];
    for (Index t = 0; t < m; ++t)
      G.of[t] = static_cast<int>(std::lower_bound(vals.begin(), vals.end(), importance[t]) - vals.begin());
  } else {
    std::vector<Index> order(m);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](Index a, Index b) { return importance[a] < importance[b]; });
    G.shares.resize(kWeightBins);
    for (Index r = 0; r < m; ++r) G.of[order[r]] = static_cast<int>(r * kWeightBins / m);
    for (auto& g : G.shares) g.weight_min = kInf, g.weight_max = -kInf;
    for (Index t = 0; t < m; ++t) {
      auto& g = G.shares[G.of[t]];
      g.weight_min = std::min(g.weight_min, importance[t]);
      g.weight_max = std::max(g.weight_max, importance[t]);
    }
  }
  for (Index t = 0; t < m; ++t) ++G.shares[G.of[t]].tets;
  return G;
}

/// Wanted (Σ q) and achieved (Σ signed image volume / total) share of each group.
std::vector<ImportanceGroupShare> group_shares(const Points3& X, const Tetrahedra& T,
                                               const VectorXd& q, const ImportanceGroups& G) {
  std::vector<ImportanceGroupShare> out = G.shares;
  double total = 0;
  for (Index t = 0; t < T.rows(); ++t) {
    const double v = signed_volume(X, T, t);
    total += v;
    out[G.of[t]].wanted += q[t];
    out[G.of[t]].achieved += v;
  }
  for (auto& g : out) g.achieved = total != 0 ? g.achieved / total : 0.0;
  return out;
}

/// Vertex volumes of the image (positive parts), scaled to total `measure`.
VectorXd image_vertex_volumes(const Points3& X, const Tetrahedra& T, double measure) {
  VectorXd alpha = VectorXd::Zero(X.rows());
  for (Index t = 0; t < T.rows(); ++t) {
    const double v = std::max(signed_volume(X, T, t), 0.0) / 4;
    for (int k = 0; k < 4; ++k) alpha[T(t, k)] += v;
  }
  const double s = alpha.sum();
  if (s > 0) alpha *= measure / s;
  return alpha;
}

}  // namespace

double log_volume_deviation(const Points3& image, const Tetrahedra& T, const VectorXd& share,
                            double* sd) {
  const Index m = T.rows();
  VectorXd v(m);
  double total = 0, qs = 0;
  for (Index t = 0; t < m; ++t) {
    v[t] = std::abs(signed_volume(image, T, t));
    if (v[t] > 0 && share[t] > 0 && std::isfinite(v[t])) total += v[t], qs += share[t];
  }
  double s = 0, s2 = 0;
  Index k = 0;
  for (Index t = 0; t < m; ++t) {
    if (!(v[t] > 0) || !(share[t] > 0) || !std::isfinite(v[t])) continue;
    const double l = std::abs(std::log((v[t] / total) / (share[t] / qs)));
    s += l, s2 += l * l;
    ++k;
  }
  if (k == 0) {
    if (sd) *sd = 0;
    return kInf;
  }
  const double mean = s / k;
  if (sd) *sd = std::sqrt(std::max(0.0, s2 / k - mean * mean));
  return mean;
}

Index count_inverted_tets(const Points3& image, const Tetrahedra& T) {
  Index k = 0;
  for (Index t = 0; t < T.rows(); ++t)
    if (!(signed_volume(image, T, t) > 0)) ++k;
  return k;
}

VolumePreservingResult volume_preserving_map(const TetMesh& mesh,
                                             const VolumePreservingOptions& options) {
  const auto t0 = Clock::now();
  validate(mesh, "volume-preserving map input");
  BoundaryMap boundary = map_boundary(mesh, VolumeCodomain::Ball, options.boundary);
  VolumePreservingResult R = volume_preserving_map(mesh, boundary, options);
  R.boundary_seconds = boundary.seconds;
  R.seconds = elapsed_seconds(t0);
  return R;
}

VolumePreservingResult volume_preserving_map(const TetMesh& mesh, const BoundaryMap& boundary,
                                             const VolumePreservingOptions& options) {
  const auto t0 = Clock::now();
  validate(mesh, "volume-preserving map input");
  if (boundary.codomain != VolumeCodomain::Ball)
    throw InputError("volume-preserving map: the codomain must be the ball (got " +
                     std::string(to_string(boundary.codomain)) + ")");
  const Index n = mesh.num_vertices(), m = mesh.num_tets();
  VolumePreservingResult R;
  R.boundary = boundary;
  R.boundary_seconds = boundary.seconds;
  R.tets = positively_oriented(mesh.V, mesh.T, &R.flipped_source_tets);
  const Tetrahedra& T = R.tets;
  R.tet_share = wanted_tet_shares(mesh.V, T, options.tet_importance);
  const VectorXd& q = R.tet_share;

  // 1. harmonic map
  const auto th = Clock::now();
  VolumeMapOptions vo;
  vo.method = VolumeMethod::Harmonic;
  vo.solver = options.harmonic_solver;
  const VolumeMapResult H = harmonic_volume_map(mesh, boundary, vo);
  R.harmonic_image = H.image;
  R.harmonic_seconds = elapsed_seconds(th);
  if (!R.harmonic_image.allFinite() || R.harmonic_image.rows() != n)
    throw NumericalError("harmonic map produced non-finite positions");
  R.log_volume_harmonic = log_volume_deviation(R.harmonic_image, T, q, &R.log_volume_harmonic_sd);
  R.stages.push_back({"harmonic", R.log_volume_harmonic, R.log_volume_harmonic_sd,
                      count_inverted_tets(R.harmonic_image, T), 0, 0, R.harmonic_seconds});

  Work w;
  w.T = &T;
  w.X = R.harmonic_image;
  w.vtets.assign(n, {});
  w.nbrs.assign(n, {});
  for (Index t = 0; t < m; ++t)
    for (int k = 0; k < 4; ++k) {
      w.vtets[T(t, k)].push_back({t, k});
      for (int j = 0; j < 4; ++j)
        if (j != k) w.nbrs[T(t, k)].push_back(T(t, j));
    }
  for (auto& nb : w.nbrs) {
    std::sort(nb.begin(), nb.end());
    nb.erase(std::unique(nb.begin(), nb.end()), nb.end());
  }
  w.boundary.assign(n, 0);
  for (Index v : boundary.vertices) w.boundary[v] = 1;
  {
    std::vector<Index> to_tet;
    // Outward with respect to the positively oriented tets T (mesh.T may have flipped ones).
    const SurfaceMesh surface = boundary_surface(TetMesh{mesh.V, T}, &to_tet);
    w.fan.assign(n, {});
    for (Index f = 0; f < surface.num_faces(); ++f) {
      const std::array<Index, 3> c{to_tet[surface.F(f, 0)], to_tet[surface.F(f, 1)],
                                   to_tet[surface.F(f, 2)]};
      w.faces.push_back(c);
      for (int r = 0; r < 3; ++r) w.fan[c[r]].push_back({c[(r + 1) % 3], c[(r + 2) % 3]});
    }
  }

  // 2. masses
  VectorXd nu0 = VectorXd::Zero(n);
  for (Index t = 0; t < m; ++t)
    for (int k = 0; k < 4; ++k) nu0[T(t, k)] += q[t] / 4 * kBallVolume;
  for (Index i = 0; i < n; ++i)
    if (!(nu0[i] > 0)) nu0[i] = 1e-300;  // unreferenced vertex (validate allows it)
  R.vertex_mass = nu0;

  // 3–4. OT, centroids, mass corrections
  SemiDiscreteOtOptions oto = options.ot;
  oto.coincident = CoincidentTargets::Refuse;
  VectorXd weights, nu = nu0;
  Points3 best_X;
  double best_log = kInf, best_sd = 0;
  Index best_inverted = std::numeric_limits<Index>::max();
  const int solves = 1 + std::max(0, options.mass_corrections);
  // Targets too crowded for the OT to start or converge (the sphere map squeezes
  // protrusions by orders of magnitude): retried from the harmonic image relaxed by
  // uniform-Laplacian Gauss–Seidel sweeps, which keeps its order, not F. The first attempt
  // keeps the boundary fixed; the later ones also relax the boundary vertices on S² (mean of
  // their boundary neighbours, projected), for sphere maps whose faces collapsed to points
  // (on man, a third of them), where the boundary targets themselves coincide.
  Points3 targets = R.harmonic_image;
  auto relaxed = [&](int sweeps, bool move_boundary) {
    Points3 P = R.harmonic_image;
    for (int k = 0; k < sweeps; ++k)
      for (Index v = 0; v < n; ++v) {
        if (w.nbrs[v].empty() || (w.boundary[v] && !move_boundary)) continue;
        Vector3d c = Vector3d::Zero();
        int cnt = 0;
        for (Index u : w.nbrs[v])
          if (!w.boundary[v] || w.boundary[u]) c += P.row(u).transpose(), ++cnt;
        if (cnt == 0) continue;
        c /= cnt;
        if (w.boundary[v]) {
          if (!(c.norm() > 0)) continue;
          c.normalize();
        }
        P.row(v) = c.transpose();
      }
    return P;
  };
  int relax_attempts = 0, first_iterations = 0;
  for (int s = 0; s < solves; ++s) {
    const auto ts = Clock::now();
    oto.initial_weights = weights;
    // A correction starts from the previous weights: one that needs more Newton iterations
    // than the first solve did (crowded targets asked for very different masses) is given up.
    oto.max_iterations = s == 0 ? options.ot.max_iterations
                                : std::min(options.ot.max_iterations, std::max(first_iterations, 10));
    // Nor may it fall back on mass continuation (ball_ot.h: at most 12 step halvings): a
    // correction whose Newton steps cannot be taken is far from the previous weights, and on
    // armadillo such a failing continuation cost more than the first solve.
    if (s > 0) oto.max_step_halvings = std::min(options.ot.max_step_halvings, 12);
    const BallOtResult ot = solve_ball_ot(targets, nu, oto);
    R.ot_attempts.push_back({s > 0 ? "correction " + std::to_string(s)
                             : relax_attempts == 0
                                 ? std::string("harmonic image")
                                 : "relaxed (" + std::to_string(R.relaxed_target_sweeps) + " sweeps)",
                             ot.iterations, ot.diagrams, ot.max_relative_error, ot.seconds,
                             ot.status.ok ? std::string("ok") : ot.status.message, ot.stages});
    if (s == 0) first_iterations = ot.iterations;
    ++R.ot_solves;
    R.ot_iterations += ot.iterations;
    R.ot_seconds += ot.seconds;
    R.ot_continuation_stages += ot.continuation_stages;
    // A first solve that stopped short of the tolerance but close to it (1e-2) is kept, with
    // a warning, rather than retried from relaxed targets. A correction must converge: it is
    // kept only for a better logV, and its mass error would become the map's.
    const bool finite = ot.centroid.rows() == n && ot.centroid.allFinite();
    bool ok = ot.status.ok && finite;
    if (!ot.status.ok && finite && s == 0 && ot.max_relative_error < 1e-2) {
      R.warnings.push_back("OT stopped at max relative mass error " +
                           std::to_string(ot.max_relative_error) + ": " + ot.status.message);
      ok = true;
    }
    if (!ok && s == 0 && relax_attempts < kRelaxAttempts) {
      const int sweeps = 20 << (2 * relax_attempts);
      ++relax_attempts;
      R.warnings.push_back("OT to the harmonic image failed (" + ot.status.message +
                           "); retrying with targets relaxed by " + std::to_string(sweeps) +
                           " Laplacian sweeps" +
                           (relax_attempts > 1 ? " (boundary on the sphere included)" : ""));
      R.relaxed_target_sweeps = sweeps;
      targets = relaxed(sweeps, relax_attempts > 1);
      weights = VectorXd();
      s = -1;
      continue;
    }
    if (!ok) {
      if (s == 0)
        throw NumericalError("semi-discrete OT from the ball to the harmonic image failed: " +
                             ot.status.message + " (max relative mass error " +
                             std::to_string(ot.max_relative_error) + ")");
      R.warnings.push_back("mass correction " + std::to_string(s) +
                           " stopped: OT failed: " + ot.status.message);
      break;
    }
    weights = ot.weights;
    w.X = ot.centroid;
    if (options.boundary_on_sphere)
      for (Index v : boundary.vertices) {
        const double r = w.X.row(v).norm();
        if (r > 0) w.X.row(v) /= r;
      }
    double sd = 0;
    const double la = log_volume_deviation(w.X, T, q, &sd);
    const Index inv = w.inverted();
    R.stages.push_back({s == 0 ? "ot" : "ot+correction " + std::to_string(s), la, sd, inv,
                        ot.max_relative_error, ot.iterations, elapsed_seconds(ts)});
    if (la < best_log || (la == best_log && inv < best_inverted)) {
      best_log = la, best_sd = sd, best_inverted = inv, best_X = w.X;
      R.ot_max_relative_error = ot.max_relative_error;
      R.ot_rms_relative_error = ot.rms_relative_error;
      R.ot_cost = ot.cost;
      R.ot_start = ot.start;
      R.ot_kept_solve = s;
    }
    if (s + 1 < solves) {
      const VectorXd alpha = image_vertex_volumes(w.X, T, kBallVolume);
      for (Index i = 0; i < n; ++i)
        if (alpha[i] > 0) nu[i] *= std::pow(nu0[i] / alpha[i], options.correction_exponent);
      nu *= kBallVolume / nu.sum();
    }
  }
  w.X = best_X;
  R.image_ot = best_X;
  R.log_volume_ot = best_log, R.log_volume_ot_sd = best_sd;
  R.inverted_before_repair = best_inverted;

  // 5. repair
  if (best_inverted > 0 || w.folded() > 0) {
    const auto tu = Clock::now();
    auto stage = [&](const std::string& name, const Clock::time_point& ts) {
      double sd = 0;
      const double la = log_volume_deviation(w.X, T, q, &sd);
      R.stages.push_back({name, la, sd, w.inverted(), 0, 0, elapsed_seconds(ts)});
    };
    R.inverted_boundary_before_repair = inverted_boundary_tets(w.X, T, w.boundary);
    double total = 0;
    for (Index t = 0; t < m; ++t) total += signed_volume(w.X, T, t);
    const VectorXd target = q * (total > 0 ? total : kBallVolume);
    const Points3& shape = options.untangle_input_shape ? mesh.V : R.harmonic_image;
    // 5. whole-mesh foldover-free stage: every vertex free, the boundary sliding on S²
    if (options.global_untangle) {
      const auto ts = Clock::now();
      InteriorUntangle iu = untangle_interior(w, shape, target, -1, true, false,
                                              options.global_untangle_options,
                                              options.global_untangle_order_weight);
      stage("untangle whole mesh", ts);
      R.repair_start = "ot";
      // Many defects left: the same stage from the harmonic image (its boundary is the sphere
      // map, on S²), the repair going on from whichever leaves fewer (a tie keeps the OT map).
      // On man the OT map inverts 34 940 tets and folds 4 146 boundary faces where the
      // harmonic map inverts 7 717 and folds none; from it the whole-mesh stage leaves 1 417
      // inverted tets against 5 781, and the repair (without step f) ends with 22 against 38.
      if (options.global_untangle_harmonic_start >= 0 &&
          static_cast<double>(w.defects()) > options.global_untangle_harmonic_start * m) {
        const auto th = Clock::now();
        const Points3 from_ot = w.X;
        const Index ot_defects = w.defects();
        w.X = R.harmonic_image;
        InteriorUntangle ih = untangle_interior(w, shape, target, -1, true, false,
                                                options.global_untangle_options,
                                                options.global_untangle_order_weight);
        stage("untangle whole mesh from the harmonic image", th);
        // The kept run's figures, with the iterations of both
        const bool harmonic_better = w.defects() < ot_defects;
        UntangleResult& kept = harmonic_better ? ih.result : iu.result;
        const UntangleResult& other = harmonic_better ? iu.result : ih.result;
        kept.lbfgs_iterations += other.lbfgs_iterations;
        kept.outer_iterations += other.outer_iterations;
        kept.evaluations += other.evaluations;
        if (harmonic_better) {
          iu = ih;
          R.repair_start = "harmonic image";
        } else {
          w.X = from_ot;
        }
      }
      R.global_untangle = iu.result;
      UntangleOptions region = options.global_untangle_options;
      region.max_outer_iterations = options.global_untangle_region_outer;
      Index movable = 0;
      for (Index v = 0; v < n; ++v) movable += !w.vtets[v].empty();
      auto region_run = [&](int rings, double order_weight) {
        const auto tr = Clock::now();
        const InteriorUntangle ir =
            untangle_interior(w, shape, target, std::max(rings, 0), true, false, region,
                              order_weight);
        R.global_untangle.lbfgs_iterations += ir.result.lbfgs_iterations;
        R.global_untangle.outer_iterations += ir.result.outer_iterations;
        R.global_untangle.evaluations += ir.result.evaluations;
        ++R.global_untangle_region_runs;
        std::ostringstream name;
        name << "untangle whole-mesh energy, " << rings << " rings, order weight " << order_weight;
        stage(name.str(), tr);
        return ir;
      };
      for (int rings : options.global_untangle_rings) {
        if (w.defects() == 0) break;
        const Index before = w.defects();
        const Points3 start = w.X;
        const InteriorUntangle ir = region_run(rings, options.global_untangle_order_weight);
        // A run that left boundary faces folded, or repaired nothing, under the weak order
        // barrier is run again from the same start under the strong one, and the better of
        // the two kept: on man the weak barrier leaves the boundary folded (227 tets inverted
        // and 58 faces folded at the end, against 38 and 1), on armadillo and bunny00 the
        // strong one repairs less (13 → 13 against 13 → 0; 75 → 33 against 75 → 19).
        if ((w.folded() > 0 || w.defects() >= before) &&
            options.boundary_order_weight != options.global_untangle_order_weight) {
          const Points3 weak = w.X;
          const Index weak_defects = w.defects();
          w.X = start;
          region_run(rings, options.boundary_order_weight);
          if (w.defects() >= weak_defects) w.X = weak;
        }
        // A region of (nearly) every vertex was the whole mesh: more rings would rerun the
        // same problem from ε = 1 (man: 184 s, 222 inverted tets before and after).
        if (ir.free_vertices >= 0.95 * static_cast<double>(movable)) break;
      }
      R.global_untangle.inverted_after = w.inverted();
      R.global_untangle_seconds = elapsed_seconds(ts);
    }
    // 5a. kernel moves of single vertices (boundary ones on S²), which repair most
    if (options.local_repair && w.inverted() > 0) {
      const auto ts = Clock::now();
      const RepairStats rs = untangle(w, options.untangle_rounds, options.untangle_max_rings);
      R.untangle_moves += rs.moves;
      R.untangle_rings = std::max(R.untangle_rings, rs.rings);
      stage("untangle local moves", ts);
    }
    bool interior_helped = true;
    for (int round = 0; options.local_repair && round < kRepairRounds && w.inverted() > 0;
         ++round) {
      const auto ts_round = Clock::now();
      const Index round_start = w.defects();
      const Points3 round_keep = w.X;
      // 5b. tets with all four vertices on S²: boundary vertices moved on S² against the
      // constraints among boundary vertices only, the interior left to 5c
      const bool slide = options.untangle_slide_boundary;
      if (inverted_boundary_tets(w.X, T, w.boundary) > 0) {
        const auto ts = Clock::now();
        const RepairStats rs =
            slide_boundary(w, options.untangle_rounds, options.untangle_max_rings);
        R.boundary_slide_moves += rs.moves;
        stage("untangle boundary", ts);
      }
      // 5c. foldover-free untangling around the inverted tets (boundary vertices sliding on
      // S², or fixed), the region grown while that helps
      auto left_for_c = [&] {
        return slide ? w.inverted() : w.inverted() - inverted_boundary_tets(w.X, T, w.boundary);
      };
      if (interior_helped && left_for_c() > 0) {
        const auto ts = Clock::now();
        const Index start = w.inverted();
        for (int rings : {2, 4}) {
          if (left_for_c() == 0) break;
          const InteriorUntangle iu =
              untangle_interior(w, shape, target, rings, slide,
                                options.untangle_current_reference, options.untangle,
                                options.boundary_order_weight);
          ++R.untangle_passes;
          R.untangle_free_vertices = iu.free_vertices;
          R.untangle_sliding_vertices = iu.sliding_vertices;
          R.untangle_lbfgs_iterations += iu.result.lbfgs_iterations;
        }
        interior_helped = w.inverted() < start;  // else not tried again in the next round
        stage(slide ? "untangle barrier (boundary sliding)" : "untangle interior", ts);
      }
      // 5d. what is left: kernel moves again
      if (w.inverted() > 0) {
        const auto ts = Clock::now();
        const RepairStats rs = untangle(w, options.untangle_rounds, options.untangle_max_rings);
        R.untangle_moves += rs.moves;
        R.untangle_rings = std::max(R.untangle_rings, rs.rings);
        stage("untangle local moves", ts);
      }
      // A round that repaired nothing is undone: its boundary pass may invert interior tets
      // that the interior pass then cannot repair (man: 300 → 1 148 → 323).
      if (w.defects() >= round_start) {
        w.X = round_keep;
        stage("round undone", ts_round);
        break;
      }
    }
    // 5e. boundary faces folded over on S² although their tets are positive: the boundary
    // pass (its cone constraints keep every boundary face's orientation), then kernel moves
    // for the interior it may have inverted; kept only if fewer tets and faces stay folded.
    auto unfold_faces = [&] {
      const Points3 keep = w.X;
      const Index before = w.defects();
      const RepairStats rb = slide_boundary(w, options.untangle_rounds, options.untangle_max_rings);
      RepairStats rs;
      if (w.inverted() > 0) rs = untangle(w, options.untangle_rounds, options.untangle_max_rings);
      if (w.defects() < before) {
        R.boundary_slide_moves += rb.moves;
        R.untangle_moves += rs.moves;
      } else {
        w.X = keep;
      }
    };
    if (options.local_repair && w.folded() > 0) {
      const auto ts = Clock::now();
      unfold_faces();
      stage("unfold boundary faces", ts);
    }
    // 5f. what is left: barrier untangling of rings around it against the image itself (each
    // tet its own reference; an inverted or nearly flat one a regular tet of its |volume|),
    // then kernel moves and 5e, the three kept together only if fewer defects remain.
    if (options.local_repair && options.image_untangle && w.defects() > 0) {
      const auto ts = Clock::now();
      UntangleOptions u = options.untangle;
      u.max_outer_iterations = options.image_untangle_outer;
      const double floor = 1e-3 * target.mean();
      for (int round = 0; round < kRepairRounds && w.defects() > 0; ++round) {
        bool helped = false;
        for (int rings : {2, 3, 4}) {
          if (w.defects() == 0) break;
          const Points3 keep = w.X;
          const Index before = w.defects();
          VectorXd volume(m);
          for (Index t = 0; t < m; ++t) volume[t] = std::max(std::abs(signed_volume(keep, T, t)), floor);
          const InteriorUntangle iu =
              untangle_interior(w, keep, volume, rings, options.untangle_slide_boundary, false, u,
                                options.boundary_order_weight, false);
          ++R.image_untangle_runs;
          R.untangle_lbfgs_iterations += iu.result.lbfgs_iterations;
          if (w.inverted() > 0) {
            const RepairStats rs = untangle(w, options.untangle_rounds, options.untangle_max_rings);
            R.untangle_moves += rs.moves;
          }
          if (w.folded() > 0) unfold_faces();
          if (w.defects() < before) {
            helped = true;
            ++R.image_untangle_kept;
          } else {
            w.X = keep;
          }
        }
        if (!helped) break;
      }
      stage("untangle against the image", ts);
    }
    R.repair_seconds = elapsed_seconds(tu);
  }
  R.image_before_polish = w.X;

  // 6. polish (with share balancing over the importance groups)
  const ImportanceGroups groups = importance_groups(options.tet_importance);
  if (options.polish_sweeps > 0) {
    const auto tp = Clock::now();
    PolishStats ps = polish(w, q, options.polish_sweeps, options.polish_tolerance,
                            options.polish_boundary);
    // Share balancing: each importance group's polish targets scaled by wanted / achieved
    // share until every group is within share_tolerance.
    if (!groups.empty()) {
      VectorXd target = q;
      Points3 best = w.X;
      double best_worst = kInf;
      for (int round = 0;; ++round) {
        R.importance_shares = group_shares(w.X, T, q, groups);
        double worst = 0;
        for (const ImportanceGroupShare& g : R.importance_shares)
          worst = std::max(worst, std::abs(g.achieved / g.wanted - 1));
        // A round that did not bring the worst share 10 % closer is undone and ends the
        // balancing: where the polish cannot move the shares, scaled targets compound round
        // after round and squeeze tets towards flat (a stretched ball with a 64× region,
        // repaired without the whole-mesh stage: the worst share error 2.52 → 2.40 → 2.39 …
        // while logV went 0.39 → 2.16 → 12.6, and 8 tets inverted at rounding level).
        if (!(worst < 0.9 * best_worst) && worst > options.share_tolerance) {
          w.X = best;  // its shares are recomputed below
          break;
        }
        best_worst = worst;
        best = w.X;
        if (worst <= options.share_tolerance || round >= options.share_rounds) break;
        ++R.share_rounds;
        for (Index t = 0; t < m; ++t) {
          const ImportanceGroupShare& g = R.importance_shares[groups.of[t]];
          if (g.achieved > 0) target[t] *= g.wanted / g.achieved;
        }
        target /= target.sum();
        const PolishStats p2 = polish(w, target, options.polish_sweeps, options.polish_tolerance,
                                      options.polish_boundary);
        ps.moves += p2.moves, ps.sweeps += p2.sweeps;
      }
    }
    R.polish_moves = ps.moves;
    R.polish_sweeps = ps.sweeps;
    R.polish_seconds = elapsed_seconds(tp);
    double sd = 0;
    const double la = log_volume_deviation(w.X, T, q, &sd);
    R.stages.push_back({"polish (" + std::to_string(ps.sweeps) + " sweeps)", la, sd, w.inverted(),
                        0, 0, R.polish_seconds});
  }
  R.image = w.X;
  if (!groups.empty()) R.importance_shares = group_shares(R.image, T, q, groups);
  R.inverted_tets = w.inverted();
  R.inverted_boundary_tets = inverted_boundary_tets(R.image, T, w.boundary);
  R.folded_boundary_faces = folded_boundary_faces(R.image, w.faces);
  R.log_volume_final = log_volume_deviation(R.image, T, q, &R.log_volume_final_sd);
  R.image_volume = 0;
  for (Index t = 0; t < m; ++t) R.image_volume += signed_volume(R.image, T, t);
  if (R.inverted_tets > 0)
    R.warnings.push_back(std::to_string(R.inverted_tets) +
                         " inverted tets remain after the repair (signed volume <= 0; " +
                         std::to_string(R.inverted_boundary_tets) +
                         " of them with all four vertices on the sphere)");
  if (R.folded_boundary_faces > 0)
    R.warnings.push_back(std::to_string(R.folded_boundary_faces) +
                         " boundary faces are folded over on the sphere (the boundary overlaps "
                         "itself there)");
  R.seconds = elapsed_seconds(t0);
  return R;
}

}  // namespace brenier
