#pragma once
// The pair terms of the SPH interaction pass, one small functor each (PySPH's equations, as value
// types): the pass (SphSolver::interact_with) computes a Pair once and hands it to each term in
// turn, so the terms read and test one by one while the compiler fuses them into one loop. A term
// that a scene does not use is switched off by its `on` flag (a branch the predictor learns).
// Signs: grad_i W_ij = (dx, dy, dz) f with (dx, dy, dz) = r_i - r_j; the terms return what i
// receives, j gets the opposite momentum and the same continuity rate. In 2D dz = 0, and a term
// leaves out its z products (each +-0: a sum it is added to, never -0, stays as it was).
#include <algorithm>
#include <cstdint>

#include "core/types.hpp"

namespace ringflow::sph {

// What every term of a pair reads.
struct Pair {
  Real dx, dy, dz, r2;
  Real f;                  // the kernel gradient factor at r
  Real dvx, dvy, dvz;      // v_i - v_j
  Real wdvx, wdvy, wdvz;   // v_i - u'_j, u'_j what j shows the laminar term (v_j, or a no-slip wall's u_w)
  Real vdotr;              // (v_i - v_j) . (r_i - r_j)
  Real inv_r2e;            // 1 / (r^2 + eta^2), eta^2 = 0.01 h^2
  Real rho_i, rho_j, inv_rho_i, inv_rho_j;
  Real linear;             // renormalised diffusion: (<grad rho>_i + <grad rho>_j) / 2 . (r_i - r_j)
  bool fluid_j;
};

// Continuity (Monaghan 1994, Eq. 5 form): d rho_i / dt = sum_j m (v_i - v_j) . grad_i W_ij,
// the same rate for j.
struct Continuity {
  Real m;
  Real rate(const Pair& p) const { return m * p.vdotr * p.f; }
};

// delta-SPH density diffusion between fluid particles: Molteni & Colagrossi 2009; Fourtakas
// et al. 2019 with the hydrostatic part of the density difference, rho0 g . (r_j - r_i) / c0^2
// (the Tait equation linearised about rho0), taken out; or Antuono et al. 2010 with the linear
// part from the renormalised density gradients of the pair, (<grad rho>_i + <grad rho>_j) / 2
// . (r_j - r_i), taken out (p.linear, computed by the pass). Adds to the rates of i and of j.
struct DensityDiffusion {
  bool on;
  bool fourtakas;
  Real coef;        // 2 delta h c0 m
  Real hx, hy, hz;  // rho0 g / c0^2
  bool renormalised = false;  // Antuono: p.linear holds the linear part
  template <bool ThreeD>
  void add(const Pair& p, Real& rate_i, Real& rate_j) const {
    if (!on || !p.fluid_j) return;
    Real d_rho = p.rho_j - p.rho_i;
    if (fourtakas) d_rho += ThreeD ? hx * p.dx + hy * p.dy + hz * p.dz : hx * p.dx + hy * p.dy;
    if (renormalised) d_rho += p.linear;
    const Real w = -coef * p.r2 * p.f * p.inv_r2e;  // > 0
    rate_i += w * d_rho * p.inv_rho_j;
    rate_j -= w * d_rho * p.inv_rho_i;
  }
};

// The momentum bracket -m (p_i/rho_i^2 + p_j/rho_j^2 + Pi_ij) grad_i W_ij: the Tait pressure's
// part (p / rho^2 precomputed per particle) ...
struct PressureBracket {
  Real bracket(Real pt_i, Real pt_j) const { return pt_i + pt_j; }
};

// ... and Monaghan's (1992) artificial viscosity Pi_ij = -alpha c0 mu / rho_bar for approaching
// pairs, mu = h (v_ij . r_ij) / (r^2 + eta^2); records the largest -mu (the time-step limit).
struct ArtificialViscosity {
  Real two_alpha_c0, h;  // 2 alpha c0: the 2 of rho_bar = (rho_i + rho_j) / 2, exact in the product
  void add(const Pair& p, Real& bracket, Real& mu_max) const {
    if (!(p.vdotr < 0.0)) return;
    const Real mu = h * p.vdotr * p.inv_r2e;
    bracket -= two_alpha_c0 * mu / (p.rho_i + p.rho_j);
    mu_max = std::max(mu_max, -mu);
  }
};

// Laminar viscosity (Lo & Shao 2002): sum_j m 4 nu (r_ij . grad W) / ((rho_i + rho_j)(r^2 + eta^2)) v_ij,
// with v_j what j shows the term (a no-slip wall's u_w, core/no_slip_wall.hpp).
struct LaminarViscosity {
  bool on;
  Real coef;  // 4 nu m
  void add(const Pair& p, Real& fx, Real& fy, Real& fz) const {
    if (!on) return;
    const Real scale = coef * p.r2 * p.f * p.inv_r2e / (p.rho_i + p.rho_j);
    fx += scale * p.wdvx;
    fy += scale * p.wdvy;
    fz += scale * p.wdvz;
  }
};

// The terms of one scene, in the order the pass applies them.
struct PairTerms {
  Continuity continuity;
  DensityDiffusion diffusion;
  PressureBracket pressure;
  ArtificialViscosity artificial_viscosity;
  LaminarViscosity laminar;
  Real m;  // particle mass: the momentum bracket's factor
};

}  // namespace ringflow::sph
