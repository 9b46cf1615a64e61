// Planar power diagrams (Laguerre diagrams) from CGAL's regular triangulation with exact
// predicates (Exact_predicates_inexact_constructions_kernel). CGAL stays in the .cpp.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <cstdint>
#include <vector>

#include "brenier/core/types.h"

namespace brenier {

/// Weight convention used throughout brenier::ot ("power-distance" convention):
///   cell_i = { x : |x − y_i|² − w_i ≤ |x − y_j|² − w_j  for all j }.
/// The convention of Gu's notes, cell_i = {x : ⟨x, y_i⟩ + h_i ≥ ⟨x, y_j⟩ + h_j}, is the same
/// diagram with w_i = 2 h_i + |y_i|².
///
/// The combinatorics of the diagram: which sites have a cell at all (a site whose weight is
/// too small relative to its neighbours is hidden: its cell is empty in the whole plane) and,
/// for every visible site, its neighbours in the regular triangulation (the sites whose cells
/// may share an edge with its own), sorted by index, in compressed-row form.
struct PowerDiagram2 {
  Index num_sites = 0;
  std::vector<std::uint8_t> hidden;  ///< 1 when site i has no cell (hidden or a duplicate)
  std::vector<Index> offsets;        ///< size num_sites + 1
  std::vector<Index> neighbors;      ///< neighbours of i: neighbors[offsets[i] .. offsets[i+1])
  double seconds = 0;                ///< construction time

  Index degree(Index i) const { return offsets[i + 1] - offsets[i]; }
  Index num_hidden() const;

  /// Builds the regular triangulation of the weighted sites (n×2, weights size n).
  /// Exactly coincident sites keep one vertex; the others are reported hidden.
  /// sites_spatially_sorted: the sites are already in a spatial order (spatial_sort_order):
  /// they are inserted in index order, each from the previous one, without CGAL's own sort
  /// (what a solver building many diagrams of the same sites saves).
  /// neighbors_only_if_all_visible: when some site is hidden, return with `hidden` filled
  /// and no neighbour lists (offsets all 0, neighbors empty): what a solver that rejects
  /// such weights needs, without the cost of extracting the combinatorics. With both flags
  /// the construction stops at the first site found hidden (a hidden site stays hidden
  /// whatever is inserted later): `hidden` then also marks the sites not yet inserted, so
  /// num_hidden() is at least 1 but not the exact count.
  static PowerDiagram2 build(const Points2& sites, const VectorXd& weights,
                             bool sites_spatially_sorted = false,
                             bool neighbors_only_if_all_visible = false);

  /// The visible site whose cell contains x (smallest power distance), by a greedy walk on
  /// the triangulation from `hint` (any visible site; a hidden or invalid hint is replaced).
  Index locate(const Points2& sites, const VectorXd& weights, const Vector2d& x,
               Index hint = -1) const;
};

/// A permutation of the sites along a Hilbert curve (order[k] = index of the k-th site):
/// sites renumbered in this order are near each other in memory when near in the plane.
std::vector<Index> spatial_sort_order(const Points2& sites);

}  // namespace brenier
