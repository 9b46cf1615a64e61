// Benchmark of planar semi-discrete OT in the unit disk: N targets with non-uniform masses,
// iterations, seconds, peak memory, and the solve time over one power-diagram construction
// (the library's generic build, CGAL's own spatial sort; and, for comparison, the presorted
// hinted insertion the solve uses for each of its diagrams).
// Then 1e5 targets from a 1:1000-contrast density to 1e-9, the sphere (uniform measure on
// S²) with 1e5 targets, and a spherical triangulation with a per-triangle density (4:1
// between the hemispheres) beside the same mesh with density 1.
// Usage: bench_ot [--large] [--tol T] [--n N[,N...]] [--contrast-n C] [--sphere-n M]
//                 [--sphere-mesh-n K] [--sphere-mesh-levels L]
//                 [--linear automatic|cholesky|multigrid]
// (default N = 1e3, 1e4, 1e5; --large adds 1e6; --n runs the listed planar sizes, --n -1
// none; --contrast-n / --sphere-n / --sphere-mesh-n 0 skip those cases; the mesh is the
// octahedron subdivided L times, default K = 2000 targets on L = 5: 8192 triangles).
// JSON on stdout.
// SPDX-License-Identifier: GPL-3.0-or-later
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <Eigen/Geometry>
#include <iostream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "brenier/ot/power_cells.h"
#include "brenier/ot/semi_discrete_ot.h"
#include "brenier/ot/spherical_ot.h"

#include "bench_support.h"

using namespace brenier;

using namespace brenier::bench;

namespace {

// n targets uniform on S² (normalized Gaussians) and one U(0, 1) draw each, drawn in that
// order from one generator seeded with `seed`.
void random_sphere_targets(int n, unsigned seed, Points3& y, VectorXd& u) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> N(0, 1);
  std::uniform_real_distribution<double> U01(0, 1);
  y.resize(n, 3);
  u.resize(n);
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d v(N(rng), N(rng), N(rng));
    y.row(i) = v.normalized().transpose();
    u[i] = U01(rng);
  }
}

}  // namespace

