// Private: the damped Newton loop shared by the planar, spherical and ball OT solvers, and
// its linear algebra (Cholesky or multigrid preconditioned conjugate gradients).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <type_traits>
#include <vector>

#include "brenier/ot/semi_discrete_ot.h"
#include "brenier/solve/multigrid.h"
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
  int factorizations = 0;     ///< numeric Cholesky factorizations of a Newton matrix
  int cg_iterations = 0;      ///< conjugate-gradient iterations (preconditioned)
  int multigrid_setups = 0;   ///< AMG hierarchies built
};

/// The linear algebra of the Newton loop: a preconditioner M built from one Newton matrix (a
/// CHOLMOD factorization, or a smoothed-aggregation AMG hierarchy) and conjugate gradients on
/// later Newton matrices preconditioned by it. Successive Newton matrices differ little
/// (same sites, nearby weights), so M stays a good preconditioner for several iterations;
/// it is rebuilt only when CG converges slowly. One object may serve several damped_newton
/// runs on the same targets (the stages of a continuation) so that M carries over.
class NewtonLinearSolver {
 public:
  /// Resolves the method once (later calls keep it): Automatic takes multigrid for
  /// volumetric diagrams (mean degree > 8) of ≥ kMultigridSites sites and for surface
  /// diagrams (planar, spherical) of ≥ kSurfaceMultigridSites sites.
  void configure(OtLinearSolver choice, Index n, double mean_degree) {
    if (configured_) return;
    configured_ = true;
    const bool volumetric = mean_degree > 8;
    multigrid_ = choice == OtLinearSolver::Multigrid ||
                 (choice == OtLinearSolver::Automatic &&
                  n >= (volumetric ? kMultigridSites : kSurfaceMultigridSites));
    // Surface triangulations (planar and spherical diagrams, mean degree ≤ 8): simplicial.
    // Their supernodes are small, so the dense blocks of a supernodal factor gain little,
    // while its BLAS calls wake the BLAS library's worker threads, which then spin for a
    // while and take CPU from the TBB workers (at 10⁴ sites the supernodal factorization
    // that CHOLMOD's own choice picks took 1.5–4× the simplicial one's time on a loaded
    // machine). Volumetric ones (mean degree ~15): supernodal.
    SpdSolverOptions so;
    so.cholmod_factorization =
        mean_degree <= 8 ? CholmodFactorization::Simplicial : CholmodFactorization::Supernodal;
    chol_ = SpdSolver(so);
  }
  static constexpr Index kMultigridSites = 8000;
  /// Surface diagrams: the Cholesky factor grows as n log n and CG on it costs two sweeps of
  /// the factor per iteration; the AMG V-cycle costs about as much at 10⁵ sites (the
  /// simplicial factor's linear solves were 25–40 % cheaper at 3·10³ … 5·10⁴ sites, equal
  /// at 10⁵) and needs ~30 % less memory, and less time beyond.
  static constexpr Index kSurfaceMultigridSites = 100000;

  bool multigrid() const { return multigrid_; }
  /// Whether a preconditioner is held.
  bool ready() const { return ready_; }
  /// Most CG iterations on a held preconditioner before it is rebuilt.
  int max_stale_iterations() const { return multigrid_ ? 40 : 30; }

  /// Builds M from H: the factorization (with a tiny diagonal shift as the last resort: it
  /// changes only the step, not the fixed point), or the AMG hierarchy.
  Status refresh(const SparseMatrix& H, NewtonFigures& F) {
    ready_ = false;
    Status st;
    if (multigrid_) {
      st = amg_.compute(H);
      if (st) ++F.multigrid_setups;
    } else {
      st = chol_.factorize(H);
      if (st) {
        F.analyze_seconds += chol_.stats().factorizations == 1 ? chol_.stats().analyze_seconds : 0;
        F.factorize_seconds += chol_.stats().factorize_seconds;
      } else {
        SparseMatrix I(H.rows(), H.cols());
        I.setIdentity();
        const double shift = 1e-12 * H.diagonal().cwiseAbs().maxCoeff();
        SparseMatrix Hs = H + shift * I;
        st = chol_.compute(Hs);
      }
      if (st) ++F.factorizations;
    }
    ready_ = static_cast<bool>(st);
    return st;
  }

  /// Multigrid: the V-cycle smooths with H on the finest level from now on (H must outlive
  /// the solves that follow, up to the next retarget or refresh); the coarse levels stay
  /// those of the matrix the hierarchy was built from. A stale hierarchy smoothing with the
  /// current matrix needs 2–3× fewer CG iterations than one smoothing with its own (10⁶
  /// planar targets: 202 → 88 over a solve), for one estimate of ρ(D⁻¹H) (5 products).
  /// Cholesky: nothing to do (the factor is of one matrix).
  void retarget(const SparseMatrix& H) {
    if (multigrid_ && ready_) (void)amg_.retarget_finest(H);
  }

