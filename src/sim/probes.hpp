#pragma once
// The probes' record over a run and the statistics of their series. The probes themselves (what
// each type measures, its columns) are in model/probes.hpp.
#include <cstdint>
#include <string>
#include <vector>

#include "core/state_archive.hpp"
#include "core/types.hpp"
#include "model/probes.hpp"

namespace ringflow {

// Pressure statistics of a probe's time series from `settle_time` on, normalised by rho g H
// (H the height of the fluid column): the noise is the RMS of the pressure about its centred
// moving average over `noise_window`; the mean error (with an expected value) is
// (mean - expected) / (rho g H).
struct PressureStatistics {
  Real mean = 0.0, noise = 0.0, mean_error = 0.0;
  std::size_t samples = 0;
};
PressureStatistics pressure_statistics(const std::vector<Real>& time, const std::vector<Real>& pressure,
                                       Real settle_time, Real window, Real scale, Real expected);

// The probe values by column name: the latest value of every column, and the history (one value
// per step) of the columns whose statistics need it (surge fronts, pressures), with its times.
class ProbeRecorder {
 public:
  // `expected_samples` reserves the histories (no allocation in the time loop up to that many).
  void define(std::vector<std::string> columns, std::vector<std::uint8_t> keep_history, std::size_t expected_samples = 0);
  const std::vector<std::string>& columns() const { return columns_; }
  bool has(const std::string& column) const { return index_of(column) >= 0; }
  // One value per column, in column order.
  void record(Real time, const std::vector<double>& values);
  const std::vector<double>& latest() const { return latest_; }
  double latest(const std::string& column) const;  // throws std::out_of_range for an unknown column
  const std::vector<Real>& times() const { return times_; }
  // The history of a column kept with keep_history; throws std::out_of_range otherwise.
  const std::vector<Real>& history(const std::string& column) const;
  // The record so far (a checkpoint); restore_state() after define() with the same columns.
  void save_state(StateArchive& archive) const;
  void restore_state(const StateArchive& archive);

 private:
  int index_of(const std::string& column) const;
  std::vector<std::string> columns_;
  std::vector<int> history_slot_;  // per column: its slot in history_, -1 when not kept
  std::vector<double> latest_;
  std::vector<Real> times_;
  std::vector<std::vector<Real>> history_;
};

}  // namespace ringflow
