// Geometry: mesh import and report, the inside test, FCL distances and the voxelisation against
// analytic shapes (meshes/test/, written by scripts/make_test_meshes.py).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <random>
#include <set>

#include "geometry/distance.hpp"
#include "geometry/inside.hpp"
#include "geometry/mesh.hpp"
#include "geometry/voxelise.hpp"
#include "test_util.hpp"

using namespace ringflow;
using namespace ringflow::geometry;

namespace {
const std::filesystem::path kMeshes = std::filesystem::path(RINGFLOW_SOURCE_DIR) / "meshes" / "test";
constexpr double kPi = 3.14159265358979323846;

struct Loaded {
  ImportResult imported;
  MeshReport report;
};
Loaded load(const std::string& name, const Placement& p = {}) {
  Loaded l;
  l.imported = import_mesh(kMeshes / name, p);
  l.report = analyse(l.imported.mesh);
  return l;
}

Voxels run(const Loaded& l, Real spacing, Role role, bool fill = false, Real radius = 3.1) {
  VoxelOptions o;
  o.spacing = spacing;
  o.role = role;
  o.fill = fill;
  o.radius = radius;
  return voxelise(l.imported.mesh, l.report, o, "test", "mesh");
}

// Analytic signed distances (negative inside) of the shapes of make_test_meshes.py.
const Vec3 kSphereC{0.0013, -0.0007, 0.0011};
constexpr Real kSphereR = 0.05;
Real sphere_sdf(const Vec3& p) {
  return std::sqrt(std::pow(p[0] - kSphereC[0], 2) + std::pow(p[1] - kSphereC[1], 2) + std::pow(p[2] - kSphereC[2], 2)) - kSphereR;
}
const Vec3 kBoxMin{-0.0303, -0.0201, -0.0252}, kBoxMax{0.0297, 0.0199, 0.0248};
Real box_sdf(const Vec3& p) {
  Real outside = 0.0, inside = -INFINITY;
  for (int a = 0; a < 3; ++a) {
    const Real d = std::max(kBoxMin[a] - p[a], p[a] - kBoxMax[a]);
    outside += std::pow(std::max(d, 0.0), 2);
    inside = std::max(inside, d);
  }
  return outside > 0.0 ? std::sqrt(outside) : inside;
}
Real cylinder_sdf(const Vec3& p) {
  const Real r = std::hypot(p[0] - 0.0011, p[1] - 0.0009) - 0.03, z = std::abs(p[2]) - 0.04;
  return std::max(r, z) > 0.0 ? std::hypot(std::max(r, 0.0), std::max(z, 0.0)) : std::max(r, z);
}
Real torus_sdf(const Vec3& p) {
  const Real x = p[0] - 0.0007, y = p[1] + 0.0011, z = p[2] - 0.0013;
  return std::hypot(std::hypot(x, y) - 0.04, z) - 0.015;
}

// Every particle against the analytic shape: with `tol` the mesh's deviation from the shape
// (chord error plus the 2^-16 m rounding of the vertices).
void check_layers(const Voxels& v, const std::function<Real(const Vec3&)>& sdf, Real l0, Real depth, Role role, Real tol) {
  for (std::size_t i = 0; i < v.size(); ++i) {
    const Real s = role == Role::Solid ? -sdf(v.position[i]) : sdf(v.position[i]);  // depth into the layers
    if (v.kind[i] == static_cast<std::uint8_t>(ParticleKind::Fluid)) {
      ASSERT_LT(s, tol) << "fluid outside the container at " << i;
      continue;
    }
    ASSERT_GT(s, -tol) << "layer particle on the wrong side at " << i;
    ASSERT_LT(s, depth + tol) << "particle deeper than the layers at " << i;
    if (v.kind[i] == static_cast<std::uint8_t>(ParticleKind::Wall)) ASSERT_LT(s, l0 + tol) << "wall particle deeper than l0";
    else ASSERT_GT(s, l0 - tol) << "dummy particle within l0 of the surface";
  }
}

// Every lattice point of the box [lo, hi] that lies clearly within the layers (or the fill) is
// a particle of the right kind.
void check_coverage(const Voxels& v, const std::function<Real(const Vec3&)>& sdf, Real l0, Real depth, Role role, Real tol,
                    const Vec3& lo, const Vec3& hi) {
  std::map<std::array<long, 3>, std::uint8_t> got;
  for (std::size_t i = 0; i < v.size(); ++i) {
    std::array<long, 3> key;
    for (int a = 0; a < 3; ++a) key[a] = std::lround(v.position[i][a] / l0 - 0.5);
    got[key] = v.kind[i];
  }
  const Lattice L = lattice_covering(lo, hi, l0, 3, 0.0);
  std::size_t checked = 0;
  for (long k = 0; k < L.n[2]; ++k)
    for (long j = 0; j < L.n[1]; ++j)
      for (long i = 0; i < L.n[0]; ++i) {
        const Vec3 p{L.coordinate(0, i), L.coordinate(1, j), L.coordinate(2, k)};
        const Real s = role == Role::Solid ? -sdf(p) : sdf(p);
        const std::array<long, 3> key{L.lo[0] + i, L.lo[1] + j, L.lo[2] + k};
        const auto it = got.find(key);
        if (s > tol && s < l0 - tol) {
          ASSERT_TRUE(it != got.end() && it->second == static_cast<std::uint8_t>(ParticleKind::Wall)) << p[0] << " " << p[1] << " " << p[2];
          ++checked;
        } else if (s > l0 + tol && s < depth - tol) {
          ASSERT_TRUE(it != got.end() && it->second == static_cast<std::uint8_t>(ParticleKind::Dummy)) << p[0] << " " << p[1] << " " << p[2];
          ++checked;
        } else if (s > depth + tol) {
          ASSERT_TRUE(it == got.end()) << "a particle deeper than the layers";
        } else if (s < -tol) {
          const bool fluid = it != got.end() && it->second == static_cast<std::uint8_t>(ParticleKind::Fluid);
          ASSERT_TRUE(it == got.end() || fluid) << "a layer particle on the wrong side";
        }
      }
  EXPECT_GT(checked, 100u);
}

std::vector<std::array<long, 3>> keys(const Voxels& v, Real l0) {
  std::vector<std::array<long, 3>> out;
  for (std::size_t i = 0; i < v.size(); ++i)
    out.push_back({std::lround(v.position[i][0] / l0 - 0.5), std::lround(v.position[i][1] / l0 - 0.5),
                   std::lround(v.position[i][2] / l0 - 0.5)});
  return out;
}
}  // namespace

