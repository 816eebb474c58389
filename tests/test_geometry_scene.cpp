// Mesh shapes in scenes: `[[wall]] shape = "mesh"` (solid and container) and
// `[[fluid_region]] shape = "mesh"`, built on the scene's lattice through the geometry library.
#include <gtest/gtest.h>

#include <cmath>

#include "geometry/scene_meshes.hpp"
#include "model/scene.hpp"
#include "sim/scene_builder.hpp"
#include "test_util.hpp"

using namespace ringflow;

namespace {

BuiltScene build_scene_with_meshes(const Scene& scene) { return build_scene(scene, {}, geometry::scene_mesh_builder()); }
const std::string kBinary = RINGFLOW_BINARY;
const std::string kMeshes = std::string(RINGFLOW_SOURCE_DIR) + "/meshes/test/";
constexpr double kPi = 3.14159265358979323846;

std::string header(int d, double spacing) {
  std::ostringstream os;
  os << "[simulation]\nmethod = \"mps\"\ndimension = " << d << "\nspacing = " << spacing
     << "\nend_time = 0.004\noutput_interval = 0.0\n[fluid]\n" << (d == 3 ? "gravity = [0.0, -9.8, 0.0]\n" : "")
     << "[mps]\ncompressibility = 1e-7\n";
  return os.str();
}

// Half a cylinder of water (y < 0) in a cylindrical container, around a small sphere.
std::string container_scene() {
  return header(3, 0.004) +
         "[[fluid_region]]\nmin = [-0.03, -0.03, -0.04]\nmax = [0.03, 0.0, 0.04]\n"
         "[[wall]]\nshape = \"mesh\"\nmesh = \"" + kMeshes + "cylinder.stl\"\nrole = \"container\"\n"
         "[[wall]]\nshape = \"mesh\"\nmesh = \"" + kMeshes + "sphere.stl\"\nscale = 0.3\ntranslate = [0.0, -0.012, 0.0]\n";
}

struct CacheDir {
  std::filesystem::path dir = test::temp_dir("geo_scene_cache");
  CacheDir() { setenv("RINGFLOW_CACHE_DIR", dir.c_str(), 1); }
  ~CacheDir() {
    unsetenv("RINGFLOW_CACHE_DIR");
    std::filesystem::remove_all(dir);
  }
};

void expect_error(const std::string& text, const std::string& key, const std::string& reason) {
  try {
    parse_scene_text(text, "case.toml");
    ADD_FAILURE() << "no error for " << key;
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), key) << e.what();
    EXPECT_NE(e.reason().find(reason), std::string::npos) << e.what();
  }
}
}  // namespace

TEST(GeometryScene, MeshKeysAreValidated) {
  const std::string base = header(3, 0.004) + "[[fluid_region]]\nmin = [-0.02, -0.02, -0.02]\nmax = [0.02, 0.0, 0.02]\n";
  const std::string wall = "[[wall]]\nshape = \"mesh\"\nmesh = \"" + kMeshes + "cylinder.stl\"\n";
  expect_error(base + "[[wall]]\nshape = \"mesh\"\nmesh = \"absent.stl\"\n", "wall[0].mesh", "mesh file not found");
  expect_error(base + "[[wall]]\nshape = \"mesh\"\n", "wall[0].mesh", "required key is missing");
  expect_error(base + wall + "role = \"lid\"\n", "wall[0].role", "is not one of");
  expect_error(base + wall + "units = \"furlong\"\n", "wall[0].units", "is not one of");
  expect_error(base + wall + "scale = -1.0\n", "wall[0].scale", "must be positive");
  expect_error(base + wall + "slice = { normal = [0.0, 0.0, 1.0] }\n", "wall[0].slice", "only a 2D scene");
  expect_error(base + wall + "rotate = { axis = [0.0, 0.0, 1.0] }\n", "wall[0].rotate.angle", "required key is missing");
  expect_error(base + wall + "rotate = { angle = 10.0, axis = [0.0, 0.0, 1.0], spin = 1 }\n", "wall[0].rotate.spin", "unknown key");
  expect_error(base + wall + "colour = \"red\"\n", "wall[0].colour", "unknown key");
  expect_error(base + wall + "[[body]]\nname = \"x\"\nshape = \"mesh\"\n", "body[0].mesh", "required key is missing");
  expect_error(base + wall + "[[body]]\nname = \"x\"\nshape = \"mesh\"\nmesh = \"" + kMeshes + "cylinder.stl\"\n", "body[0].motion",
               "required key is missing");
  // The resolved scene keeps the mesh keys.
  const Scene s = parse_scene_text(base + wall + "units = \"mm\"\nscale = 2.0\nrotate = { angle = 30.0, axis = [1.0, 0.0, 0.0] }\nrole = \"container\"\n",
                                   "case.toml");
  ASSERT_TRUE(s.walls[0].mesh.has_value());
  const Scene again = parse_scene_text(resolved_scene_toml(s), "case.toml");
  ASSERT_TRUE(again.walls[0].mesh.has_value());
  EXPECT_EQ(again.walls[0].mesh->units, LengthUnit::Millimetre);
  EXPECT_EQ(again.walls[0].mesh->role, Role::Container);
  EXPECT_DOUBLE_EQ(again.walls[0].mesh->scale, 2.0);
  EXPECT_DOUBLE_EQ(again.walls[0].mesh->rotate_angle, 30.0);
  EXPECT_EQ(again.walls[0].mesh->rotate_axis, (Vec3{1.0, 0.0, 0.0}));
}

