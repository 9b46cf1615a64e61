// Smoothed-aggregation AMG preconditioner, parallel sparse products and a block PCG.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "brenier/solve/multigrid.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/SparseCore>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

namespace brenier {
namespace {

using Csr = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;
using Clock = std::chrono::steady_clock;

template <class F>
void for_rows(Index n, F&& f) {
  constexpr Index kGrain = 2048;
  if (n <= 2 * kGrain) {
    f(Index{0}, n);
    return;
  }
  tbb::parallel_for(tbb::blocked_range<Index>(0, n, kGrain),
                    [&](const tbb::blocked_range<Index>& r) { f(r.begin(), r.end()); });
}

// The raw compressed rows of a matrix (CSR, or CSC of a symmetric matrix read as rows).
struct RowView {
  Index rows = 0;
  const int* outer = nullptr;
  const int* inner = nullptr;
  const double* values = nullptr;
  static RowView of(const Csr& A) {
    return {static_cast<Index>(A.rows()), A.outerIndexPtr(), A.innerIndexPtr(), A.valuePtr()};
  }
  static RowView of_symmetric(const SparseMatrix& A) {
    return {static_cast<Index>(A.cols()), A.outerIndexPtr(), A.innerIndexPtr(), A.valuePtr()};
  }
};

// y = beta·y + alpha·(A x), or with `f` (f_r − (A x)_r) scaled by s_r: the kernels every
// smoother and transfer step needs, K right-hand sides per row (K = 0: x.cols() at run time).
template <int K>
void row_kernel(const RowView& A, const double* x, double* y, Index k, const double* f,
                const double* s, double beta, double alpha, Index b, Index e) {
  const Index kk = K > 0 ? K : k;
  double acc[K > 0 ? K : 16];
  for (Index r = b; r < e; ++r) {
    for (Index c = 0; c < kk; ++c) acc[c] = 0;
    for (int q = A.outer[r]; q < A.outer[r + 1]; ++q) {
      const double v = A.values[q];
      const double* xr = x + static_cast<std::ptrdiff_t>(A.inner[q]) * kk;
      for (Index c = 0; c < kk; ++c) acc[c] += v * xr[c];
    }
    double* yr = y + static_cast<std::ptrdiff_t>(r) * kk;
    if (f) {
      const double* fr = f + static_cast<std::ptrdiff_t>(r) * kk;
      const double sr = s ? s[r] : 1.0;
      for (Index c = 0; c < kk; ++c) yr[c] = sr * (fr[c] - acc[c]);
    } else if (beta == 0) {
      for (Index c = 0; c < kk; ++c) yr[c] = alpha * acc[c];
    } else {
      for (Index c = 0; c < kk; ++c) yr[c] = beta * yr[c] + alpha * acc[c];
    }
  }
}

void rows_apply(const RowView& A, const DenseBlock& x, DenseBlock& y, const DenseBlock* f,
                const VectorXd* s, double beta, double alpha) {
  const Index k = static_cast<Index>(x.cols());
  if (y.rows() != A.rows || y.cols() != k) {
    y.resize(A.rows, k);
    if (!f && beta != 0) y.setZero();
  }
  if (k > 16) {  // wide blocks: slices of 16 columns
    for (Index c0 = 0; c0 < k; c0 += 16) {
      const Index kc = std::min<Index>(16, k - c0);
      const DenseBlock xs = x.middleCols(c0, kc);
      DenseBlock ys = y.middleCols(c0, kc), fs;
      if (f) fs = f->middleCols(c0, kc);
      rows_apply(A, xs, ys, f ? &fs : nullptr, s, beta, alpha);
      y.middleCols(c0, kc) = ys;
    }
    return;
  }
  const double* fp = f ? f->data() : nullptr;
  const double* sp = s ? s->data() : nullptr;
  for_rows(A.rows, [&](Index b, Index e) {
    if (k == 1)
      row_kernel<1>(A, x.data(), y.data(), k, fp, sp, beta, alpha, b, e);
    else if (k == 3)
      row_kernel<3>(A, x.data(), y.data(), k, fp, sp, beta, alpha, b, e);
    else
      row_kernel<0>(A, x.data(), y.data(), k, fp, sp, beta, alpha, b, e);
  });
}

// A sparse row under construction: entries added by column, summed; the columns in the
// order first touched (sorted when the row is emitted).
class RowAccumulator {
 public:
  explicit RowAccumulator(Index cols) : value_(cols, 0.0), mark_(cols, 0) {}
  void add(int c, double v) {
    if (!mark_[c]) {
      mark_[c] = 1;
      touched_.push_back(c);
      value_[c] = v;
    } else {
      value_[c] += v;
    }
  }
  // Appends the row (columns ascending; exact zeros dropped when asked) and clears it.
  void emit(std::vector<int>& cols, std::vector<double>& vals, bool drop_zeros) {
    std::sort(touched_.begin(), touched_.end());
    for (int c : touched_) {
      if (!drop_zeros || value_[c] != 0) {
        cols.push_back(c);
        vals.push_back(value_[c]);
      }
      mark_[c] = 0;
    }
    touched_.clear();
  }

