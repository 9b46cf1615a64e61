// Power cells clipped to a planar domain and integrated exactly: measure, centroid, transport
// cost and facet measures (the Hessian of semi-discrete OT), in parallel (TBB).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <vector>

#include "brenier/core/types.h"
#include "brenier/ot/planar_domain.h"
#include "brenier/ot/power_diagram.h"

namespace brenier {

struct PowerCellOptions {
  /// Keep the clipped cells as polygons (for drawing; circular arcs are discretized with
  /// at most `arc_step` radians per chord). Integration never uses these polygons.
  bool keep_polygons = false;
  double arc_step = 0.05;
  /// The sites are in a spatial order (spatial_sort_order): see PowerDiagram2::build.
  bool sites_spatially_sorted = false;
  /// When some site is hidden (its cell is empty in the whole plane), return at once with
  /// empty_cells ≥ 1 and zero integrals (a rejected Newton trial needs no more); with
  /// sites_spatially_sorted the construction itself stops at the first hidden site, and
  /// empty_cells counts it and the sites not inserted by then.
  bool stop_if_hidden = false;
};

/// Cells W_i(w) ∩ Ω of the power diagram of sites y (n×2) with weights w (power-distance
/// convention, see power_diagram.h), and their integrals against μ:
///   mass_i     = μ(W_i ∩ Ω)
///   centroid_i = ∫_{W_i} x dμ / mass_i      (NaN for an empty cell)
///   cost_i     = ∫_{W_i} |x − y_i|² dμ
///   facet(i,j) = ∫_{W_i ∩ W_j ∩ Ω} ρ ds     (length of the common edge, in the density)
/// The disk is handled with exact circular segments (Green's formula on arcs); polygons by
/// Sutherland–Hodgman clipping against the neighbours' half-planes; triangulated domains by
/// clipping every domain triangle against the cells it meets (found by a walk and a
/// breadth-first search across cell edges), so each integral is a sum over triangles.
/// Facets are stored per diagram neighbour: facet[k] belongs to the pair
/// (i, diagram.neighbors[k]) with offsets[i] ≤ k < offsets[i+1]; both directions hold the
/// same value (the mean of what each side measured, so the Hessian is exactly symmetric).
struct PowerCells {
  PowerDiagram2 diagram;
  VectorXd mass;
  Points2 centroid;
  VectorXd cost;
  std::vector<double> facet;
  /// Per neighbour slot as `facet`: −∂μ_i/∂w_j = facet / (2|y_i − y_j|), the off-diagonal of
  /// the Newton matrix with the sign flipped.
  std::vector<double> coupling;
  Index empty_cells = 0;  ///< cells with mass ≤ 0 (hidden sites included)
  double diagram_seconds = 0, integration_seconds = 0;
  /// Clipped cells (only with keep_polygons), counter-clockwise, one per site (empty if none).
  std::vector<std::vector<Vector2d>> polygons;
};

PowerCells compute_power_cells(const PlanarDomain& domain, const Points2& sites,
                               const VectorXd& weights, const PowerCellOptions& options = {});

/// The same with the weights in compensated form w + w_low (w_low tiny against w, e.g. the
/// rounding errors carried by the Newton solver): the bisector of sites i and j is placed
/// using (w_i − w_j) + (w_low_i − w_low_j), which resolves weight differences below the ulp
/// of w (needed for nearly coincident sites). The diagram's combinatorics use w alone.
/// weights_low of size 0 means zero.
PowerCells compute_power_cells(const PlanarDomain& domain, const Points2& sites,
                               const VectorXd& weights, const VectorXd& weights_low,
                               const PowerCellOptions& options = {});

}  // namespace brenier
