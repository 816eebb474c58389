#include "io/scene.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "io/scene_overrides.hpp"
#include "kernels/registry.hpp"
#include "kernels/sph_kernels.hpp"
#include "mps/pressure_solver.hpp"

namespace ringflow {

Real SphParams::support_radius() const { return kernels::sph_support_ratio(kernel) * smoothing_ratio; }

bool BodySpec::moves() const {
  const MotionSpec& m = motion;
  if (m.type == "rotation") return m.omega != 0.0;
  if (m.type == "translation") return m.velocity[0] != 0.0 || m.velocity[1] != 0.0 || m.velocity[2] != 0.0;
  if (m.type == "oscillation") return m.amplitude != 0.0 && m.frequency != 0.0;
  if (m.type == "table") {
    for (const Vec3& v : m.table_value)
      if (v != m.table_value.front()) return true;
    return false;
  }
  return true;  // free_rotation: the fluid may spin it
}

Real Scene::operator_radius() const { return simulation.method == "sph" ? sph.support_radius() : mps.largest_radius(); }

Real MpsParams::largest_radius() const {
  return std::max({radius_density, radius_gradient, radius_laplacian});
}

namespace {

std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a float";
    case toml::node_type::boolean: return "a boolean";
    default: return "a date/time";
  }
}

std::string join(const std::vector<std::string>& items) {
  std::string s;
  for (const auto& i : items) s += (s.empty() ? "" : ", ") + ("\"" + i + "\"");
  return s;
}

// A view of one TOML table that remembers which keys were read, so that the unread ones can be
// reported as unknown.
class Reader {
 public:
  Reader(const toml::table& table, std::string prefix, std::string file)
      : table_(table), prefix_(std::move(prefix)), file_(std::move(file)) {}

  std::string key(const std::string& k) const { return prefix_.empty() ? k : prefix_ + "." + k; }
  [[noreturn]] void fail(const std::string& k, const std::string& reason) const { throw InputError(file_, key(k), reason); }
  bool has(const std::string& k) {
    used_.insert(k);
    return table_.contains(k);
  }

  Real real(const std::string& k, std::optional<Real> fallback = std::nullopt) {
    const toml::node* n = get(k, fallback.has_value());
    if (!n) return *fallback;
    return to_real(*n, k);
  }
  std::optional<Real> optional_real(const std::string& k) {
    const toml::node* n = get(k, true);
    if (!n) return std::nullopt;
    return to_real(*n, k);
  }
  int integer(const std::string& k, std::optional<int> fallback = std::nullopt) {
    const toml::node* n = get(k, fallback.has_value());
    if (!n) return *fallback;
    if (!n->is_integer()) fail(k, "expected an integer, got " + type_name(*n));
    const auto v = n->as_integer()->get();
    if (v < INT32_MIN || v > INT32_MAX) fail(k, "integer out of range");
    return static_cast<int>(v);
  }
  bool boolean(const std::string& k, bool fallback) {
    const toml::node* n = get(k, true);
    if (!n) return fallback;
    if (!n->is_boolean()) fail(k, "expected true or false, got " + type_name(*n));
    return n->as_boolean()->get();
  }
  std::string string(const std::string& k, std::optional<std::string> fallback = std::nullopt) {
    const toml::node* n = get(k, fallback.has_value());
    if (!n) return *fallback;
    if (!n->is_string()) fail(k, "expected a string, got " + type_name(*n));
    return n->as_string()->get();
  }
  std::string choice(const std::string& k, const std::vector<std::string>& allowed,
                     std::optional<std::string> fallback = std::nullopt) {
    std::string v = string(k, fallback);
    if (std::find(allowed.begin(), allowed.end(), v) == allowed.end())
      fail(k, "\"" + v + "\" is not one of " + join(allowed));
    return v;
  }
  Vec3 vec(const std::string& k, int dimension, std::optional<Vec3> fallback = std::nullopt) {
    const toml::node* n = get(k, fallback.has_value());
    if (!n) return *fallback;
    const toml::array* a = n->as_array();
    if (!a) fail(k, "expected an array of " + std::to_string(dimension) + " numbers, got " + type_name(*n));
    if (static_cast<int>(a->size()) != dimension)
      fail(k, "expected " + std::to_string(dimension) + " components (dimension = " + std::to_string(dimension) +
                  "), got " + std::to_string(a->size()));
    Vec3 v{0.0, 0.0, 0.0};
    for (int i = 0; i < dimension; ++i) {
      const toml::node& e = *a->get(static_cast<std::size_t>(i));
      if (!e.is_number()) fail(k, "component " + std::to_string(i) + " is " + type_name(e) + ", expected a number");
      v[i] = e.value<double>().value();
      if (!std::isfinite(v[i])) fail(k, "component " + std::to_string(i) + " is not finite");
    }
    return v;
  }
  const toml::table* subtable(const std::string& k) {
    const toml::node* n = get(k, true);
    if (!n) return nullptr;
    if (!n->is_table()) fail(k, "expected a table, got " + type_name(*n));
    return n->as_table();
  }