 private:
  std::vector<double> value_;
  std::vector<char> mark_;
  std::vector<int> touched_;
};

// The rows × cols CSR matrix whose row i is what row(i, acc) adds to acc. Rows are computed
// in parallel in fixed chunks (so the result does not depend on the thread count) and then
// concatenated. `row` must be safe to call concurrently for different rows.
template <class RowFn>
Csr build_rows(Index rows, Index cols, bool drop_zeros, RowFn&& row) {
  constexpr Index kChunk = 4096;
  const Index chunks = (rows + kChunk - 1) / kChunk;
  struct Chunk {
    std::vector<int> lengths, cols;
    std::vector<double> vals;
  };
  std::vector<Chunk> parts(static_cast<std::size_t>(chunks));
  tbb::parallel_for(tbb::blocked_range<Index>(0, chunks, 1), [&](const tbb::blocked_range<Index>& r) {
    RowAccumulator acc(cols);
    for (Index c = r.begin(); c < r.end(); ++c) {
      Chunk& part = parts[static_cast<std::size_t>(c)];
      const Index b = c * kChunk, e = std::min(rows, b + kChunk);
      part.lengths.reserve(static_cast<std::size_t>(e - b));
      for (Index i = b; i < e; ++i) {
        const std::size_t before = part.cols.size();
        row(i, acc);
        acc.emit(part.cols, part.vals, drop_zeros);
        part.lengths.push_back(static_cast<int>(part.cols.size() - before));
      }
    }
  });
  std::vector<Index> start(static_cast<std::size_t>(chunks) + 1, 0);
  for (Index c = 0; c < chunks; ++c)
    start[c + 1] = start[c] + static_cast<Index>(parts[static_cast<std::size_t>(c)].cols.size());
  Csr M(rows, cols);
  M.resizeNonZeros(start[chunks]);
  int* outer = M.outerIndexPtr();
  outer[0] = 0;
  tbb::parallel_for(tbb::blocked_range<Index>(0, chunks, 1), [&](const tbb::blocked_range<Index>& r) {
    for (Index c = r.begin(); c < r.end(); ++c) {
      const Chunk& part = parts[static_cast<std::size_t>(c)];
      std::copy(part.cols.begin(), part.cols.end(), M.innerIndexPtr() + start[c]);
      std::copy(part.vals.begin(), part.vals.end(), M.valuePtr() + start[c]);
      Index at = start[c];
      for (std::size_t k = 0; k < part.lengths.size(); ++k) {
        at += part.lengths[k];
        outer[c * kChunk + static_cast<Index>(k) + 1] = static_cast<int>(at);
      }
    }
  });
  return M;
}

// A · B for CSR matrices (Gustavson: row i of the product sums the rows of B that row i of A
// selects), rows in parallel; sorted rows, explicit zeros kept.
Csr multiply(const Csr& A, const Csr& B) {
  return build_rows(A.rows(), B.cols(), false, [&](Index i, RowAccumulator& acc) {
    for (Csr::InnerIterator a(A, i); a; ++a)
      for (Csr::InnerIterator b(B, a.col()); b; ++b)
        acc.add(static_cast<int>(b.col()), a.value() * b.value());
  });
}

struct Level {
  Csr A;
  VectorXd inv_diag;
  double lambda = 0;  // upper estimate of ρ(D⁻¹A)
  Csr P, R;           // to the next coarser level (R = Pᵀ)
};

// Upper estimate of the largest eigenvalue of D⁻¹A: 1.1 × the Rayleigh quotient after a few
// power iterations, never above the Gershgorin bound max_i Σ_j |a_ij| / a_ii.
// `start`, if given and of the right size, is the first vector (else a fixed pseudo-random
// one); it receives the last iterate, a start for the estimate of a nearby matrix.
double estimate_lambda(const RowView& A, const VectorXd& inv_diag, int iterations = 15,
                       DenseBlock* start = nullptr) {
  const Index n = A.rows;
  double gersh = 0;
  for (Index r = 0; r < n; ++r) {
    double s = 0;
    for (int q = A.outer[r]; q < A.outer[r + 1]; ++q) s += std::abs(A.values[q]);
    gersh = std::max(gersh, s * inv_diag(r));
  }
  DenseBlock x(n, 1), y(n, 1);
  if (start && start->rows() == n && start->cols() == 1) {
    x = *start;
  } else {
    std::uint64_t h = 0x9E3779B97F4A7C15ull;
    for (Index i = 0; i < n; ++i) {  // deterministic pseudo-random start
      h ^= h << 13, h ^= h >> 7, h ^= h << 17;
      x(i, 0) = static_cast<double>(h % 2000003) / 2000003.0 - 0.5;
    }
  }
  double rq = 0;
  const VectorXd d = inv_diag.cwiseInverse();
  for (int it = 0; it < iterations; ++it) {
    rows_apply(A, x, y, nullptr, nullptr, 0, 1);  // y = A x
    const double xdx = (x.col(0).array().square() * d.array()).sum();
    if (!(xdx > 0)) break;
    rq = x.col(0).dot(y.col(0)) / xdx;
    x.col(0) = inv_diag.cwiseProduct(y.col(0));
    const double nx = x.norm();
    if (!(nx > 0)) break;
    x /= nx;
  }
  if (start) start->swap(x);
  return std::min(gersh, 1.1 * rq > 0 ? 1.1 * rq : gersh);
}

// Whether the entry `it` of row i is a strong off-diagonal connection: |a_ij| ≥ θ √(a_ii a_jj).
bool is_strong(Index i, const Csr::InnerIterator& it, const VectorXd& diag, double theta) {
  const Index j = static_cast<Index>(it.col());
  return j != i && std::abs(it.value()) >= theta * std::sqrt(diag(i) * diag(j));
}

// Greedy aggregation of the strong-connection graph; returns the aggregate of every node.
std::vector<Index> aggregate(const Csr& A, const VectorXd& diag, double theta, Index& count) {
  const Index n = static_cast<Index>(A.rows());
  auto strong = [&](Index i, const Csr::InnerIterator& it) { return is_strong(i, it, diag, theta); };
  std::vector<Index> agg(n, -1);
  count = 0;
  for (Index i = 0; i < n; ++i) {  // pass 1: whole free neighbourhoods
    if (agg[i] >= 0) continue;
    bool any = false, free = true;
    for (Csr::InnerIterator it(A, i); it && free; ++it)
      if (strong(i, it)) {
        any = true;
        free = agg[it.col()] < 0;
      }
    if (!any || !free) continue;
    agg[i] = count;
    for (Csr::InnerIterator it(A, i); it; ++it)
      if (strong(i, it)) agg[it.col()] = count;
    ++count;
  }
  const std::vector<Index> first = agg;
  for (Index i = 0; i < n; ++i) {  // pass 2: join the strongest aggregated neighbour
    if (agg[i] >= 0) continue;
    double best = -1;
    for (Csr::InnerIterator it(A, i); it; ++it)
      if (strong(i, it) && first[it.col()] >= 0 && std::abs(it.value()) > best) {
        best = std::abs(it.value());
        agg[i] = first[it.col()];
      }
  }
  for (Index i = 0; i < n; ++i) {  // pass 3: the rest with their free neighbours
    if (agg[i] >= 0) continue;
    agg[i] = count;
    for (Csr::InnerIterator it(A, i); it; ++it)
      if (strong(i, it) && agg[it.col()] < 0) agg[it.col()] = count;
    ++count;
  }
  return agg;
}

// P = (I − ω/λ D_F⁻¹A_F) P₀ with P₀ the aggregates' indicator columns and A_F the filtered
// matrix: strong connections only, the weak ones added to the diagonal (row sums kept), so
// that P, and the coarse stencils, stay narrow.
Csr smoothed_prolongator(const Csr& A, const VectorXd& diag, double theta, double lambda,
                         const std::vector<Index>& agg, Index count) {
  const double w = (4.0 / 3.0) / lambda;
  return build_rows(A.rows(), count, true, [&](Index i, RowAccumulator& acc) {
    double dF = 0;
    for (Csr::InnerIterator it(A, i); it; ++it)
      if (!is_strong(i, it, diag, theta)) dF += it.value();  // the diagonal and the weak ones
    if (!(dF > 0)) dF = diag(i);
    const double s = w / dF;
    acc.add(static_cast<int>(agg[i]), 1.0 - s * dF);
    for (Csr::InnerIterator it(A, i); it; ++it)
      if (is_strong(i, it, diag, theta)) acc.add(static_cast<int>(agg[it.col()]), -s * it.value());
  });
}

}  // namespace

void symmetric_multiply(const SparseMatrix& A, const DenseBlock& x, DenseBlock& y) {
  rows_apply(RowView::of_symmetric(A), x, y, nullptr, nullptr, 0, 1);
}

struct AmgPreconditioner::Impl {
  std::vector<Level> levels;
  SpdSolver coarse;
  AmgOptions options;
  AmgStats stats;
  bool ready = false;
  // A finest matrix given by retarget_finest (not owned), its inverse diagonal and λ.
  const SparseMatrix* finest = nullptr;
  VectorXd finest_inv_diag;
  double finest_lambda = 0;
  DenseBlock finest_vector;  // the last power iterate for the finest level's λ

