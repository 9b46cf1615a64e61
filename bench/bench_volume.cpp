// Benchmark of the volumetric maps: harmonic vs ACAP (and E_s) quality and seconds on
// generated balls and tetrahedralized real meshes, an ω sweep, and a size sweep.
// Prints one JSON document on stdout (progress on stderr).
//   bench_volume [--models DIR] [--quick] [--scaling M1,M2,...] [--no-table] [--no-cg]
//                [--only-sphere]   (table: generated ball and tetgen sphere only)
//                [--only NAME,...] (real models to run, e.g. man,hand) [--no-generated]
//                [--fast]          (table: harmonic and ACAP with the multigrid solver:
//                                   guarded and polished, guarded only, plain)
//   bench_volume --omega-sweep MODEL [--codomain ball|cube]
//                (only the ω sweep 0.1 … 0.9 of guarded ACAP on MODEL: "generated" for the
//                 generated ball, else a libcgal-demo name such as bunny00)
//   bench_volume --preserving MODEL,... [--no-global-untangle]
//                (only the volume-preserving maps onto the ball: per model, the harmonic map's
//                 and the volume-preserving map's logV (mean, SD), inverted tets, E_angle,
//                 E_volume, the OT error, iterations, continuation stages, the stages'
//                 figures, seconds (wall, CPU) and peak memory; MODEL: "generated", a
//                 libcgal-demo name, or a path to a .mesh tet mesh used as is)
// --scaling runs the size sweep on generated balls in a box (M half cells per axis, 6·(2M)³
// tets: M = 28 gives 1.05M, M = 35 gives 2.06M; default 8,12,…,35): harmonic and ACAP with
// the multigrid solver, beside (up to 1.1M tets) harmonic CHOLMOD and ACAP Laplacian-PCG
// (--no-cholmod leaves them out) and Jacobi-CG (--no-cg leaves it out; slow on large sizes).
// Each run reports wall and process CPU seconds and its own peak resident memory.
// DIR holds the libcgal-demo meshes (default: $BRENIER_MESH_DIR/cgal, else
// $XDG_CACHE_HOME/brenier/meshes/cgal, else ~/.cache/brenier/meshes/cgal).
// SPDX-License-Identifier: GPL-3.0-or-later
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "brenier/core/error.h"
#include "brenier/io/mesh_io.h"
#include "brenier/mesh/generators.h"
#include "brenier/metrics/volume_distortion.h"
#include "brenier/volume/boundary_map.h"
#include "brenier/volume/tetrahedralize.h"
#include "brenier/volume/volume_preserving.h"
#include "brenier/volume/volume_preserving_report.h"
#include "brenier/volume/volumetric_map.h"
#include "bench_support.h"

using namespace brenier;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

json quality(const TetMesh& m, const Tetrahedra& Tpos, const Points3& X) {
  const VolumeMapMetrics q = volume_map_metrics(m.V, Tpos, X);
  return {{"e_angle", q.e_angle},
          {"e_volume", q.e_volume},
          {"e_angle_trimmed", q.e_angle_trimmed},
          {"e_volume_trimmed", q.e_volume_trimmed},
          {"e_angle_trim_value", q.e_angle_trim_value},
          {"e_volume_trim_value", q.e_volume_trim_value},
          {"e_angle_trimmed_volume_fraction", q.e_angle_trimmed_volume_fraction},
          {"e_volume_trimmed_volume_fraction", q.e_volume_trimmed_volume_fraction},
          {"e_angle_thresholded", q.e_angle_thresholded},
          {"e_volume_thresholded", q.e_volume_thresholded},
          {"threshold", q.e_angle_threshold},
          {"e_angle_dropped_volume_fraction", q.e_angle_dropped_volume_fraction},
          {"e_volume_dropped_volume_fraction", q.e_volume_dropped_volume_fraction},
          {"e_angle_max", q.e_angle_max},
          {"e_volume_max", q.e_volume_max},
          {"inverted_tets", q.inverted_tets},
          {"degenerate_image_tets", q.degenerate_image_tets}};
}

json figures(const SolveFigures& f) {
  return {{"unknowns", f.unknowns},
          {"nonzeros", f.nonzeros},
          {"assemble_seconds", f.assemble_seconds},
          {"solve_seconds", f.solve_seconds},
          {"iterations", f.iterations},
          {"relative_residual", f.relative_residual}};
}

