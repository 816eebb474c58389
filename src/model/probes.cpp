#include "model/probes.hpp"

#include "core/state_archive.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <functional>
#include <limits>

#include "kernels/sph_kernels.hpp"
#include "model/keys.hpp"
#include "model/scene.hpp"

namespace ringflow {

SurgeFrontProbe::Fronts SurgeFrontProbe::evaluate(const ParticleSet& ps) const {
  // The four farthest within the band, in decreasing order (enough for both definitions), kept
  // as the scan goes: one pass, no list of the band and no sort (a probe read every step).
  const Real band = 3.0 * spacing;
  Real top[4];
  std::size_t k = 0;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (!is_fluid(ps.kind[i])) continue;
    if (ps.y[i] - floor > band) continue;
    const Real d = direction * (ps.x[i] - wall);
    if (k == 4 && !(d > top[3])) continue;
    std::size_t at = k < 4 ? k++ : 3;  // the slot it takes, then moved up past the smaller ones
    while (at > 0 && top[at - 1] < d) {
      top[at] = top[at - 1];
      --at;
    }
    top[at] = d;
  }
  if (k == 0) return {};
  std::size_t lead = 0;
  while (lead < 2 && lead + 1 < k && top[lead] - top[lead + 1] > 2.0 * spacing) ++lead;
  return {top[lead] + 0.5 * spacing, top[std::min<std::size_t>(2, k - 1)]};
}

Real PressureProbe::evaluate(const ParticleSet& ps) const {
  Real sum_w = 0.0, sum_wp = 0.0;
  const std::size_t n = ps.size();
  // Most particles lie far outside the radius: the square root only for those that may not (the
  // margin keeps the test on r itself, as before, for the ones at the edge).
  const Real reach2 = radius * radius * (1.0 + 1e-9);
  // About a nanosecond a particle: a parallel region (a few microseconds, every step) pays only
  // for large sets; below, one thread sums in index order, whatever the team.
  constexpr std::size_t kParallelFrom = 16384;
#pragma omp parallel for reduction(+ : sum_w, sum_wp) schedule(static) if (n >= kParallelFrom)
  for (std::size_t i = 0; i < n; ++i) {
    if (fluid_only ? !is_fluid(ps.kind[i]) : is_dummy(ps.kind[i])) continue;
    const Real dx = ps.x[i] - position[0], dy = ps.y[i] - position[1], dz = ps.z[i] - position[2];
    const Real r2 = dx * dx + dy * dy + dz * dz;
    if (r2 > reach2) continue;
    const Real r = std::sqrt(r2);
    if (r >= radius) continue;
    const Real w = kernels::evaluate(weight, r, radius);
    sum_w += w;
    sum_wp += w * ps.p[i];
  }
  return sum_w > 0.0 ? sum_wp / sum_w : 0.0;
}

Real WaterHeightProbe::evaluate(const ParticleSet& ps) const {
  if (water_fraction) return fraction_level(ps);
  Real top = -std::numeric_limits<Real>::infinity();
  const std::size_t n = ps.size();
  const Real r2 = radius * radius;
#pragma omp parallel for reduction(max : top) schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    if (!is_fluid(ps.kind[i])) continue;
    const Real dx = ps.x[i] - position[0], dz = dimension == 3 ? ps.z[i] - position[2] : 0.0;
    if (dx * dx + dz * dz >= r2) continue;
    top = std::max(top, ps.y[i]);
  }
  return std::isfinite(top) ? std::max<Real>(0.0, top + 0.5 * spacing - position[1]) : 0.0;
}

