// split_boundary_spanning_edges: midpoint splits of interior edges between boundary vertices.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "brenier/mesh/tet_refine.h"

#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

#include "brenier/mesh/surface_mesh.h"
#include "brenier/mesh/topology.h"

namespace brenier {
namespace {

using Key = std::uint64_t;
Key edge_key(Index a, Index b) {
  if (a > b) std::swap(a, b);
  return (static_cast<Key>(a) << 32) | static_cast<Key>(b);
}

constexpr int kTetEdges[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};

}  // namespace

SpanningEdgeSplit split_boundary_spanning_edges(TetMesh& mesh) {
  SpanningEdgeSplit S;
  // Boundary vertices and edges from the boundary surface (faces used by one tet).
  std::vector<Index> surface_to_tet;
  const SurfaceMesh surface = boundary_surface(mesh, &surface_to_tet);
  std::vector<char> on_boundary(static_cast<std::size_t>(mesh.num_vertices()), 0);
  for (Index v : surface_to_tet) on_boundary[static_cast<std::size_t>(v)] = 1;
  std::vector<Key> boundary_edges;
  for (Index f = 0; f < surface.F.rows(); ++f)
    for (int r = 0; r < 3; ++r)
      boundary_edges.push_back(
          edge_key(surface_to_tet[surface.F(f, r)], surface_to_tet[surface.F(f, (r + 1) % 3)]));
  std::sort(boundary_edges.begin(), boundary_edges.end());
  boundary_edges.erase(std::unique(boundary_edges.begin(), boundary_edges.end()),
                       boundary_edges.end());
  auto spanning = [&](Index a, Index b) {
    return on_boundary[static_cast<std::size_t>(a)] && on_boundary[static_cast<std::size_t>(b)] &&
           !std::binary_search(boundary_edges.begin(), boundary_edges.end(), edge_key(a, b));
  };

  // Rounds: the spanning edges with the tets around them, sorted by edge; greedily the edges
  // whose tets no earlier edge of the round has touched are split. Splits make no new
  // spanning edge (every new edge ends at a midpoint), so the rounds end.
  std::vector<std::pair<Key, Index>> around;
  std::vector<char> touched;
  for (;;) {
    around.clear();
    const Index m = mesh.num_tets();
    for (Index t = 0; t < m; ++t)
      for (const auto& e : kTetEdges) {
        const Index a = mesh.T(t, e[0]), b = mesh.T(t, e[1]);
        if (spanning(a, b)) around.emplace_back(edge_key(a, b), t);
      }
    if (around.empty()) break;
    ++S.passes;
    std::sort(around.begin(), around.end());
    touched.assign(static_cast<std::size_t>(m), 0);
    std::vector<std::pair<Key, std::pair<std::size_t, std::size_t>>> chosen;
    for (std::size_t k = 0; k < around.size();) {
      std::size_t e = k + 1;
      while (e < around.size() && around[e].first == around[k].first) ++e;
      bool free = true;
      for (std::size_t q = k; q < e && free; ++q)
        free = !touched[static_cast<std::size_t>(around[q].second)];
      if (free) {
        for (std::size_t q = k; q < e; ++q) touched[static_cast<std::size_t>(around[q].second)] = 1;
        chosen.push_back({around[k].first, {k, e}});
      }
      k = e;
    }
    Index nv = mesh.num_vertices(), nt = m;
    std::size_t new_tets = 0;
    for (const auto& c : chosen) new_tets += c.second.second - c.second.first;
    mesh.V.conservativeResize(nv + static_cast<Index>(chosen.size()), 3);
    mesh.T.conservativeResize(m + static_cast<Index>(new_tets), 4);
    for (const auto& c : chosen) {
      const Index a = static_cast<Index>(c.first >> 32),
                  b = static_cast<Index>(c.first & 0xffffffffu);
      const Index mid = nv++;
      mesh.V.row(mid) = 0.5 * (mesh.V.row(a) + mesh.V.row(b));
      on_boundary.push_back(0);
      for (std::size_t q = c.second.first; q < c.second.second; ++q) {
        const Index t = around[q].second;
        // (…a…b…) → (…mid…b…) and (…a…mid…): a vertex replaced by a point inside the
        // segment keeps the orientation.
        mesh.T.row(nt) = mesh.T.row(t);
        for (int k = 0; k < 4; ++k) {
          if (mesh.T(t, k) == a) mesh.T(t, k) = mid;
          if (mesh.T(nt, k) == b) mesh.T(nt, k) = mid;
        }
        ++nt;
      }
      ++S.split_edges;
    }
  }
  for (Index t = 0; t < mesh.num_tets(); ++t) {
    bool all = true;
    for (int k = 0; k < 4 && all; ++k) all = on_boundary[static_cast<std::size_t>(mesh.T(t, k))];
    if (all) ++S.boundary_only_tets;
  }
  return S;
}

}  // namespace brenier
