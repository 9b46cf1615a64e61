// Private: the damped Newton loop shared by the planar and the spherical OT solvers.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <type_traits>
#include <vector>

#include "brenier/ot/semi_discrete_ot.h"
#include "brenier/solve/spd_solver.h"

namespace brenier::detail {

using Clock = std::chrono::steady_clock;
inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

struct MassErrors {
  double max_rel = 0, rms_rel = 0, l2 = 0, min_mass = 0;
};

inline MassErrors mass_errors(const VectorXd& mass, const VectorXd& nu) {
  MassErrors e;
  const VectorXd d = mass - nu;
  e.l2 = d.norm();
  const VectorXd rel = d.cwiseQuotient(nu);
  e.max_rel = rel.cwiseAbs().maxCoeff();
  e.rms_rel = std::sqrt(rel.squaredNorm() / std::max<Index>(1, nu.size()));
  e.min_mass = mass.minCoeff();
  return e;
}

/// Newton matrix H = ∂μ/∂w from the couplings c_ik (per neighbour slot, already symmetric):
/// H_ij = −c_ij, H_ii = Σ_j c_ij; plus H_pp on (pin, pin) for the gauge.
template <class Cells>
SparseMatrix newton_matrix(const Cells& C, Index pin) {
  const auto& D = C.diagram;
  const Index n = D.num_sites;
  SparseMatrix H(n, n);
  H.resizeNonZeros(static_cast<Index>(D.neighbors.size()) + n);
  auto* outer = H.outerIndexPtr();
  auto* inner = H.innerIndexPtr();
  double* val = H.valuePtr();
  Index nz = 0;
  double max_diag = 0;
  for (Index i = 0; i < n; ++i) {
    outer[i] = nz;
    double diag = 0;
    Index diag_pos = -1;
    for (Index k = D.offsets[i]; k < D.offsets[i + 1]; ++k) {
      const Index j = D.neighbors[k];
      if (diag_pos < 0 && j > i) {
        diag_pos = nz;
        inner[nz++] = i;
      }
      inner[nz] = j;
      val[nz++] = -C.coupling[k];
      diag += C.coupling[k];
    }
    if (diag_pos < 0) {
      diag_pos = nz;
      inner[nz++] = i;
    }
    val[diag_pos] = diag;
    max_diag = std::max(max_diag, diag);
  }
  outer[n] = nz;
  // Gauge: adding H_pp to (pin, pin) makes H positive definite; since Σ(ν − μ) = 0 and
  // 1ᵀH = 0, the solution has δ_pin = 0 exactly.
  double& hp = H.coeffRef(pin, pin);
  hp += hp > 0 ? hp : (max_diag > 0 ? max_diag : 1.0);
  return H;
}

/// Figures the loop fills in.
struct NewtonFigures {
  Status status;
  int iterations = 0;
  MassErrors err;
  std::vector<OtIteration> history;
  double linear_seconds = 0, analyze_seconds = 0, factorize_seconds = 0;
  int factorizations = 0;  ///< numeric Cholesky factorizations of a Newton matrix
  int cg_iterations = 0;   ///< conjugate-gradient iterations preconditioned by an earlier factor
};

/// Conjugate gradients on H x = b (x = 0 at the start), preconditioned by the factorization
/// M of an earlier Newton matrix: successive Newton matrices differ little (same sites,
/// nearby weights), so M⁻¹H is close to the identity and a few iterations replace a new
/// symbolic analysis and factorization. Stops when |(b − Hx)_i| ≤ bound_i for every i;
/// returns false (x unusable) when that takes more than max_iterations or H does not behave
/// as SPD.
inline bool preconditioned_cg(const SparseMatrix& H, const VectorXd& b, const SpdSolver& M,
                              const VectorXd& bound, int max_iterations, VectorXd& x,
                              int& iterations) {
  const Index n = b.size();
  x = VectorXd::Zero(n);
  VectorXd r = b, z, p, q;
  iterations = 0;
  if (((r.cwiseAbs() - bound).array() <= 0).all()) return true;
  if (!M.solve(r, z)) return false;
  p = z;
  double rz = r.dot(z);
  for (int it = 1; it <= max_iterations; ++it) {
    q = H * p;
    const double pq = p.dot(q);
    if (!(pq > 0) || !(rz > 0)) return false;
    const double alpha = rz / pq;
    x += alpha * p;
    r -= alpha * q;
    iterations = it;
    if (((r.cwiseAbs() - bound).array() <= 0).all()) return x.allFinite();
    if (!M.solve(r, z)) return false;
    const double rz_new = r.dot(z);
    p = z + (rz_new / rz) * p;
    rz = rz_new;
  }
  return false;
}

/// Calls evaluate(w, w_low) when the evaluator takes the low-order part of the weights,
/// else evaluate(w).
template <class Evaluate>
decltype(auto) evaluate_weights(Evaluate& evaluate, const VectorXd& w, const VectorXd& w_low) {
  if constexpr (std::is_invocable_v<Evaluate&, const VectorXd&, const VectorXd&>)
    return evaluate(w, w_low);
  else
    return evaluate(w);
}

/// KMT damped Newton from (w, cells); `evaluate(w)` returns the cells of w.
///
/// Weights in compensated form: the iterate is w + w_low with |w_low| ≤ ½ ulp(w) (the
/// rounding error of every update w + τδ is carried, not dropped). An evaluator that takes
/// (w, w_low) can use it where weights are subtracted (the bisector of i and j moves by
/// (w_i − w_j)/(2|y_i − y_j|)): for two targets at distance d the masses react to weight
/// differences of ulp(w)·facet/(2d), which for d ~ 1e-6 exceeds 1e-9 of a cell's mass, so
/// plain double weights cannot resolve such a pair to 1e-9. `w_low`, if given, receives the
/// low-order part of the result.
///
/// Linear algebra: the first Newton system is factorized (CHOLMOD); later ones are solved by
/// conjugate gradients preconditioned with the factorization held (an inexact Newton step:
/// max_i |(Hδ − r)_i| / ν_i ≤ max(min(0.1, 0.01 e, e²), 0.01 tol) for the current max
/// relative error e: far from the solution the linearized masses stay within 10 % of ν, near
/// it the convergence stays quadratic), and refactorized when that takes more than 30
/// iterations or, near the solution (e < 1), the full step it gives is not admissible.
template <class Cells, class Evaluate>
NewtonFigures damped_newton(const VectorXd& nu, VectorXd& w, Cells& cells, Evaluate&& evaluate,
                            const SemiDiscreteOtOptions& opt, Clock::time_point t_start,
                            VectorXd* w_low = nullptr) {
  NewtonFigures F;
  const Index n = nu.size();
  const double eps0 = 0.5 * std::min(nu.minCoeff(), cells.mass.minCoeff());
  F.err = mass_errors(cells.mass, nu);
  F.history.push_back({F.err.max_rel, F.err.l2, 0.0, 0, F.err.min_mass, seconds_since(t_start)});
  VectorXd lo = (w_low && w_low->size() == n) ? *w_low : VectorXd::Zero(n);
  // Surface triangulations (planar and spherical diagrams, mean degree ≤ 6): CHOLMOD's own
  // choice, simplicial until the factor is large enough for dense blocks to pay; volumetric
  // ones (mean degree ~15): supernodal.
  SpdSolverOptions so;
  const double mean_degree =
      static_cast<double>(cells.diagram.neighbors.size()) / std::max<Index>(1, n);
  so.cholmod_factorization =
      mean_degree <= 8 ? CholmodFactorization::Automatic : CholmodFactorization::Supernodal;
  SpdSolver solver(so);
  bool have_factor = false;
  constexpr int kMaxCg = 30;
  const Index pin = 0;
  F.status = Status::failure("reached the iteration limit (" +
                             std::to_string(opt.max_iterations) + ")");
  // Exact factorization of H (with a tiny diagonal shift as the last resort: it changes only
  // the step, not the fixed point).
  auto factorize = [&](const SparseMatrix& H) -> Status {
    Status st = solver.factorize(H);
    if (st) {
      F.analyze_seconds += solver.stats().factorizations == 1 ? solver.stats().analyze_seconds : 0;
      F.factorize_seconds += solver.stats().factorize_seconds;
    } else {
      SparseMatrix I(n, n);
      I.setIdentity();
      const double shift = 1e-12 * H.diagonal().cwiseAbs().maxCoeff();
      SparseMatrix Hs = H + shift * I;
      st = solver.compute(Hs);
    }
    have_factor = static_cast<bool>(st);
    if (st) ++F.factorizations;
    return st;
  };
  VectorXd wt(n), lot(n);
  for (int it = 0; it <= opt.max_iterations; ++it) {
    if (F.err.max_rel <= opt.tolerance) {
      F.status = Status::success();
      break;
    }
    if (it == opt.max_iterations) break;
    const auto t_lin = Clock::now();
    SparseMatrix H = newton_matrix(cells, pin);
    // Σ(ν − μ) vanishes only up to rounding (the cells' total is μ(Ω) to ~1e-15 relative);
    // with the gauge pin that remainder would all land on the pinned cell and stall it, so it
    // is spread over the cells in proportion to ν.
    VectorXd rhs = nu - cells.mass;
    rhs -= (rhs.sum() / nu.sum()) * nu;
    VectorXd delta;
    bool from_cg = false;
    if (have_factor) {
      const double e = F.err.max_rel;
      const double theta = std::max(std::min({0.1, 0.01 * e, e * e}), 0.01 * opt.tolerance);
      int cg_its = 0;
      from_cg = preconditioned_cg(H, rhs, solver, theta * nu, kMaxCg, delta, cg_its);
      F.cg_iterations += cg_its;
      // 1ᵀH = 0 off the pin: a constant shift keeps the Newton model and restores δ_pin = 0.
      if (from_cg) delta.array() -= delta[pin];
    }
    Status st;
    if (!from_cg) {
      st = factorize(H);
      if (!st) {
        F.status = Status::failure("Newton system could not be factorized: " + st.message);
        break;
      }
      st = solver.solve(rhs, delta);
    }
    F.linear_seconds += seconds_since(t_lin);
    if (!st || !delta.allFinite()) {
      F.status = Status::failure("Newton solve failed: " + st.message);
      break;
    }
    double tau = 1;
    bool accepted = false;
    int halvings = 0;
    for (; halvings <= opt.max_step_halvings; ++halvings, tau *= 0.5) {
      for (Index i = 0; i < n; ++i) {
        // Two-sum of w_i and τδ_i, then the carried low part; renormalized.
        const double a = w[i], b = tau * delta[i];
        const double s = a + b;
        const double bb = s - a;
        const double err = (a - (s - bb)) + (b - bb) + lo[i];
        wt[i] = s + err;
        lot[i] = err - (wt[i] - s);
      }
      Cells ct = evaluate_weights(evaluate, wt, lot);
      if (ct.empty_cells == 0 && ct.mass.minCoeff() >= eps0) {
        const MassErrors et = mass_errors(ct.mass, nu);
        if (et.l2 <= (1 - tau / 2) * F.err.l2) {
          w.swap(wt);
          lo.swap(lot);
          cells = std::move(ct);
          F.err = et;
          accepted = true;
          break;
        }
      }
      if (from_cg && halvings == 0 && tau == 1 && F.err.max_rel < 1) {
        // Near the solution the full step is admissible; when the inexact step is not,
        // retry with the exact one before damping.
        const auto t_fix = Clock::now();
        VectorXd exact;
        if (factorize(H) && solver.solve(rhs, exact) && exact.allFinite()) {
          delta = std::move(exact);
          --halvings;  // the loop's increment brings back τ = 1, no halving counted
          tau *= 2;
        }
        from_cg = false;
        F.linear_seconds += seconds_since(t_fix);
      }
    }
    if (!accepted) {
      F.status = Status::failure("no admissible Newton step after " +
                                 std::to_string(opt.max_step_halvings) + " halvings");
      break;
    }
    ++F.iterations;
    F.history.push_back(
        {F.err.max_rel, F.err.l2, tau, halvings, F.err.min_mass, seconds_since(t_start)});
  }
  if (w_low) *w_low = lo;
  return F;
}

/// Adds the counts and times of a later Newton run G (a continuation stage) to `total`; the
/// histories are concatenated (G's start entry dropped when `total` has one already).
/// Status and errors are left to the caller.
inline void add_figures(NewtonFigures& total, const NewtonFigures& G) {
  total.iterations += G.iterations;
  total.linear_seconds += G.linear_seconds;
  total.analyze_seconds += G.analyze_seconds;
  total.factorize_seconds += G.factorize_seconds;
  total.factorizations += G.factorizations;
  total.cg_iterations += G.cg_iterations;
  total.history.insert(total.history.end(),
                       G.history.begin() + (total.history.empty() || G.history.empty() ? 0 : 1),
                       G.history.end());
}

/// Copies the converged state and the Newton figures into a solver result (planar or
/// spherical: both carry the same fields).
template <class Result, class Cells>
void fill_result(Result& R, const VectorXd& w, const Cells& cells, const NewtonFigures& F,
                 Clock::time_point t_start) {
  R.status = F.status;
  R.iterations = F.iterations;
  R.history = F.history;
  R.linear_seconds = F.linear_seconds;
  R.analyze_seconds = F.analyze_seconds;
  R.factorize_seconds = F.factorize_seconds;
  if constexpr (requires { R.factorizations; }) R.factorizations = F.factorizations;
  if constexpr (requires { R.cg_iterations; }) R.cg_iterations = F.cg_iterations;
  R.weights = w;
  R.cell_mass = cells.mass;
  R.centroid = cells.centroid;
  R.cell_cost = cells.cost;
  R.cost = cells.cost.sum();
  R.max_relative_error = F.err.max_rel;
  R.rms_relative_error = F.err.rms_rel;
  R.seconds = seconds_since(t_start);
}

}  // namespace brenier::detail
