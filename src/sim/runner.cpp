#include "sim/runner.hpp"

#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

#include "core/bodies.hpp"
#include "io/hdf5_writer.hpp"
#include "io/reference_data.hpp"
#include "io/scene.hpp"
#include "io/text_output.hpp"
#include "mps/mps_solver.hpp"
#include "sph/sph_solver.hpp"
#include "sim/health.hpp"
#include "sim/probes.hpp"
#include "sim/scene_builder.hpp"

namespace ringflow {

namespace {

volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void on_stop_signal(int sig) { g_stop_signal = sig; }

using Clock = std::chrono::steady_clock;

// What the time loop needs of a method: MPS and SPH behind one face.
struct StepOutcome {
  bool has_solve = false;  // MPS: a pressure solve took place
  mps::SolveStats solve;
};

class MethodSolver {
 public:
  virtual ~MethodSolver() = default;
  virtual void prepare() = 0;
  virtual StepOutcome step(Real dt) = 0;
  virtual Real stable_dt(Real u_max, Real cfl, Real dt_max) const = 0;
  virtual void particles_changed() = 0;
  virtual std::vector<std::string> pipeline() const = 0;
  virtual void add_timing(Json& timing) const = 0;  // seconds per stage
  virtual void set_body_states(const std::vector<BodyState>& states) = 0;
  virtual const std::vector<BodyLoad>& body_loads() const = 0;
  virtual bool measures_dissipation() const { return false; }
  virtual Real viscous_dissipation() const { return 0.0; }
  virtual Real pressure_power() const { return 0.0; }
  virtual Real collision_power() const { return 0.0; }
};

class MpsMethod final : public MethodSolver {
 public:
  MpsMethod(mps::MpsSettings s, ParticleSet& ps) : solver_(std::move(s), ps) {}
  void prepare() override { solver_.prepare(); }
  StepOutcome step(Real dt) override { return {true, solver_.step(dt).solve}; }
  Real stable_dt(Real u_max, Real cfl, Real dt_max) const override { return solver_.stable_dt(u_max, cfl, dt_max); }
  void particles_changed() override { solver_.particles_changed(); }
  std::vector<std::string> pipeline() const override { return solver_.pipeline(); }
  void set_body_states(const std::vector<BodyState>& states) override { solver_.set_body_states(states); }
  const std::vector<BodyLoad>& body_loads() const override { return solver_.body_loads(); }
  bool measures_dissipation() const override { return solver_.settings().viscosity > 0.0; }
  Real viscous_dissipation() const override { return solver_.viscous_dissipation(); }
  Real pressure_power() const override { return solver_.pressure_power(); }
  Real collision_power() const override { return solver_.collision_power(); }
  void add_timing(Json& t) const override {
    const auto& tm = solver_.timing();
    t.set("neighbour_search_s", tm.neighbours)
        .set("explicit_s", tm.explicit_step)
        .set("number_density_s", tm.number_density)
        .set("assembly_s", tm.assembly)
        .set("solve_s", tm.solve)
        .set("correction_s", tm.correction)
        .set("collision_s", tm.collision);
  }

 private:
  mps::MpsSolver solver_;
};

class SphMethod final : public MethodSolver {
 public:
  SphMethod(sph::SphSettings s, ParticleSet& ps) : solver_(std::move(s), ps) {}
  void prepare() override { solver_.prepare(); }
  StepOutcome step(Real dt) override {
    solver_.step(dt);
    return {};
  }
  Real stable_dt(Real u_max, Real cfl, Real dt_max) const override { return solver_.stable_dt(u_max, cfl, dt_max); }
  void particles_changed() override { solver_.particles_changed(); }
  std::vector<std::string> pipeline() const override { return solver_.pipeline(); }
  void set_body_states(const std::vector<BodyState>& states) override { solver_.set_body_states(states); }
  const std::vector<BodyLoad>& body_loads() const override { return solver_.body_loads(); }
  void add_timing(Json& t) const override {
    const auto& tm = solver_.timing();
    t.set("neighbour_search_s", tm.neighbours).set("interaction_s", tm.interaction).set("integration_s", tm.integration);
  }

