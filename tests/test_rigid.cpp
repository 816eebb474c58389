// The rigid-body module: the prescribed motion laws (model/motions.hpp), the Bullet world behind
// BodyDynamics (rigid/rigid_world.hpp) and the BodyState conventions of core/bodies.hpp.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "core/bodies.hpp"
#include "model/scene.hpp"
#include "model/motions.hpp"
#include "rigid/rigid_world.hpp"

using namespace ringflow;

namespace {

constexpr double kPi = std::numbers::pi;

double distance(const Vec3& a, const Vec3& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}
Vec3 normalised(const Vec3& a) {
  const double n = norm(a);
  return {a[0] / n, a[1] / n, a[2] / n};
}
double max_difference(const std::array<Real, 9>& a, const std::array<Real, 9>& b) {
  double d = 0.0;
  for (int i = 0; i < 9; ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

MotionSpec rotation(double omega, double ramp, double angle0, Vec3 center, Vec3 axis) {
  MotionSpec m;
  m.type = MotionType::Rotation;
  m.omega = omega;
  m.ramp_time = ramp;
  m.angle = angle0;
  m.center = center;
  m.axis = axis;
  return m;
}

MotionSpec free_rotation(double omega0, double inertia, double torque, Vec3 center, Vec3 axis, double angle0 = 0.0) {
  MotionSpec m;
  m.type = MotionType::FreeRotation;
  m.omega = omega0;
  m.inertia = inertia;
  m.torque = torque;
  m.center = center;
  m.axis = axis;
  m.angle = angle0;
  return m;
}

Scene scene_with(int dimension, const std::vector<std::pair<std::string, MotionSpec>>& bodies) {
  Scene scene;
  scene.file = "rigid-test.toml";
  scene.simulation.dimension = dimension;
  for (const auto& [name, motion] : bodies) {
    BodySpec body;
    body.name = name;
    body.motion = motion;
    scene.bodies.push_back(body);
  }
  return scene;
}

// Composite Simpson rule of f over [a, b] with n (even) intervals.
template <class F>
double simpson(F&& f, double a, double b, int n) {
  const double h = (b - a) / n;
  double sum = f(a) + f(b);
  for (int i = 1; i < n; ++i) sum += (i % 2 == 1 ? 4.0 : 2.0) * f(a + i * h);
  return sum * h / 3.0;
}

}  // namespace

// ---- prescribed laws -------------------------------------------------------------------------

TEST(RampLaw, AngleIsTheIntegralOfTheRateAndTheRateReachesOmegaAtTheRampEnd) {
  const double omega = 2400.0 * 2.0 * kPi / 60.0, ramp = 0.05, angle0 = 0.3;
  const MotionSpec m = rotation(omega, ramp, angle0, {0.1, 0.2, 0.0}, {0.0, 0.0, 1.0});
  EXPECT_EQ(ramped_rate(m, 0.0), 0.0);
  EXPECT_NEAR(ramped_rate(m, 0.5 * ramp), 0.5 * omega, 1e-12 * omega);
  EXPECT_EQ(ramped_rate(m, ramp), omega);
  EXPECT_NEAR(ramped_rate(m, ramp * (1.0 - 1e-9)), omega, 1e-9 * omega);  // continuous at T
  EXPECT_EQ(ramped_rate(m, 2.0 * ramp), omega);
  for (double t : {0.003, 0.01, 0.025, 0.0499, 0.05, 0.08, 0.3}) {
    // The integral of w(t) split at T (w is smooth on each side).
    const double split = std::min(t, ramp);
    double integral = simpson([&](double s) { return ramped_rate(m, s); }, 0.0, split, 2000);
    if (t > ramp) integral += simpson([&](double s) { return ramped_rate(m, s); }, ramp, t, 2000);
    EXPECT_NEAR(ramped_angle(m, t) - angle0, integral, 1e-10 * std::max(1.0, integral)) << "t = " << t;
    const BodyState s = prescribed_state(m, 2, t);
    EXPECT_EQ(s.angle, ramped_angle(m, t));
    EXPECT_EQ(s.angular_velocity[2], ramped_rate(m, t));
    EXPECT_EQ(s.angular_velocity[0], 0.0);
    EXPECT_EQ(s.center, m.center);
    EXPECT_EQ(s.reference_center, m.center);
  }
  // Without a ramp: angle0 + w t, rate w from the start.
  const MotionSpec steady = rotation(omega, 0.0, angle0, {}, {0.0, 0.0, 1.0});
  EXPECT_EQ(ramped_rate(steady, 0.0), omega);
  EXPECT_NEAR(ramped_angle(steady, 0.2), angle0 + omega * 0.2, 1e-12);
}

TEST(RotationLaw, TenThousandRevolutionsReturnABodyPointToItsStart) {
  const double omega = 2400.0 * 2.0 * kPi / 60.0;
  const Vec3 center{0.05, -0.02, 0.3};
  const Vec3 q{0.12, 0.07, 0.25};  // a body point, reference frame
  const double revolutions = 10000.0;
  for (int dimension : {2, 3}) {
    const Vec3 axis = dimension == 2 ? Vec3{0.0, 0.0, 1.0} : Vec3{1.0, 2.0, 2.0};
    // No ramp: t = N 2 pi / w.
    const MotionSpec steady = rotation(omega, 0.0, 0.4, center, axis);
    const Vec3 start = prescribed_state(steady, dimension, 0.0).place(q);
    const Vec3 end = prescribed_state(steady, dimension, revolutions * 2.0 * kPi / omega).place(q);
    EXPECT_LT(distance(start, end), 1e-9) << "dimension " << dimension;
    // With a ramp: theta(t) = angle0 + w (t - T/2) after T, so t = T/2 + N 2 pi / w.
    const double ramp = 0.05;
    const MotionSpec ramped = rotation(omega, ramp, 0.4, center, axis);
    const Vec3 ramped_end = prescribed_state(ramped, dimension, 0.5 * ramp + revolutions * 2.0 * kPi / omega).place(q);
    EXPECT_LT(distance(start, ramped_end), 1e-9) << "dimension " << dimension;
    // Half a turn further it is elsewhere (the check can fail).
    const Vec3 half = prescribed_state(steady, dimension, (revolutions + 0.5) * 2.0 * kPi / omega).place(q);
    EXPECT_GT(distance(start, half), 1e-3);
  }
}

TEST(RotationLaw, RigidWorldStepsThroughTenThousandRevolutionsWithoutDrift) {
  const double omega = 2.0 * kPi * 40.0;  // 2400 rpm
  const int steps_per_revolution = 8, revolutions = 10000;
  const double dt = 2.0 * kPi / omega / steps_per_revolution;
  const MotionSpec m = rotation(omega, 0.0, 0.0, {0.0, 0.0, 0.0}, {0.0, 0.0, 1.0});
  RigidWorld world(scene_with(2, {{"impeller", m}}));
  const Vec3 q{0.1, 0.0, 0.0};
  const Vec3 start = world.states()[0].place(q);
  const long n = static_cast<long>(steps_per_revolution) * revolutions;
  for (long k = 0; k < n; ++k) world.advance(static_cast<double>(k) * dt, dt, {});
  EXPECT_NEAR(world.time(), static_cast<double>(n) * dt, 1e-9);
  EXPECT_LT(distance(start, world.states()[0].place(q)), 1e-9);
  EXPECT_NEAR(world.states()[0].angle, revolutions * 2.0 * kPi, 1e-8);
  // Bullet's kinematic body sits at the law's pose of the last step.
  const BodyState bullet = world.bullet_state(0);
  EXPECT_LT(max_difference(bullet.rotation, world.states()[0].rotation), 1e-12);
  EXPECT_LT(distance(bullet.center, world.states()[0].center), 1e-12);
}

TEST(TranslationLaw, PositionAndVelocityFollowTheFormula) {
  MotionSpec m;
  m.type = MotionType::Translation;
  m.center = {0.5, 0.1, -0.2};
  m.velocity = {0.3, -0.05, 0.02};
  const double h = 1e-6;
  for (double t : {0.0, 0.7, 3.2}) {
    const BodyState s = prescribed_state(m, 3, t);
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(s.center[c], m.center[c] + m.velocity[c] * t, 1e-14);
      EXPECT_EQ(s.velocity[c], m.velocity[c]);
      const double fd = (prescribed_state(m, 3, t + h).center[c] - prescribed_state(m, 3, t - h).center[c]) / (2 * h);
      EXPECT_NEAR(fd, s.velocity[c], 1e-8);
    }
    EXPECT_EQ(s.rotation, (std::array<Real, 9>{1, 0, 0, 0, 1, 0, 0, 0, 1}));
    EXPECT_EQ(s.reference_center, m.center);
    // A body point moves with the centre.
    const Vec3 q{0.6, 0.2, 0.0};
    EXPECT_NEAR(s.place(q)[0], q[0] + m.velocity[0] * t, 1e-14);
  }
}

TEST(OscillationLaw, PositionAndVelocityFollowTheFormula) {
  MotionSpec m;
  m.type = MotionType::Oscillation;
  m.center = {0.2, 0.4, 0.0};
  m.axis = {3.0, 4.0, 0.0};  // normalised by the law: (0.6, 0.8, 0)
  m.amplitude = 0.02;
  m.frequency = 1.5;
  m.phase = 0.7;
  const double h = 1e-7;
  for (double t : {0.0, 0.13, 0.5, 2.9}) {
    const BodyState s = prescribed_state(m, 2, t);
    const double arg = 2.0 * kPi * m.frequency * t + m.phase;
    const double x = m.amplitude * std::sin(arg), v = m.amplitude * 2.0 * kPi * m.frequency * std::cos(arg);
    EXPECT_NEAR(s.center[0], m.center[0] + 0.6 * x, 1e-15);
    EXPECT_NEAR(s.center[1], m.center[1] + 0.8 * x, 1e-15);
    EXPECT_NEAR(s.velocity[0], 0.6 * v, 1e-14);
    EXPECT_NEAR(s.velocity[1], 0.8 * v, 1e-14);
    EXPECT_EQ(s.center[2], 0.0);
    for (int c = 0; c < 2; ++c) {
      const double fd = (prescribed_state(m, 2, t + h).center[c] - prescribed_state(m, 2, t - h).center[c]) / (2 * h);
      EXPECT_NEAR(fd, s.velocity[c], 1e-7);
    }
  }
}

TEST(TableLaw, AngleTableInterpolatesWithTheSegmentSlopeAndHoldsOutside) {
  MotionSpec m;
  m.type = MotionType::Table;
  m.table_is_angle = true;
  m.center = {0.1, 0.0, 0.0};
  m.axis = {0.0, 0.0, 1.0};
  m.table_time = {0.5, 1.0, 2.0};
  m.table_value = {{0.2, 0, 0}, {0.7, 0, 0}, {-0.3, 0, 0}};
  struct Expect { double t, angle, rate; };
  for (const Expect& e : {Expect{0.0, 0.2, 0.0}, Expect{0.49, 0.2, 0.0}, Expect{0.5, 0.2, 1.0}, Expect{0.75, 0.45, 1.0},
                          Expect{1.0, 0.7, -1.0}, Expect{1.5, 0.2, -1.0}, Expect{2.0, -0.3, 0.0}, Expect{5.0, -0.3, 0.0}}) {
    const BodyState s = prescribed_state(m, 2, e.t);
    EXPECT_NEAR(s.angle, e.angle, 1e-14) << "t = " << e.t;
    EXPECT_NEAR(s.angular_velocity[2], e.rate, 1e-14) << "t = " << e.t;
    EXPECT_LT(max_difference(s.rotation, axis_rotation({0, 0, 1}, e.angle)), 1e-15);
    EXPECT_EQ(s.center, m.center);
  }
}

TEST(TableLaw, DisplacementTableInterpolatesWithTheSegmentSlopeAndHoldsOutside) {
  MotionSpec m;
  m.type = MotionType::Table;
  m.table_is_angle = false;
  m.center = {1.0, 2.0, 0.0};
  m.table_time = {0.0, 0.2, 0.6};
  m.table_value = {{0.0, 0.0, 0.0}, {0.02, -0.01, 0.0}, {0.02, 0.03, 0.0}};
  const auto check = [&](double t, Vec3 d, Vec3 v) {
    const BodyState s = prescribed_state(m, 2, t);
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(s.center[c], m.center[c] + d[c], 1e-15) << "t = " << t << " c " << c;
      EXPECT_NEAR(s.velocity[c], v[c], 1e-13) << "t = " << t << " c " << c;
    }
    EXPECT_EQ(s.reference_center, m.center);
    EXPECT_EQ(s.angle, 0.0);
  };
  check(-1.0, {0, 0, 0}, {0, 0, 0});
  check(0.1, {0.01, -0.005, 0}, {0.1, -0.05, 0});
  check(0.4, {0.02, 0.01, 0}, {0.0, 0.1, 0});
  check(0.6, {0.02, 0.03, 0}, {0, 0, 0});
  check(9.0, {0.02, 0.03, 0}, {0, 0, 0});
}

