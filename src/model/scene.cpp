#include "model/scene.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <toml++/toml.h>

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

std::string format_vec(const Vec3& v, int d) {
  std::ostringstream os;
  os << "[" << v[0] << ", " << v[1];
  if (d == 3) os << ", " << v[2];
  os << "]";
  return os.str();
}

bool boxes_overlap(const Vec3& amin, const Vec3& amax, const Vec3& bmin, const Vec3& bmax, int d, Real tol) {
  for (int a = 0; a < d; ++a)
    if (amax[a] <= bmin[a] + tol || bmax[a] <= amin[a] + tol) return false;
  return true;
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
  read_simulation(sim_r, s.simulation, file_path.stem().string());
  sim_r.finish();
  const int d = s.simulation.dimension;

  toml::table empty;
  const toml::table* fluid = top.subtable("fluid");
  Reader fluid_r(fluid ? *fluid : empty, "fluid", file);
  read_fluid(fluid_r, s.fluid, d);
  fluid_r.finish();

  const toml::table* mps = top.subtable("mps");
  Reader mps_r(mps ? *mps : empty, "mps", file);
  read_mps(mps_r, s.mps, d);
  mps_r.finish();

  const toml::table* sph = top.subtable("sph");
  Reader sph_r(sph ? *sph : empty, "sph", file);
  read_sph(sph_r, s.sph, d);
  sph_r.finish();

  if (top.has("pump")) top.fail("pump", "the parametric pump is planned and not available yet");

  const Real l0 = s.simulation.spacing;
  const Real tol = 1e-9 * std::max<Real>(1.0, l0);

  if (const toml::array* regions = array_of_tables(top, root, "fluid_region")) {
    for (std::size_t i = 0; i < regions->size(); ++i) {
      Reader r(*regions->get(i)->as_table(), "fluid_region[" + std::to_string(i) + "]", file);
      FluidRegion fr = parse_fluid_region(r, d, file_path, l0);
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
      if (fr.mesh || w.shape != ShapeKind::Tank) continue;  // other walls: the builder removes fluid in and outside them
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
      if (fr.shape != ShapeKind::Box || other.shape != ShapeKind::Box) continue;  // the builder drops fluid points that coincide
      if (boxes_overlap(fr.min, fr.max, other.min, other.max, d, tol))
        throw InputError(file, key + ".min", "region overlaps fluid_region[" + std::to_string(j) + "]");
    }
  }

  if (const toml::array* probes = array_of_tables(top, root, "probe")) {
    std::map<std::string, int> per_type;
    std::set<std::string> names;
    for (std::size_t i = 0; i < probes->size(); ++i) {
      Reader r(*probes->get(i)->as_table(), "probe[" + std::to_string(i) + "]", file);
      ProbeSpec p = parse_probe(r, s, file_path, per_type, names);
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
