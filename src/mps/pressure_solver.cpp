#include "mps/pressure_solver.hpp"

#include <cmath>
#include <stdexcept>

#include <omp.h>

namespace ringflow::mps {

namespace {
// Below this many rows a CG iteration is too short for OpenMP's barriers to pay off. Measured on
// the 2D dam break (1,600 rows, 2 threads, runs interleaved): solve 2.1 s with this threshold at
// 1,000 against 2.8 s when the solve stays serial.
constexpr std::size_t kParallelRows = 1000;

// Row i of A times x. Four partial sums instead of one: a single running sum makes every
// multiply-add wait for the one before (the add's latency, not memory, bounded the product), and
// the MPS rows are long (about 30 entries in 2D, 107 in 3D). The order is fixed: the same sums
// at any thread count.
inline Real row_times(const std::int32_t* row_ptr, const std::int32_t* col, const Real* val, std::int64_t i, const Real* x) {
  std::int32_t k = row_ptr[i];
  const std::int32_t end = row_ptr[i + 1];
  Real s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
  for (; k + 3 < end; k += 4) {
    s0 += val[k] * x[col[k]];
    s1 += val[k + 1] * x[col[k + 1]];
    s2 += val[k + 2] * x[col[k + 2]];
    s3 += val[k + 3] * x[col[k + 3]];
  }
  for (; k < end; ++k) s0 += val[k] * x[col[k]];
  return (s0 + s1) + (s2 + s3);
}
}  // namespace

std::string_view preconditioner_name(Preconditioner p) {
  return p == Preconditioner::Jacobi ? "jacobi" : "incomplete-cholesky";
}

void CsrMatrix::multiply(const Real* x, Real* y) const {
  const auto n = static_cast<std::int64_t>(rows);
#pragma omp parallel for schedule(static) if (rows > kParallelRows)
  for (std::int64_t i = 0; i < n; ++i) y[i] = row_times(row_ptr.data(), col.data(), val.data(), i, x);
}


void PcgSolver::factorize(const CsrMatrix& a) {
  const std::size_t n = a.rows;
  inv_diag_.resize(n);
  ic_diag_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    ic_diag_[i] = -1;
    for (std::int32_t k = a.row_ptr[i]; k < a.row_ptr[i + 1]; ++k)
      if (a.col[k] == static_cast<std::int32_t>(i)) ic_diag_[i] = k;
    if (ic_diag_[i] < 0 || !(a.val[ic_diag_[i]] > 0.0))
      throw NumericalError("pressure matrix has a non-positive or non-finite diagonal");
    inv_diag_[i] = 1.0 / a.val[ic_diag_[i]];
  }
  if (preconditioner != Preconditioner::IncompleteCholesky) return;
  // The factor below reads the rows before i through the columns left of the diagonal: a row out
  // of order would read entries not yet computed (MpsSolver sorts its rows for IC(0)).
  for (std::size_t i = 0; i < n; ++i)
    for (std::int32_t k = a.row_ptr[i] + 1; k < a.row_ptr[i + 1]; ++k)
      if (a.col[k] <= a.col[k - 1]) throw std::logic_error("PcgSolver: IC(0) needs the columns of each row in increasing order");
  // IC(0): L has the pattern of the lower triangle of A. For an M-matrix (ours: positive
  // diagonal, non-positive off-diagonals, diagonally dominant) it exists and is stable.
  ic_val_.assign(a.val.begin(), a.val.end());
  // Row i of L is scattered into a dense work array (position of each column in the row), so
  // the sparse dot of rows i and c costs one pass over row c.
  ic_pos_.resize(n);
  ic_inv_diag_.resize(n);
  std::fill(ic_pos_.begin(), ic_pos_.end(), -1);
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t begin = a.row_ptr[i], diag = ic_diag_[i];
    for (std::int32_t k = begin; k < diag; ++k) ic_pos_[a.col[k]] = k;
    for (std::int32_t k = begin; k < diag; ++k) {
      const std::int32_t c = a.col[k];
      // L_ic = (A_ic - sum_{j<c} L_ij L_cj) / L_cc
      Real sum = ic_val_[k];
      for (std::int32_t q = a.row_ptr[c]; q < ic_diag_[c]; ++q) {
        const std::int32_t p = ic_pos_[a.col[q]];
        if (p >= 0 && p < k) sum -= ic_val_[p] * ic_val_[q];
      }
      ic_val_[k] = sum * ic_inv_diag_[c];
    }
    Real d = ic_val_[diag];
    for (std::int32_t k = begin; k < diag; ++k) d -= ic_val_[k] * ic_val_[k];
    // Guard against breakdown from rounding: fall back to the diagonal of A.
    ic_val_[diag] = d > 1e-12 * a.val[diag] ? std::sqrt(d) : std::sqrt(a.val[diag]);
    ic_inv_diag_[i] = 1.0 / ic_val_[diag];
    for (std::int32_t k = begin; k < diag; ++k) ic_pos_[a.col[k]] = -1;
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
  const std::int32_t* row_ptr = a.row_ptr.data();
  const std::int32_t* col = a.col.data();
  const std::int32_t* diag = ic_diag_.data();
  const Real* l = ic_val_.data();
  const Real* inv = ic_inv_diag_.data();
  // Forward: L y = r.
  for (std::size_t i = 0; i < n; ++i) {
    Real s = r[i];
    for (std::int32_t k = row_ptr[i]; k < diag[i]; ++k) s -= l[k] * z[col[k]];
    z[i] = s * inv[i];
  }
  // Backward: L^T z = y, column-oriented over the rows of L.
  for (std::size_t ii = n; ii-- > 0;) {
    const Real zi = z[ii] * inv[ii];
    z[ii] = zi;
    for (std::int32_t k = row_ptr[ii]; k < diag[ii]; ++k) z[col[k]] -= l[k] * zi;
  }
}

