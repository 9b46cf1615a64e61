// Refinement of tet meshes for maps whose boundary is prescribed.
//
// A tet mesh of a thin solid (a finger, an ear, a limb one or two tets across) has interior
// edges between two boundary vertices: the edge crosses the solid. Once the boundary is mapped
// (to a sphere, a polycube), every tet around such an edge has its shape partly or wholly
// fixed by the boundary map: a tet whose four vertices all lie on the boundary cannot be moved
// at all, and when the boundary map turns it over no interior optimization can repair it.
// Splitting each such edge at its midpoint gives the tets around it an interior vertex that
// the map may place freely.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "brenier/core/types.h"
#include "brenier/mesh/tet_mesh.h"

namespace brenier {

struct SpanningEdgeSplit {
  Index split_edges = 0;  ///< interior edges between two boundary vertices, split
  int passes = 0;         ///< rounds of independent splits it took
  /// Tets left with four boundary vertices: all six of their edges are boundary edges (a tet
  /// wedged into a corner of the surface), so there is no interior edge to split.
  Index boundary_only_tets = 0;
};

/// Splits every interior edge of `mesh` whose endpoints are both boundary vertices at its
/// midpoint: the midpoint becomes a new vertex (appended after the existing ones, so the
/// surface's vertices keep their indices) and every tet around the edge is cut in two,
/// orientation kept. Boundary: the faces used by one tet; their edges are the boundary
/// edges, which are never split, so the boundary surface is unchanged. The new edges all
/// end at a new interior vertex, so one call leaves no spanning edge. Deterministic.
/// Preconditions: a valid tet mesh (validate()) whose tets are positively oriented.
SpanningEdgeSplit split_boundary_spanning_edges(TetMesh& mesh);

}  // namespace brenier
