// Topology triage for the conformal maps, and the target dispatcher.
// SPDX-License-Identifier: GPL-3.0-or-later
#include <string>

#include "brenier/conformal/conformal_map.h"
#include "brenier/core/error.h"
#include "brenier/mesh/topology.h"
#include "map_common.h"

namespace brenier {

std::string_view to_string(ConformalTarget target) {
  switch (target) {
    case ConformalTarget::Auto: return "auto";
    case ConformalTarget::Disk: return "disk";
    case ConformalTarget::Sphere: return "sphere";
    case ConformalTarget::CircleDomain: return "circle-domain";
  }
  return "?";
}

ConformalTarget parse_conformal_target(std::string_view name) {
  if (name == "auto") return ConformalTarget::Auto;
  if (name == "disk") return ConformalTarget::Disk;
  if (name == "sphere") return ConformalTarget::Sphere;
  if (name == "circle-domain" || name == "circle_domain") return ConformalTarget::CircleDomain;
  throw InputError("unknown conformal target '" + std::string(name) +
                   "' (expected auto, disk, sphere or circle-domain)");
}

ConformalTopology conformal_topology(const SurfaceMesh& mesh) {
  const SurfaceTopology topo(mesh.F, mesh.num_vertices());
  ConformalTopology t;
  t.vertices = mesh.num_vertices();
  t.faces = mesh.num_faces();
  t.edges = topo.num_edges();
  t.unreferenced_vertices = static_cast<Index>(topo.unreferenced_vertices().size());
  t.components = topo.num_components();
  t.boundary_loops = static_cast<Index>(topo.boundary_loops().size());
  t.euler_characteristic = topo.euler_characteristic();
  t.non_manifold_edges = static_cast<Index>(topo.non_manifold_edges().size());
  t.non_manifold_vertices = static_cast<Index>(topo.non_manifold_vertices().size());
  t.misoriented_edges = static_cast<Index>(topo.inconsistently_oriented_edges().size());
  t.genus = t.manifold() ? topo.genus() : 0;
  return t;
}

namespace {

std::string describe(const ConformalTopology& t) {
  return "V=" + std::to_string(t.vertices) + " F=" + std::to_string(t.faces) +
         " components=" + std::to_string(t.components) + " boundary loops=" +
         std::to_string(t.boundary_loops) + " Euler characteristic=" +
         std::to_string(t.euler_characteristic) + " genus=" + std::to_string(t.genus);
}

/// Throws for problems that rule out every conformal target.
void check_common(const ConformalTopology& t) {
  if (t.faces == 0) throw InputError("conformal map: the mesh has no faces");
  if (!t.manifold())
    throw InputError("conformal map: the mesh is not manifold (" +
                     std::to_string(t.non_manifold_edges) + " non-manifold edges, " +
                     std::to_string(t.non_manifold_vertices) +
                     " non-manifold vertices); repair it first (split non-manifold vertices, "
                     "remove faces on edges shared by more than two faces)");
  if (!t.oriented())
    throw InputError("conformal map: the faces are not consistently oriented (" +
                     std::to_string(t.misoriented_edges) +
                     " edges traversed the same way by both faces); reorient the mesh first");
  if (t.components != 1)
    throw InputError("conformal map: the mesh has " + std::to_string(t.components) +
                     " connected components; map each component separately (" + describe(t) +
                     ")");
  if (t.genus != 0)
    throw InputError("conformal map: genus " + std::to_string(t.genus) +
                     " surface: no conformal map to the disk, sphere or a circle domain exists; "
                     "cut it along " + std::to_string(2 * t.genus) +
                     " handle loops into a disk first, or use a map to a flat torus / "
                     "hyperbolic domain (" + describe(t) + ")");
}

}  // namespace

ConformalTarget choose_conformal_target(const ConformalTopology& t) {
  check_common(t);
  if (t.boundary_loops == 0) return ConformalTarget::Sphere;
  if (t.boundary_loops == 1) return ConformalTarget::Disk;
  return ConformalTarget::CircleDomain;
}

void check_conformal_topology(const ConformalTopology& t, ConformalTarget target) {
  const ConformalTarget natural = choose_conformal_target(t);
  if (target == ConformalTarget::Auto || target == natural) return;
  const std::string want(to_string(target)), have(to_string(natural));
  std::string why;
  if (target == ConformalTarget::Disk)
    why = t.boundary_loops == 0 ? "a closed surface has no boundary to send to the circle"
                                : "a disk map needs exactly one boundary loop, this mesh has " +
                                      std::to_string(t.boundary_loops);
  else if (target == ConformalTarget::Sphere)
    why = "a sphere map needs a closed surface, this mesh has " +
          std::to_string(t.boundary_loops) + " boundary loop(s) (fill the holes first)";
  else
    why = "a circle domain needs at least two boundary loops, this mesh has " +
          std::to_string(t.boundary_loops);
  throw InputError("conformal map: no " + want + " map: " + why + "; target '" + have +
                   "' fits this mesh (" + describe(t) + ")");
}

ConformalResult conformal_map(const SurfaceMesh& mesh, ConformalTarget target,
                              const ConformalOptions& options) {
  using namespace conformal_detail;
  const auto t0 = Clock::now();
  validate(mesh, "conformal map input");
  const ConformalTopology t = conformal_topology(mesh);
  check_conformal_topology(t, target);
  if (target == ConformalTarget::Auto) target = choose_conformal_target(t);
  ConformalResult r = target == ConformalTarget::Sphere
                          ? sphere_map(mesh, options, true)
                          : planar_circle_map(mesh, options, target, true);
  r.seconds = seconds_since(t0);  // the triage included
  return r;
}

}  // namespace brenier