TEST(GeometryImport, ReportOfTheTestShapes) {
  const auto sphere = load("sphere.stl");
  EXPECT_EQ(sphere.imported.format, "stl-binary");
  EXPECT_EQ(sphere.report.triangles, 1280u);
  EXPECT_EQ(sphere.report.vertices, 642u);
  EXPECT_TRUE(sphere.report.closed);
  EXPECT_TRUE(sphere.report.oriented);
  EXPECT_NEAR(sphere.report.volume, 4.0 / 3.0 * kPi * std::pow(kSphereR, 3), 0.01 * 4.0 / 3.0 * kPi * std::pow(kSphereR, 3));
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(sphere.report.centroid[a], kSphereC[a], 1e-5);
  const auto box = load("box.stl");
  EXPECT_EQ(box.report.triangles, 12u);
  EXPECT_TRUE(box.report.oriented);
  const Vec3 e{box.report.max[0] - box.report.min[0], box.report.max[1] - box.report.min[1], box.report.max[2] - box.report.min[2]};
  EXPECT_NEAR(box.report.volume, e[0] * e[1] * e[2], 1e-15);
  EXPECT_NEAR(box.report.area, 2 * (e[0] * e[1] + e[0] * e[2] + e[1] * e[2]), 1e-15);
  EXPECT_NEAR(box.report.volume, 0.06 * 0.04 * 0.05, 0.001 * 0.06 * 0.04 * 0.05);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(box.report.min[a], kBoxMin[a], 2e-5);
    EXPECT_NEAR(box.report.max[a], kBoxMax[a], 2e-5);
  }
  const auto torus = load("torus.stl");
  EXPECT_TRUE(torus.report.oriented);
  EXPECT_NEAR(torus.report.volume, 2 * kPi * kPi * 0.04 * 0.015 * 0.015, 0.01 * 2 * kPi * kPi * 0.04 * 0.015 * 0.015);
}

