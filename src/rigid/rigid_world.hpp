#pragma once
// The rigid-body module's BodyDynamics: one Bullet rigid body per [[body]] in a
// btDiscreteDynamicsWorld (Debian's double-precision Bullet, zero gravity, no contacts between
// bodies). Bullet stays behind this header (pimpl): the core and the tests see plain data only.
//
//   prescribed motions (rotation, translation, oscillation, table): kinematic Bullet bodies whose
//     motion state hands Bullet the law's pose at t + dt; the state handed to the core is the law
//     evaluated at t + dt in double (model/motions.hpp), never integrated.
//   free_rotation: a dynamic Bullet body (mass 1 kg, centre of mass at motion.center, all three
//     principal moments = motion.inertia, local z = the axis) on a btHingeConstraint through the
//     centre along the axis. Each step applies the torque (load.torque . axis + motion.torque)
//     about the axis only (the hinge takes the rest; the loads' forces do not move it) and steps
//     Bullet by exactly dt (one substep, no interpolation). The rate is Bullet's angular velocity
//     along the axis; the angle is accumulated in double, theta += w_new dt (Bullet's own
//     semi-implicit Euler), and R is the rotation by theta about the axis.
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "core/bodies.hpp"
#include "model/scene.hpp"

namespace ringflow {

class RigidWorld : public BodyDynamics {
 public:
  // One body per scene.bodies entry. Throws InputError on a motion it cannot run (unknown type,
  // a free_rotation without a positive inertia, a table that is empty or not increasing in time).
  explicit RigidWorld(const Scene& scene);
  ~RigidWorld() override;
  RigidWorld(const RigidWorld&) = delete;
  RigidWorld& operator=(const RigidWorld&) = delete;

  // From t to t + dt (dt > 0). `loads`: one per body, or empty for no fluid load. Throws
  // NumericalError when a free body would turn by pi/4 or more in one step (Bullet's orientation
  // update, btTransformUtil::integrateTransform, clamps the turn there and its pose would lag the
  // angle) or when Bullet does not take exactly one step.
  void advance(Real t, Real dt, const std::vector<BodyLoad>& loads) override;
  const std::vector<BodyState>& states() const override;
  std::vector<std::string> describe() const override;
  // The time and states, and for a free body Bullet's pose and velocities and the accumulated
  // angle: a restored world advances bitwise as the one that was saved.
  void save_state(StateArchive& archive, const std::string& prefix) const override;
  void restore_state(const StateArchive& archive, const std::string& prefix) override;

  // The time of states() [s]: 0 after construction, t + dt after advance(t, dt, ...).
  Real time() const;
  // Bullet's own view of body i, for checks: the centre and orientation of its Bullet body (R in
  // the reference-frame convention of BodyState), its linear and full angular velocity (for a
  // kinematic body, Bullet's finite difference of the last two poses); angle is left 0.
  BodyState bullet_state(std::size_t body) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A RigidWorld for the scene's bodies, or nullptr when the scene has none (no Bullet world then).
std::unique_ptr<BodyDynamics> make_rigid_world(const Scene& scene);

}  // namespace ringflow
