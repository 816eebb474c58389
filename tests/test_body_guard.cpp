// The penetration guard (geometry/body_guard.hpp): fluid particles inside a moving body are put
// back at the nearest surface point + l0/2 along the normal, with the body's normal velocity;
// everything else is untouched. Primitives (exact) and meshes (FCL), 2D and 3D.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <numbers>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <omp.h>

#include "core/particles.hpp"
#include "geometry/body_guard.hpp"
#include "geometry/distance.hpp"
#include "geometry/inside.hpp"
#include "geometry/mesh.hpp"
#include "geometry/scene_meshes.hpp"
#include "model/scene.hpp"
#include "test_util.hpp"

// Counts operator new calls (the guard must allocate nothing per call after the first).
namespace {
std::atomic<long> g_allocations{0};
}
void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size > 0 ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

using namespace ringflow;
using namespace ringflow::geometry;

namespace {
const std::filesystem::path kImpeller = std::filesystem::path(RINGFLOW_SOURCE_DIR) / "meshes" / "variants" / "r50_gap2mm" / "impeller.stl";  // axis at 8 mm
constexpr double kTol = 1e-12;


Scene scene_of(int d, double l0) {
  Scene s;
  s.file = "guard_test.toml";
  s.simulation.dimension = d;
  s.simulation.spacing = l0;
  return s;
}

BodySpec rotating(const std::string& name, const WallSpec& w, double omega = 30.0) {
  BodySpec b;
  b.name = name;
  b.geometry = w;
  b.motion.type = MotionType::Rotation;
  b.motion.omega = omega;
  return b;
}

// A state rotated by `angle` about the unit `axis` (Rodrigues), moved and spinning.
BodyState state_of(const Vec3& reference_center, const Vec3& center, const Vec3& axis, double angle, const Vec3& velocity,
                   const Vec3& omega) {
  BodyState s;
  s.reference_center = reference_center;
  s.center = center;
  const double c = std::cos(angle), sn = std::sin(angle), t = 1.0 - c;
  const double x = axis[0], y = axis[1], z = axis[2];
  s.rotation = {t * x * x + c,     t * x * y - sn * z, t * x * z + sn * y, t * x * y + sn * z, t * y * y + c,
                t * y * z - sn * x, t * x * z - sn * y, t * y * z + sn * x, t * z * z + c};
  s.velocity = velocity;
  s.angular_velocity = omega;
  s.angle = angle;
  return s;
}
BodyState state_2d() { return state_of({0.001, -0.002, 0.0}, {0.004, 0.003, 0.0}, {0, 0, 1}, 0.7, {0.3, -0.2, 0.0}, {0, 0, 40.0}); }
BodyState state_3d() {
  return state_of({0.001, -0.002, 0.003}, {0.004, 0.003, -0.001}, unit({0.3, -0.5, 0.8}), 0.9, {0.3, -0.2, 0.1},
                  {5.0, -8.0, 40.0});
}
Vec3 rotate(const BodyState& s, const Vec3& n) {
  const auto& r = s.rotation;
  return {r[0] * n[0] + r[1] * n[1] + r[2] * n[2], r[3] * n[0] + r[4] * n[1] + r[5] * n[2], r[6] * n[0] + r[7] * n[1] + r[8] * n[2]};
}

struct Probe {
  Vec3 reference;           // where the particle is, in the body frame
  bool inside = false;      // expected to be corrected
  Vec3 surface{}, normal{}; // expected nearest surface point and normal (body frame)
};

// Places the probes (world = state.place(reference)), each with a velocity, plus a wall particle
// at the first inside probe; runs the guard; checks positions, velocities and the count.
void check(PenetrationGuard& guard, const std::vector<Probe>& probes, const BodyState& st, std::size_t body_index, int d,
           double /*l0*/) {
  ParticleSet ps;
  std::vector<Vec3> v0;
  std::size_t expected = 0;
  for (std::size_t i = 0; i < probes.size(); ++i) {
    Vec3 x = st.place(probes[i].reference);
    if (d == 2) x[2] = 0.0;
    ps.add(x, ParticleKind::Fluid);
    const Vec3 v{0.7 - 0.1 * static_cast<double>(i), -0.4 + 0.05 * static_cast<double>(i), d == 3 ? 0.25 : 0.0};
    ps.vx.back() = v[0], ps.vy.back() = v[1], ps.vz.back() = v[2];
    v0.push_back(v);
    expected += probes[i].inside ? 1 : 0;
  }
  for (const auto& p : probes)
    if (p.inside) {
      ps.add(st.place(p.reference), ParticleKind::Wall);
      break;
    }
  const ParticleSet before = ps;
  std::vector<BodyState> states(body_index + 1, BodyState{});
  states[body_index] = st;
  EXPECT_EQ(guard.correct(ps, states), expected);
  for (std::size_t i = 0; i < probes.size(); ++i) {
    const Probe& p = probes[i];
    const Vec3 x{ps.x[i], ps.y[i], ps.z[i]}, v{ps.vx[i], ps.vy[i], ps.vz[i]};
    if (!p.inside) {
      EXPECT_EQ(ps.x[i], before.x[i]) << "probe " << i;
      EXPECT_EQ(ps.y[i], before.y[i]) << "probe " << i;
      EXPECT_EQ(ps.z[i], before.z[i]) << "probe " << i;
      EXPECT_EQ(ps.vx[i], before.vx[i]) << "probe " << i;
      EXPECT_EQ(ps.vy[i], before.vy[i]) << "probe " << i;
      EXPECT_EQ(ps.vz[i], before.vz[i]) << "probe " << i;
      continue;
    }
    const Vec3 want = st.place(p.surface);  // tolerance 0: held on the surface
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(x[a], d == 2 && a == 2 ? 0.0 : want[a], kTol) << "probe " << i << " axis " << a;
    const Vec3 n = rotate(st, p.normal);
    const Vec3 vb = st.velocity_at(x);
    EXPECT_NEAR(dot(v - vb, n), 0.0, kTol) << "probe " << i << ": relative normal velocity";
    const Vec3 t0 = v0[i] - n * dot(v0[i], n), t1 = v - n * dot(v, n);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(t1[a], t0[a], kTol) << "probe " << i << ": tangential velocity, axis " << a;
    EXPECT_GT(std::abs(dot(v0[i] - vb, n)), 1e-3) << "probe " << i << ": the test needs a normal velocity to remove";
  }
  const std::size_t w = probes.size();
  if (ps.size() > w) {
    EXPECT_EQ(ps.x[w], before.x[w]);
    EXPECT_EQ(ps.y[w], before.y[w]);
    EXPECT_EQ(ps.z[w], before.z[w]);
  }
}

WallSpec box(const Vec3& mn, const Vec3& mx, const std::string& role) {
  WallSpec w;
  w.shape = ShapeKind::Box;
  w.min = mn;
  w.max = mx;
  w.role = *choice_from_name<Role>(role);
  return w;
}
WallSpec cylinder(const Vec3& c, double r, const std::string& role, const Vec3& axis = {0, 0, 1}, double length = 0.0) {
  WallSpec w;
  w.shape = ShapeKind::Cylinder;
  w.center = c;
  w.radius = r;
  w.role = *choice_from_name<Role>(role);
  w.axis = axis;
  w.length = length;
  return w;
}
WallSpec annulus(const Vec3& c, double ri, double ro, const Vec3& axis = {0, 0, 1}, double length = 0.0) {
  WallSpec w;
  w.shape = ShapeKind::Annulus;
  w.center = c;
  w.inner_radius = ri;
  w.outer_radius = ro;
  w.axis = axis;
  w.length = length;
  return w;
}

// A closed, outward-oriented box mesh.
TriangleMesh box_mesh(const Vec3& mn, const Vec3& mx) {
  TriangleMesh m;
  for (int k = 0; k < 8; ++k) m.vertices.push_back({k & 1 ? mx[0] : mn[0], k & 2 ? mx[1] : mn[1], k & 4 ? mx[2] : mn[2]});
  const std::uint32_t q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : q) {
    m.triangles.push_back({f[0], f[1], f[2]});
    m.triangles.push_back({f[0], f[2], f[3]});
  }
  return m;
}

