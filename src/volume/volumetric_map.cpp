// Harmonic, ACAP and scaled-rotated-Jacobian volumetric maps with Dirichlet boundary.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "brenier/volume/volumetric_map.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "brenier/core/error.h"
#include "brenier/geometry/laplacian.h"
#include "brenier/solve/multigrid.h"

namespace brenier {

std::string_view to_string(VolumeMethod method) {
  switch (method) {
    case VolumeMethod::Harmonic: return "harmonic";
    case VolumeMethod::Acap: return "acap";
    case VolumeMethod::ScaledRotation: return "es";
  }
  return "?";
}

VolumeMethod parse_volume_method(std::string_view name) {
  if (name == "harmonic") return VolumeMethod::Harmonic;
  if (name == "acap") return VolumeMethod::Acap;
  if (name == "es" || name == "scaled-rotation") return VolumeMethod::ScaledRotation;
  throw InputError("unknown volume method '" + std::string(name) + "' (harmonic, acap, es)");
}

std::string_view to_string(VolumeSolver solver) {
  switch (solver) {
    case VolumeSolver::Cholmod: return "cholmod";
    case VolumeSolver::JacobiCg: return "jacobi-cg";
    case VolumeSolver::LaplacianPcg: return "laplacian-pcg";
    case VolumeSolver::Multigrid: return "multigrid";
  }
  return "?";
}

VolumeSolver parse_volume_solver(std::string_view name) {
  if (name == "cholmod" || name == "direct") return VolumeSolver::Cholmod;
  if (name == "jacobi-cg" || name == "cg") return VolumeSolver::JacobiCg;
  if (name == "laplacian-pcg") return VolumeSolver::LaplacianPcg;
  if (name == "multigrid" || name == "amg") return VolumeSolver::Multigrid;
  throw InputError("unknown solver '" + std::string(name) +
                   "' (cholmod, jacobi-cg, laplacian-pcg, multigrid)");
}

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Hat-function gradients of one tet (rows 0..3) and its unsigned volume; false if degenerate.
bool tet_gradients(const Points3& V, const Tetrahedra& T, Index t, Eigen::Matrix<double, 4, 3>& G,
                   double& vol) {
  const Eigen::Vector3d p0 = V.row(T(t, 0)).transpose();
  Eigen::Matrix3d E;
  for (int k = 0; k < 3; ++k) E.col(k) = V.row(T(t, k + 1)).transpose() - p0;
  const double det = E.determinant();
  double lmax = 0;
  for (int a = 0; a < 4; ++a)
    for (int b = a + 1; b < 4; ++b)
      lmax = std::max(lmax, (V.row(T(t, a)) - V.row(T(t, b))).norm());
  vol = std::abs(det) / 6.0;
  if (!(vol > 1e-14 * lmax * lmax * lmax) || !std::isfinite(det)) return false;
  const Eigen::Matrix3d Ei = E.inverse();  // rows: ∇φ_1..3
  G.row(1) = Ei.row(0);
  G.row(2) = Ei.row(1);
  G.row(3) = Ei.row(2);
  G.row(0) = -(G.row(1) + G.row(2) + G.row(3));
  return true;
}

Eigen::Matrix3d jacobian(const Points3& X, const Tetrahedra& T, Index t,
                         const Eigen::Matrix<double, 4, 3>& G) {
  Eigen::Matrix3d J = Eigen::Matrix3d::Zero();
  for (int i = 0; i < 4; ++i) J += X.row(T(t, i)).transpose() * G.row(i);
  return J;
}

Eigen::Matrix3d proper_rotation(const Eigen::Matrix3d& J) {
  if (!J.allFinite()) return Eigen::Matrix3d::Identity();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(J, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d U = svd.matrixU();
  const Eigen::Matrix3d W = svd.matrixV();
  if ((U * W.transpose()).determinant() < 0) U.col(2) *= -1;
  return U * W.transpose();
}

// The 6×3 generalized Cauchy–Riemann block of a vector g (∇φ or n), weights a, b.
Eigen::Matrix<double, 6, 3> cr_block(const Eigen::RowVector3d& g, double a, double b) {
  Eigen::Matrix<double, 6, 3> D;
  D << a * g(0), -a * g(1), 0,  //
      0, a * g(1), -a * g(2),   //
      -a * g(0), 0, a * g(2),   //
      b * g(1), b * g(0), 0,    //
      b * g(2), 0, b * g(0),    //
      0, b * g(2), b * g(1);
  return D;
}

void check_omega(double omega) {
  if (!(omega > 0 && omega < 1)) throw InputError("ACAP: omega must lie in (0, 1)");
}

// Interior/boundary split of vertices.
struct Partition {
  std::vector<Index> slot;  // vertex -> interior index or boundary index
  std::vector<char> fixed;
  Index ni = 0, nb = 0;
};

Partition make_partition(const TetMesh& mesh, const BoundaryMap& b) {
  const Index n = mesh.num_vertices();
  if (static_cast<Index>(b.positions.rows()) != static_cast<Index>(b.vertices.size()))
    throw InputError("volume map: boundary map has " + std::to_string(b.vertices.size()) +
                     " vertices but " + std::to_string(b.positions.rows()) + " positions");
  if (!b.positions.allFinite()) throw InputError("volume map: non-finite boundary position");
  Partition p;
  p.fixed.assign(n, 0);
  p.slot.assign(n, -1);
  for (std::size_t k = 0; k < b.vertices.size(); ++k) {
    const Index v = b.vertices[k];
    if (v < 0 || v >= n)
      throw InputError("volume map: boundary vertex " + std::to_string(v) + " out of range");
    if (p.fixed[v]) throw InputError("volume map: boundary vertex " + std::to_string(v) + " twice");
    p.fixed[v] = 1;
    p.slot[v] = static_cast<Index>(k);
  }
  p.nb = static_cast<Index>(b.vertices.size());
  for (Index v = 0; v < n; ++v)
    if (!p.fixed[v]) p.slot[v] = p.ni++;
  return p;
}

// Solves A X = B column by column (CG, warm start X) or by one factorization.
void solve_spd(const SparseMatrix& A, const Eigen::MatrixXd& B, Eigen::MatrixXd& X,
               const VolumeMapOptions& o, SolveFigures& fig, const char* what,
               SpdSolver* factor_out = nullptr) {
  const auto t0 = Clock::now();
  fig.unknowns = static_cast<Index>(A.rows());
  fig.nonzeros = A.nonZeros();
  if (A.rows() == 0) {
    X.resize(0, B.cols());
    return;
  }
  if (o.solver == VolumeSolver::Cholmod) {
    SpdSolver local;
    SpdSolver& s = factor_out ? *factor_out : local;
    Status st = s.compute(A);
    if (!st.ok) throw NumericalError(std::string(what) + ": factorization failed: " + st.message);
    st = s.solve(B, X);
    if (!st.ok) throw NumericalError(std::string(what) + ": solve failed: " + st.message);
    fig.iterations = 0;
  } else {
    if (X.rows() != B.rows() || X.cols() != B.cols()) X = Eigen::MatrixXd::Zero(B.rows(), B.cols());
    fig.iterations = 0;
    for (int c = 0; c < B.cols(); ++c) {
      VectorXd x = X.col(c);
      const PcgResult r = solve_jacobi_pcg(A, B.col(c), x, o.pcg);
      fig.iterations += r.iterations;
      if (!r.status.ok)
        throw NumericalError(std::string(what) + ": Jacobi-CG: " + r.status.message);
      X.col(c) = x;
    }
  }
  fig.solve_seconds = since(t0);
  double res = 0;
  for (int c = 0; c < B.cols(); ++c) {
    const double nb = B.col(c).norm();
    if (nb > 0) res = std::max(res, (A * X.col(c) - B.col(c)).norm() / nb);
  }
  fig.relative_residual = res;
}

template <class F>
void for_range(Index n, Index grain, F&& f) {
  if (n <= grain) {
    f(Index{0}, n);
    return;
  }
  tbb::parallel_for(tbb::blocked_range<Index>(0, n, grain),
                    [&](const tbb::blocked_range<Index>& r) { f(r.begin(), r.end()); });
}

// Hat-function gradients and volumes of every source tet, computed once (in parallel).
struct TetGeometry {
  std::vector<Eigen::Matrix<double, 4, 3>> G;
  std::vector<double> vol;
  std::vector<char> ok;  // false: degenerate, left out everywhere
};

TetGeometry tet_geometry(const Points3& V, const Tetrahedra& T) {
  const Index k = static_cast<Index>(T.rows());
  TetGeometry g;
  g.G.resize(k);
  g.vol.resize(k);
  g.ok.resize(k);
  for_range(k, 4096, [&](Index b, Index e) {
    for (Index t = b; t < e; ++t) g.ok[t] = tet_gradients(V, T, t, g.G[t], g.vol[t]);
  });
  return g;
}

// The interior vertex graph, shared by L_II and K_II: for each interior slot i the sorted
// interior slots of its tet neighbours (i included) col[start[i] .. start[i+1]); the tets
// around it as 4·t + (its local index) in vt[vt_start[i] ..); and for each tet and local
// pair (a, b) the index in col of (row a, column b), −1 when either vertex is fixed.
struct InteriorPattern {
  std::vector<int> start, vt_start, vt, pos;
  std::vector<Index> col;
  Index degree(Index i) const { return start[i + 1] - start[i]; }
};

InteriorPattern interior_pattern(const TetMesh& mesh, const Partition& p) {
  const Index k = mesh.num_tets(), ni = p.ni;
  const Tetrahedra& T = mesh.T;
  InteriorPattern pat;
  pat.vt_start.assign(ni + 1, 0);
  for (Index t = 0; t < k; ++t)
    for (int a = 0; a < 4; ++a)
      if (!p.fixed[T(t, a)]) ++pat.vt_start[p.slot[T(t, a)] + 1];
  for (Index i = 0; i < ni; ++i) pat.vt_start[i + 1] += pat.vt_start[i];
  pat.vt.resize(pat.vt_start[ni]);
  {
    std::vector<int> fill(pat.vt_start.begin(), pat.vt_start.end() - 1);
    for (Index t = 0; t < k; ++t)
      for (int a = 0; a < 4; ++a)
        if (!p.fixed[T(t, a)]) pat.vt[fill[p.slot[T(t, a)]]++] = 4 * t + a;
  }
  auto row = [&](Index i, std::vector<Index>& buf) {
    buf.clear();
    for (int q = pat.vt_start[i]; q < pat.vt_start[i + 1]; ++q) {
      const Index t = pat.vt[q] / 4;
      for (int b = 0; b < 4; ++b)
        if (!p.fixed[T(t, b)]) buf.push_back(p.slot[T(t, b)]);
    }
    std::sort(buf.begin(), buf.end());
    buf.erase(std::unique(buf.begin(), buf.end()), buf.end());
  };
  tbb::enumerable_thread_specific<std::vector<Index>> scratch;
  pat.start.assign(ni + 1, 0);
  for_range(ni, 1024, [&](Index b, Index e) {
    auto& buf = scratch.local();
    for (Index i = b; i < e; ++i) {
      row(i, buf);
      pat.start[i + 1] = static_cast<int>(buf.size());
    }
  });
  for (Index i = 0; i < ni; ++i) pat.start[i + 1] += pat.start[i];
  pat.col.resize(pat.start[ni]);
  for_range(ni, 1024, [&](Index b, Index e) {
    auto& buf = scratch.local();
    for (Index i = b; i < e; ++i) {
      row(i, buf);
      std::copy(buf.begin(), buf.end(), pat.col.begin() + pat.start[i]);
    }
  });
  pat.pos.assign(16 * static_cast<std::size_t>(k), -1);
  for_range(k, 4096, [&](Index b, Index e) {
    for (Index t = b; t < e; ++t)
      for (int a = 0; a < 4; ++a) {
        if (p.fixed[T(t, a)]) continue;
        const Index i = p.slot[T(t, a)];
        const auto first = pat.col.begin() + pat.start[i], last = pat.col.begin() + pat.start[i + 1];
        for (int c = 0; c < 4; ++c)
          if (!p.fixed[T(t, c)])
            pat.pos[16 * t + 4 * a + c] =
                static_cast<int>(std::lower_bound(first, last, p.slot[T(t, c)]) - pat.col.begin());
      }
  });
  return pat;
}

// L_II (the cotan Laplacian Σ_t V_t ∇φ_a·∇φ_b restricted to the interior) and
// rhs = −L_IB X_B, gathered per interior vertex in parallel (column i of the symmetric
// L_II is its row i).
void assemble_laplacian_interior(const TetMesh& mesh, const Partition& p, const TetGeometry& g,
                                 const InteriorPattern& pat, const Points3& Xb, SparseMatrix& Lii,
                                 Eigen::MatrixXd& rhs) {
  const Index ni = p.ni;
  Lii.resize(ni, ni);
  Lii.resizeNonZeros(static_cast<Index>(pat.col.size()));
  std::copy(pat.start.begin(), pat.start.end(), Lii.outerIndexPtr());
  std::copy(pat.col.begin(), pat.col.end(), Lii.innerIndexPtr());
  double* values = Lii.valuePtr();
  std::fill(values, values + pat.col.size(), 0.0);
  rhs = Eigen::MatrixXd::Zero(ni, 3);
  for_range(ni, 1024, [&](Index b, Index e) {
    for (Index i = b; i < e; ++i)
      for (int q = pat.vt_start[i]; q < pat.vt_start[i + 1]; ++q) {
        const Index t = pat.vt[q] / 4;
        const int a = pat.vt[q] % 4;
        if (!g.ok[t]) continue;
        for (int c = 0; c < 4; ++c) {
          const double w = g.vol[t] * g.G[t].row(a).dot(g.G[t].row(c));
          const int at = pat.pos[16 * t + 4 * a + c];
          if (at >= 0)
            values[at] += w;
          else
            rhs.row(i) -= w * Xb.row(p.slot[mesh.T(t, c)]);
        }
      }
  });
}

// Interior ACAP system K_II (3×3 blocks, vertex-major) and rhs = −K_IB f_B, gathered per
// interior vertex in parallel into the block pattern of InteriorPattern (column 3j + c holds,
// for each neighbour k of j in order, the rows 3k, 3k + 1, 3k + 2). The block of tet t for
// its vertices a, b, with g = ∇φ_a, h = ∇φ_b, α = 2ω, β = 2(1 − ω), is
//   K_ab = V_t R (D(g)ᵀD(h)) Rᵀ,  D(g)ᵀD(h) = (3α − 2β) diag(g∘h) − α g hᵀ + β h gᵀ + β (g·h) I
// (the 6×3 Cauchy–Riemann blocks multiplied out), so R diag(g∘h) Rᵀ = Σ_k g_k h_k r_k r_kᵀ with
// r_k the columns of R.
void assemble_acap_interior(const TetMesh& mesh, const Partition& p, const TetGeometry& g,
                            const InteriorPattern& pat, const std::vector<Eigen::Matrix3d>& R,
                            double omega, const Points3& boundary_positions, SparseMatrix& Kii,
                            VectorXd& rhs) {
  const Index ni = p.ni;
  const long long nnz = 9LL * pat.start[ni];
  // Written straight into Kii's compressed arrays (no triplets, no copy).
  Kii.resize(3 * ni, 3 * ni);
  Kii.resizeNonZeros(static_cast<Index>(nnz));
  int* outer = Kii.outerIndexPtr();
  int* inner = Kii.innerIndexPtr();
  double* values = Kii.valuePtr();
  for_range(ni, 1024, [&](Index b, Index e) {
    for (Index j = b; j < e; ++j) {
      const Index deg = pat.degree(j);
      for (int c = 0; c < 3; ++c) {
        const long long col0 = 9LL * pat.start[j] + 3LL * c * deg;
        outer[3 * j + c] = static_cast<int>(col0);
        for (Index k = 0; k < deg; ++k)
          for (int a = 0; a < 3; ++a) {
            inner[col0 + 3 * k + a] = 3 * pat.col[pat.start[j] + k] + a;
            values[col0 + 3 * k + a] = 0;
          }
      }
    }
  });
  outer[3 * ni] = static_cast<int>(nnz);
  rhs = VectorXd::Zero(3 * ni);
  const double al = 2 * omega, be = 2 * (1 - omega), dw = 3 * al - 2 * be;
  for_range(ni, 512, [&](Index b, Index e) {
    for (Index j = b; j < e; ++j) {
      const Index deg = pat.degree(j);
      for (int q = pat.vt_start[j]; q < pat.vt_start[j + 1]; ++q) {
        const Index t = pat.vt[q] / 4;
        const int bj = pat.vt[q] % 4;  // j is vertex bj of t: fill column j, rows of each a
        if (!g.ok[t]) continue;
        const Eigen::Matrix3d& Rt = R[t];
        const Eigen::Matrix<double, 4, 3>& G = g.G[t];
        const double vol = g.vol[t];
        const Eigen::Vector3d h = G.row(bj).transpose(), hh = Rt * h;
        Eigen::Matrix3d Q[3];
        for (int k = 0; k < 3; ++k) Q[k] = Rt.col(k) * Rt.col(k).transpose();
        for (int a = 0; a < 4; ++a) {
          const Eigen::Vector3d gv = G.row(a).transpose(), gg = Rt * gv;
          // K_ab (rows: vertex a, columns: vertex bj).
          Eigen::Matrix3d Kab = (be * gv.dot(h)) * Eigen::Matrix3d::Identity() -
                                al * gg * hh.transpose() + be * hh * gg.transpose();
          for (int k = 0; k < 3; ++k) Kab += (dw * gv(k) * h(k)) * Q[k];
          Kab *= vol;
          const int at = pat.pos[16 * t + 4 * bj + a];  // index of a's slot in j's list
          if (at >= 0) {
            const long long k = at - pat.start[j];
            for (int c = 0; c < 3; ++c) {
              double* dst = values + 9LL * pat.start[j] + 3LL * c * deg + 3 * k;
              for (int r = 0; r < 3; ++r) dst[r] += Kab(r, c);
            }
          } else {  // a fixed: rhs_j −= K_ba f_a = K_abᵀ f_a
            rhs.segment<3>(3 * j) -=
                Kab.transpose() * boundary_positions.row(p.slot[mesh.T(t, a)]).transpose();
          }
        }
      }
    }
  });
}

// Per-tet rotations of the Jacobians of X (identity for degenerate tets), in parallel.
std::vector<Eigen::Matrix3d> rotations_of(const TetGeometry& g, const Tetrahedra& T,
                                          const Points3& X) {
  std::vector<Eigen::Matrix3d> R(T.rows());
  for_range(static_cast<Index>(T.rows()), 2048, [&](Index b, Index e) {
    for (Index t = b; t < e; ++t)
      R[t] = g.ok[t] ? proper_rotation(jacobian(X, T, t, g.G[t])) : Eigen::Matrix3d::Identity();
  });
  return R;
}

// Σ_t V_t |C(R_tᵀ J_t)|², summed per block of tets in parallel, blocks added in order.
double acap_energy_of(const TetGeometry& g, const Tetrahedra& T,
                      const std::vector<Eigen::Matrix3d>& rotations, double omega,
                      const Points3& image) {
  const double al = 2 * omega, be = 2 * (1 - omega);
  const Index k = static_cast<Index>(T.rows()), block = 8192;
  std::vector<double> part((k + block - 1) / block, 0.0);
  for_range(static_cast<Index>(part.size()), 1, [&](Index b, Index e) {
    for (Index q = b; q < e; ++q) {
      double sum = 0;
      for (Index t = q * block; t < std::min(k, (q + 1) * block); ++t) {
        if (!g.ok[t]) continue;
        const Eigen::Matrix3d Jp = rotations[t].transpose() * jacobian(image, T, t, g.G[t]);
        const double s1 = Jp(0, 0) - Jp(1, 1), s2 = Jp(1, 1) - Jp(2, 2), s3 = Jp(2, 2) - Jp(0, 0);
        const double o1 = Jp(0, 1) + Jp(1, 0), o2 = Jp(0, 2) + Jp(2, 0), o3 = Jp(1, 2) + Jp(2, 1);
        sum += g.vol[t] * (al * (s1 * s1 + s2 * s2 + s3 * s3) + be * (o1 * o1 + o2 * o2 + o3 * o3));
      }
      part[q] = sum;
    }
  });
  double e = 0;
  for (double x : part) e += x;
  return e;
}

// Harmonic map; also returns L_II's factorization (when CHOLMOD) and the split Laplacian.
struct HarmonicState {
  SparseMatrix Lii;
  Eigen::MatrixXd rhs;  // −L_IB X_B
  SpdSolver factor;
  bool factored = false;
  AmgPreconditioner amg;  // of L_II (solver Multigrid)
};

Points3 harmonic_impl(const TetMesh& mesh, const BoundaryMap& b, const Partition& p,
                      const TetGeometry& geometry, const InteriorPattern& pattern,
                      const VolumeMapOptions& o, SolveFigures& fig, HarmonicState& hs) {
  const auto t0 = Clock::now();
  assemble_laplacian_interior(mesh, p, geometry, pattern, b.positions, hs.Lii, hs.rhs);
  const Eigen::MatrixXd& rhs = hs.rhs;
  fig.assemble_seconds = since(t0);
  Eigen::MatrixXd Xi;
  if (o.solver == VolumeSolver::Multigrid) {
    const auto ts = Clock::now();
    fig.unknowns = static_cast<Index>(hs.Lii.rows());
    fig.nonzeros = hs.Lii.nonZeros();
    Xi.setZero(p.ni, 3);
    if (p.ni > 0) {
      const Status st = hs.amg.compute(hs.Lii);
      if (!st.ok) throw NumericalError("harmonic map: " + st.message);
      DenseBlock X;
      const PcgResult r =
          solve_amg_pcg(hs.Lii, hs.amg, rhs, X, {o.harmonic_tolerance, o.pcg.max_iterations});
      if (!r.status.ok) throw NumericalError("harmonic map: AMG-preconditioned CG: " + r.status.message);
      fig.iterations = r.iterations;
      fig.relative_residual = r.relative_residual;
      Xi = X;
    }
    fig.solve_seconds = since(ts);
  } else {
    VolumeMapOptions oh = o;
    if (oh.solver == VolumeSolver::LaplacianPcg) oh.solver = VolumeSolver::Cholmod;
    solve_spd(hs.Lii, rhs, Xi, oh, fig, "harmonic map",
              oh.solver == VolumeSolver::Cholmod ? &hs.factor : nullptr);
    hs.factored = oh.solver == VolumeSolver::Cholmod;
  }
  Points3 X(mesh.num_vertices(), 3);
  for (Index v = 0; v < mesh.num_vertices(); ++v)
    X.row(v) = p.fixed[v] ? Eigen::RowVector3d(b.positions.row(p.slot[v]))
                          : Eigen::RowVector3d(Xi.row(p.slot[v]));
  return X;
}

// CG on A x = b preconditioned by (L_II ⊗ I₃)⁻¹ through the harmonic factor.
void laplacian_pcg(const SparseMatrix& A, const VectorXd& b, VectorXd& x, const SpdSolver& factor,
                   const PcgOptions& opt, SolveFigures& fig) {
  const auto t0 = Clock::now();
  const Index ni = static_cast<Index>(A.rows() / 3);
  using RowMat = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
  Eigen::MatrixXd zc;
  auto precondition = [&](const VectorXd& r, VectorXd& z) {
    const Eigen::MatrixXd rc = Eigen::Map<const RowMat>(r.data(), ni, 3);
    const Status st = factor.solve(rc, zc);
    if (!st.ok) throw NumericalError("ACAP map: preconditioner solve failed: " + st.message);
    z.resize(r.size());
    Eigen::Map<RowMat>(z.data(), ni, 3) = zc;
  };
  const double nb = b.norm();
  fig.iterations = 0;
  if (nb == 0) {
    x.setZero();
  } else {
    VectorXd r = b - A * x, z, p, Ap;
    if (r.norm() > opt.tolerance * nb) {
      precondition(r, z);
      p = z;
      double rz = r.dot(z);
      for (;;) {
        Ap = A * p;
        const double pAp = p.dot(Ap);
        if (!(pAp > 0)) throw NumericalError("ACAP map: pᵀKp ≤ 0 in CG (matrix not SPD)");
        const double alpha = rz / pAp;
        x += alpha * p;
        r -= alpha * Ap;
        ++fig.iterations;
        if (r.norm() <= opt.tolerance * nb) break;
        if (fig.iterations >= opt.max_iterations)
          throw NumericalError("ACAP map: Laplacian-preconditioned CG did not reach " +
                               std::to_string(opt.tolerance) + " in " +
                               std::to_string(opt.max_iterations) + " iterations");
        precondition(r, z);
        const double rz_new = r.dot(z);
        p = z + (rz_new / rz) * p;
        rz = rz_new;
      }
    }
  }
  fig.solve_seconds = since(t0);
  fig.relative_residual = nb > 0 ? (A * x - b).norm() / nb : 0;
}

void check_mesh(const TetMesh& mesh) {
  validate(mesh, "volume map input");
  if (mesh.num_tets() == 0) throw InputError("volume map: no tets");
}

}  // namespace

std::vector<Eigen::Matrix3d> jacobian_rotations(const Points3& V, const Tetrahedra& T,
                                                const Points3& image) {
  return rotations_of(tet_geometry(V, T), T, image);
}

SparseMatrix acap_operator(const Points3& V, const Tetrahedra& T,
                           const std::vector<Eigen::Matrix3d>& rotations, double omega) {
  check_omega(omega);
  if (rotations.size() != static_cast<std::size_t>(T.rows()))
    throw InputError("acap_operator: one rotation per tet expected");
  const double a = std::sqrt(2 * omega), b = std::sqrt(2 * (1 - omega));
  const Index n = static_cast<Index>(V.rows());
  std::vector<Triplet> trip;
  trip.reserve(static_cast<std::size_t>(T.rows()) * 144);
  Eigen::Matrix<double, 4, 3> G;
  double vol;
  Eigen::Matrix<double, 6, 12> B;
  for (Index t = 0; t < T.rows(); ++t) {
    if (!tet_gradients(V, T, t, G, vol)) continue;
    const Eigen::Matrix3d& R = rotations[t];
    for (int i = 0; i < 4; ++i) B.block<6, 3>(0, 3 * i) = cr_block(G.row(i), a, b) * R.transpose();
    const Eigen::Matrix<double, 12, 12> M = vol * (B.transpose() * B);
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j)
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c)
            trip.emplace_back(3 * T(t, i) + r, 3 * T(t, j) + c, M(3 * i + r, 3 * j + c));
  }
  SparseMatrix K(3 * n, 3 * n);
  K.setFromTriplets(trip.begin(), trip.end());
  return K;
}