 private:
  sph::SphSolver solver_;
};

// One solver step; a numerical failure inside it (non-finite positions, a broken matrix) is
// returned as a message instead of unwinding the run, so the last good state can be written.
void advance(MethodSolver& solver, Real dt, StepOutcome& report, std::string& failure) {
  try {
    report = solver.step(dt);
  } catch (const NumericalError& e) {
    report = StepOutcome{};
    failure = e.what();
  }
}

// Body particles sit where their body's pose puts their reference coordinates, exactly (never
// integrated: no drift over many revolutions), and move with the body: v + omega x (x - c).
// Bodies at rest are left alone.
void place_body_particles(ParticleSet& ps, const std::vector<BodyState>& states, const std::vector<std::uint8_t>& moves) {
  const std::size_t n = ps.size();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t b = ps.body[i];
    if (b < 0 || !moves[static_cast<std::size_t>(b)]) continue;
    const BodyState& st = states[static_cast<std::size_t>(b)];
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

class Progress {
 public:
  Progress(bool quiet, Real end_time) : quiet_(quiet), tty_(isatty(STDOUT_FILENO) == 1), end_(end_time) {
    start_ = last_ = Clock::now();
  }
  void update(Real t, long steps, bool force = false) {
    if (quiet_) return;
    const auto now = Clock::now();
    const double since = std::chrono::duration<double>(now - last_).count();
    if (!force && since < (tty_ ? 0.25 : 5.0)) return;
    last_ = now;
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const double rate = elapsed > 0 ? static_cast<double>(steps) / elapsed : 0.0;
    const double eta = t > 0 ? elapsed * (end_ - t) / t : 0.0;
    char line[160];
    std::snprintf(line, sizeof line, "t = %.4f / %.4f s  step %ld  %.0f steps/s  elapsed %.1f s  ETA %.1f s", t, end_,
                  steps, rate, elapsed, std::max(0.0, eta));
    if (tty_) {
      std::printf("\r%-100s", line);
    } else {
      std::printf("%s\n", line);
    }
    std::fflush(stdout);
    dirty_ = tty_;
  }
  void done() {
    if (dirty_) std::printf("\n");
    dirty_ = false;
  }

 private:
  bool quiet_, tty_;
  Real end_;
  bool dirty_ = false;
  Clock::time_point start_, last_;
};

}  // namespace

int run_case(const RunOptions& options) {
  const auto wall_start = Clock::now();
  // --- Input: everything is validated before anything is written.
  Scene scene = load_scene(options.scene, options.overrides);
  const std::string file = scene.file_label();
  const auto& sim = scene.simulation;
  const int d = sim.dimension;
  const Real l0 = sim.spacing;

  // --- Bodies: the rigid-body module (Bullet) and the penetration guard (FCL), only when the
  // scene has bodies; they are installed by the executable (core/bodies.hpp).
  std::unique_ptr<BodyDynamics> dynamics;
  std::unique_ptr<PenetrationGuard> guard;
  std::vector<BodyState> body_states;
  std::vector<std::uint8_t> body_moves;
  const bool any_moving = std::any_of(scene.bodies.begin(), scene.bodies.end(), [](const BodySpec& b) { return b.moves(); });
  if (!scene.bodies.empty()) {
    const BodyModules& modules = body_modules();
    if (!modules.dynamics) throw InputError(file, "body", "rigid bodies need the rigid-body module (the ringflow executable has it)");
    dynamics = modules.dynamics(scene);
    if (any_moving) {
      if (!modules.guard) throw InputError(file, "body", "moving bodies need the penetration guard (the ringflow executable has it)");
      guard = modules.guard(scene);
    }
    body_states = dynamics->states();
    for (const auto& b : scene.bodies) body_moves.push_back(b.moves());
  }

  BuiltScene built = build_scene(scene, body_states);
  ParticleSet& ps = built.particles;
  const std::size_t fluid0 = ps.count(ParticleKind::Fluid);
  const std::size_t wall0 = ps.count(ParticleKind::Wall);
  const std::size_t dummy0 = ps.count(ParticleKind::Dummy);
  if (fluid0 == 0) throw InputError(file, "fluid_region", "the fluid regions hold no particle at this spacing");
  const Real speed_limit = sim.speed_limit > 0.0 ? sim.speed_limit : 10.0 * built.expected_max_speed;
  if (!(speed_limit > 0.0))
    throw InputError(file, "simulation.speed_limit",
                     "the expected maximum speed is 0 (no gravity or no fluid height); set speed_limit explicitly");

  const bool sph_method = sim.method == "sph";
  std::unique_ptr<MethodSolver> method;
  try {
    if (sph_method)
      method = std::make_unique<SphMethod>(sph::SphSettings::from_scene(scene, built.expected_max_speed), ps);
    else
      method = std::make_unique<MpsMethod>(mps::MpsSettings::from_scene(scene), ps);
  } catch (const std::invalid_argument& e) {
    throw InputError(file, sph_method ? "sph" : "mps", e.what());
  }
  MethodSolver& solver = *method;
  solver.set_body_states(body_states);
  ProbeSet probes = make_probes(scene, built.fluid_min, built.fluid_max);
  std::vector<ReferenceSeries> references(probes.surge_fronts.size());
  for (std::size_t k = 0; k < probes.surge_fronts.size(); ++k)
    if (!probes.surge_fronts[k].reference.empty()) references[k] = read_reference_csv(probes.surge_fronts[k].reference);

  if (options.threads > 0) omp_set_num_threads(options.threads);

  const std::filesystem::path out_dir = options.out_dir.empty() ? std::filesystem::path("out") / sim.name : options.out_dir;
  if (!options.quiet || options.print_pipeline) {
    std::printf("ringflow %s: %s (%s, %dD)\n", RINGFLOW_VERSION, file.c_str(), sim.method.c_str(), d);
    std::printf("particles: %zu fluid, %zu wall, %zu dummy; spacing %g m; threads %d\n", fluid0, wall0, dummy0, l0,
                omp_get_max_threads());
  }
  if (options.print_pipeline || !options.quiet) {
    std::printf("pipeline:\n");
    int k = 1;
    if (dynamics) {
      std::printf("  %d. bodies: poses at t + dt, body particles placed exactly, velocities v + w x r\n", k++);
      for (const auto& line : dynamics->describe()) std::printf("       %s\n", line.c_str());
    }
    for (const auto& stage : solver.pipeline()) std::printf("  %d. %s\n", k++, stage.c_str());
    if (dynamics) std::printf("  %d. loads: the fluid's force and torque on each body (the pair terms' reactions)\n", k++);
    if (guard) {
      std::printf("  %d. penetration guard: fluid particles inside a moving body put back on its surface\n", k++);
      for (const auto& line : guard->describe()) std::printf("       %s\n", line.c_str());
    }
  }
  if (options.print_pipeline) return 0;  // a dry run: the scene is valid, nothing is written

  // --- Output.
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) throw std::runtime_error("cannot create the output folder " + out_dir.string() + ": " + ec.message());
  for (const char* stale : {"particles.h5", "particles.xdmf", "timeseries.csv", "summary.json"})
    std::filesystem::remove(out_dir / stale, ec);

