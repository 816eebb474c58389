// Kernels, lattice constants and the MPS operators (Eq. 6-9) on ideal lattices.
#include <gtest/gtest.h>

#include <cmath>

#include "core/particles.hpp"
#include "kernels/registry.hpp"
#include "mps/lattice.hpp"
#include "mps/operators.hpp"
#include "mps/source_terms.hpp"
#include "neighbor/cell_list.hpp"

using namespace ringflow;

TEST(Kernels, StandardWeightFormAndClamp) {
  const auto w = kernels::make_mps_weight("standard", 0.01);
  EXPECT_DOUBLE_EQ(kernels::evaluate(w, 0.5, 2.1), 2.1 / 0.5 - 1.0);
  EXPECT_DOUBLE_EQ(kernels::evaluate(w, 2.1, 2.1), 0.0);        // zero at r_e
  EXPECT_NEAR(kernels::evaluate(w, 2.1 - 1e-9, 2.1), 0.0, 1e-8); // continuous across r_e
  EXPECT_DOUBLE_EQ(kernels::evaluate(w, 3.0, 2.1), 0.0);
  EXPECT_DOUBLE_EQ(kernels::evaluate(w, 0.0, 2.1), 2.1 / 0.01 - 1.0);  // clamped, finite
  EXPECT_DOUBLE_EQ(kernels::evaluate(w, 0.001, 2.1), 2.1 / 0.01 - 1.0);
  EXPECT_EQ(kernels::name_of(w), "standard");
}

TEST(Kernels, EveryKernelIsZeroAtTheRadiusPositiveAndDecreasingInside) {
  const Real re = 2.1;
  for (const auto& name : kernels::mps_weight_names()) {
    const auto w = kernels::make_mps_weight(name, 0.01);
    EXPECT_EQ(kernels::evaluate(w, re, re), 0.0) << name;
    EXPECT_EQ(kernels::evaluate(w, 1.5 * re, re), 0.0) << name;
    EXPECT_NEAR(kernels::evaluate(w, re * (1 - 1e-9), re), 0.0, 1e-7) << name << ": not continuous at r_e";
    Real previous = INFINITY;
    for (int k = 1; k < 200; ++k) {
      const Real r = re * k / 200.0;
      const Real v = kernels::evaluate(w, r, re);
      EXPECT_GT(v, 0.0) << name << " at r = " << r;
      EXPECT_LT(v, previous) << name << " not decreasing at r = " << r;
      previous = v;
    }
    EXPECT_TRUE(std::isfinite(kernels::evaluate(w, 0.0, re))) << name;
  }
}

TEST(Kernels, NonSingularKernelsAreFiniteAtZeroAndSmooth) {
  const Real re = 2.1;
  const auto hyperbolic = kernels::make_mps_weight("hyperbolic", 0.01);
  const auto cubic = kernels::make_mps_weight("cubic", 0.01);
  EXPECT_DOUBLE_EQ(kernels::evaluate(hyperbolic, 0.0, re), 6.0);  // q^3 - 6q + 6 at q = 0
  EXPECT_DOUBLE_EQ(kernels::evaluate(cubic, 0.0, re), 1.0);
  // The two branches of the hyperbolic kernel meet at q = 1 (r = r_e/2) with value 1 and slope -3.
  const Real h = 1e-7;
  const Real below = kernels::evaluate(hyperbolic, re / 2 - h, re), above = kernels::evaluate(hyperbolic, re / 2 + h, re);
  EXPECT_NEAR(below, 1.0, 1e-6);
  EXPECT_NEAR(above, 1.0, 1e-6);
  const Real dq = 2 * h * 2 / re;  // the step in q
  EXPECT_NEAR((above - below) / dq, -3.0, 1e-4);
  // The bit-mask selection gives each branch's value exactly, on either side of q = 1.
  for (const Real r : {0.05, 0.7, 1.0, 1.05, 1.3, 1.9, 2.09}) {
    const Real q = r * (2.0 / re), s = 2.0 - q;
    EXPECT_EQ(kernels::evaluate(hyperbolic, r, re), q < 1.0 ? q * q * q - 6.0 * q + 6.0 : s * s * s) << "r = " << r;
  }
  // The singular ones follow their formulas and are clamped.
  EXPECT_DOUBLE_EQ(kernels::evaluate(kernels::make_mps_weight("log", 0.01), 1.0, re), std::log(2.1));
  EXPECT_DOUBLE_EQ(kernels::evaluate(kernels::make_mps_weight("kondo", 0.01), 1.0, re), 2.1 + 1 / 2.1 - 2);
  EXPECT_DOUBLE_EQ(kernels::evaluate(kernels::make_mps_weight("log", 0.01), 0.0, re), std::log(210.0));
}

