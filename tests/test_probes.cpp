// Probe statistics and the surge-front definition.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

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
  EXPECT_NEAR(probe.evaluate(ps).leading, 0.1, 1e-12);
  ps.add({0.3, 0.5 * l0, 0.0}, ParticleKind::Fluid);  // two detached drops ahead
  ps.add({0.6, 0.5 * l0, 0.0}, ParticleKind::Fluid);
  EXPECT_NEAR(probe.evaluate(ps).leading, 0.1, 1e-12);
  ps.add({0.45, 0.5 * l0, 0.0}, ParticleKind::Fluid);  // a third: no longer ignored
  EXPECT_GT(probe.evaluate(ps).leading, 0.1);
  // Direction -1 measures from a right-hand wall.
  probe.direction = -1;
  probe.wall = 0.1;
  ParticleSet left;
  for (int i = 0; i < 10; ++i) left.add({(i + 0.5) * l0, 0.5 * l0, 0.0}, ParticleKind::Fluid);
  EXPECT_NEAR(probe.evaluate(left).leading, 0.1, 1e-12);
}

TEST(Probes, SurgeFrontThirdLargestDiffersFromTheLeadingParticle) {
  // A body 10 l0 long, 4 rows high (l0 = 0.01 m): rows 0-2 (y = 0.5, 1.5, 2.5 l0) lie within the
  // 3 l0 band, row 3 (3.5 l0) above it. The last column (x = 0.095 m) holds three particles in the
  // band, so the third-largest x is that column's centre, l0/2 short of the leading definition.
  const Real l0 = 0.01;
  SurgeFrontProbe probe;
  probe.wall = 0.0;
  probe.floor = 0.0;
  probe.spacing = l0;
  probe.column_width = 0.1;
  ParticleSet ps;
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 10; ++i) ps.add({(i + 0.5) * l0, (j + 0.5) * l0, 0.0}, ParticleKind::Fluid);
  ps.add({0.5, 3.5 * l0, 0.0}, ParticleKind::Fluid);  // far ahead but above the band
  auto f = probe.evaluate(ps);
  EXPECT_NEAR(f.leading, 0.1, 1e-12);
  EXPECT_NEAR(f.third, 0.095, 1e-12);
  // A lone tongue particle 1.5 l0 ahead (attached: the gap is under 2 l0) moves the leading front
  // to its edge; the third-largest stays on the body.
  ps.add({0.11, 0.5 * l0, 0.0}, ParticleKind::Fluid);
  f = probe.evaluate(ps);
  EXPECT_NEAR(f.leading, 0.115, 1e-12);
  EXPECT_NEAR(f.third, 0.095, 1e-12);
  // Two detached drops: ignored by the leading definition; the third-largest is now the tongue.
  ps.add({0.3, 0.5 * l0, 0.0}, ParticleKind::Fluid);
  ps.add({0.6, 0.5 * l0, 0.0}, ParticleKind::Fluid);
  f = probe.evaluate(ps);
  EXPECT_NEAR(f.leading, 0.115, 1e-12);
  EXPECT_NEAR(f.third, 0.11, 1e-12);
  // A third drop: both move to the nearest of the three drops (the leading one ignores two at
  // most), and differ by l0/2 again.
  ps.add({0.45, 0.5 * l0, 0.0}, ParticleKind::Fluid);
  f = probe.evaluate(ps);
  EXPECT_NEAR(f.leading, 0.305, 1e-12);
  EXPECT_NEAR(f.third, 0.3, 1e-12);
  // Fewer than three particles in the band: the nearest of them (no l0/2); none: 0.
  ParticleSet two;
  two.add({0.02, 0.5 * l0, 0.0}, ParticleKind::Fluid);
  two.add({0.03, 0.5 * l0, 0.0}, ParticleKind::Fluid);
  f = probe.evaluate(two);
  EXPECT_NEAR(f.leading, 0.035, 1e-12);
  EXPECT_NEAR(f.third, 0.02, 1e-12);
  ParticleSet none;
  none.add({0.02, 0.5, 0.0}, ParticleKind::Fluid);
  f = probe.evaluate(none);
  EXPECT_EQ(f.leading, 0.0);
  EXPECT_EQ(f.third, 0.0);
}