  ParticleWriter writer;
  writer.open(out_dir, "particles", {sim.method, d, l0, resolved_scene_toml(scene), RINGFLOW_VERSION});
  std::vector<std::string> columns = {"step", "time", "dt", "fluid_particles", "max_speed", "kinetic_energy",
                                      "pressure_iterations", "pressure_residual"};
  for (const auto& c : probes.columns()) columns.push_back(c);
  // body_load probes: force, torque about the rotation centre, and shaft power per body.
  std::vector<std::size_t> load_probe_body;
  for (const auto& p : scene.probes) {
    if (p.type != "body_load") continue;
    std::size_t b = 0;
    while (scene.bodies[b].name != p.body) ++b;
    load_probe_body.push_back(b);
    const std::string& nm = p.body;
    columns.insert(columns.end(), {"force_x:" + nm, "force_y:" + nm});
    if (d == 3) columns.insert(columns.end(), {"force_z:" + nm, "torque_x:" + nm, "torque_y:" + nm});
    columns.insert(columns.end(), {"torque_z:" + nm, "power:" + nm, "omega:" + nm, "angle:" + nm});
  }
  // With bodies (MPS, viscous): the viscous dissipation, for the power balance.
  const bool dissipation_column = dynamics && solver.measures_dissipation();
  if (dissipation_column) columns.insert(columns.end(), {"viscous_dissipation", "pressure_power", "collision_power"});
  CsvWriter csv;
  csv.open(out_dir / "timeseries.csv", columns);

