#pragma once
// Body motions (docs/scene-format.md, [[body]] motion), one home: the laws below as pure
// functions of time in double, whether a motion moves at all, the fastest speed of a point at a
// given radius, the description, and the keys (parse and write, model/scene.cpp calls them).
// Adding a prescribed motion type: its name in model/choices.hpp and its law, keys and
// description here; the rigid module (src/rigid) runs every prescribed law as a kinematic body.
//
// The laws, in double. The rigid world hands these states to the core as they are: a prescribed pose is
// evaluated at t, never integrated, so thousands of revolutions do not drift.
//
//   rotation       about `center` and the unit `axis` (2D: z). With T = ramp_time > 0 the rate
//                  ramps as  w(t) = w (1 - cos(pi t / T)) / 2  for 0 <= t < T, then w; the angle is
//                  its integral  theta(t) = angle + w/2 (t - T/pi sin(pi t / T))  for t < T, then
//                  angle + w T / 2 + w (t - T). T = 0: theta = angle + w t. Before t = 0 the body
//                  rests at `angle` (with a ramp) or follows angle + w t (without one).
//   translation    center = center0 + velocity t, R = identity.
//   oscillation    center = center0 + A sin(2 pi f t + phase) axis,
//                  velocity = A 2 pi f cos(2 pi f t + phase) axis, R = identity.
//   table          linear interpolation of (table_time, table_value). table_is_angle: a rotation
//                  about center/axis by the interpolated angle (motion.angle is not added), with
//                  w = the segment's slope; else the displacement center = center0 + d(t) with
//                  velocity = the segment's slope. Before the first time the first value holds and
//                  after the last time the last value, both with zero velocity; at a sample time
//                  the segment that starts there gives the slope. An empty table is no motion.
//   free_rotation  only the initial state (angle, omega along axis) for every t: the rigid world
//                  integrates it from the torques.
//
// reference_center is motion.center for every law; R maps the reference frame to the world
// (BodyState in core/bodies.hpp).
#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "core/bodies.hpp"
#include "model/choices.hpp"

namespace ringflow {

enum class MotionType { Rotation, Translation, Oscillation, Table, FreeRotation };
template <>
struct ChoiceNames<MotionType> {
  static constexpr std::array names{std::pair{MotionType::Rotation, "rotation"}, std::pair{MotionType::Translation, "translation"},
                                    std::pair{MotionType::Oscillation, "oscillation"}, std::pair{MotionType::Table, "table"},
                                    std::pair{MotionType::FreeRotation, "free_rotation"}};
};

// A body's motion (docs/scene-format.md: motions). Angles are stored in radians, speeds in rad/s.
struct MotionSpec {
  MotionType type = MotionType::Rotation;
  Vec3 center{0.0, 0.0, 0.0};     // rotation centre (the body frame's origin of rotation) [m]
  Vec3 axis{0.0, 0.0, 1.0};       // rotation / oscillation axis (unit); 2D rotations: z
  Real omega = 0.0;               // rotation: final rate; free_rotation: initial rate [rad/s]
  Real ramp_time = 0.0;           // rotation: omega (1 - cos(pi t / ramp)) / 2 until ramp [s]
  Real angle = 0.0;               // initial angle [rad]
  Vec3 velocity{0.0, 0.0, 0.0};   // translation [m/s]
  Real amplitude = 0.0;           // oscillation [m]
  Real frequency = 0.0;           // oscillation [Hz]
  Real phase = 0.0;               // oscillation [rad]: x = c + A sin(2 pi f t + phase) axis
  // table: the CSV (time, angle [deg]) about center/axis, or (time, x, y[, z]) displacements [m]
  std::string file;
  std::filesystem::path path;
  bool table_is_angle = true;
  std::vector<Real> table_time;
  std::vector<Vec3> table_value;  // angle (radians) in [0], or the displacement
  Real inertia = 0.0;             // free_rotation [kg m^2] (per metre of depth in 2D)
  Real torque = 0.0;              // free_rotation: motor (+) or brake (-) torque about axis [N m]
};


// False for a motion that never moves its body (a rotation or translation at zero speed, a
// constant table): such a body is a static wall.
bool moves(const MotionSpec& motion);

// The fastest speed of a body point at distance `radius` from the motion's centre, over the
// whole motion [m/s] (free rotation: its initial rate).
Real max_surface_speed(const MotionSpec& motion, Real radius);

// One line: the law and its parameters (the rigid module adds how it drives the body).
std::string describe(const MotionSpec& motion, int dimension);

// The state of a body that follows `motion` at time t [s]. `dimension` 2 rotates about z.
BodyState prescribed_state(const MotionSpec& motion, int dimension, Real t);

// The unit rotation / oscillation axis: (0, 0, 1) for rotations in 2D, else motion.axis
// normalised. Throws std::invalid_argument on a zero or non-finite axis.
Vec3 motion_axis(const MotionSpec& motion, int dimension);

// The ramped rotation law: its rate w(t) [rad/s] and angle theta(t) [rad] (see above).
Real ramped_rate(const MotionSpec& motion, Real t);
Real ramped_angle(const MotionSpec& motion, Real t);

// Rodrigues' formula: R = cos(a) I + sin(a) [k]x + (1 - cos(a)) k k^T for the unit axis k,
// row-major (the layout of BodyState::rotation).
std::array<Real, 9> axis_rotation(const Vec3& unit_axis, Real angle);

}  // namespace ringflow
