// Scene parsing, defaults, --set overrides and strict validation (every error names FILE: KEY).
#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <variant>

#include "model/scene.hpp"
#include "sim/scene_builder.hpp"
#include "test_util.hpp"

using namespace ringflow;
constexpr double kPi = std::numbers::pi;

namespace {
const char* kMinimal = R"(
[simulation]
method = "mps"
dimension = 2
spacing = 0.01
end_time = 0.5
[[fluid_region]]
min = [0.0, 0.0]
max = [0.2, 0.4]
[[wall]]
shape = "tank"
min = [0.0, 0.0]
max = [0.8, 1.0]
)";

Scene parse(const std::string& text, const std::vector<std::string>& overrides = {}) {
  return parse_scene_text(text, "cases/test_scene.toml", overrides);
}

// Expects an InputError whose key is `key` and whose reason contains `reason`.
void expect_error(const std::string& text, const std::string& key, const std::string& reason,
                  const std::vector<std::string>& overrides = {}) {
  try {
    parse(text, overrides);
    ADD_FAILURE() << "no error for key " << key;
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), key) << e.what();
    EXPECT_NE(e.reason().find(reason), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("cases/test_scene.toml: " + key + ": ", 0), 0u) << e.what();
  }
}

std::string replace(const std::string& s, const std::string& a, const std::string& b) {
  return test::replace_once(s, a, b);
}
}  // namespace

TEST(Scene, DefaultsFollowTheInterfaces) {
  const Scene s = parse(kMinimal);
  EXPECT_EQ(s.simulation.name, "test_scene");  // the file's stem
  EXPECT_DOUBLE_EQ(s.simulation.cfl, 0.2);
  EXPECT_DOUBLE_EQ(s.simulation.dt_max, 1e-3);
  EXPECT_DOUBLE_EQ(s.simulation.output_interval, 0.02);
  EXPECT_DOUBLE_EQ(s.fluid.density, 1000.0);
  EXPECT_DOUBLE_EQ(s.fluid.kinematic_viscosity, 1e-6);
  EXPECT_DOUBLE_EQ(s.fluid.gravity[1], -9.8);
  // [mps]: the study's configuration (issue 12; docs/scene-format.md), not interfaces.md's
  // standard MPS, which cases/dam_break_2d_standard.toml spells out.
  EXPECT_EQ(s.mps.kernel, "hyperbolic");
  EXPECT_DOUBLE_EQ(s.mps.radius_density, 3.1);
  EXPECT_DOUBLE_EQ(s.mps.radius_gradient, 2.1);
  EXPECT_DOUBLE_EQ(s.mps.radius_laplacian, 3.1);
  ASSERT_TRUE(std::holds_alternative<mps::KondoKoshizukaSource>(s.mps.source));
  EXPECT_DOUBLE_EQ(std::get<mps::KondoKoshizukaSource>(s.mps.source).beta, 0.5);
  EXPECT_DOUBLE_EQ(std::get<mps::KondoKoshizukaSource>(s.mps.source).gamma, 0.05);
  EXPECT_EQ(s.mps.gradient, GradientChoice::CorrectedMinimum);
  EXPECT_EQ(s.mps.surface_pressure, SurfacePressureChoice::Extrapolated);
  EXPECT_DOUBLE_EQ(s.mps.compressibility, 4.5e-10);
  EXPECT_DOUBLE_EQ(s.mps.surface_count_threshold, 0.85);
  EXPECT_DOUBLE_EQ(s.mps.effective_surface_threshold(2), 0.97);
  EXPECT_DOUBLE_EQ(s.mps.effective_surface_threshold(3), 0.98);
  EXPECT_DOUBLE_EQ(s.mps.effective_wall_collision_distance(2), 0.7);
  EXPECT_DOUBLE_EQ(s.mps.effective_wall_collision_distance(3), 0.8);
  EXPECT_TRUE(s.mps.clamp_negative_pressure);
  EXPECT_EQ(s.mps.preconditioner, PreconditionerChoice::TwoLevel);  // interfaces.md shows "jacobi": issue 15 made two-level the default
  EXPECT_EQ(s.mps.solver_max_iterations, 2000);
}

TEST(Scene, IntegersAreAcceptedForReals) {
  const Scene s = parse(replace(kMinimal, "end_time = 0.5", "end_time = 1"));
  EXPECT_DOUBLE_EQ(s.simulation.end_time, 1.0);
}

TEST(Scene, OverridesReplaceAnyKey) {
  const Scene s = parse(kMinimal, {"simulation.spacing=0.02", "fluid_region[0].max=[0.1, 0.3]", "mps.kernel=standard",
                                   "mps.preconditioner=\"incomplete-cholesky\"", "fluid.kinematic_viscosity=0"});
  EXPECT_DOUBLE_EQ(s.simulation.spacing, 0.02);
  EXPECT_DOUBLE_EQ(s.fluid_regions[0].max[0], 0.1);
  EXPECT_DOUBLE_EQ(s.fluid_regions[0].max[1], 0.3);
  EXPECT_EQ(s.mps.preconditioner, PreconditionerChoice::IncompleteCholesky);
  EXPECT_DOUBLE_EQ(s.fluid.kinematic_viscosity, 0.0);
  // A key absent from the file but known to the format can be set too.
  EXPECT_DOUBLE_EQ(parse(kMinimal, {"mps.compressibility=1e-9"}).mps.compressibility, 1e-9);
}