  void finish() const {
    for (const auto& [k, v] : table_) {
      const std::string name(k.str());
      if (!used_.count(name)) fail(name, "unknown key");
    }
  }

 private:
  const toml::node* get(const std::string& k, bool optional) {
    used_.insert(k);
    const toml::node* n = table_.get(k);
    if (!n && !optional) fail(k, "required key is missing");
    return n;
  }
  Real to_real(const toml::node& n, const std::string& k) const {
    if (!n.is_number()) fail(k, "expected a number, got " + type_name(n));
    const Real v = n.value<double>().value();
    if (!std::isfinite(v)) fail(k, "value is not finite");
    return v;
  }

  const toml::table& table_;
  std::string prefix_;
  std::string file_;
  std::set<std::string> used_;
};

void require(bool ok, Reader& r, const std::string& k, const std::string& reason) {
  if (!ok) r.fail(k, reason);
}

const toml::array* array_of_tables(Reader& root, const toml::table& t, const std::string& k) {
  root.has(k);
  const toml::node* n = t.get(k);
  if (!n) return nullptr;
  const toml::array* a = n->as_array();
  if (!a || !a->is_array_of_tables()) root.fail(k, "expected an array of tables ([[" + k + "]])");
  return a;
}

std::string format_vec(const Vec3& v, int d) {
  std::ostringstream os;
  os << "[" << v[0] << ", " << v[1];
  if (d == 3) os << ", " << v[2];
  os << "]";
  return os.str();
}

void parse_simulation(Reader& r, Scene& s, const std::filesystem::path& file) {
  auto& sim = s.simulation;
  sim.method = r.choice("method", {"mps", "sph"});
  sim.dimension = r.integer("dimension");
  require(sim.dimension == 2 || sim.dimension == 3, r, "dimension", "must be 2 or 3");
  sim.name = r.string("name", file.stem().string());
  require(!sim.name.empty() && sim.name.find('/') == std::string::npos, r, "name",
          "must be a non-empty name without '/'");
  sim.spacing = r.real("spacing");
  require(sim.spacing > 0.0, r, "spacing", "must be positive");
  sim.end_time = r.real("end_time");
  require(sim.end_time > 0.0, r, "end_time", "must be positive");
  sim.cfl = r.real("cfl", 0.2);
  require(sim.cfl > 0.0 && sim.cfl <= 1.0, r, "cfl", "must be in (0, 1]");
  sim.dt_max = r.real("dt_max", 1.0e-3);
  require(sim.dt_max > 0.0, r, "dt_max", "must be positive");
  sim.output_interval = r.real("output_interval", 0.02);
  require(sim.output_interval >= 0.0, r, "output_interval", "must be >= 0 (0 = first and last frame only)");
  sim.timeseries_interval = r.real("timeseries_interval", 0.0);
  require(sim.timeseries_interval >= 0.0, r, "timeseries_interval", "must be >= 0 (0 = every step)");
  sim.speed_limit = r.real("speed_limit", 0.0);
  require(sim.speed_limit >= 0.0, r, "speed_limit", "must be >= 0 (0 = 10 x the expected maximum speed)");
}

void parse_fluid(Reader& r, Scene& s) {
  auto& f = s.fluid;
  const int d = s.simulation.dimension;
  f.density = r.real("density", 1000.0);
  require(f.density > 0.0, r, "density", "must be positive");
  f.kinematic_viscosity = r.real("kinematic_viscosity", 1.0e-6);
  require(f.kinematic_viscosity >= 0.0, r, "kinematic_viscosity", "must be >= 0");
  f.gravity = r.vec("gravity", d, d == 2 ? Vec3{0.0, -9.8, 0.0} : Vec3{0.0, -9.8, 0.0});
}