TEST(FreeRotationLaw, TheLawIsOnlyTheInitialState) {
  const MotionSpec m = free_rotation(12.0, 0.5, 1.0, {0.3, 0.1, 0}, {0, 0, 1}, 0.25);
  for (double t : {0.0, 1.0}) {
    const BodyState s = prescribed_state(m, 2, t);
    EXPECT_EQ(s.angle, 0.25);
    EXPECT_EQ(s.angular_velocity[2], 12.0);
  }
}

// ---- BodyState ------------------------------------------------------------------------------

TEST(BodyStateFrame, PlaceAndToReferenceRoundTripAndVelocityIsOmegaCrossR) {
  const Vec3 axis = normalised({1.0, -2.0, 0.5});
  const MotionSpec m = rotation(7.0, 0.0, 0.0, {0.2, -0.1, 0.4}, axis);
  BodyState s = prescribed_state(m, 3, 0.37);
  s.center = {0.5, 0.5, 0.1};  // moved away from the reference centre too
  s.velocity = {0.3, -0.2, 0.1};
  for (const Vec3& q : {Vec3{0, 0, 0}, Vec3{0.3, 0.2, -0.1}, Vec3{-1.0, 2.0, 0.5}}) {
    const Vec3 x = s.place(q);
    EXPECT_LT(distance(s.to_reference(x), q), 1e-14);
    // R is a rotation: distances to the centre are kept.
    EXPECT_NEAR(distance(x, s.center), distance(q, s.reference_center), 1e-14);
    const Vec3 r{x[0] - s.center[0], x[1] - s.center[1], x[2] - s.center[2]};
    const Vec3 w_cross_r = cross(s.angular_velocity, r);
    const Vec3 v = s.velocity_at(x);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(v[c], s.velocity[c] + w_cross_r[c], 1e-13);
  }
}