double acap_energy(const Points3& V, const Tetrahedra& T,
                   const std::vector<Eigen::Matrix3d>& rotations, double omega,
                   const Points3& image) {
  check_omega(omega);
  return acap_energy_of(tet_geometry(V, T), T, rotations, omega, image);
}

namespace {

double signed_det(const Points3& X, const Tetrahedra& T, Index t) {
  const Eigen::RowVector3d p0 = X.row(T(t, 0));
  Eigen::Matrix3d E;
  for (int k = 0; k < 3; ++k) E.col(k) = (X.row(T(t, k + 1)) - p0).transpose();
  return E.determinant();
}

}  // namespace

Points3 blend_out_new_inversions(const Points3& V, const Tetrahedra& T, const Points3& reference,
                                 const Points3& target, InversionGuardFigures* figures,
                                 int untangle_passes) {
  const auto t0 = Clock::now();
  const Index n = static_cast<Index>(V.rows()), k = static_cast<Index>(T.rows());
  if (reference.rows() != n || target.rows() != n)
    throw InputError("blend_out_new_inversions: sizes differ");
  InversionGuardFigures fig;
  // Orientation of each tet in the source (either orientation is allowed) and whether the
  // reference keeps it; only tets the reference keeps positive are guarded.
  std::vector<double> orient(k);
  std::vector<char> guarded(k);
  for (Index t = 0; t < k; ++t) {
    orient[t] = signed_det(V, T, t) < 0 ? -1.0 : 1.0;
    guarded[t] = orient[t] * signed_det(reference, T, t) > 0;
  }
  auto folded = [&](const Points3& X, Index t) {
    return guarded[t] && !(orient[t] * signed_det(X, T, t) > 0);
  };
  for (Index t = 0; t < k; ++t) fig.new_inverted_tets += folded(target, t);
  Points3 X = target;
  if (fig.new_inverted_tets > 0) {
    std::vector<std::vector<Index>> vt(n);  // vertex → tets
    for (Index t = 0; t < k; ++t)
      for (int a = 0; a < 4; ++a) vt[T(t, a)].push_back(t);
    // 1. Local untangling (smart Laplacian): each free vertex of a folded tet moves to the
    // best of its neighbours' centroid and two points toward it when that lowers the number
    // of folded tets around it, or keeps it and raises their smallest oriented volume.
    auto score = [&](Index v, std::pair<Index, double>& out) {
      Index folds = 0;
      double worst = std::numeric_limits<double>::infinity();
      for (Index t : vt[v]) {
        if (!guarded[t]) continue;
        const double d = orient[t] * signed_det(X, T, t);
        folds += !(d > 0);
        worst = std::min(worst, d);
      }
      out = {folds, worst};
    };
    auto better = [](const std::pair<Index, double>& a, const std::pair<Index, double>& b) {
      return a.first < b.first || (a.first == b.first && a.second > b.second);
    };
    for (int pass = 0; pass < untangle_passes; ++pass) {
      std::vector<Index> verts;
      for (Index t = 0; t < k; ++t)
        if (folded(X, t))
          for (int a = 0; a < 4; ++a)
            if (target.row(T(t, a)) != reference.row(T(t, a))) verts.push_back(T(t, a));
      if (verts.empty()) break;
      std::sort(verts.begin(), verts.end());
      verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
      ++fig.untangle_passes;
      for (Index v : verts) {
        Eigen::RowVector3d c = Eigen::RowVector3d::Zero();
        Index cnt = 0;
        for (Index t : vt[v])
          for (int a = 0; a < 4; ++a)
            if (T(t, a) != v) {
              c += X.row(T(t, a));
              ++cnt;
            }
        c /= static_cast<double>(cnt);
        const Eigen::RowVector3d x0 = X.row(v);
        std::pair<Index, double> best, trial;
        score(v, best);
        Eigen::RowVector3d best_x = x0;
        for (double step : {1.0, 0.5, 0.25}) {
          X.row(v) = x0 + step * (c - x0);
          score(v, trial);
          if (better(trial, best)) {
            best = trial;
            best_x = X.row(v);
          }
        }
        X.row(v) = best_x;
      }
    }
    for (Index t = 0; t < k; ++t) fig.after_untangling += folded(X, t);
    // 2. Blend toward the reference where folds are left.
    const Points3 untangled = X;
    std::vector<double> lambda(n, 1.0);
    std::vector<char> mark(n, 0);
    std::vector<Index> bad;
    for (Index t = 0; t < k; ++t)
      if (folded(X, t)) bad.push_back(t);
    while (!bad.empty()) {
      ++fig.rounds;
      std::vector<Index> touched;
      for (Index t : bad)
        for (int a = 0; a < 4; ++a) {
          const Index v = T(t, a);
          for (Index s : vt[v])  // v and its neighbours
            for (int b = 0; b < 4; ++b) {
              const Index w = T(s, b);
              if (!mark[w]) {
                mark[w] = 1;
                touched.push_back(w);
              }
            }
        }
      for (Index v : touched) {
        mark[v] = 0;
        lambda[v] = lambda[v] < 1.0 / 64 ? 0.0 : 0.5 * lambda[v];
        X.row(v) = reference.row(v) + lambda[v] * (untangled.row(v) - reference.row(v));
      }
      // Only tets around moved vertices can change.
      std::vector<Index> next;
      for (Index v : touched)
        for (Index s : vt[v])
          if (folded(X, s)) next.push_back(s);
      std::sort(next.begin(), next.end());
      next.erase(std::unique(next.begin(), next.end()), next.end());
      bad.swap(next);
    }
    for (Index v = 0; v < n; ++v) {
      if (target.row(v) == reference.row(v)) continue;
      fig.untangled_vertices += untangled.row(v) != target.row(v);
      fig.blended_vertices += lambda[v] < 1.0;
      fig.reverted_vertices += lambda[v] == 0.0;
    }
  }
  fig.seconds = since(t0);
  if (figures) *figures = fig;
  return X;
}