TEST(GeometryImport, AsciiBinaryObjAndUnitsGiveTheSameParticles) {
  const Real l0 = 0.004;
  const auto bin = run(load("sphere.stl"), l0, Role::Solid);
  const auto ascii_mesh = load("sphere_ascii.stl");
  EXPECT_EQ(ascii_mesh.imported.format, "stl-ascii");
  const auto ascii = run(ascii_mesh, l0, Role::Solid);
  const auto obj_mesh = load("sphere.obj");
  EXPECT_EQ(obj_mesh.imported.format, "obj");
  const auto obj = run(obj_mesh, l0, Role::Solid);
  ASSERT_GT(bin.size(), 1000u);
  EXPECT_EQ(bin.position, ascii.position);
  EXPECT_EQ(bin.kind, ascii.kind);
  EXPECT_EQ(bin.position, obj.position);
  EXPECT_EQ(bin.kind, obj.kind);

  // Millimetres with units = "mm": the same particles except where rounding decides (lattice
  // points within 1e-6 l0 of the surface, or of the depth thresholds).
  Placement mm;
  mm.scale = units_factor("mm");
  const auto mm_mesh = load("sphere_mm.stl", mm);
  for (std::size_t i = 0; i < mm_mesh.imported.mesh.vertices.size(); ++i)
    for (int a = 0; a < 3; ++a) ASSERT_NEAR(mm_mesh.imported.mesh.vertices[i][a], load("sphere.stl").imported.mesh.vertices[i][a], 1e-12);
  const auto in_mm = run(mm_mesh, l0, Role::Solid);
  const SurfaceDistance dist(load("sphere.stl").imported.mesh);
  std::set<std::pair<std::array<long, 3>, int>> a, b;
  const auto ka = keys(bin, l0), kb = keys(in_mm, l0);
  for (std::size_t i = 0; i < ka.size(); ++i) a.insert({ka[i], bin.kind[i]});
  for (std::size_t i = 0; i < kb.size(); ++i) b.insert({kb[i], in_mm.kind[i]});
  std::vector<std::pair<std::array<long, 3>, int>> diff;
  std::set_symmetric_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(diff));
  for (const auto& [key, kind] : diff) {
    const Vec3 p{(static_cast<Real>(key[0]) + 0.5) * l0, (static_cast<Real>(key[1]) + 0.5) * l0, (static_cast<Real>(key[2]) + 0.5) * l0};
    const Real d = dist.distance(p);
    const Real D = (1 + 3.1) * l0;
    EXPECT_TRUE(d < 1e-6 * l0 || std::abs(d - l0) < 1e-6 * l0 || std::abs(d - D) < 1e-6 * l0) << "differs at distance " << d;
  }
}

TEST(GeometryImport, PlacementScalesRotatesAndTranslates) {
  Placement p;
  p.scale = 2.0;
  p.rotate_axis = {0.0, 0.0, 1.0};
  p.rotate_angle_deg = 90.0;
  p.translate = {1.0, 2.0, 3.0};
  const auto moved = load("box.stl", p);
  const auto box = load("box.stl");
  // x' = -2 y + 1, y' = 2 x + 2, z' = 2 z + 3
  EXPECT_NEAR(moved.report.min[0], -2 * box.report.max[1] + 1.0, 1e-12);
  EXPECT_NEAR(moved.report.max[0], -2 * box.report.min[1] + 1.0, 1e-12);
  EXPECT_NEAR(moved.report.min[1], 2 * box.report.min[0] + 2.0, 1e-12);
  EXPECT_NEAR(moved.report.min[2], 2 * box.report.min[2] + 3.0, 1e-12);
  EXPECT_NEAR(moved.report.volume, 8 * box.report.volume, 1e-12);
  EXPECT_TRUE(moved.report.oriented);
  // A rotation about a centre leaves the centre in place.
  Placement c;
  c.rotate_axis = {1.0, 1.0, 0.0};
  c.rotate_angle_deg = 37.0;
  c.rotate_center = load("sphere.stl").report.centroid;
  const auto sphere = load("sphere.stl", c);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(sphere.report.centroid[a], load("sphere.stl").report.centroid[a], 1e-9);
}

