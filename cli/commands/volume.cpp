// `brenier volume IN -o OUT.mesh --method harmonic|acap|es|volume-preserving
//  --codomain ball|cube|polycube FILE [--omega w] [--solver ...] [--report R.json]
//  [--cut CUT.png] [--histogram HIST.png] [--importance FILE] [--morph N [--morph-to B]]
//  [--no-repair] [--trim-fraction F]`:
// volumetric harmonic / ACAP / E_s map of a tet mesh (or of a closed surface, tetrahedralized
// first with the tetgen program) onto the ball, the cube or a given polycube boundary, or the
// volume-preserving (with --importance, measure-controlled) map onto the ball (harmonic map +
// semi-discrete OT, volume/volume_preserving.h). OUT has IN's tet-mesh vertices in the same
// order and the same tets, positions replaced by the image. --morph N also writes the N frames
// of the solid-to-image morph (OUT_000.mesh …, OUT_000.png …, volume/morph.h); with
// --morph-to B (a tet mesh with IN's tets, volume-preserving only) the morph goes on through
// the ball to B: IN → its ball image → B's ball image (the same method, importance and
// settings) → B, both solids scaled to the ball's volume.
// SPDX-License-Identifier: GPL-3.0-or-later
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

#include "brenier/core/error.h"
#include "brenier/io/atomic_file.h"
#include "brenier/io/mesh_io.h"
#include "brenier/metrics/volume_distortion.h"
#include "brenier/render/histogram_plot.h"
#include "brenier/render/image.h"
#include "brenier/render/planar_picture.h"
#include "brenier/volume/boundary_map.h"
#include "brenier/volume/morph.h"
#include "brenier/volume/tetrahedralize.h"
#include "brenier/volume/volume_importance.h"
#include "brenier/volume/volume_preserving.h"
#include "brenier/volume/volume_preserving_report.h"
#include "brenier/volume/volumetric_map.h"
#include "command.h"
#include "mesh_input.h"