  RowView rows_of(std::size_t l) const {
    return l == 0 && finest ? RowView::of_symmetric(*finest) : RowView::of(levels[l].A);
  }
  const VectorXd& inv_diag_of(std::size_t l) const {
    return l == 0 && finest ? finest_inv_diag : levels[l].inv_diag;
  }
  double lambda_of(std::size_t l) const {
    return l == 0 && finest ? finest_lambda : levels[l].lambda;
  }

  // Chebyshev smoothing of A x = f on level l (x = 0 on entry when zero_start).
  void smooth(std::size_t l, const DenseBlock& f, DenseBlock& x, bool zero_start) const {
    const double b = lambda_of(l), a = b / options.smoother_ratio;
    const double theta = (b + a) / 2, delta = (b - a) / 2, sigma = theta / delta;
    double rho = 1 / sigma;
    const RowView A = rows_of(l);
    const VectorXd& inv_diag = inv_diag_of(l);
    DenseBlock r, d;
    if (zero_start) {
      r = inv_diag.asDiagonal() * f;
      x = r / theta;
    } else {
      rows_apply(A, x, r, &f, &inv_diag, 0, 0);
      x += r / theta;
    }
    d = r / theta;  // the first step (x = d when zero_start)
    for (int k = 1; k < options.smoother_degree; ++k) {
      rows_apply(A, x, r, &f, &inv_diag, 0, 0);  // r = D⁻¹(f − A x)
      const double rho_new = 1 / (2 * sigma - rho);
      d = (rho_new * rho) * d + (2 * rho_new / delta) * r;
      x += d;
      rho = rho_new;
    }
  }