TEST(Scene, BadOverrides) {
  expect_error(kMinimal, "fluid_region[3].max", "out of range", {"fluid_region[3].max=[0.1, 0.1]"});
  expect_error(kMinimal, "simulation.spacing", "must be positive", {"simulation.spacing=-1"});
  expect_error(kMinimal, "simulation.bogus", "unknown key", {"simulation.bogus=1"});
  expect_error(kMinimal, "nonsense", "KEY=VALUE", {"nonsense"});
}

TEST(Scene, UnknownKeysAreErrors) {
  expect_error(replace(kMinimal, "end_time = 0.5", "end_time = 0.5\nend_tme = 2"), "simulation.end_tme", "unknown key");
  expect_error(std::string(kMinimal) + "\n[fluid]\ndensty = 1.0\n", "fluid.densty", "unknown key");
  expect_error(std::string(kMinimal) + "\n[solver]\nx = 1\n", "solver", "unknown key");
  expect_error(replace(kMinimal, "shape = \"tank\"", "shape = \"tank\"\ncolour = \"red\""), "wall[0].colour", "unknown key");
}

TEST(Scene, WrongTypesAreErrors) {
  expect_error(replace(kMinimal, "spacing = 0.01", "spacing = \"fine\""), "simulation.spacing", "expected a number");
  expect_error(replace(kMinimal, "dimension = 2", "dimension = 2.0"), "simulation.dimension", "expected an integer");
  expect_error(std::string(kMinimal) + "\n[mps]\nclamp_negative_pressure = 1\n", "mps.clamp_negative_pressure",
               "expected true or false");
  expect_error(std::string(kMinimal) + "\n[mps]\nkernel = 3\n", "mps.kernel", "expected a string");
}

TEST(Scene, MissingRequiredKeys) {
  expect_error(replace(kMinimal, "spacing = 0.01\n", ""), "simulation.spacing", "required key is missing");
  expect_error(replace(kMinimal, "method = \"mps\"\n", ""), "simulation.method", "required key is missing");
  expect_error(replace(kMinimal, "end_time = 0.5\n", ""), "simulation.end_time", "required key is missing");
  expect_error("[fluid]\n", "simulation", "required table is missing");
}

TEST(Scene, ImpossibleValues) {
  expect_error(replace(kMinimal, "spacing = 0.01", "spacing = 0.0"), "simulation.spacing", "must be positive");
  expect_error(replace(kMinimal, "end_time = 0.5", "end_time = -1.0"), "simulation.end_time", "must be positive");
  expect_error(replace(kMinimal, "dimension = 2", "dimension = 4"), "simulation.dimension", "must be 2 or 3");
  expect_error(std::string(kMinimal) + "\n[fluid]\ngravity = [0.0, -9.8, 0.0]\n", "fluid.gravity", "expected 2 components");
  expect_error(std::string(kMinimal) + "\n[mps]\nradius_density = 0.5\n", "mps.radius_density", "must be in");
  expect_error(std::string(kMinimal) + "\n[mps]\npreconditioner = \"ilu\"\n", "mps.preconditioner", "is not one of");
  expect_error(replace(kMinimal, "max = [0.2, 0.4]", "max = [0.0, 0.4]"), "fluid_region[0].max", "must exceed min");
}

TEST(Scene, FluidRegionsMustSitInsideTheWalls) {
  expect_error(replace(kMinimal, "max = [0.2, 0.4]", "max = [0.9, 0.4]"), "fluid_region[0].max", "overlaps the walls");
  expect_error(replace(kMinimal, "min = [0.0, 0.0]\nmax = [0.2, 0.4]", "min = [1.0, 0.0]\nmax = [1.2, 0.4]"),
               "fluid_region[0].max", "lies outside");
  expect_error(std::string(kMinimal) + "\n[[fluid_region]]\nmin = [0.1, 0.1]\nmax = [0.3, 0.3]\n", "fluid_region[1].min",
               "overlaps fluid_region[0]");
}

TEST(Scene, PlannedFeaturesAreErrorsNotSilentlyIgnored) {
  EXPECT_EQ(parse(replace(kMinimal, "method = \"mps\"", "method = \"sph\"")).simulation.method, Method::Sph);
  expect_error(std::string(kMinimal) + "\n[mps]\nkernel = \"gaussian\"\n", "mps.kernel", "is not one of");
  expect_error(std::string(kMinimal) + "\n[pump]\nblades = 0\n", "pump.blades", "at least 1");
}