namespace brenier::cli {
namespace {

struct VolumeArgs {
  std::string input, output, report, cut, histogram, tet_output, method = "acap";
  std::vector<std::string> codomain = {"ball"};
  std::string boundary_file, solver = "multigrid", sphere = "auto", switches = "pq1.414Y";
  double omega = 0.5;
  double threshold = 10;
  double cut_height = 0.5;
  int acap_iterations = 1;
  std::string importance, morph_to;
  int morph = 0;
  int mass_corrections = 1, polish_sweeps = 100;
  double ot_tolerance = 1e-6;
  bool keep_boundary_centroids = false;
  std::string cube_method = "patches";
  bool no_inversion_guard = false;
  bool no_repair = false;
  bool no_split = false;
  bool untangle_fixed_boundary = false, untangle_current_reference = false;
  bool no_global_untangle = false;
  double global_untangle_theta = VolumePreservingOptions{}.global_untangle_options.theta;
  double trim_fraction = 0.003;
};

constexpr const char* kVolumePreserving = "volume-preserving";

SphereMethod parse_sphere_method(const std::string& name) {
  return name == "conformal"         ? SphereMethod::Conformal
         : name == "radial"          ? SphereMethod::Radial
         : name == "area-preserving" ? SphereMethod::AreaPreserving
                                     : SphereMethod::Auto;
}

std::string num(double x, int digits = 6) {
  std::ostringstream s;
  s << std::setprecision(digits) << x;
  return s.str();
}

// Cut of the image by the plane z = z0: one convex polygon per crossing tet, fanned into
// triangles, each carrying its tet's value.
void planar_cut(const Points3& X, const Tetrahedra& T, double z0, const VectorXd& value,
                Points2& P, Triangles& F, VectorXd& fv) {
  std::vector<Eigen::Vector2d> pts;
  std::vector<std::array<Index, 3>> tris;
  std::vector<double> vals;
  static const int edges[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
  for (Index t = 0; t < T.rows(); ++t) {
    double d[4];
    bool pos = false, neg = false;
    for (int k = 0; k < 4; ++k) {
      d[k] = X(T(t, k), 2) - z0;
      (d[k] >= 0 ? pos : neg) = true;
    }
    if (!pos || !neg) continue;
    std::vector<Eigen::Vector2d> poly;
    for (const auto& e : edges) {
      const double a = d[e[0]], b = d[e[1]];
      if ((a >= 0) == (b >= 0)) continue;
      const double s = a / (a - b);
      const Eigen::Vector3d p = (1 - s) * X.row(T(t, e[0])).transpose() + s * X.row(T(t, e[1])).transpose();
      poly.emplace_back(p.x(), p.y());
    }
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (const auto& p : poly) c += p;
    c /= static_cast<double>(poly.size());
    std::sort(poly.begin(), poly.end(), [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
      return std::atan2(a.y() - c.y(), a.x() - c.x()) < std::atan2(b.y() - c.y(), b.x() - c.x());
    });
    const Index base = static_cast<Index>(pts.size());
    for (const auto& p : poly) pts.push_back(p);
    for (std::size_t k = 1; k + 1 < poly.size(); ++k) {
      tris.push_back({base, base + static_cast<Index>(k), base + static_cast<Index>(k + 1)});
      vals.push_back(value(t));
    }
  }
  P.resize(pts.size(), 2);
  for (std::size_t i = 0; i < pts.size(); ++i) P.row(i) = pts[i].transpose();
  F.resize(tris.size(), 3);
  for (std::size_t i = 0; i < tris.size(); ++i) F.row(i) << tris[i][0], tris[i][1], tris[i][2];
  fv = Eigen::Map<const VectorXd>(vals.data(), static_cast<Index>(vals.size()));
}

nlohmann::json solve_json(const SolveFigures& f) {
  return {{"unknowns", f.unknowns},         {"nonzeros", f.nonzeros},
          {"assemble_seconds", f.assemble_seconds}, {"solve_seconds", f.solve_seconds},
          {"iterations", f.iterations},     {"relative_residual", f.relative_residual}};
}


CommandAction make_volume(CLI::App& app, const GlobalOptions& global) {
  auto a = std::make_shared<VolumeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "volume", "Volumetric map of a tet mesh: harmonic or as-conformal-as-possible (ACAP, "
                "Paille & Poulin 2012) onto the ball, the cube or a polycube; volume-preserving "
                "(3D optimal transport, fold-free repair) onto the ball");
  cmd->add_option("IN", a->input,
                  "Tet mesh (.mesh .node/.ele .vtk .msh) or closed surface (tetrahedralized "
                  "first with the tetgen program)")
      ->required();
  cmd->add_option("-o,--output", a->output,
                  "Output tet mesh (.mesh .vtk ...): IN's tet-mesh vertices in the same order and "
                  "the same tets, positions replaced by the image")
      ->required();
  cmd->add_option("--method", a->method,
                  "harmonic, acap, es (scaled-rotated Jacobian) or volume-preserving (harmonic "
                  "map + optimal transport in the ball; --codomain ball)")
      ->check(CLI::IsMember({"harmonic", "acap", "es", kVolumePreserving}));
  cmd->add_option("--codomain", a->codomain,
                  "ball, cube, or 'polycube FILE' (FILE: lines 'vertex x y z' for every "
                  "boundary vertex)")
      ->expected(1, 2);
  cmd->add_option("--omega", a->omega, "ACAP weight of uniform scaling vs orthogonality, in (0,1)")
      ->check(CLI::Range(1e-6, 1 - 1e-6));
  cmd->add_option("--solver", a->solver,
                  "multigrid (smoothed-aggregation AMG + CG, the default), cholmod, jacobi-cg "
                  "or laplacian-pcg")
      ->check(CLI::IsMember({"multigrid", "cholmod", "jacobi-cg", "laplacian-pcg"}));
  cmd->add_option("--sphere", a->sphere,
                  "Boundary sphere map: auto (radial if the boundary is already round, else "
                  "conformal, area-preserving where the conformal map collapses faces), "
                  "conformal, radial or area-preserving")
      ->check(CLI::IsMember({"auto", "conformal", "radial", "area-preserving"}));
  cmd->add_option("--acap-iterations", a->acap_iterations, "ACAP rotation updates (1 = paper)")
      ->check(CLI::Range(1, 100));
  cmd->add_option("--report", a->report, "Write a JSON report (figures, seconds)");
  cmd->add_option("--cut", a->cut, "PNG: planar cut z = const of the image colored by E_angle");
  cmd->add_option("--cut-height", a->cut_height,
                  "Cut plane height as a fraction of the image's z range (default 0.5)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--histogram", a->histogram,
                  "PNG: histograms of per-tet E_angle, harmonic and the result");
  cmd->add_option("--threshold", a->threshold,
                  "Thresholded energies drop tets above this value (default 10)");
  cmd->add_option("--trim-fraction", a->trim_fraction,
                  "Trimmed energies drop the largest per-tet values up to this fraction of the "
                  "volume (default 0.003, the paper's 0.3 %; 0 keeps every tet)")
      ->check(CLI::Range(0.0, 0.5));
  cmd->add_flag("--no-repair", a->no_repair,
                "When IN is a surface: do not repair self-intersections before tetgen (a "
                "self-intersecting surface is then an error)");
  cmd->add_flag("--no-split", a->no_split,
                "When IN is a surface: keep tetgen's mesh as it is (by default every interior "
                "edge between two surface vertices is split at its midpoint, so that the "
                "boundary map alone fixes no tet)");
  cmd->add_option("--tet-output", a->tet_output,
                  "When IN is a surface: also write the tetrahedralized source mesh");
  cmd->add_option("--tetgen-switches", a->switches, "TetGen switches (default pq1.414Y)");
  cmd->add_option("--importance", a->importance,
                  "volume-preserving: importance file (one value per vertex, or regions 'box "
                  "XMIN YMIN ZMIN XMAX YMAX ZMAX K', 'sphere CX CY CZ R K', 'field THRESHOLD K "
                  "values...', 'tets K indices...'): a region gets K times its volume share");
  cmd->add_option("--morph", a->morph,
                  "Also write N frames of the morph from the solid (scaled to the ball's "
                  "volume) to its image: OUT_000.mesh ... and OUT_000.png ...")
      ->check(CLI::Range(2, 10000));
  cmd->add_option("--morph-to", a->morph_to,
                  "volume-preserving, with --morph: a second solid (tet mesh with IN's tets); "
                  "the morph goes from IN through the ball to it");
  cmd->add_option("--mass-corrections", a->mass_corrections,
                  "volume-preserving: OT re-solves with corrected masses (default 1)")
      ->check(CLI::Range(0, 50));
  cmd->add_option("--polish-sweeps", a->polish_sweeps,
                  "volume-preserving: sweeps of the local volume polish (default 100, 0 = off)")
      ->check(CLI::Range(0, 100000));
  cmd->add_option("--ot-tolerance", a->ot_tolerance,
                  "volume-preserving: max relative OT cell-mass error (default 1e-6)")
      ->check(CLI::Range(1e-14, 1e-1));
  cmd->add_option("--cube-method", a->cube_method,
                  "Cube boundary map: patches (six patches mapped onto the faces, default) or "
                  "snap (sphere map snapped to corners and edges)")
      ->check(CLI::IsMember({"patches", "snap"}));
  cmd->add_flag("--no-inversion-guard", a->no_inversion_guard,
                "ACAP: keep the plain solve even where it inverts tets the harmonic map keeps "
                "positive");
  cmd->add_flag("--untangle-fixed-boundary", a->untangle_fixed_boundary,
                "volume-preserving: in the barrier repair, hold boundary vertices fixed instead "
                "of sliding them on the sphere");
  cmd->add_flag("--untangle-current-reference", a->untangle_current_reference,
                "volume-preserving: in the barrier repair, a tet already positive is its own "
                "reference (default: every tet's reference is the input tet scaled to its "
                "wanted volume)");
  cmd->add_flag("--no-global-untangle", a->no_global_untangle,
                "volume-preserving: skip the whole-mesh foldover-free stage after the OT (the "
                "local repair passes alone)");
  cmd->add_option("--global-untangle-theta", a->global_untangle_theta,
                  "volume-preserving: weight of volume against shape in the whole-mesh stage")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_flag("--keep-boundary-centroids", a->keep_boundary_centroids,
                "volume-preserving: leave boundary vertices at their cell centroids instead of "
                "projecting them onto the sphere");
  return [a, &global]() {
    const std::string codomain_name = a->codomain.empty() ? "ball" : a->codomain[0];
    const VolumeCodomain codomain = parse_volume_codomain(codomain_name);
    if (codomain == VolumeCodomain::Polycube && a->codomain.size() != 2)
      throw InputError("--codomain polycube needs the correspondence FILE after it");
    if (codomain != VolumeCodomain::Polycube && a->codomain.size() != 1)
      throw InputError("--codomain " + codomain_name + " takes no file");
    const bool preserving = a->method == kVolumePreserving;
    if (preserving && codomain != VolumeCodomain::Ball)
      throw InputError("--method volume-preserving maps onto the ball only (--codomain ball), "
                       "not onto the " + codomain_name);
    if (!preserving && !a->importance.empty())
      throw InputError("--importance needs --method volume-preserving");
    if (!a->morph_to.empty() && (!preserving || a->morph == 0))
      throw InputError("--morph-to needs --method volume-preserving and --morph N");

    AnyMesh any = read_any_mesh(a->input);
    TetMesh mesh;
    nlohmann::json tet_json = nullptr;
    if (auto* s = std::get_if<SurfaceMesh>(&any)) {
      TetrahedralizeOptions to;
      to.switches = a->switches;
      to.repair_self_intersections = !a->no_repair;
      to.split_spanning_edges = !a->no_split;
      progress(global, a->input + ": closed surface, " + std::to_string(s->num_vertices()) +
                           " vertices; tetrahedralizing with tetgen -" + a->switches);
      TetrahedralizeResult tr = tetrahedralize(*s, to);
      tet_json = {{"command", tr.command}, {"surface_vertices", tr.surface_vertices},
                  {"steiner_vertices", tr.steiner_vertices}, {"reordered", tr.reordered},
                  {"split_spanning_edges",
                   {{"edges", tr.split.split_edges},
                    {"passes", tr.split.passes},
                    {"boundary_only_tets_left", tr.split.boundary_only_tets}}},
                  {"self_intersection_repair",
                   {{"enabled", to.repair_self_intersections},
                    {"initial_pairs", tr.repair.initial_pairs},
                    {"final_pairs", tr.repair.final_pairs},
                    {"moved_vertices", tr.repair.moved_vertices},
                    {"max_displacement_relative", tr.repair.max_displacement_relative},
                    {"message", tr.repair.message}}},
                  {"seconds", tr.seconds}};
      mesh = std::move(tr.mesh);
      if (!a->tet_output.empty()) write_tet_mesh(a->tet_output, mesh);
    } else {
      mesh = std::get<TetMesh>(std::move(any));
    }
    progress(global, "tet mesh: " + std::to_string(mesh.num_vertices()) + " vertices, " +
                         std::to_string(mesh.num_tets()) + " tets");

    BoundaryMap boundary;
    if (codomain == VolumeCodomain::Polycube) {
      boundary = read_boundary_correspondence(a->codomain[1], mesh);
    } else {
      BoundaryMapOptions bo;
      bo.sphere = parse_sphere_method(a->sphere);
      bo.cube = a->cube_method == "snap" ? CubeMethod::Snap : CubeMethod::Patches;
      boundary = map_boundary(mesh, codomain, bo);
    }
    progress(global, "boundary: " + boundary.method + " (" + num(boundary.seconds, 3) + " s, " +
                         std::to_string(boundary.degenerate_faces) + " degenerate faces)");

    // The second solid of --morph-to, checked before any map is computed.
    TetMesh morph_target;
    if (!a->morph_to.empty()) {
      morph_target = read_tet_mesh(a->morph_to);
      if (morph_target.T != mesh.T)
        throw InputError("--morph-to " + a->morph_to + ": its tets differ from IN's (" +
                         std::to_string(morph_target.num_tets()) + " tets, " +
                         std::to_string(morph_target.num_vertices()) + " vertices; IN has " +
                         std::to_string(mesh.num_tets()) + " and " +
                         std::to_string(mesh.num_vertices()) + "): a morph through the ball "
                         "needs one connectivity");
    }

    VolumeMapResult r;
    VolumePreservingResult pr, pr_to;
    std::string method_name = a->method;
    if (preserving) {
      VolumePreservingOptions po;
      po.harmonic_solver = parse_volume_solver(a->solver);
      po.ot.tolerance = a->ot_tolerance;
      po.mass_corrections = a->mass_corrections;
      po.polish_sweeps = a->polish_sweeps;
      po.boundary_on_sphere = !a->keep_boundary_centroids;
      po.untangle_slide_boundary = !a->untangle_fixed_boundary;
      po.untangle_current_reference = a->untangle_current_reference;
      po.global_untangle = !a->no_global_untangle;
      po.global_untangle_options.theta = a->global_untangle_theta;
      if (!a->importance.empty()) po.tet_importance = read_tet_importance_file(a->importance, mesh);
      pr = volume_preserving_map(mesh, boundary, po);
      if (!a->morph_to.empty()) {
        BoundaryMapOptions bo;
        bo.sphere = parse_sphere_method(a->sphere);
        po.boundary = bo;
        pr_to = volume_preserving_map(morph_target, po);
        progress(global, "--morph-to " + a->morph_to + ": logV " + num(pr_to.log_volume_final) +
                             ", " + std::to_string(pr_to.inverted_tets) + " inverted tets, " +
                             num(pr_to.seconds, 3) + " s");
      }
      for (const VolumePreservingStage& st : pr.stages)
        progress(global, "  " + st.name + ": logV " + num(st.log_volume_mean) + " (sd " +
                             num(st.log_volume_sd) + "), " + std::to_string(st.inverted_tets) +
                             " inverted tets" +
                             (st.ot_iterations ? ", OT error " + num(st.ot_max_relative_error, 3) +
                                                     " in " + std::to_string(st.ot_iterations) +
                                                     " iterations"
                                               : std::string()) +
                             ", " + num(st.seconds, 3) + " s");
      for (const std::string& wmsg : pr.warnings) progress(global, "warning: " + wmsg);
      r.method = VolumeMethod::Harmonic;
      r.solver = po.harmonic_solver;
      r.image = pr.image;
      r.harmonic_image = pr.harmonic_image;
      r.harmonic_seconds = pr.harmonic_seconds;
      r.seconds = pr.seconds;
    } else {
      VolumeMapOptions vo;
      vo.method = parse_volume_method(a->method);
      vo.solver = parse_volume_solver(a->solver);
      vo.omega = a->omega;
      vo.acap_iterations = a->acap_iterations;
      vo.prevent_new_inversions = !a->no_inversion_guard;
      r = volume_map(mesh, boundary, vo);
      method_name = std::string(to_string(r.method));
    }
    if (!r.image.allFinite()) throw NumericalError("volume map produced non-finite positions");

    const Tetrahedra Tpos = positively_oriented(mesh.V, mesh.T);
    VolumeMetricsOptions mo;
    mo.e_angle_threshold = mo.e_volume_threshold = a->threshold;
    mo.trim_volume_fraction = a->trim_fraction;
    mo.per_tet = true;
    const VolumeMapMetrics q = volume_map_metrics(mesh.V, Tpos, r.image, mo);
    const VolumeMapMetrics qh = volume_map_metrics(mesh.V, Tpos, r.harmonic_image, mo);
    progress(global, method_name + ": E_angle " + num(q.e_angle) +
                         " E_volume " + num(q.e_volume) + " (harmonic " + num(qh.e_angle) + " / " +
                         num(qh.e_volume) + "), " + std::to_string(q.inverted_tets) +
                         " inverted tets, " + num(r.seconds, 3) + " s");

    TetMesh out;
    out.V = r.image;
    out.T = mesh.T;
    write_tet_mesh(a->output, out);

    nlohmann::json morph_json = nullptr;
    if (a->morph > 0) {
      MorphOptions mopt;
      mopt.frames = a->morph;
      std::vector<Points3> keys{normalized_like_ball(mesh.V, Tpos), r.image};
      if (!a->morph_to.empty()) {
        keys.push_back(pr_to.image);
        keys.push_back(normalized_like_ball(morph_target.V, pr_to.tets));
      }
      const MorphResult mr = write_morph(a->output, mesh.T, keys, mopt);
      progress(global, "morph: " + std::to_string(mr.meshes.size()) + " tet meshes and " +
                           std::to_string(mr.pictures.size()) + " pictures (" +
                           mr.meshes.front().string() + " ...), " + num(mr.seconds, 3) + " s");
      morph_json = {{"frames", a->morph},
                    {"keys", keys.size()},
                    {"to", a->morph_to.empty() ? nlohmann::json(nullptr) : nlohmann::json(a->morph_to)},
                    {"to_log_volume_final", a->morph_to.empty() ? nlohmann::json(nullptr)
                                                                : nlohmann::json(pr_to.log_volume_final)},
                    {"to_inverted_tets", a->morph_to.empty() ? nlohmann::json(nullptr)
                                                             : nlohmann::json(pr_to.inverted_tets)},
                    {"first_mesh", mr.meshes.front().string()},
                    {"first_picture", mr.pictures.front().string()},
                    {"seconds", mr.seconds}};
    }

    if (!a->cut.empty()) {
      const double zmin = r.image.col(2).minCoeff(), zmax = r.image.col(2).maxCoeff();
      Points2 P;
      Triangles F;
      VectorXd fv;
      planar_cut(r.image, mesh.T, zmin + a->cut_height * (zmax - zmin), q.e_angle_per_tet, P, F,
                 fv);
      if (F.rows() == 0) throw InputError("--cut: the plane meets no tet");
      ScalarColorOptions so;
      std::vector<double> sorted(fv.data(), fv.data() + fv.size());
      std::erase_if(sorted, [](double x) { return !std::isfinite(x); });
      double hi = 3.0;
      if (!sorted.empty()) {
        const std::size_t k = static_cast<std::size_t>(0.98 * (sorted.size() - 1));
        std::nth_element(sorted.begin(), sorted.begin() + k, sorted.end());
        hi = sorted[k];
      }
      so.range = ScalarRange{2.0, std::max(2.05, hi)};  // 2 (conformal) .. 98th percentile
      so.legend_label = "E_angle";
      write_png(a->cut, render_planar_scalar(P, F, fv, so));
    }
    if (!a->histogram.empty()) {
      std::vector<HistogramSeries> series;
      series.push_back({qh.e_angle_histogram, "harmonic", {150, 150, 150, 255}});
      if (preserving || r.method != VolumeMethod::Harmonic)
        series.push_back({q.e_angle_histogram, method_name, {70, 110, 175, 255}});
      HistogramPlotOptions ho;
      ho.title = "per-tet E_angle";
      ho.x_label = "sigma_max/sigma_min + sigma_min/sigma_max";
      write_png(a->histogram, render_histogram(series, ho));
    }
    if (!a->report.empty()) {
      nlohmann::json j;
      j["input"] = a->input;
      j["output"] = a->output;
      j["method"] = method_name;
      j["solver"] = std::string(to_string(r.solver));
      j["omega"] = preserving ? nlohmann::json(nullptr) : nlohmann::json(r.omega);
      j["codomain"] = std::string(to_string(codomain));
      j["vertices"] = mesh.num_vertices();
      j["tets"] = mesh.num_tets();
      j["tetrahedralization"] = tet_json;
      j["boundary_map"] = {{"method", boundary.method},
                           {"vertices", boundary.vertices.size()},
                           {"sphere_qc_mean", boundary.sphere_qc_mean},
                           {"sphere_flipped_faces", boundary.sphere_flipped_faces},
                           {"sphere_log_area", boundary.sphere_log_area},
                           {"degenerate_faces", boundary.degenerate_faces},
                           {"conflicts", boundary.conflicts},
                           {"seconds", boundary.seconds}};
      nlohmann::json mj, hj;
      to_json(mj, q);
      to_json(hj, qh);
      j["metrics"] = mj;
      j["harmonic_metrics"] = hj;
      j["harmonic_solve"] = solve_json(r.harmonic);
      j["second_step_solve"] = solve_json(r.acap);
      j["energy"] = r.energy;
      j["initial_energy"] = r.initial_energy;
      j["es_iterations"] = r.es_iterations;
      j["seconds"] = {{"harmonic", r.harmonic_seconds}, {"rotations", r.rotation_seconds},
                      {"map", r.seconds}, {"boundary", boundary.seconds}};
      if (preserving) j["volume_preserving"] = volume_preserving_report_json(pr, a->importance);
      if (a->morph > 0) j["morph"] = morph_json;
      write_file_atomically(a->report, [&](std::ostream& os) { os << j.dump(2) << '\n'; });
    }
    return kOk;
  };
}

const bool registered = register_command("volume", make_volume);

}  // namespace
}  // namespace brenier::cli
