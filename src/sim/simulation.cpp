#include "sim/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include <omp.h>

#include "sim/health.hpp"

namespace ringflow {

namespace {
using Clock = std::chrono::steady_clock;
}  // namespace

namespace {
// A [pump] scene's meshes exist before anything reads them (the guard, the voxeliser).
Scene with_pump_meshes(Scene scene, const Modules& modules) {
  if (!scene.pump) return scene;
  if (!modules.pump_meshes)
    throw InputError(scene.file_label(), "pump", "the parametric pump needs the geometry module (the ringflow executable has it)");
  try {
    modules.pump_meshes(scene);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(scene.file_label(), "pump", e.what());
  }
  return scene;
}
}  // namespace

Simulation::Simulation(Scene scene, const Modules& modules)
    : scene_(with_pump_meshes(std::move(scene), modules)), coupling_(scene_, modules) {
  const std::string file = scene_.file_label();
  const auto& sim = scene_.simulation;
  modules_used_.pump_meshes = scene_.pump.has_value();
  modules_used_.rigid_bodies = coupling_.active();
  modules_used_.penetration_guard = coupling_.has_guard();
  // The mesh module, counted: a scene without mesh shapes must never call it.
  MeshBuilder meshes;
  if (modules.meshes.particles)
    meshes.particles = [this, inner = modules.meshes.particles](const MeshRequest& r) {
      ++modules_used_.mesh_queries;
      return inner(r);
    };
  if (modules.meshes.excluded)
    meshes.excluded = [this, inner = modules.meshes.excluded](const MeshRequest& r, const std::vector<Vec3>& points) {
      ++modules_used_.mesh_queries;
      return inner(r, points);
    };
  built_ = build_scene(scene_, coupling_.states(), meshes);
  ParticleSet& ps = built_.particles;
  result_.fluid = ps.count(ParticleKind::Fluid);
  result_.wall = ps.count(ParticleKind::Wall);
  result_.dummy = ps.count(ParticleKind::Dummy);
  if (result_.fluid == 0) throw InputError(file, "fluid_region", "the fluid regions hold no particle at this spacing");
  speed_limit_ = sim.speed_limit > 0.0 ? sim.speed_limit : 10.0 * built_.expected_max_speed;
  if (!(speed_limit_ > 0.0))
    throw InputError(file, "simulation.speed_limit",
                     "the expected maximum speed is 0 (no gravity or no fluid height); set speed_limit explicitly");
  method_ = make_method(scene_, built_.expected_max_speed, ps);
  // What a step writes: the method's columns, and the bodies' placement and the guard's
  // corrections (positions and velocities).
  step_columns_ = method_->changed_columns();
  if (coupling_.active())
    step_columns_ |= sim.dimension == 3 ? column_set({Column::X, Column::Y, Column::Z, Column::Vx, Column::Vy, Column::Vz})
                                        : column_set({Column::X, Column::Y, Column::Vx, Column::Vy});
  // A run that cannot finish (rpm 1e9: a step of 1e-10 s) is refused before it starts: the step at
  // the expected maximum speed bounds the step count from below.
  const Real dt_expected = method_->stable_dt(built_.expected_max_speed, sim.cfl, sim.dt_max);
  const double min_steps = dt_expected > 0.0 ? sim.end_time / dt_expected : 0.0;
  if (min_steps > 1e9) {
    char reason[256];
    std::snprintf(reason, sizeof reason,
                  "the run would take about %.3g steps of %.3g s (the expected maximum speed is %.3g m/s): it cannot "
                  "finish; shorten end_time, slow the motion or coarsen the spacing",
                  min_steps, dt_expected, built_.expected_max_speed);
    throw InputError(file, "simulation.end_time", reason);
  }
  if (min_steps > 1e7) {
    scene_.notes.push_back(file + ": simulation.end_time: warning: the run will take about " +
                           std::to_string(static_cast<long long>(min_steps)) + " steps");
    std::fprintf(stderr, "%s\n", scene_.notes.back().c_str());
  }
  coupling_.attach(built_, ps, *method_, time_);
  particle_mass_ = scene_.fluid.density * std::pow(sim.spacing, sim.dimension);  // MPS and SPH alike
  result_.has_pressure_solver = method_->last_solve() != nullptr;
  result_.has_bodies = coupling_.active();

  // The probe columns (sim/probes.hpp), then (bodies, MPS with viscosity) the power diagnostics.
  probe_set_ = make_probes(scene_, built_.fluid_min, built_.fluid_max);
  for (auto& p : probe_set_.resting_columns) p.reserve(ps.size());  // ids run 0 .. n - 1 from the build
  std::vector<std::string> columns = probe_set_.columns();
  std::vector<std::uint8_t> keep = probe_set_.keeps_history();
  dissipation_columns_ = coupling_.active() && method_->measures_dissipation();
  if (dissipation_columns_) columns.insert(columns.end(), {"viscous_dissipation", "pressure_power", "collision_power"});
  keep.resize(columns.size(), 0);
  // One sample a step: at least end_time / dt_max steps (CFL steps are shorter), the old run
  // loop's estimate of four times that.
  // (capped: the record grows past it when a run needs more, never reserving gigabytes up front).
  const auto expected_steps =
      static_cast<std::size_t>(std::min(sim.end_time / sim.dt_max * 4.0, 1.0e6)) + 16;
  recorder_.define(std::move(columns), std::move(keep), expected_steps);
  values_.reserve(recorder_.columns().size());
  lost_flag_.reserve(ps.size());
  last_good_.reserve(ps.size());
}

std::vector<const Stage*> Simulation::stages() const {
  std::vector<const Stage*> out;
  const MethodSolver& method = *method_;
  for (const Pipeline* p : {&coupling_.before(), &method.pipeline(), &coupling_.after()})
    for (const Stage& s : p->stages()) out.push_back(&s);
  return out;
}

std::vector<std::pair<std::string, double>> Simulation::stage_seconds() const {
  std::vector<std::pair<std::string, double>> out;
  for (const Stage* s : stages()) {
    auto it = std::find_if(out.begin(), out.end(), [&](const auto& e) { return e.first == s->name + "_s"; });
    if (it == out.end()) out.emplace_back(s->name + "_s", s->seconds);
    else it->second += s->seconds;
  }
  return out;
}

void Simulation::fluid_stats(Real& max_speed, Real& kinetic) const {
  if (stats_version_ == state_version_) {
    max_speed = stats_max_speed_;
    kinetic = stats_kinetic_;
    return;
  }
  const ParticleSet& ps = built_.particles;
  Real vmax2 = 0.0, e = 0.0;
  const std::size_t n = ps.size();
#pragma omp parallel for reduction(max : vmax2) reduction(+ : e) schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    if (!is_fluid(ps.kind[i])) continue;
    const Real v2 = ps.vx[i] * ps.vx[i] + ps.vy[i] * ps.vy[i] + ps.vz[i] * ps.vz[i];
    vmax2 = std::max(vmax2, v2);
    e += v2;
  }
  max_speed = std::sqrt(vmax2);
  kinetic = 0.5 * particle_mass_ * e;
  stats_version_ = state_version_;
  stats_max_speed_ = max_speed;
  stats_kinetic_ = kinetic;
}