TEST(Probes, RestingColumnMeasuresEachParticlesPressureAgainstHydrostatics) {
  // A 10 x 20 column (l0 = 0.01 m, H = 0.2 m) whose particles carry rho g (H - y) plus a known
  // disturbance: +-a alternating from sample to sample (a temporal standard deviation a), a mean
  // offset b in the upper half of the fluid's 0.8 H, and a uniform speed u. The probe must give
  // back the standard deviation, the mean error, u^2 / (g H) and the drift exactly.
  const Real l0 = 0.01, H = 0.2, rho = 1000.0, g = 9.8, a = 50.0, b = 20.0, u = 0.01;
  ParticleSet ps;
  for (int j = 0; j < 20; ++j)
    for (int i = 0; i < 10; ++i) ps.add({(i + 0.5) * l0, (j + 0.5) * l0, 0.0}, ParticleKind::Fluid);
  RestingColumnProbe probe;
  probe.settle_time = 1.0;
  probe.sample_interval = 0.02;
  probe.end_time = 2.0;
  probe.bottom = 0.0;
  probe.top = H;
  probe.depth_fraction = 0.8;
  probe.interior_depth = 3.0 * l0;
  probe.g = g;
  probe.rho_g = rho * g;
  probe.reserve(ps.size());
  const Real dt = 0.005;  // four steps per sample
  int sample = 0;
  for (int k = 0; k <= 400; ++k) {
    const Real t = k * dt;
    const bool sampling = t >= 1.0 - 1e-12 && k % 4 == 0;
    for (std::size_t i = 0; i < ps.size(); ++i) {
      const Real offset = ps.y[i] > 0.4 * H ? b : 0.0;
      ps.p[i] = rho * g * (H - ps.y[i]) + offset + (sample % 2 ? a : -a);
      ps.vx[i] = u;
      ps.free_surface[i] = 0;
    }
    ps.free_surface[15] = 1;  // y = 0.015 m: deep inside, a misfire in every step
    ps.free_surface[195] = 1;  // y = 0.195 m, the top row: a true surface particle
    probe.evaluate(ps, t);
    sample += sampling;
  }
  const auto st = probe.statistics();
  EXPECT_EQ(st.samples, 51u);  // t = 1.00, 1.02, ..., 2.00
  EXPECT_EQ(st.particles, 160u);  // the rows below 0.8 H = 0.16 m
  // 51 samples alternate -a, +a, ...: mean -a/51, population variance a^2 (1 - 1/51^2).
  EXPECT_NEAR(st.fluctuation, a * std::sqrt(1.0 - 1.0 / (51.0 * 51.0)) / (rho * g * H), 1e-12);
  // Half of the 160 particles carry the offset b and a mean of b - a/51, the others -a/51: the
  // mean error is (b/2) / (rho g H).
  EXPECT_NEAR(st.mean_error, 0.5 * b / (rho * g * H), 1e-12);
  EXPECT_NEAR(st.energy_ratio, u * u / (g * H), 1e-15);
  // The window's first half (t < 1.5 s) holds samples 0..24 of the alternation (mean -a/25), the
  // second 25..50 (mean 0): the drift is a/25, the offsets cancel.
  EXPECT_NEAR(st.drift, a / 25.0 / (rho * g * H), 1e-12);
  EXPECT_EQ(st.misfires, 201);  // one per step from t = 1 s (steps 200 ... 400)
  EXPECT_EQ(st.most_misfires, 1);
}

