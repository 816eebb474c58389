#include "sim/coupling.hpp"

#include <algorithm>
#include <cmath>

#include "model/motions.hpp"

namespace ringflow {

BodyCoupling::BodyCoupling(const Scene& scene, const Modules& modules) {
  if (scene.bodies.empty()) return;
  const std::string file = scene.file_label();
  if (!modules.dynamics) throw InputError(file, "body", "rigid bodies need the rigid-body module (the ringflow executable has it)");
  dynamics_ = modules.dynamics(scene);
  const bool any_moving = std::any_of(scene.bodies.begin(), scene.bodies.end(), [](const BodySpec& b) { return b.moves(); });
  any_moving_ = any_moving;
  if (any_moving) {
    if (!modules.guard) throw InputError(file, "body", "moving bodies need the penetration guard (the ringflow executable has it)");
    guard_ = modules.guard(scene);
  }
  states_ = dynamics_->states();
  for (const auto& b : scene.bodies) {
    moves_.push_back(b.moves());
    motions_.push_back(b.motion);
  }
  dimension_ = scene.simulation.dimension;
  loads_.assign(scene.bodies.size(), BodyLoad{});
  torque_sum_.assign(scene.bodies.size(), Vec3{0.0, 0.0, 0.0});
  work_sum_.assign(scene.bodies.size(), 0.0);
}

void BodyCoupling::attach(const BuiltScene& built, ParticleSet& particles, MethodSolver& solver, const Real& time) {
  particles_ = &particles;
  solver_ = &solver;
  time_ = &time;
  solver.set_body_states(states_);
  if (!active()) return;
  for (const auto& b : built.bodies) max_radius_.push_back(b.max_radius);
  // Bodies at rest are built where they stay: without a moving body there is nothing to advance
  // or place, and the step runs no "bodies" stage (their loads are still collected).
  if (any_moving_) {
    Stage& bodies = before_.add("bodies", "poses at t + dt, body particles placed exactly, velocities v + w x r",
                                [this](Real dt) {
                                  // Driven by the fluid's load of the last step.
                                  dynamics_->advance(*time_, dt, loads_);
                                  states_ = dynamics_->states();
                                  place_body_particles();
                                });
    bodies.details = dynamics_->describe();
  }
  after_.add("loads", "the fluid's force and torque on each body (the pair terms' reactions)",
             [this](Real dt) { collect_loads(dt); });
  if (guard_) {
    Stage& g = after_.add("penetration_guard", "fluid particles deeper than l0/2 inside a moving body held at l0/2 below its surface",
                          [this](Real) { guard_step(); });
    g.details = guard_->describe();
  }
}

long BodyCoupling::placements(std::size_t b) const {
  const Stage* bodies = before_.find("bodies");
  return bodies && b < moves_.size() && moves_[b] ? bodies->calls : 0;
}

Real BodyCoupling::max_surface_speed() const {
  Real fastest = 0.0;
  for (std::size_t b = 0; b < states_.size(); ++b) {
    if (!moves_[b]) continue;
    const BodyState& st = states_[b];
    const Real w = std::sqrt(st.angular_velocity[0] * st.angular_velocity[0] + st.angular_velocity[1] * st.angular_velocity[1] +
                             st.angular_velocity[2] * st.angular_velocity[2]);
    const Real v = std::sqrt(st.velocity[0] * st.velocity[0] + st.velocity[1] * st.velocity[1] + st.velocity[2] * st.velocity[2]);
    fastest = std::max(fastest, v + w * max_radius_[b]);
  }
  return fastest;
}

Real BodyCoupling::max_surface_speed_at(Real t) const {
  Real fastest = 0.0;
  for (std::size_t b = 0; b < states_.size(); ++b) {
    if (!moves_[b]) continue;
    const BodyState st = motions_[b].type == MotionType::FreeRotation ? states_[b] : prescribed_state(motions_[b], dimension_, t);
    fastest = std::max(fastest, norm(st.velocity) + norm(st.angular_velocity) * max_radius_[b]);
  }
  return fastest;
}

// Body particles sit where their body's pose puts their reference coordinates, exactly (never
// integrated: no drift over many revolutions), and move with the body: v + omega x (x - c).
// Bodies at rest are left alone.
void BodyCoupling::place_body_particles() {
  ParticleSet& ps = *particles_;
  const std::size_t n = ps.size();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t b = ps.body[i];
    if (b < 0 || !moves_[static_cast<std::size_t>(b)]) continue;
    const BodyState& st = states_[static_cast<std::size_t>(b)];
    const Vec3 x = st.place({ps.qx[i], ps.qy[i], ps.qz[i]});
    const Vec3 v = st.velocity_at(x);
    ps.x[i] = x[0];
    ps.y[i] = x[1];
    ps.z[i] = x[2];
    ps.vx[i] = v[0];
    ps.vy[i] = v[1];
    ps.vz[i] = v[2];
  }
}