TEST(Kernels, RegistryRejectsUnknownNames) {
  EXPECT_THROW(kernels::make_mps_weight("no-such-kernel", 0.01), std::invalid_argument);
  const auto names = kernels::mps_weight_names();
  ASSERT_FALSE(names.empty());
  for (const auto& n : names) EXPECT_NO_THROW(kernels::make_mps_weight(n, 0.01));
}

TEST(Lattice, StandardKernelConstantsMatchHandSums) {
  const Real l0 = 0.008;
  const auto w = kernels::make_mps_weight("standard", 0.01 * l0);
  // 2D, r_e = 2.1 l0: 4 neighbours at l0, 4 at sqrt2 l0, 4 at 2 l0.
  const Real w1 = 2.1 - 1, w2 = 2.1 / std::sqrt(2.0) - 1, w3 = 2.1 / 2 - 1;
  const auto c = mps::lattice_constants(w, 2, l0, 2.1 * l0);
  EXPECT_NEAR(c.n0, 4 * (w1 + w2 + w3), 1e-12);
  EXPECT_NEAR(c.lambda, l0 * l0 * 4 * (w1 + 2 * w2 + 4 * w3) / (4 * (w1 + w2 + w3)), 1e-18);
  // 3D, r_e = 2.1 l0: 6 at 1, 12 at sqrt2, 8 at sqrt3, 6 at 2.
  const Real w4 = 2.1 / std::sqrt(3.0) - 1;
  const auto c3 = mps::lattice_constants(w, 3, l0, 2.1 * l0);
  EXPECT_NEAR(c3.n0, 6 * w1 + 12 * w2 + 8 * w4 + 6 * w3, 1e-12);
  // A larger radius holds more neighbours.
  EXPECT_GT(mps::lattice_constants(w, 2, l0, 3.1 * l0).n0, c.n0);
}

namespace {
struct LatticeFixture {
  ParticleSet ps;
  CellList cells;
  NeighborList nl;
  std::size_t centre = 0;
  LatticeFixture(int dim, int half, Real l0, Real radius) {
    const int kz = dim == 3 ? half : 0;
    for (int k = -kz; k <= kz; ++k)
      for (int j = -half; j <= half; ++j)
        for (int i = -half; i <= half; ++i) {
          if (i == 0 && j == 0 && k == 0) centre = ps.size();
          ps.add({i * l0 + 0.1, j * l0 - 0.2, k * l0 + 0.05}, ParticleKind::Fluid);
        }
    cells.build(ps.x.data(), ps.y.data(), ps.z.data(), ps.size(), radius, dim);
    cells.neighbor_list(ps.x.data(), ps.y.data(), ps.z.data(), radius, nl);
  }
};

void check_operators(int dim) {
  const Real l0 = 0.01;
  for (const auto& name : kernels::mps_weight_names())
  for (const Real re_l0 : {2.1, 3.1, 4.0}) {
    SCOPED_TRACE(name + ", r_e = " + std::to_string(re_l0) + " l0");
    const Real re = re_l0 * l0;
    LatticeFixture f(dim, 6, l0, re);
    const auto w = kernels::make_mps_weight(name, 0.01 * l0);
    const auto c = mps::lattice_constants(w, dim, l0, re);
    const std::size_t n = f.ps.size();
    std::vector<Real> nd(n);
    mps::number_density_all(f.ps, f.nl, w, re, nd.data());
    EXPECT_NEAR(nd[f.centre], c.n0, 1e-10 * c.n0) << "n0, re = " << re_l0;

    // Gradient of a linear field is exact on the lattice (Eq. 8).
    std::vector<Real> phi(n), gx(n), gy(n), gz(n);
    for (std::size_t i = 0; i < n; ++i) phi[i] = 3.0 * f.ps.x[i] - 2.0 * f.ps.y[i] + (dim == 3 ? 5.0 * f.ps.z[i] : 0.0) + 7.0;
    mps::gradient_all(f.ps, f.nl, w, re, c.n0, dim, phi.data(), mps::GradientForm{}, gx.data(), gy.data(), gz.data());
    EXPECT_NEAR(gx[f.centre], 3.0, 1e-9);
    EXPECT_NEAR(gy[f.centre], -2.0, 1e-9);
    EXPECT_NEAR(gz[f.centre], dim == 3 ? 5.0 : 0.0, 1e-9);

    // Laplacian of a quadratic field is exact on the lattice (Eq. 9, lambda by definition).
    std::vector<Real> lap(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Real x = f.ps.x[i], y = f.ps.y[i], z = f.ps.z[i];
      phi[i] = x * x + 2.0 * y * y + (dim == 3 ? 3.0 * z * z : 0.0) + x * y;
    }
    mps::laplacian_all(f.ps, f.nl, w, re, c.n0, c.lambda, dim, phi.data(), lap.data());
    // MPS's isotropic Laplacian gives the trace: 2 + 4 (+ 6 in 3D).
    EXPECT_NEAR(lap[f.centre], dim == 3 ? 12.0 : 6.0, 1e-6);
  }
}
}  // namespace

