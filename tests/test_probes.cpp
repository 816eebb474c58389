// Probe statistics and the surge-front definition.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/probes.hpp"

using namespace ringflow;

TEST(Probes, PressureStatisticsSeparateNoiseFromTheMean) {
  // 1 kPa mean, a slow swing (period 1 s, inside the moving average's reach) and a fast
  // alternating component of amplitude 100 Pa (period 2 steps): the noise is the fast part only.
  std::vector<Real> t, p;
  const Real dt = 1e-3;
  for (int k = 0; k <= 4000; ++k) {
    t.push_back(k * dt);
    p.push_back(1000.0 + 50.0 * std::sin(2 * M_PI * k * dt) + (k % 2 ? 100.0 : -100.0));
  }
  const Real scale = 2000.0;
  const auto st = pressure_statistics(t, p, 2.0, 0.05, scale, 990.0);
  EXPECT_EQ(st.samples, 2001u);
  EXPECT_NEAR(st.mean, 1000.0, 0.5);
  // A window holds an odd number of samples (51), so the alternating part leaves +-100/51 Pa in
  // the average: the measured noise is 100 * (1 + ~1/51) Pa.
  EXPECT_NEAR(st.noise, 100.0 / scale, 0.03 * 100.0 / scale);
  EXPECT_NEAR(st.mean_error, 10.0 / scale, 0.5 / scale);
  // Nothing after the settling time: no statistics.
  EXPECT_EQ(pressure_statistics(t, p, 5.0, 0.05, scale, 0.0).samples, 0u);
  // A smooth ramp has no noise but in the last half window, where the average is one-sided and
  // lags by up to slope * w / 4 = 6 Pa: about sqrt(25 / 3001) * 3 Pa / 2000 = 1.4e-4.
  std::vector<Real> smooth;
  for (Real ti : t) smooth.push_back(500.0 * ti);
  EXPECT_LT(pressure_statistics(t, smooth, 1.0, 0.05, scale, 0.0).noise, 5e-4);
  EXPECT_GT(pressure_statistics(t, p, 1.0, 0.05, scale, 0.0).noise, 100 * pressure_statistics(t, smooth, 1.0, 0.05, scale, 0.0).noise);
}

TEST(Probes, SurgeFrontIgnoresUpToTwoDetachedParticles) {
  const Real l0 = 0.01;
  SurgeFrontProbe probe;
  probe.wall = 0.0;
  probe.floor = 0.0;
  probe.spacing = l0;
  probe.column_width = 0.1;
  ParticleSet ps;
  for (int i = 0; i < 10; ++i) ps.add({(i + 0.5) * l0, 0.5 * l0, 0.0}, ParticleKind::Fluid);  // body: 0 .. 0.1
  ps.add({0.5, 0.5, 0.0}, ParticleKind::Fluid);       // high above the floor: not in the band
  ps.add({2.0, 0.5 * l0, 0.0}, ParticleKind::Wall);   // not fluid
  std::vector<Real> scratch;
  EXPECT_NEAR(probe.evaluate(ps, scratch), 0.1, 1e-12);
  ps.add({0.3, 0.5 * l0, 0.0}, ParticleKind::Fluid);  // two detached drops ahead
  ps.add({0.6, 0.5 * l0, 0.0}, ParticleKind::Fluid);
  EXPECT_NEAR(probe.evaluate(ps, scratch), 0.1, 1e-12);
  ps.add({0.45, 0.5 * l0, 0.0}, ParticleKind::Fluid);  // a third: no longer ignored
  EXPECT_GT(probe.evaluate(ps, scratch), 0.1);
  // Direction -1 measures from a right-hand wall.
  probe.direction = -1;
  probe.wall = 0.1;
  ParticleSet left;
  for (int i = 0; i < 10; ++i) left.add({(i + 0.5) * l0, 0.5 * l0, 0.0}, ParticleKind::Fluid);
  EXPECT_NEAR(probe.evaluate(left, scratch), 0.1, 1e-12);
}