VolumeMapResult run(const TetMesh& m, const BoundaryMap& b, VolumeMethod method,
                    VolumeSolver solver, double omega = 0.5, bool guard = true,
                    bool polish = true) {
  VolumeMapOptions o;
  o.method = method;
  o.solver = solver;
  o.omega = omega;
  o.prevent_new_inversions = guard;
  if (!polish) o.polish_passes = 0;
  o.pcg.tolerance = 1e-8;
  o.pcg.max_iterations = 200000;
  return volume_map(m, b, o);
}

json timing(const VolumeMapResult& r) {
  return {{"total_seconds", r.seconds},
          {"inversion_guard",
           {{"new_inverted_tets", r.inversion_guard.new_inverted_tets},
            {"blended_vertices", r.inversion_guard.blended_vertices},
            {"reverted_vertices", r.inversion_guard.reverted_vertices},
            {"rounds", r.inversion_guard.rounds},
            {"seconds", r.inversion_guard.seconds}}},
          {"polish",
           {{"worse_tets", r.polish.worse_tets},
            {"candidate_vertices", r.polish.candidate_vertices},
            {"moves", r.polish.moves},
            {"moved_vertices", r.polish.moved_vertices},
            {"passes", r.polish.passes},
            {"seconds", r.polish.seconds}}},
          {"harmonic_seconds", r.harmonic_seconds},
          {"rotation_seconds", r.rotation_seconds},
          {"harmonic", figures(r.harmonic)},
          {"second_step", figures(r.acap)}};
}

json boundary_json(const BoundaryMap& b) {
  return {{"method", b.method},
          {"seconds", b.seconds},
          {"sphere_qc_mean", b.sphere_qc_mean},
          {"sphere_flipped_faces", b.sphere_flipped_faces},
          {"degenerate_faces", b.degenerate_faces},
          {"inverted_faces", b.inverted_faces},
          {"conflicts", b.conflicts}};
}

// fast: harmonic and ACAP (multigrid solver) with and without the inversion guard only.
json table_entry(const std::string& name, const TetMesh& m, VolumeCodomain codomain,
                 SphereMethod sphere, bool with_cg, bool fast = false) {
  std::cerr << "  " << name << " in " << to_string(codomain) << " (" << m.num_vertices()
            << " V, " << m.num_tets() << " T)\n";
  const Tetrahedra Tpos = positively_oriented(m.V, m.T);
  BoundaryMapOptions bo;
  bo.sphere = sphere;
  const BoundaryMap b = map_boundary(m, codomain, bo);
  json j = {{"model", name},
            {"codomain", std::string(to_string(codomain))},
            {"vertices", m.num_vertices()},
            {"tets", m.num_tets()},
            {"boundary_vertices", b.vertices.size()},
            {"boundary_map", boundary_json(b)}};
  if (codomain == VolumeCodomain::Cube) {
    bo.cube = CubeMethod::Snap;
    j["boundary_map_snap"] = boundary_json(map_boundary(m, codomain, bo));
  }
  if (fast) {
    const auto h = run(m, b, VolumeMethod::Harmonic, VolumeSolver::Multigrid);
    const auto a = run(m, b, VolumeMethod::Acap, VolumeSolver::Multigrid);
    const auto plain = run(m, b, VolumeMethod::Acap, VolumeSolver::Multigrid, 0.5, false);
    const auto unpolished =
        run(m, b, VolumeMethod::Acap, VolumeSolver::Multigrid, 0.5, true, false);
    j["harmonic"] = quality(m, Tpos, h.image);
    j["acap"] = quality(m, Tpos, a.image);
    j["acap_unguarded"] = quality(m, Tpos, plain.image);
    j["acap_unpolished"] = quality(m, Tpos, unpolished.image);
    j["seconds"] = {{"harmonic_multigrid", timing(h)},
                    {"acap_multigrid", timing(a)},
                    {"acap_unpolished_multigrid", timing(unpolished)},
                    {"acap_unguarded_multigrid", timing(plain)}};
    return j;
  }
  const auto h = run(m, b, VolumeMethod::Harmonic, VolumeSolver::Cholmod);
  const auto a = run(m, b, VolumeMethod::Acap, VolumeSolver::Cholmod);
  const auto apc = run(m, b, VolumeMethod::Acap, VolumeSolver::LaplacianPcg);
  const auto amg = run(m, b, VolumeMethod::Acap, VolumeSolver::Multigrid);
  const auto es = run(m, b, VolumeMethod::ScaledRotation, VolumeSolver::Cholmod);
  const auto plain = run(m, b, VolumeMethod::Acap, VolumeSolver::Cholmod, 0.5, false);
  j["harmonic"] = quality(m, Tpos, h.image);
  j["acap"] = quality(m, Tpos, a.image);
  j["acap_unguarded"] = quality(m, Tpos, plain.image);
  j["acap_laplacian_pcg"] = quality(m, Tpos, apc.image);
  j["es"] = quality(m, Tpos, es.image);
  j["es"]["iterations"] = es.es_iterations;
  j["acap_multigrid"] = quality(m, Tpos, amg.image);
  j["acap_pcg_max_vertex_difference"] = (a.image - apc.image).cwiseAbs().maxCoeff();
  j["acap_multigrid_max_vertex_difference"] = (a.image - amg.image).cwiseAbs().maxCoeff();
  j["seconds"] = {{"harmonic_cholmod", timing(h)},
                  {"acap_cholmod", timing(a)},
                  {"acap_laplacian_pcg", timing(apc)},
                  {"acap_multigrid", timing(amg)},
                  {"es_cholmod", timing(es)}};
  if (with_cg) {
    const auto hcg = run(m, b, VolumeMethod::Harmonic, VolumeSolver::JacobiCg);
    const auto acg = run(m, b, VolumeMethod::Acap, VolumeSolver::JacobiCg);
    j["seconds"]["harmonic_jacobi_cg"] = timing(hcg);
    j["seconds"]["acap_jacobi_cg"] = timing(acg);
    j["acap_jacobi_cg_max_vertex_difference"] = (a.image - acg.image).cwiseAbs().maxCoeff();
  }
  return j;
}