// [pump] (docs/pump.md): the design keys, the water, the speeds, expanded into the casing wall, the
// impeller body, a fluid region and the probes; resolved back into [pump] alone.
TEST(Scene, PumpSectionExpandsIntoCasingImpellerWaterAndProbes) {
  const std::string pump = R"(
[simulation]
method = "mps"
dimension = 2
spacing = 0.0015
end_time = 0.1
[pump]
rpm = 2400.0
)";
  const Scene s = parse(pump);
  ASSERT_TRUE(s.pump.has_value());
  const PumpSpec& p = *s.pump;
  EXPECT_EQ(p.design.blades, 12);
  EXPECT_DOUBLE_EQ(*p.fill, 0.7);
  ASSERT_EQ(s.walls.size(), 1u);
  ASSERT_TRUE(s.walls[0].mesh.has_value());
  EXPECT_EQ(s.walls[0].mesh->path, p.mesh_dir / "casing.stl");
  EXPECT_EQ(s.walls[0].role, Role::Container);
  ASSERT_EQ(s.bodies.size(), 1u);
  EXPECT_EQ(s.bodies[0].name, "impeller");
  EXPECT_EQ(s.bodies[0].geometry.mesh->path, p.mesh_dir / "impeller.stl");
  EXPECT_EQ(s.bodies[0].motion.type, MotionType::Rotation);
  EXPECT_DOUBLE_EQ(s.bodies[0].motion.center[0], p.design.eccentricity);
  EXPECT_NEAR(s.bodies[0].motion.omega, 2400.0 * 2.0 * kPi / 60.0, 1e-12);
  EXPECT_DOUBLE_EQ(s.bodies[0].motion.ramp_time, 0.05);
  ASSERT_EQ(s.fluid_regions.size(), 1u);
  EXPECT_DOUBLE_EQ(s.fluid_regions[0].max[1], p.level);
  EXPECT_GT(p.level, 0.0);  // 70 % of the free area reaches above the axis
  ASSERT_EQ(s.probes.size(), 2u);
  EXPECT_EQ(s.probes[0].type, ProbeType::BodyLoad);
  EXPECT_EQ(s.probes[1].type, ProbeType::WaterRing);
  EXPECT_EQ(s.probes[1].name, "ring");
  ASSERT_TRUE(s.probes[1].impeller.has_value());
  // The resolved scene names the pump, not its parts, and reads back to the same scene.
  const std::string resolved = resolved_scene_toml(s);
  EXPECT_NE(resolved.find("[pump]"), std::string::npos) << resolved;
  EXPECT_EQ(resolved.find("[[wall]]"), std::string::npos) << resolved;
  EXPECT_EQ(resolved.find("[[body]]"), std::string::npos) << resolved;
  EXPECT_EQ(resolved.find("[[fluid_region]]"), std::string::npos) << resolved;
  const Scene again = parse(resolved);
  EXPECT_EQ(again.walls.size(), 1u);
  EXPECT_EQ(again.bodies.size(), 1u);
  EXPECT_EQ(again.probes.size(), 2u);
  EXPECT_DOUBLE_EQ(again.pump->level, p.level);
  EXPECT_EQ(again.pump->mesh_dir, p.mesh_dir);
  // Every key by --set; a spinning casing is a body with its own load probe.
  const Scene spun = parse(pump, {"pump.casing_rpm=2400.0", "pump.eccentricity=0.0", "pump.blades=8"});
  ASSERT_EQ(spun.bodies.size(), 2u);
  EXPECT_EQ(spun.bodies[0].name, "casing");
  EXPECT_EQ(spun.bodies[0].geometry.role, Role::Container);
  EXPECT_TRUE(spun.walls.empty());
  EXPECT_EQ(spun.probes.size(), 3u);
  EXPECT_NE(spun.pump->mesh_dir, p.mesh_dir);  // another design, another mesh folder
  EXPECT_EQ(spun.pump->design.blades, 8);
  // A user probe may name the pump's bodies.
  const Scene probed = parse(pump + "[[probe]]\ntype = \"pressure\"\nname = \"wall\"\nposition = [0.0, -0.058]\n");
  EXPECT_EQ(probed.probes.size(), 3u);
}

// The rest of [pump]'s keys: a level instead of a fill, curved blades, and in 3D the axial length
// and clearance (the water's box spans the cavity, the ring probe takes its length); and a user's
// own water_ring probe with every key.
TEST(Scene, PumpLevelCurvedBladesAxialKeysAndAUsersWaterRing) {
  const std::string pump = "[simulation]\nmethod = \"mps\"\ndimension = 2\nspacing = 0.0015\nend_time = 0.1\n[pump]\n";
  const Scene level = parse(pump, {"pump.fill_level=-0.0101", "pump.blade_angle=30.0", "pump.ramp_time=0.02"});
  EXPECT_FALSE(level.pump->fill.has_value());
  EXPECT_NEAR(level.pump->level, -0.0105, 1e-12);  // on the lattice's row boundary nearest -10.1 mm
  EXPECT_DOUBLE_EQ(level.fluid_regions[0].max[1], level.pump->level);
  EXPECT_DOUBLE_EQ(level.pump->design.blade_angle, 30.0);
  EXPECT_DOUBLE_EQ(level.bodies[0].motion.ramp_time, 0.02);
  EXPECT_NE(resolved_scene_toml(level).find("fill_level = -0.0101"), std::string::npos) << resolved_scene_toml(level);
  const std::string pump3 = "[simulation]\nmethod = \"mps\"\ndimension = 3\nspacing = 0.0015\nend_time = 0.1\n"
                            "[fluid]\ngravity = [0.0, -9.81, 0.0]\n[pump]\nlength = 0.03\nclearance = 0.002\n";
  const Scene s3 = parse(pump3);
  EXPECT_NEAR(s3.fluid_regions[0].min[2], -0.018, 1e-12);  // ceil((0.015 + 0.002) / l0) l0
  EXPECT_NEAR(s3.fluid_regions[0].max[2], 0.018, 1e-12);
  EXPECT_NEAR(s3.probes[1].cavity_length, 0.034, 1e-12);
  EXPECT_NEAR(s3.probes[1].impeller->length, 0.03, 1e-12);
  const std::string own = std::string(kMinimal) + R"(
[[body]]
name = "rotor"
shape = "cylinder"
center = [0.1, 0.2]
radius = 0.03
motion = { type = "rotation", center = [0.1, 0.2], rpm = 60.0 }
[[probe]]
type = "water_ring"
name = "mine"
center = [0.1, 0.2]
casing_radius = 0.09
bins = 24
formed_fraction = 0.8
average_from = 0.3
body = "rotor"
blades = 6
impeller_radius = 0.03
hub_radius = 0.01
blade_thickness = 0.004
)";
  const Scene u = parse(own);
  const ProbeSpec& q = u.probes.back();
  EXPECT_EQ(q.type, ProbeType::WaterRing);
  EXPECT_EQ(q.bins, 24);
  EXPECT_DOUBLE_EQ(q.formed_fraction, 0.8);
  EXPECT_DOUBLE_EQ(*q.average_from, 0.3);
  EXPECT_EQ(q.impeller->blades, 6);
  EXPECT_DOUBLE_EQ(q.position[0], 0.1);
  expect_error(own, "probe[0].bins", "must be in [4, 3600]", {"probe[0].bins=2"});
  expect_error(own, "probe[0].average_from", "must be in [0, end_time)", {"probe[0].average_from=0.6"});
  expect_error(own, "probe[0].body", "no [[body]] is named", {"probe[0].body=\"stator\""});
}

