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
#include <string>

#include "core/bodies.hpp"
#include "model/scene.hpp"

namespace ringflow {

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