Real WaterHeightProbe::fraction_level(const ParticleSet& ps) const {
  const Real r2 = radius * radius;
  near_.clear();
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (!is_fluid(ps.kind[i])) continue;
    const Real dx = ps.x[i] - position[0], dz = dimension == 3 ? ps.z[i] - position[2] : 0.0;
    const Real h2 = dx * dx + dz * dz;
    if (h2 < r2) near_.emplace_back(ps.y[i], h2);
  }
  if (near_.empty()) return 0.0;
  std::sort(near_.begin(), near_.end());
  const kernels::SphWendlandC2 kernel(0.5 * radius, dimension);  // support 2h = radius
  const Real volume = dimension == 3 ? spacing * spacing * spacing : spacing * spacing;
  std::size_t first = 0;  // the lowest particle within `radius` of the sample, in height
  auto fraction_at = [&](Real y) {
    while (first < near_.size() && near_[first].first <= y - radius) ++first;
    Real sum = 0.0;
    for (std::size_t j = first; j < near_.size() && near_[j].first < y + radius; ++j) {
      const Real dy = near_[j].first - y;
      sum += kernel.w(std::sqrt(dy * dy + near_[j].second));
    }
    return volume * sum;
  };
  const Real foot = position[1], step = spacing / 8.0;
  // The water's bottom: the fraction reaches 1/2 within `radius` + l0/2 of the foot (SPH's
  // boundary particles hold the water up to about 1.5 l0 off the floor); otherwise the line is
  // dry, and water higher up (a sheet, spray) is not standing on this floor.
  Real y = foot + 0.5 * spacing, phi = fraction_at(y);
  const Real bottom_limit = foot + 0.5 * spacing + radius;
  while (phi < 0.5) {
    y += step;
    if (y > bottom_limit + 1e-12 * spacing) return 0.0;
    phi = fraction_at(y);
  }
  const Real highest = near_.back().first + radius;
  while (y < highest) {
    const Real next = fraction_at(y + step);
    if (next < 0.5) return y + step * (phi - 0.5) / (phi - next) - foot;
    y += step;
    phi = next;
  }
  return highest - foot;  // not reached: the fraction is 0 beyond the highest particle's support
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

void RestingColumnProbe::reserve(std::size_t ids) { tracks_.assign(ids, Track{}); }

double RestingColumnProbe::evaluate(const ParticleSet& ps, Real t) {
  const std::size_t n = ps.size();
  const bool settled = t >= settle_time - 1e-12;
  long misfires = 0;
  for (std::size_t i = 0; i < n; ++i)
    misfires += is_fluid(ps.kind[i]) && ps.free_surface[i] && ps.y[i] < top - interior_depth;
  if (settled) {
    misfires_ += misfires;
    most_misfires_ = std::max(most_misfires_, misfires);
  }
  if (!settled || t < next_sample_ - 1e-9 * sample_interval) return static_cast<double>(misfires);
  next_sample_ = (next_sample_ < 0.0 ? settle_time : next_sample_) + sample_interval;
  while (next_sample_ <= t + 1e-9 * sample_interval) next_sample_ += sample_interval;
  const int half = t < 0.5 * (settle_time + end_time) ? 0 : 1;
  Real kinetic = 0.0;
  std::size_t fluid = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!is_fluid(ps.kind[i]) || ps.id[i] >= tracks_.size()) continue;
    Track& tr = tracks_[ps.id[i]];
    ++tr.n;
    const Real p = ps.p[i], delta = p - tr.mean;
    tr.mean += delta / static_cast<Real>(tr.n);
    tr.m2 += delta * (p - tr.mean);
    tr.y += (ps.y[i] - tr.y) / static_cast<Real>(tr.n);
    if (tr.y < bottom + depth_fraction * (top - bottom)) {
      half_total_[half] += p;
      half_count_[half] += 1.0;
    }
    kinetic += 0.5 * (ps.vx[i] * ps.vx[i] + ps.vy[i] * ps.vy[i] + ps.vz[i] * ps.vz[i]);
    ++fluid;
  }
  if (fluid > 0 && g > 0.0) energy_sum_ += kinetic / static_cast<Real>(fluid) / (0.5 * g * (top - bottom));
  ++samples_;
  return static_cast<double>(misfires);
}

