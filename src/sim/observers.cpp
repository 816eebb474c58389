#include "sim/observers.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace ringflow {

namespace {
volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void on_stop_signal(int sig) { g_stop_signal = sig; }
}  // namespace

FrameOutput::FrameOutput(const std::filesystem::path& out_dir, const FileAttributes& attributes, Real interval)
    : interval_(interval), next_(interval) {
  writer_.open(out_dir, "particles", attributes);
}

void FrameOutput::write(const Simulation& sim) {
  const auto t0 = std::chrono::steady_clock::now();
  writer_.write_frame(sim.particles(), sim.time(), sim.step_count());
  last_frame_step_ = sim.step_count();
  seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void FrameOutput::start(const Simulation& sim) { write(sim); }

void FrameOutput::step(const Simulation& sim) {
  const Real t = sim.time();
  if (interval_ > 0.0 && t >= next_ - 1e-9 * interval_) {
    write(sim);
    while (next_ <= t + 1e-9 * interval_) next_ += interval_;
  }
}

void FrameOutput::finish(const Simulation& sim) {
  if (last_frame_step_ != sim.step_count() || writer_.frames() == 0) write(sim);
  writer_.finish();
}

TimeSeriesOutput::TimeSeriesOutput(const std::filesystem::path& path, const Simulation& sim, Real interval)
    : interval_(interval) {
  std::vector<std::string> columns = {"step", "time", "dt", "fluid_particles", "max_speed", "kinetic_energy",
                                      "pressure_iterations", "pressure_residual"};
  for (const auto& c : sim.probes().columns()) columns.push_back(c);
  row_.reserve(columns.size());
  csv_.open(path, columns);
}

void TimeSeriesOutput::write_row(const Simulation& sim) {
  Real vmax = 0.0, ke = 0.0;
  sim.fluid_stats(vmax, ke);
  const bool first = sim.step_count() == 0;
  row_.clear();
  row_.insert(row_.end(), {static_cast<double>(sim.step_count()), sim.time(), first ? 0.0 : sim.last_dt(),
                           static_cast<double>(sim.particles().count(ParticleKind::Fluid)), vmax, ke,
                           static_cast<double>(sim.last_iterations()), sim.last_residual()});
  const auto& values = sim.probes().latest();
  row_.insert(row_.end(), values.begin(), values.end());
  csv_.row(row_);
}

void TimeSeriesOutput::start(const Simulation& sim) {
  write_row(sim);
  next_ = interval_;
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

ProgressReport::ProgressReport(Real end_time) : tty_(isatty(STDOUT_FILENO) == 1), end_(end_time) {
  start_ = last_ = Clock::now();
}

void ProgressReport::start(const Simulation&) { start_ = last_ = Clock::now(); }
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