std::size_t Simulation::fluid_count() const {
  const ParticleSet& ps = built_.particles;
  if (fluid_count_layout_ != ps.layout()) {
    fluid_count_ = ps.count(ParticleKind::Fluid);
    fluid_count_layout_ = ps.layout();
  }
  return fluid_count_;
}

void Simulation::record_probes() {
  values_.clear();
  probe_set_.evaluate(built_.particles, time_, coupling_.loads(), coupling_.states(), values_);
  if (dissipation_columns_) {
    const bool stepped = steps_ > 0;
    values_.insert(values_.end(), {stepped ? method_->viscous_dissipation() : 0.0, stepped ? method_->pressure_power() : 0.0,
                                   stepped ? method_->collision_power() : 0.0});
  }
  recorder_.record(time_, values_);
}

void Simulation::prepare() {
  if (prepared_) return;
  method_->prepare();
  ++state_version_;
  last_good_.assign_state(built_.particles);
  last_good_layout_ = built_.particles.layout();
  record_probes();
  prepared_ = true;
}

namespace {
// The resolved scene's lines that must match a checkpoint's: all but the end time and the
// checkpoint interval, which a restart may change (run on to a later time, checkpoint less often).
std::vector<std::string> lines_that_must_match(const std::string& toml) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start < toml.size()) {
    std::size_t end = toml.find('\n', start);
    if (end == std::string::npos) end = toml.size();
    std::string line = toml.substr(start, end - start);
    const auto key = line.substr(0, line.find_first_of(" ="));
    if (key != "end_time" && key != "checkpoint_interval") out.push_back(std::move(line));
    start = end + 1;
  }
  return out;
}
}  // namespace