TEST(Scene, PumpDesignsTheSpacingCannotResolveAreRefused) {
  const std::string pump = "[simulation]\nmethod = \"mps\"\ndimension = 2\nspacing = 0.0015\nend_time = 0.1\n[pump]\n";
  expect_error(pump, "pump.blade_thickness", "the blades need at least 3", {"simulation.spacing=0.002"});
  expect_error(pump, "pump.eccentricity", "tip gap", {"pump.eccentricity=0.0095"});
  expect_error(pump, "pump.casing_radius", "must fit inside the casing", {"pump.eccentricity=0.013"});
  expect_error(pump, "pump.fill_level", "not both", {"pump.fill=0.5", "pump.fill_level=0.0"});
  expect_error(pump, "pump.fill", "must be in (0, 1)", {"pump.fill=1.2"});
  expect_error(pump, "pump.fill_level", "inside the casing", {"pump.fill_level=0.07"});
  expect_error(pump, "pump.rpm", "must be positive", {"pump.rpm=0.0"});
  expect_error(pump, "pump.blade_count", "unknown key", {"pump.blade_count=8"});
  expect_error(pump + "[[body]]\nname = \"impeller\"\nshape = \"cylinder\"\ncenter = [0.0, 0.0]\nradius = 0.01\n"
                      "motion = { type = \"rotation\", center = [0.0, 0.0], rpm = 10.0 }\n",
               "pump", "a [[body]] is named \"impeller\" too");
}

// The fill level holds the fill's share of the free lattice points (inside the casing, outside
// the impeller as impeller_contains sees it), to within one lattice row.
TEST(Pump, FillLevelHoldsTheFillOfTheFreeLattice) {
  const PumpParams p;
  const double l0 = 0.001;
  for (const double fill : {0.2, 0.5, 0.7}) {
    const double level = pump_fill_level(p, fill, l0, 2);
    std::size_t free = 0, below = 0, row = 0;
    for (double y = -0.06 + 0.5 * l0; y < 0.06; y += l0)
      for (double x = -0.06 + 0.5 * l0; x < 0.06; x += l0) {
        if (x * x + y * y >= 0.06 * 0.06 || impeller_contains(p, x - p.eccentricity, y)) continue;
        ++free;
        below += y < level;
        row += std::abs(y - level) < l0;
      }
    EXPECT_NEAR(static_cast<double>(below) / static_cast<double>(free), fill, 0.5 * static_cast<double>(row) / static_cast<double>(free))
        << fill;
    EXPECT_NEAR(level / l0, std::round(level / l0), 1e-9);  // on a row boundary of the lattice
  }
  // The impeller's area by quadrature against the lattice count of impeller_contains and, for
  // radial blades, against hub + N t (R - r_h) (the blades' side faces are radial planes, so a
  // blade is a little wider than t at its tip: within 1 %).
  std::size_t inside = 0;
  const double h = 0.0002;
  for (double y = -0.05; y < 0.05; y += h)
    for (double x = -0.05; x < 0.05; x += h) inside += impeller_contains(p, x, y);
  EXPECT_NEAR(impeller_area(p), static_cast<double>(inside) * h * h, 0.005 * impeller_area(p));
  const double simple = kPi * p.hub_radius * p.hub_radius + p.blades * p.blade_thickness * (p.impeller_radius - p.hub_radius);
  EXPECT_NEAR(impeller_area(p), simple, 0.01 * simple);
  PumpParams curved = p;
  curved.blade_angle = 30.0;
  EXPECT_GT(impeller_area(curved), impeller_area(p));  // a curved blade is longer
}