TEST(BodyStateFrame, TheVelocityOfABodyPointIsTheTimeDerivativeOfItsPlacement) {
  // Ties the law's R(t) to its angular velocity: d/dt place(q) = velocity_at(place(q)).
  const MotionSpec m = rotation(30.0, 0.2, 0.1, {0.2, -0.1, 0.4}, {0.0, 1.0, 1.0});
  const Vec3 q{0.5, 0.3, -0.2};
  const double h = 1e-6;
  for (double t : {0.05, 0.15, 0.6}) {
    const Vec3 a = prescribed_state(m, 3, t - h).place(q), b = prescribed_state(m, 3, t + h).place(q);
    const BodyState s = prescribed_state(m, 3, t);
    const Vec3 v = s.velocity_at(s.place(q));
    for (int c = 0; c < 3; ++c) EXPECT_NEAR((b[c] - a[c]) / (2 * h), v[c], 1e-7) << "t = " << t;
  }
}

// ---- the Bullet world -----------------------------------------------------------------------

TEST(RigidWorldFactory, NoBodiesNoWorld) {
  Scene scene;
  scene.simulation.dimension = 2;
  EXPECT_EQ(make_rigid_world(scene), nullptr);
  const auto world = make_rigid_world(scene_with(2, {{"impeller", rotation(10.0, 0.1, 0.0, {}, {0, 0, 1})}}));
  ASSERT_NE(world, nullptr);
  ASSERT_EQ(world->states().size(), 1u);
  EXPECT_EQ(world->states()[0].angle, 0.0);
}