namespace {

// e_angle and e_volume of one tet as volume_map_metrics measures them (image scaled by s),
// and whether the image keeps the source orientation (det J > 0). σ1, σ2 from the
// eigenvalues of JᵀJ, σ3 = |det J| / (σ1σ2) (accurate for nearly flat tets); +∞ for a
// degenerate image.
struct TetDistortion {
  double angle = 0, volume = 0;
  double det = 0;  ///< |det J| of the scaled image
  bool positive = true;
};

TetDistortion tet_distortion(const Points3& X, const Tetrahedra& T, Index t,
                             const Eigen::Matrix<double, 4, 3>& G, double s) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const Eigen::Matrix3d J = s * jacobian(X, T, t, G);
  const double det = J.determinant();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(J.transpose() * J, Eigen::EigenvaluesOnly);
  const double s1 = std::sqrt(std::max(0.0, es.eigenvalues()(2)));
  const double s2 = std::sqrt(std::max(0.0, es.eigenvalues()(1)));
  const double ad = std::abs(det);
  const double s3 = s1 * s2 > 0 ? std::min(s2, ad / (s1 * s2)) : 0.0;
  if (!(s3 > 0) || !std::isfinite(s1)) return {kInf, kInf, ad, det > 0};
  return {s3 / s1 + s1 / s3, ad + 1 / ad, ad, det > 0};
}