void Simulation::save_checkpoint(StateArchive& a) const {
  a.put("scene/resolved", resolved_scene_toml(scene_));
  a.put("run/time", time_);
  a.put("run/dt", dt_);
  a.put("run/steps", static_cast<std::int64_t>(steps_));
  a.put("run/last_iterations", static_cast<std::int64_t>(last_iterations_));
  a.put("run/last_residual", last_residual_);
  a.put("run/counters", std::vector<std::int64_t>{static_cast<std::int64_t>(result_.lost),
                                                  static_cast<std::int64_t>(result_.wall_penetrations),
                                                  result_.total_iterations, result_.unconverged, result_.max_iterations});
  const double loop_seconds =
      result_.loop_seconds + (running_ ? std::chrono::duration<double>(Clock::now() - loop_start_).count() : 0.0);
  a.put("run/sums", std::vector<double>{result_.particle_steps, result_.total_unknowns, loop_seconds, result_.total_list_rows});
  a.put("run/threads", static_cast<std::int64_t>(omp_get_max_threads()));
  // The stages' counters, so that the timing and pipeline blocks of a restarted run cover it all.
  std::vector<std::int64_t> calls;
  std::vector<double> seconds;
  for (const Stage* s : stages()) {
    calls.push_back(s->calls);
    seconds.push_back(s->seconds);
  }
  a.put("run/stage_calls", calls);
  a.put("run/stage_seconds", seconds);
  built_.particles.save(a, "particles/");
  method_->save_state(a);
  coupling_.save_state(a);
  probe_set_.save_state(a);
  recorder_.save_state(a);
}

void Simulation::restore_checkpoint(const StateArchive& a) {
  if (prepared_) throw std::logic_error("Simulation::restore_checkpoint: the run has already started");
  const auto mine = lines_that_must_match(resolved_scene_toml(scene_));
  const auto theirs = lines_that_must_match(a.text("scene/resolved"));
  for (std::size_t k = 0; k < std::max(mine.size(), theirs.size()); ++k) {
    const std::string now = k < mine.size() ? mine[k] : "(nothing)", then = k < theirs.size() ? theirs[k] : "(nothing)";
    if (now != then)
      throw CheckpointError("the scene differs from the checkpoint's: '" + now + "' here, '" + then +
                            "' in the checkpoint (a restart may change only simulation.end_time and "
                            "simulation.checkpoint_interval)");
  }
  time_ = a.real("run/time");
  dt_ = a.real("run/dt");
  steps_ = a.integer("run/steps");
  last_iterations_ = static_cast<int>(a.integer("run/last_iterations"));
  last_residual_ = a.real("run/last_residual");
  const auto& counters = a.array<std::int64_t>("run/counters", 5);
  result_.lost = static_cast<std::size_t>(counters[0]);
  result_.wall_penetrations = static_cast<std::size_t>(counters[1]);
  result_.total_iterations = counters[2];
  result_.unconverged = counters[3];
  result_.max_iterations = static_cast<int>(counters[4]);
  const auto& sums = a.array<double>("run/sums", 4);
  result_.particle_steps = sums[0];
  result_.total_unknowns = sums[1];
  result_.loop_seconds = sums[2];
  result_.total_list_rows = sums[3];
  {
    std::size_t k = 0;
    const std::size_t count = stages().size();
    const auto& calls = a.array<std::int64_t>("run/stage_calls", count);
    const auto& seconds = a.array<double>("run/stage_seconds", count);
    for (Pipeline* p : {&coupling_.before(), &method_->pipeline(), &coupling_.after()})
      for (Stage& s : p->stages()) {
        s.calls = calls[k];
        s.seconds = seconds[k++];
      }
  }
  ParticleSet& ps = built_.particles;
  ps.restore(a, "particles/");
  ++state_version_;
  method_->restore_state(a);
  coupling_.restore_state(a);
  probe_set_.restore_state(a);
  recorder_.restore_state(a);
  last_good_.assign_state(ps);
  last_good_layout_ = ps.layout();
  restarted_from_ = steps_;
  prepared_ = true;
}