TEST(RigidWorldFactory, StatesStartAtTheLawsAndDescribeNamesEveryBody) {
  MotionSpec slide;
  slide.type = MotionType::Translation;
  slide.center = {1.0, 0.0, 0.0};
  slide.velocity = {0.1, 0.0, 0.0};
  const Scene scene = scene_with(2, {{"impeller", rotation(2.0 * kPi * 40.0, 0.05, 0.2, {0.1, 0.2, 0}, {0, 0, 1})},
                                     {"gate", slide},
                                     {"rotor", free_rotation(3.0, 0.01, 0.5, {0, 0, 0}, {0, 0, 1}, 0.1)}});
  RigidWorld world(scene);
  ASSERT_EQ(world.states().size(), 3u);
  EXPECT_EQ(world.time(), 0.0);
  EXPECT_EQ(world.states()[0].angle, 0.2);
  EXPECT_EQ(world.states()[0].angular_velocity[2], 0.0);  // the ramp starts at rest
  EXPECT_EQ(world.states()[1].center, slide.center);
  EXPECT_EQ(world.states()[2].angular_velocity[2], 3.0);
  EXPECT_LT(max_difference(world.states()[2].rotation, axis_rotation({0, 0, 1}, 0.1)), 1e-15);
  const std::vector<std::string> lines = world.describe();
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0].rfind("impeller: rotation about (0.1, 0.2) axis (0, 0, 1), 2400 rpm, ramp 0.05 s", 0), 0u) << lines[0];
  EXPECT_NE(lines[0].find("kinematic Bullet body"), std::string::npos);
  EXPECT_EQ(lines[1].rfind("gate: translation", 0), 0u) << lines[1];
  EXPECT_EQ(lines[2].rfind("rotor: free rotation", 0), 0u) << lines[2];
  EXPECT_NE(lines[2].find("hinge"), std::string::npos);
}

