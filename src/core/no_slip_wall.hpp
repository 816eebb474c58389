#pragma once
// The no-slip wall of Adami, Hu & Adams (2012; "A generalized wall boundary condition for smoothed
// particle hydrodynamics", J. Comput. Phys. 231, 7057-7075), shared by the MPS and SPH viscous
// terms: a wall particle w shows the viscous term
//   u_w = 2 u_b - u~_w,   u~_w = sum_f W_wf u_f / sum_f W_wf        (their Eqs. 22 and 23)
// over the fluid particles f within the viscous term's reach, with that term's weight (MPS: the
// Laplacian's w(r, r_e); SPH: the kernel W). The mean and the wall velocity cancel at the wall's
// surface, half-way between the two, where a wall particle showing u_b (a constant extension)
// halves the shear that the first fluid layer feels.
// A moving body has no one u_b: its rigid motion u_b(x) = v + omega x (x - c) varies over the
// stencil. The rule is applied to the velocity relative to that motion, which is zero on the
// body's surface and, in rigid co-rotation, everywhere:
//   u_w = u_b(x_w) - sum_f W_wf (u_f - u_b(x_f)) / sum_f W_wf.
// For a wall at rest or in translation (u_b uniform) it is Adami's Eq. (22) itself; in rigid
// co-rotation it gives u_w = u_b(x_w) (nothing to correct), where 2 u_b(x_w) - u~_w would show
// omega x (x_w - x~_w) of spurious shear. A wall particle without fluid in reach keeps its own
// velocity. Static walls: u_b is the wall particle's own velocity.
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/bodies.hpp"
#include "core/particles.hpp"
#include "neighbor/cell_list.hpp"

namespace ringflow {

// What a wall or body particle shows the fluid's viscous term: its own velocity (the wall's, or
// the body's rigid motion u_b), or the no-slip extrapolation below.
enum class WallVelocity { Body, NoSlip };

// The sums gathered over a cell list (MPS, whose dummies have no neighbour row; SPH scatters them
// over its pair list instead, SphSolver::extrapolate_walls).
// Writes u_w into (wvx, wvy, wvz) for every wall, dummy and body particle, and the particle's own
// velocity for fluid particles, so that the viscous term reads one array for either kind.
// `cells` must be binned at positions no particle has moved from by more than (cell size -
// radius): then every fluid particle within `radius` is found. `states` (null: no bodies) are the
// body states of the step; `scratch` is a work array (no allocation once sized).
template <class Weight>
void extrapolate_no_slip_velocity(const ParticleSet& ps, CellList& cells, Real radius, const Weight& weight,
                                  const std::vector<BodyState>* states, std::vector<std::uint8_t>& scratch, Real* wvx,
                                  Real* wvy, Real* wvz) {
  const std::size_t n = ps.size();
  // A wall particle with no fluid in the cells the search scans (a dry hub, the tank's walls
  // above the water) skips it, with the same result.
  scratch.resize(n);
  for (std::size_t j = 0; j < n; ++j) scratch[j] = is_fluid(ps.kind[j]);
  cells.bin_sources(scratch.data());  // the searches below read the fluid alone, in the same order
  const Real* x = ps.x.data();
  const Real* y = ps.y.data();
  const Real* z = ps.z.data();
#pragma omp parallel for schedule(static)
  for (std::size_t j = 0; j < n; ++j) {
    wvx[j] = ps.vx[j];
    wvy[j] = ps.vy[j];
    wvz[j] = ps.vz[j];
    if (is_fluid(ps.kind[j])) continue;
    const Vec3 xj{x[j], y[j], z[j]};
    if (!cells.source_near(xj)) continue;
    const std::int32_t b = states ? ps.body[j] : -1;
    const BodyState* body = b >= 0 ? &(*states)[static_cast<std::size_t>(b)] : nullptr;
    Real sw = 0.0, sx = 0.0, sy = 0.0, sz = 0.0;
    cells.for_each_source_within(xj, radius, x, y, z, [&](std::uint32_t f) {
      const Real dx = x[f] - xj[0], dy = y[f] - xj[1], dz = z[f] - xj[2];
      const Real wf = weight(std::sqrt(dx * dx + dy * dy + dz * dz));
      // u_b at the fluid particle: the body's rigid motion there, or the wall's own velocity.
      const Vec3 ub = body ? body->velocity_at({x[f], y[f], z[f]}) : Vec3{ps.vx[j], ps.vy[j], ps.vz[j]};
      sw += wf;
      sx += wf * (ps.vx[f] - ub[0]);
      sy += wf * (ps.vy[f] - ub[1]);
      sz += wf * (ps.vz[f] - ub[2]);
    });
    if (sw <= 0.0) continue;
    wvx[j] -= sx / sw;
    wvy[j] -= sy / sw;
    wvz[j] -= sz / sw;
  }
}

}  // namespace ringflow