WallSpec mesh_wall(const std::filesystem::path& file, const std::string& role) {
  WallSpec w;
  w.shape = ShapeKind::Mesh;
  MeshShape m;
  m.file = file.string();
  m.path = file;
  m.role = *choice_from_name<Role>(role);
  w.mesh = m;
  w.role = *choice_from_name<Role>(role);
  return w;
}
}  // namespace

TEST(BodyGuard, StaticBodiesGetNoGuard) {
  Scene s = scene_of(2, 0.002);
  s.bodies.push_back(rotating("still", cylinder({0, 0, 0}, 0.01, "solid"), 0.0));
  BodySpec t;
  t.name = "parked";
  t.geometry = box({0, 0, 0}, {0.01, 0.01, 0}, "solid");
  t.motion.type = MotionType::Translation;
  s.bodies.push_back(t);
  ASSERT_FALSE(s.bodies[0].moves());
  ASSERT_FALSE(s.bodies[1].moves());
  EXPECT_EQ(make_penetration_guard(s, 0.0), nullptr);
  EXPECT_EQ(make_penetration_guard(scene_of(3, 0.002), 0.0), nullptr);

  s.bodies.push_back(rotating("rotor", cylinder({0, 0, 0}, 0.01, "solid")));
  const auto guard = make_penetration_guard(s, 0.0);
  ASSERT_NE(guard, nullptr);
  ASSERT_EQ(guard->describe().size(), 1u);
  EXPECT_EQ(guard->describe()[0], "rotor: exact cylinder distance (solid)");
  // The static bodies are not guarded: a particle inside one stays.
  ParticleSet ps;
  ps.add({0.005, 0.005, 0.0}, ParticleKind::Fluid);    // inside the rotor (r = 7.1 mm) and "parked"
  ps.add({0.012, 0.0, 0.0}, ParticleKind::Fluid);      // outside the rotor
  ps.add({0.0095, 0.0095, 0.0}, ParticleKind::Fluid);  // inside "parked" only (r = 13.4 mm)
  std::vector<BodyState> states(3);
  EXPECT_EQ(guard->correct(ps, states), 1u);
  EXPECT_EQ(ps.x[2], 0.0095);
  EXPECT_EQ(ps.y[2], 0.0095);
}