// A 3D column of fluid 10 x 6 x 10 particles at x, z in [0, 10 l0), its rows at (j + 1/2) l0 + lift.
ParticleSet fluid_column_3d(Real l0, Real lift) {
  ParticleSet ps;
  for (int k = 0; k < 10; ++k)
    for (int j = 0; j < 6; ++j)
      for (int i = 0; i < 10; ++i) ps.add({(i + 0.5) * l0, (j + 0.5) * l0 + lift, (k + 0.5) * l0}, ParticleKind::Fluid);
  return ps;
}

TEST(Probes, WaterHeightIsTheHighestFluidParticleNearTheGaugeLine) {
  // A 3D column 6 l0 high at x in [0, 0.1), z in [0, 0.1) (l0 = 0.01 m): a gauge at its middle reads
  // the top of the column, 0.06 m (the highest centre, 5.5 l0, plus l0/2).
  const Real l0 = 0.01;
  ParticleSet ps = fluid_column_3d(l0, 0.0);
  ps.add({0.05, 0.5, 0.05}, ParticleKind::Wall);  // not fluid: ignored
  WaterHeightProbe probe;
  probe.position = {0.05, 0.0, 0.05};
  probe.radius = 2.0 * l0;
  probe.spacing = l0;
  probe.dimension = 3;
  EXPECT_NEAR(probe.evaluate(ps), 0.06, 1e-12);
  // Measured from the foot's height.
  probe.position[1] = 0.02;
  EXPECT_NEAR(probe.evaluate(ps), 0.04, 1e-12);
  // Beyond the column (more than `radius` away in x or z): no water, 0.
  probe.position = {0.3, 0.0, 0.05};
  EXPECT_EQ(probe.evaluate(ps), 0.0);
  probe.position = {0.05, 0.0, 0.3};
  EXPECT_EQ(probe.evaluate(ps), 0.0);
  // A drop high above the line counts (as in the public codes' gauges); in 2D z is ignored.
  ps.add({0.06, 0.3, 0.05}, ParticleKind::Fluid);
  probe.position = {0.05, 0.0, 0.05};
  EXPECT_NEAR(probe.evaluate(ps), 0.305, 1e-12);
  probe.dimension = 2;
  probe.position = {0.05, 0.0, 5.0};
  EXPECT_NEAR(probe.evaluate(ps), 0.305, 1e-12);
}

TEST(Probes, WaterFractionLevelIsTheWaterStandingOnTheFloorNotTheSprayAbove) {
  // The column of the test above (3D, 10 x 6 x 10 particles, l0 = 0.01 m, top at 0.06 m): the
  // water-fraction level of a flat surface is the top particle's centre plus l0/2, as the top
  // particle gives, to the lattice's ripple of the interpolation.
  const Real l0 = 0.01;
  ParticleSet ps = fluid_column_3d(l0, 0.0);
  WaterHeightProbe top, level;
  for (WaterHeightProbe* q : {&top, &level}) {
    q->position = {0.05, 0.0, 0.05};
    q->radius = 2.0 * l0;
    q->spacing = l0;
    q->dimension = 3;
  }
  level.water_fraction = true;
  EXPECT_NEAR(level.evaluate(ps), 0.06, 0.02 * l0);
  // Off the lattice's columns the same.
  level.position = {0.043, 0.0, 0.057};
  EXPECT_NEAR(level.evaluate(ps), 0.06, 0.02 * l0);
  level.position = {0.05, 0.0, 0.05};
  // A sheet of spray 3 l0 above the water (an air gap of 2 layers) and a drop higher still: the
  // top particle climbs to the drop, the water fraction stays on the water.
  for (int k = 2; k < 8; ++k)
    for (int i = 2; i < 8; ++i) ps.add({(i + 0.5) * l0, 0.085, (k + 0.5) * l0}, ParticleKind::Fluid);
  ps.add({0.05, 0.4, 0.05}, ParticleKind::Fluid);
  EXPECT_NEAR(top.evaluate(ps), 0.405, 1e-12);
  EXPECT_NEAR(level.evaluate(ps), 0.06, 0.02 * l0);
  // Measured from the foot's height; wall particles are not water.
  level.position[1] = 0.02;
  EXPECT_NEAR(level.evaluate(ps), 0.04, 0.02 * l0);
  level.position[1] = 0.0;
  // A dry line (the water more than `radius` away) and a line with only the drop over it read 0.
  ParticleSet dry;
  dry.add({0.05, 0.3, 0.05}, ParticleKind::Fluid);
  for (int i = 0; i < 10; ++i) dry.add({(i + 0.5) * l0, 0.5 * l0, 0.05}, ParticleKind::Wall);
  EXPECT_EQ(level.evaluate(dry), 0.0);
  level.position = {0.3, 0.0, 0.05};
  EXPECT_EQ(level.evaluate(ps), 0.0);
  // Water held 1.2 l0 off the floor (as SPH's boundary particles hold it): its bottom is found
  // within `radius`, and the level is its top; lifted 3 l0 off the floor it stands on nothing.
  level.position = {0.05, 0.0, 0.05};
  for (const auto& [lift, expected] : {std::pair{1.2 * l0, 0.06 + 1.2 * l0}, std::pair{3.0 * l0, 0.0}}) {
    EXPECT_NEAR(level.evaluate(fluid_column_3d(l0, lift)), expected, 0.02 * l0) << lift;
  }
  // 2D: a column 5 layers high (x in [0, 0.1)), the gauge in its middle reads 0.05.
  ParticleSet flat;
  for (int j = 0; j < 5; ++j)
    for (int i = 0; i < 10; ++i) flat.add({(i + 0.5) * l0, (j + 0.5) * l0, 0.0}, ParticleKind::Fluid);
  level.dimension = 2;
  level.position = {0.052, 0.0, 0.0};
  EXPECT_NEAR(level.evaluate(flat), 0.05, 0.02 * l0);
}

