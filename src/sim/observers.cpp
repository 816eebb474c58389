#include "sim/observers.hpp"

#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>

#include "io/checkpoint_file.hpp"

namespace ringflow {

namespace {
volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void on_stop_signal(int sig) { g_stop_signal = sig; }
}  // namespace

FrameOutput::FrameOutput(const std::filesystem::path& out_dir, const FileAttributes& attributes, Real interval,
                         const RestartSource* restart)
    : interval_(interval), next_(interval) {
  if (restart) {
    const StateArchive& a = *restart->archive;
    const auto frames = static_cast<std::size_t>(a.integer("output/frames"));
    const long last_step = a.integer("output/frames_last_step");
    resumed_ = writer_.resume(out_dir, restart->dir, "particles", attributes, frames, last_step);
    if (resumed_) {
      next_ = a.real("output/frames_next");
      scheduled_frames_ = frames;
      last_scheduled_step_ = last_frame_step_ = last_step;
      return;
    }
  }
  writer_.open(out_dir, "particles", attributes);
}

void FrameOutput::write(const Simulation& sim) {
  const auto t0 = std::chrono::steady_clock::now();
  writer_.write_frame(sim.particles(), sim.time(), sim.step_count());
  last_frame_step_ = sim.step_count();
  seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void FrameOutput::start(const Simulation& sim) {
  if (resumed_) return;  // the restored state's frame is the earlier run's last scheduled one
  write(sim);
  ++scheduled_frames_;
  last_scheduled_step_ = sim.step_count();
  // A restart whose earlier frames could not be read begins a new file here, on its schedule.
  if (interval_ > 0.0)
    while (next_ <= sim.time() + 1e-9 * interval_) next_ += interval_;
}

void FrameOutput::step(const Simulation& sim) {
  const Real t = sim.time();
  if (interval_ > 0.0 && t >= next_ - 1e-9 * interval_) {
    write(sim);
    ++scheduled_frames_;
    last_scheduled_step_ = sim.step_count();
    while (next_ <= t + 1e-9 * interval_) next_ += interval_;
  }
}

void FrameOutput::finish(const Simulation& sim) {
  if (last_frame_step_ != sim.step_count() || writer_.frames() == 0) write(sim);
  writer_.finish();
}

void FrameOutput::save_state(StateArchive& a) {
  // Frames are flushed as they are written (ParticleWriter::write_frame).
  a.put("output/frames", static_cast<std::int64_t>(scheduled_frames_));
  a.put("output/frames_last_step", static_cast<std::int64_t>(last_scheduled_step_));
  a.put("output/frames_next", next_);
}

namespace {
std::vector<std::string> series_columns(const Simulation& sim) {
  std::vector<std::string> columns = {"step", "time", "dt", "fluid_particles", "max_speed", "kinetic_energy",
                                      "pressure_iterations", "pressure_residual"};
  for (const auto& c : sim.probes().columns()) columns.push_back(c);
  return columns;
}
}  // namespace

TimeSeriesOutput::TimeSeriesOutput(const std::filesystem::path& path, const Simulation& sim, Real interval,
                                   const RestartSource* restart)
    : interval_(interval) {
  const std::vector<std::string> columns = series_columns(sim);
  row_.reserve(columns.size());
  if (restart) {
    const StateArchive& a = *restart->archive;
    resumed_ = csv_.resume(path, restart->dir, columns, static_cast<std::size_t>(a.integer("output/series_rows")));
    if (resumed_) {
      next_ = a.real("output/series_next");
      return;
    }
  }
  csv_.open(path, columns);
}

void TimeSeriesOutput::write_row(const Simulation& sim) {
  Real vmax = 0.0, ke = 0.0;
  sim.fluid_stats(vmax, ke);
  const bool first = sim.step_count() == 0;
  row_.clear();
  row_.insert(row_.end(), {static_cast<double>(sim.step_count()), sim.time(), first ? 0.0 : sim.last_dt(),
                           static_cast<double>(sim.fluid_count()), vmax, ke,
                           static_cast<double>(sim.last_iterations()), sim.last_residual()});
  const auto& values = sim.probes().latest();
  row_.insert(row_.end(), values.begin(), values.end());
  csv_.row(row_);
}

void TimeSeriesOutput::start(const Simulation& sim) {
  if (resumed_) return;
  write_row(sim);
  next_ = interval_;
  if (interval_ > 0.0)
    while (next_ <= sim.time() + 1e-12) next_ += interval_;
}

void TimeSeriesOutput::step(const Simulation& sim) {
  const Real t = sim.time();
  if (interval_ <= 0.0 || t >= next_ - 1e-12) {
    write_row(sim);
    if (interval_ > 0.0)
      while (next_ <= t + 1e-12) next_ += interval_;
  }
}

void TimeSeriesOutput::finish(const Simulation&) { csv_.finish(); }

void TimeSeriesOutput::save_state(StateArchive& a) {
  csv_.flush();
  a.put("output/series_rows", static_cast<std::int64_t>(csv_.rows()));
  a.put("output/series_next", next_);
}

CheckpointOutput::CheckpointOutput(std::filesystem::path path, double interval, std::vector<CheckpointedOutput*> outputs)
    : path_(std::move(path)), interval_(interval), outputs_(std::move(outputs)), last_(Clock::now()) {}

void CheckpointOutput::start(const Simulation&) { last_ = Clock::now(); }

void CheckpointOutput::step(const Simulation& sim) {
  if (interval_ > 0.0 && std::chrono::duration<double>(Clock::now() - last_).count() >= interval_) write(sim);
}

void CheckpointOutput::finish(const Simulation& sim) {
  // After a failed step only the particles are put back to the last good state (the method's
  // lists, the bodies and the probes have taken the failed step): the checkpoint before it stays.
  if (sim.result().status != "unstable") write(sim);
}

void CheckpointOutput::write(const Simulation& sim) {
  const auto t0 = Clock::now();
  StateArchive archive;
  for (CheckpointedOutput* o : outputs_) o->save_state(archive);
  sim.save_checkpoint(archive);
  write_checkpoint(path_, archive);
  ++written_;
  last_ = Clock::now();
  seconds_ += std::chrono::duration<double>(last_ - t0).count();
}

ProgressReport::ProgressReport(Real end_time) : tty_(isatty(STDOUT_FILENO) == 1), end_(end_time) {
  start_ = last_ = Clock::now();
}

void ProgressReport::start(const Simulation& sim) {
  start_ = last_ = window_start_ = Clock::now();
  window_time_ = sim.time();
  window_steps_ = sim.step_count();
  have_rates_ = false;
}
void ProgressReport::step(const Simulation& sim) { update(sim, false); }
void ProgressReport::finish(const Simulation& sim) {
  update(sim, true);
  if (dirty_) std::printf("\n");
  dirty_ = false;
}

void ProgressReport::update(const Simulation& sim, bool force) {
  const auto now = Clock::now();
  const double since = std::chrono::duration<double>(now - last_).count();
  if (!force && since < (tty_ ? 0.25 : 5.0)) return;
  last_ = now;
  const Real t = sim.time();
  const long steps = sim.step_count();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  // The rates of the last 10 s window (of the current one until a window is complete), so that
  // the time left follows a step that shrinks or grows.
  constexpr double kWindow = 10.0;
  const double span = std::chrono::duration<double>(now - window_start_).count();
  if ((span >= kWindow || !have_rates_) && span > 0 && steps > window_steps_) {
    step_rate_ = static_cast<double>(steps - window_steps_) / span;
    sim_rate_ = (t - window_time_) / span;
    if (span >= kWindow) {
      have_rates_ = true;
      window_start_ = now;
      window_time_ = t;
      window_steps_ = steps;
    }
  }
  const double eta = sim_rate_ > 0 ? (end_ - t) / sim_rate_ : 0.0;
  char line[160];
  std::snprintf(line, sizeof line, "t = %.4f / %.4f s  step %ld  %.3g steps/s  elapsed %.1f s  ETA %.0f s", t, end_,
                steps, step_rate_, elapsed, std::max(0.0, eta));
  if (tty_) {
    std::printf("\r%-100s", line);
  } else {
    std::printf("%s\n", line);
  }
  std::fflush(stdout);
  dirty_ = tty_;
}

AdaptiveThreads::AdaptiveThreads(int most, double period)
    : most_(std::max(1, most)), current_(std::max(1, most)), fewest_(std::max(1, most)), period_(period) {
  last_sample_ = last_account_ = std::chrono::steady_clock::now();
}

void AdaptiveThreads::start(const Simulation&) {
  double ignored = 0.0;
  share_.others_busy(ignored);  // the interval starts here
  omp_set_num_threads(current_);
  last_sample_ = last_account_ = std::chrono::steady_clock::now();
}

void AdaptiveThreads::account(std::chrono::steady_clock::time_point now) {
  const double dt = std::chrono::duration<double>(now - last_account_).count();
  thread_seconds_ += dt * current_;
  seconds_ += dt;
  last_account_ = now;
}

void AdaptiveThreads::step(const Simulation&) {
  const auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - last_sample_).count() < period_) return;
  last_sample_ = now;
  double others = 0.0;
  if (!share_.others_busy(others)) return;
  const int wanted = threads_for_free_cores(static_cast<double>(share_.cores()) - others, most_);
  if (wanted == current_) return;
  account(now);
  current_ = wanted;
  fewest_ = std::min(fewest_, current_);
  ++changes_;
  omp_set_num_threads(current_);
}

void AdaptiveThreads::finish(const Simulation&) { account(std::chrono::steady_clock::now()); }

StopOnSignal::StopOnSignal() {
  g_stop_signal = 0;
  previous_int_ = std::signal(SIGINT, on_stop_signal);
  previous_term_ = std::signal(SIGTERM, on_stop_signal);
}

StopOnSignal::~StopOnSignal() {
  std::signal(SIGINT, previous_int_);
  std::signal(SIGTERM, previous_term_);
}

void StopOnSignal::step(const Simulation& sim) {
  if (!g_stop_signal) return;
  sim.request_stop(std::string("stopped by ") + (g_stop_signal == SIGINT ? "SIGINT" : "SIGTERM") +
                   " at t = " + std::to_string(sim.time()) + " s");
}

}  // namespace ringflow