TEST(BodyGuard, RotatingCylinder2D) {
  const double l0 = 0.001;
  Scene s = scene_of(2, l0);
  const Vec3 c{0.012, -0.005, 0.0};
  const double R = 0.02;
  s.bodies.push_back(rotating("rotor", cylinder(c, R, "solid")));
  auto guard = make_penetration_guard(s, 0.0);
  ASSERT_NE(guard, nullptr);
  std::vector<Probe> probes;
  for (int k = 0; k < 6; ++k) {
    const double phi = 0.3 + 1.1 * k;
    const Vec3 u{std::cos(phi), std::sin(phi), 0.0};
    const double r = k % 2 ? R - 0.3 * l0 : R - 1.5 * l0 * (k + 1);
    probes.push_back({c + u * r, true, c + u * R, u});
    probes.push_back({c + u * (R + 0.01 * l0), false});  // just outside
  }
  check(*guard, probes, state_2d(), 0, 2, l0);

  // Container: the material is outside the disc; a particle outside comes back in.
  Scene sc = scene_of(2, l0);
  sc.bodies.push_back(rotating("drum", cylinder(c, R, "container")));
  auto g2 = make_penetration_guard(sc, 0.0);
  ASSERT_NE(g2, nullptr);
  std::vector<Probe> pc;
  for (int k = 0; k < 5; ++k) {
    const double phi = -0.2 + 1.3 * k;
    const Vec3 u{std::cos(phi), std::sin(phi), 0.0};
    pc.push_back({c + u * (R + 0.2 * l0 * (k + 1)), true, c + u * R, u * -1.0});
    pc.push_back({c + u * (R - 0.01 * l0), false});
  }
  check(*g2, pc, state_2d(), 0, 2, l0);
}

// With the scene's tolerance (l0/2) a particle deeper than that is moved back to l0/2 below the
// surface, no further: a particle in a notch of a turning lattice body, 0.6 l0 deep, moves by
// 0.1 l0, not by the l0 that putting it out at the surface + l0/2 took (onto its fluid
// neighbour: the 2D pump slice's blow-up, docs/pump.md). Shallower particles stay.
TEST(BodyGuard, DefaultToleranceHoldsADeepParticleAtHalfASpacingWithTheLeastMove) {
  const double l0 = 0.001, R = 0.02;
  const Vec3 c{0.012, -0.005, 0.0};
  Scene s = scene_of(2, l0);
  s.bodies.push_back(rotating("rotor", cylinder(c, R, "solid")));
  auto guard = make_penetration_guard(s);
  ASSERT_NE(guard, nullptr);
  const BodyState st = state_of(c, c, {0, 0, 1}, 0.4, {}, {0, 0, 40.0});
  const Vec3 u{std::cos(0.9), std::sin(0.9), 0.0};
  ParticleSet ps;
  for (const double depth : {0.6, 0.4, 1.3}) {
    ps.add(st.place(c + u * (R - depth * l0)), ParticleKind::Fluid);
    ps.vx.back() = -0.5 * u[0];  // moving into the body
    ps.vy.back() = -0.5 * u[1];
  }
  const ParticleSet before = ps;
  EXPECT_EQ(guard->correct(ps, {st}), 2u);
  auto depth_of = [&](std::size_t i) { return (R - std::hypot(ps.x[i] - c[0], ps.y[i] - c[1])) / l0; };
  EXPECT_NEAR(depth_of(0), 0.5, 1e-9);
  EXPECT_NEAR(std::hypot(ps.x[0] - before.x[0], ps.y[0] - before.y[0]), 0.1 * l0, 1e-9);
  EXPECT_EQ(ps.x[1], before.x[1]);
  EXPECT_EQ(ps.y[1], before.y[1]);
  EXPECT_NEAR(depth_of(2), 0.5, 1e-9);
  // No normal velocity relative to the body is left (the rotor's surface moves tangentially).
  for (const std::size_t i : {0u, 2u}) {
    const Vec3 x{ps.x[i], ps.y[i], 0.0}, vb = st.velocity_at(x);
    const Vec3 n = unit(Vec3{ps.x[i] - c[0], ps.y[i] - c[1], 0.0});
    EXPECT_NEAR(dot(Vec3{ps.vx[i], ps.vy[i], 0.0} - vb, n), 0.0, 1e-12) << i;
  }
}

