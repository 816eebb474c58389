#include "model/motions.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "core/format.hpp"
#include "model/keys.hpp"
#include <stdexcept>

namespace ringflow {

namespace {


// The table's value and slope at t (the interpolation rule in motions.hpp).
struct TableSample {
  Vec3 value{};
  Vec3 slope{};
};

TableSample sample_table(const MotionSpec& motion, Real t) {
  const auto& times = motion.table_time;
  const auto& values = motion.table_value;
  const std::size_t n = std::min(times.size(), values.size());
  if (n == 0) return {};
  if (t < times.front()) return {values.front(), {}};
  if (t >= times[n - 1]) return {values[n - 1], {}};
  // times[i] <= t < times[i + 1], so times[i + 1] > times[i] even with repeated times.
  const auto upper = std::upper_bound(times.begin(), times.begin() + static_cast<std::ptrdiff_t>(n), t);
  const std::size_t i = static_cast<std::size_t>(upper - times.begin()) - 1;
  const Real span = times[i + 1] - times[i];
  const Real fraction = (t - times[i]) / span;
  TableSample sample;
  for (int c = 0; c < 3; ++c) {
    const Real rise = values[i + 1][c] - values[i][c];
    sample.value[c] = values[i][c] + fraction * rise;
    sample.slope[c] = rise / span;
  }
  return sample;
}

BodyState rotated_state(const MotionSpec& motion, const Vec3& axis, Real angle, Real rate) {
  BodyState state;
  state.reference_center = motion.center;
  state.center = motion.center;
  state.rotation = axis_rotation(axis, angle);
  state.angular_velocity = rate * axis;
  state.angle = angle;
  return state;
}

BodyState translated_state(const MotionSpec& motion, const Vec3& displacement, const Vec3& velocity) {
  BodyState state;
  state.reference_center = motion.center;
  state.center = motion.center + displacement;
  state.velocity = velocity;
  return state;
}

}  // namespace

Vec3 motion_axis(const MotionSpec& motion, int dimension) {
  const bool rotates = motion.type == MotionType::Rotation || motion.type == MotionType::FreeRotation || motion.type == MotionType::Table;
  if (dimension == 2 && rotates) return {0.0, 0.0, 1.0};
  const Vec3& a = motion.axis;
  const Real length = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  if (!(length > 0.0) || !std::isfinite(length)) throw std::invalid_argument("motion axis must be a non-zero vector");
  return (1.0 / length) * a;
}

Real ramped_rate(const MotionSpec& motion, Real t) {
  const Real ramp = motion.ramp_time;
  if (ramp <= 0.0 || t >= ramp) return motion.omega;
  if (t <= 0.0) return 0.0;
  return 0.5 * motion.omega * (1.0 - std::cos(std::numbers::pi * t / ramp));
}

Real ramped_angle(const MotionSpec& motion, Real t) {
  const Real ramp = motion.ramp_time;
  const Real w = motion.omega;
  if (ramp <= 0.0) return motion.angle + w * t;
  if (t <= 0.0) return motion.angle;
  if (t < ramp) return motion.angle + 0.5 * w * (t - ramp / std::numbers::pi * std::sin(std::numbers::pi * t / ramp));
  return motion.angle + 0.5 * w * ramp + w * (t - ramp);
}

std::array<Real, 9> axis_rotation(const Vec3& k, Real angle) {
  const Real c = std::cos(angle), s = std::sin(angle), v = 1.0 - c;
  return {c + v * k[0] * k[0],        v * k[0] * k[1] - s * k[2], v * k[0] * k[2] + s * k[1],
          v * k[1] * k[0] + s * k[2], c + v * k[1] * k[1],        v * k[1] * k[2] - s * k[0],
          v * k[2] * k[0] - s * k[1], v * k[2] * k[1] + s * k[0], c + v * k[2] * k[2]};
}

BodyState prescribed_state(const MotionSpec& motion, int dimension, Real t) {
  if (motion.type == MotionType::Rotation) {
    return rotated_state(motion, motion_axis(motion, dimension), ramped_angle(motion, t), ramped_rate(motion, t));
  }
  if (motion.type == MotionType::FreeRotation) {
    return rotated_state(motion, motion_axis(motion, dimension), motion.angle, motion.omega);
  }
  if (motion.type == MotionType::Translation) {
    return translated_state(motion, t * motion.velocity, motion.velocity);
  }
  if (motion.type == MotionType::Oscillation) {
    const Vec3 axis = motion_axis(motion, dimension);
    const Real two_pi_f = 2.0 * std::numbers::pi * motion.frequency;
    const Real phase = two_pi_f * t + motion.phase;
    return translated_state(motion, (motion.amplitude * std::sin(phase)) * axis,
                            (motion.amplitude * two_pi_f * std::cos(phase)) * axis);
  }
  if (motion.type == MotionType::Table) {
    const TableSample sample = sample_table(motion, t);
    if (motion.table_is_angle) {
      return rotated_state(motion, motion_axis(motion, dimension), sample.value[0], sample.slope[0]);
    }
    return translated_state(motion, sample.value, sample.slope);
  }
  throw std::invalid_argument("unknown motion type \"" + std::string(name_of(motion.type)) + "\"");
}

bool moves(const MotionSpec& m) {
  switch (m.type) {
    case MotionType::Rotation: return m.omega != 0.0;
    case MotionType::Translation: return m.velocity[0] != 0.0 || m.velocity[1] != 0.0 || m.velocity[2] != 0.0;
    case MotionType::Oscillation: return m.amplitude != 0.0 && m.frequency != 0.0;
    case MotionType::Table:
      for (const Vec3& v : m.table_value)
        if (v != m.table_value.front()) return true;
      return false;
    case MotionType::FreeRotation: return true;  // the fluid may spin it
  }
  return true;
}

Real max_surface_speed(const MotionSpec& m, Real r) {
  switch (m.type) {
    case MotionType::Rotation:
    case MotionType::FreeRotation: return std::abs(m.omega) * r;
    case MotionType::Translation: return norm(m.velocity);
    case MotionType::Oscillation: return 2.0 * std::numbers::pi * m.frequency * m.amplitude;
    case MotionType::Table: {
      Real speed = 0.0;
      for (std::size_t k = 1; k < m.table_time.size(); ++k) {
        const Vec3& a = m.table_value[k - 1];
        const Vec3& e = m.table_value[k];
        const Real dv = std::sqrt((e[0] - a[0]) * (e[0] - a[0]) + (e[1] - a[1]) * (e[1] - a[1]) + (e[2] - a[2]) * (e[2] - a[2]));
        speed = std::max(speed, dv / (m.table_time[k] - m.table_time[k - 1]) * (m.table_is_angle ? r : 1.0));
      }
      return speed;
    }
  }
  return 0.0;
}

namespace {
Real rpm(Real omega) { return omega * 60.0 / (2.0 * std::numbers::pi); }
}  // namespace

std::string describe(const MotionSpec& m, int d) {
  const Vec3 axis = motion_axis(m, d);
  std::ostringstream line;
  switch (m.type) {
    case MotionType::Rotation:
      line << "rotation about " << format_vector(m.center, d) << " axis " << format_vector(axis, 3) << ", " << rpm(m.omega)
           << " rpm, ";
      if (m.ramp_time > 0.0) line << "ramp " << m.ramp_time << " s";
      else line << "no ramp";
      break;
    case MotionType::Translation:
      line << "translation from " << format_vector(m.center, d) << " at " << format_vector(m.velocity, d) << " m/s";
      break;
    case MotionType::Oscillation:
      line << "oscillation about " << format_vector(m.center, d) << " along " << format_vector(axis, d) << ", amplitude "
           << m.amplitude << " m, " << m.frequency << " Hz, phase " << m.phase << " rad";
      break;
    case MotionType::Table:
      line << "table motion " << (m.file.empty() ? std::string("(in memory)") : m.file) << ", " << m.table_time.size()
           << " rows over [" << m.table_time.front() << ", " << m.table_time.back() << "] s, ";
      if (m.table_is_angle) line << "angle about " << format_vector(m.center, d) << " axis " << format_vector(axis, 3);
      else line << "displacement of " << format_vector(m.center, d);
      break;
    case MotionType::FreeRotation: {
      const char* per_depth = d == 2 ? " per metre of depth" : "";
      line << "free rotation about " << format_vector(m.center, d) << " axis " << format_vector(axis, 3) << ", I = " << m.inertia
           << " kg m^2" << per_depth << ", motor torque " << m.torque << " N m" << per_depth << ", start " << rpm(m.omega)
           << " rpm";
      break;
    }
  }
  return line.str();
}

// ---- keys -----------------------------------------------------------------------------------

namespace model_detail {

namespace {
void read_motion_table(Reader& r, int d, MotionSpec& m) {
  std::ifstream in(m.path);
  if (!in) r.fail("file", "cannot open the motion table " + m.path.string());
  std::string line;
  std::vector<std::string> header;
  std::size_t line_no = 0;
  auto split = [](const std::string& text) {
    std::vector<std::string> cells;
    std::string cell;
    std::istringstream is(text);
    while (std::getline(is, cell, ',')) {
      const auto b = cell.find_first_not_of(" \t\r"), e = cell.find_last_not_of(" \t\r");
      cells.push_back(b == std::string::npos ? "" : cell.substr(b, e - b + 1));
    }
    return cells;
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[line.find_first_not_of(" \t\r")] == '#') continue;
    const auto cells = split(line);
    const std::string where = m.path.string() + " line " + std::to_string(line_no);
    if (header.empty()) {
      header = cells;
      const bool angle = header == std::vector<std::string>{"time", "angle"};
      const bool displacement = header.size() == static_cast<std::size_t>(d) + 1 && header[0] == "time" && header[1] == "x" &&
                                header[2] == "y" && (d == 2 || header[3] == "z");
      if (!angle && !displacement)
        r.fail("file", where + ": the header must be \"time,angle\" or \"time,x,y" + std::string(d == 3 ? ",z" : "") + "\"");
      m.table_is_angle = angle;
      continue;
    }
    if (cells.size() != header.size()) r.fail("file", where + ": expected " + std::to_string(header.size()) + " values");
    Real values[4] = {0, 0, 0, 0};
    for (std::size_t c = 0; c < cells.size(); ++c) {
      char* end = nullptr;
      values[c] = std::strtod(cells[c].c_str(), &end);
      if (cells[c].empty() || *end != '\0' || !std::isfinite(values[c]))
        r.fail("file", where + ": \"" + cells[c] + "\" is not a number");
    }
    if (!m.table_time.empty() && !(values[0] > m.table_time.back()))
      r.fail("file", where + ": times must increase strictly");
    m.table_time.push_back(values[0]);
    m.table_value.push_back(m.table_is_angle ? Vec3{values[1] * std::numbers::pi / 180.0, 0.0, 0.0}
                                             : Vec3{values[1], values[2], d == 3 ? values[3] : 0.0});
  }
  if (m.table_time.size() < 2) r.fail("file", m.path.string() + ": a motion table needs at least two rows");
}

// motion = { type = ..., ... } (docs/scene-format.md: motions). Angles in degrees, rates in rpm or rad/s;
// stored in radians and rad/s.
}  // namespace

MotionSpec parse_motion(Reader& r, int d, const std::filesystem::path& file_path) {
  MotionSpec m;
  m.type = choose<MotionType>(r, "type");
  const Real deg = std::numbers::pi / 180.0;
  auto rate = [&](bool required) {
    const auto rpm = r.optional_real("rpm");
    const auto omega = r.optional_real("omega");
    if (rpm && omega) r.fail("omega", "give rpm or omega, not both");
    if (!rpm && !omega && required) r.fail("rpm", "required key is missing (or omega [rad/s])");
    return rpm ? *rpm * 2.0 * std::numbers::pi / 60.0 : omega.value_or(0.0);
  };
  const bool rotates = m.type == MotionType::Rotation || m.type == MotionType::FreeRotation || m.type == MotionType::Table;
  m.center = r.vec("center", d, rotates && m.type != MotionType::Table ? std::nullopt : std::optional<Vec3>(Vec3{0.0, 0.0, 0.0}));
  if (rotates && d == 3) m.axis = unit_axis(r, "axis", m.axis);
  if (m.type == MotionType::Rotation) {
    m.omega = rate(true);
    m.ramp_time = r.real("ramp_time", 0.0);
    require(m.ramp_time >= 0.0, r, "ramp_time", "must be >= 0 [s]");
    m.angle = r.real("angle", 0.0) * deg;
  } else if (m.type == MotionType::FreeRotation) {
    m.omega = rate(false);
    m.inertia = r.real("inertia");
    require(m.inertia > 0.0, r, "inertia", d == 2 ? "must be positive [kg m^2 per metre of depth]" : "must be positive [kg m^2]");
    m.torque = r.real("torque", 0.0);
    m.angle = r.real("angle", 0.0) * deg;
  } else if (m.type == MotionType::Translation) {
    m.velocity = r.vec("velocity", d);
  } else if (m.type == MotionType::Oscillation) {
    Vec3 axis = r.vec("axis", d);
    const Real n = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
    if (!(n > 0.0)) r.fail("axis", "must not be zero");
    for (auto& c : axis) c /= n;
    m.axis = axis;
    m.amplitude = r.real("amplitude");
    require(m.amplitude >= 0.0, r, "amplitude", "must be >= 0 [m]");
    m.frequency = r.real("frequency");
    require(m.frequency > 0.0, r, "frequency", "must be positive [Hz]");
    m.phase = r.real("phase", 0.0) * deg;
  } else {  // table
    m.file = r.string("file");
    m.path = file_path.parent_path() / m.file;
    if (!std::filesystem::is_regular_file(m.path)) r.fail("file", "motion table not found: " + m.path.string());
    read_motion_table(r, d, m);
  }
  return m;
}


toml::table write_motion(const MotionSpec& mo, int d) {
  const Real deg = 180.0 / std::numbers::pi;
  toml::table mt{{"type", str(name_of(mo.type))}, {"center", vector_array(mo.center, d)}};
  if (d == 3 && mo.type != MotionType::Translation) mt.insert("axis", vector_array(mo.axis, 3));
  if (mo.type == MotionType::Oscillation) mt.insert_or_assign("axis", vector_array(mo.axis, d));
  switch (mo.type) {
    case MotionType::Rotation:
      mt.insert("omega", mo.omega);
      mt.insert("ramp_time", mo.ramp_time);
      mt.insert("angle", mo.angle * deg);
      break;
    case MotionType::FreeRotation:
      mt.insert("omega", mo.omega);
      mt.insert("inertia", mo.inertia);
      mt.insert("torque", mo.torque);
      mt.insert("angle", mo.angle * deg);
      break;
    case MotionType::Translation: mt.insert("velocity", vector_array(mo.velocity, d)); break;
    case MotionType::Oscillation:
      mt.insert("amplitude", mo.amplitude);
      mt.insert("frequency", mo.frequency);
      mt.insert("phase", mo.phase * deg);
      break;
    case MotionType::Table: mt.insert("file", mo.path.string()); break;
  }
  return mt;
}

}  // namespace model_detail

}  // namespace ringflow