  solver.prepare();
  const Real particle_mass = scene.fluid.density * std::pow(l0, d);  // MPS and SPH alike
  std::vector<double> row;
  row.reserve(columns.size());
  std::vector<std::vector<Real>> front_time(probes.surge_fronts.size()), front_value(probes.surge_fronts.size());
  const auto expected_steps = static_cast<std::size_t>(sim.end_time / sim.dt_max * 4) + 16;
  for (auto& v : front_time) v.reserve(expected_steps);
  for (auto& v : front_value) v.reserve(expected_steps);
  std::vector<std::uint8_t> lost_flag;
  lost_flag.reserve(ps.size());
  ParticleSet last_good;
  last_good.reserve(ps.size());

  Real t = 0.0;
  long step = 0;
  long total_iterations = 0;
  int max_iterations_seen = 0;
  long unconverged = 0;
  std::size_t lost = 0;
  std::size_t wall_penetrations = 0;  // particle-steps with a fluid particle in a wall's dummy layers
  std::size_t penetration_corrections = 0, most_corrections = 0;  // the guard: in all, and in one step
  long most_corrections_step = 0;
  std::vector<Vec3> torque_sum(scene.bodies.size(), Vec3{0.0, 0.0, 0.0});  // time integrals over the run
  std::vector<Real> work_sum(scene.bodies.size(), 0.0);
  double particle_steps = 0.0;
  double output_seconds = 0.0;
  Real next_output = sim.output_interval;
  Real next_row = 0.0;
  int last_iterations = 0;
  Real last_residual = 0.0;
  Real dt = 0.0;
  long last_frame_step = -1;

  // Every probe is evaluated once per step; the time-series rows reuse these values.
  std::vector<double> probe_values;
  probe_values.reserve(probes.columns().size());
  auto fluid_stats = [&](Real& max_speed, Real& kinetic) {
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
    kinetic = 0.5 * particle_mass * e;
  };
  auto write_row = [&]() {
    Real vmax = 0.0, ke = 0.0;
    fluid_stats(vmax, ke);
    row.clear();
    row.insert(row.end(), {static_cast<double>(step), t, dt, static_cast<double>(ps.count(ParticleKind::Fluid)), vmax, ke,
                           static_cast<double>(last_iterations), last_residual});
    row.insert(row.end(), probe_values.begin(), probe_values.end());
    csv.row(row);
  };
  // Pressure probes are sampled every step for their statistics (noise about a moving average).
  std::vector<Real> sample_time;
  std::vector<std::vector<Real>> pressure_value(probes.pressures.size());
  sample_time.reserve(expected_steps);
  for (auto& v : pressure_value) v.reserve(expected_steps);
  std::vector<BodyLoad> loads(scene.bodies.size());
  auto record_probes = [&]() {
    probe_values.clear();
    probes.evaluate(ps, probe_values);
    for (std::size_t b : load_probe_body) {
      const BodyLoad& l = loads[b];
      const BodyState& st = body_states[b];
      probe_values.insert(probe_values.end(), {l.force[0], l.force[1]});
      if (d == 3) probe_values.insert(probe_values.end(), {l.force[2], l.torque[0], l.torque[1]});
      const Real power = -(l.torque[0] * st.angular_velocity[0] + l.torque[1] * st.angular_velocity[1] +
                           l.torque[2] * st.angular_velocity[2]);
      const Vec3& w = st.angular_velocity;
      const Real omega_along = scene.bodies[b].motion.axis[0] * w[0] + scene.bodies[b].motion.axis[1] * w[1] +
                               scene.bodies[b].motion.axis[2] * w[2];
      probe_values.insert(probe_values.end(), {l.torque[2], power, omega_along, st.angle});
    }
    if (dissipation_column) {
      probe_values.insert(probe_values.end(), {step > 0 ? solver.viscous_dissipation() : 0.0,
                                               step > 0 ? solver.pressure_power() : 0.0,
                                               step > 0 ? solver.collision_power() : 0.0});
    }
    for (std::size_t k = 0; k < probes.surge_fronts.size(); ++k) {
      front_time[k].push_back(t);
      front_value[k].push_back(probe_values[k]);
    }
    if (!probes.pressures.empty()) sample_time.push_back(t);
    for (std::size_t k = 0; k < probes.pressures.size(); ++k)
      pressure_value[k].push_back(probe_values[probes.surge_fronts.size() + k]);
  };
  auto write_frame = [&]() {
    const auto t0 = Clock::now();
    writer.write_frame(ps, t, step);
    last_frame_step = step;
    output_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
  };