TEST(BodyGuard, RotatingCylinder3DSideAndCaps) {
  const double l0 = 0.001;
  const Vec3 c{0.01, -0.004, 0.006}, axis = unit({0.2, 1.0, -0.4});
  const double R = 0.015, L = 0.04;
  const Vec3 u = unit(Vec3{1, 0, 0} - axis * dot({1, 0, 0}, axis));
  const Vec3 u2 = unit(Vec3{0, 0, 1} - axis * dot({0, 0, 1}, axis));
  for (const std::string role : {"solid", "container"}) {
    Scene s = scene_of(3, l0);
    s.bodies.push_back(rotating("static", box({0, 0, 0}, {1, 1, 1}, "solid"), 0.0));
    s.bodies.push_back(rotating("rotor", cylinder(c, R, role, axis, L)));
    auto guard = make_penetration_guard(s, 0.0);
    ASSERT_NE(guard, nullptr);
    EXPECT_EQ(guard->describe()[0], "rotor: exact cylinder distance (" + role + ", with caps)");
    std::vector<Probe> probes;
    const double sgn = role == "solid" ? 1.0 : -1.0;
    if (role == "solid") {
      // side (nearer than the caps), both caps
      probes.push_back({c + (u * (R - 0.4 * l0) + axis * 0.005), true, c + (u * R + axis * 0.005), u});
      probes.push_back({c + (u2 * 0.004 + axis * (0.5 * L - 0.3 * l0)), true,
                        c + (u2 * 0.004 + axis * (0.5 * L)), axis});
      probes.push_back({c + (u * -0.002 + axis * (-0.5 * L + 0.7 * l0)), true,
                        c + (u * -0.002 + axis * (-0.5 * L)), axis * -1.0});
      probes.push_back({c + (u * (R + 0.01 * l0) + axis * 0.005), false});
      probes.push_back({c + axis * (0.5 * L + 0.01 * l0), false});
    } else {
      probes.push_back({c + (u2 * (R + 0.4 * l0) + axis * 0.005), true, c + (u2 * R + axis * 0.005),
                        u2 * sgn});
      probes.push_back({c + (u * 0.004 + axis * (0.5 * L + 0.3 * l0)), true,
                        c + (u * 0.004 + axis * (0.5 * L)), axis * -1.0});
      // beyond the rim: the nearest point is the rim circle
      const Vec3 rim = c + (u * R + axis * (-0.5 * L));
      const Vec3 off = u * (0.3 * l0) + axis * (-0.4 * l0);
      probes.push_back({rim + off, true, rim, unit(off * -1.0)});
      probes.push_back({c + (u * (R - 0.01 * l0) + axis * 0.005), false});
      probes.push_back({c + axis * (0.5 * L - 0.01 * l0), false});
    }
    check(*guard, probes, state_3d(), 1, 3, l0);
  }
}

