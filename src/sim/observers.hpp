#pragma once
// The observers of `ringflow run`: particle frames (HDF5 + XDMF), the time series (CSV), the
// progress line and the stop signals. Each sees the run through Simulation's const face.
#include <chrono>
#include <csignal>
#include <filesystem>
#include <string>
#include <vector>

#include "io/hdf5_writer.hpp"
#include "io/text_output.hpp"
#include "sim/simulation.hpp"

namespace ringflow {

// particles.h5 + particles.xdmf: the first frame, one every output_interval, and the last.
class FrameOutput final : public Observer {
 public:
  FrameOutput(const std::filesystem::path& out_dir, const FileAttributes& attributes, Real interval);
  void start(const Simulation& sim) override;
  void step(const Simulation& sim) override;
  void finish(const Simulation& sim) override;
  std::size_t frames() const { return writer_.frames(); }
  double seconds() const { return seconds_; }  // spent writing

 private:
  void write(const Simulation& sim);
  ParticleWriter writer_;
  Real interval_, next_;
  long last_frame_step_ = -1;
  double seconds_ = 0.0;
};

// timeseries.csv: the run's columns then the probe columns, every step or every `interval`.
class TimeSeriesOutput final : public Observer {
 public:
  TimeSeriesOutput(const std::filesystem::path& path, const Simulation& sim, Real interval);
  void start(const Simulation& sim) override;
  void step(const Simulation& sim) override;
  void finish(const Simulation& sim) override;

 private:
  void write_row(const Simulation& sim);
  CsvWriter csv_;
  std::vector<double> row_;
  Real interval_, next_ = 0.0;
};

// A progress line on stdout: every 0.25 s on a terminal, every 5 s otherwise.
class ProgressReport final : public Observer {
 public:
  explicit ProgressReport(Real end_time);
  void start(const Simulation& sim) override;
  void step(const Simulation& sim) override;
  void finish(const Simulation& sim) override;

 private:
  void update(const Simulation& sim, bool force);
  using Clock = std::chrono::steady_clock;
  bool tty_;
  Real end_;
  bool dirty_ = false;
  Clock::time_point start_, last_;
};

// SIGINT / SIGTERM end the run after the current step (status "interrupted"); the handlers are
// installed for the observer's lifetime.
class StopOnSignal final : public Observer {
 public:
  StopOnSignal();
  ~StopOnSignal() override;
  void step(const Simulation& sim) override;
  StopOnSignal(const StopOnSignal&) = delete;
  StopOnSignal& operator=(const StopOnSignal&) = delete;

 private:
  using Handler = void (*)(int);
  Handler previous_int_, previous_term_;
};

}  // namespace ringflow
