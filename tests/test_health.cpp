// The per-step health check: NaN, speed limit, wall breach, and particles lost over the top.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "sim/health.hpp"

using namespace ringflow;

namespace {
const Real l0 = 0.01;
std::vector<TankRegion> tank() { return {{{0.0, 0.0, 0.0}, {1.0, 0.5, 0.0}, 4 * l0}}; }

ParticleSet one_fluid_particle(Real x, Real y) {
  ParticleSet ps;
  ps.add({0.5, 0.2, 0.0}, ParticleKind::Wall);  // walls are not checked
  ps.vx.back() = 1e9;
  ps.add({x, y, 0.0}, ParticleKind::Fluid);
  return ps;
}
}  // namespace

TEST(Health, ClassifiesAgainstTheTank) {
  const auto t = tank();
  EXPECT_EQ(classify(t, l0, 2, 0.5, 0.2, 0), Place::Inside);
  EXPECT_EQ(classify(t, l0, 2, -0.5 * l0, 0.2, 0), Place::Inside);   // in the wall layer's reach
  EXPECT_EQ(classify(t, l0, 2, -1.5 * l0, 0.2, 0), Place::InWall);   // past the wall layer, in the dummies
  EXPECT_EQ(classify(t, l0, 2, 0.5, -1.5 * l0, 0), Place::InWall);
  EXPECT_EQ(classify(t, l0, 2, -4.5 * l0, 0.2, 0), Place::Breach);   // out through the left wall
  EXPECT_EQ(classify(t, l0, 2, 0.5, -4.5 * l0, 0), Place::Breach);   // out through the floor
  EXPECT_EQ(classify(t, l0, 2, 1.02, 0.6, 0), Place::Inside);        // above the right wall
  EXPECT_EQ(classify(t, l0, 2, 1.06, 0.6, 0), Place::Lost);          // over the top and past it
  EXPECT_EQ(classify(t, l0, 2, 1.06, 0.4, 0), Place::Breach);        // outside, below the top
  EXPECT_EQ(classify(t, l0, 2, 1.045, 0.495, 0), Place::Lost);       // came over the top edge this step
  EXPECT_EQ(classify(t, l0, 2, 1.035, 0.495, 0), Place::InWall);     // on top of the wall's dummies
  EXPECT_EQ(classify({}, l0, 2, 5.0, -5.0, 0), Place::Inside);       // no walls, no checks
}

TEST(Health, ReportsWhatAndWhere) {
  std::vector<std::uint8_t> lost;
  auto ok = one_fluid_particle(0.5, 0.2);
  EXPECT_TRUE(check_health(ok, tank(), l0, 2, 10.0, lost).ok);

  auto fast = one_fluid_particle(0.5, 0.2);
  fast.vy[1] = -12.0;
  auto h = check_health(fast, tank(), l0, 2, 10.0, lost);
  EXPECT_FALSE(h.ok);
  EXPECT_NE(h.message.find("speed 12 m/s exceeds the limit 10 m/s at particle 1 at (0.5, 0.2) m"), std::string::npos)
      << h.message;

  auto nan = one_fluid_particle(0.5, 0.2);
  nan.p[1] = std::numeric_limits<Real>::quiet_NaN();
  h = check_health(nan, tank(), l0, 2, 10.0, lost);
  EXPECT_FALSE(h.ok);
  EXPECT_TRUE(h.not_finite);
  EXPECT_EQ(h.id, 1u);
  EXPECT_NE(h.message.find("NaN in fluid particle 1"), std::string::npos);

  auto in_wall = one_fluid_particle(0.5, -0.03);
  h = check_health(in_wall, tank(), l0, 2, 10.0, lost);
  EXPECT_TRUE(h.ok);
  EXPECT_EQ(h.in_wall, 1u);

  auto breach = one_fluid_particle(0.5, -0.05);
  h = check_health(breach, tank(), l0, 2, 10.0, lost);
  EXPECT_FALSE(h.ok);
  EXPECT_NE(h.message.find("went through a wall at (0.5, -0.05) m"), std::string::npos) << h.message;

  auto over = one_fluid_particle(1.2, 0.7);
  h = check_health(over, tank(), l0, 2, 10.0, lost);
  EXPECT_TRUE(h.ok);
  EXPECT_EQ(h.lost, 1u);
  ASSERT_EQ(lost.size(), 2u);
  EXPECT_EQ(lost[0], 0);
  EXPECT_EQ(lost[1], 1);
  EXPECT_EQ(over.remove_flagged(lost), 1u);
  EXPECT_EQ(over.size(), 1u);
}

