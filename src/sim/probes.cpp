#include "sim/probes.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>

namespace ringflow {

PressureStatistics pressure_statistics(const std::vector<Real>& time, const std::vector<Real>& pressure,
                                       Real settle_time, Real window, Real scale, Real expected) {
  PressureStatistics st;
  const std::size_t n = time.size();
  std::size_t first = 0;
  while (first < n && time[first] < settle_time) ++first;
  if (first >= n || !(scale > 0.0)) return st;
  // Prefix sums for the moving average over [t - w/2, t + w/2].
  std::vector<Real> prefix(n + 1, 0.0);
  for (std::size_t k = 0; k < n; ++k) prefix[k + 1] = prefix[k] + pressure[k];
  Real sum = 0.0, sum_dev2 = 0.0;
  std::size_t lo = 0, hi = 0;
  for (std::size_t k = first; k < n; ++k) {
    while (time[lo] < time[k] - 0.5 * window) ++lo;
    while (hi < n && time[hi] <= time[k] + 0.5 * window) ++hi;
    const Real average = (prefix[hi] - prefix[lo]) / static_cast<Real>(hi - lo);
    sum += pressure[k];
    sum_dev2 += (pressure[k] - average) * (pressure[k] - average);
  }
  st.samples = n - first;
  st.mean = sum / static_cast<Real>(st.samples);
  st.noise = std::sqrt(sum_dev2 / static_cast<Real>(st.samples)) / scale;
  st.mean_error = (st.mean - expected) / scale;
  return st;
}

void ProbeRecorder::define(std::vector<std::string> columns, std::vector<std::uint8_t> keep_history,
                           std::size_t expected_samples) {
  columns_ = std::move(columns);
  history_slot_.assign(columns_.size(), -1);
  history_.clear();
  for (std::size_t k = 0; k < columns_.size(); ++k)
    if (k < keep_history.size() && keep_history[k]) {
      history_slot_[k] = static_cast<int>(history_.size());
      history_.emplace_back();
    }
  latest_.assign(columns_.size(), 0.0);
  times_.clear();
  if (!history_.empty()) times_.reserve(expected_samples);
  for (auto& h : history_) h.reserve(expected_samples);
}

void ProbeRecorder::record(Real time, const std::vector<double>& values) {
  latest_ = values;
  if (history_.empty()) return;
  times_.push_back(time);
  for (std::size_t k = 0; k < columns_.size(); ++k)
    if (history_slot_[k] >= 0) history_[static_cast<std::size_t>(history_slot_[k])].push_back(values[k]);
}

int ProbeRecorder::index_of(const std::string& column) const {
  for (std::size_t k = 0; k < columns_.size(); ++k)
    if (columns_[k] == column) return static_cast<int>(k);
  return -1;
}

double ProbeRecorder::latest(const std::string& column) const {
  const int k = index_of(column);
  if (k < 0) throw std::out_of_range("no probe column \"" + column + "\"");
  return latest_[static_cast<std::size_t>(k)];
}

const std::vector<Real>& ProbeRecorder::history(const std::string& column) const {
  const int k = index_of(column);
  if (k < 0) throw std::out_of_range("no probe column \"" + column + "\"");
  if (history_slot_[static_cast<std::size_t>(k)] < 0)
    throw std::out_of_range("probe column \"" + column + "\" keeps no history");
  return history_[static_cast<std::size_t>(history_slot_[static_cast<std::size_t>(k)])];
}

void ProbeRecorder::save_state(StateArchive& archive) const {
  std::string names;
  for (const auto& c : columns_) names += c + "\n";
  archive.put("record/columns", names);
  archive.put("record/latest", latest_);
  archive.put("record/times", times_);
  for (std::size_t k = 0; k < history_.size(); ++k) archive.put("record/history_" + std::to_string(k), history_[k]);
}

void ProbeRecorder::restore_state(const StateArchive& archive) {
  std::string names;
  for (const auto& c : columns_) names += c + "\n";
  if (archive.text("record/columns") != names)
    throw CheckpointError("the checkpoint's probe columns differ from the scene's");
  latest_ = archive.array<double>("record/latest", columns_.size());
  // Assigned into the reserved buffers: the record keeps its capacity for the rest of the run.
  const auto& times = archive.array<Real>("record/times");
  times_.assign(times.begin(), times.end());
  for (std::size_t k = 0; k < history_.size(); ++k) {
    const auto& h = archive.array<Real>("record/history_" + std::to_string(k), times.size());
    history_[k].assign(h.begin(), h.end());
  }
}

}  // namespace ringflow
