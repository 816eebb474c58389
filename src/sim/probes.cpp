#include "sim/probes.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>

namespace ringflow {

Real SurgeFrontProbe::evaluate(const ParticleSet& ps, std::vector<Real>& scratch) const {
  scratch.clear();
  const Real band = 3.0 * spacing;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (!is_fluid(ps.kind[i])) continue;
    if (ps.y[i] - floor > band) continue;
    scratch.push_back(direction * (ps.x[i] - wall));
  }
  if (scratch.empty()) return 0.0;
  // The four farthest, in decreasing order.
  const std::size_t k = std::min<std::size_t>(4, scratch.size());
  std::partial_sort(scratch.begin(), scratch.begin() + static_cast<std::ptrdiff_t>(k), scratch.end(), std::greater<>());
  std::size_t lead = 0;
  while (lead < 2 && lead + 1 < k && scratch[lead] - scratch[lead + 1] > 2.0 * spacing) ++lead;
  return scratch[lead] + 0.5 * spacing;
}

Real PressureProbe::evaluate(const ParticleSet& ps) const {
  Real sum_w = 0.0, sum_wp = 0.0;
  const std::size_t n = ps.size();
#pragma omp parallel for reduction(+ : sum_w, sum_wp) schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    if (is_dummy(ps.kind[i])) continue;
    const Real dx = ps.x[i] - position[0], dy = ps.y[i] - position[1], dz = ps.z[i] - position[2];
    const Real r = std::sqrt(dx * dx + dy * dy + dz * dz);
    if (r >= radius) continue;
    const Real w = kernels::evaluate(weight, r, radius);
    sum_w += w;
    sum_wp += w * ps.p[i];
  }
  return sum_w > 0.0 ? sum_wp / sum_w : 0.0;
}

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

std::vector<std::string> BodyLoadProbe::columns() const {
  const std::string& nm = body;
  std::vector<std::string> c = {"force_x:" + nm, "force_y:" + nm};
  if (dimension == 3) c.insert(c.end(), {"force_z:" + nm, "torque_x:" + nm, "torque_y:" + nm});
  c.insert(c.end(), {"torque_z:" + nm, "power:" + nm, "omega:" + nm, "angle:" + nm});
  return c;
}

void BodyLoadProbe::evaluate(const BodyLoad& l, const BodyState& st, std::vector<double>& out) const {
  out.insert(out.end(), {l.force[0], l.force[1]});
  if (dimension == 3) out.insert(out.end(), {l.force[2], l.torque[0], l.torque[1]});
  const Vec3& w = st.angular_velocity;
  const Real power = -(l.torque[0] * w[0] + l.torque[1] * w[1] + l.torque[2] * w[2]);  // the shaft's
  const Real omega_along = axis[0] * w[0] + axis[1] * w[1] + axis[2] * w[2];
  out.insert(out.end(), {l.torque[2], power, omega_along, st.angle});
}

std::vector<std::string> ProbeSet::columns() const {
  std::vector<std::string> c;
  for (const auto& p : surge_fronts) c.push_back(p.column);
  for (const auto& p : pressures) c.push_back(p.column);
  for (const auto& p : body_loads)
    for (const auto& name : p.columns()) c.push_back(name);
  return c;
}

std::vector<std::uint8_t> ProbeSet::keeps_history() const {
  std::vector<std::uint8_t> keep(surge_fronts.size() + pressures.size(), 1);
  for (const auto& p : body_loads) keep.resize(keep.size() + p.columns().size(), 0);
  return keep;
}

void ProbeSet::evaluate(const ParticleSet& ps, const std::vector<BodyLoad>& loads, const std::vector<BodyState>& states,
                        std::vector<double>& out) {
  for (const auto& p : surge_fronts) out.push_back(p.evaluate(ps, scratch));
  for (const auto& p : pressures) out.push_back(p.evaluate(ps));
  for (const auto& p : body_loads) p.evaluate(loads[p.index], states[p.index], out);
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

ProbeSet make_probes(const Scene& scene, const Vec3& fluid_min, const Vec3& fluid_max) {
  ProbeSet set;
  const Real l0 = scene.simulation.spacing;
  std::size_t fronts = 0;
  for (const auto& p : scene.probes) fronts += p.type == ProbeType::SurgeFront;
  for (const auto& p : scene.probes) {
    if (p.type == ProbeType::SurgeFront) {
      SurgeFrontProbe s;
      // A single unnamed surge-front probe gives the plain column name of docs/output.md.
      const bool plain = fronts == 1 && p.name == "surge_front0";
      s.column = plain ? "surge_front" : "surge_front:" + p.name;
      s.direction = p.direction;
      s.wall = p.wall.value_or(p.direction > 0 ? fluid_min[0] : fluid_max[0]);
      s.floor = p.floor.value_or(fluid_min[1]);
      s.spacing = l0;
      s.column_width = p.column_width.value_or(fluid_max[0] - fluid_min[0]);
      s.reference = p.reference;
      set.surge_fronts.push_back(s);
    } else if (p.type == ProbeType::BodyLoad) {
      BodyLoadProbe q;
      q.body = p.body;
      while (scene.bodies[q.index].name != p.body) ++q.index;  // the parser checked that it exists
      q.axis = scene.bodies[q.index].motion.axis;
      q.dimension = scene.simulation.dimension;
      set.body_loads.push_back(q);
    } else if (p.type == ProbeType::Pressure) {
      PressureProbe q;
      q.name = p.name;
      q.column = "pressure:" + p.name;
      q.hydrostatic = p.hydrostatic;
      q.settle_time = p.settle_time.value_or(0.5 * scene.simulation.end_time);
      q.noise_window = p.noise_window;
      q.position = p.position;
      q.radius = p.radius.value_or(scene.mps.radius_density * l0);
      q.weight = kernels::make_mps_weight(scene.mps.kernel, 0.01 * l0);
      set.pressures.push_back(q);
    }
  }
  return set;
}

}  // namespace ringflow
