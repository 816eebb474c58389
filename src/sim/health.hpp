#pragma once
// The per-step health check of a run: NaN, a fluid speed past the limit, a fluid particle
// through a tank wall (a numerical failure), or over the top of a wall (lost, counted).
#include <cstdint>
#include <string>
#include <vector>

#include "core/particles.hpp"
#include "sim/scene_builder.hpp"

namespace ringflow {

enum class Place { Inside, InWall, Lost, Breach };

// Inside: within a tank (up to l0 past its inner faces, i.e. not past the wall layer) or above it
// and its walls. InWall: in the dummy layers behind a wall's wall layer (still in the domain; the
// collision model can push it back). Lost: above the top of a tank's walls and past their outer
// face. Breach: out of the domain through a wall.
Place classify(const std::vector<TankRegion>& tanks, Real l0, int dimension, Real x, Real y, Real z);

struct HealthReport {
  bool ok = true;
  std::string message;       // what, where (set when !ok)
  std::size_t lost = 0;      // particles flagged in `lost_flag`
  std::size_t in_wall = 0;   // fluid particles inside the dummy layers of a wall
  bool not_finite = false;   // the failure is a NaN/inf (its position is then unknown)
  std::uint32_t id = 0;      // id of the failing particle
};

// Checks the fluid particles; `lost_flag` (resized to the particle count, capacity kept) marks
// the lost ones.
HealthReport check_health(const ParticleSet& ps, const std::vector<TankRegion>& tanks, Real spacing, int dimension,
                          Real speed_limit, std::vector<std::uint8_t>& lost_flag);

// check_health and, in the same parallel region, what the run needs of the state a good step
// leaves: the fluid's largest squared speed and its sum of squared speeds (Simulation::fluid_stats:
// each thread sums its static share in index order, as fluid_stats did), and, if every check
// passed and `keep` is set, a copy of `columns` into `last_good` (which until then holds the
// state before the step, for a failure to restore): every column, or, where last_good already
// holds the particles in the same layout, only those the step may have written (the caller's
// MethodSolver::changed_columns(); last_good is then resized never). Where a check fails, the report is
// check_health's own (run again on one thread: the first failing particle in index order, and its
// message).
struct StepAudit {
  HealthReport health;
  Real max_speed2 = 0.0;
  Real speed2_sum = 0.0;
  bool copied = false;  // last_good now holds the audited state
};
StepAudit audit_step(const ParticleSet& ps, const std::vector<TankRegion>& tanks, Real spacing, int dimension,
                     Real speed_limit, std::vector<std::uint8_t>& lost_flag, bool keep, ParticleSet& last_good,
                     ColumnSet columns = kAllColumns);

std::string format_point(Real x, Real y, Real z, int dimension);

}  // namespace ringflow