RestingColumnProbe::Statistics RestingColumnProbe::statistics() const {
  Statistics st;
  st.samples = samples_;
  st.misfires = misfires_;
  st.most_misfires = most_misfires_;
  const Real scale = rho_g * (top - bottom);
  if (samples_ < 2 || !(scale > 0.0)) return st;
  Real variance_sum = 0.0, error_sum = 0.0;
  for (const Track& tr : tracks_) {
    if (tr.n < 2 || !(tr.y < bottom + depth_fraction * (top - bottom))) continue;
    variance_sum += tr.m2 / static_cast<Real>(tr.n);
    error_sum += std::abs(tr.mean - rho_g * (top - tr.y));
    ++st.particles;
  }
  if (st.particles == 0) return st;
  st.fluctuation = std::sqrt(variance_sum / static_cast<Real>(st.particles)) / scale;
  st.mean_error = error_sum / static_cast<Real>(st.particles) / scale;
  if (half_count_[0] > 0.0 && half_count_[1] > 0.0)
    st.drift = (half_total_[1] / half_count_[1] - half_total_[0] / half_count_[0]) / scale;
  st.energy_ratio = energy_sum_ / static_cast<Real>(samples_);
  return st;
}

std::vector<std::string> ProbeSet::columns() const {
  std::vector<std::string> c;
  for (const auto& p : surge_fronts) c.insert(c.end(), {p.column, p.column_third});
  for (const auto& p : pressures) c.push_back(p.column);
  for (const auto& p : body_loads)
    for (const auto& name : p.columns()) c.push_back(name);
  for (const auto& p : resting_columns) c.push_back(p.column);
  for (const auto& p : water_heights) c.push_back(p.column);
  for (const auto& p : water_rings)
    for (const auto& name : p.columns()) c.push_back(name);
  return c;
}

std::vector<std::uint8_t> ProbeSet::keeps_history() const {
  std::vector<std::uint8_t> keep(2 * surge_fronts.size() + pressures.size(), 1);  // a front: two columns
  for (const auto& p : body_loads) keep.resize(keep.size() + p.columns().size(), 0);
  keep.resize(keep.size() + resting_columns.size() + water_heights.size(), 0);
  for (const auto& p : water_rings) keep.resize(keep.size() + p.columns().size(), 0);
  return keep;
}