TEST(GeometryScene, ContainerMinusSolidBelowALevel) {
  CacheDir cache;
  const Scene scene = parse_scene_text(container_scene(), "case.toml");
  const BuiltScene b = build_scene(scene, {}, geometry::scene_mesh_builder());
  const ParticleSet& ps = b.particles;
  const std::size_t fluid = ps.count(ParticleKind::Fluid);
  // The box's lattice points inside the cylinder (axis (0.0011, 0.0009), r = 0.03) and outside the
  // sphere (r = 0.015 at (0.0004, -0.0122, 0.0003)): 1354, counted analytically.
  EXPECT_NEAR(static_cast<double>(fluid), 1354.0, 10.0);
  EXPECT_GT(ps.count(ParticleKind::Wall), 500u);
  EXPECT_GT(ps.count(ParticleKind::Dummy), 1000u);
  const Vec3 c{0.0013 * 0.3, -0.0007 * 0.3 - 0.012, 0.0011 * 0.3};
  Real min_gap = INFINITY;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (!is_fluid(ps.kind[i])) continue;
    EXPECT_LT(std::hypot(ps.x[i] - 0.0011, ps.y[i] - 0.0009), 0.03 + 1e-4);
    EXPECT_GT(std::sqrt(std::pow(ps.x[i] - c[0], 2) + std::pow(ps.y[i] - c[1], 2) + std::pow(ps.z[i] - c[2], 2)), 0.015 - 2e-4);
    for (std::size_t j = 0; j < ps.size(); ++j)
      if (!is_fluid(ps.kind[j]))
        min_gap = std::min(min_gap, std::sqrt(std::pow(ps.x[i] - ps.x[j], 2) + std::pow(ps.y[i] - ps.y[j], 2) + std::pow(ps.z[i] - ps.z[j], 2)));
  }
  EXPECT_GE(min_gap, 0.5 * 0.004);
  EXPECT_LT(b.fluid_max[1], 0.0 + 1e-12);
  EXPECT_TRUE(b.tanks.empty());
  // The walls' voxelisations are in the cache; a rebuild reads them and gives the same particles.
  std::size_t entries = 0;
  for (const auto& e : std::filesystem::directory_iterator(cache.dir)) entries += e.path().extension() == ".h5";
  EXPECT_EQ(entries, 2u);
  const BuiltScene again = build_scene(scene, {}, geometry::scene_mesh_builder());
  EXPECT_EQ(again.particles.x, ps.x);
  EXPECT_EQ(again.particles.kind, ps.kind);
  // Without the geometry library a mesh shape is an input error.
  try {
    build_scene(scene, {}, MeshBuilder{});
    ADD_FAILURE() << "built without a mesh builder";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("need the geometry library"), std::string::npos) << e.what();
  }
}

TEST(GeometryScene, MeshFluidRegionFillsTheInside) {
  CacheDir cache;
  const double l0 = 0.005;
  const std::string text = header(3, l0) + "[[fluid_region]]\nshape = \"mesh\"\nmesh = \"" + kMeshes +
                           "sphere.stl\"\ntranslate = [0.1, 0.06, 0.1]\n"
                           "[[wall]]\nshape = \"tank\"\nmin = [0.0, 0.0, 0.0]\nmax = [0.2, 0.2, 0.2]\n";
  const BuiltScene b = build_scene_with_meshes(parse_scene_text(text, "case.toml"));
  const double expected = 4.0 / 3.0 * kPi * std::pow(0.05, 3) / std::pow(l0, 3);
  EXPECT_NEAR(static_cast<double>(b.particles.count(ParticleKind::Fluid)), expected, 0.03 * expected);
  EXPECT_NEAR(b.fluid_min[1], 0.06 - 0.05, l0);
  EXPECT_GT(b.expected_max_speed, 0.0);
}