// The source tet mesh of a benchmark model: "generated" (the generated ball, ~10k V / 53k T)
// or a libcgal-demo surface in `dir`, tetrahedralized.
TetMesh model_mesh(const std::string& name, const fs::path& dir, bool quick) {
  if (name == "generated") return make_tet_ball({quick ? Index{4} : Index{10}, 1.0});
  const fs::path p = dir / (name + ".off");
  if (!fs::exists(p)) throw InputError("mesh not found: " + p.string());
  return tetrahedralize(read_surface_mesh(p)).mesh;
}

// Guarded ACAP (CHOLMOD) for ω = 0.1 … 0.9 beside the harmonic map, and the ω that gives the
// lowest value of each figure.
json omega_sweep(const std::string& name, const TetMesh& m, VolumeCodomain codomain) {
  // The boundary maps of the table: the cube's from the sphere map chosen automatically, the
  // ball's conformal (radial would make the generated ball's map the identity).
  BoundaryMapOptions bo;
  bo.sphere = codomain == VolumeCodomain::Cube ? SphereMethod::Auto : SphereMethod::Conformal;
  const BoundaryMap b = map_boundary(m, codomain, bo);
  const Tetrahedra Tpos = positively_oriented(m.V, m.T);
  const auto h = run(m, b, VolumeMethod::Harmonic, VolumeSolver::Cholmod);
  json runs = json::array();
  for (int k = 1; k <= 9; ++k) {
    const double w = 0.1 * k;
    std::cerr << "  omega " << w << '\n';
    const auto a = run(m, b, VolumeMethod::Acap, VolumeSolver::Cholmod, w);
    json q = quality(m, Tpos, a.image);
    q["omega"] = w;
    q["seconds"] = a.seconds;
    q["guard_new_inverted_tets"] = a.inversion_guard.new_inverted_tets;
    runs.push_back(q);
  }
  json best;
  for (const char* f : {"e_angle", "e_volume", "e_angle_trimmed", "e_volume_trimmed",
                        "e_angle_thresholded", "e_volume_thresholded"}) {
    std::size_t arg = 0;
    for (std::size_t i = 1; i < runs.size(); ++i)
      if (runs[i][f].get<double>() < runs[arg][f].get<double>()) arg = i;
    best[f] = runs[arg]["omega"];
  }
  return {{"model", name},
          {"codomain", std::string(to_string(codomain))},
          {"vertices", m.num_vertices()},
          {"tets", m.num_tets()},
          {"solver", "cholmod"},
          {"boundary_map", b.method},
          {"harmonic", quality(m, Tpos, h.image)},
          {"runs", runs},
          {"best_omega", best}};
}

