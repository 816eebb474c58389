// Checkpoint and restart (docs/output.md: checkpoint.h5): a run stopped halfway, written to a
// checkpoint file, read back and continued ends bit for bit where the uninterrupted run ends, for
// MPS, SPH (both integrators), a free body (Bullet integrates it), the pump (kinematic impeller,
// penetration guard, water-ring averages) and the resting column's accumulators; through the
// executable, SIGINT writes the checkpoint and a restarted run's files are an uninterrupted run's,
// even after kill -9 at random moments.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <random>
#include <thread>

#include "case_run.hpp"
#include "io/checkpoint_file.hpp"
#include "io/hdf5_writer.hpp"
#include "model/scene.hpp"
#include "sim/simulation.hpp"

namespace ringflow {
namespace {

using test::case_modules;
using test::read_file;
using test::temp_dir;

const std::filesystem::path kCases = std::filesystem::path(RINGFLOW_SOURCE_DIR) / "cases";

struct RestartCase {
  const char* name;
  const char* file;
  std::vector<std::string> overrides;
};

void PrintTo(const RestartCase& c, std::ostream* os) { *os << c.name; }

// Ends a run after step `at` (as SIGINT does through StopOnSignal).
struct StopAfter final : Observer {
  long at;
  explicit StopAfter(long step) : at(step) {}
  void step(const Simulation& sim) override {
    if (sim.step_count() == at) sim.request_stop("test stop");
  }
};

// Every column of two particle sets, bit for bit.
void expect_same_particles(const ParticleSet& a, const ParticleSet& b) {
  ASSERT_EQ(a.size(), b.size());
  const auto ca = a.real_columns();
  const auto cb = b.real_columns();
  for (std::size_t c = 0; c < ca.size(); ++c)
    EXPECT_EQ(0, std::memcmp(ca[c]->data(), cb[c]->data(), ca[c]->size() * sizeof(Real))) << "real column " << c;
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.kind, b.kind);
  EXPECT_EQ(a.free_surface, b.free_surface);
  EXPECT_EQ(a.body, b.body);
}

class RestartBitwise : public ::testing::TestWithParam<RestartCase> {};

TEST_P(RestartBitwise, ARunRestartedHalfwayFromItsCheckpointFileEndsBitForBitWhereTheUninterruptedRunEnds) {
  const RestartCase& c = GetParam();
  auto scene = [&] { return load_scene(kCases / c.file, c.overrides); };
  Simulation whole(scene(), case_modules());
  ASSERT_EQ(whole.run().status, "ok") << whole.result().message;
  ASSERT_GT(whole.step_count(), 20);

  // The first half, then a checkpoint through the file.
  const auto dir = temp_dir(std::string("restart_") + c.name);
  Simulation first(scene(), case_modules());
  StopAfter stop(whole.step_count() / 2);
  first.run({&stop});
  ASSERT_EQ(first.step_count(), whole.step_count() / 2);
  StateArchive saved;
  first.save_checkpoint(saved);
  write_checkpoint(dir / "checkpoint.h5", saved);
  const StateArchive back = read_checkpoint(dir / "checkpoint.h5");
  EXPECT_EQ(back.size(), saved.size() + 1);  // + the format entry

  Simulation second(scene(), case_modules());
  second.restore_checkpoint(back);
  EXPECT_TRUE(second.restarted());
  ASSERT_EQ(second.run().status, "ok") << second.result().message;

  EXPECT_EQ(second.step_count(), whole.step_count());
  EXPECT_EQ(second.time(), whole.time());
  expect_same_particles(whole.particles(), second.particles());
  // The probes' record and averages, the counters and the bodies' integrals.
  EXPECT_EQ(whole.probes().times(), second.probes().times());
  EXPECT_EQ(whole.probes().latest(), second.probes().latest());
  for (const auto& column : whole.probes().columns()) {
    try {
      EXPECT_EQ(whole.probes().history(column), second.probes().history(column)) << column;
    } catch (const std::out_of_range&) {  // a column without a history
    }
  }
  const RunResult& a = whole.result();
  const RunResult& b = second.result();
  EXPECT_EQ(a.total_iterations, b.total_iterations);
  EXPECT_EQ(a.total_unknowns, b.total_unknowns);
  EXPECT_EQ(a.particle_steps, b.particle_steps);
  EXPECT_EQ(a.lost, b.lost);
  EXPECT_EQ(a.penetration_corrections, b.penetration_corrections);
  ASSERT_EQ(a.bodies.size(), b.bodies.size());
  for (std::size_t k = 0; k < a.bodies.size(); ++k) {
    EXPECT_EQ(a.bodies[k].state.angle, b.bodies[k].state.angle);
    EXPECT_EQ(a.bodies[k].state.angular_velocity, b.bodies[k].state.angular_velocity);
    EXPECT_EQ(a.bodies[k].mean_torque, b.bodies[k].mean_torque);
    EXPECT_EQ(a.bodies[k].shaft_work, b.bodies[k].shaft_work);
  }
  for (std::size_t k = 0; k < whole.probe_set().water_rings.size(); ++k) {
    const auto sa = whole.probe_set().water_rings[k].summary(), sb = second.probe_set().water_rings[k].summary();
    EXPECT_GT(sa.samples, 0u);
    EXPECT_EQ(sa.samples, sb.samples);
    EXPECT_EQ(sa.inner_radius, sb.inner_radius);
    EXPECT_EQ(sa.torque, sb.torque);
    EXPECT_EQ(sa.inner_radius_by_angle, sb.inner_radius_by_angle);
  }
  for (std::size_t k = 0; k < whole.probe_set().resting_columns.size(); ++k) {
    const auto sa = whole.probe_set().resting_columns[k].statistics();
    const auto sb = second.probe_set().resting_columns[k].statistics();
    EXPECT_GT(sa.samples, 0u);
    EXPECT_EQ(sa.samples, sb.samples);
    EXPECT_EQ(sa.fluctuation, sb.fluctuation);
    EXPECT_EQ(sa.drift, sb.drift);
    EXPECT_EQ(sa.misfires, sb.misfires);
  }
  std::filesystem::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(
    Restart, RestartBitwise,
    ::testing::Values(
        RestartCase{"mps_dam_break", "dam_break_2d.toml", {"simulation.end_time=0.2", "simulation.spacing=0.016"}},
        RestartCase{"sph_verlet", "dam_break_2d_sph.toml", {"simulation.end_time=0.1", "simulation.spacing=0.016"}},
        RestartCase{"sph_symplectic", "dam_break_2d_sph.toml",
                    {"simulation.end_time=0.1", "simulation.spacing=0.016", "sph.integrator=symplectic"}},
        RestartCase{"free_body", "free_rotor_2d.toml", {"simulation.end_time=0.05", "simulation.spacing=0.004"}},
        RestartCase{"pump", "liquid_ring_pump_2d.toml", {"simulation.end_time=0.012"}},
        RestartCase{"resting_column", "hydrostatic_2d.toml",
                    {"simulation.end_time=0.2", "simulation.spacing=0.016", "probe[4].settle_time=0.05",
                     "probe[4].sample_interval=0.01"}}),
    [](const ::testing::TestParamInfo<RestartCase>& param) { return std::string(param.param.name); });

// The run copies only the columns a step may write into its last good state
// (MethodSolver::changed_columns()); a failed step puts that state back whole. So a column
// outside the set must keep its bits through every step that keeps the particles' layout: each
// method and integrator, in 2D (where z stays 0) and 3D, with a kinematic impeller and a free body.
class StepColumns : public ::testing::TestWithParam<RestartCase> {};

TEST_P(StepColumns, AStepLeavesEveryColumnOutsideItsDeclaredSetBitForBit) {
  const RestartCase& c = GetParam();
  Simulation sim(load_scene(kCases / c.file, c.overrides), case_modules());
  const ColumnSet written = sim.step_columns();
  ASSERT_NE(written, kAllColumns);
  // The positions and velocities are written by every method; the ids and kinds never.
  for (Column col : {Column::X, Column::Y, Column::Vx, Column::Vy}) EXPECT_TRUE(has_column(written, col));
  for (Column col : {Column::Kind, Column::Id, Column::Body, Column::Qx, Column::Qy, Column::Qz})
    EXPECT_FALSE(has_column(written, col));
  ParticleSet before;
  int compared = 0, steps = 0;
  for (; steps < 60; ++steps) {
    before = sim.particles();
    ASSERT_TRUE(sim.step()) << sim.result().message;
    const ParticleSet& after = sim.particles();
    if (after.layout() != before.layout()) continue;  // reordered: the run copies every column
    ++compared;
    const auto ca = before.real_columns();
    const auto cb = after.real_columns();
    for (std::size_t k = 0; k < ca.size(); ++k) {
      if (has_column(written, static_cast<Column>(k))) continue;
      ASSERT_EQ(0, std::memcmp(ca[k]->data(), cb[k]->data(), ca[k]->size() * sizeof(Real)))
          << "real column " << k << " changed in step " << steps + 1;
    }
    if (!has_column(written, Column::FreeSurface)) {
      ASSERT_EQ(before.free_surface, after.free_surface);
    }
    ASSERT_EQ(before.kind, after.kind);
    ASSERT_EQ(before.id, after.id);
    ASSERT_EQ(before.body, after.body);
  }
  EXPECT_GT(compared, steps / 2);
}

INSTANTIATE_TEST_SUITE_P(
    Restart, StepColumns,
    ::testing::Values(
        RestartCase{"mps_2d", "dam_break_2d.toml", {"simulation.spacing=0.016"}},
        RestartCase{"mps_standard_2d", "dam_break_2d_standard.toml", {"simulation.spacing=0.016"}},
        RestartCase{"mps_3d", "dam_break_3d.toml", {"simulation.spacing=0.025"}},
        RestartCase{"sph_verlet_2d", "dam_break_2d_sph.toml", {"simulation.spacing=0.016"}},
        RestartCase{"sph_symplectic_2d", "dam_break_2d_sph.toml", {"simulation.spacing=0.016", "sph.integrator=symplectic"}},
        RestartCase{"sph_3d", "dam_break_3d_sph.toml", {"simulation.spacing=0.025"}},
        RestartCase{"free_body", "free_rotor_2d.toml", {"simulation.spacing=0.004"}},
        RestartCase{"pump_mps", "liquid_ring_pump_2d.toml", {}},
        RestartCase{"pump_sph_adami", "liquid_ring_pump_2d_sph.toml", {"sph.wall_velocity=no-slip"}}),
    [](const ::testing::TestParamInfo<RestartCase>& param) { return std::string(param.param.name); });

TEST(Restart, ACheckpointOfAnotherSceneOrADamagedFileIsRefusedBeforeAnythingRuns) {
  const auto dir = temp_dir("restart_refused");
  auto scene = [&](std::vector<std::string> extra) {
    extra.insert(extra.begin(), {"simulation.end_time=0.05", "simulation.spacing=0.016"});
    return load_scene(kCases / "dam_break_2d.toml", extra);
  };
  Simulation first(scene({}), case_modules());
  first.run();
  StateArchive saved;
  first.save_checkpoint(saved);
  write_checkpoint(dir / "checkpoint.h5", saved);
  const StateArchive back = read_checkpoint(dir / "checkpoint.h5");

  // Another end time is a run taken further: accepted.
  Simulation longer(scene({"simulation.end_time=0.08"}), case_modules());
  EXPECT_NO_THROW(longer.restore_checkpoint(back));
  // Anything else that differs is named.
  Simulation other(scene({"simulation.cfl=0.1"}), case_modules());
  try {
    other.restore_checkpoint(back);
    FAIL() << "a checkpoint of another scene was accepted";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("cfl = 0.1"), std::string::npos) << e.what();
  }
  // A truncated file, a file that is not HDF5, and no file.
  const std::string bytes = read_file(dir / "checkpoint.h5");
  test::write_file(dir / "cut.h5", bytes.substr(0, bytes.size() / 2));
  test::write_file(dir / "text.h5", "not a checkpoint\n");
  for (const char* name : {"cut.h5", "text.h5", "missing.h5"}) {
    try {
      (void)read_checkpoint(dir / name);
      FAIL() << name << " was read as a checkpoint";
    } catch (const CheckpointError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
  std::filesystem::remove_all(dir);
}

// ---- Through the executable.

int run_binary(const std::vector<std::string>& args, const std::filesystem::path& log) {
  std::string command = RINGFLOW_BINARY;
  for (const auto& a : args) command += " '" + a + "'";
  return test::run_command(command, log).exit_code;
}

// Starts `ringflow run` in the background (its output to `log`).
pid_t spawn_binary(const std::vector<std::string>& args, const std::filesystem::path& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    std::FILE* f = std::freopen(log.c_str(), "w", stdout);
    (void)f;
    dup2(STDOUT_FILENO, STDERR_FILENO);
    std::vector<char*> argv;
    std::string binary = RINGFLOW_BINARY;
    argv.push_back(binary.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(binary.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

// Rows of the time series written so far (its partial file while the run goes on).
std::size_t rows_written(const std::filesystem::path& out) {
  std::ifstream in(out / "timeseries.csv.partial");
  std::size_t lines = 0;
  for (std::string line; std::getline(in, line);) ++lines;
  return lines > 0 ? lines - 1 : 0;
}

// The frames of two particle files, dataset by dataset.
void expect_same_frames(const std::filesystem::path& a, const std::filesystem::path& b) {
  const ParticleFile fa = read_particle_file(a), fb = read_particle_file(b);
  ASSERT_EQ(fa.frames.size(), fb.frames.size());
  for (std::size_t k = 0; k < fa.frames.size(); ++k) {
    EXPECT_EQ(fa.frames[k].step, fb.frames[k].step) << "frame " << k;
    EXPECT_EQ(fa.frames[k].time, fb.frames[k].time) << "frame " << k;
    EXPECT_EQ(fa.frames[k].position, fb.frames[k].position) << "frame " << k;
    EXPECT_EQ(fa.frames[k].velocity, fb.frames[k].velocity) << "frame " << k;
    EXPECT_EQ(fa.frames[k].pressure, fb.frames[k].pressure) << "frame " << k;
    EXPECT_EQ(fa.frames[k].id, fb.frames[k].id) << "frame " << k;
  }
}

const std::vector<std::string> kCliCase = {(kCases / "dam_break_2d.toml").string(), "--set", "simulation.end_time=0.4",
                                           "--set", "simulation.spacing=0.016", "--set", "simulation.output_interval=0.05",
                                           "--threads", "2", "--quiet"};

std::vector<std::string> with(std::vector<std::string> base, const std::vector<std::string>& more) {
  base.insert(base.begin(), "run");
  base.insert(base.end(), more.begin(), more.end());
  return base;
}

TEST(Restart, SigintWritesACheckpointAndTheRestartedRunsFilesAreThoseOfAnUninterruptedRun) {
  const auto dir = temp_dir("restart_cli");
  ASSERT_EQ(run_binary(with(kCliCase, {"--out", (dir / "whole").string()}), dir / "whole.log"), 0);

  const auto out = dir / "parts";
  const pid_t pid = spawn_binary(with(kCliCase, {"--out", out.string()}), dir / "first.log");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (rows_written(out) < 60 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 130) << read_file(dir / "first.log");
  const std::string interrupted = read_file(out / "summary.json");
  EXPECT_NE(interrupted.find("\"status\": \"interrupted\""), std::string::npos);
  EXPECT_NE(interrupted.find("\"checkpoints\": 1"), std::string::npos) << interrupted;
  ASSERT_TRUE(std::filesystem::exists(out / "checkpoint.h5"));

  ASSERT_EQ(run_binary(with(kCliCase, {"--restart", out.string()}), dir / "second.log"), 0) << read_file(dir / "second.log");
  EXPECT_EQ(read_file(dir / "whole" / "timeseries.csv"), read_file(out / "timeseries.csv"));
  expect_same_frames(dir / "whole" / "particles.h5", out / "particles.h5");
  EXPECT_EQ(read_file(dir / "whole" / "particles.xdmf"), read_file(out / "particles.xdmf"));
  const std::string summary = read_file(out / "summary.json");
  EXPECT_NE(summary.find("\"restarted_from\""), std::string::npos);
  EXPECT_NE(summary.find("\"status\": \"ok\""), std::string::npos);
  const std::string whole = read_file(dir / "whole" / "summary.json");
  const auto validation = [](const std::string& s) { return s.substr(s.find("\"validation\""), s.find("\"timing\"") - s.find("\"validation\"")); };
  EXPECT_EQ(validation(whole), validation(summary));
  // The stages' call counts cover the whole run, not only its restarted part.
  const auto pipeline = [](const std::string& s) { return s.substr(s.find("\"pipeline\""), s.find("\"modules\"") - s.find("\"pipeline\"")); };
  EXPECT_EQ(pipeline(whole), pipeline(summary));

  // Another scene: exit 2, the folder's files untouched.
  const std::string before = read_file(out / "timeseries.csv");
  EXPECT_EQ(run_binary(with(kCliCase, {"--restart", out.string(), "--set", "simulation.cfl=0.1"}), dir / "third.log"), 2);
  EXPECT_NE(read_file(dir / "third.log").find("checkpoint.h5: --restart: "), std::string::npos) << read_file(dir / "third.log");
  EXPECT_EQ(before, read_file(out / "timeseries.csv"));
  EXPECT_FALSE(std::filesystem::exists(out / "timeseries.csv.partial"));
  EXPECT_EQ(run_binary(with(kCliCase, {"--restart", (dir / "nowhere").string()}), dir / "fourth.log"), 2);
  EXPECT_EQ(run_binary(with(kCliCase, {"--checkpoint-interval", "-1"}), dir / "fifth.log"), 2);
  std::filesystem::remove_all(dir);
}

TEST(Restart, AfterKill9AtRandomMomentsTheFilesAreWholeAndTheRestartedRunIsAnUninterruptedOne) {
  const auto dir = temp_dir("restart_kill");
  // About 2 s of wall time on 2 cores: each start below is killed well before the end.
  std::vector<std::string> long_case = kCliCase;
  long_case[2] = "simulation.end_time=1.6";
  ASSERT_EQ(run_binary(with(long_case, {"--out", (dir / "whole").string()}), dir / "whole.log"), 0);
  const auto out = dir / "parts";
  std::mt19937 random(20261218);
  std::uniform_int_distribution<int> pause_ms(0, 200);
  // Checkpoints every 0.05 s of wall time; each start continues from the one before (the first
  // has none yet). A kill may land in a frame, a row or a checkpoint being written.
  int kills = 0, restarts = 0;
  for (int attempt = 0; attempt < 5; ++attempt) {
    std::vector<std::string> args = {"--out", out.string(), "--checkpoint-interval", "0.05"};
    if (std::filesystem::exists(out / "checkpoint.h5")) {
      args.insert(args.end(), {"--restart", out.string()});
      ++restarts;
    }
    // Killed once it has taken 100 steps past what is on disk (at any speed of the machine or
    // the build: a sanitized one is several times slower), plus a random moment.
    const std::size_t before = rows_written(out);
    const pid_t pid = spawn_binary(with(long_case, args), dir / "attempt.log");
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (rows_written(out) < before + 100 && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    std::this_thread::sleep_for(std::chrono::milliseconds(pause_ms(random)));
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    if (WIFSIGNALED(status)) ++kills;
    // Whatever sits under a final name reads back whole.
    if (std::filesystem::exists(out / "checkpoint.h5")) {
      EXPECT_NO_THROW((void)read_checkpoint(out / "checkpoint.h5"));
    }
    if (std::filesystem::exists(out / "particles.h5")) {
      EXPECT_NO_THROW((void)read_particle_file(out / "particles.h5"));
    }
  }
  EXPECT_EQ(kills, 5);
  EXPECT_GE(restarts, 3);
  std::vector<std::string> last = {"--out", out.string()};
  if (std::filesystem::exists(out / "checkpoint.h5")) last.insert(last.end(), {"--restart", out.string()});
  ASSERT_EQ(run_binary(with(long_case, last), dir / "last.log"), 0) << read_file(dir / "last.log");
  EXPECT_EQ(read_file(dir / "whole" / "timeseries.csv"), read_file(out / "timeseries.csv"));
  expect_same_frames(dir / "whole" / "particles.h5", out / "particles.h5");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ringflow
