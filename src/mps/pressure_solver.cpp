#include "mps/pressure_solver.hpp"

#include <cmath>
#include <stdexcept>

namespace ringflow::mps {

namespace {
// Below this many rows a CG iteration is too short for OpenMP's fork/join to pay off (measured
// on the 2D dam break: 1,600 rows solve faster on one thread than on two).
constexpr std::size_t kParallelRows = 20000;
}  // namespace

Preconditioner parse_preconditioner(std::string_view name) {
  if (name == "jacobi") return Preconditioner::Jacobi;
  if (name == "incomplete-cholesky") return Preconditioner::IncompleteCholesky;
  throw std::invalid_argument("unknown preconditioner '" + std::string(name) + "' (known: jacobi, incomplete-cholesky)");
}

std::string_view preconditioner_name(Preconditioner p) {
  return p == Preconditioner::Jacobi ? "jacobi" : "incomplete-cholesky";
}

void CsrMatrix::multiply(const Real* x, Real* y) const {
  const auto n = static_cast<std::int64_t>(rows);
#pragma omp parallel for schedule(static) if (rows > kParallelRows)
  for (std::int64_t i = 0; i < n; ++i) {
    Real sum = 0.0;
    for (std::int32_t k = row_ptr[i]; k < row_ptr[i + 1]; ++k) sum += val[k] * x[col[k]];
    y[i] = sum;
  }
}

namespace {
Real dot(const std::vector<Real>& a, const std::vector<Real>& b, std::size_t n) {
  Real s = 0.0;
  const auto m = static_cast<std::int64_t>(n);
#pragma omp parallel for reduction(+ : s) schedule(static) if (n > kParallelRows)
  for (std::int64_t i = 0; i < m; ++i) s += a[i] * b[i];
  return s;
}
}  // namespace

void PcgSolver::factorize(const CsrMatrix& a) {
  const std::size_t n = a.rows;
  inv_diag_.resize(n);
  ic_diag_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    ic_diag_[i] = -1;
    for (std::int32_t k = a.row_ptr[i]; k < a.row_ptr[i + 1]; ++k)
      if (a.col[k] == static_cast<std::int32_t>(i)) ic_diag_[i] = k;
    if (ic_diag_[i] < 0 || !(a.val[ic_diag_[i]] > 0.0))
      throw std::runtime_error("pressure matrix has a non-positive diagonal");
    inv_diag_[i] = 1.0 / a.val[ic_diag_[i]];
  }
  if (preconditioner != Preconditioner::IncompleteCholesky) return;
  // IC(0): L has the pattern of the lower triangle of A. For an M-matrix (ours: positive
  // diagonal, non-positive off-diagonals, diagonally dominant) it exists and is stable.
  ic_val_.assign(a.val.begin(), a.val.end());
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t begin = a.row_ptr[i], diag = ic_diag_[i];
    for (std::int32_t k = begin; k < diag; ++k) {
      const std::int32_t c = a.col[k];
      // L_ic = (A_ic - sum_{j<c} L_ij L_cj) / L_cc : merge the two sorted lower rows.
      Real sum = ic_val_[k];
      std::int32_t p = begin, q = a.row_ptr[c];
      const std::int32_t q_end = ic_diag_[c];
      while (p < k && q < q_end) {
        if (a.col[p] == a.col[q]) { sum -= ic_val_[p] * ic_val_[q]; ++p; ++q; }
        else if (a.col[p] < a.col[q]) ++p;
        else ++q;
      }
      ic_val_[k] = sum / ic_val_[ic_diag_[c]];
    }
    Real d = ic_val_[diag];
    for (std::int32_t k = begin; k < diag; ++k) d -= ic_val_[k] * ic_val_[k];
    // Guard against breakdown from rounding: fall back to the diagonal of A.
    ic_val_[diag] = d > 1e-12 * a.val[diag] ? std::sqrt(d) : std::sqrt(a.val[diag]);
  }
}

void PcgSolver::apply_preconditioner(const CsrMatrix& a, const Real* r, Real* z) {
  const std::size_t n = a.rows;
  if (preconditioner == Preconditioner::Jacobi) {
    const auto m = static_cast<std::int64_t>(n);
#pragma omp parallel for schedule(static) if (n > kParallelRows)
    for (std::int64_t i = 0; i < m; ++i) z[i] = inv_diag_[i] * r[i];
    return;
  }
  // Forward: L y = r.
  for (std::size_t i = 0; i < n; ++i) {
    Real s = r[i];
    for (std::int32_t k = a.row_ptr[i]; k < ic_diag_[i]; ++k) s -= ic_val_[k] * z[a.col[k]];
    z[i] = s / ic_val_[ic_diag_[i]];
  }
  // Backward: L^T z = y, column-oriented over the rows of L.
  for (std::size_t ii = n; ii-- > 0;) {
    z[ii] /= ic_val_[ic_diag_[ii]];
    const Real zi = z[ii];
    for (std::int32_t k = a.row_ptr[ii]; k < ic_diag_[ii]; ++k) z[a.col[k]] -= ic_val_[k] * zi;
  }
}

SolveStats PcgSolver::solve(const CsrMatrix& a, const std::vector<Real>& b, std::vector<Real>& x) {
  const std::size_t n = a.rows;
  SolveStats stats;
  if (n == 0) { stats.converged = true; return stats; }
  r_.resize(n); z_.resize(n); p_.resize(n); q_.resize(n);
  factorize(a);
  const Real b_norm = std::sqrt(dot(b, b, n));
  if (b_norm == 0.0) {
    std::fill(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(n), 0.0);
    stats.converged = true;
    return stats;
  }
  a.multiply(x.data(), q_.data());
  for (std::size_t i = 0; i < n; ++i) r_[i] = b[i] - q_[i];
  Real r_norm = std::sqrt(dot(r_, r_, n));
  const Real target = tolerance * b_norm;
  if (r_norm <= target) {
    stats.residual = r_norm / b_norm;
    stats.converged = true;
    return stats;
  }
  apply_preconditioner(a, r_.data(), z_.data());
  p_ = z_;
  Real rz = dot(r_, z_, n);
  const auto m = static_cast<std::int64_t>(n);
  int it = 0;
  while (it < max_iterations) {
    a.multiply(p_.data(), q_.data());
    const Real pq = dot(p_, q_, n);
    if (!(pq > 0.0)) break;  // loss of positive definiteness or a NaN
    const Real alpha = rz / pq;
#pragma omp parallel for schedule(static) if (n > kParallelRows)
    for (std::int64_t i = 0; i < m; ++i) {
      x[i] += alpha * p_[i];
      r_[i] -= alpha * q_[i];
    }
    ++it;
    r_norm = std::sqrt(dot(r_, r_, n));
    if (!std::isfinite(r_norm) || r_norm <= target) break;
    apply_preconditioner(a, r_.data(), z_.data());
    const Real rz_new = dot(r_, z_, n);
    const Real beta = rz_new / rz;
    rz = rz_new;
#pragma omp parallel for schedule(static) if (n > kParallelRows)
    for (std::int64_t i = 0; i < m; ++i) p_[i] = z_[i] + beta * p_[i];
  }
  stats.iterations = it;
  stats.residual = r_norm / b_norm;
  stats.converged = std::isfinite(r_norm) && r_norm <= target;
  return stats;
}

}  // namespace ringflow::mps
