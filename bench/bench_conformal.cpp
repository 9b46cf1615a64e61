// Benchmark: seconds per conformal map (disk, sphere, circle domain) on the libcgal-demo meshes,
// beside the time of one CHOLMOD factorization of the same mesh's cotan Laplacian, with the
// quality figures of each map. Prints one JSON document on stdout. Per backend: wall seconds
// (best of two, all cores), the process CPU seconds of that run, and the wall seconds of the
// best of two runs on one thread (TBB limited to one worker).
// Usage: bench_conformal [MESH_DIR] [--only NAME]... [--backend NAME]... [--once] [NAME=VALUE]...
//   MESH_DIR default: $BRENIER_MESH_DIR/cgal or ~/.cache/brenier/meshes/cgal; --only restricts
//   the meshes; NAME=VALUE sets ConformalOptions as the CLI's --option does
//   (conformal_options_from_strings); the solver is then varied over eigen and cholmod, or
//   over the --backend names. --once: one map per mesh and backend, on one thread, and no
//   factorization timing (for instruction counts under a profiler, e.g. callgrind).
// SPDX-License-Identifier: GPL-3.0-or-later
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "brenier/conformal/conformal_map.h"
#include "brenier/conformal/conformal_report.h"
#include "brenier/geometry/laplacian.h"
#include "brenier/io/mesh_io.h"
#include "brenier/solve/spd_solver.h"

#include <tbb/global_control.h>

#include "bench_support.h"

namespace fs = std::filesystem;
using namespace brenier;

namespace {

/// Best of three: analyze + factorize of L + εI (L is singular on a closed mesh).
double cholmod_factor_seconds(const SurfaceMesh& mesh) {
  SparseMatrix L = cotan_laplacian(mesh.V, mesh.F);
  const double eps = 1e-8 * L.diagonal().cwiseAbs().mean();
  for (Index i = 0; i < L.rows(); ++i) L.coeffRef(i, i) += eps;
  double best = 1e300;
  for (int k = 0; k < 3; ++k) {
    SpdSolver s(SolverBackend::Cholmod);
    const auto t0 = std::chrono::steady_clock::now();
    if (!s.compute(L)) return NAN;
    best = std::min(best, bench::seconds_since(t0));
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  fs::path dir = bench::mesh_dir();
  std::vector<std::string> settings, only, backends;
  bool once = false;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--only" && i + 1 < argc)
      only.push_back(argv[++i]);
    else if (arg == "--backend" && i + 1 < argc)
      backends.push_back(argv[++i]);
    else if (arg == "--once")
      once = true;
    else if (arg.find('=') != std::string::npos)
      settings.push_back(arg);
    else
      dir = arg;
  }
  ConformalOptions base;
  try {
    base = conformal_options_from_strings(settings);
  } catch (const std::exception& e) {
    std::cerr << "bench_conformal: " << e.what() << '\n';
    return 1;
  }
  const std::vector<std::pair<std::string, ConformalTarget>> cases = {
      {"nefertiti", ConformalTarget::Disk},        {"mushroom", ConformalTarget::Disk},
      {"lion-head", ConformalTarget::Disk},        {"mannequin-devil", ConformalTarget::Disk},
      {"bunny00", ConformalTarget::Sphere},        {"armadillo", ConformalTarget::Sphere},
      {"man", ConformalTarget::Sphere},            {"camel", ConformalTarget::Sphere},
      {"ChineseDragon-10kv", ConformalTarget::CircleDomain},
      {"head", ConformalTarget::CircleDomain},     {"lion", ConformalTarget::CircleDomain},
      {"holes", ConformalTarget::CircleDomain},
  };
  if (backends.empty()) backends = {"eigen", "cholmod"};
  nlohmann::json runs = nlohmann::json::array();
  for (const auto& [name, target] : cases) {
    if (!only.empty() && std::find(only.begin(), only.end(), name) == only.end()) continue;
    const fs::path path = dir / (name + ".off");
    if (!fs::exists(path)) {
      std::cerr << "bench_conformal: skipping missing " << path << '\n';
      continue;
    }
    const SurfaceMesh mesh = read_surface_mesh(path);
    const double factor_s = once ? NAN : cholmod_factor_seconds(mesh);
    nlohmann::json run = {{"mesh", name},
                          {"target", std::string(to_string(target))},
                          {"vertices", mesh.num_vertices()},
                          {"faces", mesh.num_faces()},
                          {"cholmod_factorization_seconds", factor_s}};
    for (const std::string& backend : backends) {
      ConformalOptions opt = base;
      set_conformal_option(opt, "solver", backend);
      try {
        double best = 1e300, best_cpu = 0, best_single = 1e300;
        ConformalResult r;
        if (once) {
          const tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
          const double c0 = bench::cpu_now();
          r = conformal_map(mesh, target, opt);
          best = best_single = r.seconds;
          best_cpu = bench::cpu_now() - c0;
        }
        for (int k = 0; k < (once ? 0 : 2); ++k) {
          const double c0 = bench::cpu_now();
          r = conformal_map(mesh, target, opt);
          const double cpu = bench::cpu_now() - c0;
          if (r.seconds < best) best = r.seconds, best_cpu = cpu;
        }
        if (!once) {
          const tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
          for (int k = 0; k < 2; ++k)
            best_single = std::min(best_single, conformal_map(mesh, target, opt).seconds);
        }
        double loop_dev = 0;
        for (const auto& c : r.loops) loop_dev = std::max(loop_dev, c.final_relative_deviation);
        double sphere_dev = 0;
        if (target == ConformalTarget::Sphere)
          for (Index v = 0; v < mesh.num_vertices(); ++v)
            sphere_dev = std::max(sphere_dev, std::abs(r.image.row(v).norm() - 1.0));
        run[backend] = {
            {"seconds", best},
            {"cpu_seconds", best_cpu},
            {"seconds_single_thread", best_single},
            {"seconds_per_factorization", best / factor_s},
            {"circle_error_before_projection", r.circle_error},
            {"loops", r.loops.size()},
            {"max_loop_deviation_final", loop_dev},
            {"max_sphere_radius_error", sphere_dev},
            {"log10_area_factor_min", 2 * r.log_factor_min / std::log(10.0)},
            {"log10_area_factor_max", 2 * r.log_factor_max / std::log(10.0)},
            {"finite", r.image.allFinite() && r.vertex_log_factor.allFinite() &&
                           r.face_log_factor.allFinite()},
        };
        run[backend].update(conformal_figures_json(r));
      } catch (const std::exception& e) {
        run[backend] = {{"error", e.what()}};
      }
    }
    std::cerr << "bench_conformal: " << name << " done\n";
    runs.push_back(run);
  }
  const nlohmann::json doc = {{"benchmark", "conformal"},
                              {"mesh_dir_name", dir.filename().string()},
                              {"runs", runs}};
  std::cout << doc.dump(2) << '\n';
  return 0;
}
