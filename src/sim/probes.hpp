#pragma once
// Probes: each adds a column to timeseries.csv (docs/scene-format.md: probes).
#include <string>
#include <vector>

#include "core/bodies.hpp"
#include "core/particles.hpp"
#include "model/scene.hpp"
#include "kernels/registry.hpp"

namespace ringflow {

// Leading edge of the fluid on the floor: the farthest fluid particle (from `wall`, along
// `direction`) within 3 l0 of the floor, ignoring up to two detached particles (a particle more
// than 2 l0 ahead of the next one), plus l0/2 for the particle's own extent, so Z = 1 at t = 0.
struct SurgeFrontProbe {
  std::string column;
  Real wall = 0.0, floor = 0.0, spacing = 0.0, column_width = 0.0;
  int direction = 1;
  std::string reference;  // absolute path, or empty
  Real evaluate(const ParticleSet& ps, std::vector<Real>& scratch) const;
};

// Kernel-weighted mean pressure of the fluid and wall particles within `radius` of `position`
// (0 when none).
struct PressureProbe {
  std::string name, column;
  Vec3 position{};
  Real radius = 0.0;
  kernels::MpsWeight weight;
  bool hydrostatic = false;
  Real settle_time = 0.0, noise_window = 0.05;
  Real evaluate(const ParticleSet& ps) const;
};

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

// The fluid's load on a body (columns force_x:<body>, force_y (, force_z, torque_x, torque_y in
// 3D), torque_z, power, omega along the motion's axis, angle).
struct BodyLoadProbe {
  std::string body;
  std::size_t index = 0;  // in the scene's [[body]] order
  Vec3 axis{0.0, 0.0, 1.0};
  int dimension = 2;
  std::vector<std::string> columns() const;
  void evaluate(const BodyLoad& load, const BodyState& state, std::vector<double>& out) const;
};

struct ProbeSet {
  std::vector<SurgeFrontProbe> surge_fronts;
  std::vector<PressureProbe> pressures;
  std::vector<BodyLoadProbe> body_loads;
  // The columns in order, and which of them keep a history (the surge fronts and pressures: their
  // validation reads it).
  std::vector<std::string> columns() const;
  std::vector<std::uint8_t> keeps_history() const;
  // Appends one value per column; loads and states: one per body (empty without bodies).
  void evaluate(const ParticleSet& ps, const std::vector<BodyLoad>& loads, const std::vector<BodyState>& states,
                std::vector<double>& out);
  std::vector<Real> scratch;
};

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

 private:
  int index_of(const std::string& column) const;
  std::vector<std::string> columns_;
  std::vector<int> history_slot_;  // per column: its slot in history_, -1 when not kept
  std::vector<double> latest_;
  std::vector<Real> times_;
  std::vector<std::vector<Real>> history_;
};

// Builds the probes of a scene; `fluid_min`/`fluid_max` give the defaults (wall, floor, L).
ProbeSet make_probes(const Scene& scene, const Vec3& fluid_min, const Vec3& fluid_max);

}  // namespace ringflow
