#include "mps/pressure_solver.hpp"

#include <algorithm>
#include <array>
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
  switch (p) {
    case Preconditioner::Jacobi: return "jacobi";
    case Preconditioner::IncompleteCholesky: return "incomplete-cholesky";
    case Preconditioner::TwoLevel: return "two-level";
  }
  return "?";
}

void aggregate_by_cells(const Real* x, const Real* y, const Real* z, const std::uint32_t* particle_of_row,
                        std::size_t rows, Real size, int dimension, CoarseSpace& out) {
  out.aggregate.resize(rows);
  out.cell_.resize(rows);
  out.count = 0;
  if (rows == 0) return;
  if (!(size > 0.0)) throw std::invalid_argument("aggregate_by_cells: the cell size must be positive");
  const Real* pos[3] = {x, y, z};
  const int axes = dimension == 3 ? 3 : 2;
  std::array<Real, 3> lo{0, 0, 0}, hi{0, 0, 0};
  for (int d = 0; d < axes; ++d) {
    lo[d] = hi[d] = pos[d][particle_of_row[0]];
    for (std::size_t r = 1; r < rows; ++r) {
      const Real v = pos[d][particle_of_row[r]];
      lo[d] = std::min(lo[d], v);
      hi[d] = std::max(hi[d], v);
    }
    if (!std::isfinite(lo[d]) || !std::isfinite(hi[d]))
      throw NumericalError("a pressure unknown has a non-finite position");
  }
  // Axes from the largest extent to the smallest: the slowest index runs along the longest one,
  // so the numbers of two neighbouring cells differ by about one layer of the two shorter axes.
  std::array<int, 3> order{0, 1, 2};
  std::sort(order.begin(), order.begin() + axes, [&](int a, int b) { return hi[a] - lo[a] > hi[b] - lo[b]; });
  std::array<std::int64_t, 3> cells{1, 1, 1};
  for (int d = 0; d < axes; ++d) cells[d] = static_cast<std::int64_t>(std::floor((hi[d] - lo[d]) / size)) + 1;
  const auto cell_of = [&](int d, Real v) {
    return std::min(static_cast<std::int64_t>(std::floor((v - lo[d]) / size)), cells[d] - 1);
  };
  for (std::size_t r = 0; r < rows; ++r) {
    std::int64_t key = 0;
    for (int a = 0; a < axes; ++a) key = key * cells[order[a]] + cell_of(order[a], pos[order[a]][particle_of_row[r]]);
    out.cell_[r] = key;
  }
  const double total = static_cast<double>(cells[0]) * static_cast<double>(cells[1]) * static_cast<double>(cells[2]);
  if (total <= 8.0 * static_cast<double>(rows) + 4096.0) {
    // A dense grid: mark the occupied cells, then number them in key order.
    out.ordinal_.assign(static_cast<std::size_t>(total), -1);
    for (std::size_t r = 0; r < rows; ++r) out.ordinal_[static_cast<std::size_t>(out.cell_[r])] = 0;
    std::int32_t next = 0;
    for (auto& o : out.ordinal_)
      if (o == 0) o = next++;
    for (std::size_t r = 0; r < rows; ++r) out.aggregate[r] = out.ordinal_[static_cast<std::size_t>(out.cell_[r])];
    out.count = static_cast<std::size_t>(next);
    return;
  }
  // Rows spread thinly over a large box (far-apart clusters): sort the keys instead.
  out.sorted_.assign(out.cell_.begin(), out.cell_.end());
  std::sort(out.sorted_.begin(), out.sorted_.end());
  out.sorted_.erase(std::unique(out.sorted_.begin(), out.sorted_.end()), out.sorted_.end());
  for (std::size_t r = 0; r < rows; ++r)
    out.aggregate[r] = static_cast<std::int32_t>(std::lower_bound(out.sorted_.begin(), out.sorted_.end(), out.cell_[r]) - out.sorted_.begin());
  out.count = out.sorted_.size();
}

