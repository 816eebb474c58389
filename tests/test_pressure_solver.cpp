// The preconditioned CG against Eigen's direct solver on Poisson-like SPD matrices.
#include <gtest/gtest.h>

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <random>

#include "mps/pressure_solver.hpp"

using namespace ringflow;
using namespace ringflow::mps;

namespace {
// 5-point Laplacian on an m x m grid with Dirichlet borders plus `shift` on the diagonal,
// columns sorted (the layout the MPS assembly produces).
CsrMatrix poisson(int m, Real shift) {
  CsrMatrix a;
  a.rows = static_cast<std::size_t>(m * m);
  a.row_ptr.push_back(0);
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < m; ++i) {
      const int r = j * m + i;
      auto add = [&](int c, Real v) { a.col.push_back(c); a.val.push_back(v); };
      if (j > 0) add(r - m, -1.0);
      if (i > 0) add(r - 1, -1.0);
      add(r, 4.0 + shift);
      if (i + 1 < m) add(r + 1, -1.0);
      if (j + 1 < m) add(r + m, -1.0);
      a.row_ptr.push_back(static_cast<std::int32_t>(a.col.size()));
    }
  return a;
}

Eigen::VectorXd reference_solution(const CsrMatrix& a, const std::vector<Real>& b) {
  std::vector<Eigen::Triplet<double>> t;
  for (std::size_t i = 0; i < a.rows; ++i)
    for (auto k = a.row_ptr[i]; k < a.row_ptr[i + 1]; ++k) t.emplace_back(static_cast<int>(i), a.col[k], a.val[k]);
  Eigen::SparseMatrix<double> m(static_cast<int>(a.rows), static_cast<int>(a.rows));
  m.setFromTriplets(t.begin(), t.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(m);
  return ldlt.solve(Eigen::Map<const Eigen::VectorXd>(b.data(), static_cast<int>(b.size())));
}
}  // namespace

class PcgPreconditioners : public ::testing::TestWithParam<Preconditioner> {};

TEST_P(PcgPreconditioners, MatchesDirectSolve) {
  const auto a = poisson(30, 0.0);
  std::mt19937 rng(4);
  std::uniform_real_distribution<Real> u(-1, 1);
  std::vector<Real> b(a.rows), x(a.rows, 0.0);
  for (auto& v : b) v = u(rng);
  PcgSolver pcg;
  pcg.preconditioner = GetParam();
  pcg.tolerance = 1e-10;
  const auto stats = pcg.solve(a, b, x);
  EXPECT_TRUE(stats.converged);
  EXPECT_LE(stats.residual, 1e-10);
  const auto ref = reference_solution(a, b);
  for (std::size_t i = 0; i < a.rows; ++i) EXPECT_NEAR(x[i], ref[static_cast<int>(i)], 1e-7 * ref.cwiseAbs().maxCoeff());
}

TEST_P(PcgPreconditioners, WarmStartNeedsFewerIterations) {
  const auto a = poisson(30, 0.01);
  std::vector<Real> b(a.rows, 1.0), cold(a.rows, 0.0);
  PcgSolver pcg;
  pcg.preconditioner = GetParam();
  const auto first = pcg.solve(a, b, cold);
  std::vector<Real> warm = cold;
  for (auto& v : b) v *= 1.001;  // a slightly different right-hand side, as in the next step
  const auto second = pcg.solve(a, b, warm);
  EXPECT_TRUE(second.converged);
  EXPECT_LT(second.iterations, first.iterations);
}

INSTANTIATE_TEST_SUITE_P(Both, PcgPreconditioners,
                         ::testing::Values(Preconditioner::Jacobi, Preconditioner::IncompleteCholesky));

TEST(Pcg, IncompleteCholeskyConvergesFasterThanJacobi) {
  const auto a = poisson(40, 0.0);
  std::vector<Real> b(a.rows, 1.0), x1(a.rows, 0.0), x2(a.rows, 0.0);
  PcgSolver jacobi, ic;
  ic.preconditioner = Preconditioner::IncompleteCholesky;
  const auto sj = jacobi.solve(a, b, x1);
  const auto si = ic.solve(a, b, x2);
  EXPECT_TRUE(sj.converged);
  EXPECT_TRUE(si.converged);
  EXPECT_LT(si.iterations, sj.iterations);
}

TEST(Pcg, ReportsNonConvergence) {
  const auto a = poisson(40, 0.0);
  std::vector<Real> b(a.rows, 1.0), x(a.rows, 0.0);
  PcgSolver pcg;
  pcg.max_iterations = 3;
  const auto s = pcg.solve(a, b, x);
  EXPECT_FALSE(s.converged);
  EXPECT_EQ(s.iterations, 3);
  EXPECT_GT(s.residual, 1e-3);
}

TEST(Pcg, RejectsNonPositiveDiagonal) {
  auto a = poisson(5, 0.0);
  a.val[static_cast<std::size_t>(a.row_ptr[2] + 1)] = 0.0;  // diagonal of row 2 (after its left neighbour)
  std::vector<Real> b(a.rows, 1.0), x(a.rows, 0.0);
  PcgSolver pcg;
  EXPECT_THROW(pcg.solve(a, b, x), NumericalError);
}

TEST(Pcg, IncompleteCholeskyRefusesARowOutOfOrderAndJacobiTakesIt) {
  // The IC(0) factor reads the earlier rows through the columns left of the diagonal; with a row
  // out of order it would read entries not yet computed (the MPS assembly sorts its rows for IC(0)
  // only). Jacobi does not care about the order and gives the same solution.
  auto a = poisson(6, 0.1);
  const std::vector<Real> b(a.rows, 1.0);
  std::vector<Real> sorted(a.rows, 0.0), shuffled(a.rows, 0.0);
  PcgSolver jacobi;
  jacobi.tolerance = 1e-12;
  ASSERT_TRUE(jacobi.solve(a, b, sorted).converged);
  const std::size_t r = 10, first = static_cast<std::size_t>(a.row_ptr[r]), last = static_cast<std::size_t>(a.row_ptr[r + 1]) - 1;
  std::swap(a.col[first], a.col[last]);
  std::swap(a.val[first], a.val[last]);
  ASSERT_TRUE(jacobi.solve(a, b, shuffled).converged);
  for (std::size_t i = 0; i < a.rows; ++i) EXPECT_NEAR(sorted[i], shuffled[i], 1e-10);
  PcgSolver ic;
  ic.preconditioner = Preconditioner::IncompleteCholesky;
  std::vector<Real> x(a.rows, 0.0);
  EXPECT_THROW(ic.solve(a, b, x), std::logic_error);
}

TEST(Pcg, NamesItsPreconditioners) {
  EXPECT_EQ(preconditioner_name(Preconditioner::Jacobi), "jacobi");
  EXPECT_EQ(preconditioner_name(Preconditioner::IncompleteCholesky), "incomplete-cholesky");
}