void parse_mps(Reader& r, Scene& s) {
  auto& m = s.mps;
  const auto kernels_known = kernels::mps_weight_names();
  m.kernel = r.string("kernel", "standard");
  if (std::find(kernels_known.begin(), kernels_known.end(), m.kernel) == kernels_known.end())
    r.fail("kernel", "\"" + m.kernel + "\" is not one of " + join(kernels_known));
  for (auto [key, ptr] : {std::pair{"radius_density", &m.radius_density}, std::pair{"radius_gradient", &m.radius_gradient},
                          std::pair{"radius_laplacian", &m.radius_laplacian}}) {
    *ptr = r.real(key, *ptr);
    require(*ptr > 1.0 && *ptr <= 6.0, r, key, "must be in (1, 6] spacings");
  }
  m.source = r.choice("source", {"standard", "kondo-koshizuka"}, "standard");
  m.source_beta = r.real("source_beta", 0.5);
  require(m.source_beta >= 0.0, r, "source_beta", "must be >= 0");
  m.source_gamma = r.real("source_gamma", 0.05);
  require(m.source_gamma >= 0.0, r, "source_gamma", "must be >= 0");
  m.source_relaxation = r.real("source_relaxation", 1.0);
  require(m.source_relaxation > 0.0 && m.source_relaxation <= 1.0, r, "source_relaxation", "must be in (0, 1]");
  if (m.source != "standard" && m.source_relaxation != 1.0)
    r.fail("source_relaxation", "applies to the standard source only (source = \"" + m.source + "\")");
  m.surface_threshold = r.real("surface_threshold", 0.0);
  require(m.surface_threshold >= 0.0 && m.surface_threshold < 1.0, r, "surface_threshold",
          "must be in [0, 1) (0 = 0.97 in 2D, 0.98 in 3D)");
  m.collision_distance = r.real("collision_distance", 0.5);
  require(m.collision_distance >= 0.0 && m.collision_distance < 1.0, r, "collision_distance",
          "must be in [0, 1) spacings (0 = no collision model)");
  m.wall_collision_distance = r.real("wall_collision_distance", -1.0);
  require(m.wall_collision_distance == -1.0 || (m.wall_collision_distance >= 0.0 && m.wall_collision_distance < 1.0), r,
          "wall_collision_distance", "must be in [0, 1) spacings, or -1 for the default (collision_distance in 2D, 0.8 in 3D)");
  if (m.collision_distance == 0.0 && m.wall_collision_distance > 0.0)
    r.fail("wall_collision_distance", "needs the collision model (collision_distance = 0 turns it off)");
  m.collision_restitution = r.real("collision_restitution", 0.2);
  require(m.collision_restitution >= 0.0 && m.collision_restitution <= 1.0, r, "collision_restitution",
          "must be in [0, 1]");
  m.clamp_negative_pressure = r.boolean("clamp_negative_pressure", true);
  m.compressibility = r.real("compressibility", 0.0);
  require(m.compressibility >= 0.0, r, "compressibility", "must be >= 0 [1/Pa]");
  m.preconditioner = r.choice("preconditioner", {"jacobi", "incomplete-cholesky"}, "jacobi");
  m.solver_tolerance = r.real("solver_tolerance", 1.0e-8);
  require(m.solver_tolerance > 0.0 && m.solver_tolerance < 1.0, r, "solver_tolerance", "must be in (0, 1)");
  m.solver_max_iterations = r.integer("solver_max_iterations", 2000);
  require(m.solver_max_iterations >= 1, r, "solver_max_iterations", "must be >= 1");
}

void parse_sph(Reader& r, Scene& s) {
  SphParams p;
  p.kernel = r.choice("kernel", {"gaussian", "cubic-spline", "quintic-spline", "wendland-c2", "hyperbolic"}, p.kernel);
  p.smoothing_ratio = r.real("smoothing_ratio", p.smoothing_ratio);
  require(p.smoothing_ratio > 0.0, r, "smoothing_ratio", "must be positive");
  p.sound_speed = r.real("sound_speed", p.sound_speed);
  require(p.sound_speed >= 0.0, r, "sound_speed", "must be >= 0");
  p.artificial_viscosity = r.real("artificial_viscosity", p.artificial_viscosity);
  require(p.artificial_viscosity >= 0.0, r, "artificial_viscosity", "must be >= 0");
  p.density_diffusion = r.real("density_diffusion", p.density_diffusion);
  require(p.density_diffusion >= 0.0, r, "density_diffusion", "must be >= 0");
  p.density_diffusion_term = r.choice("density_diffusion_term", {"fourtakas", "molteni"}, p.density_diffusion_term);
  p.integrator = r.choice("integrator", {"symplectic", "verlet"}, p.integrator);
  p.verlet_steps = r.integer("verlet_steps", p.verlet_steps);
  require(p.verlet_steps >= 1, r, "verlet_steps", "must be >= 1");
  s.sph = p;
}

void parse_box(Reader& r, int d, Vec3& mn, Vec3& mx) {
  mn = r.vec("min", d);
  mx = r.vec("max", d);
  for (int a = 0; a < d; ++a)
    if (!(mx[a] > mn[a])) r.fail("max", "must exceed min along every axis (axis " + std::to_string(a) + ")");
}

bool boxes_overlap(const Vec3& amin, const Vec3& amax, const Vec3& bmin, const Vec3& bmax, int d, Real tol) {
  for (int a = 0; a < d; ++a)
    if (amax[a] <= bmin[a] + tol || bmax[a] <= amin[a] + tol) return false;
  return true;
}