// The run's per-step pass (Simulation::step): the same verdict as check_health, the fluid's
// speed statistics, and a copy of every column, whatever the thread count.
TEST(Health, AuditAgreesWithTheCheckAndCopiesTheState) {
  ParticleSet ps;
  const std::size_t count = 5000;  // enough for every thread to get a share
  for (std::size_t i = 0; i < count; ++i) {
    const Real x = 0.05 + 0.9 * static_cast<Real>(i % 97) / 97.0, y = 0.05 + 0.4 * static_cast<Real>(i % 89) / 89.0;
    ps.add({x, y, 0.0}, i % 7 == 0 ? ParticleKind::Wall : ParticleKind::Fluid);
    ps.vx.back() = std::sin(0.1 * static_cast<Real>(i));
    ps.vy.back() = std::cos(0.3 * static_cast<Real>(i));
    ps.p.back() = static_cast<Real>(i);
    ps.rho.back() = 1000.0 + static_cast<Real>(i % 13);
  }
  ps.y[4001] = -0.03;  // in the dummies
  ps.x[3004] = 1.2, ps.y[3004] = 0.7;  // over the top: lost
  std::vector<std::uint8_t> lost_serial, lost_audit;
  const HealthReport serial = check_health(ps, tank(), l0, 2, 10.0, lost_serial);
  ASSERT_TRUE(serial.ok);
  EXPECT_EQ(serial.in_wall, 1u);
  EXPECT_EQ(serial.lost, 1u);
  ParticleSet copy;
  const StepAudit unkept = audit_step(ps, tank(), l0, 2, 10.0, lost_audit, false, copy);
  EXPECT_TRUE(unkept.health.ok);
  EXPECT_FALSE(unkept.copied);  // the caller's veto (a diverged solve) leaves the last good state
  EXPECT_EQ(copy.size(), 0u);
  const StepAudit audit = audit_step(ps, tank(), l0, 2, 10.0, lost_audit, true, copy);
  EXPECT_TRUE(audit.health.ok);
  EXPECT_TRUE(audit.copied);
  EXPECT_EQ(audit.health.lost, 1u);
  EXPECT_EQ(audit.health.in_wall, serial.in_wall);
  EXPECT_EQ(lost_audit, lost_serial);
  Real vmax2 = 0.0, e = 0.0;
  for (std::size_t i = 0; i < count; ++i) {
    if (!is_fluid(ps.kind[i])) continue;
    const Real v2 = ps.vx[i] * ps.vx[i] + ps.vy[i] * ps.vy[i] + ps.vz[i] * ps.vz[i];
    vmax2 = std::max(vmax2, v2);
    e += v2;
  }
  EXPECT_EQ(audit.max_speed2, vmax2);
  EXPECT_NEAR(audit.speed2_sum, e, 1e-12 * e);
  const auto mine = ps.real_columns();
  const auto theirs = copy.real_columns();
  for (std::size_t c = 0; c < mine.size(); ++c) EXPECT_EQ(*mine[c], *theirs[c]) << "column " << c;
  EXPECT_EQ(copy.kind, ps.kind);
  EXPECT_EQ(copy.id, ps.id);
  EXPECT_EQ(copy.body, ps.body);
  EXPECT_EQ(copy.free_surface, ps.free_surface);

  // Two failures: the report names the first in index order, as check_health does, and the
  // last good state stays the one before.
  const Real y_before = ps.y[1201];
  ps.p[4500] = std::numeric_limits<Real>::quiet_NaN();
  ps.y[1201] = -0.05;  // through the floor
  const StepAudit failed = audit_step(ps, tank(), l0, 2, 10.0, lost_audit, true, copy);
  EXPECT_FALSE(failed.health.ok);
  EXPECT_FALSE(failed.copied);
  EXPECT_EQ(copy.y[1201], y_before);
  EXPECT_TRUE(std::isfinite(copy.p[4500]));
  EXPECT_EQ(failed.health.message, check_health(ps, tank(), l0, 2, 10.0, lost_serial).message);
  EXPECT_NE(failed.health.message.find("fluid particle 1201 went through a wall"), std::string::npos) << failed.health.message;
}