TEST(BodyGuard, Box2DAnd3DSolidAndContainer) {
  const double l0 = 0.002;
  for (const int d : {2, 3}) {
    const Vec3 mn{-0.01, 0.002, d == 3 ? -0.004 : 0.0}, mx{0.02, 0.012, d == 3 ? 0.016 : 0.0};
    const double zc = d == 3 ? 0.006 : 0.0;
    {
      Scene s = scene_of(d, l0);
      s.bodies.push_back(rotating("lid", box(mn, mx, "solid")));
      auto guard = make_penetration_guard(s, 0.0);
      ASSERT_NE(guard, nullptr);
      std::vector<Probe> p;
      p.push_back({{0.0195, 0.006, zc}, true, {0.02, 0.006, zc}, {1, 0, 0}});
      p.push_back({{0.0, 0.0025, zc}, true, {0.0, 0.002, zc}, {0, -1, 0}});
      p.push_back({{-0.009, 0.007, zc}, true, {-0.01, 0.007, zc}, {-1, 0, 0}});
      p.push_back({{0.005, 0.0113, zc}, true, {0.005, 0.012, zc}, {0, 1, 0}});
      if (d == 3) p.push_back({{0.005, 0.006, 0.0155}, true, {0.005, 0.006, 0.016}, {0, 0, 1}});
      p.push_back({{0.0201, 0.006, zc}, false});
      p.push_back({{0.0, 0.0019, zc}, false});
      check(*guard, p, d == 3 ? state_3d() : state_2d(), 0, d, l0);
    }
    {
      Scene s = scene_of(d, l0);
      s.bodies.push_back(rotating("tray", box(mn, mx, "container")));
      auto guard = make_penetration_guard(s, 0.0);
      ASSERT_NE(guard, nullptr);
      std::vector<Probe> p;
      p.push_back({{0.021, 0.006, zc}, true, {0.02, 0.006, zc}, {-1, 0, 0}});
      p.push_back({{0.0, 0.0015, zc}, true, {0.0, 0.002, zc}, {0, 1, 0}});
      const Vec3 corner{-0.01, 0.012, d == 3 ? 0.016 : 0.0};
      const Vec3 off{-0.0006, 0.0008, d == 3 ? 0.0003 : 0.0};
      p.push_back({corner + off, true, corner, unit(off * -1.0)});
      p.push_back({{0.0199, 0.006, zc}, false});
      p.push_back({{0.0, 0.0021, zc}, false});
      check(*guard, p, d == 3 ? state_3d() : state_2d(), 0, d, l0);
    }
  }
}

TEST(BodyGuard, AnnulusBothSurfaces2DAnd3D) {
  const double l0 = 0.001, ri = 0.01, ro = 0.03;
  for (const int d : {2, 3}) {
    const Vec3 c{0.004, -0.003, d == 3 ? 0.002 : 0.0};
    const Vec3 axis = d == 3 ? unit({0.3, 0.1, 1.0}) : Vec3{0, 0, 1};
    const double L = 0.05;
    Scene s = scene_of(d, l0);
    s.bodies.push_back(rotating("ring", annulus(c, ri, ro, axis, L)));
    auto guard = make_penetration_guard(s, 0.0);
    ASSERT_NE(guard, nullptr);
    const Vec3 u = unit(Vec3{1, 0, 0} - axis * dot({1, 0, 0}, axis));
    const Vec3 w = unit(Vec3{0, 1, 0} - axis * dot({0, 1, 0}, axis));
    std::vector<Probe> p;
    p.push_back({c + u * (ri - 0.4 * l0), true, c + u * ri, u});
    p.push_back({c + w * (-(ri - 0.2 * l0)), true, c + w * -ri, w * -1.0});
    p.push_back({c + w * (ro + 0.3 * l0), true, c + w * ro, w * -1.0});
    p.push_back({c + u * (-(ro + 0.6 * l0)), true, c + u * -ro, u});
    p.push_back({c + u * (ri + 0.01 * l0), false});
    p.push_back({c + w * (ro - 0.01 * l0), false});
    p.push_back({c + u * (0.5 * (ri + ro)), false});
    if (d == 3) {  // closed at its ends
      const Vec3 mid = c + u * 0.02;
      p.push_back({mid + axis * (0.5 * L + 0.3 * l0), true, mid + axis * (0.5 * L), axis * -1.0});
      p.push_back({mid + axis * (0.5 * L - 0.01 * l0), false});
    }
    check(*guard, p, d == 3 ? state_3d() : state_2d(), 0, d, l0);
  }
}

// STL stores single precision: the test boxes use coordinates a float holds exactly.
double fl(double x) { return static_cast<double>(static_cast<float>(x)); }
Vec3 fl(const Vec3& v) { return {fl(v[0]), fl(v[1]), fl(v[2])}; }