  write_frame();
  record_probes();
  write_row();
  next_row = sim.timeseries_interval;

  g_stop_signal = 0;
  auto previous_int = std::signal(SIGINT, on_stop_signal);
  auto previous_term = std::signal(SIGTERM, on_stop_signal);
  Progress progress(options.quiet, sim.end_time);

  std::string status = "ok";
  std::string message = "completed";
  const Real t_end = sim.end_time;
  const auto loop_start = Clock::now();

  while (t < t_end * (1.0 - 1e-12)) {
    Real vmax = 0.0, ke = 0.0;
    fluid_stats(vmax, ke);
    // The CFL condition also holds for the fastest body surface (an impeller spins up fluid at rest).
    for (std::size_t b = 0; b < body_states.size(); ++b) {
      if (!body_moves[b]) continue;
      const BodyState& st = body_states[b];
      const Real w = std::sqrt(st.angular_velocity[0] * st.angular_velocity[0] + st.angular_velocity[1] * st.angular_velocity[1] +
                               st.angular_velocity[2] * st.angular_velocity[2]);
      const Real v = std::sqrt(st.velocity[0] * st.velocity[0] + st.velocity[1] * st.velocity[1] + st.velocity[2] * st.velocity[2]);
      vmax = std::max(vmax, v + w * built.bodies[b].max_radius);
    }
    dt = solver.stable_dt(vmax, sim.cfl, sim.dt_max);
    if (t + dt > t_end) dt = t_end - t;
    if (t_end - (t + dt) < 1e-3 * dt) dt = t_end - t;  // no sliver of a last step

    last_good.assign_state(ps);
    if (dynamics) {  // the poses at t + dt (driven by the fluid's load of the last step)
      dynamics->advance(t, dt, loads);
      body_states = dynamics->states();
      place_body_particles(ps, body_states, body_moves);
    }
    StepOutcome report;
    std::string step_failure;
    advance(solver, dt, report, step_failure);
    if (dynamics && step_failure.empty()) {
      loads = solver.body_loads();
      for (std::size_t b = 0; b < loads.size(); ++b) {
        const Vec3& w = body_states[b].angular_velocity;
        for (int a = 0; a < 3; ++a) torque_sum[b][a] += dt * loads[b].torque[a];
        work_sum[b] -= dt * (loads[b].torque[0] * w[0] + loads[b].torque[1] * w[1] + loads[b].torque[2] * w[2]);
      }
    }
    if (guard && step_failure.empty()) {
      const std::size_t corrected = guard->correct(ps, body_states);
      penetration_corrections += corrected;
      if (corrected > most_corrections) {
        most_corrections = corrected;
        most_corrections_step = step + 1;
      }
    }
    t += dt;
    ++step;
    particle_steps += static_cast<double>(ps.size());
    if (step_failure.empty() && report.has_solve) {  // a step that threw has no solve to account for
      last_iterations = report.solve.iterations;
      last_residual = report.solve.residual;
      total_iterations += report.solve.iterations;
      max_iterations_seen = std::max(max_iterations_seen, report.solve.iterations);
      unconverged += !report.solve.converged;
    }

    // --- Health: NaN, speed past the limit, a fluid particle through a wall.
    HealthReport health;
    if (step_failure.empty()) {
      health = check_health(ps, built.tanks, l0, d, speed_limit, lost_flag);
    } else {
      health.ok = false;
      health.message = step_failure;
    }
    if (health.ok && step_failure.empty() && report.has_solve && !std::isfinite(report.solve.residual)) {
      health.ok = false;
      health.message = "the pressure solve diverged (residual not finite)";
    }
    const std::size_t lost_now = health.lost;
    wall_penetrations += health.in_wall;
    if (health.not_finite)  // say where it was when last good
      for (std::size_t k = 0; k < last_good.size(); ++k)
        if (last_good.id[k] == health.id)
          health.message += ", last seen at " + format_point(last_good.x[k], last_good.y[k], last_good.z[k], d);
    if (!health.ok) {
      char when[64];
      std::snprintf(when, sizeof when, " (step %ld, t = %.6g s)", step, t);
      status = "unstable";
      message = health.message + when;
      // The last good state becomes the final frame.
      ps.assign_state(last_good);
      t -= dt;
      --step;
      break;
    }
    if (lost_now > 0) {
      lost += ps.remove_flagged(lost_flag);
      solver.particles_changed();
    }

    // --- Probes and output.
    record_probes();
    if (sim.timeseries_interval <= 0.0 || t >= next_row - 1e-12) {
      write_row();
      if (sim.timeseries_interval > 0.0)
        while (next_row <= t + 1e-12) next_row += sim.timeseries_interval;
    }
    if (sim.output_interval > 0.0 && t >= next_output - 1e-9 * sim.output_interval) {
      write_frame();
      while (next_output <= t + 1e-9 * sim.output_interval) next_output += sim.output_interval;
    }
    progress.update(t, step);
    if (g_stop_signal) {
      status = "interrupted";
      message = std::string("stopped by ") + (g_stop_signal == SIGINT ? "SIGINT" : "SIGTERM") + " at t = " +
                std::to_string(t) + " s";
      break;
    }
  }
  const double loop_seconds = std::chrono::duration<double>(Clock::now() - loop_start).count();
  progress.update(t, step, true);
  progress.done();
  std::signal(SIGINT, previous_int);
  std::signal(SIGTERM, previous_term);