// The metrics' volume normalization: (Σ V_t / Σ |v_t|)^{1/3}.
double volume_scale(const Points3& V, const Tetrahedra& T, const Points3& X) {
  double sv = 0, sx = 0;
  for (Index t = 0; t < T.rows(); ++t) {
    sv += std::abs(signed_det(V, T, t));
    sx += std::abs(signed_det(X, T, t));
  }
  return sx > 0 ? std::cbrt(sv / sx) : 1.0;
}

}  // namespace

Points3 polish_against_reference(const Points3& V, const Tetrahedra& T, const Points3& reference,
                                 const Points3& target, const std::vector<Index>& fixed_vertices,
                                 DistortionPolishFigures* figures, int passes, double level,
                                 const std::vector<Index>& seed_vertices, double degenerate_ratio) {
  const auto t0 = Clock::now();
  const Index n = static_cast<Index>(V.rows()), k = static_cast<Index>(T.rows());
  if (reference.rows() != n || target.rows() != n)
    throw InputError("polish_against_reference: sizes differ");
  DistortionPolishFigures fig;
  Points3 X = target;
  std::vector<char> fixed(n, 0);
  for (Index v : fixed_vertices) {
    if (v < 0 || v >= n) throw InputError("polish_against_reference: vertex out of range");
    fixed[v] = 1;
  }
  std::vector<char> seed(n, 0);
  for (Index v : seed_vertices) {
    if (v < 0 || v >= n) throw InputError("polish_against_reference: vertex out of range");
    seed[v] = 1;
  }
  // Vertex → tets (CSR).
  std::vector<Index> vt_start(n + 1, 0), vt(4 * static_cast<std::size_t>(k));
  for (Index t = 0; t < k; ++t)
    for (int a = 0; a < 4; ++a) ++vt_start[T(t, a) + 1];
  for (Index v = 0; v < n; ++v) vt_start[v + 1] += vt_start[v];
  {
    std::vector<Index> fill(vt_start.begin(), vt_start.end() - 1);
    for (Index t = 0; t < k; ++t)
      for (int a = 0; a < 4; ++a) vt[fill[T(t, a)]++] = t;
  }
  const double sx = volume_scale(V, T, X), sr = volume_scale(V, T, reference);
  // The metrics leave out image tets with |v_t| ≤ degenerate_ratio · mean |v|; so does the
  // polish, and it never adds one (un-degenerating a tet adds its value to the sums).
  double mean_abs = 0;
  for (Index t = 0; t < k; ++t) mean_abs += std::abs(signed_det(X, T, t)) / 6;
  const double min_volume = k > 0 ? degenerate_ratio * mean_abs / static_cast<double>(k) : 0;
  const double sx3 = sx * sx * sx;
  // Start: the free vertices of every tet the target measures worse than the reference, with
  // a value above `level` or a seed vertex.
  std::vector<char> mark(n, 0);
  std::vector<Index> todo;
  const TetGeometry geo = tet_geometry(V, T);  // once: the passes revisit the same tets
  for (Index t = 0; t < k; ++t) {
    if (!geo.ok[t]) continue;
    const TetDistortion dx = tet_distortion(X, T, t, geo.G[t], sx);
    const TetDistortion dr = tet_distortion(reference, T, t, geo.G[t], sr);
    if (!(dx.angle > dr.angle || dx.volume > dr.volume)) continue;
    if (!(dx.angle > level || dx.volume > level) &&
        !(seed[T(t, 0)] || seed[T(t, 1)] || seed[T(t, 2)] || seed[T(t, 3)]))
      continue;
    ++fig.worse_tets;
    for (int a = 0; a < 4; ++a) {
      const Index v = T(t, a);
      if (!fixed[v] && !mark[v]) {
        mark[v] = 1;
        todo.push_back(v);
      }
    }
  }
  fig.candidate_vertices = static_cast<Index>(todo.size());
  std::vector<char> moved_ever(n, 0);
  std::vector<Index> tets;
  for (int pass = 0; pass < passes && !todo.empty(); ++pass) {
    ++fig.passes;
    std::sort(todo.begin(), todo.end());
    for (Index v : todo) mark[v] = 0;
    std::vector<Index> next;
    for (Index v : todo) {
      tets.clear();
      for (Index q = vt_start[v]; q < vt_start[v + 1]; ++q)
        if (geo.ok[vt[q]]) tets.push_back(vt[q]);
      if (tets.empty()) continue;
      struct Local {
        double angle = 0, volume = 0;
        double inverted_volume = 0;  // Σ |v_t| over the inverted tets (up to s³)
        Index inverted = 0, degenerate = 0;
      };
      auto eval = [&](const Eigen::RowVector3d& y) {
        X.row(v) = y;
        Local l;
        for (const Index t : tets) {
          const double vt_vol = geo.vol[t];
          const TetDistortion d = tet_distortion(X, T, t, geo.G[t], sx);
          if (!(vt_vol * d.det / sx3 > min_volume)) {
            ++l.degenerate;
            continue;
          }
          l.angle += vt_vol * d.angle;
          l.volume += vt_vol * d.volume;
          if (!d.positive) {
            ++l.inverted;
            l.inverted_volume += vt_vol * d.det;
          }
        }
        return l;
      };
      const Eigen::RowVector3d x0 = X.row(v), h = reference.row(v);
      Eigen::RowVector3d c = Eigen::RowVector3d::Zero();
      Index cnt = 0;
      for (Index t : tets)
        for (int a = 0; a < 4; ++a)
          if (T(t, a) != v) {
            c += X.row(T(t, a));
            ++cnt;
          }
      c /= static_cast<double>(cnt);
      const Local cur = eval(x0);
      Local best = cur;
      Eigen::RowVector3d best_x = x0;
      const std::array<Eigen::RowVector3d, 8> trial = {
          h,  h + 0.25 * (x0 - h), h + 0.5 * (x0 - h), h + 0.75 * (x0 - h),
          c, x0 + 0.5 * (c - x0), x0 + 0.25 * (c - x0), x0 + 0.1 * (c - x0)};
      for (const Eigen::RowVector3d& y : trial) {
        if (y == x0) continue;
        const Local l = eval(y);
        // Pareto: neither local sum grows, no tet around v is newly inverted, and inverted
        // tets do not grow (measured by |det|, a more inverted tet would look better, and
        // it would raise the total image volume Σ|v_t|, so lower the metrics' scale).
        if (l.inverted > cur.inverted || l.degenerate > cur.degenerate ||
            !(l.inverted_volume <= cur.inverted_volume) ||
            !(l.angle <= cur.angle) || !(l.volume <= cur.volume))
          continue;
        if (l.angle + l.volume < best.angle + best.volume) {
          best = l;
          best_x = y;
        }
      }
      X.row(v) = best_x;
      if (best_x == x0 || !(best.angle + best.volume < (1 - 1e-12) * (cur.angle + cur.volume))) {
        X.row(v) = x0;
        continue;
      }
      ++fig.moves;
      moved_ever[v] = 1;
      for (Index t : tets)  // v and its neighbours are looked at again
        for (int a = 0; a < 4; ++a) {
          const Index w = T(t, a);
          if (!fixed[w] && !mark[w]) {
            mark[w] = 1;
            next.push_back(w);
          }
        }
    }
    todo.swap(next);
  }
  for (Index v = 0; v < n; ++v) fig.moved_vertices += moved_ever[v];
  fig.seconds = since(t0);
  if (figures) *figures = fig;
  return X;
}