std::vector<std::string> parse_names(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(item);
  return out;
}

// The kernel's peak resident memory of this process (VmHWM), and its reset (Linux; elsewhere
// the process peak from getrusage, which cannot be reset).
void reset_peak_memory() {
  if (std::FILE* f = std::fopen("/proc/self/clear_refs", "w")) {
    std::fputs("5", f);
    std::fclose(f);
  }
}
double peak_memory_mb() {
  if (std::FILE* f = std::fopen("/proc/self/status", "r")) {
    char line[256];
    while (std::fgets(line, sizeof line, f))
      if (std::strncmp(line, "VmHWM:", 6) == 0) {
        std::fclose(f);
        return std::atof(line + 6) / 1024.0;
      }
    std::fclose(f);
  }
  return bench::peak_rss_mb();
}

std::vector<int> parse_list(const std::string& s) {
  std::vector<int> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(std::stoi(item));
  return out;
}

/// The volume-preserving map of one model beside its harmonic map (bench_volume --preserving).
json preserving_entry(const std::string& name, const TetMesh& m, bool global_untangle) {
  std::cerr << "volume-preserving " << name << " (" << m.num_vertices() << " V, " << m.num_tets()
            << " T)\n";
  VolumePreservingOptions o;
  o.global_untangle = global_untangle;
  reset_peak_memory();
  const double c0 = bench::cpu_now();
  const VolumePreservingResult r = volume_preserving_map(m, o);
  const double cpu = bench::cpu_now() - c0;
  const VolumeMapMetrics qh = volume_map_metrics(m.V, r.tets, r.harmonic_image);
  const VolumeMapMetrics qf = volume_map_metrics(m.V, r.tets, r.image);
  return {{"model", name},
          {"vertices", m.num_vertices()},
          {"tets", m.num_tets()},
          {"boundary", boundary_json(r.boundary)},
          {"global_untangle_enabled", global_untangle},
          {"harmonic",
           {{"log_volume_mean", r.log_volume_harmonic},
            {"log_volume_sd", r.log_volume_harmonic_sd},
            {"inverted_tets", qh.inverted_tets},
            {"e_angle", qh.e_angle},
            {"e_volume", qh.e_volume},
            {"seconds", r.harmonic_seconds}}},
          {"volume_preserving",
           {{"log_volume_mean", r.log_volume_final},
            {"log_volume_sd", r.log_volume_final_sd},
            {"inverted_tets", qf.inverted_tets},
            {"folded_boundary_faces", r.folded_boundary_faces},
            {"e_angle", qf.e_angle},
            {"e_volume", qf.e_volume}}},
          {"report", volume_preserving_report_json(r)},
          {"seconds", r.seconds},
          {"cpu_seconds", cpu},
          {"peak_memory_mb", peak_memory_mb()}};
}

}  // namespace

