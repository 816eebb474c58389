// The per-step health check: NaN, speed limit, wall breach, and particles lost over the top.
#include <gtest/gtest.h>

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
