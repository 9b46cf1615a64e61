// `brenier area-preserving MESH [--target auto|disk|sphere|circle-domain] -o OUT.obj
//  [--image IMAGE.obj] [--report R.json] [--importance FILE]`: area-preserving (or, with
// --importance, measure-controlled) map = conformal map + semi-discrete OT. OUT.obj carries
// per-corner UVs in [0,1]² and references OUT.mtl, whose texture OUT_checker.png is written
// beside it; IMAGE.obj holds the image (z = 0 in the plane, on the unit sphere for S²).
// SPDX-License-Identifier: GPL-3.0-or-later
#include <cmath>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "brenier/core/error.h"
#include "brenier/io/atomic_file.h"
#include "brenier/io/mesh_io.h"
#include "brenier/metrics/surface_distortion.h"
#include "brenier/param/area_preserving.h"
#include "brenier/param/importance.h"
#include "brenier/render/image.h"
#include "brenier/render/planar_picture.h"
#include "command.h"

namespace brenier::cli {

namespace fs = std::filesystem;

/// Per-corner texture coordinates in [0,1]² of an area-preserving result: (x+1)/2, (y+1)/2
/// for planar targets; Lambert's cylindrical equal-area coordinates for the sphere, unwrapped
/// per face across the date line (u may exceed 1 there) and with a pole corner taking the
/// mean longitude of the other corners.
void area_preserving_corner_uvs(const AreaPreservingResult& r, const Triangles& F, Points2& UV,
                                Triangles& FUV) {
  const Index m = static_cast<Index>(F.rows());
  if (r.target != ConformalTarget::Sphere) {
    UV.resize(r.image.rows(), 2);
    for (Index i = 0; i < r.image.rows(); ++i)
      UV(i, 0) = 0.5 * (r.image(i, 0) + 1), UV(i, 1) = 0.5 * (r.image(i, 1) + 1);
    FUV = F;
    return;
  }
  UV.resize(3 * m, 2);
  FUV.resize(m, 3);
  for (Index f = 0; f < m; ++f) {
    double u[3], v[3];
    bool pole[3];
    for (int k = 0; k < 3; ++k) {
      const Index i = F(f, k);
      u[k] = r.uv(i, 0), v[k] = r.uv(i, 1);
      pole[k] = std::hypot(r.image(i, 0), r.image(i, 1)) < 1e-12;
    }
    int ref = 0;
    while (ref < 3 && pole[ref]) ++ref;
    double sum = 0;
    int cnt = 0;
    for (int k = 0; k < 3; ++k) {
      if (pole[k] || ref == 3) continue;
      while (u[k] - u[ref] > 0.5) u[k] -= 1;
      while (u[k] - u[ref] < -0.5) u[k] += 1;
      sum += u[k], ++cnt;
    }
    if (cnt > 0) {
      const double mean_u = sum / cnt;
      for (int k = 0; k < 3; ++k)
        if (pole[k]) u[k] = mean_u;
      // keep the face inside [0, 1] when it can be
      double lo = std::min({u[0], u[1], u[2]});
      if (lo < 0) for (double& x : u) x += 1;
    }
    for (int k = 0; k < 3; ++k) {
      UV(3 * f + k, 0) = u[k], UV(3 * f + k, 1) = v[k];
      FUV(f, k) = 3 * f + k;
    }
  }
}

/// A checkerboard texture (squares × squares) for the MTL.
Image checker_texture(int size, int squares) {
  Image img(size, size);
  const Rgba light{242, 242, 242, 255}, dark{70, 110, 175, 255};
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x)
      img.set(x, y, ((x * squares / size) + (y * squares / size)) % 2 ? dark : light);
  return img;
}