  void vcycle(std::size_t l, const DenseBlock& f, DenseBlock& x) const {
    if (l + 1 == levels.size()) {
      Eigen::MatrixXd fc = f, xc;
      const Status st = coarse.solve(fc, xc);
      if (!st.ok) throw NumericalError("AMG: coarse solve failed: " + st.message);
      x = xc;
      return;
    }
    const Level& L = levels[l];
    smooth(l, f, x, true);
    DenseBlock r, fc, xc;
    rows_apply(rows_of(l), x, r, &f, nullptr, 0, 0);  // r = f − A x
    rows_apply(RowView::of(L.R), r, fc, nullptr, nullptr, 0, 1);
    vcycle(l + 1, fc, xc);
    rows_apply(RowView::of(L.P), xc, x, nullptr, nullptr, 1, 1);  // x += P xc
    smooth(l, f, x, false);
  }
};

AmgPreconditioner::AmgPreconditioner() : impl_(std::make_unique<Impl>()) {}
AmgPreconditioner::~AmgPreconditioner() = default;
AmgPreconditioner::AmgPreconditioner(AmgPreconditioner&&) noexcept = default;
AmgPreconditioner& AmgPreconditioner::operator=(AmgPreconditioner&&) noexcept = default;

bool AmgPreconditioner::ready() const { return impl_->ready; }
Index AmgPreconditioner::size() const {
  return impl_->levels.empty() ? 0 : static_cast<Index>(impl_->levels[0].A.rows());
}
const AmgStats& AmgPreconditioner::stats() const { return impl_->stats; }

Status AmgPreconditioner::compute(const SparseMatrix& A0, const AmgOptions& options) {
  const auto t0 = Clock::now();
  impl_ = std::make_unique<Impl>();
  Impl& m = *impl_;
  m.options = options;
  if (A0.rows() != A0.cols())
    return Status::failure("AMG: matrix is not square: " + std::to_string(A0.rows()) + "x" +
                           std::to_string(A0.cols()));
  if (A0.rows() == 0) return Status::failure("AMG: matrix is empty (0x0)");
  if (options.smoother_degree < 1 || !(options.smoother_ratio > 1))
    return Status::failure("AMG: smoother degree must be ≥ 1 and ratio > 1");
  // Symmetric: the compressed columns of A0 are its rows (a copy, not a transpose).
  SparseMatrix A0c;
  const SparseMatrix* src = &A0;
  if (!A0.isCompressed()) {
    A0c = A0;
    A0c.makeCompressed();
    src = &A0c;
  }
  Csr A = Eigen::Map<const Csr>(src->rows(), src->cols(), src->nonZeros(), src->outerIndexPtr(),
                                src->innerIndexPtr(), src->valuePtr());
  long long nnz0 = 0, nnz_sum = 0;
  // Levels are filled in place and matrices swapped, never moved: Eigen 3.4's SparseMatrix
  // has no move constructor, so a std::move copies it (and a growing vector of levels would
  // copy every level again).
  m.levels.reserve(static_cast<std::size_t>(std::max(1, options.max_levels)));
  for (;;) {
    const std::size_t depth = m.levels.size();
    Level& L = m.levels.emplace_back();
    const Index n = static_cast<Index>(A.rows());
    const VectorXd diag = A.diagonal();
    for (Index i = 0; i < n; ++i)
      if (!(diag(i) > 0) || !std::isfinite(diag(i))) {
        std::ostringstream msg;
        msg << "AMG: diagonal entry " << i << " of level " << depth << " is "
            << diag(i) << " (an SPD matrix needs > 0)";
        return Status::failure(msg.str());
      }
    for (Index q = 0; q < A.nonZeros(); ++q)
      if (!std::isfinite(A.valuePtr()[q])) return Status::failure("AMG: matrix is not finite");
    L.inv_diag = diag.cwiseInverse();
    m.stats.level_sizes.push_back(n);
    m.stats.level_nonzeros.push_back(A.nonZeros());
    if (depth == 0) nnz0 = A.nonZeros();
    nnz_sum += A.nonZeros();
    bool last = n <= options.coarse_size ||
                static_cast<int>(depth) + 1 >= options.max_levels;
    Index count = 0;
    double theta = 0;
    std::vector<Index> agg;
    if (!last) {
      L.lambda = estimate_lambda(RowView::of(A), L.inv_diag, 15,
                                 depth == 0 ? &m.finest_vector : nullptr);
      theta = depth == 0 ? options.strength_threshold : options.coarse_strength_threshold;
      agg = aggregate(A, diag, theta, count);
      last = count == 0 || count > n - n / 10;  // coarsening stalled: factor this level
    }
    if (last) {
      SparseMatrix Ac = A;  // symmetric: the same entries column-major
      const SparseMatrix At = Ac.transpose();
      Ac = 0.5 * (Ac + At);
      const Status st = m.coarse.compute(Ac);
      if (!st.ok) return Status::failure("AMG: coarsest level (" + std::to_string(n) +
                                         " unknowns) did not factor: " + st.message);
      L.A.swap(A);
      break;
    }
    L.P = smoothed_prolongator(A, diag, theta, L.lambda, agg, count);
    L.R = Csr(L.P.transpose());
    const Csr AP = multiply(A, L.P);
    Csr Ac = multiply(L.R, AP);
    const Csr Act = Csr(Ac.transpose());
    Ac = 0.5 * (Ac + Act);  // exactly symmetric
    Ac.makeCompressed();
    L.A.swap(A);
    A.swap(Ac);
  }
  m.stats.operator_complexity = static_cast<double>(nnz_sum) / static_cast<double>(nnz0);
  m.stats.setup_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  m.ready = true;
  return Status::success();
}

Status AmgPreconditioner::retarget_finest(const SparseMatrix& A) {
  Impl& m = *impl_;
  m.finest = nullptr;  // back to the hierarchy's own matrix unless A passes the checks
  if (!m.ready) return Status::failure("AMG: retarget_finest() before a successful compute()");
  if (A.rows() != size() || A.cols() != size() || !A.isCompressed())
    return Status::failure("AMG: retarget_finest() needs a compressed " +
                           std::to_string(size()) + "x" + std::to_string(size()) + " matrix");
  if (m.levels.size() < 2) return Status::failure("AMG: a one-level hierarchy cannot retarget");
  const VectorXd diag = A.diagonal();
  if (!(diag.array() > 0).all() || !diag.allFinite())
    return Status::failure("AMG: retarget_finest() needs a positive finite diagonal");
  m.finest = &A;
  m.finest_inv_diag = diag.cwiseInverse();
  // Five power iterations from the finest level's last iterate (the dominant mode of a
  // nearby matrix) estimate λ about as well as fifteen from a random start.
  m.finest_lambda = estimate_lambda(RowView::of_symmetric(A), m.finest_inv_diag, 5,
                                    &m.finest_vector);
  return Status::success();
}

void AmgPreconditioner::apply(const DenseBlock& r, DenseBlock& z) const {
  if (!impl_->ready) throw NumericalError("AMG: apply() before a successful compute()");
  if (r.rows() != size())
    throw InputError("AMG: apply() on " + std::to_string(r.rows()) + " rows, the matrix has " +
                     std::to_string(size()));
  impl_->vcycle(0, r, z);
}

PcgResult solve_block_pcg(const BlockOperator& A, const BlockOperator& M, const DenseBlock& B,
                          DenseBlock& X, const PcgOptions& options) {
  PcgResult result;
  const Index n = static_cast<Index>(B.rows()), k = static_cast<Index>(B.cols());
  auto fail = [&](const std::string& msg) {
    result.status = Status::failure("PCG: " + msg);
    return result;
  };
  if (!B.allFinite()) return fail("right-hand side is not finite");
  if (X.rows() != n || X.cols() != k) X = DenseBlock::Zero(n, k);
  if (!X.allFinite()) return fail("initial guess is not finite");
  std::vector<double> bn(k), rz(k);
  std::vector<char> active(k, 0);
  for (Index c = 0; c < k; ++c) bn[c] = B.col(c).norm();
  DenseBlock R, Z, P, AP;
  auto residual = [&] {
    A(X, AP);
    R = B - AP;
  };
  auto any_active = [&] {
    bool any = false;
    for (Index c = 0; c < k; ++c) {
      active[c] = bn[c] > 0 && R.col(c).norm() > options.tolerance * bn[c];
      if (bn[c] == 0) X.col(c).setZero(), R.col(c).setZero();
      any = any || active[c];
    }
    return any;
  };
  auto restart = [&] {
    M(R, Z);
    P = Z;
    for (Index c = 0; c < k; ++c) rz[c] = R.col(c).dot(Z.col(c));
  };
  residual();
  int it = 0;
  bool running = any_active();
  if (running) restart();
  while (running) {
    if (it >= options.max_iterations) break;
    A(P, AP);
    for (Index c = 0; c < k; ++c) {
      if (!active[c]) continue;
      const double pap = P.col(c).dot(AP.col(c));
      if (!(pap > 0) || !std::isfinite(pap)) {
        std::ostringstream m;
        m << "operator is not positive definite (pᵀAp = " << pap << " at iteration " << it
          << ", column " << c << ")";
        result.iterations = it;
        return fail(m.str());
      }
      const double alpha = rz[c] / pap;
      X.col(c) += alpha * P.col(c);
      R.col(c) -= alpha * AP.col(c);
      if (R.col(c).norm() <= options.tolerance * bn[c]) active[c] = 0;
    }
    ++it;
    if (std::none_of(active.begin(), active.end(), [](char a) { return a != 0; })) {
      // The recursive residual can drift from the true one: confirm, else go on from X.
      residual();
      running = any_active();
      if (running) restart();
      continue;
    }
    M(R, Z);
    for (Index c = 0; c < k; ++c) {
      if (!active[c]) continue;
      const double rz_new = R.col(c).dot(Z.col(c));
      if (!(rz_new >= 0) || !std::isfinite(rz_new)) {
        result.iterations = it;
        return fail("preconditioner is not positive definite (rᵀMr = " +
                    std::to_string(rz_new) + ")");
      }
      P.col(c) = Z.col(c) + (rz_new / rz[c]) * P.col(c);
      rz[c] = rz_new;
    }
  }
  result.iterations = it;
  residual();
  double worst = 0;
  for (Index c = 0; c < k; ++c)
    if (bn[c] > 0) worst = std::max(worst, R.col(c).norm() / bn[c]);
  result.relative_residual = worst;
  if (worst > options.tolerance) {
    std::ostringstream m;
    m << "did not converge: relative residual " << worst << " after " << it
      << " iterations (tolerance " << options.tolerance << ")";
    return fail(m.str());
  }
  result.status = Status::success();
  return result;
}

PcgResult solve_amg_pcg(const SparseMatrix& A, const AmgPreconditioner& amg, const DenseBlock& B,
                        DenseBlock& X, const PcgOptions& options) {
  if (A.rows() != A.cols() || A.rows() != amg.size() || B.rows() != A.rows()) {
    PcgResult r;
    r.status = Status::failure("PCG: sizes of matrix (" + std::to_string(A.rows()) +
                               "), preconditioner (" + std::to_string(amg.size()) +
                               ") and right-hand side (" + std::to_string(B.rows()) +
                               ") differ");
    return r;
  }
  return solve_block_pcg([&](const DenseBlock& x, DenseBlock& y) { symmetric_multiply(A, x, y); },
                         [&](const DenseBlock& x, DenseBlock& y) { amg.apply(x, y); }, B, X,
                         options);
}

}  // namespace brenier