int main(int argc, char** argv) {
  bool large = false;
  double tol = 1e-6;
  std::vector<int> only;
  int sphere_n = 100000, contrast_n = 100000, sphere_mesh_n = 2000, sphere_mesh_levels = 5;
  OtLinearSolver linear = OtLinearSolver::Automatic;
  std::string linear_name = "automatic";
  for (int k = 1; k < argc; ++k) {
    if (!std::strcmp(argv[k], "--large")) large = true;
    else if (!std::strcmp(argv[k], "--tol") && k + 1 < argc) tol = std::atof(argv[++k]);
    else if (!std::strcmp(argv[k], "--n") && k + 1 < argc) {
      std::stringstream list(argv[++k]);
      for (std::string item; std::getline(list, item, ',');) only.push_back(std::atoi(item.c_str()));
    }
    else if (!std::strcmp(argv[k], "--sphere-n") && k + 1 < argc) sphere_n = std::atoi(argv[++k]);
    else if (!std::strcmp(argv[k], "--contrast-n") && k + 1 < argc) contrast_n = std::atoi(argv[++k]);
    else if (!std::strcmp(argv[k], "--sphere-mesh-n") && k + 1 < argc)
      sphere_mesh_n = std::atoi(argv[++k]);
    else if (!std::strcmp(argv[k], "--sphere-mesh-levels") && k + 1 < argc)
      sphere_mesh_levels = std::atoi(argv[++k]);
    else if (!std::strcmp(argv[k], "--linear") && k + 1 < argc) {
      linear_name = argv[++k];
      if (linear_name == "cholesky")
        linear = OtLinearSolver::Cholesky;
      else if (linear_name == "multigrid")
        linear = OtLinearSolver::Multigrid;
      else if (linear_name != "automatic") {
        std::cerr << "bench_ot: --linear takes automatic, cholesky or multigrid\n";
        return 1;
      }
    }
  }
  std::vector<int> sizes{1000, 10000, 100000};
  if (large) sizes.push_back(1000000);
  if (!only.empty()) {
    sizes.clear();
    for (int n : only)
      if (n > 0) sizes.push_back(n);
  }
  nlohmann::json out;
  out["benchmark"] = "ot_disk";
  out["description"] =
      "unit disk, uniform source; N targets uniform in the disk, masses (1 + 5|y|^2) * U(0.5,1.5); "
      "damped Newton from w = 0 to the given max relative mass error";
  out["tolerance"] = tol;
  out["linear_solver"] = linear_name;
  out["hardware_threads"] = std::thread::hardware_concurrency();
  out["note"] =
      "wall-clock ratios depend on machine load; the cpu ratio counts the CPU time of all "
      "threads in the solve against the (serial) CPU time of one diagram";
  nlohmann::json runs = nlohmann::json::array();
  const auto dom = PlanarDomain::disk();
  for (int n : sizes) {
    std::mt19937 rng(1234 + n);
    std::uniform_real_distribution<double> U(-1, 1), U01(0, 1);
    Points2 y(n, 2);
    VectorXd nu(n);
    for (int i = 0; i < n;) {
      const double a = U(rng), b = U(rng);
      if (a * a + b * b >= 1) continue;
      y.row(i) << a, b;
      nu[i] = (1 + 5 * (a * a + b * b)) * (0.5 + U01(rng));
      ++i;
    }
    // One power diagram (regular triangulation) and one full evaluation (diagram + clipping +
    // integration) of the same points, best of 3.
    double t_diag = INFINITY, t_cells = INFINITY, c_diag = INFINITY;
    for (int r = 0; r < 3; ++r) {
      double t0 = now();
      const double c0 = cpu_now();
      const auto D = PowerDiagram2::build(y, VectorXd::Zero(n));
      t_diag = std::min(t_diag, now() - t0);
      c_diag = std::min(c_diag, cpu_now() - c0);
      t0 = now();
      const auto C = compute_power_cells(dom, y, VectorXd::Zero(n));
      t_cells = std::min(t_cells, now() - t0);
    }
    // The construction the solve repeats: the sites renumbered along a Hilbert curve once,
    // then inserted in that order, each from the previous one (best of 3, the sort included).
    double c_sorted = INFINITY;
    for (int r = 0; r < 3; ++r) {
      const double c0 = cpu_now();
      const std::vector<Index> order = spatial_sort_order(y);
      Points2 ys(n, 2);
      for (int k = 0; k < n; ++k) ys.row(k) = y.row(order[k]);
      const auto D = PowerDiagram2::build(ys, VectorXd::Zero(n), true);
      c_sorted = std::min(c_sorted, cpu_now() - c0);
    }
    SemiDiscreteOtOptions o;
    o.tolerance = tol;
    o.linear_solver = linear;
    const double t0 = now();
    const double c0 = cpu_now();
    const auto R = solve_semi_discrete_ot(dom, y, nu, o);
    const double t_solve = now() - t0;
    const double c_solve = cpu_now() - c0;
    nlohmann::json run =
        ot_run_json(n, R, dom.measure(), {t_solve, c_solve, t_diag, c_diag, t_cells});
    run["one_sorted_diagram_cpu_seconds"] = c_sorted;
    run["ratio_solve_to_one_sorted_diagram_cpu"] = c_solve / c_sorted;
    run["cholmod_factorizations"] = R.factorizations;
    run["preconditioned_cg_iterations"] = R.cg_iterations;
    run["multigrid_setups"] = R.multigrid_setups;
    std::cerr << "bench_ot: n = " << n << ": " << R.iterations << " iterations, " << t_solve
              << " s, ratio " << t_solve / t_diag << "\n";
    runs.push_back(run);
  }
  out["runs"] = runs;
  if (contrast_n > 0) {
    // Robustness: targets drawn from a density with contrast 1:1000 (a sharp bump), masses
    // U(0.5, 1.5), tolerance 1e-9, from w = 0; no accepted iterate may have an empty cell.
    const int n = contrast_n;
    std::mt19937 rng(12);
    std::uniform_real_distribution<double> U(-1, 1), U01(0, 1);
    Points2 y(n, 2);
    VectorXd nu(n);
    for (int i = 0; i < n;) {
      const double a = U(rng), b = U(rng);
      const double dens = 1.0 + 999.0 * std::exp(-((a - 0.4) * (a - 0.4) + (b - 0.1) * (b - 0.1)) / 0.01);
      if (a * a + b * b >= 1 || U01(rng) * 1000 > dens) continue;
      y.row(i) << a, b;
      nu[i] = 0.5 + U01(rng);
      ++i;
    }
    SemiDiscreteOtOptions o;
    o.tolerance = 1e-9;
    o.linear_solver = linear;
    const double t0 = now();
    const auto R = solve_semi_discrete_ot(dom, y, nu, o);
    const double t_solve = now() - t0;
    double min_mass = INFINITY;
    for (const auto& h : R.history) min_mass = std::min(min_mass, h.min_cell_mass);
    nlohmann::json run;
    run["n"] = n;
    run["status"] = R.status.ok ? "ok" : R.status.message;
    run["start"] = R.start;
    run["iterations"] = R.iterations;
    run["diagrams_built"] = R.diagrams;
    run["max_relative_error"] = R.max_relative_error;
    run["min_cell_mass_over_accepted_iterates"] = min_mass;
    run["history"] = ot_history_json(R.history);
    run["cholmod_factorizations"] = R.factorizations;
    run["preconditioned_cg_iterations"] = R.cg_iterations;
    run["multigrid_setups"] = R.multigrid_setups;
    run["solve_seconds"] = t_solve;
    std::cerr << "bench_ot: contrast n = " << n << ": " << R.iterations << " iterations, "
              << t_solve << " s\n";
    out["contrast_1_1000"] = run;
  }
  if (sphere_n > 0) {
    // Sphere: uniform measure on S², targets uniform on S², masses (1 + 3 [x > 0]) U(0.5,1.5).
    const int n = sphere_n;
    Points3 y;
    VectorXd nu;
    random_sphere_targets(n, 99, y, nu);
    for (int i = 0; i < n; ++i) nu[i] = (1 + 3 * (y(i, 0) > 0)) * (0.5 + nu[i]);
    double t_diag = INFINITY, t_cells = INFINITY, c_cells = INFINITY;
    for (int r = 0; r < 2; ++r) {
      const double t0 = now();
      const double c0 = cpu_now();
      const auto C = compute_spherical_power_cells(y, VectorXd::Zero(n));
      t_cells = std::min(t_cells, now() - t0);
      c_cells = std::min(c_cells, cpu_now() - c0);
      t_diag = std::min(t_diag, C.diagram_seconds);
    }
    SemiDiscreteOtOptions o;
    o.tolerance = tol;
    o.linear_solver = linear;
    const double t0 = now();
    const double c0 = cpu_now();
    const auto R = solve_spherical_ot(y, nu, o);
    const double t_solve = now() - t0;
    const double c_solve = cpu_now() - c0;
    nlohmann::json run;
    run["n"] = n;
    run["status"] = R.status.ok ? "ok" : R.status.message;
    run["iterations"] = R.iterations;
    run["diagrams_built"] = R.diagrams;
    run["max_relative_error"] = R.max_relative_error;
    run["mass_sum_relative_error"] = std::abs(R.cell_mass.sum() - 4 * M_PI) / (4 * M_PI);
    run["solve_seconds"] = t_solve;
    run["diagram_seconds_in_solve"] = R.diagram_seconds;
    run["integration_seconds_in_solve"] = R.integration_seconds;
    run["linear_solve_seconds_in_solve"] = R.linear_seconds;
    run["one_diagram_seconds"] = t_diag;
    run["one_evaluation_seconds"] = t_cells;
    run["ratio_solve_to_one_diagram"] = t_solve / t_diag;
    run["ratio_solve_to_one_evaluation"] = t_solve / t_cells;
    run["solve_cpu_seconds"] = c_solve;
    run["one_evaluation_cpu_seconds"] = c_cells;
    run["ratio_solve_to_one_evaluation_cpu"] = c_solve / c_cells;
    run["cholmod_factorizations"] = R.factorizations;
    run["preconditioned_cg_iterations"] = R.cg_iterations;
    run["multigrid_setups"] = R.multigrid_setups;
    run["history"] = ot_history_json(R.history);
    run["peak_rss_mb"] = peak_rss_mb();
    std::cerr << "bench_ot: sphere n = " << n << ": " << R.iterations << " iterations, " << t_solve
              << " s, ratio " << t_solve / t_diag << "\n";
    out["sphere"] = run;
  }
  if (sphere_mesh_n > 0) {
    // Spherical triangulation, density 4 on the northern hemisphere and 1 on the southern
    // (a jump along the equator), n targets uniform on S² with masses U(0.5, 1.5); the same
    // mesh with density 1 for comparison.
    const int n = sphere_mesh_n;
    Points3 V;
    Triangles F;
    subdivided_octahedron(sphere_mesh_levels, V, F);
    VectorXd rho(F.rows());
    for (Index t = 0; t < F.rows(); ++t)
      rho[t] = V(F(t, 0), 2) + V(F(t, 1), 2) + V(F(t, 2), 2) > 0 ? 4.0 : 1.0;
    Points3 y;
    VectorXd nu;
    random_sphere_targets(n, 41, y, nu);
    nu.array() += 0.5;
    nlohmann::json mesh_runs = nlohmann::json::array();
    for (const bool uneven : {false, true}) {
      const SphericalDomain dom =
          uneven ? SphericalDomain::triangulated(V, F, rho) : SphericalDomain::triangulated(V, F);
      OtSolveTimes t;
      t.one_diagram = t.one_diagram_cpu = t.one_evaluation = INFINITY;
      for (int r = 0; r < 2; ++r) {
        const double t0 = now(), c0 = cpu_now();
        const auto C = compute_spherical_power_cells(dom, y, VectorXd::Zero(n));
        t.one_evaluation = std::min(t.one_evaluation, now() - t0);
        t.one_diagram_cpu = std::min(t.one_diagram_cpu, cpu_now() - c0);  // evaluation CPU
        t.one_diagram = std::min(t.one_diagram, C.diagram_seconds);
      }
      SemiDiscreteOtOptions o;
      o.tolerance = tol;
    o.linear_solver = linear;
      const double t0 = now(), c0 = cpu_now();
      const auto R = solve_spherical_ot(dom, y, nu, o);
      t.solve = now() - t0;
      t.solve_cpu = cpu_now() - c0;
      nlohmann::json run = ot_run_json(n, R, dom.measure(), t);
      // Here the CPU reference is one full evaluation (diagram + cells on the mesh).
      run.erase("one_diagram_cpu_seconds");
      run.erase("ratio_solve_to_one_diagram_cpu");
      run["one_evaluation_cpu_seconds"] = t.one_diagram_cpu;
      run["ratio_solve_to_one_evaluation_cpu"] = t.solve_cpu / t.one_diagram_cpu;
      run["density"] = uneven ? "4 (z > 0) : 1 (z < 0)" : "1";
      run["triangles"] = F.rows();
      run["cholmod_factorizations"] = R.factorizations;
      run["preconditioned_cg_iterations"] = R.cg_iterations;
      run["multigrid_setups"] = R.multigrid_setups;
    run["multigrid_setups"] = R.multigrid_setups;
      run["continuation_stages"] = R.continuation_stages;
      std::cerr << "bench_ot: sphere mesh (" << (uneven ? "4:1" : "uniform") << ") n = " << n
                << ": " << R.iterations << " iterations, " << R.diagrams << " diagrams, "
                << t.solve << " s\n";
      mesh_runs.push_back(run);
    }
    out["sphere_mesh"] = mesh_runs;
  }
  std::cout << out.dump(2) << '\n';
  return 0;
}