TEST(RigidWorld, KinematicBodiesTakeTheLawAtTheEndOfTheStep) {
  MotionSpec wave;
  wave.type = MotionType::Oscillation;
  wave.center = {0.0, 0.3, 0.0};
  wave.axis = {1.0, 0.0, 0.0};
  wave.amplitude = 0.05;
  wave.frequency = 2.0;
  const MotionSpec spin = rotation(50.0, 0.1, 0.0, {0.2, 0.2, 0.0}, {0, 0, 1});
  RigidWorld world(scene_with(2, {{"paddle", wave}, {"impeller", spin}}));
  const double dt = 1e-3;
  for (int k = 0; k < 137; ++k) world.advance(k * dt, dt, {});
  const double t = 137 * dt;
  for (std::size_t i = 0; i < 2; ++i) {
    const BodyState law = prescribed_state(i == 0 ? wave : spin, 2, t);
    const BodyState& s = world.states()[i];
    EXPECT_EQ(s.center, law.center);
    EXPECT_EQ(s.velocity, law.velocity);
    EXPECT_EQ(s.rotation, law.rotation);
    EXPECT_EQ(s.angular_velocity, law.angular_velocity);
    const BodyState bullet = world.bullet_state(i);
    EXPECT_LT(distance(bullet.center, law.center), 1e-15);
    EXPECT_LT(max_difference(bullet.rotation, law.rotation), 1e-15);
  }
}

TEST(RigidWorld, FreeRotationUnderAConstantMotorTorqueAcceleratesAsOmega0PlusTauTOverI) {
  const double omega0 = 5.0, inertia = 0.02, torque = 0.004, dt = 1e-3, angle0 = 0.3;
  RigidWorld world(scene_with(2, {{"rotor", free_rotation(omega0, inertia, torque, {0.1, 0.05, 0}, {0, 0, 1}, angle0)}}));
  const int steps = 1000;
  for (int n = 1; n <= steps; ++n) {
    world.advance((n - 1) * dt, dt, {});
    const double t = n * dt;
    const double expected = omega0 + torque * t / inertia;
    const BodyState& s = world.states()[0];
    ASSERT_NEAR(s.angular_velocity[2], expected, 1e-9 * expected) << "step " << n;
    ASSERT_EQ(s.angular_velocity[0], 0.0);
    ASSERT_EQ(s.angular_velocity[1], 0.0);
    // theta_n = theta0 + sum_k w_k dt with w_k = w0 + k tau dt / I (semi-implicit Euler).
    const double angle = angle0 + omega0 * t + torque / inertia * dt * dt * n * (n + 1) / 2.0;
    ASSERT_NEAR(s.angle, angle, 1e-9 * angle) << "step " << n;
  }
  EXPECT_NEAR(world.states()[0].angular_velocity[2], 5.2, 1e-9 * 5.2);  // the rotor did speed up
  // Bullet's own orientation agrees with the angle accumulated in double.
  EXPECT_LT(max_difference(world.bullet_state(0).rotation, world.states()[0].rotation), 1e-9);
}

