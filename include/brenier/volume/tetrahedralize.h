// Tetrahedral meshes from closed surfaces, by running the external `tetgen` program
// (Si, "TetGen, a Delaunay-based quality tetrahedral mesh generator", ACM TOMS 41(2) 2015).
//
// TetGen is AGPL-licensed, so it is never linked: the surface is written to a temporary
// folder as a TetGen .smesh file (nodes in the surface's vertex order, one facet per
// triangle), `tetgen -<switches> input.smesh` runs as a child process (stdin closed, its
// output captured to a log file, killed after `timeout_seconds`), and the .node/.ele it writes
// are read back with read_tet_mesh. The default switches "pq1.414Y" ask for a quality mesh
// (radius-edge ratio ≤ 1.414) that keeps the input surface: no Steiner point on the surface.
//
// Result: the surface's n vertices come first, in the surface's order and with their exact
// input coordinates (the repaired ones when a self-intersection was repaired, see below) (TetGen's printed coordinates are checked to be within 1e-9·max(1, max|x|)
// of the input and then replaced by the input values); when TetGen reorders them, the output
// is permuted back. Interior (Steiner) vertices follow: TetGen's, then the midpoints of the
// split spanning edges (split_spanning_edges). Tets are positively oriented
// (det[v1−v0, v2−v0, v3−v0] > 0; TetGen's are swapped where needed). The boundary surface of
// the result is checked to be exactly the input triangles (as vertex sets).
//
// Self-intersections. TetGen refuses a self-intersecting surface, so the surface is first
// checked (check/self_intersections.h, exact predicates). When it self-intersects and
// repair_self_intersections is on (default), repair_self_intersections() moves the vertices
// near the intersections (local fairing and inward offset, connectivity and vertex order
// kept, each vertex within repair.max_displacement of the bounding-box diagonal) until none
// is left, and TetGen meshes the repaired surface: the result's first n vertices are then the
// repaired positions (result.repair says how many moved and how far), not the input's. When
// repair is off or does not succeed: InputError saying how many face pairs intersect, where,
// and what the repair reached — TetGen is not run.
//
// Failure (all InputError unless noted, the message names the tetgen command and the last
// lines of its output): `tetgen` not found (the message says how to install it), a non-zero
// exit or a crash (e.g. a self-intersecting input, which TetGen refuses), a timeout
// (NumericalError), missing or malformed output, surface vertices not kept, or surface
// triangles split (boundary not preserved). The input must be a closed, consistently oriented
// triangle surface without duplicate vertices (not checked beyond what TetGen checks).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <string>

#include "brenier/check/self_intersections.h"
#include "brenier/mesh/surface_mesh.h"
#include "brenier/mesh/tet_mesh.h"
#include "brenier/mesh/tet_refine.h"

namespace brenier {

struct TetrahedralizeOptions {
  std::string switches = "pq1.414Y";  ///< TetGen command-line switches, without the '-'
  double max_volume = 0;              ///< > 0: adds "a<max_volume>" (max tet volume)
  std::string executable = "tetgen";  ///< program name (searched on PATH) or path
  double timeout_seconds = 600;       ///< the child is killed after this long
  bool quiet = false;  ///< adds "Q" (TetGen prints less: its self-intersection report is lost)
  bool check_self_intersections = true;   ///< exact check before TetGen runs
  bool repair_self_intersections = true;  ///< repair them (see above) instead of failing
  SelfIntersectionRepairOptions repair;
  /// Splits the interior edges between two surface vertices at their midpoints afterwards
  /// (tet_refine.h), so that no tet has all four vertices on the surface unless all its edges
  /// are surface edges: maps with a prescribed boundary can then move every such tet.
  bool split_spanning_edges = true;
};

struct TetrahedralizeResult {
  TetMesh mesh;
  Index surface_vertices = 0;    ///< the first surface_vertices of mesh.V are the input's
  Index steiner_vertices = 0;    ///< added inside (mesh.V.rows() − surface_vertices)
  SpanningEdgeSplit split;       ///< the spanning-edge splits (their midpoints are Steiner)
  bool reordered = false;        ///< TetGen returned the surface vertices in another order
  Index flipped_tets = 0;        ///< tets whose orientation was swapped to positive
  std::string command;           ///< the command line that ran
  std::string log_tail;          ///< last lines of TetGen's output
  SelfIntersectionRepair repair;  ///< initial_pairs = 0: the surface did not self-intersect
  double self_intersection_seconds = 0;  ///< check (and repair)
  double seconds = 0;            ///< wall time of the whole call
};

/// Whether `executable` can be found (a path that exists, or a name on PATH).
bool tetgen_available(const std::string& executable = "tetgen");

/// Tetrahedralizes the closed surface `surface` (see above); throws on failure.
TetrahedralizeResult tetrahedralize(const SurfaceMesh& surface,
                                    const TetrahedralizeOptions& options = {});

}  // namespace brenier
