// The water_ring probe (model/probes.hpp: WaterRingProbe; definitions in docs/pump.md).
#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/particles.hpp"
#include "model/probes.hpp"

namespace ringflow {

namespace {
constexpr Real kTwoPi = 2.0 * std::numbers::pi;
Real wrap(Real a) {  // into [0, 2 pi)
  a = std::fmod(a, kTwoPi);
  return a < 0.0 ? a + kTwoPi : a;
}
}  // namespace

std::vector<std::string> WaterRingProbe::columns() const {
  std::vector<std::string> c{"ring_fraction:" + name, "ring_inner_radius:" + name, "ring_offset:" + name};
  if (has_impeller) c.insert(c.end(), {"cell_volume_min:" + name, "cell_volume_max:" + name});
  return c;
}

void WaterRingProbe::reserve() {
  const auto b = static_cast<std::size_t>(bins);
  bin_water_.assign(b, 0.0);
  sum_radius_.assign(b, 0.0);
  sum_immersion_.assign(b, 0.0);
  sum_cell_.assign(b, 0.0);
  n_immersion_.assign(b, 0);
  n_cell_.assign(b, 0);
  cell_water_.assign(has_impeller ? static_cast<std::size_t>(pump.blades) : 0u, 0.0);
  turn_table_.clear();
  if (has_impeller && pump.blade_angle != 0.0)  // blade_turn integrates; the table keeps it out of the step
    for (int k = 0; k <= 256; ++k)
      turn_table_.push_back(blade_turn(pump, pump.hub_radius + (pump.impeller_radius - pump.hub_radius) * k / 256.0));
}

Real WaterRingProbe::turn_at(Real r) const {
  if (turn_table_.empty()) return 0.0;
  const Real u = std::clamp((r - pump.hub_radius) / (pump.impeller_radius - pump.hub_radius), Real(0), Real(1)) * 256.0;
  const auto k = std::min<std::size_t>(255, static_cast<std::size_t>(u));
  const Real f = u - static_cast<Real>(k);
  return (1.0 - f) * turn_table_[k] + f * turn_table_[k + 1];
}

void WaterRingProbe::evaluate(const ParticleSet& ps, Real t, const std::vector<BodyLoad>& loads,
                              const std::vector<BodyState>& states, std::vector<double>& out) {
  if (bin_water_.size() != static_cast<std::size_t>(bins)) reserve();
  const Real l0 = spacing;
  const Real cell = dimension == 3 ? l0 * l0 * l0 : l0 * l0;
  const Real area = cell / (dimension == 3 ? cavity_length : 1.0);  // cross-section share of a particle
  const Real R = casing_radius;
  const Real dtheta = kTwoPi / bins;
  std::fill(bin_water_.begin(), bin_water_.end(), 0.0);
  std::fill(cell_water_.begin(), cell_water_.end(), 0.0);
  // The impeller's frame: its centre and angle now.
  const BodyState* body = has_impeller ? &states[body_index] : nullptr;
  const Real pitch = has_impeller ? kTwoPi / pump.blades : 1.0;
  std::size_t fluid = 0;
  const std::size_t n = ps.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (!is_fluid(ps.kind[i])) continue;
    ++fluid;
    const Real dx = ps.x[i] - center[0], dy = ps.y[i] - center[1];
    const auto b = std::min<std::size_t>(static_cast<std::size_t>(wrap(std::atan2(dy, dx)) / dtheta), bin_water_.size() - 1);
    bin_water_[b] += area;
    if (body) {
      if (dimension == 3 && std::abs(ps.z[i] - body->center[2]) >= 0.5 * pump.length) continue;
      const Vec3 q = body->to_reference({ps.x[i], ps.y[i], ps.z[i]});
      const Real qx = q[0] - body->reference_center[0], qy = q[1] - body->reference_center[1];
      const Real r = std::hypot(qx, qy);
      if (r <= pump.hub_radius || r >= pump.impeller_radius) continue;
      const auto k = std::min<std::size_t>(static_cast<std::size_t>(wrap(std::atan2(qy, qx) - turn_at(r)) / pitch),
                                           cell_water_.size() - 1);
      cell_water_[k] += cell;
    }
  }
  // Ring fraction against the uniform ring of the same water.
  const Real water = static_cast<Real>(fluid) * area;
  const Real r_uniform = std::sqrt(std::max<Real>(0.0, R * R - water / std::numbers::pi));
  const Real r_band = r_uniform - 0.5 * l0;
  std::size_t in_band = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!is_fluid(ps.kind[i])) continue;
    const Real dx = ps.x[i] - center[0], dy = ps.y[i] - center[1];
    in_band += dx * dx + dy * dy >= r_band * r_band;
  }
  const Real fraction = fluid ? static_cast<Real>(in_band) / static_cast<Real>(fluid) : 0.0;
  // Inner radius per bin (a full sector against the casing holding the bin's water), its mean and
  // the fitted circle's offset (first Fourier harmonic of r(theta)).
  Real mean = 0.0, ax = 0.0, ay = 0.0;
  const bool averaging = t >= average_from - 1e-12;
  for (std::size_t b = 0; b < bin_water_.size(); ++b) {
    const Real r = std::sqrt(std::max<Real>(0.0, R * R - 2.0 * bin_water_[b] / dtheta));
    bin_water_[b] = r;  // from here on: the bin's inner radius
    const Real th = (static_cast<Real>(b) + 0.5) * dtheta;
    mean += r;
    ax += r * std::cos(th);
    ay += r * std::sin(th);
    if (averaging) sum_radius_[b] += r;
  }
  mean /= bins;
  ax *= 2.0 / bins;
  ay *= 2.0 / bins;
  const Real offset = std::hypot(ax, ay);
  out.insert(out.end(), {fraction, mean, offset});
  if (formed_time_ < 0.0 && fraction >= formed_fraction) formed_time_ = t;

  if (body) {
    const Real free = cell_free;
    Real vmin = free, vmax = -free;
    for (std::size_t k = 0; k < cell_water_.size(); ++k) {
      const Real gas = free - cell_water_[k];
      vmin = std::min(vmin, gas);
      vmax = std::max(vmax, gas);
    }
    out.insert(out.end(), {vmin, vmax});
    if (averaging) {
      // Blade tips and cells by their angle about the casing axis now.
      const Real tip_turn = turn_at(pump.impeller_radius);
      const Real mid_r = 0.5 * (pump.hub_radius + pump.impeller_radius);
      const Real mid_turn = turn_at(mid_r);
      for (int k = 0; k < pump.blades; ++k) {
        const Real a_tip = k * pitch + tip_turn, a_mid = (k + 0.5) * pitch + mid_turn;
        const Vec3 tip = body->place({body->reference_center[0] + pump.impeller_radius * std::cos(a_tip),
                                      body->reference_center[1] + pump.impeller_radius * std::sin(a_tip), body->reference_center[2]});
        const Vec3 mid = body->place({body->reference_center[0] + mid_r * std::cos(a_mid),
                                      body->reference_center[1] + mid_r * std::sin(a_mid), body->reference_center[2]});
        const Real tx = tip[0] - center[0], ty = tip[1] - center[1];
        const auto bt = std::min<std::size_t>(static_cast<std::size_t>(wrap(std::atan2(ty, tx)) / dtheta), bin_water_.size() - 1);
        sum_immersion_[bt] += std::hypot(tx, ty) - bin_water_[bt];
        ++n_immersion_[bt];
        const auto bc = std::min<std::size_t>(
            static_cast<std::size_t>(wrap(std::atan2(mid[1] - center[1], mid[0] - center[0])) / dtheta), bin_water_.size() - 1);
        sum_cell_[bc] += free - cell_water_[static_cast<std::size_t>(k)];
        ++n_cell_[bc];
      }
      const BodyLoad& load = loads[body_index];
      const Vec3& w = body->angular_velocity;
      sum_torque_ += load.torque[2];
      sum_power_ += -(load.torque[0] * w[0] + load.torque[1] * w[1] + load.torque[2] * w[2]);
    }
  }
  if (averaging) {
    sum_fraction_ += fraction;
    sum_inner_ += mean;
    sum_offset_x_ += ax;
    sum_offset_y_ += ay;
    ++samples_;
  }
  last_uniform_ = r_uniform;
  last_water_ = water * (dimension == 3 ? cavity_length : 1.0);
}

