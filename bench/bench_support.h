// Helpers shared by the benchmark executables: clocks, peak memory, the real-mesh cache and
// the JSON figures of one OT solve.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

namespace brenier::bench {

/// Peak resident set size of this process, in MiB.
inline double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;
}

/// Process CPU time (user + system, all threads), in seconds.
inline double cpu_now() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

/// Steady-clock time, in seconds.
inline double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// Seconds elapsed on the steady clock since t0.
inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// The CGAL real-mesh cache: $BRENIER_MESH_DIR/cgal, else $XDG_CACHE_HOME/brenier/meshes/cgal,
/// else ~/.cache/brenier/meshes/cgal.
inline std::filesystem::path mesh_dir() {
  namespace fs = std::filesystem;
  if (const char* d = std::getenv("BRENIER_MESH_DIR")) return fs::path(d) / "cgal";
  if (const char* x = std::getenv("XDG_CACHE_HOME")) return fs::path(x) / "brenier/meshes/cgal";
  const char* home = std::getenv("HOME");
  return fs::path(home ? home : "/tmp") / ".cache/brenier/meshes/cgal";
}

/// Times measured around one OT solve: the solve (wall, CPU), and one diagram construction
/// and one full evaluation of the same targets at w = 0 (best of a few runs).
struct OtSolveTimes {
  double solve = 0, solve_cpu = 0;
  double one_diagram = 0, one_diagram_cpu = 0, one_evaluation = 0;
};

/// The per-iteration history of an OT solve, one record per accepted iterate (the start
/// first): max relative mass error, step length, halvings, CG iterations, seconds.
template <class History>
nlohmann::json ot_history_json(const History& history) {
  nlohmann::json hist = nlohmann::json::array();
  for (const auto& h : history)
    hist.push_back({{"max_relative_error", h.max_relative_error},
                    {"step", h.step},
                    {"halvings", h.halvings},
                    {"cg_iterations", h.cg_iterations},
                    {"seconds", h.seconds}});
  return hist;
}

/// The figures the OT benchmarks report for one Newton solve of n targets: R is a planar,
/// spherical or ball OT result, `measure` the source measure its cell masses sum to.
template <class Result>
nlohmann::json ot_run_json(int n, const Result& R, double measure, const OtSolveTimes& t) {
  int halvings = 0;
  for (const auto& h : R.history) halvings += h.halvings;
  nlohmann::json run;
  run["n"] = n;
  run["status"] = R.status.ok ? "ok" : R.status.message;
  run["iterations"] = R.iterations;
  run["start"] = R.start;
  run["history"] = ot_history_json(R.history);
  run["step_halvings"] = halvings;
  run["diagrams_built"] = R.diagrams;
  run["max_relative_error"] = R.max_relative_error;
  run["rms_relative_error"] = R.rms_relative_error;
  run["mass_sum_relative_error"] = std::abs(R.cell_mass.sum() - measure) / measure;
  run["solve_seconds"] = t.solve;
  run["diagram_seconds_in_solve"] = R.diagram_seconds;
  run["integration_seconds_in_solve"] = R.integration_seconds;
  run["linear_solve_seconds_in_solve"] = R.linear_seconds;
  run["cholmod_analyze_seconds"] = R.analyze_seconds;
  run["cholmod_factorize_seconds"] = R.factorize_seconds;
  run["one_diagram_seconds"] = t.one_diagram;
  run["one_evaluation_seconds"] = t.one_evaluation;
  run["ratio_solve_to_one_diagram"] = t.solve / t.one_diagram;
  run["ratio_solve_to_one_evaluation"] = t.solve / t.one_evaluation;
  run["solve_cpu_seconds"] = t.solve_cpu;
  run["one_diagram_cpu_seconds"] = t.one_diagram_cpu;
  run["ratio_solve_to_one_diagram_cpu"] = t.solve_cpu / t.one_diagram_cpu;
  run["peak_rss_mb"] = peak_rss_mb();
  return run;
}

}  // namespace brenier::bench
