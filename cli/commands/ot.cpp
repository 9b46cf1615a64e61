// `brenier ot`: semi-discrete optimal transport from a domain to weighted points (weights,
// cells, report, picture).
// SPDX-License-Identifier: GPL-3.0-or-later
#include <tbb/global_control.h>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "brenier/core/error.h"
#include "brenier/io/atomic_file.h"
#include "brenier/io/mesh_io.h"
#include "brenier/ot/planar_domain.h"
#include "brenier/ot/power_svg.h"
#include "brenier/ot/semi_discrete_ot.h"
#include "brenier/ot/spherical_ot.h"
#include "brenier/ot/target_io.h"
#include "command.h"

namespace brenier::cli {
namespace {

struct OtArgs {
  std::string points;
  std::vector<std::string> domain{"disk"};
  std::string output;
  double tol = 1e-6;
  int max_iterations = 100;
  std::string svg;
  std::string report;
  std::string density;
  std::string weights_low;
  bool merge = false;
};

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

/// Per-triangle densities from --density (one value per face), or none (density 1).
VectorXd read_face_density(const OtArgs& a, Index faces) {
  if (a.density.empty()) return VectorXd();
  VectorXd rho = read_values(a.density);
  register_input_file(a.density);
  if (rho.size() != faces)
    throw InputError(a.density + ": " + std::to_string(rho.size()) + " values for " +
                     std::to_string(faces) + " triangles of " + a.domain[1]);
  return rho;
}

PlanarDomain make_domain(const OtArgs& a) {
  const std::string& kind = a.domain[0];
  auto need_file = [&](bool need) {
    if (need && a.domain.size() != 2)
      throw InputError("--domain " + kind + " needs a file: --domain " + kind + " FILE");
    if (!need && a.domain.size() != 1)
      throw InputError("--domain " + kind + " takes no file");
  };
  if (kind == "disk") {
    need_file(false);
    return PlanarDomain::disk();
  }
  if (kind == "square") {
    need_file(false);
    return PlanarDomain::unit_square();
  }
  if (kind == "polygon") {
    need_file(true);
    const Points2 P = read_polygon(a.domain[1]);
    register_input_file(a.domain[1]);
    try {
      return PlanarDomain::convex_polygon(P);
    } catch (const InputError& e) {
      throw InputError(a.domain[1] + ": " + e.what());
    }
  }
  if (kind == "mesh") {
    need_file(true);
    const SurfaceMesh m = read_surface_mesh(a.domain[1]);
    register_input_file(a.domain[1]);
    const double ext = (m.V.colwise().maxCoeff() - m.V.colwise().minCoeff()).norm();
    const double zspan = m.V.col(2).maxCoeff() - m.V.col(2).minCoeff();
    if (zspan > 1e-9 * ext)
      throw InputError(a.domain[1] + ": the domain mesh must be planar (z constant), z spans " +
                       num(zspan));
    Points2 V = m.V.leftCols(2);
    const VectorXd rho = read_face_density(a, m.F.rows());
    try {
      return PlanarDomain::triangulated(V, m.F, rho);
    } catch (const InputError& e) {
      throw InputError(a.domain[1] + ": " + e.what());
    }
  }
  throw InputError("unknown --domain '" + kind +
                   "' (disk, square, polygon FILE, mesh FILE, sphere, sphere-mesh FILE)");
}

/// The JSON report of a planar or spherical solve (both results carry the same figures).
template <class Result>
nlohmann::json report_json(const OtArgs& a, double domain_measure, const Result& R,
                           const char* weight_convention) {
  nlohmann::json j;
  j["command"] = "ot";
  j["points"] = a.points;
  j["domain"] = a.domain;
  j["targets"] = R.weights.size();
  j["status"] = R.status.ok ? "ok" : "failed";
  j["message"] = R.status.message;
  j["domain_measure"] = domain_measure;
  j["mass_scale"] = R.mass_scale;
  j["tolerance"] = a.tol;
  j["max_relative_mass_error"] = R.max_relative_error;
  j["rms_relative_mass_error"] = R.rms_relative_error;
  j["iterations"] = R.iterations;
  j["seconds"] = R.seconds;
  j["diagram_seconds"] = R.diagram_seconds;
  j["diagrams_built"] = R.diagrams;
  j["start"] = R.start;
  if constexpr (requires { R.continuation_stages; })
    j["density_continuation_stages"] = R.continuation_stages;
  j["transport_cost"] = R.cost;
  j["weight_convention"] = weight_convention;
  nlohmann::json h = nlohmann::json::array();
  for (const auto& it : R.history)
    h.push_back({{"max_relative_error", it.max_relative_error},
                 {"l2_error", it.l2_error},
                 {"step", it.step},
                 {"halvings", it.halvings},
                 {"min_cell_mass", it.min_cell_mass},
                 {"seconds", it.seconds}});
  j["history"] = h;
  return j;
}

/// --domain sphere (uniform measure) or sphere-mesh FILE (a triangle mesh with its vertices on
/// the unit sphere, spherical triangles, density per face from --density): IN has x,y,z,mass
/// (targets on the unit sphere); OUT has x,y,z,mass,weight,area,cx,cy,cz with area = μ(cell)
/// and (cx, cy, cz) = ∫x dμ / μ(cell) (inside the ball).
int run_sphere(const OtArgs& a, const GlobalOptions& global) {
  const bool mesh = a.domain[0] == "sphere-mesh";
  if (!mesh && a.domain.size() != 1) throw InputError("--domain sphere takes no file");
  if (mesh && a.domain.size() != 2)
    throw InputError("--domain sphere-mesh needs a file: --domain sphere-mesh FILE");
  if (!mesh && !a.density.empty())
    throw InputError("--density applies to --domain mesh FILE or sphere-mesh FILE");
  if (!a.svg.empty())
    throw InputError("--svg draws planar domains only (not --domain " + a.domain[0] + ")");
  if (!a.weights_low.empty())
    throw InputError("--weights-low applies to planar domains (the sphere solver keeps plain "
                     "double weights)");
  SphericalDomain dom = SphericalDomain::uniform();
  if (mesh) {
    const SurfaceMesh m = read_surface_mesh(a.domain[1]);
    register_input_file(a.domain[1]);
    const VectorXd rho = read_face_density(a, m.F.rows());
    try {
      dom = SphericalDomain::triangulated(m.V, m.F, rho);
    } catch (const InputError& e) {
      throw InputError(a.domain[1] + ": " + e.what());
    }
  }
  const TargetTable T = read_targets(a.points, 3);
  register_input_file(a.points);
  const Points3 y = T.points;
  progress(global, "ot: " + std::to_string(y.rows()) + " targets on the unit sphere" +
                       (mesh ? " (source measure of " + a.domain[1] + ", " + num(dom.measure()) + ")"
                             : std::string()));
  SemiDiscreteOtOptions o;
  o.tolerance = a.tol;
  o.max_iterations = a.max_iterations;
  const SphericalOtResult R = solve_spherical_ot(dom, y, T.mass, o);
  if (!a.report.empty()) {
    const nlohmann::json j = report_json(
        a, dom.measure(), R, "cell_i = {x on S^2 : |x-y_i|^2 - w_i <= |x-y_j|^2 - w_j}");
    write_file_atomically(a.report, [&](std::ostream& out) { out << j.dump(2) << '\n'; });
  }
  if (!R.status.ok) {
    if (R.invalid_input) throw InputError(a.points + ": " + R.status.message);
    throw NumericalError(R.status.message + " (max relative mass error " +
                         num(R.max_relative_error) + ")");
  }
  write_file_atomically(a.output, [&](std::ostream& out) {
    out << "x,y,z,mass,weight,area,cx,cy,cz\n";
    for (Index i = 0; i < y.rows(); ++i)
      out << num(y(i, 0)) << ',' << num(y(i, 1)) << ',' << num(y(i, 2)) << ',' << num(T.mass[i])
          << ',' << num(R.weights[i]) << ',' << num(R.cell_mass[i]) << ','
          << num(R.centroid(i, 0)) << ',' << num(R.centroid(i, 1)) << ','
          << num(R.centroid(i, 2)) << '\n';
  });
  progress(global, "ot: " + std::to_string(R.iterations) + " Newton iterations, max relative "
                       "mass error " + num(R.max_relative_error) + ", " + num(R.seconds) + " s");
  return kOk;
}

CommandAction make_ot(CLI::App& app, const GlobalOptions& global) {
  auto a = std::make_shared<OtArgs>();
  CLI::App* cmd = app.add_subcommand(
      "ot", "Semi-discrete optimal transport: power weights whose cells in the domain carry "
            "the target masses (damped Newton)");
  cmd->add_option("--points", a->points,
                  "Targets: CSV/text with columns x,y,mass (header allowed; mass defaults to 1)")
      ->required();
  cmd->add_option("--domain", a->domain,
                  "disk (unit disk) | square ([0,1]^2) | polygon FILE (convex, x,y per line) | "
                  "mesh FILE (planar triangle mesh, see --density) | sphere (unit sphere, "
                  "uniform measure; --points then has x,y,z,mass) | sphere-mesh FILE (triangle "
                  "mesh with vertices on the unit sphere, spherical triangles, see --density)")
      ->expected(1, 2);
  cmd->add_option("-o,--output", a->output,
                  "Output CSV: x,y,mass,weight,area,cx,cy in input order")
      ->required();
  cmd->add_option("--tol", a->tol, "Max relative cell-mass error to reach")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--max-iterations", a->max_iterations, "Newton iteration limit")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--density", a->density,
                  "With --domain mesh or sphere-mesh: one density value per triangle (text, "
                  "one per line; default 1)");
  cmd->add_flag("--merge-coincident", a->merge,
                "Merge targets at the same position (default: refuse them)");
  cmd->add_option("--weights-low", a->weights_low,
                  "Planar domains: write the low-order parts of the weights, one per line in "
                  "input order (the solution is weight + low; it matters only for targets "
                  "closer than ~1e-6)");
  cmd->add_option("--svg", a->svg, "Write a picture of the power diagram (SVG)");
  cmd->add_option("--report", a->report, "Write a JSON report (accuracy, iterations, history)");