TEST(Scene, BodiesAndMotions) {
  const std::string rotor = std::string(kMinimal) + R"(
[[body]]
name = "rotor"
shape = "cylinder"
center = [0.5, 0.5]
radius = 0.05
placement = "rings"
motion = { type = "rotation", center = [0.5, 0.52], rpm = 120.0, ramp_time = 0.1, angle = 90.0 }
[[probe]]
type = "body_load"
body = "rotor"
)";
  const Scene s = parse(rotor);
  ASSERT_EQ(s.bodies.size(), 1u);
  const BodySpec& b = s.bodies[0];
  EXPECT_EQ(b.name, "rotor");
  EXPECT_EQ(b.geometry.shape, ShapeKind::Cylinder);
  EXPECT_EQ(b.geometry.placement, ParticlePlacement::Rings);
  EXPECT_EQ(b.geometry.role, Role::Solid);
  EXPECT_EQ(b.motion.type, MotionType::Rotation);
  EXPECT_NEAR(b.motion.omega, 120.0 * 2.0 * M_PI / 60.0, 1e-12);  // rpm -> rad/s
  EXPECT_NEAR(b.motion.angle, 0.5 * M_PI, 1e-12);                  // degrees -> radians
  EXPECT_DOUBLE_EQ(b.motion.center[1], 0.52);
  EXPECT_TRUE(b.moves());
  EXPECT_FALSE(parse(rotor, {"body[0].motion.rpm=0"}).bodies[0].moves());
  EXPECT_EQ(s.probes.back().body, "rotor");
  // The resolved scene reads back to the same body.
  const Scene again = parse(resolved_scene_toml(s));
  ASSERT_EQ(again.bodies.size(), 1u);
  EXPECT_NEAR(again.bodies[0].motion.omega, b.motion.omega, 1e-12);
  EXPECT_NEAR(again.bodies[0].motion.angle, b.motion.angle, 1e-12);
  EXPECT_EQ(again.bodies[0].geometry.placement, ParticlePlacement::Rings);

  expect_error(rotor, "body[0].motion.omega", "not both", {"body[0].motion.omega=3.0"});
  expect_error(rotor, "body[0].motion.type", "is not one of", {"body[0].motion.type=\"spin\""});
  expect_error(rotor, "body[0].shape", "static wall", {"body[0].shape=\"tank\""});
  expect_error(rotor, "probe[0].body", "no [[body]] is named", {"probe[0].body=\"stator\""});
  expect_error(rotor, "body[0].motion.ramp_time", "must be >= 0", {"body[0].motion.ramp_time=-1"});
  expect_error(std::string(kMinimal) + "[[body]]\nname = \"a\"\nshape = \"box\"\nmin = [0.3, 0.3]\nmax = [0.4, 0.4]\n",
               "body[0].motion", "required key is missing");
  const std::string free = std::string(kMinimal) + R"(
[[body]]
name = "free"
shape = "annulus"
center = [0.5, 0.5]
inner_radius = 0.05
outer_radius = 0.1
motion = { type = "free_rotation", center = [0.5, 0.5], inertia = 0.01, torque = -0.5 }
)";
  const Scene f = parse(free);
  EXPECT_EQ(f.bodies[0].geometry.role, Role::Container);  // an annulus holds the fluid between its surfaces
  EXPECT_DOUBLE_EQ(f.bodies[0].motion.inertia, 0.01);
  EXPECT_DOUBLE_EQ(f.bodies[0].motion.torque, -0.5);
  expect_error(free, "body[0].motion.inertia", "must be positive", {"body[0].motion.inertia=0"});
  expect_error(free, "body[0].outer_radius", "must exceed", {"body[0].outer_radius=0.01"});
}

TEST(Scene, MotionTables) {
  const auto dir = std::filesystem::temp_directory_path() / "ringflow_motion_table";
  std::filesystem::create_directories(dir);
  auto write = [&](const char* name, const char* text) {
    std::ofstream(dir / name) << text;
  };
  write("angle.csv", "time,angle\n0,0\n1,90\n");
  write("shift.csv", "# a comment\ntime,x,y\n0,0,0\n0.5,0.01,0\n1,0.02,0.01\n");
  write("header.csv", "t,theta\n0,0\n1,1\n");
  write("order.csv", "time,angle\n0,0\n0,1\n");
  write("short.csv", "time,angle\n0,0\n");
  write("word.csv", "time,angle\n0,zero\n1,1\n");
  const std::string body = std::string(kMinimal) + R"(
[[body]]
name = "b"
shape = "box"
min = [0.4, 0.4]
max = [0.5, 0.5]
motion = { type = "table", file = "angle.csv", center = [0.45, 0.45] }
)";
  auto parse_in = [&](const std::vector<std::string>& o) { return parse_scene_text(body, dir / "scene.toml", o); };
  const Scene a = parse_in({});
  ASSERT_EQ(a.bodies[0].motion.table_time.size(), 2u);
  EXPECT_TRUE(a.bodies[0].motion.table_is_angle);
  EXPECT_NEAR(a.bodies[0].motion.table_value[1][0], 0.5 * M_PI, 1e-12);
  const Scene b = parse_in({"body[0].motion.file=\"shift.csv\""});
  EXPECT_FALSE(b.bodies[0].motion.table_is_angle);
  EXPECT_DOUBLE_EQ(b.bodies[0].motion.table_value[2][1], 0.01);
  for (const char* bad : {"header.csv", "order.csv", "short.csv", "word.csv", "missing.csv"}) {
    try {
      parse_in({std::string("body[0].motion.file=\"") + bad + "\""});
      ADD_FAILURE() << bad << " accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.key(), "body[0].motion.file") << e.what();
    }
  }
}

