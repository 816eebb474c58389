#include "sim/health.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/format.hpp"

namespace ringflow {

Place classify(const std::vector<TankRegion>& tanks, Real l0, int d, Real x, Real y, Real z) {
  if (tanks.empty()) return Place::Inside;
  bool lost = false, in_wall = false;
  for (const auto& t : tanks) {
    const bool in_x = x >= t.min[0] - l0 && x <= t.max[0] + l0;
    const bool in_z = d == 2 || (z >= t.min[2] - l0 && z <= t.max[2] + l0);
    const Real w = t.wall_depth;
    const bool within_x = x >= t.min[0] - w && x <= t.max[0] + w;  // inside the walls' outer faces
    const bool within_z = d == 2 || (z >= t.min[2] - w && z <= t.max[2] + w);
    if (y <= t.max[1]) {
      if (in_x && in_z && y >= t.min[1] - l0) return Place::Inside;
      if (within_x && within_z && y >= t.min[1] - w) in_wall = true;
      // Just below the top edge and outside the walls: it came over the top in this step.
      else if (y > t.max[1] - l0 && y >= t.min[1]) lost = true;
      continue;
    }
    // Above the top of the side walls: fine over the tank and its walls, lost once past them.
    if (within_x && within_z) return Place::Inside;
    lost = true;
  }
  if (in_wall) return Place::InWall;
  return lost ? Place::Lost : Place::Breach;
}

std::string format_point(Real x, Real y, Real z, int d) { return format_vector({x, y, z}, d, "()", 4) + " m"; }

namespace {
enum class Verdict { Fine, NotFinite, TooFast, Breach, Lost, InWall };

// The checks of one fluid particle, v2 its squared speed, in the order they are reported: shared
// by check_health (the first failure, named) and audit_step (the parallel pass).
Verdict check_particle(const ParticleSet& ps, std::size_t i, Real v2, const std::vector<TankRegion>& tanks, Real l0,
                       int d, Real limit2) {
  if (!std::isfinite(ps.x[i] + ps.y[i] + ps.z[i] + v2 + ps.p[i])) return Verdict::NotFinite;
  if (v2 > limit2) return Verdict::TooFast;
  switch (classify(tanks, l0, d, ps.x[i], ps.y[i], ps.z[i])) {
    case Place::Breach: return Verdict::Breach;
    case Place::Lost: return Verdict::Lost;
    case Place::InWall: return Verdict::InWall;
    case Place::Inside: break;
  }
  return Verdict::Fine;
}

bool fails(Verdict v) { return v == Verdict::NotFinite || v == Verdict::TooFast || v == Verdict::Breach; }
}  // namespace

HealthReport check_health(const ParticleSet& ps, const std::vector<TankRegion>& tanks, Real l0, int d,
                          Real speed_limit, std::vector<std::uint8_t>& lost_flag) {
  HealthReport h;
  lost_flag.assign(ps.size(), 0);
  const Real limit2 = speed_limit * speed_limit;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (!is_fluid(ps.kind[i])) continue;
    const Real v2 = ps.vx[i] * ps.vx[i] + ps.vy[i] * ps.vy[i] + ps.vz[i] * ps.vz[i];
    const Verdict verdict = check_particle(ps, i, v2, tanks, l0, d, limit2);
    if (fails(verdict)) {
      h.ok = false;
      h.id = ps.id[i];
      const std::string where = " at " + format_point(ps.x[i], ps.y[i], ps.z[i], d);
      if (verdict == Verdict::NotFinite) {
        h.not_finite = true;
        h.message = "NaN in fluid particle " + std::to_string(ps.id[i]);
      } else if (verdict == Verdict::TooFast) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "speed %.3g m/s exceeds the limit %.3g m/s", std::sqrt(v2), speed_limit);
        h.message = std::string(buf) + " at particle " + std::to_string(ps.id[i]) + where;
      } else {
        h.message = "fluid particle " + std::to_string(ps.id[i]) + " went through a wall" + where;
      }
      return h;
    }
    if (verdict == Verdict::Lost) {
      lost_flag[i] = 1;
      ++h.lost;
    }
    if (verdict == Verdict::InWall) ++h.in_wall;
  }
  return h;
}

StepAudit audit_step(const ParticleSet& ps, const std::vector<TankRegion>& tanks, Real l0, int d, Real speed_limit,
                     std::vector<std::uint8_t>& lost_flag, bool keep, ParticleSet& last_good, ColumnSet columns) {
  const std::size_t n = ps.size();
  lost_flag.resize(n);
  const Real limit2 = speed_limit * speed_limit;
  Real vmax2 = 0.0, e = 0.0;
  std::size_t lost = 0, in_wall = 0;
  int failed = 0;
#pragma omp parallel
  {
#pragma omp for schedule(static) reduction(max : vmax2) reduction(+ : e, lost, in_wall) reduction(| : failed)
    for (std::size_t i = 0; i < n; ++i) {
      lost_flag[i] = 0;
      if (!is_fluid(ps.kind[i])) continue;
      const Real v2 = ps.vx[i] * ps.vx[i] + ps.vy[i] * ps.vy[i] + ps.vz[i] * ps.vz[i];
      vmax2 = std::max(vmax2, v2);
      e += v2;
      const Verdict verdict = check_particle(ps, i, v2, tanks, l0, d, limit2);
      failed |= fails(verdict);
      if (verdict == Verdict::Lost) {
        lost_flag[i] = 1;
        ++lost;
      }
      in_wall += verdict == Verdict::InWall;
    }
    // The loop's barrier: `failed` is summed, every thread reads it. A copy of every column sizes
    // them first (one thread, then a barrier); the columns of a step, at the same layout, need not.
    const bool copy_now = keep && !failed;
    if (columns == kAllColumns) {
#pragma omp single
      if (copy_now) last_good.size_like(ps);
    }
    if (copy_now) {
      const auto t = static_cast<std::size_t>(omp_get_thread_num()), threads = static_cast<std::size_t>(omp_get_num_threads());
      last_good.copy_range(ps, t * n / threads, (t + 1) * n / threads, columns);
    }
  }
  StepAudit audit;
  audit.max_speed2 = vmax2;
  audit.speed2_sum = e;
  audit.copied = keep && !failed;
  if (failed) {
    audit.health = check_health(ps, tanks, l0, d, speed_limit, lost_flag);
  } else {
    audit.health.lost = lost;
    audit.health.in_wall = in_wall;
  }
  return audit;
}

}  // namespace ringflow
