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
#include "sim/core_share.hpp"
#include "sim/simulation.hpp"

namespace ringflow {

// An output file that a checkpoint records: what is written so far is flushed to disk and its
// schedule saved, so that a restart continues the file where the checkpoint's state is.
class CheckpointedOutput {
 public:
  virtual ~CheckpointedOutput() = default;
  virtual void save_state(StateArchive& archive) = 0;
};

// Where a restarted run finds its earlier outputs and the checkpoint's state.
struct RestartSource {
  std::filesystem::path dir;
  const StateArchive* archive = nullptr;
};

// particles.h5 + particles.xdmf: the first frame, one every output_interval, and the last.
// Restarted, it continues the earlier run's file after its last scheduled frame (a last frame
// written at an interruption is not one: the restarted run's frames are an uninterrupted run's).
class FrameOutput final : public Observer, public CheckpointedOutput {
 public:
  FrameOutput(const std::filesystem::path& out_dir, const FileAttributes& attributes, Real interval,
              const RestartSource* restart = nullptr);
  void start(const Simulation& sim) override;
  void step(const Simulation& sim) override;
  void finish(const Simulation& sim) override;
  void save_state(StateArchive& archive) override;
  std::size_t frames() const { return writer_.frames(); }
  double seconds() const { return seconds_; }  // spent writing
  bool resumed() const { return resumed_; }

 private:
  void write(const Simulation& sim);
  ParticleWriter writer_;
  Real interval_, next_;
  long last_frame_step_ = -1;
  std::size_t scheduled_frames_ = 0;  // the first frame and those of the schedule
  long last_scheduled_step_ = -1;
  bool resumed_ = false;
  double seconds_ = 0.0;
};

// timeseries.csv: the run's columns then the probe columns, every step or every `interval`.
class TimeSeriesOutput final : public Observer, public CheckpointedOutput {
 public:
  TimeSeriesOutput(const std::filesystem::path& path, const Simulation& sim, Real interval,
                   const RestartSource* restart = nullptr);
  void start(const Simulation& sim) override;
  void step(const Simulation& sim) override;
  void finish(const Simulation& sim) override;
  void save_state(StateArchive& archive) override;
  bool resumed() const { return resumed_; }

 private:
  void write_row(const Simulation& sim);
  CsvWriter csv_;
  std::vector<double> row_;
  Real interval_, next_ = 0.0;
  bool resumed_ = false;
};

// checkpoint.h5 (io/checkpoint_file.hpp): every `interval` seconds of wall-clock time (0: never
// during the run) and at the run's end when it completed or was interrupted (after a failed step
// the last checkpoint before it stays); the outputs are flushed first, so the checkpoint never
// claims more than is on disk.
class CheckpointOutput final : public Observer {
 public:
  CheckpointOutput(std::filesystem::path path, double interval, std::vector<CheckpointedOutput*> outputs);
  void start(const Simulation& sim) override;
  void step(const Simulation& sim) override;
  void finish(const Simulation& sim) override;
  std::size_t written() const { return written_; }
  double seconds() const { return seconds_; }

 private:
  void write(const Simulation& sim);
  using Clock = std::chrono::steady_clock;
  std::filesystem::path path_;
  double interval_;
  std::vector<CheckpointedOutput*> outputs_;
  Clock::time_point last_;
  std::size_t written_ = 0;
  double seconds_ = 0.0;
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
  // Rates over a recent window of wall time, not since the start: the step of a spinning-up
  // pump shrinks thirtyfold, and a restarted run begins with the steps of the run it continues.
  Clock::time_point window_start_;
  Real window_time_ = 0.0;
  long window_steps_ = 0;
  bool have_rates_ = false;
  double step_rate_ = 0.0;  // steps per wall second
  double sim_rate_ = 0.0;   // simulated seconds per wall second
};

// A run without --threads: every `period` seconds of wall time, the OpenMP team is sized to the
// cores that other work leaves free (sim/core_share.hpp), between 1 and `most`. Between steps
// only, so that each step runs with one team throughout. (A fixed --threads is kept as given: the
// sums of a parallel reduction depend on the team, and a run is bit-reproducible only at a fixed
// thread count.)
class AdaptiveThreads final : public Observer {
 public:
  AdaptiveThreads(int most, double period = 0.5);
  void start(const Simulation& sim) override;
  void step(const Simulation& sim) override;
  void finish(const Simulation& sim) override;
  int most() const { return most_; }
  long changes() const { return changes_; }
  int fewest() const { return fewest_; }
  double mean_threads() const { return seconds_ > 0.0 ? thread_seconds_ / seconds_ : static_cast<double>(current_); }

 private:
  void account(std::chrono::steady_clock::time_point now);
  CoreShare share_;
  int most_, current_, fewest_;
  double period_;
  long changes_ = 0;
  double thread_seconds_ = 0.0, seconds_ = 0.0;
  std::chrono::steady_clock::time_point last_sample_, last_account_;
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