SolveStats PcgSolver::solve(const CsrMatrix& a, const std::vector<Real>& b, std::vector<Real>& x) {
  const std::size_t n = a.rows;
  SolveStats stats;
  if (n == 0) {
    stats.converged = true;
    return stats;
  }
  r_.resize(n);
  z_.resize(n);
  p_.resize(n);
  q_.resize(n);
  factorize(a);
  const bool serial_preconditioner = preconditioner == Preconditioner::IncompleteCholesky;
  const auto m = static_cast<std::int64_t>(n);
  const std::int32_t* row_ptr = a.row_ptr.data();
  const std::int32_t* col = a.col.data();
  const Real* val = a.val.data();
  Real* xv = x.data();
  const Real* bv = b.data();
  Real *r = r_.data(), *z = z_.data(), *p = p_.data(), *q = q_.data();
  const Real* inv_diag = inv_diag_.data();

  // One parallel region for the whole solve: loops are fused so that an iteration costs two
  // reductions and three barriers; below kParallelRows it runs on one thread (fork/join and
  // barriers would cost more than the work, measured on the 2D dam break).
  Real bb = 0, rr = 0, rr_prev = 0, rz = 0, rz_new = 0, pq = 0;
  int iterations = 0;
  bool converged = false, breakdown = false;
  const int threads = n > kParallelRows ? omp_get_max_threads() : 1;
#pragma omp parallel num_threads(threads)
  {
#pragma omp for simd schedule(static) reduction(+ : bb, rr)
    for (std::int64_t i = 0; i < m; ++i) {
      const Real ax = row_times(row_ptr, col, val, i, xv);
      r[i] = bv[i] - ax;
      bb += bv[i] * bv[i];
      rr += r[i] * r[i];
    }
    const Real target2 = tolerance * tolerance * bb;
    if (bb == 0.0) {
#pragma omp for schedule(static)
      for (std::int64_t i = 0; i < m; ++i) xv[i] = 0.0;
#pragma omp single
      converged = true;
    } else if (rr <= target2) {
#pragma omp single
      converged = true;
    } else {
      if (serial_preconditioner) {
#pragma omp single
        apply_preconditioner(a, r, z);
      } else {
#pragma omp for schedule(static)
        for (std::int64_t i = 0; i < m; ++i) z[i] = inv_diag[i] * r[i];
      }
      Real rr_prev_own = rr;  // read before the barrier below: the loop's master zeroes rr after it
#pragma omp for simd schedule(static) reduction(+ : rz)
      for (std::int64_t i = 0; i < m; ++i) {
        p[i] = z[i];
        rz += r[i] * z[i];
      }
      // Three barriers an iteration, those of its three loops: the shared reduction targets are
      // zeroed by the master thread in a loop whose barrier orders the reset after every thread's
      // last read of them and before the next loop adds into them, and each thread keeps its own
      // copies of rz and rr_prev (every thread computes the same values from the shared sums).
      Real rz_own = rz;
      for (int it = 0; it < max_iterations; ++it) {
        // q = A p and p.q; rr and rz_new, last read before the barrier that closed the previous
        // iteration's p update, are zeroed for this iteration's update loop.
#pragma omp master
        {
          rr = 0.0;
          rz_new = 0.0;
        }
#pragma omp for schedule(static) reduction(+ : pq)
        for (std::int64_t i = 0; i < m; ++i) {
          const Real ap = row_times(row_ptr, col, val, i, p);
          q[i] = ap;
          pq += p[i] * ap;
        }
        if (!(pq > 0.0)) {  // loss of positive definiteness or a NaN: identical on every thread
#pragma omp master
          {
            breakdown = true;
            rr_prev = rr_prev_own;
          }
          break;
        }
        const Real alpha = rz_own / pq;
        if (serial_preconditioner) {
#pragma omp for simd schedule(static) reduction(+ : rr)
          for (std::int64_t i = 0; i < m; ++i) {
            xv[i] += alpha * p[i];
            r[i] -= alpha * q[i];
            rr += r[i] * r[i];
          }
#pragma omp single
          {
            apply_preconditioner(a, r, z);
            for (std::int64_t i = 0; i < m; ++i) rz_new += r[i] * z[i];
          }
        } else {
#pragma omp for simd schedule(static) reduction(+ : rr, rz_new)
          for (std::int64_t i = 0; i < m; ++i) {
            xv[i] += alpha * p[i];
            r[i] -= alpha * q[i];
            z[i] = inv_diag[i] * r[i];
            rr += r[i] * r[i];
            rz_new += r[i] * z[i];
          }
        }
        if (!std::isfinite(rr) || rr <= target2) {
#pragma omp master
          {
            iterations = it + 1;
            converged = std::isfinite(rr);
          }
          break;
        }
        const Real beta = rz_new / rz_own;
        rz_own = rz_new;
        rr_prev_own = rr;
        // pq, read by every thread before the update loop's barrier, is zeroed for the next q = A p.
#pragma omp master
        {
          pq = 0.0;
          iterations = it + 1;
        }
#pragma omp for simd schedule(static)
        for (std::int64_t i = 0; i < m; ++i) p[i] = z[i] + beta * p[i];
      }
    }
  }
  stats.iterations = iterations;
  stats.residual = bb > 0.0 ? std::sqrt((breakdown ? rr_prev : rr) / bb) : 0.0;
  stats.converged = converged;
  return stats;
}

}  // namespace ringflow::mps