TEST(BodyGuard, MeshBoxExactIn3DSolidAndContainer) {
  const auto dir = test::temp_dir("guard_mesh");
  const Vec3 mn = fl({-0.01, -0.005, -0.008}), mx = fl({0.012, 0.009, 0.01});
  write_stl_binary(box_mesh(mn, mx), dir / "box.stl");
  const double l0 = 0.001;
  {
    Scene s = scene_of(3, l0);
    s.bodies.push_back(rotating("block", mesh_wall(dir / "box.stl", "solid")));
    auto guard = make_penetration_guard(s, 0.0);
    ASSERT_NE(guard, nullptr);
    EXPECT_NE(guard->describe()[0].find("block: FCL BVH of 12 triangles (solid), pseudo-normal sign"), std::string::npos)
        << guard->describe()[0];
    std::vector<Probe> p;
    p.push_back({{mx[0] - 0.0006, 0.001, 0.002}, true, {mx[0], 0.001, 0.002}, {1, 0, 0}});
    p.push_back({{0.003, mn[1] + 0.0003, -0.001}, true, {0.003, mn[1], -0.001}, {0, -1, 0}});
    p.push_back({{-0.002, 0.003, mx[2] - 0.0009}, true, {-0.002, 0.003, mx[2]}, {0, 0, 1}});
    p.push_back({{mn[0] + 0.0001, 0.0, 0.0}, true, {mn[0], 0.0, 0.0}, {-1, 0, 0}});
    p.push_back({{0.001, 0.002, 0.001}, true, {0.001, mx[1], 0.001}, {0, 1, 0}});  // deep: a material cell
    p.push_back({{mx[0] + 0.0001, 0.001, 0.002}, false});
    p.push_back({{0.0, mx[1] + 0.0002, 0.0}, false});
    p.push_back({mx + Vec3{0.0005, 0.0005, 0.0005}, false});  // near a corner, outside
    p.push_back({{0.05, 0.0, 0.0}, false});                  // outside the bounding sphere
    check(*guard, p, state_3d(), 0, 3, l0);
  }
  {
    Scene s = scene_of(3, l0);
    s.bodies.push_back(rotating("shell", mesh_wall(dir / "box.stl", "container")));
    auto guard = make_penetration_guard(s, 0.0);
    ASSERT_NE(guard, nullptr);
    std::vector<Probe> p;
    p.push_back({{mx[0] + 0.0004, 0.001, 0.002}, true, {mx[0], 0.001, 0.002}, {-1, 0, 0}});
    p.push_back({{0.003, mn[1] - 0.0003, -0.001}, true, {0.003, mn[1], -0.001}, {0, 1, 0}});
    const Vec3 off{0.0003, 0.0004, 0.0002};
    p.push_back({mx + off, true, mx, unit(off * -1.0)});
    p.push_back({{0.2, 0.001, 0.002}, true, {mx[0], 0.001, 0.002}, {-1, 0, 0}});  // far outside the grid
    p.push_back({{mx[0] - 0.0001, 0.001, 0.002}, false});
    p.push_back({{0.0, 0.0, 0.0}, false});
    check(*guard, p, state_3d(), 0, 3, l0);
  }
  std::filesystem::remove_all(dir);
}

// A thin slab (z in [-2, 3] mm) laid in 2D: the in-plane distance to its cut (the x and y faces),
// not the 3D distance (2 mm to the face z = -2 mm, nearer than the side faces).
TEST(BodyGuard, MeshIn2DIsTheDistanceToTheCut) {
  const auto dir = test::temp_dir("guard_mesh2d");
  const Vec3 mn = fl({-0.02, -0.01, -0.002}), mx = fl({0.02, 0.015, 0.003});
  write_stl_binary(box_mesh(mn, mx), dir / "slab.stl");
  const double l0 = 0.001;
  for (const std::string role : {"solid", "container"}) {
    Scene s = scene_of(2, l0);
    s.bodies.push_back(rotating("slab", mesh_wall(dir / "slab.stl", role)));
    auto guard = make_penetration_guard(s, 0.0);
    ASSERT_NE(guard, nullptr);
    EXPECT_NE(guard->describe()[0].find("slab: FCL BVH of the 2D cut ("), std::string::npos) << guard->describe()[0];
    const double sg = role == "solid" ? 1.0 : -1.0;
    const double in = role == "solid" ? -1.0 : 1.0;  // towards the material from the faces
    std::vector<Probe> p;
    p.push_back({{mx[0] + in * 0.004, 0.002, 0.0}, true, {mx[0], 0.002, 0.0}, {sg, 0, 0}});
    p.push_back({{-0.005, mn[1] - in * 0.0007, 0.0}, true, {-0.005, mn[1], 0.0}, {0, -sg, 0}});
    p.push_back({{mx[0] - in * 0.0001, 0.002, 0.0}, false});
    p.push_back({{0.003, mx[1] - in * 0.0001, 0.0}, false});
    if (role == "solid") {
      p.push_back({{mn[0] + 0.0005, mx[1] - 0.0008, 0.0}, true, {mn[0], mx[1] - 0.0008, 0.0}, {-1, 0, 0}});
      p.push_back({{0.0, 0.0, 0.0}, true, {0.0, mn[1], 0.0}, {0, -1, 0}});  // deep
    } else {
      const Vec3 corner{mn[0], mx[1], 0.0}, off{-0.0004, 0.0007, 0.0};
      p.push_back({corner + off, true, corner, unit(off * -1.0)});
    }
    check(*guard, p, state_2d(), 0, 2, l0);
  }
  std::filesystem::remove_all(dir);
}