// The step's load on each body: the force and the torque about the body's centre of the
// reactions on its particles, summed in slot order (the same sums at any thread count).
void BodyCoupling::collect_loads(Real dt) {
  const BodyReactions& r = solver_->body_reactions();
  sums_.assign(6 * loads_.size(), 0.0);
  for (std::size_t k = 0; k < r.size(); ++k) {
    const auto b = static_cast<std::size_t>(r.body[k]);
    Real* s = sums_.data() + 6 * b;
    add_force_and_torque(s, states_[b].center, {r.x[k], r.y[k], r.z[k]}, {r.fx[k], r.fy[k], r.fz[k]});
    s[3] += r.mx[k];  // the moments of pair terms that act off the particle (core/reactions.hpp)
    s[4] += r.my[k];
    s[5] += r.mz[k];
  }
  for (std::size_t b = 0; b < loads_.size(); ++b)
    for (int a = 0; a < 3; ++a) {
      loads_[b].force[a] = sums_[6 * b + a];
      loads_[b].torque[a] = sums_[6 * b + 3 + a];
    }
  for (std::size_t b = 0; b < loads_.size(); ++b) {
    const Vec3& w = states_[b].angular_velocity;
    for (int a = 0; a < 3; ++a) torque_sum_[b][a] += dt * loads_[b].torque[a];
    work_sum_[b] -= dt * (loads_[b].torque[0] * w[0] + loads_[b].torque[1] * w[1] + loads_[b].torque[2] * w[2]);
  }
}

void BodyCoupling::guard_step() {
  const std::size_t corrected = guard_->correct(*particles_, states_);
  corrections_ += corrected;
  if (corrected > 0) deepest_correction_ = std::max(deepest_correction_, guard_->deepest());
  if (corrected > most_corrections_) {
    most_corrections_ = corrected;
    most_corrections_step_ = step_;
  }
}

void BodyCoupling::save_state(StateArchive& archive) const {
  if (!active()) return;
  dynamics_->save_state(archive, "bodies/dynamics/");
  std::vector<Real> states, loads, torque, work;
  for (std::size_t b = 0; b < states_.size(); ++b) {
    const auto s = flatten(states_[b]);
    states.insert(states.end(), s.begin(), s.end());
    for (const Vec3* v : {&loads_[b].force, &loads_[b].torque}) loads.insert(loads.end(), v->begin(), v->end());
    torque.insert(torque.end(), torque_sum_[b].begin(), torque_sum_[b].end());
    work.push_back(work_sum_[b]);
  }
  archive.put("bodies/states", states);
  archive.put("bodies/loads", loads);
  archive.put("bodies/torque_integral", torque);
  archive.put("bodies/shaft_work", work);
  archive.put("bodies/corrections", std::vector<std::int64_t>{static_cast<std::int64_t>(corrections_),
                                                              static_cast<std::int64_t>(most_corrections_),
                                                              most_corrections_step_, step_});
  archive.put("bodies/deepest_correction", std::vector<Real>{deepest_correction_});
}

void BodyCoupling::restore_state(const StateArchive& archive) {
  if (!active()) return;
  dynamics_->restore_state(archive, "bodies/dynamics/");
  const std::size_t count = states_.size();
  const auto& states = archive.array<Real>("bodies/states", kBodyStateValues * count);
  const auto& loads = archive.array<Real>("bodies/loads", 6 * count);
  const auto& torque = archive.array<Real>("bodies/torque_integral", 3 * count);
  const auto& work = archive.array<Real>("bodies/shaft_work", count);
  for (std::size_t b = 0; b < count; ++b) {
    states_[b] = unflatten_body_state(states.data() + kBodyStateValues * b);
    for (int a = 0; a < 3; ++a) {
      loads_[b].force[a] = loads[6 * b + a];
      loads_[b].torque[a] = loads[6 * b + 3 + a];
      torque_sum_[b][a] = torque[3 * b + a];
    }
    work_sum_[b] = work[b];
  }
  const auto& counters = archive.array<std::int64_t>("bodies/corrections", 4);
  corrections_ = static_cast<std::size_t>(counters[0]);
  most_corrections_ = static_cast<std::size_t>(counters[1]);
  most_corrections_step_ = counters[2];
  step_ = counters[3];
  // (A checkpoint written before 2026-12-18 has no depth: 0 until the next correction.)
  deepest_correction_ =
      archive.has("bodies/deepest_correction") ? archive.array<Real>("bodies/deepest_correction", 1)[0] : 0.0;
}

}  // namespace ringflow