/// Writes OUT.obj (UVs, mtllib), OUT.mtl, OUT_checker.png and, when `image_path` is not
/// empty, IMAGE.obj. Returns the files written.
std::vector<std::string> write_area_preserving_outputs(const fs::path& out, const fs::path& image_path,
                                                       const SurfaceMesh& mesh,
                                                       const AreaPreservingResult& r) {
  std::vector<std::string> files;
  const fs::path mtl = fs::path(out).replace_extension(".mtl");
  const fs::path png = out.parent_path() / (out.stem().string() + "_checker.png");
  write_png(png, checker_texture(1024, 16));
  files.push_back(png.string());
  write_file_atomically(mtl, [&](std::ostream& os) {
    os << "# Checkerboard texture of an area-preserving parameterization\n"
       << "newmtl brenier\nKa 1 1 1\nKd 1 1 1\nKs 0 0 0\nillum 1\nmap_Kd " << png.filename().string()
       << "\n";
  });
  files.push_back(mtl.string());
  SurfaceMesh tex = mesh;
  tex.vertex_properties.clear();
  area_preserving_corner_uvs(r, mesh.F, tex.UV, tex.FUV);
  SurfaceWriteOptions wo;
  wo.material_file = mtl.filename().string();
  write_surface_mesh(out, tex, wo);
  files.push_back(out.string());
  if (!image_path.empty()) {
    SurfaceMesh img;
    img.V = r.image;
    img.F = mesh.F;
    write_surface_mesh(image_path, img);
    files.push_back(image_path.string());
  }
  return files;
}

/// Distortion figures of the conformal and the area-preserving image (area ratios against
/// the plain input areas).
SurfaceMapMetrics area_preserving_metrics(const SurfaceMesh& mesh, const AreaPreservingResult& r,
                                          const Points3& image, bool per_face) {
  SurfaceMetricsOptions mo;
  mo.per_face = per_face;
  if (r.target == ConformalTarget::Sphere) {
    mo.image_kind = SurfaceImageKind::Sphere;
    return surface_map_metrics(mesh.V, mesh.F, image, mo);
  }
  return surface_map_metrics(mesh.V, mesh.F, Points2(image.leftCols<2>()), mo);
}

/// The JSON report: metrics of both maps side by side, OT figures, stages, seconds.
nlohmann::json area_preserving_report(const SurfaceMesh& mesh, const AreaPreservingResult& r,
                                      const SurfaceMapMetrics& conformal,
                                      const SurfaceMapMetrics& area_preserving) {
  nlohmann::json stages = nlohmann::json::array();
  for (const auto& s : r.stages)
    stages.push_back({{"name", s.name}, {"log_area_mean", s.log_area_mean},
                      {"folded_faces", s.folded_faces},
                      {"ot_max_relative_error", s.ot_max_relative_error},
                      {"ot_iterations", s.ot_iterations}, {"seconds", s.seconds}});
  nlohmann::json jc, ja;
  to_json(jc, conformal);
  to_json(ja, area_preserving);
  const bool importance = (r.face_share.array() != r.face_share[0]).any();
  return {
      {"target", std::string(to_string(r.target))},
      {"vertices", mesh.num_vertices()},
      {"faces", mesh.num_faces()},
      {"method",
       std::string("conformal map, ") +
           (r.crowding_rounds > 0
                ? "crowding rounds (clusters of crowded image points as single OT targets, "
                  "centroids, harmonic fill of each cluster), "
                : "") +
           "semi-discrete OT from the uniform measure on the domain to the image points with "
           "vertex-area masses (centroids of the power cells), mass correction, untangling of "
           "folded faces, local area polish"},
      {"conformal", jc},
      {"area_preserving", ja},
      {"conformal_seconds", r.conformal.seconds},
      {"ot",
       {{"max_relative_mass_error", r.ot_max_relative_error},
        {"rms_relative_mass_error", r.ot_rms_relative_error},
        {"error_norm", "max_i |mu(W_i) - nu_i| / nu_i of the kept solve"},
        {"newton_iterations", r.ot_iterations},
        {"solves", r.ot_solves},
        {"merged_targets", r.ot_merged_targets},
        {"crowding_rounds", r.crowding_rounds},
        {"crowded_vertices", r.crowded_vertices},
        {"seconds", r.ot_seconds},
        {"start", r.ot_start},
        {"domain_measure", r.domain_measure},
        {"outer_polygon_vertices", r.outer_polygon_vertices}}},
      {"importance", importance},
      {"log_area_vs_wanted_after_ot", r.log_area_ot},
      {"log_area_vs_wanted_final", r.log_area_final},
      {"folded_before_repair", r.folded_before_repair},
      {"folded_faces", r.folded_faces},
      {"forced_inversions", r.forced_inversions},
      {"untangle_moves", r.untangle_moves},
      {"polish_moves", r.polish_moves},
      {"polish_lbfgs_iterations", r.polish_lbfgs_iterations},
      {"stages", stages},
      {"seconds", r.seconds},
      {"warnings", r.warnings},
  };
}