TEST(GeometryScene, TwoDimensionalPumpSliceRuns) {
  const auto dir = test::temp_dir("geo_scene_2d");
  const std::string meshes = std::string(RINGFLOW_SOURCE_DIR) + "/meshes/variants/r50_gap2mm/";
  const std::string text = header(2, 0.004) +
                           "[[fluid_region]]\nmin = [-0.06, -0.06]\nmax = [0.06, -0.025]\n"
                           "[[wall]]\nshape = \"mesh\"\nmesh = \"" + meshes + "casing.stl\"\nrole = \"container\"\n"
                           "[[wall]]\nshape = \"mesh\"\nmesh = \"" + meshes +
                           "impeller.stl\"\nslice = { normal = [0.0, 0.0, 1.0], offset = 0.0 }\n";
  test::write_file(dir / "pump.toml", text);
  const std::string env = "RINGFLOW_CACHE_DIR='" + (dir / "cache").string() + "' ";
  auto r = test::run_command(env + kBinary + " run '" + (dir / "pump.toml").string() + "' --out '" + (dir / "out").string() + "' --quiet",
                             dir / "log.txt");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  const std::string summary = test::read_file(dir / "out" / "summary.json");
  EXPECT_NE(summary.find("\"status\": \"ok\""), std::string::npos) << summary;
  // An open mesh in a scene: exit 2 naming the mesh file, the key and where the hole is.
  test::write_file(dir / "open.toml", test::replace_once(text, meshes + "impeller.stl", kMeshes + "open_box.stl"));
  r = test::run_command(env + kBinary + " run '" + (dir / "open.toml").string() + "' --out '" + (dir / "out2").string() + "'", dir / "log.txt");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("open_box.stl: wall[1].mesh: the mesh is not closed: 4 hole edges"), std::string::npos) << r.output;
  std::filesystem::remove_all(dir);
}

TEST(GeometryScene, TheGeometryCasesBuild) {
  const auto dir = test::temp_dir("geo_scene_cases");
  const std::string env = "RINGFLOW_CACHE_DIR='" + (dir / "cache").string() + "' ";
  const std::string cases = std::string(RINGFLOW_SOURCE_DIR) + "/cases/";
  auto r = test::run_command(env + kBinary + " run " + cases + "pump_static_2d.toml --print-pipeline", dir / "log.txt");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("particles: 738 fluid, 560 wall, 768 dummy"), std::string::npos) << r.output;
  r = test::run_command(env + kBinary + " run " + cases + "mesh_drop_2d.toml --print-pipeline", dir / "log.txt");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("particles: 314 fluid"), std::string::npos) << r.output;
  std::filesystem::remove_all(dir);
}

// The pump cases build; the STL case (meshes/ through [[wall]] and [[body]]) builds the particles
// of the [pump] case it copies (docs/pump.md), and [pump] refuses a design the spacing cannot resolve.
TEST(GeometryScene, ThePumpCasesBuildAndTheStlCaseMatchesThePumpSection) {
  const auto dir = test::temp_dir("geo_scene_pump");
  const std::string env = "RINGFLOW_CACHE_DIR='" + (dir / "cache").string() + "' ";
  const std::string cases = std::string(RINGFLOW_SOURCE_DIR) + "/cases/";
  auto particles = [&](const std::string& name, const std::string& extra = "") {
    const auto r = test::run_command(env + kBinary + " run " + cases + name + " --print-pipeline" + extra, dir / "log.txt");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    const auto at = r.output.find("particles: ");
    return at == std::string::npos ? std::string() : r.output.substr(at, r.output.find("; threads", at) - at);
  };
  const std::string pump = particles("liquid_ring_pump_2d.toml");
  EXPECT_EQ(pump, "particles: 2700 fluid, 782 wall, 1220 dummy; spacing 0.0015 m");
  EXPECT_EQ(particles("liquid_ring_pump_2d_stl.toml"), pump);
  EXPECT_NE(particles("liquid_ring_pump_2d_sph.toml").find("2700 fluid, 782 wall"), std::string::npos);
  EXPECT_NE(particles("liquid_ring_pump_centred_2d.toml").find(" fluid, "), std::string::npos);
  const auto r = test::run_command(env + kBinary + " run " + cases + "liquid_ring_pump_2d.toml --print-pipeline --set simulation.spacing=0.002",
                                   dir / "log.txt");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("pump.blade_thickness: 0.0045 m is 2.25 spacings; the blades need at least 3"), std::string::npos) << r.output;
  std::filesystem::remove_all(dir);
}

