// Geometry commands as a user meets them: `ringflow voxelise` (broken inputs, output, cache) and
// `ringflow pump-geometry`; the pump generator's meshes measured from the mesh.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "geometry/mesh.hpp"
#include "geometry/pump.hpp"
#include "geometry/voxelise.hpp"
#include "io/hdf5_writer.hpp"
#include "test_util.hpp"

using namespace ringflow;
using namespace ringflow::geometry;

namespace {
const std::string kBinary = RINGFLOW_BINARY;
const std::filesystem::path kMeshes = std::filesystem::path(RINGFLOW_SOURCE_DIR) / "meshes" / "test";
constexpr double kPi = 3.14159265358979323846;

struct Fixture {
  std::filesystem::path dir;
  explicit Fixture(const std::string& name) : dir(test::temp_dir(name)) {}
  ~Fixture() { std::filesystem::remove_all(dir); }
  test::CommandResult run(const std::string& args) {
    return test::run_command("RINGFLOW_CACHE_DIR='" + (dir / "cache").string() + "' " + kBinary + " " + args, dir / "log.txt");
  }
};
std::string q(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

// Blade count from the mesh: the vertices at the largest distance from the impeller axis (the
// tips), grouped by angle.
int count_blades(const TriangleMesh& m, const Vec3& axis) {
  Real rmax = 0.0;
  for (const auto& v : m.vertices) rmax = std::max(rmax, std::hypot(v[0] - axis[0], v[1] - axis[1]));
  std::vector<Real> angles;
  for (const auto& v : m.vertices)
    if (std::hypot(v[0] - axis[0], v[1] - axis[1]) > rmax * (1 - 1e-6)) angles.push_back(std::atan2(v[1] - axis[1], v[0] - axis[0]));
  std::sort(angles.begin(), angles.end());
  int groups = 0;
  for (std::size_t i = 0; i < angles.size(); ++i) {
    const Real prev = i == 0 ? angles.back() - 2 * kPi : angles[i - 1];
    if (angles[i] - prev > 0.2) ++groups;  // a tip is ~0.06 rad wide, blades >= 0.39 rad apart here
  }
  return groups;
}
}  // namespace

TEST(GeometryCli, BrokenMeshesExitTwoNamingFileAndProblem) {
  Fixture f("geo_broken");
  struct Case {
    std::string file, message;
  };
  const std::vector<Case> cases = {
      {"absent.stl", "mesh: mesh file not found"},
      {"empty.stl", "mesh: empty mesh file (0 bytes)"},
      {"garbage.stl", "mesh: truncated binary STL, or not an STL file"},
      {"garbage.obj", "mesh: cannot read the mesh (OBJ"},
      {"truncated_binary.stl", "mesh: truncated binary STL, or not an STL file: the header announces 1280 triangles (64084 bytes) but the file has 5101 bytes"},
      {"truncated_ascii.stl", "mesh: truncated ASCII STL: no 'endsolid'"},
      {"degenerate_only.stl", "mesh: no usable triangle: all 3 triangles are degenerate"},
      {"open_box.stl", "mesh: the mesh is not closed: 4 hole edges (edges of a single triangle), one at ("},
  };
  for (const auto& c : cases) {
    const auto file = kMeshes / c.file;
    const auto r = f.run("voxelise " + q(file) + " --spacing 0.005 --out " + q(f.dir / "v.h5"));
    EXPECT_EQ(r.exit_code, 2) << c.file << ": " << r.output;
    EXPECT_NE(r.output.find(file.string() + ": " + c.message), std::string::npos) << r.output;
    EXPECT_FALSE(std::filesystem::exists(f.dir / "v.h5")) << c.file;
  }
  // Not a mesh file at all: a directory, a device.
  auto bad = f.run("voxelise " + q(kMeshes) + " --spacing 0.005 --out " + q(f.dir / "v.h5"));
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find(": mesh: is a directory, not a mesh file"), std::string::npos) << bad.output;
  bad = f.run("voxelise /dev/zero --spacing 0.005 --out " + q(f.dir / "v.h5"));
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("/dev/zero: mesh: is not a regular file"), std::string::npos) << bad.output;
  EXPECT_FALSE(std::filesystem::exists(f.dir / "v.h5"));
  // --out naming a folder writes into it, under the mesh's name.
  std::filesystem::create_directories(f.dir / "into");
  bad = f.run("voxelise " + q(kMeshes / "sphere.stl") + " --spacing 0.01 --no-cache --out " + q(f.dir / "into"));
  EXPECT_EQ(bad.exit_code, 0) << bad.output;
  EXPECT_TRUE(std::filesystem::exists(f.dir / "into" / "sphere_voxels.h5"));
  EXPECT_FALSE(std::filesystem::exists(f.dir / "into.h5"));
  // Degenerate triangles in a usable mesh: dropped with a counted warning, the rest voxelised.
  auto r = f.run("voxelise " + q(kMeshes / "sphere_degenerate.stl") + " --spacing 0.005 --no-cache --out " + q(f.dir / "v.h5"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("warning: dropped 7 degenerate triangles"), std::string::npos) << r.output;
  // Bad options.
  EXPECT_EQ(f.run("voxelise " + q(kMeshes / "sphere.stl")).exit_code, 2);
  r = f.run("voxelise " + q(kMeshes / "sphere.stl") + " --spacing 0.005 --units furlong");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--units: unknown units 'furlong'"), std::string::npos) << r.output;
  r = f.run("voxelise " + q(kMeshes / "sphere.stl") + " --spacing 0.005 --fill inside");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--fill: only a container"), std::string::npos) << r.output;
  // The memory guard, with its estimate.
  std::filesystem::remove(f.dir / "v.h5");
  r = f.run("voxelise " + q(kMeshes / "sphere.stl") + " --spacing 0.0001 --memory-limit 1e8 --no-cache --out " + q(f.dir / "v.h5"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("would need about"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(f.dir / "v.h5"));
}

TEST(GeometryCli, VoxeliseWritesParticlesAndTheCacheSkipsARerun) {
  Fixture f("geo_cache");
  const auto mesh = f.dir / "shape.stl";
  std::filesystem::copy_file(kMeshes / "sphere.stl", mesh);
  const std::string args = "voxelise " + q(mesh) + " --spacing 0.004 --out " + q(f.dir / "a.h5");
  auto r = f.run(args);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("from the cache"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("particles "), std::string::npos);
  ASSERT_TRUE(std::filesystem::exists(f.dir / "a.h5"));
  ASSERT_TRUE(std::filesystem::exists(f.dir / "a.xdmf"));
  const auto first = read_particle_file(f.dir / "a.h5");
  ASSERT_EQ(first.frames.size(), 1u);
  EXPECT_EQ(first.method, "voxelise");
  EXPECT_DOUBLE_EQ(first.spacing, 0.004);
  EXPECT_GT(first.frames[0].size(), 1000u);
  for (auto k : first.frames[0].kind) EXPECT_TRUE(k == 1 || k == 2);

  r = f.run(args);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("from the cache"), std::string::npos) << r.output;
  const auto again = read_particle_file(f.dir / "a.h5");
  EXPECT_EQ(again.frames[0].position, first.frames[0].position);
  EXPECT_EQ(again.frames[0].kind, first.frames[0].kind);

  // Another spacing, placement or role is another entry.
  r = f.run(args + " --translate 0.001,0,0");
  EXPECT_EQ(r.output.find("from the cache"), std::string::npos) << r.output;
  r = f.run(args + " --role container");
  EXPECT_EQ(r.output.find("from the cache"), std::string::npos) << r.output;
  // A changed mesh under the same name is a miss: the box's particles, not the sphere's.
  std::filesystem::copy_file(kMeshes / "box.stl", mesh, std::filesystem::copy_options::overwrite_existing);
  r = f.run(args);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("from the cache"), std::string::npos) << r.output;
  const auto box = read_particle_file(f.dir / "a.h5");
  EXPECT_NE(box.frames[0].size(), first.frames[0].size());
}

