// Boundary maps of a tet mesh onto the boundary of a codomain (step 1 of Paillé & Poulin,
// "As-conformal-as-possible discrete volumetric mapping", Computers & Graphics 36(5), SMI 2012):
// the unit ball, the cube [−1, 1]³, or a user-supplied correspondence (polycubes).
//
//  * Ball: the spherical conformal map of the boundary surface (conformal/conformal_map.h,
//    conformal_sphere_map, Möbius-balanced). SphereMethod::Radial instead projects each
//    boundary vertex radially from the centroid of the boundary vertices onto the unit sphere
//    (exact for meshes whose boundary already lies on a sphere around that point; used by
//    tests, and by Auto when the boundary is round to 1e-9). SphereMethod::AreaPreserving is
//    the area-preserving sphere map of the boundary (param/area_preserving.h: conformal map,
//    OT on S², flip repair; no mass correction or polish, OT to `area_ot_tolerance`). Auto
//    takes it when the conformal map collapses boundary faces to points (image area below
//    1e-12 of the mean: on man.off 10 747 of 34 986 faces, the limbs squeezed by orders of
//    magnitude), where a harmonic map has coincident boundary values and the OT coincident
//    targets; `method` then says so.
//  * Cube (CubeMethod::Patches, the default): the sphere map above, then the sphere cut into
//    six patches by 12 mesh-edge paths. The 8 corners are the boundary vertices whose sphere
//    images are closest to the directions (±1, ±1, ±1)/√3; each cube edge is the shortest
//    path (sum of sphere chord lengths) between its two corner vertices that avoids the other
//    corners and the paths already made, so the paths are vertex-disjoint and follow the
//    great-circle arcs that the radial projection sends onto the cube edges. The faces they
//    enclose must form six disks, each bounded by the four edges of one cube face (checked;
//    otherwise the snapping below is used and `method` says why). Corner vertices go to the
//    cube corners, path vertices onto their edge by chord length along the path, and each
//    patch's interior vertices by the harmonic map with mean-value weights (Floater 2003) of
//    the sphere image, the patch boundary fixed on the square. Positive weights and a convex
//    boundary make each patch map an embedding (Tutte–Floater) as long as no edge inside a
//    patch joins two vertices of one side, which a shortest path guarantees (it would have
//    taken that edge): so no boundary triangle is flattened or flipped. The map is as
//    conformal as the sphere map and the mean-value harmonic map of each patch make it.
//  * Cube (CubeMethod::Snap, the earlier method, also the fallback): the sphere map above,
//    then the cube–sphere correspondence of the radial
//    (gnomonic) projection p = u / ‖u‖∞, which sends the six spherical squares cut out by the
//    planes |x| = |y|, |y| = |z|, |z| = |x| onto the six faces, their arcs onto the 12 edges
//    and their 8 triple points onto the 8 corners. Each boundary triangle is labelled with the
//    cube face of its (sphere) centroid; a vertex whose triangles carry one label is projected
//    onto that face, two labels onto the edge between them (the shared coordinates clamped
//    to ±1), three onto their corner. So every boundary triangle lies flat in one closed face,
//    edges and corners are made of mesh edges and vertices, and the map is as conformal as
//    the sphere map composed with the (non-conformal, bounded) gnomonic projection. Triangles
//    this snapping flattens (all three vertices on one edge, or two on one corner) are counted
//    in degenerate_faces, labels that cannot be realized (opposite faces meeting, > 3 labels,
//    a corner reached by several vertices) in conflicts; neither is hidden.
//  * Correspondence file: text, one line "i x y z" per boundary vertex (i its 0-based index in
//    the tet mesh; blank lines and lines starting with '#' ignored). Every boundary vertex must
//    appear exactly once and nothing else (InputError naming the line otherwise).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "brenier/core/types.h"
#include "brenier/mesh/tet_mesh.h"

namespace brenier {

enum class VolumeCodomain { Ball, Cube, Polycube };
std::string_view to_string(VolumeCodomain codomain);
/// "ball", "cube", "polycube"; InputError otherwise.
VolumeCodomain parse_volume_codomain(std::string_view name);

enum class SphereMethod {
  /// Radial when the boundary is already round (1e-9 relative), else Conformal, replaced by
  /// AreaPreserving when the conformal map collapses faces to points (crowding)
  Auto,
  Conformal,       ///< conformal_sphere_map of the boundary surface
  Radial,          ///< radial projection from the boundary vertices' centroid
  AreaPreserving,  ///< area_preserving_map of the boundary surface onto S² (param module)
};

enum class CubeMethod {
  Patches,  ///< six patches cut by corner-to-corner shortest paths, harmonic per face (default)
  Snap,     ///< per-triangle face labels, vertices snapped onto faces, edges and corners
};

struct BoundaryMapOptions {
  SphereMethod sphere = SphereMethod::Auto;
  /// Patches falls back to Snap when the patches are not six disks (method says so); to get
  /// an InputError instead, set require_patches.
  CubeMethod cube = CubeMethod::Patches;
  bool require_patches = false;
  /// AreaPreserving: max relative cell-area error of its OT on S² (the map only has to be
  /// uncrowded and fold-free; it is the Dirichlet data of a harmonic map, not the result).
  double area_ot_tolerance = 1e-3;
};

/// Dirichlet data of a volumetric map: positions for the boundary vertices of a tet mesh.
struct BoundaryMap {
  VolumeCodomain codomain = VolumeCodomain::Ball;
  std::vector<Index> vertices;  ///< boundary vertices (tet-mesh indices, increasing)
  Points3 positions;            ///< their images (vertices.size() × 3)
  std::string method;           ///< how it was made, in words
  SphereMethod sphere_used = SphereMethod::Radial;
  double sphere_qc_mean = 0;    ///< conformal sphere map: area-weighted mean σmax/σmin
  Index sphere_flipped_faces = 0;
  double sphere_log_area = 0;   ///< area-preserving sphere map: its logA (else 0)
  Index degenerate_faces = 0;   ///< boundary triangles of zero image area
  Index conflicts = 0;          ///< cube (snap): vertices whose labels could not be realized
  Index inverted_faces = 0;     ///< cube: boundary triangles oriented against their sphere image
  CubeMethod cube_used = CubeMethod::Patches;  ///< cube: the method that made the positions
  double seconds = 0;
};

/// Boundary vertices of a tet mesh (vertices of faces used by one tet), increasing.
std::vector<Index> tet_boundary_vertices(const TetMesh& mesh);

/// Ball or cube boundary map (see above). Throws InputError for a boundary that is not a
/// closed genus-0 surface; conformal-map failures propagate (NumericalError).
BoundaryMap map_boundary(const TetMesh& mesh, VolumeCodomain codomain,
                         const BoundaryMapOptions& options = {});

/// Reads a correspondence file (format above) for `mesh`; codomain Polycube.
BoundaryMap read_boundary_correspondence(const std::filesystem::path& path, const TetMesh& mesh);
/// Writes `map` in the same format (exact round trip).
void write_boundary_correspondence(const std::filesystem::path& path, const BoundaryMap& map);

}  // namespace brenier