int main(int argc, char** argv) {
  fs::path dir = bench::mesh_dir();
  bool quick = false, table = true, only_sphere = false, fast = false, generated = true,
       with_cg = true, with_cholmod = true;
  std::string sweep_model;
  VolumeCodomain sweep_codomain = VolumeCodomain::Ball;
  std::vector<std::string> only, preserving;
  bool global_untangle = true;
  std::vector<int> scaling = {8, 12, 16, 20, 24, 28, 32, 35};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--models" && i + 1 < argc) dir = argv[++i];
    else if (a == "--quick") quick = true;
    else if (a == "--no-table") table = false;
    else if (a == "--no-cg") with_cg = false;
    else if (a == "--no-cholmod") with_cholmod = false;
    else if (a == "--omega-sweep" && i + 1 < argc) sweep_model = argv[++i];
    else if (a == "--codomain" && i + 1 < argc) {
      const std::string c = argv[++i];
      if (c != "ball" && c != "cube") {
        std::cerr << "--codomain: ball or cube, not " << c << '\n';
        return 1;
      }
      sweep_codomain = parse_volume_codomain(c);
    }
    else if (a == "--preserving" && i + 1 < argc) preserving = parse_names(argv[++i]);
    else if (a == "--no-global-untangle") global_untangle = false;
    else if (a == "--only-sphere") only_sphere = true;
    else if (a == "--fast") fast = true;
    else if (a == "--no-generated") generated = false;
    else if (a == "--only" && i + 1 < argc) only = parse_names(argv[++i]);
    else if (a == "--scaling" && i + 1 < argc) scaling = parse_list(argv[++i]);
    else {
      std::cerr << "unknown argument " << a << '\n';
      return 1;
    }
  }
  if (quick) scaling = {4, 6};
  json out;
  out["benchmark"] = "volume";
  out["solver_tolerance"] = 1e-8;
  // Prints what was measured so far with the error and gives the exit code of a failed run.
  const auto fail = [&out](const std::exception& e) {
    out["error"] = e.what();
    std::cout << out.dump(2) << '\n';
    return 3;
  };
  if (!sweep_model.empty()) {
    try {
      std::cerr << "omega sweep on " << sweep_model << '\n';
      out["omega_sweep"] =
          omega_sweep(sweep_model, model_mesh(sweep_model, dir, quick), sweep_codomain);
    } catch (const std::exception& e) {
      return fail(e);
    }
    std::cout << out.dump(2) << '\n';
    return 0;
  }
  if (!preserving.empty()) {
    json rows = json::array();
    try {
      for (const std::string& name : preserving) {
        const bool file = name.size() > 5 && name.ends_with(".mesh");
        rows.push_back(preserving_entry(name, file ? read_tet_mesh(name)
                                                   : model_mesh(name, dir, quick),
                                        global_untangle));
        out["volume_preserving"] = rows;
      }
    } catch (const std::exception& e) {
      return fail(e);
    }
    std::cout << out.dump(2) << '\n';
    return 0;
  }
  out["threshold_note"] =
      "*_trimmed (the paper's convention): means after dropping the largest values up to 0.3% "
      "of the volume (trim_value: the smallest value dropped); *_thresholded: means over the "
      "tets with value <= 10 (a fixed threshold, drops more on real models)";
  try {
    json rows = json::array();
    if (table) {
      std::cerr << "table\n";
      const TetMesh ball = make_tet_ball({quick ? Index{4} : Index{10}, 1.0});
      if (generated) {
        rows.push_back(table_entry("generated ball", ball, VolumeCodomain::Cube, SphereMethod::Auto, !fast, fast));
        rows.push_back(table_entry("generated ball", ball, VolumeCodomain::Ball, SphereMethod::Conformal, !fast, fast));
      }
      if (tetgen_available()) {
        // The paper's "Sphere" has 10k V / 53k T: icosphere s = 4 with max tet volume 1.5e-4
        // gives 9621 V / 53105 T.
        TetrahedralizeOptions to;
        if (!quick) to.max_volume = 1.5e-4;
        if (generated) {
          const TetrahedralizeResult tr =
              tetrahedralize(make_icosphere({quick ? Index{2} : Index{4}, 1.0}), to);
          rows.push_back(table_entry("tetgen icosphere", tr.mesh, VolumeCodomain::Cube, SphereMethod::Auto, !fast, fast));
          rows.push_back(table_entry("tetgen icosphere", tr.mesh, VolumeCodomain::Ball, SphereMethod::Conformal, !fast, fast));
        }
        std::vector<std::string> models =
            quick ? std::vector<std::string>{"hand"}
                  : std::vector<std::string>{"bunny00", "armadillo", "man", "hand"};
        if (!only.empty()) models = only;
        for (const std::string& name : models) {
          if (only_sphere) break;
          const fs::path p = dir / (name + ".off");
          if (!fs::exists(p)) {
            rows.push_back({{"model", name}, {"error", "mesh not found: " + p.string()}});
            continue;
          }
          TetrahedralizeResult tr;
          try {
            tr = tetrahedralize(read_surface_mesh(p));
          } catch (const Error& e) {
            rows.push_back({{"model", name}, {"error", e.what()}});
            std::cerr << "  " << name << ": " << e.what() << '\n';
            continue;
          }
          for (VolumeCodomain c : {VolumeCodomain::Ball, VolumeCodomain::Cube}) {
            json r = table_entry(name, tr.mesh, c, SphereMethod::Conformal, !fast, fast);
            r["tetgen_seconds"] = tr.seconds;
            r["self_intersection_repair"] = {
                {"initial_pairs", tr.repair.initial_pairs},
                {"initial_faces", tr.repair.initial_faces},
                {"final_pairs", tr.repair.final_pairs},
                {"moved_vertices", tr.repair.moved_vertices},
                {"max_displacement_relative", tr.repair.max_displacement_relative},
                {"mean_displacement_relative", tr.repair.mean_displacement_relative},
                {"rounds", tr.repair.rounds},
                {"seconds", tr.self_intersection_seconds},
                {"message", tr.repair.message}};
            rows.push_back(r);
          }
        }
      } else {
        out["tetgen"] = "not installed: tetrahedralized models skipped";
      }
    }
    out["table"] = rows;
    json sc = json::array();
    for (int m : scaling) {
      const TetMesh ball = make_tet_ball({m, 1.0});
      std::cerr << "scaling m=" << m << " (" << ball.num_vertices() << " V, " << ball.num_tets()
                << " T)\n";
      const double cb = bench::cpu_now();
      const BoundaryMap b = map_boundary(ball, VolumeCodomain::Cube);
      json row = {{"half_cells", m}, {"vertices", ball.num_vertices()}, {"tets", ball.num_tets()},
                  {"boundary_map_seconds", b.seconds},
                  {"boundary_map_cpu_seconds", bench::cpu_now() - cb}};
      // Process CPU seconds beside the wall-clock ones (the machine may be shared), and the
      // peak resident memory of each run (the kernel's high-water mark, reset before it).
      auto timed = [&](const char* key, VolumeMethod method, VolumeSolver solver) {
        reset_peak_memory();
        const double c0 = bench::cpu_now();
        VolumeMapResult r = run(ball, b, method, solver);
        const double c1 = bench::cpu_now();
        row[key] = timing(r);
        row[key]["cpu_seconds"] = c1 - c0;
        row[key]["peak_memory_mb"] = peak_memory_mb();
        return std::pair{std::move(r), c1 - c0};
      };
      const auto [h, hc] = timed("harmonic_multigrid", VolumeMethod::Harmonic, VolumeSolver::Multigrid);
      const auto [a, ac] = timed("acap_multigrid", VolumeMethod::Acap, VolumeSolver::Multigrid);
      row["acap_over_harmonic_multigrid_cpu"] = ac / hc;
      row["acap_over_harmonic_multigrid"] = a.seconds / h.seconds;
      if (with_cholmod && ball.num_tets() <= 1100000) {
        const auto [hch, hchc] =
            timed("harmonic_cholmod", VolumeMethod::Harmonic, VolumeSolver::Cholmod);
        const auto [apc, apcc] =
            timed("acap_laplacian_pcg", VolumeMethod::Acap, VolumeSolver::LaplacianPcg);
        row["acap_laplacian_pcg_over_harmonic_cholmod_cpu"] = apcc / hchc;
        row["harmonic_cholmod_over_multigrid_cpu"] = hchc / hc;
        row["acap_laplacian_pcg_over_multigrid_cpu"] = apcc / ac;
        row["acap_multigrid_max_vertex_difference"] =
            (a.image - apc.image).cwiseAbs().maxCoeff();
        if (ball.num_tets() <= 250000) {
          const auto [acd, acdc] = timed("acap_cholmod", VolumeMethod::Acap, VolumeSolver::Cholmod);
          row["acap_over_harmonic_cholmod"] = acd.seconds / hch.seconds;
        }
      }
      if (with_cg && ball.num_tets() <= 2500000) {
        const auto [hcg, hcgc] =
            timed("harmonic_jacobi_cg", VolumeMethod::Harmonic, VolumeSolver::JacobiCg);
        const auto [acg, acgc] = timed("acap_jacobi_cg", VolumeMethod::Acap, VolumeSolver::JacobiCg);
        row["acap_over_harmonic_jacobi_cg"] = acg.seconds / hcg.seconds;
      }
      sc.push_back(row);
    }
    out["scaling"] = sc;
  } catch (const std::exception& e) {
    return fail(e);
  }
  std::cout << out.dump(2) << '\n';
  return 0;
}
