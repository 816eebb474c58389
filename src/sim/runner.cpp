#include "sim/runner.hpp"

#include <omp.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>

#include "io/checkpoint_file.hpp"
#include "io/hdf5_writer.hpp"
#include "model/scene.hpp"
#include "io/text_output.hpp"
#include "sim/observers.hpp"
#include "sim/simulation.hpp"
#include "sim/validation.hpp"

namespace ringflow {

namespace {

using Clock = std::chrono::steady_clock;

void print_header(const Simulation& sim, bool adaptive) {
  const Scene& scene = sim.scene();
  const RunResult& r = sim.result();
  std::printf("ringflow %s: %s (%s, %dD)\n", RINGFLOW_VERSION, scene.file_label().c_str(),
              std::string(name_of(scene.simulation.method)).c_str(), scene.simulation.dimension);
  std::printf("particles: %zu fluid, %zu wall, %zu dummy; spacing %g m; threads %d%s\n", r.fluid, r.wall, r.dummy,
              scene.simulation.spacing, omp_get_max_threads(),
              adaptive ? " (at most: fewer while other work holds cores; --threads N fixes it)" : "");
}

void print_pipeline(const Simulation& sim) {
  if (const auto& pump = sim.scene().pump) {
    const PumpParams& p = pump->design;
    const double w = pump->rpm * 2.0 * 3.14159265358979323846 / 60.0;
    const double g = std::sqrt(sim.scene().fluid.gravity[0] * sim.scene().fluid.gravity[0] +
                               sim.scene().fluid.gravity[1] * sim.scene().fluid.gravity[1] +
                               sim.scene().fluid.gravity[2] * sim.scene().fluid.gravity[2]);
    char fill[48] = "fill_level";
    if (pump->fill) std::snprintf(fill, sizeof fill, "fill %g", *pump->fill);
    std::printf("pump: %d blades of %g m, impeller radius %g m (hub %g m) at eccentricity %g m, casing radius %g m, tip gap %g m;\n"
                "      %g rpm (ramp %g s, casing %g rpm): tip speed %.3g m/s, omega^2 R / g = %.0f at the casing; water up to y = %g m"
                " (%s); meshes in %s\n",
                p.blades, p.blade_thickness, p.impeller_radius, p.hub_radius, p.eccentricity, p.casing_radius, p.tip_gap(),
                pump->rpm, pump->ramp_time, pump->casing_rpm, w * p.impeller_radius, g > 0.0 ? w * w * p.casing_radius / g : 0.0,
                pump->level, fill, pump->mesh_dir.string().c_str());
  }
  std::printf("pipeline:\n");
  int k = 1;
  for (const Stage* stage : sim.stages()) {
    std::printf("  %d. %s: %s\n", k++, stage->name.c_str(), stage->description.c_str());
    for (const auto& line : stage->details) std::printf("       %s\n", line.c_str());
  }
}

Json vec_json(const Vec3& v) { return Json::array().push(v[0]).push(v[1]).push(v[2]); }

// summary.json (docs/output.md).
Json summary_json(const Simulation& sim, const FrameOutput& frames, const CheckpointOutput& checkpoints,
                  const AdaptiveThreads* adaptive, int threads, double wall_seconds,
                  const std::optional<Json>& validation, Real restart_time) {
  const Scene& scene = sim.scene();
  const RunResult& r = sim.result();
  const bool sph = scene.simulation.method == Method::Sph;
  Json summary = Json::object();
  Json warnings = Json::array();
  for (const auto& note : scene.notes) warnings.push(note);
  bool any_warning = !scene.notes.empty();
  summary.set("case", scene.simulation.name)
      .set("method", std::string(name_of(scene.simulation.method)))
      .set("kernel", sph ? scene.sph.kernel : scene.mps.kernel)
      .set("dimension", scene.simulation.dimension)
      .set("particles", Json::object().set("fluid", r.fluid).set("wall", r.wall).set("dummy", r.dummy))
      .set("steps", r.steps)
      .set("simulated_time", r.time)
      .set("wall_time_s", wall_seconds)
      .set("particle_steps_per_s", r.loop_seconds > 0 ? r.particle_steps / r.loop_seconds : 0.0)
      .set("lost_particles", static_cast<unsigned long>(r.lost))
      .set("wall_penetrations", static_cast<unsigned long>(r.wall_penetrations))
      .set("status", r.status)
      .set("message", r.message)
      .set("frames", static_cast<unsigned long>(frames.frames()))
      .set("speed_limit", sim.speed_limit());
  if (sim.restarted())
    summary.set("restarted_from", Json::object().set("step", sim.restarted_from_step()).set("time", restart_time));
  summary.set("checkpoints", static_cast<unsigned long>(checkpoints.written()));
  if (adaptive)
    summary.set("threads", Json::object()
                               .set("mode", "auto")
                               .set("most", adaptive->most())
                               .set("mean", adaptive->mean_threads())
                               .set("fewest", adaptive->fewest())
                               .set("changes", adaptive->changes()));
  else
    summary.set("threads", Json::object().set("mode", "fixed").set("most", threads));
  // What the step ran and which optional modules the run called on: a scene pays only for what
  // it uses (a dam break: no bodies stage, no viscosity without viscosity, no module at all).
  {
    std::vector<std::pair<std::string, long>> calls;
    for (const Stage* s : sim.stages()) {
      auto it = std::find_if(calls.begin(), calls.end(), [&](const auto& e) { return e.first == s->name; });
      if (it == calls.end()) calls.emplace_back(s->name, s->calls);
      else it->second += s->calls;  // a stage that runs twice a step (SPH's half steps)
    }
    Json stages = Json::object();
    for (const auto& [name, count] : calls) stages.set(name, count);
    const ModulesUsed& used = sim.modules_used();
    Json pipeline = Json::object();
    pipeline.set("stage_calls", stages)
        .set("modules", Json::object()
                            .set("mesh_queries", used.mesh_queries)
                            .set("rigid_bodies", used.rigid_bodies)
                            .set("penetration_guard", used.penetration_guard)
                            .set("pump_meshes", used.pump_meshes));
    // MPS: particles with a neighbour row per step (the fluid, body particles and the walls near
    // them; resting walls far from both have none).
    if (r.has_pressure_solver)
      pipeline.set("mean_neighbor_rows", r.steps > 0 ? r.total_list_rows / static_cast<double>(r.steps) : 0.0);
    summary.set("pipeline", pipeline);
  }
  if (r.has_pressure_solver) {
    Json pressure = Json::object();
    pressure.set("mean_iterations", r.steps > 0 ? static_cast<double>(r.total_iterations) / static_cast<double>(r.steps) : 0.0)
        .set("max_iterations", r.max_iterations)
        .set("unconverged_solves", r.unconverged)
        // Fluid and wall particles with a pressure unknown, per step: walls and dummies far from
        // the fluid, and surface particles, are not in the system.
        .set("mean_unknowns", r.steps > 0 ? r.total_unknowns / static_cast<double>(r.steps) : 0.0)
        .set("mean_share_of_fluid_and_wall", r.steps > 0 && r.fluid + r.wall > 0
                                                 ? r.total_unknowns / static_cast<double>(r.steps) /
                                                       static_cast<double>(r.fluid + r.wall)
                                                 : 0.0)
        .set("preconditioner", std::string(name_of(scene.mps.preconditioner)))
        .set("tolerance", scene.mps.solver_tolerance);
    summary.set("pressure_solver", pressure);
  }
  if (r.has_bodies) {
    summary.set("penetration_corrections", static_cast<unsigned long>(r.penetration_corrections))
        .set("penetration_corrections_most", static_cast<unsigned long>(r.most_corrections))
        .set("penetration_corrections_most_step", r.most_corrections_step)
        .set("penetration_corrections_per_step",
             r.steps > 0 ? static_cast<double>(r.penetration_corrections) / static_cast<double>(r.steps) : 0.0)
        .set("penetration_depth_most", r.deepest_correction);
    // More than 0.1 % of the fluid (at least 10 particles) put back in one step. Deeper than
    // 0.75 l0 below the surface, the bodies move too far per step for the fluid to follow (a
    // smaller cfl or dt_max helps). Shallower, they are fluid particles settling into the
    // staircase notches of a lattice body's oblique faces, 0.50-0.63 l0 below the mesh's surface
    // (measured on the pump, docs/bodies.md), put back to l0/2 step after step.
    const std::size_t threshold = std::max<std::size_t>(10, r.fluid / 1000);
    if (r.most_corrections > threshold) {
      const Real depth = r.deepest_correction / scene.simulation.spacing;
      char deepest[64];
      std::snprintf(deepest, sizeof deepest, "%.2f", depth);
      const std::string warning =
          "penetration guard: " + std::to_string(r.most_corrections) +
          " fluid particles held at a moving body's surface in step " + std::to_string(r.most_corrections_step) +
          " (threshold " + std::to_string(threshold) + "), the deepest " + deepest + " l0 below it: " +
          (depth > 0.75 ? "a smaller time step is advised"
                        : "in the notches of its lattice surface, not through it (docs/bodies.md)");
      warnings.push(warning);
      any_warning = true;
      std::fprintf(stderr, "%s: warning: %s\n", scene.file_label().c_str(), warning.c_str());
    }
    Json bodies = Json::array();
    for (const BodyResult& b : r.bodies) {
      Json block = Json::object();
      block.set("name", b.name)
          .set("motion", b.motion)
          .set("particles", static_cast<unsigned long>(b.particles))
          .set("wall_particles", static_cast<unsigned long>(b.wall_particles))
          .set("placements", b.placements)
          .set("angle_rad", b.state.angle)
          .set("angular_velocity", vec_json(b.state.angular_velocity))
          .set("center", vec_json(b.state.center))
          .set("mean_torque", vec_json(b.mean_torque))
          .set("shaft_work", b.shaft_work)
          .set("mean_power", b.mean_power);
      bodies.push(block);
    }
    summary.set("bodies", bodies);
  }
  if (any_warning) summary.set("warnings", warnings);
  if (validation) summary.set("validation", *validation);
  // Seconds per stage of the step, as the pipeline lists them.
  Json timing = Json::object();
  for (const auto& [key, seconds] : sim.stage_seconds()) timing.set(key, seconds);
  timing.set("output_s", frames.seconds()).set("checkpoint_s", checkpoints.seconds()).set("time_loop_s", r.loop_seconds);
  summary.set("timing", timing);
  // The process's peak resident memory so far (Linux reports kilobytes): what the run needed,
  // setup included. docs/benchmarks.md derives the memory per particle from runs at several sizes.
  rusage usage{};
  if (getrusage(RUSAGE_SELF, &usage) == 0) summary.set("peak_memory_bytes", 1024.0 * static_cast<double>(usage.ru_maxrss));
  return summary;
}

}  // namespace

int run_case(const RunOptions& options) {
  const auto wall_start = Clock::now();
  // --- Input: everything is validated before anything is written.
  Scene scene = load_scene(options.scene, options.overrides);
  const std::string file = scene.file_label();
  for (const auto& note : scene.notes) std::fprintf(stderr, "%s\n", note.c_str());
  Simulation sim(std::move(scene), options.modules);
  const auto references = read_references(sim.probe_set());
  std::optional<StateArchive> checkpoint;
  if (!options.restart.empty()) {
    const std::string label = (options.restart / "checkpoint.h5").string();
    try {
      checkpoint = read_checkpoint(options.restart / "checkpoint.h5");
      sim.restore_checkpoint(*checkpoint);
    } catch (const CheckpointError& e) {
      throw InputError(label, "--restart", e.what());
    }
  }
  // The process's OpenMP setting is the caller's again when the run ends (a test or a C++ program
  // runs several cases).
  struct RestoreThreads {
    int threads = omp_get_max_threads();
    ~RestoreThreads() { omp_set_num_threads(threads); }
  } restore_threads;
  // No --threads (and no OMP_NUM_THREADS): the team follows the cores that other work leaves free.
  const bool adaptive = options.threads == 0 && std::getenv("OMP_NUM_THREADS") == nullptr;
  if (options.threads > 0) {
    // More threads than cores only makes the threads wait for each other (170x slower at 1000 on 2).
    const int cores = omp_get_num_procs();
    int threads = options.threads;
    if (threads > cores) {
      std::fprintf(stderr, "%s: warning: --threads %d is more than the %d cores here; using %d\n", file.c_str(), threads,
                   cores, cores);
      threads = cores;
    }
    omp_set_num_threads(threads);
  }

  if (!options.quiet || options.print_pipeline) {
    print_header(sim, adaptive);
    print_pipeline(sim);
  }
  if (options.print_pipeline) return 0;  // a dry run: the scene is valid, nothing is written

  // --- Output.
  const auto& params = sim.scene().simulation;
  const std::filesystem::path out_dir = !options.out_dir.empty() ? options.out_dir
                                        : !options.restart.empty() ? options.restart
                                                                   : std::filesystem::path("out") / params.name;
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec || !std::filesystem::is_directory(out_dir))
    throw InputError(out_dir.string(), "--out", "cannot create the output folder (" +
                                                    (ec ? ec.message() : std::string("a file of that name is in the way")) +
                                                    "): not a folder that can be written");
  // The results of an earlier run in this folder stay until this run's files replace them (each
  // is written as NAME.partial and renamed at the end), so a crash loses neither.

