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

enum class Preconditioner { Jacobi, IncompleteCholesky };
std::string_view preconditioner_name(Preconditioner p);

struct CsrMatrix {
  std::size_t rows = 0;
  std::vector<std::int32_t> row_ptr;  // rows + 1
  std::vector<std::int32_t> col;      // diagonal included; sorted within each row for IC(0)
  std::vector<Real> val;
  void multiply(const Real* x, Real* y) const;  // y = A x
};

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

  // Solves A x = b; x holds the initial guess (warm start) on entry.
  SolveStats solve(const CsrMatrix& a, const std::vector<Real>& b, std::vector<Real>& x);

 private:
  void factorize(const CsrMatrix& a);
  void apply_preconditioner(const CsrMatrix& a, const Real* r, Real* z);

  std::vector<Real> r_, z_, p_, q_, inv_diag_;
  std::vector<Real> ic_val_;          // IC(0) factor L on the lower pattern of A (row storage)
  std::vector<std::int32_t> ic_diag_; // position of the diagonal in each row
  std::vector<Real> ic_inv_diag_;     // 1 / L_ii
  std::vector<std::int32_t> ic_pos_;  // factorisation scratch: column -> position in the current row
};

}  // namespace ringflow::mps