WaterRingProbe::Summary WaterRingProbe::summary() const {
  Summary s;
  s.formed_time = formed_time_;
  s.samples = samples_;
  s.uniform_radius = last_uniform_;
  s.water = last_water_;
  const Real dtheta = kTwoPi / bins;
  if (samples_ == 0) return s;
  const Real m = static_cast<Real>(samples_);
  s.ring_fraction = sum_fraction_ / m;
  s.inner_radius = sum_inner_ / m;
  s.offset = std::hypot(sum_offset_x_ / m, sum_offset_y_ / m);
  s.offset_angle = std::atan2(sum_offset_y_, sum_offset_x_) * 180.0 / std::numbers::pi;
  s.torque = sum_torque_ / m;
  s.power = sum_power_ / m;
  Real lo = 1e300, hi = -1e300;
  for (std::size_t b = 0; b < sum_radius_.size(); ++b) {
    s.bin_angle.push_back((static_cast<Real>(b) + 0.5) * dtheta * 180.0 / std::numbers::pi);
    s.inner_radius_by_angle.push_back(sum_radius_[b] / m);
    if (has_impeller) {
      s.tip_immersion_by_angle.push_back(n_immersion_[b] ? sum_immersion_[b] / static_cast<Real>(n_immersion_[b]) : std::nan(""));
      const Real v = n_cell_[b] ? sum_cell_[b] / static_cast<Real>(n_cell_[b]) : std::nan("");
      s.cell_volume_by_angle.push_back(v);
      if (n_cell_[b] && v < lo) {
        lo = v;
        s.cell_min_angle = s.bin_angle.back();
      }
      if (n_cell_[b] && v > hi) {
        hi = v;
        s.cell_max_angle = s.bin_angle.back();
      }
    }
  }
  if (has_impeller && lo <= hi) {
    s.cell_min = lo;
    s.cell_max = hi;
  }
  return s;
}

}  // namespace ringflow