TEST(MpsOperators, LatticeExactness2D) { check_operators(2); }
TEST(MpsOperators, LatticeExactness3D) { check_operators(3); }

TEST(MpsOperators, MinimumPressureGradientIsRepulsive) {
  // With phi_hat = min over the neighbours, every term of Eq. (8) points from i towards
  // neighbours with higher pressure, so -grad p pushes i away from them.
  const Real l0 = 0.01, re = 2.1 * l0;
  LatticeFixture f(2, 4, l0, re);
  const auto w = kernels::make_mps_weight("standard", 0.01 * l0);
  const auto c = mps::lattice_constants(w, 2, l0, re);
  const std::size_t n = f.ps.size();
  std::vector<Real> p(n, 100.0), gx(n), gy(n), gz(n);
  for (std::size_t i = 0; i < n; ++i)
    if (f.ps.x[i] > f.ps.x[f.centre] + 0.5 * l0) p[i] = 1000.0;  // high pressure on the right
  mps::gradient_all(f.ps, f.nl, w, re, c.n0, 2, p.data(), mps::GradientForm{true, false}, gx.data(), gy.data(), gz.data());
  EXPECT_GT(gx[f.centre], 0.0);
  EXPECT_NEAR(gy[f.centre], 0.0, 1e-9);
}

namespace {
// A lattice cut at the centre particle's row: everything above it removed, as at a free surface
// (or, seen from the fluid, a wall whose dummy rows the gradient leaves out).
struct TruncatedLattice {
  ParticleSet ps;
  NeighborList nl;
  std::size_t centre = 0;
  TruncatedLattice(int dim, Real l0, Real radius) {
    const int half = 4, kz = dim == 3 ? half : 0;
    for (int k = -kz; k <= kz; ++k)
      for (int j = -half; j <= 0; ++j)
        for (int i = -half; i <= half; ++i) {
          if (i == 0 && j == 0 && k == 0) centre = ps.size();
          ps.add({i * l0, j * l0, k * l0}, ParticleKind::Fluid);
        }
    CellList cells;
    cells.build(ps.x.data(), ps.y.data(), ps.z.data(), ps.size(), radius, dim);
    cells.neighbor_list(ps.x.data(), ps.y.data(), ps.z.data(), radius, nl);
  }
};
}  // namespace

TEST(MpsOperators, CorrectedGradientIsExactWhereTheNeighbourhoodIsTruncated) {
  // Eq. (8) on a one-sided neighbourhood gets a linear field's normal derivative wrong (half of it
  // on a half plane); the moment-matrix correction (Khayyer & Gotoh 2011) with phi_hat = phi_i
  // reproduces it exactly, in 2D and 3D and for every kernel.
  const Real l0 = 0.01;
  for (const int dim : {2, 3})
    for (const auto& name : kernels::mps_weight_names()) {
      SCOPED_TRACE(name + ", " + std::to_string(dim) + "D");
      const Real re = 2.1 * l0;
      TruncatedLattice f(dim, l0, re);
      const auto w = kernels::make_mps_weight(name, 0.01 * l0);
      const auto c = mps::lattice_constants(w, dim, l0, re);
      const std::size_t n = f.ps.size();
      std::vector<Real> phi(n), gx(n), gy(n), gz(n);
      for (std::size_t i = 0; i < n; ++i) phi[i] = 3.0 * f.ps.x[i] - 2.0 * f.ps.y[i] + (dim == 3 ? 5.0 * f.ps.z[i] : 0.0);
      mps::gradient_all(f.ps, f.nl, w, re, c.n0, dim, phi.data(), mps::GradientForm{false, true}, gx.data(), gy.data(),
                        gz.data());
      EXPECT_NEAR(gx[f.centre], 3.0, 1e-9);
      EXPECT_NEAR(gy[f.centre], -2.0, 1e-9);
      EXPECT_NEAR(gz[f.centre], dim == 3 ? 5.0 : 0.0, 1e-9);
      mps::gradient_all(f.ps, f.nl, w, re, c.n0, dim, phi.data(), mps::GradientForm{}, gx.data(), gy.data(), gz.data());
      EXPECT_GT(std::fabs(gy[f.centre] + 2.0), 0.5) << "Eq. (8) uncorrected is off by about half at a surface";
    }
}