Tetrahedra positively_oriented(const Points3& V, const Tetrahedra& T, Index* flipped) {
  Tetrahedra out = T;
  Index f = 0;
  for (Index t = 0; t < T.rows(); ++t) {
    Eigen::Matrix3d E;
    for (int k = 0; k < 3; ++k) E.col(k) = (V.row(T(t, k + 1)) - V.row(T(t, 0))).transpose();
    if (E.determinant() < 0) {
      std::swap(out(t, 2), out(t, 3));
      ++f;
    }
  }
  if (flipped) *flipped = f;
  return out;
}

VolumeMapResult harmonic_volume_map(const TetMesh& mesh, const BoundaryMap& boundary,
                                    const VolumeMapOptions& options) {
  VolumeMapOptions o = options;
  o.method = VolumeMethod::Harmonic;
  return volume_map(mesh, boundary, o);
}

VolumeMapResult volume_map(const TetMesh& mesh, const BoundaryMap& boundary,
                           const VolumeMapOptions& o) {
  const auto t0 = Clock::now();
  check_mesh(mesh);
  if (o.method == VolumeMethod::Acap) check_omega(o.omega);
  const Partition p = make_partition(mesh, boundary);
  VolumeMapResult r;
  r.method = o.method;
  r.solver = o.solver;
  r.omega = o.omega;
  HarmonicState hs;
  const auto tg = Clock::now();
  const TetGeometry geometry = tet_geometry(mesh.V, mesh.T);
  const InteriorPattern pattern = interior_pattern(mesh, p);
  const double setup_seconds = since(tg);
  r.harmonic_image = harmonic_impl(mesh, boundary, p, geometry, pattern, o, r.harmonic, hs);
  r.harmonic.assemble_seconds += setup_seconds;  // the geometry and pattern both maps share
  r.harmonic_seconds = r.harmonic.assemble_seconds + r.harmonic.solve_seconds;
  r.image = r.harmonic_image;
  const Index n = mesh.num_vertices();

  if (o.method == VolumeMethod::Acap) {
    for (int iter = 0; iter < std::max(1, o.acap_iterations); ++iter) {
      auto tr = Clock::now();
      const auto R = rotations_of(geometry, mesh.T, r.image);
      r.rotation_seconds += since(tr);
      if (iter == 0) r.initial_energy = acap_energy_of(geometry, mesh.T, R, o.omega, r.image);
      const auto ta = Clock::now();
      SparseMatrix Kii;
      VectorXd rhsv;
      assemble_acap_interior(mesh, p, geometry, pattern, R, o.omega, boundary.positions, Kii, rhsv);
      const Eigen::MatrixXd rhs = rhsv;
      SolveFigures fig;
      fig.assemble_seconds = since(ta);
      Eigen::MatrixXd x(3 * p.ni, 1);
      for (Index v = 0; v < n; ++v)
        if (!p.fixed[v]) x.block<3, 1>(3 * p.slot[v], 0) = r.image.row(v).transpose();
      fig.unknowns = static_cast<Index>(Kii.rows());
      fig.nonzeros = Kii.nonZeros();
      if (o.solver == VolumeSolver::LaplacianPcg && p.ni > 0) {
        VectorXd xv = x.col(0);
        laplacian_pcg(Kii, rhs.col(0), xv, hs.factor, o.pcg, fig);
        x.col(0) = xv;
      } else if (o.solver == VolumeSolver::Multigrid && p.ni > 0) {
        const auto ts = Clock::now();
        DenseBlock xb = x;
        const PcgResult pr = solve_block_pcg(
            [&](const DenseBlock& in, DenseBlock& out) { symmetric_multiply(Kii, in, out); },
            [&](const DenseBlock& in, DenseBlock& out) {  // one V-cycle of L_II per coordinate
              const DenseBlock r3 = Eigen::Map<const DenseBlock>(in.data(), p.ni, 3);
              DenseBlock z3;
              hs.amg.apply(r3, z3);
              out = Eigen::Map<const DenseBlock>(z3.data(), 3 * p.ni, 1);
            },
            rhs, xb, o.pcg);
        if (!pr.status.ok)
          throw NumericalError("ACAP map: multigrid-preconditioned CG: " + pr.status.message);
        x = xb;
        fig.iterations = pr.iterations;
        fig.relative_residual = pr.relative_residual;
        fig.solve_seconds = since(ts);
      } else {
        solve_spd(Kii, rhs, x, o, fig, "ACAP map");
      }
      for (Index v = 0; v < n; ++v)
        if (!p.fixed[v]) r.image.row(v) = x.block<3, 1>(3 * p.slot[v], 0).transpose();
      r.acap.unknowns = fig.unknowns;
      r.acap.nonzeros = fig.nonzeros;
      r.acap.assemble_seconds += fig.assemble_seconds;
      r.acap.solve_seconds += fig.solve_seconds;
      r.acap.iterations += fig.iterations;
      r.acap.relative_residual = fig.relative_residual;
      r.plain_energy = acap_energy_of(geometry, mesh.T, R, o.omega, r.image);
      if (o.prevent_new_inversions) {
        const Points3 plain = r.image;
        InversionGuardFigures g;
        r.image = blend_out_new_inversions(mesh.V, mesh.T, r.harmonic_image, r.image, &g,
                                           o.untangle_passes);
        r.inversion_guard += g;
        if (o.polish_passes > 0) {
          DistortionPolishFigures pf;
          std::vector<Index> guard_moved;
          for (Index v = 0; v < n; ++v)
            if (r.image.row(v) != plain.row(v)) guard_moved.push_back(v);
          r.image = polish_against_reference(mesh.V, mesh.T, r.harmonic_image, r.image,
                                             boundary.vertices, &pf, o.polish_passes,
                                             o.polish_level, guard_moved);
          r.polish += pf;
        }
      }
      r.energy = acap_energy_of(geometry, mesh.T, R, o.omega, r.image);
    }
  } else if (o.method == VolumeMethod::ScaledRotation) {
    const auto ts = Clock::now();
    const auto& G = geometry.G;
    const auto& vol = geometry.vol;
    const auto& ok = geometry.ok;
    auto local = [&](const Points3& X, std::vector<Eigen::Matrix3d>& M) {
      double e = 0;
      M.resize(mesh.num_tets());
      for (Index t = 0; t < mesh.num_tets(); ++t) {
        if (!ok[t]) {
          M[t].setZero();
          continue;
        }
        const Eigen::Matrix3d J = jacobian(X, mesh.T, t, G[t]);
        const Eigen::Matrix3d R = proper_rotation(J);
        const double s = std::max(0.0, (R.transpose() * J).trace() / 3);
        M[t] = s * R;
        e += vol[t] * (J - M[t]).squaredNorm();
      }
      return e;
    };
    std::vector<Eigen::Matrix3d> M;
    double e = local(r.image, M);
    r.initial_energy = e;
    Eigen::MatrixXd Xi(p.ni, 3);
    for (Index v = 0; v < n; ++v)
      if (!p.fixed[v]) Xi.row(p.slot[v]) = r.image.row(v);
    const Eigen::MatrixXd& base = hs.rhs;
    for (int it = 0; it < o.es_iterations; ++it) {
      Eigen::MatrixXd rhs = base;
      for (Index t = 0; t < mesh.num_tets(); ++t) {
        if (!ok[t]) continue;
        for (int i = 0; i < 4; ++i) {
          const Index v = mesh.T(t, i);
          if (p.fixed[v]) continue;
          rhs.row(p.slot[v]) += vol[t] * (M[t] * G[t].row(i).transpose()).transpose();
        }
      }
      if (hs.factored) {
        Eigen::MatrixXd out;
        const Status st = hs.factor.solve(rhs, out);
        if (!st.ok) throw NumericalError("E_s map: solve failed: " + st.message);
        Xi = out;
      } else if (hs.amg.ready()) {
        DenseBlock X = Xi;
        const PcgResult pr = solve_amg_pcg(hs.Lii, hs.amg, rhs, X, o.pcg);
        if (!pr.status.ok)
          throw NumericalError("E_s map: AMG-preconditioned CG: " + pr.status.message);
        r.acap.iterations += pr.iterations;
        Xi = X;
      } else {
        for (int c = 0; c < 3; ++c) {
          VectorXd x = Xi.col(c);
          const PcgResult pr = solve_jacobi_pcg(hs.Lii, rhs.col(c), x, o.pcg);
          if (!pr.status.ok) throw NumericalError("E_s map: Jacobi-CG: " + pr.status.message);
          r.acap.iterations += pr.iterations;
          Xi.col(c) = x;
        }
      }
      for (Index v = 0; v < n; ++v)
        if (!p.fixed[v]) r.image.row(v) = Xi.row(p.slot[v]);
      const double e_new = local(r.image, M);
      ++r.es_iterations;
      const bool stop = e - e_new <= o.es_tolerance * e;
      e = e_new;
      if (stop) break;
    }
    r.energy = e;
    r.acap.unknowns = p.ni;
    r.acap.nonzeros = hs.Lii.nonZeros();
    r.acap.solve_seconds = since(ts);
  }
  r.seconds = since(t0);
  return r;
}

}  // namespace brenier