TEST(GeometryImport, OpenMeshIsAnErrorThatSaysWhere) {
  const auto open = load("open_box.stl");
  EXPECT_FALSE(open.report.closed);
  EXPECT_EQ(open.report.boundary_edges, 4u);
  ASSERT_TRUE(open.report.hole_at.has_value());
  EXPECT_NEAR((*open.report.hole_at)[0], kBoxMax[0], 2e-5);  // the missing face is at max x
  try {
    run(open, 0.005, Role::Solid);
    FAIL() << "an open mesh was voxelised";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("not closed: 4 hole edges"), std::string::npos) << what;
    EXPECT_NE(what.find("one at (0.0296"), std::string::npos) << what;
  }
  const auto deg = load("sphere_degenerate.stl");
  EXPECT_EQ(deg.imported.file_triangles, 1287u);
  EXPECT_EQ(deg.imported.degenerate_dropped, 7u);
  EXPECT_TRUE(deg.report.oriented);
}

TEST(GeometryInside, RowsThroughEdgesAndVerticesCountOnce) {
  // A cube whose y and z faces lie on lattice rows: rows run through its edges, vertices and the
  // diagonals of its x faces. Points strictly inside are inside, points outside are outside, and
  // a row on a face is inside or outside as a whole (never flipped after the cube).
  const Real l0 = 0.01;
  TriangleMesh m;
  const Real y0 = 2.5 * l0, y1 = 7.5 * l0, z0 = -3.5 * l0, z1 = 1.5 * l0, x0 = 0.013, x1 = 0.0731;
  for (int i = 0; i < 8; ++i) m.vertices.push_back({i & 1 ? x1 : x0, i & 2 ? y1 : y0, i & 4 ? z1 : z0});
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.triangles.push_back({static_cast<std::uint32_t>(q[0]), static_cast<std::uint32_t>(q[1]), static_cast<std::uint32_t>(q[2])});
    m.triangles.push_back({static_cast<std::uint32_t>(q[0]), static_cast<std::uint32_t>(q[2]), static_cast<std::uint32_t>(q[3])});
  }
  for (bool winding : {true, false}) {
    const Lattice L = lattice_covering({-0.05, -0.05, -0.05}, {0.15, 0.15, 0.05}, l0, 3, 0.0);
    const RowCrossings rc(m, L, winding);
    std::vector<std::uint8_t> in;
    for (std::size_t row = 0; row < L.rows(); ++row) {
      rc.classify_row(row, in);
      const Real y = L.coordinate(1, static_cast<long>(row % L.n[1])), z = L.coordinate(2, static_cast<long>(row / L.n[1]));
      const bool strictly = y > y0 + 1e-9 && y < y1 - 1e-9 && z > z0 + 1e-9 && z < z1 - 1e-9;
      const bool on_face = !strictly && y > y0 - 1e-9 && y < y1 + 1e-9 && z > z0 - 1e-9 && z < z1 + 1e-9;
      int first_inside = -1;
      for (long i = 0; i < L.n[0]; ++i) {
        const Real x = L.coordinate(0, i);
        const bool inside_x = x > x0 && x < x1;
        if (!inside_x || !(strictly || on_face)) {
          ASSERT_FALSE(in[static_cast<std::size_t>(i)]) << "outside point inside: row " << row << " x " << x;
        } else if (strictly) {
          ASSERT_TRUE(in[static_cast<std::size_t>(i)]) << "inside point outside: row " << row << " x " << x;
        } else {
          if (first_inside < 0) first_inside = in[static_cast<std::size_t>(i)];
          ASSERT_EQ(in[static_cast<std::size_t>(i)], first_inside) << "a row on a face flips";
        }
      }
    }
  }
}

