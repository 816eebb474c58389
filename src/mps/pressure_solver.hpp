#pragma once
// Preconditioned conjugate gradient for the symmetric positive-definite pressure system, on a
// CSR matrix whose buffers keep their capacity between steps (no allocation once sized).
// Eigen's ConjugateGradient allocates its work vectors at every call and reduces serially;
// this one keeps them and runs its mat-vec and dot products with OpenMP.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/types.hpp"

namespace ringflow::mps {

enum class Preconditioner { Jacobi, IncompleteCholesky, TwoLevel };
std::string_view preconditioner_name(Preconditioner p);

struct CsrMatrix {
  std::size_t rows = 0;
  std::vector<std::int32_t> row_ptr;  // rows + 1
  std::vector<std::int32_t> col;      // diagonal included; sorted within each row for IC(0)
  std::vector<Real> val;
  void multiply(const Real* x, Real* y) const;  // y = A x
};

// The coarse space of the two-level preconditioner: each row belongs to one aggregate, and each
// aggregate is one coarse unknown (piecewise-constant prolongation). Aggregates that share matrix
// entries should have close numbers: the coarse factor is banded, its cost grows with the square
// of the largest difference (aggregate_by_cells numbers them so).
struct CoarseSpace {
  std::vector<std::int32_t> aggregate;  // of each row, in [0, count)
  std::size_t count = 0;
  std::vector<std::int64_t> cell_;      // scratch of aggregate_by_cells: each row's cell key
  std::vector<std::int32_t> ordinal_;   // ... and the aggregate of each occupied cell
  std::vector<std::int64_t> sorted_;
};

// Aggregates the rows by the square (2D) or cube (3D) of side `size` they lie in: row r is the
// particle particle_of_row[r] at (x, y, z). Cells are numbered in lexicographic order with the
// axis of largest extent slowest, so the coarse bandwidth is about one layer of cells.
void aggregate_by_cells(const Real* x, const Real* y, const Real* z, const std::uint32_t* particle_of_row,
                        std::size_t rows, Real size, int dimension, CoarseSpace& out);

struct SolveStats {
  int iterations = 0;
  Real residual = 0.0;  // final relative residual |b - A x| / |b|
  bool converged = false;
};

class PcgSolver {
 public:
  Preconditioner preconditioner = Preconditioner::Jacobi;
  Real tolerance = 1e-8;
  int max_iterations = 2000;

  // Solves A x = b; x holds the initial guess (warm start) on entry. The two-level
  // preconditioner needs the coarse space (aggregates of the rows); the others ignore it.
  SolveStats solve(const CsrMatrix& a, const std::vector<Real>& b, std::vector<Real>& x,
                   const CoarseSpace* coarse = nullptr);

 private:
  void factorize(const CsrMatrix& a);
  void apply_preconditioner(const CsrMatrix& a, const Real* r, Real* z);
  // Two-level: storage for each thread's share of A_c with room for `band`; then the shares added
  // and factorised (false: not positive definite).
  void size_coarse(const CsrMatrix& a, const CoarseSpace& coarse, std::size_t band, int threads);
  bool finish_coarse(std::size_t band, int copies);
  void solve_coarse(Real* c) const;  // in place: c <- A_c^-1 c

  std::vector<Real> r_, z_, p_, q_, inv_diag_;
  std::vector<Real> ic_val_;          // IC(0) factor L on the lower pattern of A (row storage)
  std::vector<std::int32_t> ic_diag_; // position of the diagonal in each row
  std::vector<Real> ic_inv_diag_;     // 1 / L_ii
  std::vector<std::int32_t> ic_pos_;  // factorisation scratch: column -> position in the current row
  // Two-level: the Cholesky factor of A_c = R A R^T in band storage, row i holding L(i, i - d) at
  // i * coarse_width_ + d for d = 0..coarse_band_ (coarse_width_ > coarse_band_, the band the
  // last solve measured); each thread's share of A_c before they are added (coarse_copies_);
  // per-thread coarse vectors.
  std::vector<Real> coarse_factor_, coarse_inv_diag_, coarse_copies_, coarse_partial_, coarse_work_;
  std::size_t coarse_rows_ = 0, coarse_band_ = 0, coarse_width_ = 1, coarse_stride_ = 0;
};

}  // namespace ringflow::mps