void Simulation::request_stop(std::string message) const {
  if (stop_message_.empty()) stop_message_ = std::move(message);
}

bool Simulation::step() {
  prepare();
  const auto& sim = scene_.simulation;
  const Real t_end = sim.end_time;
  ParticleSet& ps = built_.particles;
  Real vmax = 0.0, ke = 0.0;
  fluid_stats(vmax, ke);
  // The CFL condition also holds for the fastest body surface (an impeller spins up fluid at rest).
  vmax = std::max(vmax, coupling_.max_surface_speed());
  Real dt = method_->stable_dt(vmax, sim.cfl, sim.dt_max);
  // A body that speeds up within the step (a ramp) sets it by its speed at the step's end: from
  // rest, the first step was the whole dt_max, and a 3 ms ramp to 4800 rpm turned the pump's
  // impeller through its water in it (tests/test_stress.cpp). A shorter step ends at a lower speed.
  const Real body_at_end = coupling_.max_surface_speed_at(time_ + dt);
  if (body_at_end > vmax) dt = method_->stable_dt(body_at_end, sim.cfl, sim.dt_max);
  // The run ends on t_end without a short last step: the time left is divided into whole steps
  // no longer than the stable one, except that within the last 10 steps a remainder of up to a
  // tenth of a step is spread over the others (each then at most 1/0.9 of the stable step, never
  // past dt_max) rather than taken as a step of its own. MPS reads the step in its source (Eq.
  // 11's gamma term goes as 1/dt^2): a last step cut to a sliver, or halved, set 40 % of the pump
  // ring's pressure to 0 in the final frame (docs/pump.md).
  const Real left = t_end - time_;
  Real steps_left = std::max<Real>(1.0, std::ceil(left / dt - 1e-9));
  if (steps_left >= 2.0 && steps_left <= 10.0 && left / dt - (steps_left - 1.0) <= 0.1 &&
      left / (steps_left - 1.0) <= sim.dt_max * (1.0 + 1e-12))
    steps_left -= 1.0;
  dt = left / steps_left;
  dt_ = dt;

  coupling_.set_step_index(steps_ + 1);
  coupling_.before().run(dt);
  std::string failure;
  try {
    method_->step(dt);
  } catch (const NumericalError& e) {  // the last good state is written instead of unwinding
    failure = e.what();
  }
  const mps::SolveStats* solve = failure.empty() ? method_->last_solve() : nullptr;
  if (failure.empty()) coupling_.after().run(dt);
  ++state_version_;  // also when the step fails: the last good state below replaces it
  time_ += dt;
  ++steps_;

  // --- Health: NaN, speed past the limit, a fluid particle through a wall.
  const int d = sim.dimension;
  HealthReport health;
  StepAudit audit;
  if (failure.empty()) {
    // The audit copies the state into last_good_ only if the step is good: a diverged solve,
    // checked below, must still find the state before the step there.
    const bool solve_finite = !solve || std::isfinite(solve->residual);
    // Only the columns a step writes, unless the particles were reordered (or added, removed).
    const bool same_layout = ps.layout() == last_good_layout_;
    audit = audit_step(ps, built_.tanks, sim.spacing, d, speed_limit_, lost_flag_, solve_finite, last_good_,
                       same_layout ? step_columns_ : kAllColumns);
    if (audit.copied) last_good_layout_ = ps.layout();
    health = audit.health;
  } else {
    health.ok = false;
    health.message = failure;
  }
  if (health.ok && solve && !std::isfinite(solve->residual)) {
    health.ok = false;
    health.message = "the pressure solve diverged (residual not finite)";
  }
  if (health.not_finite)  // say where it was when last good
    for (std::size_t k = 0; k < last_good_.size(); ++k)
      if (last_good_.id[k] == health.id)
        health.message += ", last seen at " + format_point(last_good_.x[k], last_good_.y[k], last_good_.z[k], d);
  if (!health.ok) {
    char when[64];
    std::snprintf(when, sizeof when, " (step %ld, t = %.6g s)", steps_, time_);
    result_.status = "unstable";
    result_.message = health.message + when;
    ps.assign_state(last_good_);  // the last good state becomes the final frame
    time_ -= dt;
    --steps_;
    return false;
  }
  // The counters take the step once it is good: a failed step leaves them (and the state, and a
  // checkpoint of it) as they were after the last good one.
  result_.particle_steps += static_cast<double>(ps.size());
  result_.wall_penetrations += health.in_wall;
  if (solve) {
    last_iterations_ = solve->iterations;
    last_residual_ = solve->residual;
    result_.total_iterations += solve->iterations;
    result_.total_unknowns += static_cast<double>(method_->last_unknowns());
    result_.total_list_rows += static_cast<double>(method_->last_list_rows());
    result_.max_iterations = std::max(result_.max_iterations, solve->iterations);
    result_.unconverged += !solve->converged;
  }
  // A good step's state is already the next step's last good one (the audit copied it), and
  // its fluid statistics are known.
  stats_version_ = state_version_;
  stats_max_speed_ = std::sqrt(audit.max_speed2);
  stats_kinetic_ = 0.5 * particle_mass_ * audit.speed2_sum;
  if (health.lost > 0) {
    result_.lost += ps.remove_flagged(lost_flag_);
    method_->particles_changed();
    ++state_version_;
    last_good_.assign_state(ps);
    last_good_layout_ = ps.layout();
  }
  record_probes();
  return true;
}

