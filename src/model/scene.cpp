#include "model/scene.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <cstdio>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "core/format.hpp"
#include "kernels/sph_kernels.hpp"
#include "model/keys.hpp"
#include "model/overrides.hpp"
#include "model/reader.hpp"
#include "model/motions.hpp"
#include "model/shapes.hpp"

namespace ringflow {

Real SphParams::support_radius() const { return kernels::sph_support_ratio(kernel) * smoothing_ratio; }

bool BodySpec::moves() const { return ringflow::moves(motion); }

Real Scene::operator_radius() const { return simulation.method == Method::Sph ? sph.support_radius() : mps.largest_radius(); }

Real MpsParams::largest_radius() const {
  return std::max({radius_density, radius_gradient, radius_laplacian});
}

namespace {

using namespace model_detail;

bool boxes_overlap(const Vec3& amin, const Vec3& amax, const Vec3& bmin, const Vec3& bmax, int d, Real tol) {
  for (int a = 0; a < d; ++a)
    if (amax[a] <= bmin[a] + tol || bmax[a] <= amin[a] + tol) return false;
  return true;
}

}  // namespace

namespace {

toml::table parse_toml(const std::string& text, const std::string& file, const std::vector<std::string>& overrides) {
  toml::table root;
  try {
    root = toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << "line " << e.source().begin.line << ", column " << e.source().begin.column << ": " << e.description();
    throw InputError(file, "(syntax)", "malformed TOML at " + os.str());
  }
  for (const auto& o : overrides) apply_override(root, o, file);
  return root;
}

// [simulation] (required), [fluid], [mps], [sph] (optional: an absent table is all defaults).
void parse_sections(Reader& top, Scene& s, const std::filesystem::path& file_path) {
  const std::string file = file_path.string();
  const toml::table* sim = top.subtable("simulation");
  if (!sim) top.fail("simulation", "required table is missing");
  Reader sim_r(*sim, "simulation", file);
  read_simulation(sim_r, s.simulation, file_path.stem().string());
  sim_r.finish();
  const int d = s.simulation.dimension;
  const toml::table empty;
  auto section = [&](const char* name, auto&& read) {
    const toml::table* t = top.subtable(name);
    Reader r(t ? *t : empty, name, file);
    read(r);
    r.finish();
  };
  section("fluid", [&](Reader& r) { read_fluid(r, s.fluid, d); });
  section("mps", [&](Reader& r) {
    r.set_notes(&s.notes);
    read_mps(r, s.mps, d);
  });
  section("sph", [&](Reader& r) { read_sph(r, s.sph, d); });
}

// [pump]: the design keys (defaults: PumpParams), the water, the speeds; checked against the
// spacing (blades >= 3 l0, tip gap >= 2 l0: docs/pump.md) and expanded into the casing (a
// container wall, or a body when it spins), the impeller body, the water and the probes.
void read_pump(Reader& r, Scene& s) {
  const int d = s.simulation.dimension;
  const Real l0 = s.simulation.spacing;
  PumpSpec spec;
  PumpParams& p = spec.design;
  p.blades = r.integer("blades", p.blades);
  p.eccentricity = r.real("eccentricity", p.eccentricity);
  p.impeller_radius = r.real("impeller_radius", p.impeller_radius);
  p.hub_radius = r.real("hub_radius", p.hub_radius);
  p.casing_radius = r.real("casing_radius", p.casing_radius);
  p.length = r.real("length", p.length);
  p.blade_thickness = r.real("blade_thickness", p.blade_thickness);
  p.blade_angle = r.real("blade_angle", p.blade_angle);
  p.clearance = r.real("clearance", p.clearance);
  if (const auto problem = check_pump(p)) r.fail(problem->key, problem->reason);
  char why[160];
  std::snprintf(why, sizeof why, "%.4g m is %.2f spacings; the blades need at least 3 (l0 = %.4g m)", p.blade_thickness,
                p.blade_thickness / l0, l0);
  require(p.blade_thickness >= 3.0 * l0 * (1.0 - 1e-9), r, "blade_thickness", why);
  std::snprintf(why, sizeof why, "the tip gap (casing_radius - impeller_radius - eccentricity) is %.4g m, %.2f spacings; it needs at least 2 (l0 = %.4g m)",
                p.tip_gap(), p.tip_gap() / l0, l0);
  require(p.tip_gap() >= 2.0 * l0 * (1.0 - 1e-9), r, "eccentricity", why);
  spec.fill = r.optional_real("fill");
  spec.fill_level = r.optional_real("fill_level");
  if (spec.fill && spec.fill_level) r.fail("fill_level", "give fill or fill_level, not both");
  if (!spec.fill && !spec.fill_level) spec.fill = 0.7;
  if (spec.fill) {
    require(*spec.fill > 0.0 && *spec.fill < 1.0, r, "fill", "must be in (0, 1): the water's share of the free casing volume");
    spec.level = pump_fill_level(p, *spec.fill, l0, d);
  } else {
    require(std::abs(*spec.fill_level) < p.casing_radius, r, "fill_level", "must lie inside the casing (|y| < casing_radius)");
    spec.level = std::round(*spec.fill_level / l0) * l0;  // on a lattice row boundary
  }
  require(spec.level > -p.casing_radius + l0, r, spec.fill ? "fill" : "fill_level", "leaves no water at this spacing");
  spec.rpm = r.real("rpm", spec.rpm);
  require(spec.rpm > 0.0, r, "rpm", "must be positive [rev/min]");
  spec.ramp_time = r.real("ramp_time", spec.ramp_time);
  require(spec.ramp_time >= 0.0, r, "ramp_time", "must be >= 0 [s]");
  spec.casing_rpm = r.real("casing_rpm", spec.casing_rpm);
  for (const auto& b : s.bodies)
    if (b.name == "impeller" || b.name == "casing")
      throw InputError(s.file_label(), "pump", "[pump] adds the bodies \"impeller\" and \"casing\"; a [[body]] is named \"" + b.name + "\" too");
  spec.mesh_dir = pump_mesh_dir(p);

  const Real rad_per_rpm = 2.0 * std::numbers::pi / 60.0;
  auto mesh = [&](const char* file, Role role) {
    WallSpec w;
    w.shape = ShapeKind::Mesh;
    MeshShape m;
    m.file = (spec.mesh_dir / file).string();
    m.path = spec.mesh_dir / file;
    m.role = role;
    w.mesh = m;  // 2D: the default slice, z = 0 (mid-length)
    w.role = role;
    return w;
  };
  auto rotation = [&](const Vec3& centre, Real rpm) {
    MotionSpec m;
    m.type = MotionType::Rotation;
    m.center = centre;
    m.axis = {0.0, 0.0, 1.0};
    m.omega = rpm * rad_per_rpm;
    m.ramp_time = spec.ramp_time;
    return m;
  };
  spec.first_wall = s.walls.size();
  spec.first_body = s.bodies.size();
  if (spec.casing_rpm == 0.0) {
    s.walls.push_back(mesh("casing.stl", Role::Container));
  } else {
    BodySpec casing;
    casing.name = "casing";
    casing.geometry = mesh("casing.stl", Role::Container);
    casing.motion = rotation({0.0, 0.0, 0.0}, spec.casing_rpm);
    s.bodies.push_back(casing);
  }
  BodySpec impeller;
  impeller.name = "impeller";
  impeller.geometry = mesh("impeller.stl", Role::Solid);
  impeller.motion = rotation({p.eccentricity, 0.0, 0.0}, spec.rpm);
  s.bodies.push_back(impeller);
  spec.walls = s.walls.size() - spec.first_wall;
  spec.bodies = s.bodies.size() - spec.first_body;
  // The still water: the casing below the level, on the global lattice (the box's corner on it);
  // the builder removes what lies outside the casing or inside the impeller.
  spec.first_region = s.fluid_regions.size();
  FluidRegion water;
  water.shape = ShapeKind::Box;
  const Real n = std::ceil(p.casing_radius / l0) * l0;
  const Real half = std::ceil((0.5 * p.length + p.clearance) / l0) * l0;
  water.min = {-n, -n, d == 3 ? -half : 0.0};
  water.max = {n, spec.level, d == 3 ? half : 0.0};
  s.fluid_regions.push_back(water);
  spec.regions = 1;
  s.pump = spec;
}

// The probes [pump] adds: body_load "impeller" (and "casing" when it spins), water_ring "ring".
void add_pump_probes(Scene& s, std::map<std::string, int>& per_type, std::set<std::string>& names) {
  PumpSpec& spec = *s.pump;
  const PumpParams& p = spec.design;
  spec.first_probe = s.probes.size();
  auto add = [&](ProbeSpec q) {
    const std::string type = str(name_of(q.type));
    ++per_type[type];
    if (!names.insert(type + ":" + q.name).second)
      throw InputError(s.file_label(), "probe", "[pump] adds the " + type + " probe \"" + q.name + "\"; another probe has that name");
    s.probes.push_back(q);
  };
  for (const auto& b : s.bodies)
    if (b.name == "impeller" || (b.name == "casing" && spec.casing_rpm != 0.0)) {
      ProbeSpec q;
      q.type = ProbeType::BodyLoad;
      q.body = q.name = b.name;
      add(q);
    }
  ProbeSpec ring;
  ring.type = ProbeType::WaterRing;
  ring.name = "ring";
  ring.casing_radius = p.casing_radius;
  ring.cavity_length = p.length + 2.0 * p.clearance;
  ring.body = "impeller";
  ring.impeller = p;
  add(ring);
  spec.probes = s.probes.size() - spec.first_probe;
}

// Calls parse(reader, i) for each table of the array of tables `name` (none when absent).
template <class F>
void each_table(Reader& top, const toml::table& root, const std::string& name, const std::string& file, F&& parse) {
  if (const toml::array* tables = array_of_tables(top, root, name))
    for (std::size_t i = 0; i < tables->size(); ++i) {
      Reader r(*tables->get(i)->as_table(), name + "[" + std::to_string(i) + "]", file);
      parse(r);
      r.finish();
    }
}

BodySpec parse_body(Reader& r, int d, const std::filesystem::path& file_path, std::set<std::string>& names) {
  BodySpec b;
  b.name = r.string("name");
  require(!b.name.empty() && b.name.find_first_of(",: \t") == std::string::npos, r, "name",
          "must be non-empty, without commas, colons or blanks (it names timeseries columns)");
  if (!names.insert(b.name).second) r.fail("name", "duplicate body name \"" + b.name + "\"");
  parse_solid_shape(r, d, file_path, b.geometry, true);
  const toml::table* motion = r.subtable("motion");
  if (!motion) r.fail("motion", "required key is missing (e.g. motion = { type = \"rotation\", center = [0, 0], rpm = 60 })");
  Reader mr(*motion, r.key("motion"), file_path.string());
  b.motion = parse_motion(mr, d, file_path);
  mr.finish();
  return b;
}

// Fluid regions must lie inside every tank (within its inner faces and below the top of its
// walls) and must not overlap one another.
void check_regions(const Scene& s, const std::string& file) {
  const int d = s.simulation.dimension;
  const Real tol = 1e-9 * std::max<Real>(1.0, s.simulation.spacing);
  for (std::size_t i = 0; i < s.fluid_regions.size(); ++i) {
    const auto& fr = s.fluid_regions[i];
    const std::string key = "fluid_region[" + std::to_string(i) + "]";
    for (std::size_t k = 0; k < s.walls.size(); ++k) {
      const auto& w = s.walls[k];
      if (fr.mesh || w.shape != ShapeKind::Tank) continue;  // other walls: the builder removes fluid in and outside them
      bool inside = true;
      for (int a = 0; a < d; ++a)
        if (fr.min[a] < w.min[a] - tol || fr.max[a] > w.max[a] + tol) inside = false;
      if (!inside) {
        const bool disjoint = !boxes_overlap(fr.min, fr.max, w.min, w.max, d, 0.0);
        throw InputError(file, key + ".max",
                         std::string(disjoint ? "region lies outside" : "region overlaps the walls of") + " wall[" +
                             std::to_string(k) + "] (tank inner box " + format_vector(w.min, d, "[]") + " to " +
                             format_vector(w.max, d, "[]") + ")");
      }
    }
    for (std::size_t j = 0; j < i; ++j) {
      const auto& other = s.fluid_regions[j];
      if (fr.shape != ShapeKind::Box || other.shape != ShapeKind::Box) continue;  // the builder drops fluid points that coincide
      if (boxes_overlap(fr.min, fr.max, other.min, other.max, d, tol))
        throw InputError(file, key + ".min", "region overlaps fluid_region[" + std::to_string(j) + "]");
    }
  }
}

}  // namespace

Scene parse_scene_text(const std::string& text, const std::filesystem::path& file_path,
                       const std::vector<std::string>& overrides) {
  const std::string file = file_path.string();
  const toml::table root = parse_toml(text, file, overrides);
  Scene s;
  s.file = file_path;
  Reader top(root, "", file);
  parse_sections(top, s, file_path);
  const int d = s.simulation.dimension;
  each_table(top, root, "fluid_region", file,
             [&](Reader& r) { s.fluid_regions.push_back(parse_fluid_region(r, d, file_path, s.simulation.spacing)); });
  if (s.fluid_regions.empty() && !top.has("pump"))
    top.fail("fluid_region", "at least one [[fluid_region]] is required (or a [pump], which brings its water)");
  each_table(top, root, "wall", file, [&](Reader& r) {
    WallSpec w;
    parse_solid_shape(r, d, file_path, w, false);
    s.walls.push_back(w);
  });
  std::set<std::string> body_names;
  each_table(top, root, "body", file, [&](Reader& r) { s.bodies.push_back(parse_body(r, d, file_path, body_names)); });
  if (const toml::table* pump = top.subtable("pump")) {
    Reader r(*pump, "pump", file);
    read_pump(r, s);
    r.finish();
  }
  check_regions(s, file);
  std::map<std::string, int> per_type;
  std::set<std::string> probe_names;
  if (s.pump) add_pump_probes(s, per_type, probe_names);
  each_table(top, root, "probe", file, [&](Reader& r) { s.probes.push_back(parse_probe(r, s, file_path, per_type, probe_names)); });
  top.finish();
  return s;
}

Scene load_scene(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  // A scene is a text file of a few kB: a directory, a device (/dev/zero) or a huge file is not one.
  constexpr std::uintmax_t kMaxSceneBytes = 16u << 20;
  std::error_code ec;
  const auto status = std::filesystem::status(file, ec);
  if (!ec && std::filesystem::exists(status)) {
    if (std::filesystem::is_directory(status)) throw InputError(file.string(), "(file)", "is a directory, not a scene file");
    if (!std::filesystem::is_regular_file(status))
      throw InputError(file.string(), "(file)", "is not a regular file (a device or a pipe), not a scene file");
    if (std::filesystem::file_size(file, ec) > kMaxSceneBytes)
      throw InputError(file.string(), "(file)", "is larger than 16 MiB, too large for a scene file");
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string(), "(file)", "cannot open the scene file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_scene_text(text.str(), file, overrides);
}

std::string resolved_scene_toml(const Scene& s) {
  const int d = s.simulation.dimension;
  toml::table root;
  root.insert("simulation", write_section(simulation_keys(), s.simulation, d));
  root.insert("fluid", write_section(fluid_keys(), s.fluid, d));
  root.insert("mps", write_section(mps_keys(), s.mps, d));
  root.insert("sph", write_section(sph_keys(), s.sph, d));
  // [pump] is written as the section it came from; what it added to the lists is left out.
  auto generated = [&](std::size_t i, std::size_t PumpSpec::*first, std::size_t PumpSpec::*count) {
    return s.pump && i >= (*s.pump).*first && i < (*s.pump).*first + (*s.pump).*count;
  };
  toml::array regions;
  for (std::size_t i = 0; i < s.fluid_regions.size(); ++i)
    if (!generated(i, &PumpSpec::first_region, &PumpSpec::regions)) regions.push_back(write_fluid_region(s.fluid_regions[i], d));
  if (!regions.empty()) root.insert("fluid_region", regions);
  toml::array walls;
  for (std::size_t i = 0; i < s.walls.size(); ++i)
    if (!generated(i, &PumpSpec::first_wall, &PumpSpec::walls)) walls.push_back(write_solid_shape(s.walls[i], d));
  if (!walls.empty()) root.insert("wall", walls);
  toml::array bodies;
  for (std::size_t i = 0; i < s.bodies.size(); ++i) {
    if (generated(i, &PumpSpec::first_body, &PumpSpec::bodies)) continue;
    const BodySpec& b = s.bodies[i];
    toml::table t = write_solid_shape(b.geometry, d);
    t.insert("name", b.name);
    t.insert("motion", write_motion(b.motion, d));
    bodies.push_back(t);
  }
  if (!bodies.empty()) root.insert("body", bodies);
  toml::array probes;
  for (std::size_t i = 0; i < s.probes.size(); ++i)
    if (!generated(i, &PumpSpec::first_probe, &PumpSpec::probes)) probes.push_back(write_probe(s.probes[i], d));
  if (!probes.empty()) root.insert("probe", probes);
  if (s.pump) {
    const PumpSpec& sp = *s.pump;
    const PumpParams& p = sp.design;
    toml::table t{{"blades", p.blades},
                  {"eccentricity", p.eccentricity},
                  {"impeller_radius", p.impeller_radius},
                  {"hub_radius", p.hub_radius},
                  {"casing_radius", p.casing_radius},
                  {"length", p.length},
                  {"blade_thickness", p.blade_thickness},
                  {"blade_angle", p.blade_angle},
                  {"clearance", p.clearance},
                  {"rpm", sp.rpm},
                  {"ramp_time", sp.ramp_time},
                  {"casing_rpm", sp.casing_rpm}};
    if (sp.fill) t.insert("fill", *sp.fill);
    else t.insert("fill_level", *sp.fill_level);
    root.insert("pump", t);
  }
  std::ostringstream os;
  os << root << "\n";
  return os.str();
}

}  // namespace ringflow