TEST(GeometryScene, CylinderAndAnnulusFluidRegions) {
  // 2D annulus in a tank: pi (R^2 - r^2) / l0^2 points, all within the radii.
  const double l0 = 0.005;
  const std::string tank = "[[wall]]\nshape = \"tank\"\nmin = [0.0, 0.0]\nmax = [0.6, 0.6]\n";
  const std::string text = header(2, l0) +
                           "[[fluid_region]]\nshape = \"annulus\"\ncenter = [0.3013, 0.2987]\ninner_radius = 0.1\nouter_radius = 0.2\n" + tank;
  const Scene s = parse_scene_text(text, "case.toml");
  const BuiltScene b = build_scene(s, {}, geometry::scene_mesh_builder());
  const double expected = kPi * (0.2 * 0.2 - 0.1 * 0.1) / (l0 * l0);
  EXPECT_NEAR(static_cast<double>(b.particles.count(ParticleKind::Fluid)), expected, 0.01 * expected);
  for (std::size_t i = 0; i < b.particles.size(); ++i) {
    if (!is_fluid(b.particles.kind[i])) continue;
    const Real r = std::hypot(b.particles.x[i] - 0.3013, b.particles.y[i] - 0.2987);
    EXPECT_TRUE(r >= 0.1 && r < 0.2) << r;
    // on the global lattice
    EXPECT_NEAR(std::fmod(b.particles.x[i] / l0 + 1000.0, 1.0), 0.5, 1e-6);
  }
  const Scene again = parse_scene_text(resolved_scene_toml(s), "case.toml");
  EXPECT_EQ(again.fluid_regions[0].shape, ShapeKind::Annulus);
  EXPECT_DOUBLE_EQ(again.fluid_regions[0].inner_radius, 0.1);
  expect_error(header(2, l0) + "[[fluid_region]]\nshape = \"annulus\"\ncenter = [0.3, 0.3]\ninner_radius = 0.2\nouter_radius = 0.1\n" + tank,
               "fluid_region[0].outer_radius", "must exceed inner_radius");
  expect_error(header(2, l0) + "[[fluid_region]]\nshape = \"cylinder\"\ncenter = [0.3, 0.3]\nradius = 0.4\n" + tank,
               "fluid_region[0].max", "overlaps the walls");
  // 3D cylinder along x: pi r^2 L / l0^3.
  const std::string text3 = header(3, l0) +
                            "[[fluid_region]]\nshape = \"cylinder\"\ncenter = [0.3, 0.3, 0.3]\nradius = 0.08\naxis = [1.0, 0.0, 0.0]\n"
                            "length = 0.3\n[[wall]]\nshape = \"tank\"\nmin = [0.0, 0.0, 0.0]\nmax = [0.6, 0.6, 0.6]\n";
  const BuiltScene b3 = build_scene_with_meshes(parse_scene_text(text3, "case.toml"));
  const double expected3 = kPi * 0.08 * 0.08 * 0.3 / std::pow(l0, 3);
  EXPECT_NEAR(static_cast<double>(b3.particles.count(ParticleKind::Fluid)), expected3, 0.02 * expected3);
}

TEST(GeometryScene, WaterRingInThePumpIsTheAnnulusMinusTheImpeller) {
  CacheDir cache;
  const std::string meshes = std::string(RINGFLOW_SOURCE_DIR) + "/meshes/variants/r50_gap2mm/";
  const double l0 = 0.002;
  const std::string text = header(2, l0) +
                           "[[fluid_region]]\nshape = \"annulus\"\ncenter = [0.0, 0.0]\ninner_radius = 0.045\nouter_radius = 0.06\n"
                           "[[wall]]\nshape = \"mesh\"\nmesh = \"" + meshes + "casing.stl\"\nrole = \"container\"\n"
                           "[[wall]]\nshape = \"mesh\"\nmesh = \"" + meshes + "impeller.stl\"\n";
  const BuiltScene b = build_scene_with_meshes(parse_scene_text(text, "case.toml"));
  std::size_t fluid = 0;
  for (std::size_t i = 0; i < b.particles.size(); ++i) {
    if (!is_fluid(b.particles.kind[i])) continue;
    ++fluid;
    const Real r = std::hypot(b.particles.x[i], b.particles.y[i]);
    EXPECT_LT(r, 0.06);
    EXPECT_GE(r, 0.045);
  }
  // The ring's area less the blade tips inside it, on the lattice: between 80 % and 100 %.
  const double ring = kPi * (0.06 * 0.06 - 0.045 * 0.045) / (l0 * l0);
  EXPECT_GT(static_cast<double>(fluid), 0.8 * ring);
  EXPECT_LT(static_cast<double>(fluid), ring);
}