// The pump's impeller: lattice points in the body frame classified by the inside test. With
// tolerance 0 the guard corrects exactly those inside, onto the surface, and leaves the rest;
// with the scene's tolerance (l0/2) it corrects those deeper than l0/2 and holds them at l0/2.
void impeller_lattice(int d, double l0, double angle) {
  Scene s = scene_of(d, l0);
  s.bodies.push_back(rotating("impeller", mesh_wall(kImpeller, "solid")));
  auto guard = make_penetration_guard(s, 0.0);
  auto held = make_penetration_guard(s);
  ASSERT_NE(guard, nullptr);
  std::printf("  %s\n", guard->describe()[0].c_str());
  const TriangleMesh mesh = load_scene_mesh(*s.bodies[0].geometry.mesh, d, "body[0]");
  const SurfaceDistance dist(mesh);
  std::vector<Vec3> points;
  const double h = (d == 3 ? 0.53 : 0.37) * l0;
  for (double z = d == 3 ? -0.027 : 0.0; z <= (d == 3 ? 0.027 : 0.0); z += 1.7 * l0)
    for (double y = -0.052; y <= 0.052; y += h)
      for (double x = 0.008 - 0.052; x <= 0.008 + 0.052; x += h) points.push_back({x, y, z});
  const std::vector<std::uint8_t> inside = inside_points(mesh, points, true);
  const BodyState st = state_of({0.008, 0, 0}, {0.008, 0.001, 0}, {0, 0, 1}, angle, {}, {0, 0, 200.0});
  ParticleSet ps;
  std::size_t n_inside = 0, n_deep = 0;
  double deepest = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    ps.add(st.place(points[i]), ParticleKind::Fluid);
    n_inside += inside[i];
    n_deep += inside[i] && dist.distance(points[i]) > 0.5 * l0;
    if (inside[i]) deepest = std::max(deepest, dist.distance(points[i]));
  }
  ParticleSet ps_held = ps;
  const ParticleSet before = ps;
  EXPECT_EQ(guard->correct(ps, {st}), n_inside);
  EXPECT_EQ(held->correct(ps_held, {st}), n_deep);
  // The depth of the deepest corrected point, as the distance to the mesh says (the guard reads
  // the 3D mesh's grid of signed distances, hence the tolerance).
  EXPECT_NEAR(held->deepest(), deepest, 0.02 * l0);
  EXPECT_GT(held->deepest(), 0.5 * l0);
  ASSERT_GT(n_inside, 100u);
  ASSERT_GT(n_deep, 50u);
  std::size_t at_half = 0;
  double farthest = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!inside[i]) {
      ASSERT_EQ(ps.x[i], before.x[i]);
      ASSERT_EQ(ps.y[i], before.y[i]);
      ASSERT_EQ(ps.z[i], before.z[i]);
      continue;
    }
    Vec3 q = st.to_reference({ps.x[i], ps.y[i], ps.z[i]});
    if (d == 2) q[2] = 0.0;
    farthest = std::max(farthest, dist.distance(q));
    if (dist.distance(points[i]) <= 0.5 * l0) {  // shallow: the held guard leaves it
      ASSERT_EQ(ps_held.x[i], before.x[i]);
      continue;
    }
    Vec3 qh = st.to_reference({ps_held.x[i], ps_held.y[i], ps_held.z[i]});
    if (d == 2) qh[2] = 0.0;
    at_half += std::abs(dist.distance(qh) - 0.5 * l0) < 1e-9;
  }
  // On the surface (the nearest point of a face); held ones exactly l0/2 below it except where
  // the nearest point lies within l0/2 of a concave corner (blade roots), where another face is nearer.
  EXPECT_LT(farthest, 1e-9);
  EXPECT_GT(static_cast<double>(at_half), 0.9 * static_cast<double>(n_deep));
  std::printf("  %zu points, %zu inside put on the surface; %zu deeper than l0/2, %zu of them held exactly at l0/2\n",
              points.size(), n_inside, n_deep, at_half);
}

TEST(BodyGuard, ImpellerMesh3D) { impeller_lattice(3, 0.002, 0.37); }
TEST(BodyGuard, ImpellerMesh2D) { impeller_lattice(2, 0.001, 0.37); }