TEST(GeometryInside, ArbitraryPointsAgainstTheAnalyticTorusAndSphere) {
  // inside_points (the fluid-against-mesh-wall test): random points, and a few sharing rays.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<Real> u(-0.07, 0.07);
  std::vector<Vec3> pts;
  for (int i = 0; i < 20000; ++i) pts.push_back({u(rng), u(rng), 0.4 * u(rng)});
  for (int i = 0; i < 200; ++i) pts.push_back({u(rng), pts[0][1], pts[0][2]});
  struct Shape {
    const char* file;
    std::function<Real(const Vec3&)> sdf;
    Real tol;
  };
  for (const auto& s : std::vector<Shape>{{"torus.stl", torus_sdf, 2e-4}, {"sphere.stl", sphere_sdf, 4.5e-4}}) {
    const auto mesh = load(s.file);
    for (bool winding : {true, false}) {
      const auto in = inside_points(mesh.imported.mesh, pts, winding);
      std::size_t checked = 0;
      for (std::size_t i = 0; i < pts.size(); ++i) {
        const Real d = s.sdf(pts[i]);
        if (std::abs(d) < s.tol) continue;
        ++checked;
        ASSERT_EQ(in[i] != 0, d < 0.0) << s.file << " point " << i;
      }
      EXPECT_GT(checked, 19000u);
    }
  }
}

TEST(GeometryInside, AnalyticShapesAsFilledContainers) {
  // Container + fill: fluid = the inside. The fluid count matches the mesh volume / l0^3 within a
  // tolerance that shrinks with l0 (surface points ~ area / l0^2 decide).
  struct Shape {
    const char* file;
    std::function<Real(const Vec3&)> sdf;
    Real tol;  // the mesh's deviation from the analytic surface
  };
  const std::vector<Shape> shapes = {{"sphere.stl", sphere_sdf, 4.5e-4},
                                     {"box.stl", box_sdf, 2e-5},
                                     {"cylinder.stl", cylinder_sdf, 2e-5 + 0.03 * (1 - std::cos(kPi / 96))},
                                     {"torus.stl", torus_sdf, 2e-4}};
  for (const auto& s : shapes) {
    const auto mesh = load(s.file);
    for (Real l0 : {0.004, 0.002}) {
      const auto v = run(mesh, l0, Role::Container, true);
      const Real D = 4.1 * l0;
      check_layers(v, s.sdf, l0, D, Role::Container, s.tol);
      const double expected = mesh.report.volume / (l0 * l0 * l0);
      const double error = std::abs(static_cast<double>(v.stats.fluid) - expected) / expected;
      const double surface_share = mesh.report.area * l0 / mesh.report.volume;  // points on the surface / all
      EXPECT_LT(error, 0.15 * surface_share) << s.file << " at " << l0;
    }
  }
}

TEST(GeometryVoxelise, SolidLayersMatchTheAnalyticShell) {
  // Solid sphere: wall (depth < l0) and dummy (depth < (1 + R) l0) layers; their count matches the
  // analytic shell volume / l0^3, ever closer as l0 shrinks; every lattice point clearly within
  // the layers is there, none deeper.
  const auto mesh = load("sphere.stl");
  // The mesh's inscribed radius (a face centre of the icosphere lies ~ 2.2e-4 below the sphere).
  const Real R = kSphereR - 2.2e-4;
  double previous = INFINITY;
  for (Real l0 : {0.005, 0.0025}) {
    const auto v = run(mesh, l0, Role::Solid);
    const Real D = 4.1 * l0;
    check_layers(v, sphere_sdf, l0, D, Role::Solid, 4.5e-4);
    check_coverage(v, sphere_sdf, l0, D, Role::Solid, 4.5e-4, {-0.06, -0.06, -0.06}, {0.06, 0.06, 0.06});
    const double shell = 4.0 / 3.0 * kPi * (std::pow(R, 3) - std::pow(R - D, 3)) / std::pow(l0, 3);
    const double wall = 4.0 / 3.0 * kPi * (std::pow(R, 3) - std::pow(R - l0, 3)) / std::pow(l0, 3);
    const double err = std::abs(static_cast<double>(v.stats.wall + v.stats.dummy) - shell) / shell;
    EXPECT_LT(err, 0.03) << l0;
    EXPECT_NEAR(static_cast<double>(v.stats.wall), wall, 0.05 * wall) << l0;
    EXPECT_LT(err, previous + 0.005);
    previous = err;
    EXPECT_EQ(v.stats.fluid, 0u);
  }
  // A box: the layers of an axis-aligned box on the lattice are whole layers: at l0 = 2 mm the
  // 30 x 20 x 25 lattice box has wall = all - (28 x 18 x 23), dummy down to depth 3.5 l0.
  const auto box = load("box.stl");
  const Real l0 = 0.002;
  const auto v = run(box, l0, Role::Solid);
  EXPECT_EQ(v.stats.wall, 30u * 20u * 25u - 28u * 18u * 23u);
  EXPECT_EQ(v.stats.wall + v.stats.dummy, 30u * 20u * 25u - 22u * 12u * 17u);
}