// shape = "mesh" keys (interfaces.md: Shapes). The file must exist; reading and voxelising it is
// the geometry library's work when the scene is built.
MeshShape parse_mesh_shape(Reader& r, int d, const std::filesystem::path& file_path, bool with_role) {
  const std::string file = file_path.string();
  MeshShape m;
  m.file = r.string("mesh");
  m.path = file_path.parent_path() / m.file;
  if (!std::filesystem::is_regular_file(m.path)) r.fail("mesh", "mesh file not found: " + m.path.string());
  m.units = r.choice("units", {"m", "cm", "mm", "in"}, m.units);
  m.scale = r.real("scale", m.scale);
  if (!(m.scale > 0.0)) r.fail("scale", "must be positive");
  m.translate = r.vec("translate", d, m.translate);
  if (const toml::table* rot = r.subtable("rotate")) {
    Reader rr(*rot, r.key("rotate"), file);
    if (d == 3) {
      m.rotate_axis = rr.vec("axis", 3);
      if (m.rotate_axis[0] == 0.0 && m.rotate_axis[1] == 0.0 && m.rotate_axis[2] == 0.0) rr.fail("axis", "must not be zero");
    }
    m.rotate_angle = rr.real("angle");
    m.rotate_center = rr.vec("center", d, m.rotate_center);
    rr.finish();
  }
  if (with_role) m.role = r.choice("role", {"solid", "container"}, m.role);
  if (d == 2) {
    if (const toml::table* sl = r.subtable("slice")) {
      Reader sr(*sl, r.key("slice"), file);
      m.slice_normal = sr.vec("normal", 3, m.slice_normal);
      if (m.slice_normal[0] == 0.0 && m.slice_normal[1] == 0.0 && m.slice_normal[2] == 0.0) sr.fail("normal", "must not be zero");
      m.slice_offset = sr.real("offset", m.slice_offset);
      sr.finish();
    }
  } else if (r.has("slice")) {
    r.fail("slice", "only a 2D scene cuts a mesh by a plane");
  }
  return m;
}

Vec3 unit_axis(Reader& r, const std::string& k, std::optional<Vec3> fallback) {
  Vec3 a = r.vec(k, 3, fallback);
  const Real n = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  if (!(n > 0.0)) r.fail(k, "must not be zero");
  for (auto& c : a) c /= n;
  return a;
}

// The shape keys of a [[wall]] or a [[body]] (interfaces.md: Shapes).
void parse_solid_shape(Reader& r, int d, const std::filesystem::path& file_path, WallSpec& w, bool body) {
  w.shape = body ? r.string("shape") : r.string("shape", "tank");
  const std::vector<std::string> shapes = body ? std::vector<std::string>{"box", "cylinder", "annulus", "mesh"}
                                               : std::vector<std::string>{"tank", "box", "cylinder", "annulus", "mesh"};
  if (std::find(shapes.begin(), shapes.end(), w.shape) == shapes.end())
    r.fail("shape", "\"" + w.shape + "\" is not one of " + join(shapes) + (body && w.shape == "tank" ? " (a tank is a static wall)" : ""));
  if (w.shape == "mesh") {
    w.mesh = parse_mesh_shape(r, d, file_path, true);
    w.role = w.mesh->role;
  } else if (w.shape == "cylinder" || w.shape == "annulus") {
    if (w.shape == "cylinder") {
      w.role = r.choice("role", {"solid", "container"}, w.role);
      w.radius = r.real("radius");
      if (!(w.radius > 0.0)) r.fail("radius", "must be positive");
    } else {
      w.role = "container";  // the annulus is the fluid's region; its material lies outside it
      w.inner_radius = r.real("inner_radius");
      w.outer_radius = r.real("outer_radius");
      if (!(w.inner_radius > 0.0)) r.fail("inner_radius", "must be positive (a cylinder container has no inner surface)");
      if (!(w.outer_radius > w.inner_radius)) r.fail("outer_radius", "must exceed inner_radius");
    }
    w.center = r.vec("center", d);
    w.placement = r.choice("placement", {"lattice", "rings"}, w.placement);
    if (d == 3) {
      if (w.placement == "rings") r.fail("placement", "\"rings\" is available in 2D only");
      w.axis = unit_axis(r, "axis", w.axis);
      w.length = r.real("length");
      if (!(w.length > 0.0)) r.fail("length", "must be positive");
    }
  } else {
    if (w.shape == "box") w.role = r.choice("role", {"solid", "container"}, w.role);
    parse_box(r, d, w.min, w.max);
  }
}

// A motion table: a header `time,angle` (degrees) or `time,x,y[,z]` (metres), then rows with
// strictly increasing times.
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