  return [a, &global]() -> int {
    // --threads bounds the TBB workers of the cell integration.
    std::unique_ptr<tbb::global_control> threads;
    if (global.threads > 0)
      threads = std::make_unique<tbb::global_control>(
          tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(global.threads));
    if (a->domain[0] == "sphere" || a->domain[0] == "sphere-mesh") return run_sphere(*a, global);
    const PlanarDomain dom = make_domain(*a);
    const TargetTable T = read_targets(a->points, 2);
    register_input_file(a->points);
    const Points2 y = T.points;
    progress(global, "ot: " + std::to_string(y.rows()) + " targets, domain " + a->domain[0] +
                         " (measure " + num(dom.measure()) + ")");
    SemiDiscreteOtOptions o;
    o.tolerance = a->tol;
    o.max_iterations = a->max_iterations;
    o.coincident = a->merge ? CoincidentTargets::Merge : CoincidentTargets::Refuse;
    o.keep_polygons = !a->svg.empty();
    const SemiDiscreteOtResult R = solve_semi_discrete_ot(dom, y, T.mass, o);
    if (!a->report.empty()) {
      auto j = report_json(*a, dom.measure(), R,
                           "cell_i = {x : |x-y_i|^2 - w_i <= |x-y_j|^2 - w_j}");
      if (!R.merged_into.empty()) j["merged_coincident_targets"] = true;
      write_file_atomically(a->report, [&](std::ostream& out) { out << j.dump(2) << '\n'; });
    }
    if (!R.status.ok) {
      if (R.invalid_input)
        throw InputError(a->points + ": " + R.status.message +
                         (R.status.message.find("coincide") != std::string::npos
                              ? " (--merge-coincident merges them)"
                              : ""));
      throw NumericalError(R.status.message + " (max relative mass error " +
                           num(R.max_relative_error) + ")");
    }
    if (std::abs(R.mass_scale - 1) > 1e-12)
      progress(global, "ot: masses scaled by " + num(R.mass_scale) + " to the domain measure");
    write_file_atomically(a->output, [&](std::ostream& out) {
      out << "x,y,mass,weight,area,cx,cy\n";
      for (Index i = 0; i < y.rows(); ++i)
        out << num(y(i, 0)) << ',' << num(y(i, 1)) << ',' << num(T.mass[i]) << ','
            << num(R.weights[i]) << ',' << num(R.cell_mass[i]) << ',' << num(R.centroid(i, 0))
            << ',' << num(R.centroid(i, 1)) << '\n';
    });
    if (!a->weights_low.empty())
      write_file_atomically(a->weights_low, [&](std::ostream& out) {
        for (Index i = 0; i < y.rows(); ++i)
          out << num(R.weights_low.size() == y.rows() ? R.weights_low[i] : 0.0) << '\n';
      });
    if (!a->svg.empty())
      write_file_atomically(a->svg, [&](std::ostream& out) {
        write_power_diagram_svg(out, dom, y, R.polygons, &R.centroid);
      });
    progress(global, "ot: " + std::to_string(R.iterations) + " Newton iterations, max relative "
                         "mass error " + num(R.max_relative_error) + ", " + num(R.seconds) + " s");
    return kOk;
  };
}

const bool registered = register_command("ot", make_ot);

}  // namespace
}  // namespace brenier::cli
