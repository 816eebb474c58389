#include "model/scene.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <numbers>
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
  m.units = choose<LengthUnit>(r, "units", m.units);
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
  if (with_role) m.role = choose<Role>(r, "role", m.role);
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


// The shape keys of a [[wall]] or a [[body]] (interfaces.md: Shapes).
void parse_solid_shape(Reader& r, int d, const std::filesystem::path& file_path, WallSpec& w, bool body) {
  if (body) {
    const std::string hint = r.string("shape") == "tank" ? " (a tank is a static wall)" : "";
    w.shape = choose<ShapeKind>(r, "shape", std::nullopt, {ShapeKind::Box, ShapeKind::Cylinder, ShapeKind::Annulus, ShapeKind::Mesh},
                                hint);
  } else {
    w.shape = choose<ShapeKind>(r, "shape", ShapeKind::Tank);
  }
  if (w.shape == ShapeKind::Mesh) {
    w.mesh = parse_mesh_shape(r, d, file_path, true);
    w.role = w.mesh->role;
  } else if (w.shape == ShapeKind::Cylinder || w.shape == ShapeKind::Annulus) {
    if (w.shape == ShapeKind::Cylinder) {
      w.role = choose<Role>(r, "role", w.role);
      w.radius = r.real("radius");
      if (!(w.radius > 0.0)) r.fail("radius", "must be positive");
    } else {
      w.role = Role::Container;  // the annulus is the fluid's region; its material lies outside it
      w.inner_radius = r.real("inner_radius");
      w.outer_radius = r.real("outer_radius");
      if (!(w.inner_radius > 0.0)) r.fail("inner_radius", "must be positive (a cylinder container has no inner surface)");
      if (!(w.outer_radius > w.inner_radius)) r.fail("outer_radius", "must exceed inner_radius");
    }
    w.center = r.vec("center", d);
    w.placement = choose<ParticlePlacement>(r, "placement", w.placement);
    if (d == 3) {
      if (w.placement == ParticlePlacement::Rings) r.fail("placement", "\"rings\" is available in 2D only");
      w.axis = unit_axis(r, "axis", w.axis);
      w.length = r.real("length");
      if (!(w.length > 0.0)) r.fail("length", "must be positive");
    }
  } else {
    if (w.shape == ShapeKind::Box) w.role = choose<Role>(r, "role", w.role);
    parse_box(r, d, w.min, w.max);
  }
}