TEST(GeometryScene, BoxAndCylinderWalls) {
  // 2D solid box on the lattice: 20 x 10 points inside, wall = the outer ring, 4 layers deep.
  const double l0 = 0.01;
  const std::string tank = "[[wall]]\nshape = \"tank\"\nmin = [0.0, 0.0]\nmax = [0.6, 0.6]\n";
  const std::string water = "[[fluid_region]]\nmin = [0.0, 0.0]\nmax = [0.6, 0.4]\n";
  BuiltScene b = build_scene_with_meshes(parse_scene_text(
      header(2, l0) + water + tank + "[[wall]]\nshape = \"box\"\nmin = [0.1, 0.1]\nmax = [0.3, 0.2]\n", "case.toml"));
  EXPECT_EQ(b.particles.count(ParticleKind::Fluid), 60u * 40u - 200u);
  std::size_t wall = 0, dummy = 0;
  for (std::size_t i = 0; i < b.particles.size(); ++i) {
    const bool in_box = b.particles.x[i] > 0.1 && b.particles.x[i] < 0.3 && b.particles.y[i] > 0.1 && b.particles.y[i] < 0.2;
    if (!in_box) continue;
    EXPECT_FALSE(is_fluid(b.particles.kind[i]));
    wall += is_wall(b.particles.kind[i]);
    dummy += is_dummy(b.particles.kind[i]);
  }
  EXPECT_EQ(wall, 200u - 18u * 8u);
  EXPECT_EQ(wall + dummy, 200u - 12u * 2u);
  // 2D solid disc: its layers fill the ring of depth (1 + 3.1) l0.
  b = build_scene_with_meshes(parse_scene_text(header(2, 0.005) + water + tank +
                                       "[[wall]]\nshape = \"cylinder\"\ncenter = [0.3013, 0.2011]\nradius = 0.1\n",
                                   "case.toml"));
  const double D = 4.1 * 0.005;
  const double ring = kPi * (0.1 * 0.1 - (0.1 - D) * (0.1 - D)) / (0.005 * 0.005);
  std::size_t layers = 0;
  for (std::size_t i = 0; i < b.particles.size(); ++i) {
    const Real r = std::hypot(b.particles.x[i] - 0.3013, b.particles.y[i] - 0.2011);
    if (r < 0.1) {
      EXPECT_FALSE(is_fluid(b.particles.kind[i]));
      EXPECT_GT(r, 0.1 - D);
      ++layers;
    }
  }
  EXPECT_NEAR(static_cast<double>(layers), ring, 0.02 * ring);
  // 3D cylinder container filled by a box: pi r^2 L / l0^3 fluid, the layers outside by Steiner.
  const double h = 0.005, r = 0.04, L = 0.1, D3 = 4.1 * h;
  b = build_scene_with_meshes(parse_scene_text(header(3, h) + "[[fluid_region]]\nmin = [-0.05, -0.05, -0.05]\nmax = [0.05, 0.05, 0.05]\n"
                                                  "[[wall]]\nshape = \"cylinder\"\nrole = \"container\"\ncenter = [0.0011, 0.0007, 0.0]\n"
                                                  "radius = 0.04\naxis = [0.0, 0.0, 1.0]\nlength = 0.1\n",
                                   "case.toml"));
  const double fluid = kPi * r * r * L / std::pow(h, 3);
  EXPECT_NEAR(static_cast<double>(b.particles.count(ParticleKind::Fluid)), fluid, 0.03 * fluid);
  const double S = 2 * kPi * r * L + 2 * kPi * r * r, M = kPi * L + kPi * kPi * r;
  const double shell = (S * D3 + M * D3 * D3 + 4.0 / 3.0 * kPi * D3 * D3 * D3) / std::pow(h, 3);
  const double layers3 = static_cast<double>(b.particles.count(ParticleKind::Wall) + b.particles.count(ParticleKind::Dummy));
  EXPECT_NEAR(layers3, shell, 0.03 * shell);
  EXPECT_TRUE(b.tanks.empty());
  expect_error(header(2, l0) + water + tank + "[[wall]]\nshape = \"cylinder\"\ncenter = [0.3, 0.3]\n", "wall[1].radius",
               "required key is missing");
  expect_error(header(2, l0) + water + tank + "[[wall]]\nshape = \"box\"\nrole = \"lid\"\nmin = [0.1, 0.1]\nmax = [0.2, 0.2]\n",
               "wall[1].role", "is not one of");
}
