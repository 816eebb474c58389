#pragma once
// The fluid side of the rigid-body coupling (the Chrono::FSI seam): body states in, loads out.
// Its stages run around the solver's: "bodies" before (poses at t + dt from the rigid-body
// module, body particles placed exactly), "loads" and "penetration_guard" after (the fluid's
// load of the step, its time integrals, fluid particles put back out of moving bodies). It also
// gives the CFL condition the speed of the fastest body surface.
#include <memory>
#include <string>
#include <vector>

#include "core/bodies.hpp"
#include "core/particles.hpp"
#include "core/stage.hpp"
#include "sim/method.hpp"
#include "sim/modules.hpp"
#include "sim/scene_builder.hpp"

namespace ringflow {

class BodyCoupling {
 public:
  // Builds the rigid-body world and (for moving bodies) the guard through the modules; throws
  // InputError when the scene has bodies and a module is missing. No bodies: inactive, no stages.
  BodyCoupling(const Scene& scene, const Modules& modules);
  bool active() const { return dynamics_ != nullptr; }
  bool has_guard() const { return guard_ != nullptr; }
  // Steps in which body b's particles were placed: every step for a moving body, never for one
  // at rest (a scene whose bodies all rest has no "bodies" stage).
  long placements(std::size_t b) const;

  // The poses at t = 0 (build the particles at them), then the built bodies (their extent).
  const std::vector<BodyState>& states() const { return states_; }
  void attach(const BuiltScene& built, ParticleSet& particles, MethodSolver& solver, const Real& time);

  // The speed of the fastest moving body surface now [m/s] (0 without bodies).
  Real max_surface_speed() const;
  // ... at time t by the prescribed laws (a free body at its present rate): a body that speeds
  // up during a step (a ramp) must set that step by its speed at the step's end.
  Real max_surface_speed_at(Real t) const;
  // The stages before and after the solver's (empty when inactive).
  const Pipeline& before() const { return before_; }
  const Pipeline& after() const { return after_; }
  Pipeline& before() { return before_; }
  Pipeline& after() { return after_; }

  const std::vector<BodyLoad>& loads() const { return loads_; }
  const std::vector<Vec3>& torque_integral() const { return torque_sum_; }  // int T dt [N m s]
  const std::vector<Real>& shaft_work() const { return work_sum_; }         // -int T . omega dt [J]
  std::size_t penetration_corrections() const { return corrections_; }
  std::size_t most_corrections() const { return most_corrections_; }
  long most_corrections_step() const { return most_corrections_step_; }
  // The deepest below a body's surface that a corrected fluid particle was [m].
  Real deepest_correction() const { return deepest_correction_; }
  void set_step_index(long step) { step_ = step; }

  // A checkpoint: the bodies' states and dynamics, the last step's loads (a free body's next
  // advance reads them) and the integrals and counters of the run so far.
  void save_state(StateArchive& archive) const;
  void restore_state(const StateArchive& archive);

 private:
  void place_body_particles();
  void collect_loads(Real dt);
  void guard_step();

  std::unique_ptr<BodyDynamics> dynamics_;
  std::unique_ptr<PenetrationGuard> guard_;
  std::vector<BodyState> states_;
  std::vector<std::uint8_t> moves_;
  bool any_moving_ = false;
  std::vector<MotionSpec> motions_;
  int dimension_ = 2;
  std::vector<Real> max_radius_;
  std::vector<BodyLoad> loads_;
  std::vector<Real> sums_;  // 6 per body: force, torque
  std::vector<Vec3> torque_sum_;
  std::vector<Real> work_sum_;
  std::size_t corrections_ = 0, most_corrections_ = 0;
  long most_corrections_step_ = 0, step_ = 0;
  Real deepest_correction_ = 0.0;
  ParticleSet* particles_ = nullptr;
  MethodSolver* solver_ = nullptr;
  const Real* time_ = nullptr;
  Pipeline before_, after_;
};

}  // namespace ringflow