TEST(Scene, StabilisedMpsChoices) {
  for (const char* k : {"standard", "log", "hyperbolic", "cubic"})
    EXPECT_EQ(parse(kMinimal, {std::string("mps.kernel=") + k}).mps.kernel, k);
  // The kondo kernel works with the standard source only: with Eq. (11) it is refused, naming why.
  EXPECT_EQ(parse(kMinimal, {"mps.kernel=kondo", "mps.source=standard"}).mps.kernel, "kondo");
  expect_error(kMinimal, "mps.kernel", "\"kondo\" with source = \"kondo-koshizuka\" is unstable", {"mps.kernel=kondo"});
  expect_error(kMinimal, "mps.kernel", "is unstable", {"mps.kernel=kondo", "mps.source=kondo-koshizuka"});
  const Scene s = parse(kMinimal, {"mps.source=kondo-koshizuka", "mps.source_beta=0.4", "mps.source_gamma=0.1"});
  ASSERT_TRUE(std::holds_alternative<mps::KondoKoshizukaSource>(s.mps.source));
  EXPECT_DOUBLE_EQ(std::get<mps::KondoKoshizukaSource>(s.mps.source).beta, 0.4);
  EXPECT_DOUBLE_EQ(std::get<mps::KondoKoshizukaSource>(s.mps.source).gamma, 0.1);
  // The standard source's parameter: Eq. (10) x 0.2; Eq. (11)'s at their defaults are no error.
  const Scene relaxed = parse(kMinimal, {"mps.source=standard", "mps.source_relaxation=0.2", "mps.source_beta=0.5"});
  ASSERT_TRUE(std::holds_alternative<mps::StandardSource>(relaxed.mps.source));
  EXPECT_DOUBLE_EQ(std::get<mps::StandardSource>(relaxed.mps.source).relaxation, 0.2);
  EXPECT_TRUE(relaxed.notes.empty());
  // With the default source (Eq. 11) the standard source's parameter is a note, not an error.
  const Scene noted = parse(kMinimal, {"mps.source_relaxation=0.2"});
  EXPECT_TRUE(std::holds_alternative<mps::KondoKoshizukaSource>(noted.mps.source));
  EXPECT_EQ(noted.notes.size(), 1u);
  expect_error(kMinimal, "mps.source_relaxation", "must be in (0, 1]", {"mps.source_relaxation=0"});
  // The chosen source decides which parameters apply: switching the source of a scene that sets
  // the other source's parameter works, with a note naming the key that is ignored (issue 12
  // item 7: `--set mps.source=kondo-koshizuka` on a case with source_relaxation = 0.2). A value
  // out of range is an error whichever source is chosen.
  const Scene switched = parse(kMinimal, {"mps.source_relaxation=0.2", "mps.source=kondo-koshizuka"});
  ASSERT_TRUE(std::holds_alternative<mps::KondoKoshizukaSource>(switched.mps.source));
  ASSERT_EQ(switched.notes.size(), 1u);
  EXPECT_NE(switched.notes[0].find("mps.source_relaxation: applies to the standard source only; ignored with source = "
                                   "\"kondo-koshizuka\""),
            std::string::npos)
      << switched.notes[0];
  const Scene beta = parse(kMinimal, {"mps.source=standard", "mps.source_beta=0.4"});
  ASSERT_EQ(beta.notes.size(), 1u);
  EXPECT_NE(beta.notes[0].find("mps.source_beta: applies to the kondo-koshizuka source only"), std::string::npos);
  expect_error(kMinimal, "mps.source_relaxation", "must be in (0, 1]", {"mps.source=kondo-koshizuka", "mps.source_relaxation=2"});
  expect_error(kMinimal, "mps.source", "is not one of", {"mps.source=tanaka"});
}

TEST(Scene, WallCollisionDistance) {
  EXPECT_DOUBLE_EQ(parse(kMinimal, {"mps.wall_collision_distance=0.7"}).mps.effective_wall_collision_distance(3), 0.7);
  EXPECT_DOUBLE_EQ(parse(kMinimal, {"mps.collision_distance=0"}).mps.effective_wall_collision_distance(3), 0.0);
  expect_error(kMinimal, "mps.wall_collision_distance", "must be in", {"mps.wall_collision_distance=1.2"});
  expect_error(kMinimal, "mps.wall_collision_distance", "needs the collision model",
               {"mps.collision_distance=0", "mps.wall_collision_distance=0.8"});
  const Scene s = parse(kMinimal, {"mps.wall_collision_distance=0.6"});
  EXPECT_DOUBLE_EQ(parse(resolved_scene_toml(s)).mps.wall_collision_distance, 0.6);
}

TEST(Scene, WallVelocity) {
  // [mps] wall_velocity: "body" by default, "no-slip" (Adami, Hu & Adams 2012) by name; through
  // the resolved scene and into the solver's settings.
  EXPECT_EQ(parse(kMinimal).mps.wall_velocity, WallVelocityChoice::Body);
  const Scene s = parse(kMinimal, {"mps.wall_velocity=\"no-slip\""});
  EXPECT_EQ(s.mps.wall_velocity, WallVelocityChoice::NoSlip);
  EXPECT_EQ(parse(resolved_scene_toml(s)).mps.wall_velocity, WallVelocityChoice::NoSlip);
  EXPECT_NE(resolved_scene_toml(s).find("wall_velocity = 'no-slip'"), std::string::npos) << resolved_scene_toml(s);
  expect_error(kMinimal, "mps.wall_velocity", "is not one of", {"mps.wall_velocity=\"mirror\""});
}

TEST(Scene, MalformedTomlNamesTheLine) {
  expect_error("[simulation\nmethod = 1\n", "(syntax)", "line 1");
}