  if (last_frame_step != step || writer.frames() == 0) write_frame();
  writer.finish();
  csv.finish();

  // --- Summary.
  const double wall_seconds = std::chrono::duration<double>(Clock::now() - wall_start).count();
  Json summary = Json::object();
  summary.set("case", sim.name)
      .set("method", sim.method)
      .set("kernel", sph_method ? scene.sph.kernel : scene.mps.kernel)
      .set("dimension", d)
      .set("particles", Json::object().set("fluid", fluid0).set("wall", wall0).set("dummy", dummy0))
      .set("steps", step)
      .set("simulated_time", t)
      .set("wall_time_s", wall_seconds)
      .set("particle_steps_per_s", loop_seconds > 0 ? particle_steps / loop_seconds : 0.0)
      .set("lost_particles", static_cast<unsigned long>(lost))
      .set("wall_penetrations", static_cast<unsigned long>(wall_penetrations))
      .set("status", status)
      .set("message", message)
      .set("frames", static_cast<unsigned long>(writer.frames()))
      .set("speed_limit", speed_limit);
  Json pressure = Json::object();
  pressure.set("mean_iterations", step > 0 ? static_cast<double>(total_iterations) / static_cast<double>(step) : 0.0)
      .set("max_iterations", max_iterations_seen)
      .set("unconverged_solves", unconverged)
      .set("preconditioner", scene.mps.preconditioner)
      .set("tolerance", scene.mps.solver_tolerance);
  if (!sph_method) summary.set("pressure_solver", pressure);
  if (dynamics) {
    summary.set("penetration_corrections", static_cast<unsigned long>(penetration_corrections));
    // More than 0.1 % of the fluid (at least 10 particles) put back in one step: the bodies move
    // too far per step for the fluid to follow (a smaller cfl or dt_max helps).
    const std::size_t threshold = std::max<std::size_t>(10, fluid0 / 1000);
    if (most_corrections > threshold) {
      const std::string warning = "penetration guard: " + std::to_string(most_corrections) +
                                  " fluid particles put back out of moving bodies in step " +
                                  std::to_string(most_corrections_step) + " (threshold " + std::to_string(threshold) +
                                  "): a smaller time step is advised";
      summary.set("warnings", Json::array().push(warning));
      std::fprintf(stderr, "%s: warning: %s\n", file.c_str(), warning.c_str());
    }
    Json bodies = Json::array();
    for (std::size_t b = 0; b < scene.bodies.size(); ++b) {
      const BodyState& st = body_states[b];
      const Real span = t > 0.0 ? t : 1.0;
      Json block = Json::object();
      block.set("name", scene.bodies[b].name)
          .set("motion", scene.bodies[b].motion.type)
          .set("particles", static_cast<unsigned long>(built.bodies[b].count))
          .set("wall_particles", static_cast<unsigned long>(built.bodies[b].walls))
          .set("angle_rad", st.angle)
          .set("angular_velocity", Json::array().push(st.angular_velocity[0]).push(st.angular_velocity[1]).push(st.angular_velocity[2]))
          .set("center", Json::array().push(st.center[0]).push(st.center[1]).push(st.center[2]))
          .set("mean_torque", Json::array().push(torque_sum[b][0] / span).push(torque_sum[b][1] / span).push(torque_sum[b][2] / span))
          .set("shaft_work", work_sum[b])
          .set("mean_power", work_sum[b] / span);
      bodies.push(block);
    }
    summary.set("bodies", bodies);
  }