TEST(Probes, PressureProbeSamplesTheFluidAloneWhenAsked) {
  // Fluid particles at 100 Pa, a wall particle at 1000 Pa and a dummy at 1e6 Pa at the same
  // distance from the probe: the dummy never counts, the wall only with sample = "fluid_and_wall".
  const Real l0 = 0.01;
  ParticleSet ps;
  ps.add({0.005, 0.0, 0.0}, ParticleKind::Fluid);
  ps.add({-0.005, 0.0, 0.0}, ParticleKind::Fluid);
  ps.add({0.0, 0.005, 0.0}, ParticleKind::Wall);
  ps.add({0.0, -0.005, 0.0}, ParticleKind::Dummy);
  ps.p = {100.0, 100.0, 1000.0, 1.0e6};
  PressureProbe probe;
  probe.radius = 2.0 * l0;
  probe.weight = kernels::make_mps_weight("standard", 0.01 * l0);
  EXPECT_NEAR(probe.evaluate(ps), 400.0, 1e-9);  // (100 + 100 + 1000) / 3
  probe.fluid_only = true;
  EXPECT_NEAR(probe.evaluate(ps), 100.0, 1e-9);
}

// The water_ring probe on particle sets of known shape (model/probes.hpp: WaterRingProbe).
TEST(WaterRing, RingMeasuresOfKnownShapes) {
  const double l0 = 0.001, R = 0.06, a = 0.045;
  auto ring = [&](double e) {  // water between the casing and a circle of radius a centred at (e, 0)
    ParticleSet ps;
    for (double y = -R + 0.5 * l0; y < R; y += l0)
      for (double x = -R + 0.5 * l0; x < R; x += l0)
        if (x * x + y * y < R * R && (x - e) * (x - e) + y * y >= a * a) ps.add({x, y, 0.0}, ParticleKind::Fluid);
    return ps;
  };
  WaterRingProbe q;
  q.name = "ring";
  q.casing_radius = R;
  q.spacing = l0;
  q.reserve();
  std::vector<double> out;
  const std::vector<BodyLoad> loads;
  const std::vector<BodyState> states;
  q.evaluate(ring(0.0), 0.0, loads, states, out);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_GT(out[0], 0.99);                 // ring_fraction
  EXPECT_NEAR(out[1], a, 0.3 * l0);        // ring_inner_radius
  EXPECT_LT(out[2], 0.2 * l0);             // ring_offset
  out.clear();
  q.evaluate(ring(0.003), 0.01, loads, states, out);
  EXPECT_NEAR(out[2], 0.003, 0.1 * 0.003);  // the fitted circle's offset
  EXPECT_NEAR(out[1], a, 0.5 * l0);
  EXPECT_LT(out[0], 0.97);                  // water inside the uniform ring's band
  // Water in a heap at the bottom is no ring.
  ParticleSet heap;
  for (double y = -R + 0.5 * l0; y < -0.02; y += l0)
    for (double x = -R + 0.5 * l0; x < R; x += l0)
      if (x * x + y * y < R * R) heap.add({x, y, 0.0}, ParticleKind::Fluid);
  out.clear();
  q.evaluate(heap, 0.02, loads, states, out);
  EXPECT_LT(out[0], 0.6);
  EXPECT_GT(out[2], 0.01);
  const auto summary = q.summary();
  EXPECT_NEAR(summary.formed_time, 0.0, 1e-12);  // ring_fraction >= 0.9 at the first sample
  EXPECT_EQ(summary.samples, 3u);
  ASSERT_EQ(summary.inner_radius_by_angle.size(), 36u);
}