TEST(MpsOperators, GradientCorrectionKeepsEquationEightWhereTheMomentMatrixIsSingular) {
  // A particle whose neighbours all lie on one line has no gradient across it: the correction
  // falls back to d/n0 instead of dividing by a vanishing determinant.
  const Real l0 = 0.01, re = 2.1 * l0;
  ParticleSet ps;
  for (int i = -2; i <= 2; ++i) ps.add({i * l0, 0.0, 0.0}, ParticleKind::Fluid);
  CellList cells;
  NeighborList nl;
  cells.build(ps.x.data(), ps.y.data(), ps.z.data(), ps.size(), re, 2);
  cells.neighbor_list(ps.x.data(), ps.y.data(), ps.z.data(), re, nl);
  const auto w = kernels::make_mps_weight("standard", 0.01 * l0);
  const auto c = mps::lattice_constants(w, 2, l0, re);
  std::vector<Real> phi(ps.size()), plain(ps.size()), corrected(ps.size()), gy(ps.size()), gz(ps.size());
  for (std::size_t i = 0; i < ps.size(); ++i) phi[i] = 4.0 * ps.x[i];
  mps::gradient_all(ps, nl, w, re, c.n0, 2, phi.data(), mps::GradientForm{}, plain.data(), gy.data(), gz.data());
  mps::gradient_all(ps, nl, w, re, c.n0, 2, phi.data(), mps::GradientForm{false, true}, corrected.data(), gy.data(),
                    gz.data());
  for (std::size_t i = 0; i < ps.size(); ++i) {
    EXPECT_TRUE(std::isfinite(corrected[i]));
    EXPECT_DOUBLE_EQ(corrected[i], plain[i]);
  }
}

// Eq. (11) in its variable-step form (mps/source_terms.hpp): for a constant step it is the printed
// equation; for a number density that changes at a steady rate, its second difference is zero
// whatever the ratio of the two steps (the printed form, read with the current step only, is not:
// a step cut to a quarter multiplied the history term by 16 and made the pump slice's pressure jump).
TEST(MpsSources, KondoKoshizukaIsEquationElevenAtAConstantStepAndExactForASteadyRate) {
  const mps::KondoKoshizukaSource kk{0.5, 0.05};
  const double n0 = 6.5, nk = 6.47, nk1 = 6.52, ns = 6.41, dt = 2e-4;
  const double printed = ((ns - 2.0 * nk + nk1) + 0.5 * (nk - nk1) + 0.05 * (nk - n0)) / (n0 * dt * dt);
  EXPECT_NEAR(kk.rhs(ns, nk, nk1, n0, kk.scale(dt, dt)), printed, 1e-9 * std::abs(printed));
  EXPECT_NEAR(kk.rhs(ns, nk, nk1, n0, kk.scale(dt, 0.0)), printed, 1e-9 * std::abs(printed));  // first step: r = 1

  const mps::KondoKoshizukaSource second_difference{0.0, 0.0};
  const double rate = -40.0;  // dn/dt [1/s]
  for (const double ratio : {0.25, 1.0, 3.0}) {
    const double dt_last = 1e-4, step = ratio * dt_last;
    const double n_k1 = 6.5, n_k = n_k1 + rate * dt_last, n_star = n_k + rate * step;
    EXPECT_NEAR(second_difference.rhs(n_star, n_k, n_k1, n0, second_difference.scale(step, dt_last)), 0.0, 1e-6) << ratio;
    // The printed form sees a spurious acceleration of the density when the step changes.
    const double printed_form = (n_star - 2.0 * n_k + n_k1) / (n0 * step * step);
    if (ratio != 1.0) EXPECT_GT(std::abs(printed_form), 1e3) << ratio;
  }
  // The history term scales with r: halving the step halves its share of n0 dt^2 times the source.
  const mps::KondoKoshizukaSource damping{0.5, 0.0};
  const double d1 = damping.rhs(nk, nk, nk1, n0, damping.scale(dt, dt)) * dt * dt;
  const double d2 = damping.rhs(nk, nk, nk1, n0, damping.scale(0.5 * dt, dt)) * (0.25 * dt * dt);
  EXPECT_NEAR(d2, 0.5 * d1, 1e-12);
}