void CsrMatrix::multiply(const Real* x, Real* y) const {
  const auto n = static_cast<std::int64_t>(rows);
#pragma omp parallel for schedule(static) if (rows > kParallelRows)
  for (std::int64_t i = 0; i < n; ++i) y[i] = row_times(row_ptr.data(), col.data(), val.data(), i, x);
}


void PcgSolver::factorize(const CsrMatrix& a) {
  const std::size_t n = a.rows;
  inv_diag_.resize(n);
  if (preconditioner == Preconditioner::TwoLevel) return;  // solve() finds the diagonals in its residual loop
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

namespace {
// sum_t a[t] b[s t] for t = 0..len-1, s = +1 or -1, in four partial sums: one running sum would
// make every multiply-add wait for the one before.
template <int S>
inline Real band_dot(const Real* a, const Real* b, std::size_t len) {
  Real s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
  std::ptrdiff_t t = 0;
  const auto n = static_cast<std::ptrdiff_t>(len);
  for (; t + 3 < n; t += 4) {
    s0 += a[t] * b[S * t];
    s1 += a[t + 1] * b[S * (t + 1)];
    s2 += a[t + 2] * b[S * (t + 2)];
    s3 += a[t + 3] * b[S * (t + 3)];
  }
  for (; t < n; ++t) s0 += a[t] * b[S * t];
  return (s0 + s1) + (s2 + s3);
}
}  // namespace

// A_c = R A R^T, R summing the rows of each aggregate (Galerkin), is summed in the solve's first
// pass over A (its residual loop): each thread adds its rows into its own copy of the lower band
// (coarse_copies_, sized here), and finish_coarse adds the copies in thread order and factorises
// the sum. A_c is symmetric positive definite when A is and no aggregate is empty. The storage
// holds the last solve's band and a quarter more; where an entry lies outside, the threads sum
// their rows again, wider, in the same loop: the copies, and so A_c, never depend on that guess
// (a restarted run, which starts from no guess, stays bitwise).
void PcgSolver::size_coarse(const CsrMatrix& a, const CoarseSpace& coarse, std::size_t band, int threads) {
  const std::size_t n = a.rows, m = coarse.count;
  if (coarse.aggregate.size() != n || m == 0 || m > n)
    throw std::logic_error("PcgSolver: the two-level preconditioner needs an aggregate for every row");
  coarse_rows_ = m;
  coarse_width_ = band + band / 4 + 2;
  coarse_copies_.assign(m * coarse_width_ * static_cast<std::size_t>(threads), 0.0);
  coarse_inv_diag_.resize(m);
}

bool PcgSolver::finish_coarse(std::size_t band, int copies) {
  const std::size_t m = coarse_rows_;
  coarse_band_ = band;  // also the next solve's guess for its storage (size_coarse)
  const std::size_t w = coarse_width_;
  coarse_factor_.assign(coarse_copies_.begin(), coarse_copies_.begin() + static_cast<std::ptrdiff_t>(m * w));
  for (int t = 1; t < copies; ++t)
    for (std::size_t e = 0; e < m * w; ++e) coarse_factor_[e] += coarse_copies_[m * w * static_cast<std::size_t>(t) + e];
  // Cholesky in place: L(i, j) = (A_c(i, j) - sum_{k<j} L(i, k) L(j, k)) / L(j, j).
  for (std::size_t i = 0; i < m; ++i) {
    Real* li = coarse_factor_.data() + i * w;
    const std::size_t j0 = i > coarse_band_ ? i - coarse_band_ : 0;
    for (std::size_t j = j0; j <= i; ++j) {
      const Real* lj = coarse_factor_.data() + j * w;
      // sum_{j0 <= k < j} L(i, k) L(j, k) with L(i, k) = li[i - k], L(j, k) = lj[j - k]: k = j - 1 - t
      const Real s = li[i - j] - band_dot<1>(li + (i - j + 1), lj + 1, j - j0);
      if (j < i) {
        li[i - j] = s * coarse_inv_diag_[j];
      } else {
        if (!(s > 0.0)) return false;
        li[0] = std::sqrt(s);
        coarse_inv_diag_[i] = 1.0 / li[0];
      }
    }
  }
  return true;
}

void PcgSolver::solve_coarse(Real* c) const {
  const std::size_t m = coarse_rows_, w = coarse_width_;
  const Real* l = coarse_factor_.data();
  const Real* inv = coarse_inv_diag_.data();
  for (std::size_t i = 0; i < m; ++i) {  // L y = c
    const Real* li = l + i * w;
    const std::size_t k0 = i > coarse_band_ ? i - coarse_band_ : 0;
    // sum_{k0 <= k < i} L(i, k) y_k with L(i, k) = li[i - k]: k = i - 1 - t
    const Real s = i > k0 ? band_dot<-1>(li + 1, c + (i - 1), i - k0) : 0.0;
    c[i] = (c[i] - s) * inv[i];
  }
  for (std::size_t i = m; i-- > 0;) {  // L^T x = y, column by column
    const Real* li = l + i * w;
    const std::size_t k0 = i > coarse_band_ ? i - coarse_band_ : 0;
    const Real xi = c[i] * inv[i];
    c[i] = xi;
    for (std::size_t k = k0; k < i; ++k) c[k] -= li[i - k] * xi;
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

SolveStats PcgSolver::solve(const CsrMatrix& a, const std::vector<Real>& b, std::vector<Real>& x, const CoarseSpace* coarse) {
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
  const bool two_level = preconditioner == Preconditioner::TwoLevel;
  if (two_level && coarse == nullptr) throw std::logic_error("PcgSolver: the two-level preconditioner needs a coarse space");
  const auto m = static_cast<std::int64_t>(n);
  const std::int32_t* row_ptr = a.row_ptr.data();
  const std::int32_t* col = a.col.data();
  const Real* val = a.val.data();
  Real* xv = x.data();
  const Real* bv = b.data();
  Real *r = r_.data(), *z = z_.data(), *p = p_.data(), *q = q_.data();
  Real* inv_diag = inv_diag_.data();

  // One parallel region for the whole solve: loops are fused so that an iteration costs two
  // reductions and three barriers; below kParallelRows it runs on one thread (fork/join and
  // barriers would cost more than the work, measured on the 2D dam break).
  Real bb = 0, rr = 0, rr_prev = 0, rz = 0, rz_new = 0, pq = 0;
  int iterations = 0;
  bool converged = false, breakdown = false;
  const int threads = n > kParallelRows ? omp_get_max_threads() : 1;
  // Two-level: each thread sums the residuals of its own rows by aggregate (a padded slice of
  // coarse_partial_ each, no shared cache lines); after the loop's barrier every thread adds the
  // slices in thread order and solves the coarse system itself, so all hold the same correction
  // without a further barrier.
  const std::int32_t* agg = two_level ? coarse->aggregate.data() : nullptr;
  std::int64_t band = 0;  // two-level: the coarse band, measured in the residual loop
  int bad_diagonal = 0;
  bool coarse_ok = true;
  if (two_level) size_coarse(a, *coarse, coarse_band_, threads);  // room for the last solve's band
  const std::size_t mc = two_level ? coarse_rows_ : 0;
  if (two_level) {
    coarse_stride_ = (mc + 7) / 8 * 8 + 8;
    coarse_partial_.resize(coarse_stride_ * static_cast<std::size_t>(threads));
    coarse_work_.resize(coarse_stride_ * static_cast<std::size_t>(threads));
  }
#pragma omp parallel num_threads(threads)
  {
    const int team = omp_get_num_threads();
    Real* own_partial = two_level ? coarse_partial_.data() + coarse_stride_ * static_cast<std::size_t>(omp_get_thread_num()) : nullptr;
    Real* correction = two_level ? coarse_work_.data() + coarse_stride_ * static_cast<std::size_t>(omp_get_thread_num()) : nullptr;
    const auto coarse_correction = [&] {  // after the barrier that completes every slice
      for (std::size_t c = 0; c < mc; ++c) {
        Real sum = 0.0;
        for (int t = 0; t < team; ++t) sum += coarse_partial_[coarse_stride_ * static_cast<std::size_t>(t) + c];
        correction[c] = sum;
      }
      solve_coarse(correction);
    };
    // CG with q = A p formed as A z + beta q (A p_k = A z_k + beta A p_(k-1)), so that p is updated
    // in the product's loop: three loops and three barriers an iteration. Each shared reduction
    // target is zeroed by the master thread after a barrier that follows every thread's last read
    // of it, and at least one barrier before the loop that adds into it again.
    const auto two_level_iterations = [&](Real target2) {
      Real rr_prev_own = rr;  // the residual loop's; read before the z loop's barrier, after which rr is zeroed
      coarse_correction();  // z = D^-1 r + R^T A_c^-1 R r, R r summed in the residual loop
#pragma omp for schedule(static) reduction(+ : rz)
      for (std::int64_t i = 0; i < m; ++i) {
        z[i] = inv_diag[i] * r[i] + correction[agg[i]];
        rz += r[i] * z[i];
      }
      Real rz_own = rz, beta = 0.0;
      for (int it = 0; it < max_iterations; ++it) {
#pragma omp master
        rr = 0.0;  // last read before the previous B2 (or the z loop's) barrier; added to after A's
        // A: p = z + beta p, q = A z + beta q, p.q
        if (it == 0) {
#pragma omp for schedule(static) reduction(+ : pq)
          for (std::int64_t i = 0; i < m; ++i) {
            const Real az = row_times(row_ptr, col, val, i, z);
            p[i] = z[i];
            q[i] = az;
            pq += p[i] * az;
          }
        } else {
#pragma omp for schedule(static) reduction(+ : pq)
          for (std::int64_t i = 0; i < m; ++i) {
            const Real az = row_times(row_ptr, col, val, i, z);
            p[i] = z[i] + beta * p[i];
            q[i] = az + beta * q[i];
            pq += p[i] * q[i];
          }
        }
#pragma omp master
        rz_new = 0.0;  // last read before this barrier (beta); added to in B2, after B1's
        if (!(pq > 0.0)) {  // loss of positive definiteness or a NaN: identical on every thread
#pragma omp master
          {
            breakdown = true;
            rr_prev = rr_prev_own;
          }
          return;
        }
        const Real alpha = rz_own / pq;
        // B1: the residual, and R r; the preconditioner only if it has not converged.
        std::fill(own_partial, own_partial + mc, 0.0);  // the others last read it two barriers ago
#pragma omp for schedule(static) reduction(+ : rr)
        for (std::int64_t i = 0; i < m; ++i) {
          xv[i] += alpha * p[i];
          r[i] -= alpha * q[i];
          rr += r[i] * r[i];
          own_partial[agg[i]] += r[i];
        }
        const Real rr_own = rr;
#pragma omp master
        pq = 0.0;  // last read before this barrier (alpha); added to in the next A, after B2's
        if (!std::isfinite(rr_own) || rr_own <= target2) {
#pragma omp master
          {
            iterations = it + 1;
            converged = std::isfinite(rr_own);
          }
          return;
        }
        // B2: z = D^-1 r + R^T A_c^-1 R r and r.z
        coarse_correction();
#pragma omp for schedule(static) reduction(+ : rz_new)
        for (std::int64_t i = 0; i < m; ++i) {
          z[i] = inv_diag[i] * r[i] + correction[agg[i]];
          rz_new += r[i] * z[i];
        }
        beta = rz_new / rz_own;
        rz_own = rz_new;
        rr_prev_own = rr_own;
#pragma omp master
        iterations = it + 1;
      }
    };
    if (two_level) {
      std::fill(own_partial, own_partial + mc, 0.0);
      // The residual, and in the same pass over A the thread's share of A_c and the diagonals.
      const std::size_t w = coarse_width_;
      const auto wide = static_cast<std::int64_t>(w);
      Real* own_band = coarse_copies_.data() + mc * w * static_cast<std::size_t>(omp_get_thread_num());
#pragma omp for schedule(static) reduction(+ : bb, rr) reduction(max : band) reduction(| : bad_diagonal)
      for (std::int64_t i = 0; i < m; ++i) {
        const std::int64_t ai = agg[i];
        Real* band_row = own_band + static_cast<std::size_t>(ai) * w;
        Real diagonal = 0.0;
        // The lower band only (A_c is symmetric), with a branch on the sign alone: measured on
        // the 2D dam break's matrices, 1.2 ns an entry against 2.1-2.8 with a row's entries of
        // one aggregate summed in a register first and 1.4 without any branch.
        const auto coarse_entry = [&](std::int32_t k) {
          const std::int32_t c = col[k];
          diagonal = c == i ? val[k] : diagonal;
          const std::int64_t d = ai - agg[c];
          band = std::max(band, d < 0 ? -d : d);
          if (d >= 0 && d < wide) band_row[d] += val[k];
        };
        // The product as row_times forms it (four partial sums).
        std::int32_t k = row_ptr[i];
        const std::int32_t end = row_ptr[i + 1];
        Real s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
        for (; k + 3 < end; k += 4) {
          s0 += val[k] * xv[col[k]];
          s1 += val[k + 1] * xv[col[k + 1]];
          s2 += val[k + 2] * xv[col[k + 2]];
          s3 += val[k + 3] * xv[col[k + 3]];
          coarse_entry(k);
          coarse_entry(k + 1);
          coarse_entry(k + 2);
          coarse_entry(k + 3);
        }
        for (; k < end; ++k) {
          s0 += val[k] * xv[col[k]];
          coarse_entry(k);
        }
        const Real ax = (s0 + s1) + (s2 + s3);
        if (diagonal > 0.0) inv_diag[i] = 1.0 / diagonal;
        else bad_diagonal = 1;
        r[i] = bv[i] - ax;
        bb += bv[i] * bv[i];
        rr += r[i] * r[i];
        own_partial[agg[i]] += r[i];
      }
      if (band >= wide) {  // entries outside the storage (every thread sees the same band): again, wider
#pragma omp single
        size_coarse(a, *coarse, static_cast<std::size_t>(band), threads);
        const std::size_t w2 = coarse_width_;
        Real* own_band2 = coarse_copies_.data() + mc * w2 * static_cast<std::size_t>(omp_get_thread_num());
#pragma omp for schedule(static)
        for (std::int64_t i = 0; i < m; ++i) {
          const std::int64_t ai = agg[i];
          for (std::int32_t k = row_ptr[i]; k < row_ptr[i + 1]; ++k) {
            const std::int64_t d = ai - agg[col[k]];
            if (d >= 0) own_band2[static_cast<std::size_t>(ai) * w2 + static_cast<std::size_t>(d)] += val[k];
          }
        }
      }
#pragma omp single
      coarse_ok = bad_diagonal == 0 && finish_coarse(static_cast<std::size_t>(band), team);
    } else {
#pragma omp for simd schedule(static) reduction(+ : bb, rr)
      for (std::int64_t i = 0; i < m; ++i) {
        const Real ax = row_times(row_ptr, col, val, i, xv);
        r[i] = bv[i] - ax;
        bb += bv[i] * bv[i];
        rr += r[i] * r[i];
      }
    }
    const Real target2 = tolerance * tolerance * bb;
    if (!coarse_ok) {
      // A bad diagonal or a coarse matrix that is not positive definite: reported below.
    } else if (bb == 0.0) {
#pragma omp for schedule(static)
      for (std::int64_t i = 0; i < m; ++i) xv[i] = 0.0;
#pragma omp single
      converged = true;
    } else if (rr <= target2) {
#pragma omp single
      converged = true;
    } else {
      if (two_level) {
        two_level_iterations(target2);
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
  }
  if (bad_diagonal) throw NumericalError("pressure matrix has a non-positive or non-finite diagonal");
  if (!coarse_ok) throw NumericalError("the coarse pressure matrix of the two-level preconditioner is not positive definite");
  stats.iterations = iterations;
  stats.residual = bb > 0.0 ? std::sqrt((breakdown ? rr_prev : rr) / bb) : 0.0;
  stats.converged = converged;
  return stats;
}

}  // namespace ringflow::mps
