#pragma once
// A run in memory: the scene's particles, its method's stages and the body coupling, advanced
// step by step (CFL time step, health check, rollback to the last good state on a numerical
// failure), with the probes recorded by name. Files, progress and signals are observers
// (sim/observers.hpp); `ringflow run` (sim/runner.cpp) and C++ programs (examples/) drive it
// the same way.
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "core/particles.hpp"
#include "core/stage.hpp"
#include "model/scene.hpp"
#include "sim/coupling.hpp"
#include "sim/method.hpp"
#include "sim/modules.hpp"
#include "sim/probes.hpp"
#include "sim/scene_builder.hpp"

namespace ringflow {

class Simulation;

// Watches a run: start() after the initial state is recorded, step() after each good step,
// finish() once at the end (also after a failure or a stop; the state is then the last good one).
class Observer {
 public:
  virtual ~Observer() = default;
  virtual void start(const Simulation&) {}
  virtual void step(const Simulation&) {}
  virtual void finish(const Simulation&) {}
};

struct BodyResult {
  std::string name, motion;
  std::size_t particles = 0, wall_particles = 0;
  long placements = 0;       // steps in which its particles were placed (0: a body at rest)
  BodyState state;           // at the end
  Vec3 mean_torque{};        // over the run [N m]
  Real shaft_work = 0.0;     // [J]
  Real mean_power = 0.0;     // [W]
};

// The optional modules a run called on (summary.json's pipeline block): a scene pays only for
// what it uses, so a dam break calls none of them.
struct ModulesUsed {
  int mesh_queries = 0;             // calls into the mesh module: voxelisations, inside tests (assimp + FCL)
  bool rigid_bodies = false;        // the rigid-body world was built (Bullet)
  bool penetration_guard = false;   // the guard of moving bodies was built (FCL)
  bool pump_meshes = false;         // a [pump]'s meshes were checked or written
};

// What a run did, in memory (summary.json is written from it).
struct RunResult {
  std::string status = "ok";  // "ok" | "unstable" | "interrupted"
  std::string message = "completed";
  long steps = 0;
  Real time = 0.0;
  std::size_t fluid = 0, wall = 0, dummy = 0;  // at the start
  std::size_t lost = 0, wall_penetrations = 0;
  double particle_steps = 0.0, loop_seconds = 0.0;
  // MPS pressure solves
  bool has_pressure_solver = false;
  long total_iterations = 0, unconverged = 0;
  double total_unknowns = 0.0;  // pressure unknowns summed over the steps (MPS)
  double total_list_rows = 0.0; // neighbour rows summed over the steps (MPS)
  int max_iterations = 0;
  // bodies
  bool has_bodies = false;
  std::size_t penetration_corrections = 0, most_corrections = 0;
  long most_corrections_step = 0;
  Real deepest_correction = 0.0;  // [m] below the body's surface
  std::vector<BodyResult> bodies;
};

class Simulation {
 public:
  // Builds the particles, the method's stages and the bodies (through `modules`); throws
  // InputError for a scene that cannot run (no fluid, a missing module, no speed scale).
  explicit Simulation(Scene scene, const Modules& modules = {});
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  const Scene& scene() const { return scene_; }
  const BuiltScene& built() const { return built_; }
  const ParticleSet& particles() const { return built_.particles; }
  // The particle columns a step may write (the method's, and the bodies' positions and velocities).
  ColumnSet step_columns() const { return step_columns_; }
  Real time() const { return time_; }
  long step_count() const { return steps_; }
  Real last_dt() const { return dt_; }
  Real speed_limit() const { return speed_limit_; }
  const MethodSolver& method() const { return *method_; }
  const BodyCoupling& coupling() const { return coupling_; }
  const ProbeRecorder& probes() const { return recorder_; }
  const ProbeSet& probe_set() const { return probe_set_; }
  const RunResult& result() const { return result_; }
  const ModulesUsed& modules_used() const { return modules_used_; }
  int last_iterations() const { return last_iterations_; }
  Real last_residual() const { return last_residual_; }

  // Every stage of a step in the order it runs: the coupling's before the solver's, then the
  // coupling's after. --print-pipeline and the timing block read this list.
  std::vector<const Stage*> stages() const;
  // "stage_s" seconds per stage name, in first-run order (repeated stages summed).
  std::vector<std::pair<std::string, double>> stage_seconds() const;

  // Prepares the solver and records the probes at t = 0 (once; run() calls it).
  void prepare();
  // A checkpoint of the state after the last step: the particles, the method's, the bodies' and
  // the probes' state, the time-step state and the run's counters (io/checkpoint_file.hpp writes and
  // reads the file). restore_checkpoint() takes the place of prepare() on a Simulation built
  // from the same scene (end_time may differ): the steps that follow are those the saved run
  // would have taken, bit for bit at the same thread count. Throws CheckpointError.
  void save_checkpoint(StateArchive& archive) const;
  void restore_checkpoint(const StateArchive& archive);
  bool restarted() const { return restarted_from_ >= 0; }
  long restarted_from_step() const { return restarted_from_; }
  // One step; false when the run cannot go on (unstable: the state is the last good one, the
  // result says why). prepare() first.
  bool step();
  // prepare() and steps to end_time, a failure or request_stop(); observers see every step.
  const RunResult& run(const std::vector<Observer*>& observers = {});
  // Ends run() after the current step with status "interrupted". A control request, not a change
  // of the physical state: observers, which see the run as const, may make it.
  void request_stop(std::string message) const;

  // Fluid kinetic energy [J] (J/m in 2D) and the largest fluid speed [m/s] now. Measured once
  // per state: the time series after a step and the next step's time-step limit read the same.
  void fluid_stats(Real& max_speed, Real& kinetic) const;
  // The fluid particles now (counted again only when the particles' layout changes).
  std::size_t fluid_count() const;

 private:
  void record_probes();

  Scene scene_;
  BodyCoupling coupling_;
  BuiltScene built_;
  std::unique_ptr<MethodSolver> method_;
  ProbeSet probe_set_;
  ProbeRecorder recorder_;
  bool dissipation_columns_ = false;
  ParticleSet last_good_;
  std::uint64_t last_good_layout_ = 0;  // the particles' layout when last_good_ last got every column
  ColumnSet step_columns_ = kAllColumns;  // the columns a step may write (the rest, only a new layout)
  mutable std::size_t fluid_count_ = 0;
  mutable std::uint64_t fluid_count_layout_ = ~std::uint64_t{0};
  std::vector<std::uint8_t> lost_flag_;
  std::vector<double> values_;
  RunResult result_;
  ModulesUsed modules_used_;
  Real time_ = 0.0, dt_ = 0.0, speed_limit_ = 0.0, particle_mass_ = 0.0;
  long steps_ = 0;
  // Counts the changes of the particles' state (a step, a restore), so that fluid_stats()
  // measures each state once: it is one more parallel region a step otherwise.
  long state_version_ = 0;
  mutable long stats_version_ = -1;
  mutable Real stats_max_speed_ = 0.0, stats_kinetic_ = 0.0;
  int last_iterations_ = 0;
  Real last_residual_ = 0.0;
  bool prepared_ = false;
  long restarted_from_ = -1;
  bool running_ = false;
  std::chrono::steady_clock::time_point loop_start_;
  mutable std::string stop_message_;
};

}  // namespace ringflow