TEST(RigidWorld, TheHingeHoldsAFreeBodyAgainstOffAxisTorqueAndForce) {
  const Vec3 axis = normalised({1.0, 2.0, 2.0});
  const Vec3 center{0.3, -0.2, 0.5};
  const double omega0 = -4.0, inertia = 0.05, motor = 0.01, dt = 5e-4;
  RigidWorld world(scene_with(3, {{"rotor", free_rotation(omega0, inertia, motor, center, axis)}}));
  BodyLoad load;
  load.torque = {0.7, -0.3, 0.2};    // off-axis components and an axial one
  load.force = {150.0, -80.0, 40.0};  // would carry the body away if it were applied
  const std::vector<BodyLoad> loads{load};
  const double axial = dot(load.torque, axis) + motor;
  ASSERT_GT(std::abs(axial), 0.01);
  const int steps = 1000;
  for (int n = 1; n <= steps; ++n) world.advance((n - 1) * dt, dt, loads);
  const double t = steps * dt;
  const double expected = omega0 + axial * t / inertia;
  const BodyState& s = world.states()[0];
  EXPECT_NEAR(dot(s.angular_velocity, axis), expected, 1e-9 * std::abs(expected));
  EXPECT_LT(norm(cross(s.angular_velocity, axis)), 1e-15);  // the state's rate is along the axis
  // Bullet's body: the centre has not moved, the rotation stayed on the axis.
  const BodyState bullet = world.bullet_state(0);
  EXPECT_LT(distance(bullet.center, center), 1e-12);
  EXPECT_LT(norm(bullet.velocity), 1e-12);
  EXPECT_LT(norm(cross(bullet.angular_velocity, axis)), 1e-12 * std::abs(expected));
  EXPECT_NEAR(dot(bullet.angular_velocity, axis), expected, 1e-9 * std::abs(expected));
  EXPECT_LT(max_difference(bullet.rotation, s.rotation), 1e-9);
  // The axis is a fixed line of the body: R axis = axis.
  const Vec3 on_axis{center[0] + axis[0], center[1] + axis[1], center[2] + axis[2]};
  EXPECT_LT(distance(s.place(on_axis), on_axis), 1e-14);
}

TEST(RigidWorld, AFreeBodyWithoutTorqueKeepsOmega0) {
  const double omega0 = 37.0, dt = 2e-4, angle0 = -0.5;
  RigidWorld world(scene_with(2, {{"rotor", free_rotation(omega0, 0.003, 0.0, {0, 0, 0}, {0, 0, 1}, angle0)}}));
  const int steps = 1000;
  for (int n = 1; n <= steps; ++n) world.advance((n - 1) * dt, dt, {});
  EXPECT_NEAR(world.states()[0].angular_velocity[2], omega0, 1e-12 * omega0);
  EXPECT_NEAR(world.states()[0].angle, angle0 + omega0 * steps * dt, 1e-11);
  EXPECT_NEAR(world.time(), steps * dt, 1e-15);
}

TEST(RigidWorld, RefusesAStepThatBulletWouldClamp) {
  RigidWorld world(scene_with(2, {{"rotor", free_rotation(100.0, 1.0, 0.0, {0, 0, 0}, {0, 0, 1})}}));
  EXPECT_NO_THROW(world.advance(0.0, 1e-3, {}));
  EXPECT_THROW(world.advance(1e-3, 0.01, {}), NumericalError);  // 1 rad in one step > pi/4
  EXPECT_THROW(world.advance(1e-3, 0.0, {}), std::invalid_argument);
  EXPECT_THROW(world.advance(1e-3, 1e-3, std::vector<BodyLoad>(2)), std::invalid_argument);
}

TEST(RigidWorld, RejectsMotionsItCannotRun) {
  EXPECT_THROW(RigidWorld(scene_with(2, {{"rotor", free_rotation(1.0, 0.0, 0.0, {}, {0, 0, 1})}})), InputError);
  MotionSpec empty_table;
  empty_table.type = MotionType::Table;
  EXPECT_THROW(RigidWorld(scene_with(2, {{"flap", empty_table}})), InputError);
  // An unknown motion type cannot reach the rigid world: the type is an enum, and the scene
  // parser refuses names it does not know (test_scene.cpp: "motion.type", "is not one of").
}