const RunResult& Simulation::run(const std::vector<Observer*>& observers) {
  prepare();
  for (Observer* o : observers) o->start(*this);
  const Real t_end = scene_.simulation.end_time;
  loop_start_ = Clock::now();
  running_ = true;
  while (time_ < t_end * (1.0 - 1e-12)) {
    if (!step()) break;
    for (Observer* o : observers) o->step(*this);
    if (!stop_message_.empty()) {
      result_.status = "interrupted";
      result_.message = stop_message_;
      break;
    }
  }
  // Summed over the runs of a restarted case (the particle-steps are too).
  result_.loop_seconds += std::chrono::duration<double>(Clock::now() - loop_start_).count();
  running_ = false;
  result_.steps = steps_;
  result_.time = time_;
  result_.penetration_corrections = coupling_.penetration_corrections();
  result_.most_corrections = coupling_.most_corrections();
  result_.most_corrections_step = coupling_.most_corrections_step();
  result_.deepest_correction = coupling_.deepest_correction();
  result_.bodies.clear();
  for (std::size_t b = 0; b < scene_.bodies.size(); ++b) {
    BodyResult r;
    r.name = scene_.bodies[b].name;
    r.motion = std::string(name_of(scene_.bodies[b].motion.type));
    r.particles = built_.bodies[b].count;
    r.wall_particles = built_.bodies[b].walls;
    r.placements = coupling_.placements(b);
    r.state = coupling_.states()[b];
    const Real span = time_ > 0.0 ? time_ : 1.0;
    for (int a = 0; a < 3; ++a) r.mean_torque[a] = coupling_.torque_integral()[b][a] / span;
    r.shaft_work = coupling_.shaft_work()[b];
    r.mean_power = r.shaft_work / span;
    result_.bodies.push_back(r);
  }
  for (Observer* o : observers) o->finish(*this);
  return result_;
}

}  // namespace ringflow