TEST(GeometryVoxelise, ContainerLayersOfCylinderAndTorus) {
  const Real l0 = 0.003;
  const auto cyl = run(load("cylinder.stl"), l0, Role::Container);
  check_layers(cyl, cylinder_sdf, l0, 4.1 * l0, Role::Container, 2e-5 + 0.03 * (1 - std::cos(kPi / 96)));
  check_coverage(cyl, cylinder_sdf, l0, 4.1 * l0, Role::Container, 2e-5 + 0.03 * (1 - std::cos(kPi / 96)),
                 {-0.05, -0.05, -0.06}, {0.05, 0.05, 0.06});
  const auto tor = run(load("torus.stl"), l0, Role::Solid);
  check_layers(tor, torus_sdf, l0, 4.1 * l0, Role::Solid, 2e-4);
  check_coverage(tor, torus_sdf, l0, 4.1 * l0, Role::Solid, 2e-4, {-0.06, -0.06, -0.02}, {0.06, 0.06, 0.02});
}

TEST(GeometryVoxelise, ContainerShellMatchesSteinersFormula) {
  // The layers outside a convex container fill its parallel body: V(K + D) - V(K) =
  // S D + M D^2 + 4/3 pi D^3 (Steiner), for the cylinder S = 2 pi r L + 2 pi r^2, M = pi L + pi^2 r.
  const auto mesh = load("cylinder.stl");
  const Real r = 0.03 * std::cos(kPi / 96), L = 0.08;  // the 96-gon's mean radius, about
  double previous = INFINITY;
  for (Real l0 : {0.004, 0.002}) {
    const auto v = run(mesh, l0, Role::Container);
    const Real D = 4.1 * l0;
    const double S = 2 * kPi * r * L + 2 * kPi * r * r, M = kPi * L + kPi * kPi * r;
    const double shell = (S * D + M * D * D + 4.0 / 3.0 * kPi * D * D * D) / std::pow(l0, 3);
    const double err = std::abs(static_cast<double>(v.size()) - shell) / shell;
    EXPECT_LT(err, 0.03) << l0;
    EXPECT_LT(err, previous + 0.005) << l0;
    previous = err;
  }
}

TEST(GeometryVoxelise, RotatedAndScaledBoxHoldsItsVolume) {
  Placement p;
  p.scale = 1.5;
  p.rotate_axis = {1.0, 1.0, 1.0};
  p.rotate_angle_deg = 30.0;
  p.translate = {0.011, -0.007, 0.003};
  const auto box = load("box.stl", p);
  EXPECT_NEAR(box.report.volume, 1.5 * 1.5 * 1.5 * load("box.stl").report.volume, 1e-12);
  for (Real l0 : {0.004, 0.002}) {
    const auto v = run(box, l0, Role::Container, true);
    const double expected = box.report.volume / std::pow(l0, 3);
    const double surface_share = box.report.area * l0 / box.report.volume;
    EXPECT_LT(std::abs(static_cast<double>(v.stats.fluid) - expected) / expected, 0.1 * surface_share) << l0;
  }
}