  /// A multigrid solver whose CG failed on a fresh hierarchy falls back to Cholesky.
  void fall_back_to_cholesky() {
    multigrid_ = false;
    ready_ = false;
  }

  /// z = M⁻¹ r.
  bool precondition(const DenseBlock& r, DenseBlock& z) const {
    if (multigrid_) {
      amg_.apply(r, z);
      return true;
    }
    VectorXd rv = r, zv;
    if (!chol_.solve(rv, zv)) return false;
    z = zv;
    return true;
  }

  /// H x = b with the factorization of H itself (Cholesky only).
  Status solve_exact(const VectorXd& b, VectorXd& x) const { return chol_.solve(b, x); }

 private:
  bool configured_ = false, multigrid_ = false, ready_ = false;
  SpdSolver chol_;
  AmgPreconditioner amg_;
};

/// Conjugate gradients on H x = b (x = 0 at the start) preconditioned by M, the matrix–vector
/// products in parallel. Stops when |(b − Hx)_i| ≤ bound_i for every i; returns false (x
/// unusable) when that takes more than max_iterations or H does not behave as SPD.
inline bool preconditioned_cg(const SparseMatrix& H, const VectorXd& b,
                              const NewtonLinearSolver& M, const VectorXd& bound,
                              int max_iterations, VectorXd& x, int& iterations) {
  const Index n = b.size();
  DenseBlock X = DenseBlock::Zero(n, 1), r = b, z, p, q;
  iterations = 0;
  auto converged = [&] { return ((r.col(0).cwiseAbs() - bound).array() <= 0).all(); };
  auto dot = [](const DenseBlock& u, const DenseBlock& v) { return u.col(0).dot(v.col(0)); };
  if (converged()) {
    x = VectorXd::Zero(n);
    return true;
  }
  if (!M.precondition(r, z)) return false;
  p = z;
  double rz = dot(r, z);
  for (int it = 1; it <= max_iterations; ++it) {
    symmetric_multiply(H, p, q);
    const double pq = dot(p, q);
    if (!(pq > 0) || !(rz > 0)) return false;
    const double alpha = rz / pq;
    X += alpha * p;
    r -= alpha * q;
    iterations = it;
    if (converged()) {
      x = X.col(0);
      return x.allFinite();
    }
    if (!M.precondition(r, z)) return false;
    const double rz_new = dot(r, z);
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
/// Linear algebra (NewtonLinearSolver, options.linear_solver): an inexact Newton step by
/// preconditioned conjugate gradients, max_i |(Hδ − r)_i| / ν_i ≤ θ = max(min(0.1, 0.01 e,
/// e²), 0.1 tol) for the current max relative error e (far from the solution the linearized
/// masses stay within 10 % of ν, near it the convergence stays quadratic; the last step
/// needs its residual only a decade below the tolerance, not at e²). Cholesky: the
/// first system is factorized and solved exactly, later ones by CG preconditioned with the
/// factor held; Multigrid: every system by CG preconditioned with the AMG hierarchy held
/// (built from the first), its finest level smoothing with the current matrix. The
/// preconditioner is rebuilt from the current matrix when CG on
/// it takes more than 30 (Cholesky) or 40 (multigrid) iterations or, near the solution
/// (e < 1), when the full step it gave is not admissible (then the step is recomputed:
/// exactly, or by CG to θ/100, before any damping). `linear`, if given, keeps the
/// preconditioner from one call to the next (continuation stages).
template <class Cells, class Evaluate>
NewtonFigures damped_newton(const VectorXd& nu, VectorXd& w, Cells& cells, Evaluate&& evaluate,
                            const SemiDiscreteOtOptions& opt, Clock::time_point t_start,
                            VectorXd* w_low = nullptr, NewtonLinearSolver* linear = nullptr) {
  NewtonFigures F;
  const Index n = nu.size();
  const double eps0 = 0.5 * std::min(nu.minCoeff(), cells.mass.minCoeff());
  F.err = mass_errors(cells.mass, nu);
  F.history.push_back({F.err.max_rel, F.err.l2, 0.0, 0, F.err.min_mass, seconds_since(t_start)});
  VectorXd lo = (w_low && w_low->size() == n) ? *w_low : VectorXd::Zero(n);
  NewtonLinearSolver local;
  NewtonLinearSolver& lin = linear ? *linear : local;
  lin.configure(opt.linear_solver, n,
                static_cast<double>(cells.diagram.neighbors.size()) / std::max<Index>(1, n));
  // CG iterations on a fresh AMG hierarchy before falling back to Cholesky.
  constexpr int kMaxFreshMultigridCg = 300;
  const Index pin = 0;
  F.status = Status::failure("reached the iteration limit (" +
                             std::to_string(opt.max_iterations) + ")");
  // δ for H from a preconditioner built from H itself: exact (Cholesky) or by CG to
  // `bound` (multigrid, falling back to Cholesky when that does not converge).
  auto fresh_step = [&](const SparseMatrix& H, const VectorXd& rhs, const VectorXd& bound,
                        VectorXd& delta) -> Status {
    Status st = lin.refresh(H, F);
    if (st && lin.multigrid()) {
      int its = 0;
      const bool ok = preconditioned_cg(H, rhs, lin, bound, kMaxFreshMultigridCg, delta, its);
      F.cg_iterations += its;
      if (ok) {
        delta.array() -= delta[pin];
        return st;
      }
      st = Status::failure("multigrid CG did not converge");
    }
    if (!st && lin.multigrid()) {
      lin.fall_back_to_cholesky();
      st = lin.refresh(H, F);
    }
    if (!st) return Status::failure("Newton system could not be factorized: " + st.message);
    st = lin.solve_exact(rhs, delta);
    if (!st) return Status::failure("Newton solve failed: " + st.message);
    return st;
  };
  // A more accurate step for the same H: CG to `bound` on the hierarchy built from H itself
  // when there is one, else from a preconditioner rebuilt from H.
  auto better_step = [&](const SparseMatrix& H, const VectorXd& rhs, const VectorXd& bound,
                         bool stale, VectorXd& delta) -> bool {
    if (!stale && lin.multigrid() && lin.ready()) {
      int its = 0;
      const bool ok = preconditioned_cg(H, rhs, lin, bound, kMaxFreshMultigridCg, delta, its);
      F.cg_iterations += its;
      if (ok) delta.array() -= delta[pin];
      return ok;
    }
    return static_cast<bool>(fresh_step(H, rhs, bound, delta));
  };
  VectorXd wt(n), lot(n);
  for (int it = 0; it <= opt.max_iterations; ++it) {
    if (F.err.max_rel <= opt.tolerance) {
      F.status = Status::success();
      break;
    }
    if (it == opt.max_iterations) break;
    const auto t_lin = Clock::now();
    const int cg_before = F.cg_iterations;
    SparseMatrix H = newton_matrix(cells, pin);
    // Σ(ν − μ) vanishes only up to rounding (the cells' total is μ(Ω) to ~1e-15 relative);
    // with the gauge pin that remainder would all land on the pinned cell and stall it, so it
    // is spread over the cells in proportion to ν.
    VectorXd rhs = nu - cells.mass;
    rhs -= (rhs.sum() / nu.sum()) * nu;
    const double e = F.err.max_rel;
    const double theta = std::max(std::min({0.1, 0.01 * e, e * e}), 0.1 * opt.tolerance);
    VectorXd delta;
    // The step is not final when it came from a preconditioner of an earlier matrix
    // (stale), or from a multigrid CG to θ.
    bool improvable = false, stale = false;
    bool solved = false;
    if (lin.ready()) {
      int cg_its = 0;
      lin.retarget(H);
      solved = preconditioned_cg(H, rhs, lin, theta * nu, lin.max_stale_iterations(), delta,
                                 cg_its);
      F.cg_iterations += cg_its;
      // 1ᵀH = 0 off the pin: a constant shift keeps the Newton model and restores δ_pin = 0.
      if (solved) delta.array() -= delta[pin];
      improvable = stale = solved;
    }
    if (!solved) {
      const Status st = fresh_step(H, rhs, theta * nu, delta);
      if (!st || !delta.allFinite()) {
        F.linear_seconds += seconds_since(t_lin);
        F.status = st ? Status::failure("Newton solve failed: non-finite step") : st;
        break;
      }
      improvable = lin.multigrid();
    }
    F.linear_seconds += seconds_since(t_lin);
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
      if (improvable && halvings == 0 && tau == 1 && F.err.max_rel < 1) {
        // Near the solution the full step is admissible; when the inexact step is not,
        // retry with an accurate one before damping.
        const auto t_fix = Clock::now();
        VectorXd better;
        if (better_step(H, rhs, 0.01 * theta * nu, stale, better) && better.allFinite()) {
          delta = std::move(better);
          --halvings;  // the loop's increment brings back τ = 1, no halving counted
          tau *= 2;
        }
        improvable = false;
        F.linear_seconds += seconds_since(t_fix);
      }
    }
    if (!accepted) {
      F.status = Status::failure("no admissible Newton step after " +
                                 std::to_string(opt.max_step_halvings) + " halvings");
      break;
    }
    ++F.iterations;
    F.history.push_back({F.err.max_rel, F.err.l2, tau, halvings, F.err.min_mass,
                         seconds_since(t_start), F.cg_iterations - cg_before});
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
  total.multigrid_setups += G.multigrid_setups;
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
  if constexpr (requires { R.multigrid_setups; }) R.multigrid_setups = F.multigrid_setups;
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
