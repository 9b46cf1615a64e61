// Boundary maps of tet meshes onto the sphere, the cube, or a given correspondence.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "brenier/volume/boundary_map.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <queue>
#include <set>
#include <sstream>

#include <Eigen/Geometry>
#include <Eigen/SparseLU>

#include "brenier/conformal/conformal_map.h"
#include "brenier/core/error.h"
#include "brenier/io/atomic_file.h"
#include "brenier/mesh/topology.h"
#include "brenier/param/area_preserving.h"

namespace brenier {

std::string_view to_string(VolumeCodomain codomain) {
  switch (codomain) {
    case VolumeCodomain::Ball: return "ball";
    case VolumeCodomain::Cube: return "cube";
    case VolumeCodomain::Polycube: return "polycube";
  }
  return "?";
}

VolumeCodomain parse_volume_codomain(std::string_view name) {
  if (name == "ball") return VolumeCodomain::Ball;
  if (name == "cube") return VolumeCodomain::Cube;
  if (name == "polycube") return VolumeCodomain::Polycube;
  throw InputError("unknown codomain '" + std::string(name) + "' (ball, cube, polycube)");
}

std::vector<Index> tet_boundary_vertices(const TetMesh& mesh) {
  std::vector<Index> s2t;
  boundary_surface(mesh, &s2t);
  return s2t;
}

namespace {

double elapsed(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

Index count_degenerate(const Points3& P, const Triangles& F) {
  std::vector<double> a(F.rows());
  double mean = 0;
  for (Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector3d e1 = (P.row(F(f, 1)) - P.row(F(f, 0))).transpose();
    const Eigen::Vector3d e2 = (P.row(F(f, 2)) - P.row(F(f, 0))).transpose();
    a[f] = 0.5 * e1.cross(e2).norm();
    mean += a[f];
  }
  mean /= std::max<Index>(1, F.rows());
  Index d = 0;
  for (double x : a)
    if (!(x > 1e-12 * mean)) ++d;
  return d;
}

// Unit-sphere image of the boundary surface's vertices.
Points3 sphere_positions(const SurfaceMesh& s, const BoundaryMapOptions& o, BoundaryMap& out) {
  const Index n = static_cast<Index>(s.V.rows());
  const Eigen::RowVector3d c = s.V.colwise().mean();
  VectorXd r(n);
  for (Index i = 0; i < n; ++i) r(i) = (s.V.row(i) - c).norm();
  const bool round = r.minCoeff() > 0 && (r.maxCoeff() - r.minCoeff()) <= 1e-9 * r.mean();
  SphereMethod m = o.sphere;
  if (m == SphereMethod::Auto) m = round ? SphereMethod::Radial : SphereMethod::Conformal;
  out.sphere_used = m;
  Points3 u(n, 3);
  if (m == SphereMethod::Radial) {
    if (!(r.minCoeff() > 0))
      throw InputError("boundary map: a boundary vertex sits at the centroid; radial projection "
                       "is undefined");
    for (Index i = 0; i < n; ++i) u.row(i) = (s.V.row(i) - c) / r(i);
    out.method = "radial projection onto the unit sphere";
    return u;
  }
  if (m == SphereMethod::Conformal) {
    ConformalOptions co;
    const ConformalResult cr = conformal_sphere_map(s, co);
    u = cr.image;
    for (Index i = 0; i < n; ++i) u.row(i).normalize();
    out.sphere_qc_mean = cr.qc_mean;
    out.sphere_flipped_faces = cr.flipped_faces;
    out.method = "conformal sphere map (discrete conformal equivalence, Möbius-balanced)";
    const Index collapsed = count_degenerate(u, s.F);
    if (o.sphere != SphereMethod::Auto || collapsed == 0) return u;
    out.method += " collapsed " + std::to_string(collapsed) + " faces to points";
  }
  AreaPreservingOptions ao;
  ao.target = ConformalTarget::Sphere;
  ao.ot.tolerance = o.area_ot_tolerance;
  ao.mass_corrections = 0;
  ao.polish_sweeps = 0;
  ao.polish_lbfgs_iterations = 0;
  const AreaPreservingResult ar = area_preserving_map(s, ao);
  u = ar.image;
  for (Index i = 0; i < n; ++i) u.row(i).normalize();
  out.sphere_used = SphereMethod::AreaPreserving;
  out.sphere_qc_mean = ar.conformal.qc_mean;
  out.sphere_flipped_faces = count_folded_faces_on_sphere(u, s.F);
  out.sphere_log_area = ar.log_area_final;
  const std::string ap =
      "area-preserving sphere map (conformal map, OT on S2 to max relative error " +
      std::to_string(ar.ot_max_relative_error) + ", flip repair; logA " +
      std::to_string(ar.log_area_final) + ", " + std::to_string(out.sphere_flipped_faces) +
      " folded faces)";
  out.method = m == SphereMethod::AreaPreserving ? ap : out.method + "; replaced by the " + ap;
  return u;
}

Points3 cube_positions(const Points3& u, const Triangles& F, Index& conflicts) {
  const Index n = static_cast<Index>(u.rows());
  std::vector<unsigned> mask(n, 0);
  for (Index f = 0; f < F.rows(); ++f) {
    const Eigen::RowVector3d c = u.row(F(f, 0)) + u.row(F(f, 1)) + u.row(F(f, 2));
    int a = 0;
    c.cwiseAbs().maxCoeff(&a);
    const int label = 2 * a + (c(a) < 0 ? 1 : 0);
    for (int k = 0; k < 3; ++k) mask[F(f, k)] |= 1u << label;
  }
  Points3 p(n, 3);
  conflicts = 0;
  std::map<unsigned, Index> corner_users;
  for (Index i = 0; i < n; ++i) {
    Eigen::RowVector3d q = u.row(i) / u.row(i).cwiseAbs().maxCoeff();
    int count = 0;
    bool opposite = false;
    for (int a = 0; a < 3; ++a) {
      const bool pos = mask[i] & (1u << (2 * a)), neg = mask[i] & (1u << (2 * a + 1));
      if (pos && neg) opposite = true;
      count += pos + neg;
    }
    if (opposite || count > 3 || count == 0) {
      ++conflicts;
      p.row(i) = q;
      continue;
    }
    for (int a = 0; a < 3; ++a) {
      if (mask[i] & (1u << (2 * a))) q(a) = 1;
      if (mask[i] & (1u << (2 * a + 1))) q(a) = -1;
    }
    for (int a = 0; a < 3; ++a) q(a) = std::clamp(q(a), -1.0, 1.0);
    if (count == 3 && corner_users[mask[i]]++ > 0) ++conflicts;
    p.row(i) = q;
  }
  return p;
}

// ---- Cube by six patches (see the header) ---------------------------------------------

// Corner k ↔ signs (bit 0: x, bit 1: y, bit 2: z; set bit = +1).
Eigen::RowVector3d corner_point(int k) {
  return {k & 1 ? 1.0 : -1.0, k & 2 ? 1.0 : -1.0, k & 4 ? 1.0 : -1.0};
}

// Shortest vertex path from a to b (chord lengths of u), avoiding vertices with blocked[v].
std::vector<Index> shortest_path(const std::vector<std::vector<Index>>& nbr, const Points3& u,
                                 Index a, Index b, const std::vector<char>& blocked) {
  const Index n = static_cast<Index>(nbr.size());
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  std::vector<Index> prev(n, -1);
  using Item = std::pair<double, Index>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> q;
  dist[a] = 0;
  q.push({0.0, a});
  while (!q.empty()) {
    const auto [d, v] = q.top();
    q.pop();
    if (d > dist[v]) continue;
    if (v == b) break;
    for (Index w : nbr[v]) {
      if (blocked[w] && w != b) continue;
      const double nd = d + (u.row(v) - u.row(w)).norm();
      if (nd < dist[w]) {
        dist[w] = nd;
        prev[w] = v;
        q.push({nd, w});
      }
    }
  }
  std::vector<Index> path;
  if (!std::isfinite(dist[b])) return path;
  for (Index v = b; v != -1; v = prev[v]) path.push_back(v);
  std::reverse(path.begin(), path.end());
  return path;
}

// Tries the patch construction; false (with `why`) when the patches are not six disks with
// the expected corners and sides, in which case nothing is written to p.
bool cube_by_patches(const Points3& u, const Triangles& F, Points3& p, std::string& why) {
  const Index n = static_cast<Index>(u.rows()), m = static_cast<Index>(F.rows());
  std::vector<std::vector<Index>> nbr(n);
  for (Index f = 0; f < m; ++f)
    for (int k = 0; k < 3; ++k) {
      nbr[F(f, k)].push_back(F(f, (k + 1) % 3));
      nbr[F(f, k)].push_back(F(f, (k + 2) % 3));
    }
  for (auto& v : nbr) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
  }
  // 1. Corners: the vertex closest to each corner direction.
  std::array<Index, 8> corner;
  for (int k = 0; k < 8; ++k) {
    const Eigen::RowVector3d c = corner_point(k) / std::sqrt(3.0);
    Index best = 0;
    for (Index i = 1; i < n; ++i)
      if (u.row(i).dot(c) > u.row(best).dot(c)) best = i;
    corner[k] = best;
  }
  for (int a = 0; a < 8; ++a)
    for (int b = a + 1; b < 8; ++b)
      if (corner[a] == corner[b]) {
        why = "two cube corners fall on one vertex";
        return false;
      }
  // 2. The 12 sides: shortest paths between corners differing in one sign, vertex-disjoint.
  std::vector<char> blocked(n, 0);
  for (Index c : corner) blocked[c] = 1;
  std::vector<int> path_of(n, -1);  // interior path vertex → path id
  struct Side {
    int a, b;
    std::vector<Index> path;
  };
  std::vector<Side> sides;
  for (int a = 0; a < 8; ++a)
    for (int bit = 1; bit < 8; bit <<= 1)
      if (!(a & bit)) sides.push_back({a, a | bit, {}});
  std::map<std::pair<Index, Index>, int> side_edge;  // undirected mesh edge → side id
  for (std::size_t sd = 0; sd < sides.size(); ++sd) {
    Side& side = sides[sd];
    side.path = shortest_path(nbr, u, corner[side.a], corner[side.b], blocked);
    if (side.path.size() < 2) {
      why = "no free path between two cube corners";
      return false;
    }
    for (std::size_t k = 1; k + 1 < side.path.size(); ++k) {
      blocked[side.path[k]] = 1;
      path_of[side.path[k]] = static_cast<int>(sd);
    }
    for (std::size_t k = 0; k + 1 < side.path.size(); ++k) {
      const Index v = side.path[k], w = side.path[k + 1];
      side_edge[{std::min(v, w), std::max(v, w)}] = static_cast<int>(sd);
    }
  }
  // 3. Patches: faces joined across non-side edges.
  std::map<std::pair<Index, Index>, std::vector<Index>> edge_faces;
  for (Index f = 0; f < m; ++f)
    for (int k = 0; k < 3; ++k) {
      const Index v = F(f, k), w = F(f, (k + 1) % 3);
      edge_faces[{std::min(v, w), std::max(v, w)}].push_back(f);
    }
  std::vector<int> patch(m, -1);
  int patches = 0;
  for (Index f0 = 0; f0 < m; ++f0) {
    if (patch[f0] >= 0) continue;
    if (patches == 6) {
      why = "the sides cut the surface into more than six patches";
      return false;
    }
    std::vector<Index> stack = {f0};
    patch[f0] = patches;
    while (!stack.empty()) {
      const Index f = stack.back();
      stack.pop_back();
      for (int k = 0; k < 3; ++k) {
        const Index v = F(f, k), w = F(f, (k + 1) % 3);
        const std::pair<Index, Index> e{std::min(v, w), std::max(v, w)};
        if (side_edge.count(e)) continue;
        for (Index g : edge_faces[e])
          if (patch[g] < 0) {
            patch[g] = patches;
            stack.push_back(g);
          }
      }
    }
    ++patches;
  }
  if (patches != 6) {
    why = "the sides cut the surface into " + std::to_string(patches) + " patches, not six";
    return false;
  }
  // Label of each patch: the cube face its mean sphere position points to; the four sides
  // around it must be that face's four edges.
  std::array<Eigen::RowVector3d, 6> mean;
  mean.fill(Eigen::RowVector3d::Zero());
  for (Index f = 0; f < m; ++f)
    mean[patch[f]] += u.row(F(f, 0)) + u.row(F(f, 1)) + u.row(F(f, 2));
  std::array<int, 6> axis, sign;
  std::array<int, 6> used{};
  for (int q = 0; q < 6; ++q) {
    int a = 0;
    mean[q].cwiseAbs().maxCoeff(&a);
    axis[q] = a;
    sign[q] = mean[q](a) < 0 ? -1 : 1;
    if (used[2 * a + (sign[q] < 0)]++) {
      why = "two patches point to the same cube face";
      return false;
    }
  }
  std::array<std::set<int>, 6> sides_of;
  for (const auto& [e, sd] : side_edge)
    for (Index f : edge_faces[e]) sides_of[patch[f]].insert(sd);
  for (int q = 0; q < 6; ++q) {
    std::set<int> want;
    for (std::size_t sd = 0; sd < sides.size(); ++sd) {
      const Eigen::RowVector3d A = corner_point(sides[sd].a), B = corner_point(sides[sd].b);
      if (A(axis[q]) == sign[q] && B(axis[q]) == sign[q]) want.insert(static_cast<int>(sd));
    }
    if (sides_of[q] != want) {
      why = "a patch is not bounded by its cube face's four edges";
      return false;
    }
  }
  // Each patch a disk: V − E + F = 1.
  {
    std::array<std::set<Index>, 6> pv;
    std::array<Index, 6> pe{}, pf{};
    for (Index f = 0; f < m; ++f) {
      ++pf[patch[f]];
      for (int k = 0; k < 3; ++k) pv[patch[f]].insert(F(f, k));
    }
    for (const auto& [e, fs] : edge_faces) {
      std::set<int> ps;
      for (Index f : fs) ps.insert(patch[f]);
      for (int q : ps) ++pe[q];
    }
    for (int q = 0; q < 6; ++q)
      if (static_cast<Index>(pv[q].size()) - pe[q] + pf[q] != 1) {
        why = "a patch is not a disk";
        return false;
      }
  }
  // 4. Positions: corners, sides by chord length of the sphere path, then each patch's
  // interior by the mean-value-weight harmonic map of the sphere image (positive weights, a
  // convex boundary: an embedding, Floater 2003) with the face's square as boundary.
  Points3 out = Points3::Constant(n, 3, std::numeric_limits<double>::quiet_NaN());
  std::vector<char> fixed(n, 0);
  for (int k = 0; k < 8; ++k) {
    out.row(corner[k]) = corner_point(k);
    fixed[corner[k]] = 1;
  }
  for (const Side& side : sides) {
    const Eigen::RowVector3d A = corner_point(side.a), B = corner_point(side.b);
    std::vector<double> len(side.path.size(), 0.0);
    for (std::size_t k = 1; k < side.path.size(); ++k)
      len[k] = len[k - 1] + (u.row(side.path[k]) - u.row(side.path[k - 1])).norm();
    for (std::size_t k = 1; k + 1 < side.path.size(); ++k) {
      const double t = len[k] / len.back();
      Eigen::RowVector3d x = (1 - t) * A + t * B;
      for (int c = 0; c < 3; ++c)
        if (A(c) == B(c)) x(c) = A(c);  // exactly on the edge
      out.row(side.path[k]) = x;
      fixed[side.path[k]] = 1;
    }
  }
  // Mean-value weights from the sphere image's angles: w_ij = (tan(α/2) + tan(β/2)) / |u_i − u_j|
  // with α, β the angles at i of the two triangles on edge ij.
  std::vector<std::map<Index, double>> w(n);
  for (Index f = 0; f < m; ++f)
    for (int k = 0; k < 3; ++k) {
      const Index i = F(f, k), j = F(f, (k + 1) % 3), l = F(f, (k + 2) % 3);
      if (fixed[i]) continue;
      const Eigen::Vector3d a = (u.row(j) - u.row(i)).transpose(), b = (u.row(l) - u.row(i)).transpose();
      const double angle = std::atan2(a.cross(b).norm(), a.dot(b));
      const double t = std::tan(0.5 * angle);
      w[i][j] += t / a.norm();
      w[i][l] += t / b.norm();
    }
  for (int q = 0; q < 6; ++q) {
    std::vector<Index> inner;
    std::vector<Index> slot(n, -1);
    for (Index f = 0; f < m; ++f) {
      if (patch[f] != q) continue;
      for (int k = 0; k < 3; ++k) {
        const Index v = F(f, k);
        if (!fixed[v] && slot[v] < 0) {
          slot[v] = static_cast<Index>(inner.size());
          inner.push_back(v);
        }
      }
    }
    const int a = axis[q], c1 = (a + 1) % 3, c2 = (a + 2) % 3;
    if (inner.empty()) continue;
    const Index ni = static_cast<Index>(inner.size());
    std::vector<Triplet> trip;
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(ni, 2);
    for (Index r = 0; r < ni; ++r) {
      const Index i = inner[r];
      double sum = 0;
      for (const auto& [j, wij] : w[i]) {
        sum += wij;
        if (fixed[j]) {
          rhs(r, 0) += wij * out(j, c1);
          rhs(r, 1) += wij * out(j, c2);
        } else {
          trip.emplace_back(r, slot[j], -wij);
        }
      }
      trip.emplace_back(r, r, sum);
    }
    SparseMatrix A(ni, ni);
    A.setFromTriplets(trip.begin(), trip.end());
    Eigen::SparseLU<SparseMatrix> lu;
    lu.compute(A);
    if (lu.info() != Eigen::Success) {
      why = "a patch's harmonic system could not be factored";
      return false;
    }
    const Eigen::MatrixXd x = lu.solve(rhs);
    for (Index r = 0; r < ni; ++r) {
      out(inner[r], a) = sign[q];
      out(inner[r], c1) = std::clamp(x(r, 0), -1.0, 1.0);
      out(inner[r], c2) = std::clamp(x(r, 1), -1.0, 1.0);
    }
  }
  if (!out.allFinite()) {
    why = "a vertex was left without a position";
    return false;
  }
  p = out;
  return true;
}

// Boundary triangles whose cube image is oriented against their sphere image (normal · centroid
// of opposite signs); degenerate ones are counted by count_degenerate instead.
Index count_inverted_on_cube(const Points3& P, const Points3& u, const Triangles& F) {
  auto side = [&](const Points3& X, Index f) {
    const Eigen::Vector3d a = X.row(F(f, 0)).transpose(), b = X.row(F(f, 1)).transpose(),
                          c = X.row(F(f, 2)).transpose();
    return (b - a).cross(c - a).dot(a + b + c);
  };
  Index bad = 0;
  for (Index f = 0; f < F.rows(); ++f)
    if (side(P, f) * side(u, f) < 0) ++bad;
  return bad;
}

}  // namespace

BoundaryMap map_boundary(const TetMesh& mesh, VolumeCodomain codomain,
                         const BoundaryMapOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  if (codomain == VolumeCodomain::Polycube)
    throw InputError("boundary map: the polycube codomain needs a correspondence file");
  BoundaryMap out;
  out.codomain = codomain;
  const SurfaceMesh s = boundary_surface(mesh, &out.vertices);
  if (s.F.rows() == 0) throw InputError("boundary map: the tet mesh has no boundary faces");
  const Points3 u = sphere_positions(s, options, out);
  if (codomain == VolumeCodomain::Ball) {
    out.positions = u;
  } else {
    std::string why;
    const bool patched =
        options.cube != CubeMethod::Snap && cube_by_patches(u, s.F, out.positions, why);
    if (patched) {
      out.cube_used = CubeMethod::Patches;
      out.method += ", then six patches cut by shortest sphere paths between the corner "
                    "vertices, sides by chord length, interiors by mean-value harmonic maps "
                    "onto the faces of [-1,1]^3";
    } else {
      if (options.require_patches)
        throw InputError("boundary map: cube patches failed: " + why);
      out.cube_used = CubeMethod::Snap;
      out.positions = cube_positions(u, s.F, out.conflicts);
      out.method += ", then the radial cube-sphere correspondence with faces labelled by "
                    "triangle and vertices snapped onto the faces, 12 edges and 8 corners of "
                    "[-1,1]^3";
      if (!why.empty()) out.method += " (patches not used: " + why + ")";
    }
    out.inverted_faces = count_inverted_on_cube(out.positions, u, s.F);
  }
  out.degenerate_faces = count_degenerate(out.positions, s.F);
  out.seconds = elapsed(t0);
  return out;
}

BoundaryMap read_boundary_correspondence(const std::filesystem::path& path, const TetMesh& mesh) {
  require_readable_file(path);
  BoundaryMap out;
  out.codomain = VolumeCodomain::Polycube;
  out.vertices = tet_boundary_vertices(mesh);
  out.method = "correspondence file " + path.filename().string();
  out.sphere_used = SphereMethod::Auto;
  const Index nb = static_cast<Index>(out.vertices.size());
  std::vector<Index> slot(mesh.num_vertices(), -1);
  for (Index k = 0; k < nb; ++k) slot[out.vertices[k]] = k;
  out.positions = Points3::Constant(nb, 3, std::numeric_limits<double>::quiet_NaN());
  std::vector<char> seen(nb, 0);
  std::ifstream in(path);
  std::string line;
  long lineno = 0;
  Index count = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream ls(line);
    long long i;
    double x, y, z;
    std::string rest;
    const std::string where = path.string() + ":" + std::to_string(lineno) + ": ";
    if (!(ls >> i >> x >> y >> z) || (ls >> rest))
      throw IoError(where + "expected 'vertex x y z'");
    if (i < 0 || i >= mesh.num_vertices() || slot[i] < 0)
      throw InputError(where + "vertex " + std::to_string(i) + " is not a boundary vertex");
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
      throw InputError(where + "non-finite position");
    if (seen[slot[i]]) throw InputError(where + "vertex " + std::to_string(i) + " given twice");
    seen[slot[i]] = 1;
    out.positions.row(slot[i]) << x, y, z;
    ++count;
  }
  if (count != nb) {
    Index missing = 0;
    while (seen[missing]) ++missing;
    throw InputError(path.string() + ": " + std::to_string(nb - count) + " of " +
                     std::to_string(nb) + " boundary vertices missing (first: vertex " +
                     std::to_string(out.vertices[missing]) + ")");
  }
  return out;
}

void write_boundary_correspondence(const std::filesystem::path& path, const BoundaryMap& map) {
  std::ostringstream os;
  os << "# boundary correspondence: vertex x y z\n";
  char buf[160];
  for (std::size_t k = 0; k < map.vertices.size(); ++k) {
    std::snprintf(buf, sizeof buf, "%lld %.17g %.17g %.17g\n",
                  static_cast<long long>(map.vertices[k]), map.positions(k, 0),
                  map.positions(k, 1), map.positions(k, 2));
    os << buf;
  }
  const std::string text = os.str();
  write_file_atomically(path, [&](std::ostream& o) { o << text; });
}

}  // namespace brenier
