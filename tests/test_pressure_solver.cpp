// The preconditioned CG against Eigen's direct solver on Poisson-like SPD matrices.
#include <gtest/gtest.h>

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <cmath>
#include <numeric>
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

// The grid points of poisson(m, .) as particles at unit spacing, aggregated into squares of
// `size` (the two-level preconditioner's coarse space).
CoarseSpace grid_aggregates(int m, Real size) {
  std::vector<Real> x, y, z;
  std::vector<std::uint32_t> particle;
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < m; ++i) {
      particle.push_back(static_cast<std::uint32_t>(x.size()));
      x.push_back(i);
      y.push_back(j);
      z.push_back(0.0);
    }
  CoarseSpace coarse;
  aggregate_by_cells(x.data(), y.data(), z.data(), particle.data(), particle.size(), size, 2, coarse);
  return coarse;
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
  const auto coarse = grid_aggregates(30, 3.5);
  std::mt19937 rng(4);
  std::uniform_real_distribution<Real> u(-1, 1);
  std::vector<Real> b(a.rows), x(a.rows, 0.0);
  for (auto& v : b) v = u(rng);
  PcgSolver pcg;
  pcg.preconditioner = GetParam();
  pcg.tolerance = 1e-10;
  const auto stats = pcg.solve(a, b, x, &coarse);
  EXPECT_TRUE(stats.converged);
  EXPECT_LE(stats.residual, 1e-10);
  const auto ref = reference_solution(a, b);
  for (std::size_t i = 0; i < a.rows; ++i) EXPECT_NEAR(x[i], ref[static_cast<int>(i)], 1e-7 * ref.cwiseAbs().maxCoeff());
}

TEST_P(PcgPreconditioners, WarmStartNeedsFewerIterations) {
  const auto a = poisson(30, 0.01);
  const auto coarse = grid_aggregates(30, 3.5);
  std::vector<Real> b(a.rows, 1.0), cold(a.rows, 0.0);
  PcgSolver pcg;
  pcg.preconditioner = GetParam();
  const auto first = pcg.solve(a, b, cold, &coarse);
  std::vector<Real> warm = cold;
  for (auto& v : b) v *= 1.001;  // a slightly different right-hand side, as in the next step
  const auto second = pcg.solve(a, b, warm, &coarse);
  EXPECT_TRUE(second.converged);
  EXPECT_LT(second.iterations, first.iterations);
}

INSTANTIATE_TEST_SUITE_P(All, PcgPreconditioners,
                         ::testing::Values(Preconditioner::Jacobi, Preconditioner::IncompleteCholesky,
                                           Preconditioner::TwoLevel));

// The MPS Laplacian (Eq. 9 with the standard kernel w = r_e / r - 1, r_e = 3.1 spacings) of an
// m x m lattice at unit spacing, as the pressure system of a resting column in a tank has it: the
// lattice points above the top row are the free surface (Dirichlet, p = 0: they add to the
// diagonal only), and the sides and the bottom have no neighbours beyond them (walls).
CsrMatrix mps_column(int m) {
  CsrMatrix a;
  a.rows = static_cast<std::size_t>(m * m);
  a.row_ptr.push_back(0);
  const Real re = 3.1;
  const int reach = 3;
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < m; ++i) {
      Real diag = 0.0;
      for (int dj = -reach; dj <= reach; ++dj)
        for (int di = -reach; di <= reach; ++di) {
          const Real r = std::sqrt(static_cast<Real>(di * di + dj * dj));
          if (r == 0.0 || r >= re) continue;
          const Real w = re / r - 1.0;
          const int ii = i + di, jj = j + dj;
          if (jj >= m) diag += w;  // a surface point
          if (ii < 0 || jj < 0 || ii >= m || jj >= m) continue;
          diag += w;
          a.col.push_back(jj * m + ii);
          a.val.push_back(-w);
        }
      a.col.push_back(j * m + i);
      a.val.push_back(diag);
      a.row_ptr.push_back(static_cast<std::int32_t>(a.col.size()));
    }
  return a;
}

TEST(Pcg, TwoLevelNeedsTwoFifthsOfJacobisIterations) {
  // The coarse correction removes the smooth error that Jacobi leaves to the outer iterations: on
  // the pressure system of a 40 x 40 column (1,600 rows: the parallel path where two threads
  // exist), with squares of 3.5 spacings, two fifths of Jacobi's iterations or fewer (78 against 30
  // at this tolerance, with numpy), and the same solution. The 2D dam breaks at 1e-5: 14 against
  // 45 (standard MPS), 15 against 59 (the default). With Dirichlet points on every side (a
  // better-conditioned system) the gain is smaller: 38 against 27.
  const auto a = mps_column(40);
  const auto coarse = grid_aggregates(40, 3.5);
  EXPECT_EQ(coarse.count, 144u);  // 12 x 12 squares (11 of 3.5 and a last one of 0.5)
  std::vector<Real> b(a.rows, 1.0), x1(a.rows, 0.0), x2(a.rows, 0.0);
  PcgSolver jacobi, two_level;
  jacobi.tolerance = two_level.tolerance = 1e-8;
  two_level.preconditioner = Preconditioner::TwoLevel;
  const auto sj = jacobi.solve(a, b, x1);
  const auto st = two_level.solve(a, b, x2, &coarse);
  ASSERT_TRUE(sj.converged);
  ASSERT_TRUE(st.converged);
  EXPECT_LE(5 * st.iterations, 2 * sj.iterations) << st.iterations << " against " << sj.iterations;
  const auto ref = reference_solution(a, b);
  for (std::size_t i = 0; i < a.rows; ++i) EXPECT_NEAR(x2[i], ref[static_cast<int>(i)], 1e-6 * ref.cwiseAbs().maxCoeff());
}