TEST(Scene, ResolvedTomlRoundTrips) {
  const Scene s = parse(kMinimal, {"mps.compressibility=1e-9"});
  const Scene again = parse(resolved_scene_toml(s));
  EXPECT_DOUBLE_EQ(again.mps.compressibility, 1e-9);
  EXPECT_EQ(again.simulation.name, s.simulation.name);
  EXPECT_DOUBLE_EQ(again.fluid_regions[0].max[1], 0.4);
}

TEST(SceneBuilder, LatticeCountsFollowTheGeometryConventions) {
  // The case of the issue: 0.2 x 0.4 column at l0 = 0.008 -> 25 x 50; a 0.8 x 1.0 tank with a
  // wall layer and 3 dummy layers (r_max = 3.1 l0): 108 x 4 floor + 2 x 125 x 4 sides = 1,432.
  const Scene s = parse(kMinimal, {"simulation.spacing=0.008"});
  const BuiltScene b = build_scene(s);
  EXPECT_EQ(b.particles.count(ParticleKind::Fluid), 1250u);
  EXPECT_EQ(b.particles.count(ParticleKind::Wall) + b.particles.count(ParticleKind::Dummy), 1432u);
  EXPECT_EQ(b.particles.count(ParticleKind::Wall), 102u + 2u * 125u);  // depth < l0: floor row + side columns
  EXPECT_EQ(dummy_layers_for_radius(3.1), 3);
  EXPECT_EQ(dummy_layers_for_radius(4.0), 3);
  EXPECT_EQ(dummy_layers_for_radius(2.1), 2);
  EXPECT_NEAR(b.expected_max_speed, std::sqrt(2 * 9.8 * 0.396), 1e-9);  // top particle 0.396 + l0/2 - 0.004
  // Fluid particles at (i + 1/2) l0 from the faces.
  EXPECT_NEAR(b.particles.x[0], 0.004, 1e-12);
  EXPECT_NEAR(b.particles.y[0], 0.004, 1e-12);
}

TEST(SceneBuilder, WallLayerSitsHalfASpacingOutsideEveryFaceAndTheTankStandsOnTheLattice) {
  // A tank 0.8075 m wide is not a whole number of 0.01 m spacings: it stands on the lattice with
  // 80 of them (its far face at 0.80), so the floor's particles follow one another at l0 into the
  // corner and up the far wall, whose first layer is at 0.80 + l0/2. (With the far wall at
  // 0.8075 + l0/2 the floor ended 1.25 l0 short of it: a hole at the corner.)
  const Scene s = parse(kMinimal, {"wall[0].max=[0.8075, 1.0]"});
  const BuiltScene b = build_scene(s);
  const auto& ps = b.particles;
  double first_right_wall = 1e9, last_left_wall = -1e9, lowest_floor_wall = 1e9, highest_floor_wall = -1e9;
  std::vector<double> floor_row;  // the wall layer under the fluid, along x
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (ps.kind[i] == static_cast<std::uint8_t>(ParticleKind::Fluid)) continue;
    if (ps.x[i] > 0.79 && ps.y[i] > 0.0) first_right_wall = std::min(first_right_wall, ps.x[i]);
    if (ps.x[i] < 0.0) last_left_wall = std::max(last_left_wall, ps.x[i]);
    if (ps.y[i] < 0.0) {
      lowest_floor_wall = std::min(lowest_floor_wall, ps.y[i]);
      highest_floor_wall = std::max(highest_floor_wall, ps.y[i]);
      if (std::abs(ps.y[i] + 0.005) < 1e-12) floor_row.push_back(ps.x[i]);
    }
  }
  EXPECT_NEAR(first_right_wall, 0.80 + 0.005, 1e-12);
  EXPECT_NEAR(b.tanks.at(0).max[0], 0.80, 1e-12);
  EXPECT_NEAR(last_left_wall, -0.005, 1e-12);
  EXPECT_NEAR(highest_floor_wall, -0.005, 1e-12);
  EXPECT_NEAR(lowest_floor_wall, -0.035, 1e-12);  // wall layer + 3 dummy layers
  std::sort(floor_row.begin(), floor_row.end());
  ASSERT_GT(floor_row.size(), 80u);
  for (std::size_t k = 1; k < floor_row.size(); ++k) EXPECT_NEAR(floor_row[k] - floor_row[k - 1], 0.01, 1e-12) << k;
  // No particle sits inside the tank's inner box apart from the fluid.
  for (std::size_t i = 0; i < ps.size(); ++i)
    if (ps.kind[i] != static_cast<std::uint8_t>(ParticleKind::Fluid))
      EXPECT_FALSE(ps.x[i] > 0.0 && ps.x[i] < 0.80 && ps.y[i] > 0.0) << i;
  // A region reaching to the written face, on a lattice offset by 0.003 m: its last column
  // (x = 0.798) would sit 0.7 l0 from the far wall and is dropped; the others stay.
  const Scene offset = parse(kMinimal, {"wall[0].max=[0.8075, 1.0]", "fluid_region[0].min=[0.003, 0.0]",
                                        "fluid_region[0].max=[0.8075, 0.1]"});
  const BuiltScene c = build_scene(offset);
  double rightmost = 0.0;
  for (std::size_t i = 0; i < c.particles.size(); ++i)
    if (c.particles.kind[i] == static_cast<std::uint8_t>(ParticleKind::Fluid)) rightmost = std::max(rightmost, c.particles.x[i]);
  EXPECT_NEAR(rightmost, 0.788, 1e-12);
  EXPECT_EQ(c.particles.count(ParticleKind::Fluid), 79u * 10u);
}