  sim.prepare();  // a restored run is prepared already
  const Real restart_time = sim.time();
  std::optional<RestartSource> restart;
  if (checkpoint) {
    restart = RestartSource{options.restart, &*checkpoint};
    const auto saved_threads = checkpoint->integer("run/threads");
    if (saved_threads != omp_get_max_threads())
      std::fprintf(stderr,
                   "%s: --restart: warning: the checkpoint was written with %lld threads and this run has %d: the "
                   "continuation is not bit for bit that of an uninterrupted run (sums run in another order)\n",
                   file.c_str(), static_cast<long long>(saved_threads), omp_get_max_threads());
    if (!options.quiet)
      std::printf("restart: from %s at step %ld, t = %.6g s\n", (options.restart / "checkpoint.h5").string().c_str(),
                  sim.step_count(), sim.time());
  }
  const RestartSource* from = restart ? &*restart : nullptr;
  FrameOutput frames(out_dir, {std::string(name_of(params.method)), params.dimension, params.spacing, resolved_scene_toml(sim.scene()), RINGFLOW_VERSION},
                     params.output_interval, from);
  TimeSeriesOutput series(out_dir / "timeseries.csv", sim, params.timeseries_interval, from);
  for (const auto& [resumed, name] : {std::pair{frames.resumed(), "particles.h5"}, std::pair{series.resumed(), "timeseries.csv"}})
    if (from && !resumed)
      std::fprintf(stderr, "%s: --restart: warning: %s of the earlier run in %s cannot be read back up to the checkpoint; "
                           "the new %s begins at t = %.6g s\n", file.c_str(), name, options.restart.string().c_str(), name, sim.time());
  ProgressReport progress(params.end_time);
  StopOnSignal signals;
  CheckpointOutput checkpoints(out_dir / "checkpoint.h5", options.checkpoint_interval, {&frames, &series});
  const int threads = omp_get_max_threads();
  std::optional<AdaptiveThreads> adapt;
  if (adaptive) adapt.emplace(threads);
  // The checkpoint observer comes last: at the end it records the files the others completed.
  std::vector<Observer*> observers = {&frames, &series, &signals, &checkpoints};
  if (!options.quiet) observers.insert(observers.begin() + 2, &progress);
  if (adapt) observers.insert(observers.begin(), &*adapt);
  const RunResult& r = sim.run(observers);

  const double wall_seconds = std::chrono::duration<double>(Clock::now() - wall_start).count();
  const std::optional<Json> validation = validation_block(sim, references);
  const Json summary = summary_json(sim, frames, checkpoints, adapt ? &*adapt : nullptr, threads, wall_seconds, validation,
                                    restart_time);
  write_text_atomically(out_dir / "summary.json", summary.dump());

  if (!options.quiet || r.status != "ok") {
    std::printf("status: %s (%s)\n", r.status.c_str(), r.message.c_str());
    std::printf("steps: %ld, simulated %.4f s, wall %.2f s, %.3g particle-steps/s, lost %zu\n", r.steps, r.time,
                wall_seconds, r.loop_seconds > 0 ? r.particle_steps / r.loop_seconds : 0.0, r.lost);
    if (validation) std::printf("validation: %s", validation->dump().c_str());
    std::printf("results: %s/{particles.h5, particles.xdmf, timeseries.csv, summary.json, checkpoint.h5}\n", out_dir.string().c_str());
  }
  if (r.status == "unstable") {
    std::fprintf(stderr, "%s: unstable: %s\n", file.c_str(), r.message.c_str());
    return 3;
  }
  if (r.status == "interrupted") return 130;
  return 0;
}

}  // namespace ringflow