TEST(Pcg, TwoLevelWidensItsBandWhenTheCoarseCouplingsReachFurther) {
  // The coarse factor's storage is sized from the last solve's band; a system whose aggregates
  // couple further apart (smaller squares: more of them per layer) must repeat the pass wider and
  // still give the direct solution, and a narrower one after it must not read a stale band.
  const auto a = poisson(36, 0.0);
  std::vector<Real> b(a.rows);
  for (std::size_t i = 0; i < b.size(); ++i) b[i] = std::sin(0.37 * static_cast<Real>(i));
  const auto ref = reference_solution(a, b);
  PcgSolver pcg;
  pcg.preconditioner = Preconditioner::TwoLevel;
  pcg.tolerance = 1e-11;
  for (const Real size : {9.0, 1.5, 9.0}) {
    const auto coarse = grid_aggregates(36, size);
    std::vector<Real> x(a.rows, 0.0);
    ASSERT_TRUE(pcg.solve(a, b, x, &coarse).converged) << size;
    for (std::size_t i = 0; i < a.rows; ++i) ASSERT_NEAR(x[i], ref[static_cast<int>(i)], 1e-8 * ref.cwiseAbs().maxCoeff()) << size;
  }
}

TEST(Pcg, TwoLevelRefusesAMissingCoarseSpace) {
  const auto a = poisson(5, 0.0);
  std::vector<Real> b(a.rows, 1.0), x(a.rows, 0.0);
  PcgSolver pcg;
  pcg.preconditioner = Preconditioner::TwoLevel;
  EXPECT_THROW(pcg.solve(a, b, x), std::logic_error);
  CoarseSpace wrong = grid_aggregates(4, 2.0);  // 16 rows for a 25-row matrix
  EXPECT_THROW(pcg.solve(a, b, x, &wrong), std::logic_error);
}

TEST(Pcg, TwoLevelRejectsNonPositiveDiagonal) {
  auto a = poisson(5, 0.0);
  a.val[static_cast<std::size_t>(a.row_ptr[2] + 1)] = 0.0;
  const auto coarse = grid_aggregates(5, 2.0);
  std::vector<Real> b(a.rows, 1.0), x(a.rows, 0.0);
  PcgSolver pcg;
  pcg.preconditioner = Preconditioner::TwoLevel;
  EXPECT_THROW(pcg.solve(a, b, x, &coarse), NumericalError);
}

TEST(CoarseSpace, NumbersCellsWithTheLongestAxisSlowest) {
  // Six points on a 3 x 2 arrangement of unit cells, wider than tall: x (the longer extent) is the
  // slow index, so the cells are numbered column by column.
  const std::vector<Real> x{0.0, 2.5, 1.2, 0.3, 2.9, 1.4}, y{0.0, 0.4, 1.5, 1.7, 1.1, 0.6}, z(6, 0.0);
  const std::vector<std::uint32_t> rows{0, 1, 2, 3, 4, 5};
  CoarseSpace c;
  aggregate_by_cells(x.data(), y.data(), z.data(), rows.data(), rows.size(), 1.0, 2, c);
  EXPECT_EQ(c.count, 6u);
  // cell (ix, iy) -> 2 ix + iy
  EXPECT_EQ(c.aggregate, (std::vector<std::int32_t>{0, 4, 3, 1, 5, 2}));
  // A subset leaves cells empty: they get no number, the rest keep their order.
  const std::vector<std::uint32_t> some{4, 0, 5};
  aggregate_by_cells(x.data(), y.data(), z.data(), some.data(), some.size(), 1.0, 2, c);
  EXPECT_EQ(c.count, 3u);
  EXPECT_EQ(c.aggregate, (std::vector<std::int32_t>{2, 0, 1}));
}

TEST(CoarseSpace, FarApartClustersNumberAsADenseGridWould) {
  // Two clusters 1e6 cells apart: the grid would hold 1e6 cells for 8 rows, so the keys are sorted
  // instead; the numbering is the same as for the clusters side by side.
  std::vector<Real> x, y, z;
  for (const Real shift : {0.0, 1.0e6})
    for (int k = 0; k < 4; ++k) {
      x.push_back(shift + 0.5 + (k % 2));
      y.push_back(0.5 + 2.0 * (k / 2));
      z.push_back(0.25 * k);
    }
  std::vector<std::uint32_t> rows(x.size());
  std::iota(rows.begin(), rows.end(), 0u);
  CoarseSpace far;
  aggregate_by_cells(x.data(), y.data(), z.data(), rows.data(), rows.size(), 1.0, 3, far);
  for (std::size_t i = 4; i < x.size(); ++i) x[i] -= 1.0e6 - 10.0;
  CoarseSpace near;
  aggregate_by_cells(x.data(), y.data(), z.data(), rows.data(), rows.size(), 1.0, 3, near);
  EXPECT_EQ(far.count, 8u);
  EXPECT_EQ(far.count, near.count);
  EXPECT_EQ(far.aggregate, near.aggregate);
  const std::vector<Real> bad{std::nan("")};
  const std::vector<std::uint32_t> one{0};
  EXPECT_THROW(aggregate_by_cells(bad.data(), bad.data(), bad.data(), one.data(), 1, 1.0, 2, far), NumericalError);
}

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
  EXPECT_EQ(preconditioner_name(Preconditioner::TwoLevel), "two-level");
}
