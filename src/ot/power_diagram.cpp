// Planar power diagrams from CGAL::Regular_triangulation_2 (exact predicates).
// SPDX-License-Identifier: GPL-3.0-or-later
#include "brenier/ot/power_diagram.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Regular_triangulation_2.h>
#include <CGAL/Regular_triangulation_face_base_2.h>
#include <CGAL/Regular_triangulation_vertex_base_2.h>
#include <CGAL/Triangulation_data_structure_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <CGAL/hilbert_sort.h>
#include <CGAL/property_map.h>
#include <CGAL/Spatial_sort_traits_adapter_2.h>

#include <algorithm>
#include <chrono>
#include <utility>

#include "ot_common.h"

namespace brenier {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb0 = CGAL::Regular_triangulation_vertex_base_2<K>;
using Vb = CGAL::Triangulation_vertex_base_with_info_2<Index, K, Vb0>;
using Fb = CGAL::Regular_triangulation_face_base_2<K>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
using Rt = CGAL::Regular_triangulation_2<K, Tds>;
using WPoint = K::Weighted_point_2;

}  // namespace

Index PowerDiagram2::num_hidden() const {
  return static_cast<Index>(std::count(hidden.begin(), hidden.end(), std::uint8_t(1)));
}

PowerDiagram2 PowerDiagram2::build(const Points2& sites, const VectorXd& weights,
                                   bool sites_spatially_sorted,
                                   bool neighbors_only_if_all_visible) {
  const auto t0 = std::chrono::steady_clock::now();
  const Index n = sites.rows();
  PowerDiagram2 d;
  d.num_sites = n;
  d.hidden.assign(n, 1);
  d.offsets.assign(n + 1, 0);
  if (n == 0) return d;

  Rt rt;
  if (sites_spatially_sorted) {
    Rt::Face_handle hint;
    for (Index i = 0; i < n; ++i) {
      const auto v = rt.insert(WPoint(K::Point_2(sites(i, 0), sites(i, 1)), weights[i]), hint);
      if (v != Rt::Vertex_handle()) {
        v->info() = i;
        hint = v->face();
      }
      if (neighbors_only_if_all_visible && rt.number_of_hidden_vertices() > 0) {
        // A hidden site stays hidden whatever is inserted after it (the lower hull of the
        // lifted sites only goes down): stop here. Sites not yet inserted count as hidden.
        for (auto u = rt.finite_vertices_begin(); u != rt.finite_vertices_end(); ++u)
          d.hidden[u->info()] = 0;
        d.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        return d;
      }
    }
  } else {
    std::vector<std::pair<WPoint, Index>> pts;
    pts.reserve(n);
    for (Index i = 0; i < n; ++i)
      pts.emplace_back(WPoint(K::Point_2(sites(i, 0), sites(i, 1)), weights[i]), i);
    rt.insert(pts.begin(), pts.end());
  }

  std::vector<Rt::Vertex_handle> vertex(n);
  for (auto v = rt.finite_vertices_begin(); v != rt.finite_vertices_end(); ++v) {
    d.hidden[v->info()] = 0;
    vertex[v->info()] = v;
  }
  if (neighbors_only_if_all_visible && static_cast<Index>(rt.number_of_vertices()) < n) {
    d.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return d;
  }
  if (rt.dimension() == 2) {
    // Neighbours by circulating around each vertex (sorted per vertex: degrees are small).
    d.neighbors.reserve(6 * n);
    for (Index i = 0; i < n; ++i) {
      if (!d.hidden[i]) {
        const auto first = static_cast<Index>(d.neighbors.size());
        auto c = rt.incident_vertices(vertex[i]), done = c;
        do {
          if (!rt.is_infinite(c)) d.neighbors.push_back(c->info());
        } while (++c != done);
        std::sort(d.neighbors.begin() + first, d.neighbors.end());
        d.neighbors.erase(std::unique(d.neighbors.begin() + first, d.neighbors.end()),
                          d.neighbors.end());
      }
      d.offsets[i + 1] = static_cast<Index>(d.neighbors.size());
    }
  } else {
    // Collinear or fewer than three sites: from the edge list.
    std::vector<std::pair<Index, Index>> edges;
    for (auto e = rt.finite_edges_begin(); e != rt.finite_edges_end(); ++e) {
      const auto f = e->first;
      const int k = e->second;
      const Index a = f->vertex(Rt::cw(k))->info(), b = f->vertex(Rt::ccw(k))->info();
      edges.emplace_back(a, b);
      edges.emplace_back(b, a);
    }
    detail::neighbors_from_edges(edges, n, d.offsets, d.neighbors);
  }
  d.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return d;
}

std::vector<Index> spatial_sort_order(const Points2& sites) {
  const Index n = sites.rows();
  std::vector<K::Point_2> pts;
  pts.reserve(n);
  for (Index i = 0; i < n; ++i) pts.emplace_back(sites(i, 0), sites(i, 1));
  std::vector<std::size_t> idx(n);
  for (Index i = 0; i < n; ++i) idx[i] = static_cast<std::size_t>(i);
  using Pmap = CGAL::Pointer_property_map<K::Point_2>::type;
  const Pmap pmap = CGAL::make_property_map(pts);
  CGAL::hilbert_sort(idx.begin(), idx.end(), CGAL::Spatial_sort_traits_adapter_2<K, Pmap>(pmap));
  return std::vector<Index>(idx.begin(), idx.end());
}

Index PowerDiagram2::locate(const Points2& sites, const VectorXd& weights, const Vector2d& x,
                            Index hint) const {
  if (hint < 0 || hint >= num_sites || hidden[hint]) {
    hint = -1;
    for (Index i = 0; i < num_sites; ++i)
      if (!hidden[i]) {
        hint = i;
        break;
      }
    if (hint < 0) return -1;
  }
  auto power = [&](Index i) {
    return (x - sites.row(i).transpose()).squaredNorm() - weights[i];
  };
  Index cur = hint;
  double pc = power(cur);
  for (;;) {
    Index best = cur;
    double pb = pc;
    for (Index k = offsets[cur]; k < offsets[cur + 1]; ++k) {
      const double p = power(neighbors[k]);
      if (p < pb) {
        pb = p;
        best = neighbors[k];
      }
    }
    if (best == cur) return cur;
    cur = best;
    pc = pb;
  }
}

}  // namespace brenier