void ProbeSet::evaluate(const ParticleSet& ps, Real time, const std::vector<BodyLoad>& loads,
                        const std::vector<BodyState>& states, std::vector<double>& out) {
  for (const auto& p : surge_fronts) {
    const auto front = p.evaluate(ps);
    out.insert(out.end(), {front.leading, front.third});
  }
  for (const auto& p : pressures) out.push_back(p.evaluate(ps));
  for (const auto& p : body_loads) p.evaluate(loads[p.index], states[p.index], out);
  for (auto& p : resting_columns) out.push_back(p.evaluate(ps, time));
  for (const auto& p : water_heights) out.push_back(p.evaluate(ps));
  for (auto& p : water_rings) p.evaluate(ps, time, loads, states, out);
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
      s.column_third = plain ? "surge_front_third" : "surge_front_third:" + p.name;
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
    } else if (p.type == ProbeType::RestingColumn) {
      RestingColumnProbe q;
      q.name = p.name;
      q.column = "surface_misfires:" + p.name;
      q.settle_time = p.settle_time.value_or(1.0);
      q.sample_interval = p.sample_interval;
      q.end_time = scene.simulation.end_time;
      q.bottom = fluid_min[1];
      q.top = fluid_max[1];
      q.depth_fraction = p.depth_fraction;
      q.interior_depth = p.interior_depth * l0;
      const Vec3& gv = scene.fluid.gravity;
      q.g = std::sqrt(gv[0] * gv[0] + gv[1] * gv[1] + gv[2] * gv[2]);
      q.rho_g = scene.fluid.density * q.g;
      set.resting_columns.push_back(q);
    } else if (p.type == ProbeType::WaterHeight) {
      WaterHeightProbe q;
      q.name = p.name;
      q.column = "water_height:" + p.name;
      q.position = p.position;
      q.radius = p.radius.value_or(2.0 * l0);
      q.spacing = l0;
      q.dimension = scene.simulation.dimension;
      q.water_fraction = p.water_fraction;
      set.water_heights.push_back(q);
    } else if (p.type == ProbeType::WaterRing) {
      WaterRingProbe q;
      q.name = p.name;
      q.center = p.position;
      q.bins = p.bins;
      q.dimension = scene.simulation.dimension;
      q.spacing = l0;
      q.casing_radius = p.casing_radius;
      q.cavity_length = q.dimension == 3 ? p.cavity_length : 1.0;
      q.formed_fraction = p.formed_fraction;
      if (p.impeller) {
        q.has_impeller = true;
        q.pump = *p.impeller;
        while (scene.bodies[q.body_index].name != p.body) ++q.body_index;  // the parser checked that it exists
        const PumpParams& d = q.pump;
        const Real annulus = std::numbers::pi * (d.impeller_radius * d.impeller_radius - d.hub_radius * d.hub_radius);
        const Real blades = impeller_area(d) - std::numbers::pi * d.hub_radius * d.hub_radius;
        q.cell_free = (annulus - blades) / d.blades * (q.dimension == 3 ? d.length : 1.0);
      }
      // Averages over the last quarter of the run by default (the last revolutions at full speed).
      q.average_from = p.average_from.value_or(0.75 * scene.simulation.end_time);
      q.reserve();
      set.water_rings.push_back(q);
    } else if (p.type == ProbeType::Pressure) {
      PressureProbe q;
      q.name = p.name;
      q.column = "pressure:" + p.name;
      q.hydrostatic = p.hydrostatic;
      q.fluid_only = p.fluid_only;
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

namespace model_detail {

// [[probe]] (docs/scene-format.md: probes): the type, a name unique among its type (default: the type
// and its index), and the keys of the type.
ProbeSpec parse_probe(Reader& r, const Scene& s, const std::filesystem::path& file_path, std::map<std::string, int>& per_type,
                      std::set<std::string>& names) {
  const int d = s.simulation.dimension;
  ProbeSpec p;
  const std::string type = r.string("type");
  if (type == "water_level") r.fail("type", "\"water_level\" probes are planned and not available yet (water_height gives the level)");
  p.type = choose<ProbeType>(r, "type");
  const std::string type_name = str(name_of(p.type));
  const int k = per_type[type_name]++;
  p.name = r.string("name", type_name + std::to_string(k));
  require(!p.name.empty() && p.name.find(',') == std::string::npos, r, "name", "must be non-empty without commas");
  if (!names.insert(type_name + ":" + p.name).second) r.fail("name", "duplicate probe name \"" + p.name + "\"");
  // The statistics' start (pressure and resting_column probes), before end_time.
  auto read_settle_time = [&] {
    p.settle_time = r.optional_real("settle_time");
    if (p.settle_time)
      require(*p.settle_time >= 0.0 && *p.settle_time < s.simulation.end_time, r, "settle_time",
              "must be in [0, end_time)");
  };
  if (p.type == ProbeType::BodyLoad) {
    p.body = r.string("body");
    const bool known = std::any_of(s.bodies.begin(), s.bodies.end(), [&](const BodySpec& b) { return b.name == p.body; });
    if (!known) r.fail("body", "no [[body]] is named \"" + p.body + "\"");
    if (!r.has("name")) p.name = p.body;
  } else if (p.type == ProbeType::SurgeFront) {
    p.wall = r.optional_real("wall");
    p.direction = r.integer("direction", 1);
    require(p.direction == 1 || p.direction == -1, r, "direction", "must be +1 or -1");
    p.floor = r.optional_real("floor");
    p.column_width = r.optional_real("column_width");
    if (p.column_width) require(*p.column_width > 0.0, r, "column_width", "must be positive");
    p.reference = r.string("reference", "");
    if (!p.reference.empty()) {
      std::filesystem::path ref = file_path.parent_path() / p.reference;
      if (!std::filesystem::is_regular_file(ref)) r.fail("reference", "file not found: " + ref.string());
      p.reference = ref.string();
    }
  } else if (p.type == ProbeType::RestingColumn) {
    read_settle_time();
    p.sample_interval = r.real("sample_interval", p.sample_interval);
    require(p.sample_interval > 0.0, r, "sample_interval", "must be positive");
    p.depth_fraction = r.real("depth_fraction", p.depth_fraction);
    require(p.depth_fraction > 0.0 && p.depth_fraction <= 1.0, r, "depth_fraction", "must be in (0, 1]");
    p.interior_depth = r.real("interior_depth", p.interior_depth);
    require(p.interior_depth >= 0.0, r, "interior_depth", "must be >= 0 (spacings)");
  } else if (p.type == ProbeType::WaterHeight) {
    p.position = r.vec("position", d);
    p.radius = r.optional_real("radius");
    if (p.radius) require(*p.radius > 0.0, r, "radius", "must be positive");
    p.water_fraction = r.choice("level", {"top_particle", "water_fraction"}, "top_particle") == "water_fraction";
    if (p.water_fraction && p.radius)
      require(*p.radius >= s.simulation.spacing, r, "radius",
              "must be at least the spacing with level = \"water_fraction\" (it is the interpolation's support)");
  } else if (p.type == ProbeType::WaterRing) {
    p.position = r.vec("center", d, Vec3{0.0, 0.0, 0.0});
    if (d == 3 && r.has("axis")) {
      const Vec3 a = r.vec("axis", 3);
      require(a[0] == 0.0 && a[1] == 0.0 && a[2] != 0.0, r, "axis", "must be along z (the pump's axis)");
    }
    p.bins = r.integer("bins", p.bins);
    require(p.bins >= 4 && p.bins <= 3600, r, "bins", "must be in [4, 3600]");
    p.casing_radius = r.real("casing_radius");
    require(p.casing_radius > 0.0, r, "casing_radius", "must be positive [m]");
    if (d == 3) {
      p.cavity_length = r.real("cavity_length");
      require(p.cavity_length > 0.0, r, "cavity_length", "must be positive [m]");
    }
    p.formed_fraction = r.real("formed_fraction", p.formed_fraction);
    require(p.formed_fraction > 0.0 && p.formed_fraction <= 1.0, r, "formed_fraction", "must be in (0, 1]");
    p.average_from = r.optional_real("average_from");
    if (p.average_from)
      require(*p.average_from >= 0.0 && *p.average_from < s.simulation.end_time, r, "average_from", "must be in [0, end_time)");
    p.body = r.string("body", "");
    if (!p.body.empty()) {
      const auto it = std::find_if(s.bodies.begin(), s.bodies.end(), [&](const BodySpec& b) { return b.name == p.body; });
      if (it == s.bodies.end()) r.fail("body", "no [[body]] is named \"" + p.body + "\"");
      if (it->motion.type != MotionType::Rotation && it->motion.type != MotionType::FreeRotation)
        r.fail("body", "the impeller \"" + p.body + "\" must rotate (motion type rotation or free_rotation)");
      // The impeller's design: blades, radii, thickness and angle, as in [pump].
      PumpParams q;
      q.blades = r.integer("blades");
      q.impeller_radius = r.real("impeller_radius");
      q.hub_radius = r.real("hub_radius");
      q.blade_thickness = r.real("blade_thickness");
      q.blade_angle = r.real("blade_angle", 0.0);
      if (d == 3) q.length = r.real("impeller_length");
      q.casing_radius = std::max(p.casing_radius, q.impeller_radius * 2.0);  // only the impeller's keys are checked here
      q.eccentricity = 0.0;
      if (const auto problem = check_pump(q)) r.fail(problem->key, problem->reason);
      p.impeller = q;
    }
  } else {
    p.position = r.vec("position", d);
    p.radius = r.optional_real("radius");
    if (p.radius) require(*p.radius > 0.0, r, "radius", "must be positive");
    const std::string expected = r.choice("expected", {"none", "hydrostatic"}, "none");
    p.hydrostatic = expected == "hydrostatic";
    // The wall particles count where they carry the wall's pressure: MPS solves it, and SPH's
    // extrapolated boundary (adami, Eq. 27) sets it from the fluid. A dynamic boundary's particles
    // carry the pressure of their own density instead, so such an SPH probe averages the fluid.
    // Against a wall, the fluid alone is a one-sided average whose centroid lies inside the fluid
    // (0.42 l0 at the pump's casing: 3.4 % low in its 3.7 MPa/m gradient; docs/pump.md).
    const bool dynamic_wall = s.simulation.method == Method::Sph && s.sph.boundary == SphBoundaryChoice::Dynamic;
    p.fluid_only = r.choice("sample", {"fluid_and_wall", "fluid"}, dynamic_wall ? "fluid" : "fluid_and_wall") == "fluid";
    read_settle_time();
    p.noise_window = r.real("noise_window", 0.05);
    require(p.noise_window > 0.0, r, "noise_window", "must be positive");
  }
  return p;
}

toml::table write_probe(const ProbeSpec& p, int d) {
  toml::table t{{"type", str(name_of(p.type))}, {"name", p.name}};
  if (p.type == ProbeType::BodyLoad) {
    t.insert("body", p.body);
  } else if (p.type == ProbeType::SurgeFront) {
    if (p.wall) t.insert("wall", *p.wall);
    t.insert("direction", p.direction);
    if (p.floor) t.insert("floor", *p.floor);
    if (p.column_width) t.insert("column_width", *p.column_width);
    if (!p.reference.empty()) t.insert("reference", p.reference);
  } else if (p.type == ProbeType::RestingColumn) {
    if (p.settle_time) t.insert("settle_time", *p.settle_time);
    t.insert("sample_interval", p.sample_interval);
    t.insert("depth_fraction", p.depth_fraction);
    t.insert("interior_depth", p.interior_depth);
  } else if (p.type == ProbeType::WaterHeight) {
    t.insert("position", vector_array(p.position, d));
    if (p.radius) t.insert("radius", *p.radius);
    t.insert("level", p.water_fraction ? "water_fraction" : "top_particle");
  } else if (p.type == ProbeType::WaterRing) {
    t.insert("center", vector_array(p.position, d));
    t.insert("bins", p.bins);
    t.insert("casing_radius", p.casing_radius);
    if (d == 3) t.insert("cavity_length", p.cavity_length);
    t.insert("formed_fraction", p.formed_fraction);
    if (p.average_from) t.insert("average_from", *p.average_from);
    if (p.impeller) {
      t.insert("body", p.body);
      t.insert("blades", p.impeller->blades);
      t.insert("impeller_radius", p.impeller->impeller_radius);
      t.insert("hub_radius", p.impeller->hub_radius);
      t.insert("blade_thickness", p.impeller->blade_thickness);
      t.insert("blade_angle", p.impeller->blade_angle);
      if (d == 3) t.insert("impeller_length", p.impeller->length);
    }
  } else {
    t.insert("position", vector_array(p.position, d));
    if (p.radius) t.insert("radius", *p.radius);
    t.insert("expected", p.hydrostatic ? "hydrostatic" : "none");
    t.insert("sample", p.fluid_only ? "fluid" : "fluid_and_wall");
    if (p.settle_time) t.insert("settle_time", *p.settle_time);
    t.insert("noise_window", p.noise_window);
  }
  return t;
}

}  // namespace model_detail

void RestingColumnProbe::save_state(StateArchive& archive, const std::string& prefix) const {
  std::vector<std::int64_t> counts;
  std::vector<Real> tracks;
  for (const Track& t : tracks_) {
    counts.push_back(t.n);
    tracks.insert(tracks.end(), {t.mean, t.m2, t.y});
  }
  archive.put(prefix + "track_n", counts);
  archive.put(prefix + "tracks", tracks);
  archive.put(prefix + "sums", std::vector<Real>{half_count_[0], half_count_[1], half_total_[0], half_total_[1],
                                                 energy_sum_, next_sample_});
  archive.put(prefix + "counts", std::vector<std::int64_t>{static_cast<std::int64_t>(samples_), misfires_, most_misfires_});
}

void RestingColumnProbe::restore_state(const StateArchive& archive, const std::string& prefix) {
  const auto& counts = archive.array<std::int64_t>(prefix + "track_n");
  const auto& tracks = archive.array<Real>(prefix + "tracks", 3 * counts.size());
  tracks_.resize(counts.size());
  for (std::size_t k = 0; k < counts.size(); ++k) tracks_[k] = Track{counts[k], tracks[3 * k], tracks[3 * k + 1], tracks[3 * k + 2]};
  const auto& sums = archive.array<Real>(prefix + "sums", 6);
  half_count_[0] = sums[0];
  half_count_[1] = sums[1];
  half_total_[0] = sums[2];
  half_total_[1] = sums[3];
  energy_sum_ = sums[4];
  next_sample_ = sums[5];
  const auto& c = archive.array<std::int64_t>(prefix + "counts", 3);
  samples_ = static_cast<std::size_t>(c[0]);
  misfires_ = c[1];
  most_misfires_ = c[2];
}

void WaterRingProbe::save_state(StateArchive& archive, const std::string& prefix) const {
  archive.put(prefix + "sum_radius", sum_radius_);
  archive.put(prefix + "sum_immersion", sum_immersion_);
  archive.put(prefix + "sum_cell", sum_cell_);
  std::vector<std::int64_t> n_immersion(n_immersion_.begin(), n_immersion_.end()), n_cell(n_cell_.begin(), n_cell_.end());
  archive.put(prefix + "n_immersion", n_immersion);
  archive.put(prefix + "n_cell", n_cell);
  archive.put(prefix + "sums", std::vector<Real>{sum_fraction_, sum_inner_, sum_offset_x_, sum_offset_y_, sum_torque_,
                                                 sum_power_, last_uniform_, last_water_, formed_time_});
  archive.put(prefix + "samples", static_cast<std::int64_t>(samples_));
}

void WaterRingProbe::restore_state(const StateArchive& archive, const std::string& prefix) {
  sum_radius_ = archive.array<Real>(prefix + "sum_radius", sum_radius_.size());
  sum_immersion_ = archive.array<Real>(prefix + "sum_immersion", sum_immersion_.size());
  sum_cell_ = archive.array<Real>(prefix + "sum_cell", sum_cell_.size());
  const auto& n_immersion = archive.array<std::int64_t>(prefix + "n_immersion", n_immersion_.size());
  const auto& n_cell = archive.array<std::int64_t>(prefix + "n_cell", n_cell_.size());
  n_immersion_.assign(n_immersion.begin(), n_immersion.end());
  n_cell_.assign(n_cell.begin(), n_cell.end());
  const auto& sums = archive.array<Real>(prefix + "sums", 9);
  sum_fraction_ = sums[0];
  sum_inner_ = sums[1];
  sum_offset_x_ = sums[2];
  sum_offset_y_ = sums[3];
  sum_torque_ = sums[4];
  sum_power_ = sums[5];
  last_uniform_ = sums[6];
  last_water_ = sums[7];
  formed_time_ = sums[8];
  samples_ = static_cast<std::size_t>(archive.integer(prefix + "samples"));
}

void ProbeSet::save_state(StateArchive& archive) const {
  for (std::size_t k = 0; k < resting_columns.size(); ++k)
    resting_columns[k].save_state(archive, "probes/resting_column_" + std::to_string(k) + "/");
  for (std::size_t k = 0; k < water_rings.size(); ++k)
    water_rings[k].save_state(archive, "probes/water_ring_" + std::to_string(k) + "/");
}

void ProbeSet::restore_state(const StateArchive& archive) {
  for (std::size_t k = 0; k < resting_columns.size(); ++k)
    resting_columns[k].restore_state(archive, "probes/resting_column_" + std::to_string(k) + "/");
  for (std::size_t k = 0; k < water_rings.size(); ++k)
    water_rings[k].restore_state(archive, "probes/water_ring_" + std::to_string(k) + "/");
}

}  // namespace ringflow