  Json validation = Json::object();
  bool any_validation = false;
  const Vec3& g = scene.fluid.gravity;
  const Real g_norm = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
  for (std::size_t k = 0; k < probes.surge_fronts.size(); ++k) {
    if (references[k].x.empty()) continue;
    const auto& probe = probes.surge_fronts[k];
    const std::string prefix = k == 0 ? "" : probe.column + ":";
    const auto raw = compare_surge_front(references[k], front_time[k], front_value[k], probe.column_width, g_norm, 3.9, 0.0);
    const auto shifted =
        compare_surge_front(references[k], front_time[k], front_value[k], probe.column_width, g_norm, 3.9, 0.175);
    validation.set(prefix + "martin_moyce_rms", raw.rms)
        .set(prefix + "martin_moyce_max", raw.max)
        .set(prefix + "martin_moyce_points", static_cast<unsigned long>(raw.points))
        .set(prefix + "martin_moyce_rms_shift_0.175", shifted.rms)
        .set(prefix + "martin_moyce_max_shift_0.175", shifted.max);
    any_validation = true;
  }
  // Pressure probes: noise (and the error of the mean against hydrostatics), normalised by rho g H.
  const Real column_height = built.fluid_max[1] - built.fluid_min[1];
  const Real rho_g_h = scene.fluid.density * g_norm * column_height;
  for (std::size_t k = 0; k < probes.pressures.size(); ++k) {
    const auto& probe = probes.pressures[k];
    const Real expected = probe.hydrostatic ? scene.fluid.density * g_norm * (built.fluid_max[1] - probe.position[1]) : 0.0;
    const auto st = pressure_statistics(sample_time, pressure_value[k], probe.settle_time, probe.noise_window, rho_g_h,
                                        expected);
    if (st.samples == 0) continue;
    Json block = Json::object();
    block.set("mean_pa", st.mean).set("noise", st.noise).set("samples", static_cast<unsigned long>(st.samples));
    if (probe.hydrostatic) block.set("expected_pa", expected).set("mean_error", st.mean_error);
    validation.set(probe.column, block);
    any_validation = true;
  }
  if (any_validation) summary.set("validation", validation);

  Json timing = Json::object();
  solver.add_timing(timing);
  timing.set("output_s", output_seconds).set("time_loop_s", loop_seconds);
  summary.set("timing", timing);
  write_text_atomically(out_dir / "summary.json", summary.dump());

  if (!options.quiet || status != "ok") {
    std::printf("status: %s (%s)\n", status.c_str(), message.c_str());
    std::printf("steps: %ld, simulated %.4f s, wall %.2f s, %.3g particle-steps/s, lost %zu\n", step, t, wall_seconds,
                loop_seconds > 0 ? particle_steps / loop_seconds : 0.0, lost);
    if (any_validation) std::printf("validation: %s", validation.dump().c_str());
    std::printf("results: %s/{particles.h5, particles.xdmf, timeseries.csv, summary.json}\n", out_dir.string().c_str());
  }
  if (status == "unstable") {
    std::fprintf(stderr, "%s: unstable: %s\n", file.c_str(), message.c_str());
    return 3;
  }
  if (status == "interrupted") return 130;
  return 0;
}

}  // namespace ringflow