// motion = { type = ..., ... } (interfaces.md: Motions). Angles in degrees, rates in rpm or rad/s;
// stored in radians and rad/s.
MotionSpec parse_motion(Reader& r, int d, const std::filesystem::path& file_path) {
  MotionSpec m;
  m.type = r.choice("type", {"rotation", "translation", "oscillation", "table", "free_rotation"});
  const Real deg = std::numbers::pi / 180.0;
  auto rate = [&](bool required) {
    const auto rpm = r.optional_real("rpm");
    const auto omega = r.optional_real("omega");
    if (rpm && omega) r.fail("omega", "give rpm or omega, not both");
    if (!rpm && !omega && required) r.fail("rpm", "required key is missing (or omega [rad/s])");
    return rpm ? *rpm * 2.0 * std::numbers::pi / 60.0 : omega.value_or(0.0);
  };
  const bool rotates = m.type == "rotation" || m.type == "free_rotation" || m.type == "table";
  m.center = r.vec("center", d, rotates && m.type != "table" ? std::nullopt : std::optional<Vec3>(Vec3{0.0, 0.0, 0.0}));
  if (rotates && d == 3) m.axis = unit_axis(r, "axis", m.axis);
  if (m.type == "rotation") {
    m.omega = rate(true);
    m.ramp_time = r.real("ramp_time", 0.0);
    require(m.ramp_time >= 0.0, r, "ramp_time", "must be >= 0 [s]");
    m.angle = r.real("angle", 0.0) * deg;
  } else if (m.type == "free_rotation") {
    m.omega = rate(false);
    m.inertia = r.real("inertia");
    require(m.inertia > 0.0, r, "inertia", d == 2 ? "must be positive [kg m^2 per metre of depth]" : "must be positive [kg m^2]");
    m.torque = r.real("torque", 0.0);
    m.angle = r.real("angle", 0.0) * deg;
  } else if (m.type == "translation") {
    m.velocity = r.vec("velocity", d);
  } else if (m.type == "oscillation") {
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

}  // namespace

Scene parse_scene_text(const std::string& text, const std::filesystem::path& file_path,
                       const std::vector<std::string>& overrides) {
  const std::string file = file_path.string();
  toml::table root;
  try {
    root = toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << "line " << e.source().begin.line << ", column " << e.source().begin.column << ": " << e.description();
    throw InputError(file, "(syntax)", "malformed TOML at " + os.str());
  }
  for (const auto& o : overrides) apply_override(root, o, file);

  Scene s;
  s.file = file_path;
  Reader top(root, "", file);

  const toml::table* sim = top.subtable("simulation");
  if (!sim) top.fail("simulation", "required table is missing");
  Reader sim_r(*sim, "simulation", file);
  parse_simulation(sim_r, s, file_path);
  sim_r.finish();
  const int d = s.simulation.dimension;

  toml::table empty;
  const toml::table* fluid = top.subtable("fluid");
  Reader fluid_r(fluid ? *fluid : empty, "fluid", file);
  parse_fluid(fluid_r, s);
  fluid_r.finish();

  const toml::table* mps = top.subtable("mps");
  Reader mps_r(mps ? *mps : empty, "mps", file);
  parse_mps(mps_r, s);
  mps_r.finish();

  const toml::table* sph = top.subtable("sph");
  Reader sph_r(sph ? *sph : empty, "sph", file);
  parse_sph(sph_r, s);
  sph_r.finish();

  if (top.has("pump")) top.fail("pump", "the parametric pump is planned and not available yet");

  const Real l0 = s.simulation.spacing;
  const Real tol = 1e-9 * std::max<Real>(1.0, l0);

  if (const toml::array* regions = array_of_tables(top, root, "fluid_region")) {
    for (std::size_t i = 0; i < regions->size(); ++i) {
      Reader r(*regions->get(i)->as_table(), "fluid_region[" + std::to_string(i) + "]", file);
      FluidRegion fr;
      fr.shape = r.string("shape", "box");
      if (fr.shape != "box" && fr.shape != "mesh" && fr.shape != "cylinder" && fr.shape != "annulus")
        r.fail("shape", "\"" + fr.shape + "\" is not one of \"box\", \"cylinder\", \"annulus\", \"mesh\"");
      if (fr.shape == "mesh") {
        fr.mesh = parse_mesh_shape(r, d, file_path, false);
      } else if (fr.shape == "cylinder" || fr.shape == "annulus") {
        fr.center = r.vec("center", d);
        if (fr.shape == "cylinder") {
          fr.outer_radius = r.real("radius");
          if (!(fr.outer_radius > 0.0)) r.fail("radius", "must be positive");
        } else {
          fr.inner_radius = r.real("inner_radius");
          fr.outer_radius = r.real("outer_radius");
          if (!(fr.inner_radius >= 0.0)) r.fail("inner_radius", "must not be negative");
          if (!(fr.outer_radius > fr.inner_radius)) r.fail("outer_radius", "must exceed inner_radius");
        }
        fr.placement = r.choice("placement", {"lattice", "rings"}, fr.placement);
        if (d == 3 && fr.placement == "rings") r.fail("placement", "\"rings\" is available in 2D only");
        if (d == 3) {
          fr.axis = r.vec("axis", 3, fr.axis);
          const Real n = std::sqrt(fr.axis[0] * fr.axis[0] + fr.axis[1] * fr.axis[1] + fr.axis[2] * fr.axis[2]);
          if (!(n > 0.0)) r.fail("axis", "must not be zero");
          for (auto& c : fr.axis) c /= n;
          fr.length = r.real("length");
          if (!(fr.length > 0.0)) r.fail("length", "must be positive");
        }
        for (int a = 0; a < 3; ++a) {  // bounding box
          const Real half = a >= d ? 0.0
                            : d == 2 ? fr.outer_radius
                                     : fr.outer_radius * std::sqrt(std::max(0.0, 1.0 - fr.axis[a] * fr.axis[a])) +
                                           0.5 * fr.length * std::abs(fr.axis[a]);
          fr.min[a] = fr.center[a] - half;
          fr.max[a] = fr.center[a] + half;
        }
      } else {
        parse_box(r, d, fr.min, fr.max);
        for (int a = 0; a < d; ++a)
          if (fr.max[a] - fr.min[a] < l0 * (1.0 - 1e-9))
            r.fail("max", "region thinner than one spacing along axis " + std::to_string(a) + ": it holds no particle");
      }
      r.finish();
      s.fluid_regions.push_back(fr);
    }
  }
  if (s.fluid_regions.empty()) top.fail("fluid_region", "at least one [[fluid_region]] is required");

  if (const toml::array* walls = array_of_tables(top, root, "wall")) {
    for (std::size_t i = 0; i < walls->size(); ++i) {
      Reader r(*walls->get(i)->as_table(), "wall[" + std::to_string(i) + "]", file);
      WallSpec w;
      parse_solid_shape(r, d, file_path, w, false);
      r.finish();
      s.walls.push_back(w);
    }
  }

  if (const toml::array* bodies = array_of_tables(top, root, "body")) {
    std::set<std::string> names;
    for (std::size_t i = 0; i < bodies->size(); ++i) {
      Reader r(*bodies->get(i)->as_table(), "body[" + std::to_string(i) + "]", file);
      BodySpec b;
      b.name = r.string("name");
      require(!b.name.empty() && b.name.find_first_of(",: \t") == std::string::npos, r, "name",
              "must be non-empty, without commas, colons or blanks (it names timeseries columns)");
      if (!names.insert(b.name).second) r.fail("name", "duplicate body name \"" + b.name + "\"");
      parse_solid_shape(r, d, file_path, b.geometry, true);
      const toml::table* motion = r.subtable("motion");
      if (!motion) r.fail("motion", "required key is missing (e.g. motion = { type = \"rotation\", center = [0, 0], rpm = 60 })");
      Reader mr(*motion, r.key("motion"), file);
      b.motion = parse_motion(mr, d, file_path);
      mr.finish();
      r.finish();
      s.bodies.push_back(std::move(b));
    }
  }

  // Fluid regions must lie inside every tank (within its inner faces and below the top of its
  // walls) and must not overlap one another.
  for (std::size_t i = 0; i < s.fluid_regions.size(); ++i) {
    const auto& fr = s.fluid_regions[i];
    const std::string key = "fluid_region[" + std::to_string(i) + "]";
    for (std::size_t k = 0; k < s.walls.size(); ++k) {
      const auto& w = s.walls[k];
      if (fr.mesh || w.shape != "tank") continue;  // other walls: the builder removes fluid in and outside them
      bool inside = true;
      for (int a = 0; a < d; ++a)
        if (fr.min[a] < w.min[a] - tol || fr.max[a] > w.max[a] + tol) inside = false;
      if (!inside) {
        const bool disjoint = !boxes_overlap(fr.min, fr.max, w.min, w.max, d, 0.0);
        throw InputError(file, key + ".max",
                         std::string(disjoint ? "region lies outside" : "region overlaps the walls of") + " wall[" +
                             std::to_string(k) + "] (tank inner box " + format_vec(w.min, d) + " to " +
                             format_vec(w.max, d) + ")");
      }
    }
    for (std::size_t j = 0; j < i; ++j) {
      const auto& other = s.fluid_regions[j];
      if (fr.shape != "box" || other.shape != "box") continue;  // the builder drops fluid points that coincide
      if (boxes_overlap(fr.min, fr.max, other.min, other.max, d, tol))
        throw InputError(file, key + ".min", "region overlaps fluid_region[" + std::to_string(j) + "]");
    }
  }

  if (const toml::array* probes = array_of_tables(top, root, "probe")) {
    std::map<std::string, int> per_type;
    std::set<std::string> names;
    for (std::size_t i = 0; i < probes->size(); ++i) {
      Reader r(*probes->get(i)->as_table(), "probe[" + std::to_string(i) + "]", file);
      ProbeSpec p;
      p.type = r.string("type");
      if (p.type == "water_level" || p.type == "water_ring")
        r.fail("type", "\"" + p.type + "\" probes are planned and not available yet");
      if (p.type != "surge_front" && p.type != "pressure" && p.type != "body_load")
        r.fail("type", "\"" + p.type + "\" is not one of \"surge_front\", \"pressure\", \"body_load\"");
      const int k = per_type[p.type]++;
      p.name = r.string("name", p.type + std::to_string(k));
      require(!p.name.empty() && p.name.find(',') == std::string::npos, r, "name", "must be non-empty without commas");
      if (!names.insert(p.type + ":" + p.name).second) r.fail("name", "duplicate probe name \"" + p.name + "\"");
      if (p.type == "body_load") {
        p.body = r.string("body");
        const bool known = std::any_of(s.bodies.begin(), s.bodies.end(), [&](const BodySpec& b) { return b.name == p.body; });
        if (!known) r.fail("body", "no [[body]] is named \"" + p.body + "\"");
        if (!r.has("name")) p.name = p.body;
      } else if (p.type == "surge_front") {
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
      } else {
        p.position = r.vec("position", d);
        p.radius = r.optional_real("radius");
        if (p.radius) require(*p.radius > 0.0, r, "radius", "must be positive");
        const std::string expected = r.choice("expected", {"none", "hydrostatic"}, "none");
        p.hydrostatic = expected == "hydrostatic";
        p.settle_time = r.optional_real("settle_time");
        if (p.settle_time)
          require(*p.settle_time >= 0.0 && *p.settle_time < s.simulation.end_time, r, "settle_time",
                  "must be in [0, end_time)");
        p.noise_window = r.real("noise_window", 0.05);
        require(p.noise_window > 0.0, r, "noise_window", "must be positive");
      }
      r.finish();
      s.probes.push_back(p);
    }
  }
  top.finish();
  return s;
}

Scene load_scene(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string(), "(file)", "cannot open the scene file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_scene_text(text.str(), file, overrides);
}

std::string resolved_scene_toml(const Scene& s) {
  const int d = s.simulation.dimension;
  auto vec = [d](const Vec3& v) {
    toml::array a;
    for (int i = 0; i < d; ++i) a.push_back(v[i]);
    return a;
  };
  toml::table root;
  const auto& sim = s.simulation;
  root.insert("simulation", toml::table{{"name", sim.name},
                                        {"method", sim.method},
                                        {"dimension", sim.dimension},
                                        {"spacing", sim.spacing},
                                        {"end_time", sim.end_time},
                                        {"cfl", sim.cfl},
                                        {"dt_max", sim.dt_max},
                                        {"output_interval", sim.output_interval},
                                        {"timeseries_interval", sim.timeseries_interval},
                                        {"speed_limit", sim.speed_limit}});
  root.insert("fluid", toml::table{{"density", s.fluid.density},
                                   {"kinematic_viscosity", s.fluid.kinematic_viscosity},
                                   {"gravity", vec(s.fluid.gravity)}});
  const auto& m = s.mps;
  root.insert("mps", toml::table{{"kernel", m.kernel},
                                 {"radius_density", m.radius_density},
                                 {"radius_gradient", m.radius_gradient},
                                 {"radius_laplacian", m.radius_laplacian},
                                 {"source", m.source},
                                 {"source_beta", m.source_beta},
                                 {"source_gamma", m.source_gamma},
                                 {"source_relaxation", m.source_relaxation},
                                 {"surface_threshold", m.surface_threshold},
                                 {"collision_distance", m.collision_distance},
                                 {"wall_collision_distance", m.wall_collision_distance},
                                 {"collision_restitution", m.collision_restitution},
                                 {"clamp_negative_pressure", m.clamp_negative_pressure},
                                 {"compressibility", m.compressibility},
                                 {"preconditioner", m.preconditioner},
                                 {"solver_tolerance", m.solver_tolerance},
                                 {"solver_max_iterations", m.solver_max_iterations}});
  const auto& sp = s.sph;
  root.insert("sph", toml::table{{"kernel", sp.kernel},
                                 {"smoothing_ratio", sp.smoothing_ratio},
                                 {"sound_speed", sp.sound_speed},
                                 {"artificial_viscosity", sp.artificial_viscosity},
                                 {"density_diffusion", sp.density_diffusion},
                                 {"density_diffusion_term", sp.density_diffusion_term},
                                 {"integrator", sp.integrator},
                                 {"verlet_steps", sp.verlet_steps}});
  auto mesh_table = [&](const MeshShape& ms, bool with_role) {
    toml::table t{{"shape", "mesh"}, {"mesh", ms.file}, {"units", ms.units}, {"scale", ms.scale}, {"translate", vec(ms.translate)}};
    if (ms.rotate_angle != 0.0) {
      toml::table rot{{"angle", ms.rotate_angle}, {"center", vec(ms.rotate_center)}};
      if (d == 3) {
        toml::array axis;
        for (Real c : ms.rotate_axis) axis.push_back(c);
        rot.insert("axis", axis);
      }
      t.insert("rotate", rot);
    }
    if (with_role) t.insert("role", ms.role);
    if (d == 2) {
      toml::array normal;
      for (Real c : ms.slice_normal) normal.push_back(c);
      t.insert("slice", toml::table{{"normal", normal}, {"offset", ms.slice_offset}});
    }
    return t;
  };
  toml::array regions;
  for (const auto& fr : s.fluid_regions)
    if (fr.mesh) {
      regions.push_back(mesh_table(*fr.mesh, false));
    } else if (fr.shape == "cylinder" || fr.shape == "annulus") {
      toml::table t{{"shape", fr.shape}, {"center", vec(fr.center)}, {"placement", fr.placement}};
      if (fr.shape == "cylinder") t.insert("radius", fr.outer_radius);
      else {
        t.insert("inner_radius", fr.inner_radius);
        t.insert("outer_radius", fr.outer_radius);
      }
      if (d == 3) {
        toml::array axis;
        for (Real c : fr.axis) axis.push_back(c);
        t.insert("axis", axis);
        t.insert("length", fr.length);
      }
      regions.push_back(t);
    } else {
      regions.push_back(toml::table{{"shape", fr.shape}, {"min", vec(fr.min)}, {"max", vec(fr.max)}});
    }
  root.insert("fluid_region", regions);
  auto axis_array = [](const Vec3& a) {
    toml::array t;
    for (Real c : a) t.push_back(c);
    return t;
  };
  auto solid_table = [&](const WallSpec& w) {
    if (w.mesh) return mesh_table(*w.mesh, true);
    if (w.shape == "cylinder" || w.shape == "annulus") {
      toml::table t{{"shape", w.shape}, {"center", vec(w.center)}, {"placement", w.placement}};
      if (w.shape == "cylinder") {
        t.insert("role", w.role);
        t.insert("radius", w.radius);
      } else {
        t.insert("inner_radius", w.inner_radius);
        t.insert("outer_radius", w.outer_radius);
      }
      if (d == 3) {
        t.insert("axis", axis_array(w.axis));
        t.insert("length", w.length);
      }
      return t;
    }
    if (w.shape == "box") return toml::table{{"shape", w.shape}, {"role", w.role}, {"min", vec(w.min)}, {"max", vec(w.max)}};
    return toml::table{{"shape", w.shape}, {"min", vec(w.min)}, {"max", vec(w.max)}};
  };
  if (!s.walls.empty()) {
    toml::array walls;
    for (const auto& w : s.walls) walls.push_back(solid_table(w));
    root.insert("wall", walls);
  }
  if (!s.bodies.empty()) {
    toml::array bodies;
    const Real deg = 180.0 / std::numbers::pi;
    for (const auto& b : s.bodies) {
      toml::table t = solid_table(b.geometry);
      t.insert("name", b.name);
      const MotionSpec& mo = b.motion;
      toml::table mt{{"type", mo.type}, {"center", vec(mo.center)}};
      if (d == 3 && mo.type != "translation") mt.insert("axis", axis_array(mo.axis));
      if (mo.type == "oscillation") mt.insert_or_assign("axis", vec(mo.axis));
      if (mo.type == "rotation") {
        mt.insert("omega", mo.omega);
        mt.insert("ramp_time", mo.ramp_time);
        mt.insert("angle", mo.angle * deg);
      } else if (mo.type == "free_rotation") {
        mt.insert("omega", mo.omega);
        mt.insert("inertia", mo.inertia);
        mt.insert("torque", mo.torque);
        mt.insert("angle", mo.angle * deg);
      } else if (mo.type == "translation") {
        mt.insert("velocity", vec(mo.velocity));
      } else if (mo.type == "oscillation") {
        mt.insert("amplitude", mo.amplitude);
        mt.insert("frequency", mo.frequency);
        mt.insert("phase", mo.phase * deg);
      } else {
        mt.insert("file", mo.path.string());
      }
      t.insert("motion", mt);
      bodies.push_back(t);
    }
    root.insert("body", bodies);
  }
  if (!s.probes.empty()) {
    toml::array probes;
    for (const auto& p : s.probes) {
      toml::table t{{"type", p.type}, {"name", p.name}};
      if (p.type == "body_load") {
        t.insert("body", p.body);
      } else if (p.type == "surge_front") {
        if (p.wall) t.insert("wall", *p.wall);
        t.insert("direction", p.direction);
        if (p.floor) t.insert("floor", *p.floor);
        if (p.column_width) t.insert("column_width", *p.column_width);
        if (!p.reference.empty()) t.insert("reference", p.reference);
      } else {
        t.insert("position", vec(p.position));
        if (p.radius) t.insert("radius", *p.radius);
        t.insert("expected", p.hydrostatic ? "hydrostatic" : "none");
        if (p.settle_time) t.insert("settle_time", *p.settle_time);
        t.insert("noise_window", p.noise_window);
      }
      probes.push_back(t);
    }
    root.insert("probe", probes);
  }
  std::ostringstream os;
  os << root << "\n";
  return os.str();
}

}  // namespace ringflow
