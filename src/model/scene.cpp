#include "model/scene.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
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
  if (top.has("pump")) top.fail("pump", "the parametric pump is planned and not available yet");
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
  if (s.fluid_regions.empty()) top.fail("fluid_region", "at least one [[fluid_region]] is required");
  each_table(top, root, "wall", file, [&](Reader& r) {
    WallSpec w;
    parse_solid_shape(r, d, file_path, w, false);
    s.walls.push_back(w);
  });
  std::set<std::string> body_names;
  each_table(top, root, "body", file, [&](Reader& r) { s.bodies.push_back(parse_body(r, d, file_path, body_names)); });
  check_regions(s, file);
  std::map<std::string, int> per_type;
  std::set<std::string> probe_names;
  each_table(top, root, "probe", file, [&](Reader& r) { s.probes.push_back(parse_probe(r, s, file_path, per_type, probe_names)); });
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
  toml::table root;
  root.insert("simulation", write_section(simulation_keys(), s.simulation, d));
  root.insert("fluid", write_section(fluid_keys(), s.fluid, d));
  root.insert("mps", write_section(mps_keys(), s.mps, d));
  root.insert("sph", write_section(sph_keys(), s.sph, d));
  toml::array regions;
  for (const auto& fr : s.fluid_regions) regions.push_back(write_fluid_region(fr, d));
  root.insert("fluid_region", regions);
  if (!s.walls.empty()) {
    toml::array walls;
    for (const auto& w : s.walls) walls.push_back(write_solid_shape(w, d));
    root.insert("wall", walls);
  }
  if (!s.bodies.empty()) {
    toml::array bodies;
    for (const auto& b : s.bodies) {
      toml::table t = write_solid_shape(b.geometry, d);
      t.insert("name", b.name);
      t.insert("motion", write_motion(b.motion, d));
      bodies.push_back(t);
    }
    root.insert("body", bodies);
  }
  if (!s.probes.empty()) {
    toml::array probes;
    for (const auto& p : s.probes) {
      probes.push_back(write_probe(p, d));
    }
    root.insert("probe", probes);
  }
  std::ostringstream os;
  os << root << "\n";
  return os.str();
}

}  // namespace ringflow