// Cost per call for ~10,000 fluid particles around the impeller (2D l0 = 1 mm, 3D l0 = 2.5 mm) and
// around a cylinder: fluid outside the body (no correction) and a step where the body turned by
// l0 / 2 at the tip (what the guard sees at a high tip speed).
namespace {
double time_per_call(PenetrationGuard& g, ParticleSet& ps, const std::vector<BodyState>& st, std::size_t& corrected) {
  ParticleSet work = ps;
  corrected = g.correct(work, st);  // first call
  const int calls = 20;
  double total = 0.0;
  long allocations = 0;
  for (int c = 0; c < calls; ++c) {
    work.assign_state(ps);
    const long a0 = g_allocations.load();
    const auto t0 = std::chrono::steady_clock::now();
    g.correct(work, st);
    total += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    allocations += g_allocations.load() - a0;
  }
  EXPECT_EQ(allocations, 0) << "operator new calls in correct() after the first call";
  return total / calls;
}

void cost(const std::string& label, const Scene& s, double step_angle) {
  const auto c0_time = std::chrono::steady_clock::now();
  auto guard = make_penetration_guard(s, 0.0);
  const double build = std::chrono::duration<double>(std::chrono::steady_clock::now() - c0_time).count();
  ASSERT_NE(guard, nullptr);
  const int d = s.simulation.dimension;
  const double l0 = s.simulation.spacing;
  const WallSpec& w = s.bodies[0].geometry;
  // Fluid: lattice points within 60 mm of the casing axis (3D: |z| < 9 mm, mid-length), outside
  // the body.
  std::vector<Vec3> pts;
  for (double z = d == 3 ? -0.009 + 0.5 * l0 : 0.0; z <= (d == 3 ? 0.009 : 0.0); z += l0)
    for (double y = -0.06 + 0.5 * l0; y < 0.06; y += l0)
      for (double x = -0.06 + 0.5 * l0; x < 0.06; x += l0)
        if (x * x + y * y < 0.06 * 0.06) pts.push_back({x, y, z});
  std::vector<std::uint8_t> inside(pts.size(), 0);
  if (w.mesh) {
    inside = inside_points(load_scene_mesh(*w.mesh, d, "body[0]"), pts, true);
  } else {
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const double dx = pts[i][0] - w.center[0], dy = pts[i][1] - w.center[1];
      inside[i] = dx * dx + dy * dy < w.radius * w.radius;
    }
  }
  ParticleSet ps;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (!inside[i]) ps.add(pts[i], ParticleKind::Fluid);
  const Vec3 rc{0.008, 0.0, 0.0};
  const std::vector<BodyState> rest{state_of(rc, rc, {0, 0, 1}, 0.0, {}, {0, 0, 250.0})};
  const std::vector<BodyState> turned{state_of(rc, rc, {0, 0, 1}, step_angle, {}, {0, 0, 250.0})};
  std::size_t c0 = 0, c1 = 0;
  const int threads = omp_get_max_threads();
  const double t_rest = time_per_call(*guard, ps, rest, c0);
  const double t_turned = time_per_call(*guard, ps, turned, c1);
  omp_set_num_threads(1);
  const double t_rest1 = time_per_call(*guard, ps, rest, c0);
  const double t_turned1 = time_per_call(*guard, ps, turned, c1);
  omp_set_num_threads(threads);
  EXPECT_EQ(c0, 0u) << label;
  std::printf("  %s: %s (built in %.3f s)\n  %zu fluid particles: %.3f ms per call (%d threads), %.3f ms (1 thread); turned by %.4f rad: "
              "%zu corrected, %.3f ms (%d threads), %.3f ms (1 thread)\n",
              label.c_str(), guard->describe()[0].c_str(), build, ps.size(), 1e3 * t_rest, threads, 1e3 * t_rest1, step_angle, c1,
              1e3 * t_turned, threads, 1e3 * t_turned1);
}
}  // namespace

TEST(BodyGuard, CostPerCall) {
  // The tip (r = 50 mm) moves l0/2 per step: angle = l0 / (2 * 0.05).
  {
    Scene s = scene_of(2, 0.001);
    s.bodies.push_back(rotating("impeller", mesh_wall(kImpeller, "solid")));
    cost("impeller 2D, l0 = 1 mm", s, 0.001 / 0.1);
  }
  {
    Scene s = scene_of(3, 0.0025);
    s.bodies.push_back(rotating("impeller", mesh_wall(kImpeller, "solid")));
    cost("impeller 3D, l0 = 2.5 mm", s, 0.0025 / 0.1);
  }
  {
    Scene s = scene_of(2, 0.001);
    s.bodies.push_back(rotating("rotor", cylinder({0.02, 0.0, 0.0}, 0.03, "solid")));
    cost("cylinder 2D, l0 = 1 mm", s, 0.001 / 0.1);
  }
  {
    Scene s = scene_of(3, 0.0025);
    s.bodies.push_back(rotating("rotor", cylinder({0.02, 0.0, 0.0}, 0.03, "solid", {0, 0, 1}, 0.05)));
    cost("cylinder 3D, l0 = 2.5 mm", s, 0.0025 / 0.1);
  }
}