TEST(GeometryCli, ContainerFillAndTwoDimensions) {
  Fixture f("geo_fill");
  auto r = f.run("voxelise " + q(kMeshes / "box.stl") + " --spacing 0.002 --role container --fill inside --no-cache --out " +
                 q(f.dir / "c.h5"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto c = read_particle_file(f.dir / "c.h5");
  std::size_t fluid = 0;
  for (auto k : c.frames[0].kind) fluid += k == 0;
  EXPECT_EQ(fluid, 30u * 20u * 25u);
  // 2D: the plane z = 0 of the mesh; the box's slice is 30 x 20 points, 4 layers around it.
  r = f.run("voxelise " + q(kMeshes / "box.stl") + " --spacing 0.002 --dimension 2 --role container --fill inside --no-cache --out " +
            q(f.dir / "d.h5"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto d = read_particle_file(f.dir / "d.h5");
  EXPECT_EQ(d.dimension, 2);
  std::size_t counts[3] = {0, 0, 0};
  for (auto k : d.frames[0].kind) ++counts[k];
  EXPECT_EQ(counts[0], 30u * 20u);
  EXPECT_EQ(counts[1], 32u * 22u - 30u * 20u);
  for (std::size_t i = 0; i < d.frames[0].size(); ++i) EXPECT_EQ(d.frames[0].position[3 * i + 2], 0.0);
  // A slice through the cylinder's axis (the plane x = 0.0011): a 0.06 x 0.08 rectangle.
  r = f.run("voxelise " + q(kMeshes / "cylinder.stl") +
            " --spacing 0.002 --dimension 2 --slice-normal 1,0,0 --slice-offset 0.0011 --role container --fill inside --no-cache --out " +
            q(f.dir / "s.h5"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto sl = read_particle_file(f.dir / "s.h5");
  std::size_t sfluid = 0;
  for (auto k : sl.frames[0].kind) sfluid += k == 0;
  EXPECT_NEAR(static_cast<double>(sfluid), 0.06 * 0.08 / (0.002 * 0.002), 0.05 * 1200.0);
  EXPECT_EQ(f.run("voxelise " + q(kMeshes / "cylinder.stl") + " --spacing 0.002 --slice-offset 0.1").exit_code, 2);  // 3D
  r = f.run("voxelise " + q(kMeshes / "cylinder.stl") + " --spacing 0.002 --dimension 2 --slice-offset 0.1 --no-cache");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("mesh: the 2D slice misses the mesh"), std::string::npos) << r.output;
}

TEST(GeometryPump, MeshesAreClosedWithTheBladesAndEccentricityAsked) {
  for (const auto& [blades, ecc, angle] : std::vector<std::tuple<int, Real, Real>>{{12, 0.008, 0.0}, {7, 0.005, 30.0}, {16, 0.0, -20.0}}) {
    PumpParams p;
    p.blades = blades;
    p.eccentricity = ecc;
    p.blade_angle = angle;
    TriangleMesh imp = make_impeller(p);
    TriangleMesh cas = make_casing(p);
    EXPECT_EQ(weld_and_clean(imp), 0u);
    const MeshReport ri = analyse(imp), rc = analyse(cas);
    EXPECT_TRUE(ri.closed && ri.oriented) << blades;
    EXPECT_TRUE(rc.closed && rc.oriented);
    EXPECT_GT(ri.volume, 0.0);
    // Eccentricity from the mesh: the impeller's volume centroid (on its axis by symmetry) against
    // the casing's.
    EXPECT_NEAR(ri.centroid[0] - rc.centroid[0], ecc, 1e-6) << blades;
    EXPECT_NEAR(ri.centroid[1] - rc.centroid[1], 0.0, 1e-6);
    EXPECT_NEAR(rc.centroid[0], 0.0, 1e-9);
    EXPECT_EQ(count_blades(imp, ri.centroid), blades);
    // Volume: hub disc plus blades (thickness x span, the curved ones longer), times the length.
    const Real flat = kPi * p.hub_radius * p.hub_radius + blades * p.blade_thickness * (p.impeller_radius - p.hub_radius);
    EXPECT_GT(ri.volume, 0.97 * flat * p.length);
    EXPECT_LT(ri.volume, (angle == 0.0 ? 1.01 : 1.25) * flat * p.length);
    // The casing: radius and length + clearances.
    EXPECT_NEAR(rc.max[0], p.casing_radius, 1e-12);
    EXPECT_NEAR(rc.max[2] - rc.min[2], p.length + 2 * p.clearance, 1e-12);
    EXPECT_NEAR(ri.max[2] - ri.min[2], p.length, 1e-12);
    // The tips: radius and, for curved blades, the turn measured from the mesh.
    Real rmax = 0.0;
    for (const auto& v : imp.vertices) rmax = std::max(rmax, std::hypot(v[0] - ecc, v[1]));
    EXPECT_NEAR(rmax, p.impeller_radius, 1e-9);
    EXPECT_GT(ri.min[0], -p.casing_radius);
    EXPECT_LT(ri.max[0] + 0.0, p.casing_radius);
  }
  PumpParams bad;
  bad.eccentricity = 0.02;
  EXPECT_THROW(make_impeller(bad), std::invalid_argument);
  bad = PumpParams{};
  bad.blades = 40;
  EXPECT_THROW(make_impeller(bad), std::invalid_argument);
}

TEST(GeometryPump, CommandWritesClosedStlFiles) {
  Fixture f("geo_pump");
  auto r = f.run("pump-geometry --blades 9 --eccentricity 0.006 --blade-angle 25 --out " + q(f.dir / "pump"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* name : {"impeller.stl", "casing.stl"}) {
    const auto imported = import_mesh(f.dir / "pump" / name, Placement{});
    const auto rep = analyse(imported.mesh);
    EXPECT_TRUE(rep.closed && rep.oriented) << name;
    EXPECT_EQ(imported.degenerate_dropped, 0u);
  }
  const auto imp = import_mesh(f.dir / "pump" / "impeller.stl", Placement{});
  const auto rep = analyse(imp.mesh);
  EXPECT_EQ(count_blades(imp.mesh, rep.centroid), 9);
  EXPECT_NEAR(rep.centroid[0], 0.006, 1e-6);
  r = f.run("pump-geometry --eccentricity 0.05 --out " + q(f.dir / "bad"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--casing-radius: the impeller"), std::string::npos) << r.output;
  EXPECT_EQ(f.run("pump-geometry --blades 9").exit_code, 2);  // no --out
}