/// Per-face weights from --importance FILE: a PLY with a vertex property, else a text file.
VectorXd importance_weights(const std::string& file, const SurfaceMesh& mesh) {
  if (format_from_extension(file) == MeshFormat::Ply) {
    const SurfaceMesh src = read_surface_mesh(file);
    return face_importance_from_vertices(mesh.F, vertex_importance_property(src, mesh.num_vertices()));
  }
  return read_importance_file(file, mesh);
}

namespace {

std::string fixed(double x, int digits) {
  std::ostringstream s;
  s << std::setprecision(digits) << x;
  return s.str();
}

struct ApArgs {
  std::string mesh, output, image, report, importance, target = "auto";
  int corrections = 3, polish = AreaPreservingOptions{}.polish_sweeps;
  bool spread = false;
  int crowding_rounds = AreaPreservingOptions{}.crowding_rounds;
  double crowding_length = AreaPreservingOptions{}.crowding_length;
  int continuation_steps = AreaPreservingOptions{}.continuation_steps;
  double angle_weight = AreaPreservingOptions{}.polish_angle_weight;
  int lbfgs = AreaPreservingOptions{}.polish_lbfgs_iterations;
};

CommandAction make_area_preserving(CLI::App& app, const GlobalOptions& global) {
  auto a = std::make_shared<ApArgs>();
  CLI::App* cmd = app.add_subcommand(
      "area-preserving",
      "Area-preserving map (conformal map + semi-discrete optimal transport) to the unit disk, "
      "a circle domain or the unit sphere; with --importance, a measure-controlled map");
  cmd->add_option("MESH", a->mesh, "Input surface mesh (genus 0)")->required();
  cmd->add_option("-o,--output", a->output,
                  "Output OBJ: the input mesh with per-corner UVs in [0,1]^2 and an MTL "
                  "(OUT.mtl) pointing to a checkerboard texture (OUT_checker.png)")
      ->required();
  cmd->add_option("--target", a->target, "auto, disk, sphere or circle-domain")
      ->check(CLI::IsMember({"auto", "disk", "sphere", "circle-domain"}));
  cmd->add_option("--image", a->image,
                  "Also write the image mesh: same vertices and faces, positions replaced by the "
                  "image (z = 0 in the plane, on the unit sphere for the sphere)");
  cmd->add_option("--report", a->report, "Write a JSON report (conformal vs area-preserving figures)");
  cmd->add_option("--importance", a->importance,
                  "Importance: a PLY with a vertex property 'importance'/'quality', or a text "
                  "file: one value per vertex, 'faces K i j ...', or 'ball V RADIUS K "
                  "[euclidean|geodesic]'");
  cmd->add_option("--mass-corrections", a->corrections, "OT re-solves with corrected masses")
      ->check(CLI::Range(0, 50));
  cmd->add_option("--polish-sweeps", a->polish, "Sweeps of the local area polish (0 = off)")
      ->check(CLI::Range(0, 10000));
  cmd->add_option("--polish-lbfgs", a->lbfgs,
                  "Iterations of the global (L-BFGS) stage of the area polish (0 = off)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  cmd->add_option("--polish-angle-weight", a->angle_weight,
                  "Weight of the conformal (MIPS) term in the area polish: higher keeps angles "
                  "better, at some cost in area accuracy")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_flag("--spread", a->spread,
                "Crowding-robust first stage: OT from the input-area measure on the conformal "
                "image to uniform samples, before the classic step (slower; for conformal "
                "images crowded beyond what the classic step can start from)");
  cmd->add_option("--crowding-rounds", a->crowding_rounds,
                  "Rounds of the crowding route (cluster OT + harmonic fill) at most (0 = off)")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  cmd->add_option("--crowding-length", a->crowding_length,
                  "Image edges shorter than this fraction of the mean vertex spacing count as "
                  "crowded")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--continuation-steps", a->continuation_steps,
                  "Mass-continuation steps after the crowding rounds (0 = off)")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  return [a, &global]() {
    const SurfaceMesh mesh = read_surface_mesh(a->mesh);
    AreaPreservingOptions opt;
    opt.target = parse_conformal_target(a->target);
    opt.mass_corrections = a->corrections;
    opt.polish_sweeps = a->polish;
    opt.polish_lbfgs_iterations = a->lbfgs;
    opt.spread = a->spread;
    opt.crowding_rounds = a->crowding_rounds;
    opt.crowding_length = a->crowding_length;
    opt.continuation_steps = a->continuation_steps;
    opt.polish_angle_weight = a->angle_weight;
    if (!a->importance.empty()) opt.face_importance = importance_weights(a->importance, mesh);
    const ConformalTopology topo = conformal_topology(mesh);
    check_conformal_topology(topo, opt.target);
    progress(global, a->mesh + ": " + std::to_string(mesh.num_vertices()) + " vertices, " +
                         std::to_string(mesh.num_faces()) + " faces, " +
                         std::to_string(topo.boundary_loops) + " boundary loops, genus " +
                         std::to_string(topo.genus));
    const AreaPreservingResult r = area_preserving_map(mesh, opt);
    const SurfaceMapMetrics mc = area_preserving_metrics(mesh, r, r.conformal.image, false);
    const SurfaceMapMetrics ma = area_preserving_metrics(mesh, r, r.image, false);
    progress(global, std::string(to_string(r.target)) + " conformal map: logA " +
                         fixed(mc.log_area_mean, 4) + ", QC " + fixed(mc.qc_mean, 5) + ", " +
                         fixed(r.conformal.seconds, 3) + " s");
    progress(global, "area-preserving map: logA " + fixed(ma.log_area_mean, 4) + " (vs wanted " +
                         fixed(r.log_area_final, 4) + "), QC " + fixed(ma.qc_mean, 5) +
                         ", OT mass error " + fixed(r.ot_max_relative_error, 3) + " (" +
                         std::to_string(r.ot_iterations) + " Newton iterations, " +
                         std::to_string(r.ot_solves) + " solves), " +
                         std::to_string(r.folded_before_repair) + " folded faces before repair, " +
                         std::to_string(r.folded_faces) + " after, " + fixed(r.seconds, 3) + " s");
    for (const auto& w : r.warnings) progress(global, "warning: " + w);
    if (r.folded_faces > 0)
      std::cerr << "brenier: warning: " << r.folded_faces
                << " folded faces remain in the area-preserving map\n";
    write_area_preserving_outputs(a->output, a->image, mesh, r);
    if (!a->report.empty()) {
      nlohmann::json j = area_preserving_report(mesh, r, mc, ma);
      j["input"] = a->mesh;
      j["output"] = a->output;
      j["image"] = a->image;
      j["importance_file"] = a->importance;
      write_file_atomically(a->report, [&](std::ostream& os) { os << j.dump(2) << '\n'; });
    }
    if (!r.image.allFinite()) throw NumericalError("area-preserving map produced non-finite positions");
    return kOk;
  };
}

const bool registered = register_command("area-preserving", make_area_preserving);

}  // namespace
}  // namespace brenier::cli
