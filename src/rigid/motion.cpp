#include "rigid/motion.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace ringflow {

namespace {


// The table's value and slope at t (the interpolation rule in motion.hpp).
struct TableSample {
  Vec3 value{};
  Vec3 slope{};
};

TableSample sample_table(const MotionSpec& motion, Real t) {
  const auto& times = motion.table_time;
  const auto& values = motion.table_value;
  const std::size_t n = std::min(times.size(), values.size());
  if (n == 0) return {};
  if (t < times.front()) return {values.front(), {}};
  if (t >= times[n - 1]) return {values[n - 1], {}};
  // times[i] <= t < times[i + 1], so times[i + 1] > times[i] even with repeated times.
  const auto upper = std::upper_bound(times.begin(), times.begin() + static_cast<std::ptrdiff_t>(n), t);
  const std::size_t i = static_cast<std::size_t>(upper - times.begin()) - 1;
  const Real span = times[i + 1] - times[i];
  const Real fraction = (t - times[i]) / span;
  TableSample sample;
  for (int c = 0; c < 3; ++c) {
    const Real rise = values[i + 1][c] - values[i][c];
    sample.value[c] = values[i][c] + fraction * rise;
    sample.slope[c] = rise / span;
  }
  return sample;
}

BodyState rotated_state(const MotionSpec& motion, const Vec3& axis, Real angle, Real rate) {
  BodyState state;
  state.reference_center = motion.center;
  state.center = motion.center;
  state.rotation = axis_rotation(axis, angle);
  state.angular_velocity = rate * axis;
  state.angle = angle;
  return state;
}

BodyState translated_state(const MotionSpec& motion, const Vec3& displacement, const Vec3& velocity) {
  BodyState state;
  state.reference_center = motion.center;
  state.center = motion.center + displacement;
  state.velocity = velocity;
  return state;
}

}  // namespace

Vec3 motion_axis(const MotionSpec& motion, int dimension) {
  const bool rotates = motion.type == MotionType::Rotation || motion.type == MotionType::FreeRotation || motion.type == MotionType::Table;
  if (dimension == 2 && rotates) return {0.0, 0.0, 1.0};
  const Vec3& a = motion.axis;
  const Real length = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  if (!(length > 0.0) || !std::isfinite(length)) throw std::invalid_argument("motion axis must be a non-zero vector");
  return (1.0 / length) * a;
}

Real ramped_rate(const MotionSpec& motion, Real t) {
  const Real ramp = motion.ramp_time;
  if (ramp <= 0.0 || t >= ramp) return motion.omega;
  if (t <= 0.0) return 0.0;
  return 0.5 * motion.omega * (1.0 - std::cos(std::numbers::pi * t / ramp));
}

Real ramped_angle(const MotionSpec& motion, Real t) {
  const Real ramp = motion.ramp_time;
  const Real w = motion.omega;
  if (ramp <= 0.0) return motion.angle + w * t;
  if (t <= 0.0) return motion.angle;
  if (t < ramp) return motion.angle + 0.5 * w * (t - ramp / std::numbers::pi * std::sin(std::numbers::pi * t / ramp));
  return motion.angle + 0.5 * w * ramp + w * (t - ramp);
}

std::array<Real, 9> axis_rotation(const Vec3& k, Real angle) {
  const Real c = std::cos(angle), s = std::sin(angle), v = 1.0 - c;
  return {c + v * k[0] * k[0],        v * k[0] * k[1] - s * k[2], v * k[0] * k[2] + s * k[1],
          v * k[1] * k[0] + s * k[2], c + v * k[1] * k[1],        v * k[1] * k[2] - s * k[0],
          v * k[2] * k[0] - s * k[1], v * k[2] * k[1] + s * k[0], c + v * k[2] * k[2]};
}

BodyState prescribed_state(const MotionSpec& motion, int dimension, Real t) {
  if (motion.type == MotionType::Rotation) {
    return rotated_state(motion, motion_axis(motion, dimension), ramped_angle(motion, t), ramped_rate(motion, t));
  }
  if (motion.type == MotionType::FreeRotation) {
    return rotated_state(motion, motion_axis(motion, dimension), motion.angle, motion.omega);
  }
  if (motion.type == MotionType::Translation) {
    return translated_state(motion, t * motion.velocity, motion.velocity);
  }
  if (motion.type == MotionType::Oscillation) {
    const Vec3 axis = motion_axis(motion, dimension);
    const Real two_pi_f = 2.0 * std::numbers::pi * motion.frequency;
    const Real phase = two_pi_f * t + motion.phase;
    return translated_state(motion, (motion.amplitude * std::sin(phase)) * axis,
                            (motion.amplitude * two_pi_f * std::cos(phase)) * axis);
  }
  if (motion.type == MotionType::Table) {
    const TableSample sample = sample_table(motion, t);
    if (motion.table_is_angle) {
      return rotated_state(motion, motion_axis(motion, dimension), sample.value[0], sample.slope[0]);
    }
    return translated_state(motion, sample.value, sample.slope);
  }
  throw std::invalid_argument("unknown motion type \"" + std::string(name_of(motion.type)) + "\"");
}

}  // namespace ringflow
