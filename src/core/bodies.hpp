#pragma once
// What crosses between the rigid-body module (src/rigid, Bullet) and the fluid core: plain data
// only (as Chrono::FSI's body states in, body forces out). The core never includes a Bullet or
// FCL header; the run is handed the implementations (sim/modules.hpp).
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "core/state_archive.hpp"
#include "core/types.hpp"

namespace ringflow {

class ParticleSet;

// The pose and velocity of one body at a time t. A body particle with body-frame (reference)
// coordinates q sits at  x = center + R (q - reference_center)  and moves with
// v = velocity + angular_velocity x (x - center). R maps the reference frame (the shape as written
// in the scene) to the world; at t = 0 it holds the motion's initial angle.
struct BodyState {
  Vec3 reference_center{};                              // the rotation centre as written [m]
  Vec3 center{};                                        // where it is now [m]
  std::array<Real, 9> rotation{1, 0, 0, 0, 1, 0, 0, 0, 1};  // R, row-major
  Vec3 velocity{};                                      // of the centre [m/s]
  Vec3 angular_velocity{};                              // [rad/s]
  Real angle = 0.0;                                     // about the motion's axis [rad] (output)

  Vec3 place(const Vec3& q) const {
    const Real a = q[0] - reference_center[0], b = q[1] - reference_center[1], c = q[2] - reference_center[2];
    const auto& r = rotation;
    return {center[0] + r[0] * a + r[1] * b + r[2] * c, center[1] + r[3] * a + r[4] * b + r[5] * c,
            center[2] + r[6] * a + r[7] * b + r[8] * c};
  }
  // The inverse of place(): a world point in the reference frame.
  Vec3 to_reference(const Vec3& x) const {
    const Real a = x[0] - center[0], b = x[1] - center[1], c = x[2] - center[2];
    const auto& r = rotation;
    return {reference_center[0] + r[0] * a + r[3] * b + r[6] * c, reference_center[1] + r[1] * a + r[4] * b + r[7] * c,
            reference_center[2] + r[2] * a + r[5] * b + r[8] * c};
  }
  Vec3 velocity_at(const Vec3& x) const {
    const Real a = x[0] - center[0], b = x[1] - center[1], c = x[2] - center[2];
    const auto& w = angular_velocity;
    return {velocity[0] + w[1] * c - w[2] * b, velocity[1] + w[2] * a - w[0] * c, velocity[2] + w[0] * b - w[1] * a};
  }
};

// The fluid's load on one body over the last step: force [N] and torque about BodyState::center
// [N m] (per metre of depth in 2D: N/m, N m/m).
struct BodyLoad {
  Vec3 force{};
  Vec3 torque{};
};

// Adds force f acting at `at` to a body's six load sums: the force, and the torque about `center`.
inline void add_force_and_torque(Real* sum, const Vec3& center, const Vec3& at, const Vec3& f) {
  const Real rx = at[0] - center[0], ry = at[1] - center[1], rz = at[2] - center[2];
  sum[0] += f[0];
  sum[1] += f[1];
  sum[2] += f[2];
  sum[3] += ry * f[2] - rz * f[1];
  sum[4] += rz * f[0] - rx * f[2];
  sum[5] += rx * f[1] - ry * f[0];
}

// Advances the bodies' motions (prescribed, or integrated from the fluid load).
class BodyDynamics {
 public:
  virtual ~BodyDynamics() = default;
  // From t to t + dt; `loads` is the fluid's load of the step that ended at t (one per body).
  virtual void advance(Real t, Real dt, const std::vector<BodyLoad>& loads) = 0;
  // One per body, in the scene's [[body]] order; at t = 0 after construction.
  virtual const std::vector<BodyState>& states() const = 0;
  // One line per body for the pipeline printout.
  virtual std::vector<std::string> describe() const = 0;
  // A checkpoint: the states and whatever the next advance() reads (an integrated body's rate).
  virtual void save_state(StateArchive& archive, const std::string& prefix) const = 0;
  virtual void restore_state(const StateArchive& archive, const std::string& prefix) = 0;
};

// BodyState as 22 numbers (a checkpoint's entry) and back.
inline std::vector<Real> flatten(const BodyState& s) {
  std::vector<Real> out;
  for (const Vec3* v : {&s.reference_center, &s.center}) out.insert(out.end(), v->begin(), v->end());
  out.insert(out.end(), s.rotation.begin(), s.rotation.end());
  for (const Vec3* v : {&s.velocity, &s.angular_velocity}) out.insert(out.end(), v->begin(), v->end());
  out.push_back(s.angle);
  return out;
}
inline BodyState unflatten_body_state(const Real* v) {
  BodyState s;
  for (int a = 0; a < 3; ++a) {
    s.reference_center[a] = v[a];
    s.center[a] = v[3 + a];
    s.velocity[a] = v[15 + a];
    s.angular_velocity[a] = v[18 + a];
  }
  for (int k = 0; k < 9; ++k) s.rotation[k] = v[6 + k];
  s.angle = v[21];
  return s;
}
constexpr std::size_t kBodyStateValues = 22;

// Puts back fluid particles that ended a step inside a moving body: onto its surface (plus a
// small offset), with the normal velocity of the body there. Returns the number corrected;
// deepest() is how far below the body's surface the deepest of them was [m] (0 when none).
class PenetrationGuard {
 public:
  virtual ~PenetrationGuard() = default;
  virtual std::size_t correct(ParticleSet& particles, const std::vector<BodyState>& states) = 0;
  virtual Real deepest() const { return 0.0; }
  virtual std::vector<std::string> describe() const = 0;
};

}  // namespace ringflow