TEST(Scene, RestingColumnProbeKeys) {
  const std::string text = std::string(kMinimal) +
                           "\n[[probe]]\ntype = \"resting_column\"\nsample_interval = 0.05\ndepth_fraction = 0.5\n";
  const Scene s = parse(text);
  ASSERT_EQ(s.probes.size(), 1u);
  EXPECT_EQ(s.probes[0].type, ProbeType::RestingColumn);
  EXPECT_EQ(s.probes[0].name, "resting_column0");
  EXPECT_DOUBLE_EQ(s.probes[0].sample_interval, 0.05);
  EXPECT_DOUBLE_EQ(s.probes[0].depth_fraction, 0.5);
  EXPECT_DOUBLE_EQ(s.probes[0].interior_depth, 3.0);
  EXPECT_FALSE(s.probes[0].settle_time.has_value());
  // The resolved scene reads back the same.
  const Scene again = parse_scene_text(resolved_scene_toml(s), "again.toml");
  EXPECT_DOUBLE_EQ(again.probes[0].sample_interval, 0.05);
  expect_error(text, "probe[0].depth_fraction", "must be in (0, 1]", {"probe[0].depth_fraction=0"});
  expect_error(text, "probe[0].sample_interval", "must be positive", {"probe[0].sample_interval=0"});
  expect_error(text, "probe[0].settle_time", "must be in [0, end_time)", {"probe[0].settle_time=5"});
  expect_error(text, "probe[0].position", "unknown key", {"probe[0].position=[0.1, 0.1]"});
}

TEST(Scene, WaterHeightProbeKeys) {
  const std::string text = std::string(kMinimal) + "\n[[probe]]\ntype = \"water_height\"\nname = \"H1\"\nposition = [0.3, 0.0]\n";
  const Scene s = parse(text);
  ASSERT_EQ(s.probes.size(), 1u);
  EXPECT_EQ(s.probes[0].type, ProbeType::WaterHeight);
  EXPECT_EQ(s.probes[0].name, "H1");
  EXPECT_DOUBLE_EQ(s.probes[0].position[0], 0.3);
  EXPECT_FALSE(s.probes[0].radius.has_value());  // 2 l0
  const Scene again = parse_scene_text(resolved_scene_toml(s), "again.toml");
  EXPECT_EQ(again.probes[0].type, ProbeType::WaterHeight);
  EXPECT_DOUBLE_EQ(again.probes[0].position[0], 0.3);
  expect_error(text, "probe[0].radius", "must be positive", {"probe[0].radius=0"});
  expect_error(text, "probe[0].position", "expected 2 components", {"probe[0].position=[0.1, 0.1, 0.1]"});
  expect_error(text, "probe[0].settle_time", "unknown key", {"probe[0].settle_time=0.1"});
}

TEST(Scene, WaterHeightLevelAndPressureSampleKeys) {
  const std::string gauge = std::string(kMinimal) + "\n[[probe]]\ntype = \"water_height\"\nposition = [0.3, 0.0]\n";
  EXPECT_FALSE(parse(gauge).probes[0].water_fraction);  // "top_particle"
  const Scene s = parse(gauge + "level = \"water_fraction\"\nradius = 0.05\n");
  EXPECT_TRUE(s.probes[0].water_fraction);
  EXPECT_TRUE(parse_scene_text(resolved_scene_toml(s), "again.toml").probes[0].water_fraction);
  expect_error(gauge, "probe[0].level", "is not one of", {"probe[0].level=\"highest\""});
  expect_error(gauge + "level = \"water_fraction\"\n", "probe[0].radius", "at least the spacing",
               {"probe[0].radius=0.001"});
  // A pressure probe averages fluid and wall under MPS and under SPH's extrapolated boundary, the
  // fluid alone under SPH's dynamic boundary, unless told.
  const std::string probe = "\n[[probe]]\ntype = \"pressure\"\nposition = [0.1, 0.05]\n";
  const std::string mps = std::string(kMinimal) + probe;
  EXPECT_FALSE(parse(mps).probes[0].fluid_only);
  EXPECT_TRUE(parse(mps + "sample = \"fluid\"\n").probes[0].fluid_only);
  const Scene sph = parse(mps, {"simulation.method=\"sph\""});
  EXPECT_TRUE(sph.probes[0].fluid_only);
  EXPECT_TRUE(parse_scene_text(resolved_scene_toml(sph), "again.toml").probes[0].fluid_only);
  EXPECT_FALSE(parse(mps + "sample = \"fluid_and_wall\"\n", {"simulation.method=\"sph\""}).probes[0].fluid_only);
  const Scene adami = parse(mps, {"simulation.method=\"sph\"", "sph.boundary=\"adami\""});
  EXPECT_FALSE(adami.probes[0].fluid_only);
  EXPECT_FALSE(parse_scene_text(resolved_scene_toml(adami), "again.toml").probes[0].fluid_only);
  EXPECT_TRUE(parse(mps + "sample = \"fluid\"\n", {"simulation.method=\"sph\"", "sph.boundary=\"adami\""}).probes[0].fluid_only);
  expect_error(mps, "probe[0].sample", "is not one of", {"probe[0].sample=\"wall\""});
}