TEST(WaterRing, GasCellsAreTheFreeCellLessItsWater) {
  for (const double angle : {0.0, 30.0}) {  // radial and forward-curved blades
    const double l0 = 0.0005;
    PumpParams p;
    p.blade_angle = angle;
    WaterRingProbe q;
    q.name = "ring";
    q.casing_radius = p.casing_radius;
    q.spacing = l0;
    q.has_impeller = true;
    q.pump = p;
    const double annulus = std::numbers::pi * (p.impeller_radius * p.impeller_radius - p.hub_radius * p.hub_radius);
    q.cell_free = (annulus - (impeller_area(p) - std::numbers::pi * p.hub_radius * p.hub_radius)) / p.blades;
    q.reserve();
    BodyState st;  // the impeller turned by 10 degrees about its axis at (e, 0)
    const double turn = 10.0 * std::numbers::pi / 180.0;
    st.reference_center = st.center = {p.eccentricity, 0.0, 0.0};
    st.rotation = {std::cos(turn), -std::sin(turn), 0.0, std::sin(turn), std::cos(turn), 0.0, 0.0, 0.0, 1.0};
    st.angle = turn;
    // Water fills cell 0 (between blades 0 and 1, in the impeller's frame), nothing else.
    const double pitch = 2.0 * std::numbers::pi / p.blades;
    ParticleSet ps;
    for (double y = -0.06; y < 0.06; y += l0)
      for (double x = -0.06; x < 0.06; x += l0) {
        const double u = x - p.eccentricity, v = y;  // the impeller's frame, turned back
        const double qx = std::cos(turn) * u + std::sin(turn) * v, qy = -std::sin(turn) * u + std::cos(turn) * v;
        const double r = std::hypot(qx, qy);
        double th = std::atan2(qy, qx) - blade_turn(p, r);
        th -= 2.0 * std::numbers::pi * std::floor(th / (2.0 * std::numbers::pi));
        if (r > p.hub_radius && r < p.impeller_radius && th < pitch && !impeller_contains(p, qx, qy))
          ps.add({x, y, 0.0}, ParticleKind::Fluid);
      }
    std::vector<double> out;
    q.evaluate(ps, 0.0, {BodyLoad{}}, {st}, out);
    ASSERT_EQ(out.size(), 5u);
    EXPECT_NEAR(out[3], 0.0, 0.01 * q.cell_free) << angle;  // cell_volume_min: the full cell
    EXPECT_DOUBLE_EQ(out[4], q.cell_free) << angle;         // cell_volume_max: an empty one
  }
}