// A motion table: a header `time,angle` (degrees) or `time,x,y[,z]` (metres), then rows with
// strictly increasing times.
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
      FluidRegion fr;
      fr.shape = choose<ShapeKind>(r, "shape", ShapeKind::Box,
                                   {ShapeKind::Box, ShapeKind::Cylinder, ShapeKind::Annulus, ShapeKind::Mesh});
      if (fr.shape == ShapeKind::Mesh) {
        fr.mesh = parse_mesh_shape(r, d, file_path, false);
      } else if (fr.shape == ShapeKind::Cylinder || fr.shape == ShapeKind::Annulus) {
        fr.center = r.vec("center", d);
        if (fr.shape == ShapeKind::Cylinder) {
          fr.outer_radius = r.real("radius");
          if (!(fr.outer_radius > 0.0)) r.fail("radius", "must be positive");
        } else {
          fr.inner_radius = r.real("inner_radius");
          fr.outer_radius = r.real("outer_radius");
          if (!(fr.inner_radius >= 0.0)) r.fail("inner_radius", "must not be negative");
          if (!(fr.outer_radius > fr.inner_radius)) r.fail("outer_radius", "must exceed inner_radius");
        }
        fr.placement = choose<ParticlePlacement>(r, "placement", fr.placement);
        if (d == 3 && fr.placement == ParticlePlacement::Rings) r.fail("placement", "\"rings\" is available in 2D only");
        if (d == 3) {
          fr.axis = r.vec("axis", 3, fr.axis);
          const Real n = std::sqrt(fr.axis[0] * fr.axis[0] + fr.axis[1] * fr.axis[1] + fr.axis[2] * fr.axis[2]);
          if (!(n > 0.0)) r.fail("axis", "must not be zero");
          for (auto& c : fr.axis) c /= n;
          fr.length = r.real("length");
          if (!(fr.length > 0.0)) r.fail("length", "must be positive");
        }
        round_bounds(fr.center, fr.axis, fr.outer_radius, fr.length, d, fr.min, fr.max);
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
      ProbeSpec p;
      const std::string type = r.string("type");
      if (type == "water_level" || type == "water_ring")
        r.fail("type", "\"" + type + "\" probes are planned and not available yet");
      p.type = choose<ProbeType>(r, "type");
      const std::string type_name = str(name_of(p.type));
      const int k = per_type[type_name]++;
      p.name = r.string("name", type_name + std::to_string(k));
      require(!p.name.empty() && p.name.find(',') == std::string::npos, r, "name", "must be non-empty without commas");
      if (!names.insert(type_name + ":" + p.name).second) r.fail("name", "duplicate probe name \"" + p.name + "\"");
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
  root.insert("simulation", write_section(simulation_keys(), s.simulation, d));
  root.insert("fluid", write_section(fluid_keys(), s.fluid, d));
  root.insert("mps", write_section(mps_keys(), s.mps, d));
  root.insert("sph", write_section(sph_keys(), s.sph, d));
  auto mesh_table = [&](const MeshShape& ms, bool with_role) {
    toml::table t{{"shape", "mesh"}, {"mesh", ms.file}, {"units", str(name_of(ms.units))}, {"scale", ms.scale}, {"translate", vec(ms.translate)}};
    if (ms.rotate_angle != 0.0) {
      toml::table rot{{"angle", ms.rotate_angle}, {"center", vec(ms.rotate_center)}};
      if (d == 3) {
        toml::array axis;
        for (Real c : ms.rotate_axis) axis.push_back(c);
        rot.insert("axis", axis);
      }
      t.insert("rotate", rot);
    }
    if (with_role) t.insert("role", str(name_of(ms.role)));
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
    } else if (fr.shape == ShapeKind::Cylinder || fr.shape == ShapeKind::Annulus) {
      toml::table t{{"shape", str(name_of(fr.shape))}, {"center", vec(fr.center)}, {"placement", str(name_of(fr.placement))}};
      if (fr.shape == ShapeKind::Cylinder) t.insert("radius", fr.outer_radius);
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
      regions.push_back(toml::table{{"shape", str(name_of(fr.shape))}, {"min", vec(fr.min)}, {"max", vec(fr.max)}});
    }
  root.insert("fluid_region", regions);
  auto axis_array = [](const Vec3& a) {
    toml::array t;
    for (Real c : a) t.push_back(c);
    return t;
  };
  auto solid_table = [&](const WallSpec& w) {
    if (w.mesh) return mesh_table(*w.mesh, true);
    if (w.shape == ShapeKind::Cylinder || w.shape == ShapeKind::Annulus) {
      toml::table t{{"shape", str(name_of(w.shape))}, {"center", vec(w.center)}, {"placement", str(name_of(w.placement))}};
      if (w.shape == ShapeKind::Cylinder) {
        t.insert("role", str(name_of(w.role)));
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
    if (w.shape == ShapeKind::Box)
      return toml::table{{"shape", "box"}, {"role", str(name_of(w.role))}, {"min", vec(w.min)}, {"max", vec(w.max)}};
    return toml::table{{"shape", str(name_of(w.shape))}, {"min", vec(w.min)}, {"max", vec(w.max)}};
  };
  if (!s.walls.empty()) {
    toml::array walls;
    for (const auto& w : s.walls) walls.push_back(solid_table(w));
    root.insert("wall", walls);
  }
  if (!s.bodies.empty()) {
    toml::array bodies;
    for (const auto& b : s.bodies) {
      toml::table t = solid_table(b.geometry);
      t.insert("name", b.name);
      t.insert("motion", write_motion(b.motion, d));
      bodies.push_back(t);
    }
    root.insert("body", bodies);
  }
  if (!s.probes.empty()) {
    toml::array probes;
    for (const auto& p : s.probes) {
      toml::table t{{"type", str(name_of(p.type))}, {"name", p.name}};
      if (p.type == ProbeType::BodyLoad) {
        t.insert("body", p.body);
      } else if (p.type == ProbeType::SurgeFront) {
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