TEST(GeometryVoxelise, DistanceMatchesTheAnalyticSphere) {
  const auto mesh = load("sphere.stl");
  const SurfaceDistance dist(mesh.imported.mesh);
  for (const Vec3& p : std::vector<Vec3>{{0.0, 0.0, 0.0}, {0.03, 0.01, -0.02}, {0.08, 0.0, 0.0}, {0.04, 0.04, 0.04}})
    EXPECT_NEAR(dist.distance(p), std::abs(sphere_sdf(p)), 4.5e-4);
}

TEST(GeometryVoxelise, MemoryGuardRefusesWithTheEstimate) {
  const auto mesh = load("sphere.stl");
  VoxelOptions o;
  o.spacing = 1e-4;
  o.memory_limit_bytes = 64.0 * 1024 * 1024;
  double particles = 0.0;
  const double bytes = estimate_bytes(mesh.report, o, &particles);
  EXPECT_GT(bytes, o.memory_limit_bytes);
  EXPECT_GT(particles, 1e7);
  try {
    voxelise(mesh.imported.mesh, mesh.report, o, "sphere.stl", "mesh");
    FAIL() << "no memory guard";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("would need about"), std::string::npos) << what;
    EXPECT_NE(what.find("MiB"), std::string::npos) << what;
    EXPECT_NE(what.find("use a coarser spacing"), std::string::npos) << what;
  }
  // The estimate is an upper bound of what a voxelisation produces.
  o.spacing = 0.004;
  o.memory_limit_bytes = 0.0;
  estimate_bytes(mesh.report, o, &particles);
  const auto v = voxelise(mesh.imported.mesh, mesh.report, o, "sphere.stl", "mesh");
  EXPECT_GE(particles, static_cast<double>(v.size()));
  EXPECT_LT(particles, 3.0 * static_cast<double>(v.size()));
}

TEST(GeometryImport, VerticesApartByRoundOffWeldAndABackToBackMeshIsRefused) {
  const auto dir = std::filesystem::temp_directory_path() / "ringflow_test_weld";
  std::filesystem::create_directories(dir);
  // An octahedron whose top vertex is stored once per adjacent face, the copies 1e-17 m apart (as
  // sin(pi) R leaves them at a sphere's pole; near 0 even single precision keeps them apart):
  // welded by a tolerance relative to the box, it is closed (compared exactly, it had 4 holes).
  {
    std::ofstream obj(dir / "octa.obj");
    obj << "v 0.05 0 0\nv -0.05 0 0\nv 0 0.05 0\nv 0 -0.05 0\nv 0 0 -0.05\n"
        << "v 0 0 0.05\nv 1e-17 0 0.05\nv 0 -1e-17 0.05\nv -1e-17 1e-17 0.05\n"
        << "f 1 3 6\nf 3 2 7\nf 2 4 8\nf 4 1 9\nf 3 1 5\nf 2 3 5\nf 4 2 5\nf 1 4 5\n";
  }
  const auto octa = import_mesh(dir / "octa.obj", Placement{});
  const auto report = analyse(octa.mesh);
  EXPECT_EQ(report.vertices, 6u);
  EXPECT_TRUE(report.closed);
  EXPECT_NEAR(report.volume, 4.0 / 3.0 * 0.05 * 0.05 * 0.05, 1e-10);  // |x| + |y| + |z| <= a: 4 a^3 / 3
  EXPECT_NO_THROW(require_closed(report, "octa.obj", "mesh"));
  // Two faces back to back: closed and consistently oriented, but no volume, so no particle.
  {
    std::ofstream obj(dir / "flat.obj");
    obj << "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf 1 2 3\nf 1 3 2\n";
  }
  const auto flat = import_mesh(dir / "flat.obj", Placement{});
  const auto flat_report = analyse(flat.mesh);
  EXPECT_TRUE(flat_report.closed);
  try {
    require_closed(flat_report, "flat.obj", "mesh");
    ADD_FAILURE() << "a zero-volume mesh was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("flat.obj: mesh: the mesh is closed but encloses no volume"), std::string::npos)
        << e.what();
  }
  std::filesystem::remove_all(dir);
}
