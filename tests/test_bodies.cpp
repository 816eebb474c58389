// Rigid bodies coupled to the fluid (coarse versions of the verification cases in cases/ and
// docs/bodies.md): solid-body rotation, Taylor-Couette, a body at rest against a static wall,
// a free rotor driven by the fluid, the eccentric rotor's power balance, exact placement of body
// particles for every prescribed motion, and the penetration guard in a run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>

#include "case_run.hpp"
#include "core/bodies.hpp"
#include "geometry/body_guard.hpp"
#include "geometry/pump.hpp"
#include "geometry/scene_meshes.hpp"
#include "io/hdf5_writer.hpp"
#include "io/json_reader.hpp"
#include "model/motions.hpp"
#include "rigid/rigid_world.hpp"

using namespace ringflow;
using namespace ringflow::test;

namespace {

// The executable's modules, for the runs of this binary.
Modules executable_modules() {
  return {geometry::scene_mesh_builder(), make_rigid_world, [](const Scene& s) { return geometry::make_penetration_guard(s); },
          [](const Scene& s) { geometry::ensure_pump_meshes(s.pump->design, s.pump->mesh_dir); }};
}
class InstallBodyModules : public ::testing::Environment {
 public:
  void SetUp() override { case_modules() = executable_modules(); }
};
const auto* const kEnvironment = ::testing::AddGlobalTestEnvironment(new InstallBodyModules);

constexpr Real kPi = std::numbers::pi;

// The --set override of [mps] wall_velocity.
std::string wall_velocity(const std::string& choice) { return "mps.wall_velocity=\"" + choice + "\""; }

// A closed 2D domain for MPS (docs/bodies.md: Closed domains).
std::string closed_header(Real l0, Real end, Real nu, Real dt_max, const std::string& extra = "") {
  std::ostringstream os;
  os << "[simulation]\nmethod = \"mps\"\ndimension = 2\nspacing = " << l0 << "\nend_time = " << end
     << "\ndt_max = " << dt_max << "\noutput_interval = 0.0\ntimeseries_interval = 0.0\n" << extra
     << "[fluid]\nkinematic_viscosity = " << nu << "\ngravity = [0.0, 0.0]\n"
     << "[mps]\ncompressibility = 1.0e-7\nsource = \"kondo-koshizuka\"\nclamp_negative_pressure = false\n"
     << "surface_threshold = 0.9\n";
  return os.str();
}

struct Profile {
  Real velocity_rms = 0.0;  // RMS of u_theta - expected over the fluid
  Real pressure_rms = 0.0;  // RMS of (p - expected) - mean, over the fluid
};

// Tangential velocity and pressure of the fluid in the last frame against u(r) and p(r).
template <class U, class P>
Profile profile_error(const std::filesystem::path& h5, U expected_u, P expected_p) {
  const auto file = read_particle_file(h5);
  const FrameData& f = file.frames.back();
  double su = 0.0, sp = 0.0, sp2 = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < f.size(); ++i) {
    if (f.kind[i] != 0) continue;
    const Real x = f.position[3 * i], y = f.position[3 * i + 1];
    const Real r = std::hypot(x, y);
    const Real ut = r > 0 ? (-y * f.velocity[3 * i] + x * f.velocity[3 * i + 1]) / r : 0.0;
    su += (ut - expected_u(r)) * (ut - expected_u(r));
    const Real dp = f.pressure[i] - expected_p(r);
    sp += dp;
    sp2 += dp * dp;
    ++n;
  }
  Profile pr;
  const double count = static_cast<double>(n);
  pr.velocity_rms = std::sqrt(su / count);
  pr.pressure_rms = std::sqrt(std::max(0.0, sp2 / count - (sp / count) * (sp / count)));
  return pr;
}

// Time average of a column over (t0, t1], weighted by the step lengths.
double time_mean(const Series& s, const std::string& column, double t0, double t1) {
  const auto c = s.column(column), t = s.column("time"), dt = s.column("dt");
  double sum = 0.0, span = 0.0;
  for (const auto& r : s.rows)
    if (r[t] > t0 && r[t] <= t1) {
      sum += r[c] * r[dt];
      span += r[dt];
    }
  return sum / span;
}
double value_at(const Series& s, const std::string& column, double time) {
  const auto c = s.column(column), t = s.column("time");
  for (const auto& r : s.rows)
    if (r[t] >= time - 1e-12) return r[c];
  return s.rows.back()[c];
}

// Water filling a drum of radius 0.05 m, and the same between a 0.02 m rotor and the drum, on rings.
const std::string kRingWater = R"(
[[fluid_region]]
shape = "cylinder"
center = [0.0, 0.0]
radius = 0.05
placement = "rings"
)";
const std::string kAnnulusWater = R"(
[[fluid_region]]
shape = "annulus"
center = [0.0, 0.0]
inner_radius = 0.02
outer_radius = 0.05
placement = "rings"
)";
const std::string kFixedDrum = R"(
[[wall]]
shape = "cylinder"
role = "container"
center = [0.0, 0.0]
radius = 0.05
placement = "rings"
)";

const std::string kDrum = kRingWater + R"(
[[body]]
name = "drum"
shape = "cylinder"
role = "container"
center = [0.0, 0.0]
radius = 0.05
placement = "rings"
motion = { type = "rotation", center = [0.0, 0.0], rpm = 60.0, ramp_time = 0.05 }
[[probe]]
type = "body_load"
body = "drum"
)";

}  // namespace

TEST(Bodies, SolidBodyRotationSpinsTheWaterUpToOmegaR) {
  // nu = 2e-3: the spin-up takes about R^2 / (15 nu) = 0.08 s; 0.6 s is seven of it. With either
  // wall velocity of the viscous term (the no-slip one is exact for rigid co-rotation too).
  const Real omega = 2.0 * kPi, radius = 0.05, rho = 1000.0;
  for (const std::string wall : {"body", "no-slip"}) {
    SCOPED_TRACE(wall);
    CaseRun run("solid_body", closed_header(0.004, 0.6, 2.0e-3, 1.0e-3) + kDrum, {wall_velocity(wall)});
    ASSERT_EQ(run.code, 0) << run.summary();
    const Profile e = profile_error(
        run.out / "particles.h5", [&](Real r) { return omega * r; }, [&](Real r) { return 0.5 * rho * omega * omega * r * r; });
    const Real u_scale = omega * radius, p_scale = 0.5 * rho * omega * omega * radius * radius;
    std::printf("  %s: u_theta error %.2f %% of omega R, pressure error %.2f %% of rho omega^2 R^2 / 2\n", wall.c_str(),
                100 * e.velocity_rms / u_scale, 100 * e.pressure_rms / p_scale);
    EXPECT_LT(e.velocity_rms / u_scale, 0.02);
    EXPECT_LT(e.pressure_rms / p_scale, 0.05);
    // Rigid rotation has no shear: the drum's torque (with the rigid-body correction) is ~0 against
    // the spin-up's peak torque.
    const Series s = run.series();
    const double late = std::abs(time_mean(s, "torque_z:drum", 0.5, 0.6));
    const double peak = std::abs(time_mean(s, "torque_z:drum", 0.02, 0.06));
    EXPECT_LT(late, 0.05 * peak);
    EXPECT_EQ(run.summary_number("penetration_corrections"), 0.0);
  }
}

namespace {
std::string couette_scene(Real l0, Real end, const std::string& placement) {
  return closed_header(l0, end, 1.0e-3, 1.0e-3) + kAnnulusWater + R"(
[[wall]]
shape = "cylinder"
role = "container"
center = [0.0, 0.0]
radius = 0.05
placement = ")" + placement + R"("
[[body]]
name = "rotor"
shape = "cylinder"
center = [0.0, 0.0]
radius = 0.02
placement = ")" + placement + R"("
motion = { type = "rotation", center = [0.0, 0.0], omega = 10.0, ramp_time = 0.05 }
[[probe]]
type = "body_load"
body = "rotor"
)";
}
}  // namespace

TEST(Bodies, TaylorCouetteProfileAndTorque) {
  const Real r1 = 0.02, r2 = 0.05, w1 = 10.0, mu = 1.0;
  const Real a = -w1 * r1 * r1 / (r2 * r2 - r1 * r1), b = w1 * r1 * r1 * r2 * r2 / (r2 * r2 - r1 * r1);
  CaseRun run("couette", couette_scene(0.0025, 1.2, "rings"));
  ASSERT_EQ(run.code, 0) << run.summary();
  const Profile e = profile_error(
      run.out / "particles.h5", [&](Real r) { return a * r + b / r; }, [](Real) { return 0.0; });
  const double torque = time_mean(run.series(), "torque_z:rotor", 0.9, 1.2);
  const double exact = -4.0 * kPi * mu * b;  // the fluid's torque on the inner cylinder
  std::printf("  profile error %.2f %% of omega1 R1, torque %.4f against %.4f N m/m (%+.1f %%)\n",
              100 * e.velocity_rms / (w1 * r1), torque, exact, 100 * (torque / exact - 1));
  EXPECT_LT(e.velocity_rms / (w1 * r1), 0.10);
  EXPECT_NEAR(torque / exact, 1.0, 0.25);
}

namespace {
// Taylor-Couette at l0 = 3 mm (10 particles across the gap) to t = 1.2 s, with `overrides`.
struct CouetteResult {
  double first_ring = 0.0, profile = 0.0, torque = 0.0, balance = 0.0;
};
CouetteResult couette_at_3mm(const std::string& name, const std::vector<std::string>& overrides) {
  const Real r1 = 0.02, r2 = 0.05, w1 = 10.0, mu = 1.0, l0 = 0.003;
  const Real a = -w1 * r1 * r1 / (r2 * r2 - r1 * r1), b = w1 * r1 * r1 * r2 * r2 / (r2 * r2 - r1 * r1);
  const auto exact_u = [&](Real r) { return a * r + b / r; };
  const double exact_torque = -4.0 * kPi * mu * b;
  CaseRun run("couette_" + name, couette_scene(l0, 1.2, "rings"), overrides);
  EXPECT_EQ(run.code, 0) << run.summary();
  CouetteResult res;
  // The first fluid ring (r < R1 + l0): its mean u_theta over A r + B / r.
  const FrameData f = read_particle_file(run.out / "particles.h5").frames.back();
  double sum = 0.0;
  int count = 0;
  for (std::size_t i = 0; i < f.size(); ++i) {
    const Real x = f.position[3 * i], y = f.position[3 * i + 1], r = std::hypot(x, y);
    if (f.kind[i] != 0 || r >= r1 + l0) continue;
    sum += (-y * f.velocity[3 * i] + x * f.velocity[3 * i + 1]) / r / exact_u(r);
    ++count;
  }
  res.first_ring = count ? sum / count : 0.0;
  res.profile = profile_error(run.out / "particles.h5", exact_u, [](Real) { return 0.0; }).velocity_rms / (w1 * r1);
  const Series s = run.series();
  res.torque = time_mean(s, "torque_z:rotor", 0.9, 1.2) / exact_torque - 1.0;
  if (std::count(s.names.begin(), s.names.end(), "viscous_dissipation")) {  // MPS only
    const double dke = (value_at(s, "kinetic_energy", 1.2) - value_at(s, "kinetic_energy", 0.9)) / 0.3;
    res.balance = time_mean(s, "power:rotor", 0.9, 1.2) / (time_mean(s, "viscous_dissipation", 0.9, 1.2) + dke);
  }
  std::printf("  %s: first ring at %.3f of A r + B / r, profile error %.2f %% of omega1 R1, torque %+.1f %%, "
              "shaft / (dissipation + dKE/dt) %.4f\n",
              name.c_str(), res.first_ring, 100 * res.profile, 100 * res.torque, res.balance);
  return res;
}
}  // namespace

TEST(Bodies, NoSlipWallTaylorCouetteAtCoarseResolution) {
  // With the body's own velocity at its particles (wall_velocity = "body") the first fluid ring
  // slips along the rotor and the torque is 20 % short; with the no-slip wall of Adami, Hu &
  // Adams (2012) the ring turns with the rotor, the profile and the torque come within a few per
  // cent, and the shaft power still balances the dissipation (a concentric case: no pressure work).
  const CouetteResult body = couette_at_3mm("body", {wall_velocity("body")});
  const CouetteResult no_slip = couette_at_3mm("no-slip", {wall_velocity("no-slip")});
  EXPECT_LT(body.first_ring, 0.9);  // the slip this option removes
  EXPECT_NEAR(no_slip.first_ring, 1.0, 0.03);
  EXPECT_LT(no_slip.profile, 0.5 * body.profile);
  EXPECT_LT(no_slip.profile, 0.02);
  EXPECT_LT(body.torque, -0.15);
  EXPECT_LT(std::abs(no_slip.torque), 0.05);
  for (const CouetteResult* r : {&body, &no_slip}) EXPECT_NEAR(r->balance, 1.0, 0.02);
}

TEST(Bodies, SphNoSlipWallTaylorCouetteAtCoarseResolution) {
  // The same with SPH ([sph] wall_velocity; the kernel as the Shepard weight), at c0 = 10 m/s as
  // cases/taylor_couette_2d.toml (Mach 0.02: at the automatic 1.9 m/s the water compresses and
  // draws off the rotor, docs/bodies.md). The dynamic boundary's walls slip as MPS's do; the
  // no-slip wall removes the slip, and the torque comes within 5 % (the rest is the Lo & Shao
  // Laplacian's normalisation on the lattice at h = 1.3 l0, 1.925 for 2).
  auto with = [&](const std::string& wall) {
    return std::vector<std::string>{"simulation.method=\"sph\"", "sph.sound_speed=10", "sph.wall_velocity=\"" + wall + "\""};
  };
  const CouetteResult body = couette_at_3mm("sph_body", with("body"));
  const CouetteResult no_slip = couette_at_3mm("sph_no-slip", with("no-slip"));
  EXPECT_LT(body.first_ring, 0.9);
  EXPECT_NEAR(no_slip.first_ring, 1.0, 0.03);
  EXPECT_LT(no_slip.profile, 0.5 * body.profile);
  EXPECT_LT(no_slip.profile, 0.02);
  EXPECT_LT(body.torque, -0.15);
  EXPECT_LT(std::abs(no_slip.torque), 0.05);
}

namespace {
// A 2D MPS column (0.2 m x 0.3 m) in a tank 0.6 m wide and 0.5 m high, spacing l0, to `end`,
// frames only at the start and the end; `extra` adds sections (before the regions).
std::string column_in_tank(Real l0, Real end, const std::string& extra = "") {
  std::ostringstream os;
  os << "[simulation]\nmethod = \"mps\"\ndimension = 2\nspacing = " << l0 << "\nend_time = " << end
     << "\noutput_interval = 0.0\n" << extra
     << "[[fluid_region]]\nmin = [0.0, 0.0]\nmax = [0.2, 0.3]\n"
     << "[[wall]]\nshape = \"tank\"\nmin = [0.0, 0.0]\nmax = [0.6, 0.5]\n";
  return os.str();
}
}  // namespace

TEST(Bodies, ABodyAtRestIsAStaticWall) {
  // A column falls around a cylinder: as a [[wall]] and as a [[body]] that does not move, the
  // particles are built in the same order and the runs must agree bit for bit.
  const std::string head = column_in_tank(0.01, 0.15);
  const std::string obstacle = "shape = \"cylinder\"\ncenter = [0.35, 0.06]\nradius = 0.05\n";
  CaseRun wall("at_rest_wall", head + "[[wall]]\n" + obstacle);
  CaseRun body("at_rest_body", head + "[[body]]\nname = \"post\"\n" + obstacle +
                                   "motion = { type = \"rotation\", center = [0.35, 0.06], rpm = 0.0 }\n");
  ASSERT_EQ(wall.code, 0);
  ASSERT_EQ(body.code, 0);
  const auto fw = read_particle_file(wall.out / "particles.h5").frames.back();
  const auto fb = read_particle_file(body.out / "particles.h5").frames.back();
  ASSERT_EQ(fw.size(), fb.size());
  for (std::size_t k = 0; k < fw.position.size(); ++k) ASSERT_EQ(fw.position[k], fb.position[k]) << k;
  for (std::size_t k = 0; k < fw.velocity.size(); ++k) ASSERT_EQ(fw.velocity[k], fb.velocity[k]) << k;
  EXPECT_EQ(wall.summary_number("steps"), body.summary_number("steps"));
}

TEST(Bodies, AScenePaysOnlyForWhatItUses) {
  // summary.json's pipeline block, with every module available (the executable's): a dam break
  // calls none and runs no viscous or bodies stage; a body at rest builds the rigid-body world
  // but is never placed and gets no guard; a moving body is placed every step, and guarded.
  const std::string head = column_in_tank(0.02, 0.03, "[fluid]\nkinematic_viscosity = 0.0\n");
  const std::string post = "[[body]]\nname = \"post\"\nshape = \"cylinder\"\ncenter = [0.4, 0.1]\nradius = 0.05\n";
  struct Expect {
    std::string name, extra;
    bool rigid, guard, placed;
  };
  for (const Expect& e : {Expect{"dam_break", "", false, false, false},
                          Expect{"resting_body", post + "motion = { type = \"rotation\", center = [0.4, 0.1], rpm = 0.0 }\n",
                                 true, false, false},
                          Expect{"turning_body", post + "motion = { type = \"rotation\", center = [0.4, 0.1], rpm = 60.0 }\n",
                                 true, true, true}}) {
    SCOPED_TRACE(e.name);
    CaseRun run("pays_" + e.name, head + e.extra);
    ASSERT_EQ(run.code, 0);
    const auto summary = read_json_file(run.out / "summary.json");
    const auto steps = summary.at_path("steps").value<double>();
    ASSERT_TRUE(steps && *steps > 0);
    const auto calls = [&](const std::string& stage) {
      return summary.at_path("pipeline.stage_calls." + stage).value<double>();
    };
    EXPECT_EQ(calls("explicit"), steps);
    EXPECT_FALSE(calls("viscosity"));  // nu = 0
    // The tank's walls above the water have no neighbour row.
    const auto rows = summary.at_path("pipeline.mean_neighbor_rows").value<double>();
    const auto fluid = summary.at_path("particles.fluid").value<double>();
    const auto wall = summary.at_path("particles.wall").value<double>();
    ASSERT_TRUE(rows && fluid && wall);
    EXPECT_GT(*rows, *fluid);
    EXPECT_LT(*rows, *fluid + *wall);
    EXPECT_EQ(summary.at_path("pipeline.modules.mesh_queries").value<double>(), 0.0);
    EXPECT_EQ(summary.at_path("pipeline.modules.pump_meshes").value<bool>(), false);
    EXPECT_EQ(summary.at_path("pipeline.modules.rigid_bodies").value<bool>(), e.rigid);
    EXPECT_EQ(summary.at_path("pipeline.modules.penetration_guard").value<bool>(), e.guard);
    EXPECT_EQ(calls("bodies").has_value(), e.placed);
    EXPECT_EQ(calls("penetration_guard").has_value(), e.guard);
    if (e.rigid) {
      EXPECT_EQ(calls("loads"), steps);  // a body at rest still feels the water
      EXPECT_EQ(summary.at_path("bodies[0].placements").value<double>(), e.placed ? *steps : 0.0);
    } else {
      EXPECT_FALSE(summary.at_path("bodies"));
    }
  }
}

TEST(Bodies, AFreeRotorIsSpunUpByTheFluid) {
  const Real inertia = 1.0e-3;
  for (const std::string wall : {"body", "no-slip"}) {
    SCOPED_TRACE(wall);
    CaseRun run("free_rotor", closed_header(0.0025, 1.5, 1.0e-3, 1.0e-3) + kAnnulusWater + R"(
[[body]]
name = "drum"
shape = "cylinder"
role = "container"
center = [0.0, 0.0]
radius = 0.05
placement = "rings"
motion = { type = "rotation", center = [0.0, 0.0], omega = 10.0, ramp_time = 0.1 }
[[body]]
name = "rotor"
shape = "cylinder"
center = [0.0, 0.0]
radius = 0.02
placement = "rings"
motion = { type = "free_rotation", center = [0.0, 0.0], inertia = 1.0e-3 }
[[probe]]
type = "body_load"
body = "rotor"
)", {wall_velocity(wall)});
    ASSERT_EQ(run.code, 0) << run.summary();
    const Series s = run.series();
    // I d(omega)/dt = torque: the rotor's rate is the time integral of the fluid's torque over I
    // (each step applies the torque of the step before).
    const auto t = s.column("time"), w = s.column("omega:rotor"), tq = s.column("torque_z:rotor");
    double integral = 0.0;
    for (std::size_t k = 1; k < s.rows.size(); ++k) {
      integral += (s.rows[k][t] - s.rows[k - 1][t]) * s.rows[k - 1][tq];
      ASSERT_NEAR(inertia * s.rows[k][w], integral, 1e-9 + 1e-6 * std::abs(integral)) << "row " << k;
    }
    // ... and the fluid drives it towards the drum's 10 rad/s.
    const double final_rate = s.rows.back()[w];
    std::printf("  %s: rotor at %.3f rad/s after %.2f s (drum 10 rad/s)\n", wall.c_str(), final_rate, s.rows.back()[t]);
    EXPECT_GT(final_rate, 7.0);
    EXPECT_LT(final_rate, 10.2);
  }
}

TEST(Bodies, EccentricRotorPowerBalance) {
  for (const std::string wall : {"body", "no-slip"}) {
    SCOPED_TRACE(wall);
    CaseRun run("eccentric", closed_header(0.0025, 0.8, 1.0e-3, 4.0e-4) + kRingWater + kFixedDrum + R"(
[[body]]
name = "rotor"
shape = "cylinder"
center = [0.01, 0.0]
radius = 0.015
placement = "rings"
motion = { type = "rotation", center = [0.0, 0.0], omega = 10.0, ramp_time = 0.1 }
[[probe]]
type = "body_load"
body = "rotor"
)", {wall_velocity(wall)});
    ASSERT_EQ(run.code, 0) << run.summary();
    const Series s = run.series();
    const double t0 = 0.3, t1 = 0.8;
    const double shaft = time_mean(s, "power:rotor", t0, t1);
    const double dissipation = time_mean(s, "viscous_dissipation", t0, t1);
    const double pressure = time_mean(s, "pressure_power", t0, t1), collision = time_mean(s, "collision_power", t0, t1);
    const double dke = (value_at(s, "kinetic_energy", t1) - value_at(s, "kinetic_energy", t0)) / (t1 - t0);
    std::printf("  %s: shaft %.4f, dissipation %.4f, dKE/dt %.4f, pressure step %.4f, collisions %.4f W/m\n", wall.c_str(), shaft,
                dissipation, dke, pressure, collision);
    EXPECT_GT(shaft, 0.0);
    // The discrete energy budget closes: what the shaft puts in plus the pressure step's and the
    // collisions' work is dissipated or stored ...
    EXPECT_NEAR((shaft + pressure + collision) / (dissipation + dke), 1.0, 0.08);
    // ... and the pressure step's own work is what keeps shaft ~ dissipation + dKE/dt from holding
    // (docs/bodies.md: Power balance): the shaft delivers most of it, not all.
    EXPECT_GT(shaft / (dissipation + dke), 0.5);
    EXPECT_LT(shaft / (dissipation + dke), 1.05);
  }
}

TEST(Bodies, BodyParticlesFollowEveryPrescribedMotionExactly) {
  const auto dir = temp_dir("motions");
  write_file(dir / "turn.csv", "time,angle\n0,0\n0.05,30\n0.1,-10\n");
  write_file(dir / "shift.csv", "time,x,y\n0,0,0\n0.1,0.01,0.005\n");
  const std::string head = R"(
[simulation]
method = "mps"
dimension = 2
spacing = 0.01
end_time = 0.08
output_interval = 0.0
speed_limit = 50.0
[[fluid_region]]
min = [0.0, 0.0]
max = [0.2, 0.2]
[[wall]]
shape = "tank"
min = [0.0, 0.0]
max = [0.8, 0.6]
[[body]]
name = "b"
shape = "box"
min = [0.5, 0.3]
max = [0.6, 0.36]
)";
  const std::vector<std::string> motions = {
      "{ type = \"rotation\", center = [0.55, 0.33], rpm = 100.0, ramp_time = 0.02, angle = 15.0 }",
      "{ type = \"translation\", velocity = [-0.3, 0.1] }",
      "{ type = \"oscillation\", axis = [0.0, 1.0], amplitude = 0.02, frequency = 5.0, phase = 30.0 }",
      "{ type = \"table\", file = \"turn.csv\", center = [0.5, 0.3] }",
      "{ type = \"table\", file = \"shift.csv\" }"};
  for (const auto& m : motions) {
    write_file(dir / "case.toml", head + "motion = " + m + "\n");
    RunOptions o;
    o.scene = dir / "case.toml";
    o.out_dir = dir / "out";
    o.quiet = true;
    o.modules = executable_modules();
    ASSERT_EQ(run_case(o), 0) << m;
    const Scene scene = load_scene(dir / "case.toml");
    const auto file = read_particle_file(dir / "out" / "particles.h5");
    const FrameData& first = file.frames.front();
    const FrameData& last = file.frames.back();
    const BodyState start = prescribed_state(scene.bodies[0].motion, 2, 0.0);
    const BodyState end = prescribed_state(scene.bodies[0].motion, 2, last.time);
    std::size_t checked = 0;
    for (std::size_t i = 0; i < last.size(); ++i) {
      if (last.body[i] != 0) continue;
      ASSERT_EQ(first.id[i], last.id[i]);
      const Vec3 x0{first.position[3 * i], first.position[3 * i + 1], 0.0};
      const Vec3 q = start.to_reference(x0);
      const Vec3 x = end.place(q);
      const Vec3 v = end.velocity_at(x);
      EXPECT_NEAR(last.position[3 * i], x[0], 1e-12) << m;
      EXPECT_NEAR(last.position[3 * i + 1], x[1], 1e-12) << m;
      EXPECT_NEAR(last.velocity[3 * i], v[0], 1e-12) << m;
      EXPECT_NEAR(last.velocity[3 * i + 1], v[1], 1e-12) << m;
      ++checked;
    }
    EXPECT_GT(checked, 50u) << m;
  }
  std::filesystem::remove_all(dir);
}

namespace {
// A guard that reports `burst` corrections `depth` below the surface in its third call and none
// otherwise (the guard's geometry is tested in test_body_guard.cpp; this checks the run's
// accounting of it).
class ScriptedGuard final : public PenetrationGuard {
 public:
  ScriptedGuard(std::size_t burst, Real depth) : burst_(burst), depth_(depth) {}
  std::size_t correct(ParticleSet&, const std::vector<BodyState>& states) override {
    EXPECT_EQ(states.size(), 1u);
    return ++calls_ == 3 ? burst_ : 0;
  }
  Real deepest() const override { return calls_ == 3 ? depth_ : 0.01; }
  std::vector<std::string> describe() const override { return {"scripted"}; }

 private:
  std::size_t burst_, calls_ = 0;
  Real depth_;
};
}  // namespace

TEST(Bodies, PenetrationCorrectionsAreCountedAndABurstIsAWarning) {
  const std::string scene = closed_header(0.004, 0.01, 2.0e-3, 1.0e-3) + kDrum;
  // l0 = 4 mm: 0.6 l0 (a particle in a notch of a lattice face) and 0.9 l0 deep.
  for (const std::size_t burst : {std::size_t{3}, std::size_t{40}})
    for (const Real depth : {0.0024, 0.0036}) {
      case_modules().guard = [burst, depth](const Scene&) { return std::make_unique<ScriptedGuard>(burst, depth); };
      CaseRun run("guard_" + std::to_string(burst), scene);
      ASSERT_EQ(run.code, 0) << run.summary();
      EXPECT_EQ(run.summary_number("penetration_corrections"), static_cast<double>(burst));
      // The depth of the steps with corrections only (the guard's 0.01 m of its other calls is not read).
      EXPECT_DOUBLE_EQ(run.summary_number("penetration_depth_most"), depth);
      // The threshold is 0.1 % of the fluid particles, at least 10 (here 10): 3 passes, 40 warns,
      // with advice by the depth.
      const std::string summary = run.summary();
      EXPECT_EQ(summary.find("\"warnings\"") != std::string::npos, burst > 10) << summary;
      if (burst > 10) {
        EXPECT_EQ(summary.find("a smaller time step is advised") != std::string::npos, depth > 0.003) << summary;
        EXPECT_EQ(summary.find("in the notches of its lattice surface") != std::string::npos, depth < 0.003) << summary;
      }
    }
  case_modules() = executable_modules();
}

TEST(Bodies, SphRunsAMovingBody) {
  // The same drum with SPH: dynamic boundary particles that move with the body, their velocity
  // in the continuity equation and the viscous terms; with either wall velocity of the laminar
  // term (the no-slip one leaves rigid co-rotation alone too).
  const std::string scene = R"(
[simulation]
method = "sph"
dimension = 2
spacing = 0.004
end_time = 0.4
output_interval = 0.0
timeseries_interval = 0.0
[fluid]
kinematic_viscosity = 2.0e-3
gravity = [0.0, 0.0]
[sph]
artificial_viscosity = 0.0
)" + kDrum;
  for (const std::string wall : {"body", "no-slip"}) {
    SCOPED_TRACE(wall);
    CaseRun run("sph_drum_" + wall, scene, {"sph.wall_velocity=\"" + wall + "\""});
    ASSERT_EQ(run.code, 0) << run.summary();
    const Real omega = 2.0 * kPi, radius = 0.05;
    const Profile e = profile_error(run.out / "particles.h5", [&](Real r) { return omega * r; }, [](Real) { return 0.0; });
    std::printf("  %s: u_theta error %.2f %% of omega R\n", wall.c_str(), 100 * e.velocity_rms / (omega * radius));
    EXPECT_LT(e.velocity_rms / (omega * radius), 0.05);
    // The loads come out of the SPH pass too: the spin-up's torque, then none once the water
    // turns with the drum.
    const Series s = run.series();
    const double late = std::abs(time_mean(s, "torque_z:drum", 0.3, 0.4));
    const double peak = std::abs(time_mean(s, "torque_z:drum", 0.02, 0.06));
    std::printf("  %s: drum torque %.2e during the spin-up, %.2e at the end\n", wall.c_str(), peak, late);
    EXPECT_GT(peak, 0.0);
    EXPECT_LT(late, 0.1 * peak);
  }
}

TEST(Bodies, ThreeDimensionalRotationAboutATiltedAxis) {
  // A box turning about a tilted axis in 3D: its particles follow the law exactly, and the
  // body_load probe has the 3D columns.
  CaseRun run("body_3d", R"(
[simulation]
method = "mps"
dimension = 3
spacing = 0.02
end_time = 0.05
output_interval = 0.0
[[fluid_region]]
min = [0.0, 0.0, 0.0]
max = [0.1, 0.1, 0.1]
[[wall]]
shape = "tank"
min = [0.0, 0.0, 0.0]
max = [0.4, 0.3, 0.2]
[[body]]
name = "block"
shape = "box"
min = [0.25, 0.1, 0.06]
max = [0.33, 0.18, 0.14]
motion = { type = "rotation", center = [0.29, 0.14, 0.1], axis = [1.0, 1.0, 0.0], rpm = 120.0 }
[[probe]]
type = "body_load"
body = "block"
)");
  ASSERT_EQ(run.code, 0) << run.summary();
  const Series s = run.series();
  for (const char* c : {"force_z:block", "torque_x:block", "torque_y:block", "torque_z:block"}) EXPECT_NO_THROW(s.column(c));
  const Scene scene = load_scene(run.dir / "case.toml");
  const auto file = read_particle_file(run.out / "particles.h5");
  const FrameData& first = file.frames.front();
  const FrameData& last = file.frames.back();
  const BodyState start = prescribed_state(scene.bodies[0].motion, 3, 0.0);
  const BodyState end = prescribed_state(scene.bodies[0].motion, 3, last.time);
  EXPECT_NEAR(end.angle, 4.0 * kPi * last.time, 1e-12);
  std::size_t checked = 0;
  for (std::size_t i = 0; i < last.size(); ++i) {
    if (last.body[i] != 0) continue;
    const Vec3 x = end.place(start.to_reference({first.position[3 * i], first.position[3 * i + 1], first.position[3 * i + 2]}));
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(last.position[3 * i + a], x[a], 1e-12);
    ++checked;
  }
  EXPECT_EQ(checked, 80u);  // 5 x 4 x 4 lattice points: its x faces pass through lattice points
}

// The pump's analytic check (docs/pump.md: "Centred impeller"), coarse: a small centred pump
// (casing radius 30 mm, 6 blades of 4.5 mm on a 10 mm hub, impeller radius 25 mm) whose casing
// turns with the impeller at 2400 rpm, l0 = 1.5 mm. After the spin-up the ring turns as a solid
// body: the inner free surface at r_i with pi (R^2 - r_i^2) = water + blades beyond r_i, and
// p(r) = rho omega^2 (r^2 - r_i^2) / 2. The issue's targets are r_i within 2 %, the wall pressure
// within 3 % and its noise (about a moving average over a blade-passing period) within 5 % of
// rho omega^2 (R^2 - r_i^2) / 2. Measured here with MPS: r_i +2.3 %, the wall pressure -5.3 to
// -6.3 %, the noise 2.7-3.4 %; with SPH (the extrapolated boundary and Antuono's diffusion, as the
// SPH pump case, its probes taking the wall particles' extrapolated pressure; 55 s): r_i +3.4 %,
// the wall pressure -1.1 / -0.4 %, the noise 1.5-1.6 %. The default pump at the same spacing
// (cases/liquid_ring_pump_centred_2d.toml, a ring 14 l0 thick, 0.5 s) meets all three with MPS
// (+0.8 %, -0.9 %, 4.6 %) and SPH (+1.95 %, -0.5 %, 0.5 %; docs/pump.md). The MPS bound holds
// this coarse ring (7 l0 thick) to what it measures (docs/pump.md: the pressure of a thin ring is
// low by the minimum-pressure gradient's share, which shrinks with l0 / thickness); SPH's is the
// issue's 3 %.
// They fail if the ring does not form, lags the casing or its pressure drifts.
class CentredPump : public ::testing::TestWithParam<std::string> {};

TEST_P(CentredPump, CentredImpellerTurnsTheRingAsASolidBody) {
  const std::string method = GetParam();
  const double l0 = 0.0015, R = 0.03, omega = 2400.0 * 2.0 * kPi / 60.0, rho = 1000.0;
  const double probe_r = R - 0.5 * l0;
  std::ostringstream scene;
  scene << "[simulation]\nmethod = \"" << method << "\"\ndimension = 2\nspacing = " << l0
        << "\nend_time = 0.25\noutput_interval = 0.25\ntimeseries_interval = 0.0\n"
           "[fluid]\nkinematic_viscosity = 1.0e-6\ngravity = [0.0, -9.81]\n"
           "[mps]\nwall_velocity = \"no-slip\"\nsolver_tolerance = 1.0e-6\n"
           // SPH as cases/liquid_ring_pump_2d_sph.toml: c0 = 10 x the fastest fluid (about 8 m/s here)
           "[sph]\nsound_speed = 80.0\nboundary = \"adami\"\ndensity_diffusion_term = \"antuono\"\n"
           "[pump]\nblades = 6\neccentricity = 0.0\nimpeller_radius = 0.025\nhub_radius = 0.01\ncasing_radius = 0.03\n"
           "blade_thickness = 0.0045\nfill = 0.7\nrpm = 2400.0\ncasing_rpm = 2400.0\nramp_time = 0.02\n";
  for (const char* side : {"east", "west"})
    scene << "[[probe]]\ntype = \"pressure\"\nname = \"" << side << "\"\nposition = [" << (side[0] == 'e' ? probe_r : -probe_r)
          << ", 0.0]\n";
  CaseRun run("pump_centred_" + method, scene.str());
  ASSERT_EQ(run.code, 0) << run.summary();
  // r_i: analytic from the water's area; measured as the median over 36 angular bins of the
  // innermost fluid particle, less l0/2 (a surface particle's centre lies l0/2 inside the surface).
  const auto file = read_particle_file(run.out / "particles.h5");
  const FrameData& last = file.frames.back();
  std::vector<double> innermost(36, R);
  std::size_t fluid = 0;
  for (std::size_t i = 0; i < last.size(); ++i) {
    if (last.kind[i] != 0) continue;
    ++fluid;
    const double x = last.position[3 * i], y = last.position[3 * i + 1];
    const auto b = std::min<std::size_t>(35, static_cast<std::size_t>((std::atan2(y, x) + kPi) / (2.0 * kPi) * 36.0));
    innermost[b] = std::min(innermost[b], std::hypot(x, y));
  }
  std::nth_element(innermost.begin(), innermost.begin() + 18, innermost.end());
  const double r_measured = innermost[18] - 0.5 * l0;
  const Scene parsed = parse_scene_text(scene.str(), "pump.toml");
  const double r_i = solid_body_inner_radius(parsed.pump->design, static_cast<double>(fluid) * l0 * l0);
  // SPH's inner surface lies farther out (docs/pump.md: with Antuono's diffusion the inner radius
  // is about 2 % large on the default pump, 3.4-3.9 % on this thin one).
  EXPECT_NEAR(r_measured, r_i, (method == "sph" ? 0.05 : 0.03) * r_i) << "r_i analytic " << r_i << ", measured " << r_measured;
  // The wall pressure over the last 0.1 s against rho omega^2 (r^2 - r_i^2) / 2, and its noise.
  const Series s = run.series();
  const double scale = 0.5 * rho * omega * omega * (R * R - r_i * r_i);
  const double expected = 0.5 * rho * omega * omega * (probe_r * probe_r - r_i * r_i);
  const double window = 60.0 / (2400.0 * 6.0);
  const auto t = s.column("time");
  for (const char* side : {"pressure:east", "pressure:west"}) {
    const auto c = s.column(side);
    std::vector<double> tt, pp;
    for (const auto& row : s.rows)
      if (row[t] >= 0.15) tt.push_back(row[t]), pp.push_back(row[c]);
    ASSERT_GT(tt.size(), 1000u);
    double mean = 0.0, noise = 0.0;
    for (double p : pp) mean += p;
    mean /= static_cast<double>(pp.size());
    std::size_t lo = 0, hi = 0;
    double sum = 0.0;
    for (std::size_t k = 0; k < tt.size(); ++k) {  // centred moving average over one blade passing
      while (hi < tt.size() && tt[hi] <= tt[k] + 0.5 * window) sum += pp[hi++];
      while (tt[lo] < tt[k] - 0.5 * window) sum -= pp[lo++];
      const double avg = sum / static_cast<double>(hi - lo);
      noise += (pp[k] - avg) * (pp[k] - avg);
    }
    noise = std::sqrt(noise / static_cast<double>(tt.size()));
    EXPECT_NEAR(mean, expected, (method == "sph" ? 0.03 : 0.08) * expected) << side << ": mean " << mean << " Pa, solid body " << expected << " Pa";
    EXPECT_LT(noise, 0.05 * scale) << side << ": noise " << noise << " Pa of " << scale;
    std::printf("  %s, %s: r_i %.3f mm (analytic %.3f), wall pressure %.0f Pa (solid body %.0f, %+.1f %%), noise %.1f %%\n",
                method.c_str(), side, 1e3 * r_measured, 1e3 * r_i, mean, expected, 100.0 * (mean / expected - 1.0),
                100.0 * noise / scale);
  }
  // A solid body: no shear left between the water and the impeller (torque against the spin-up's).
  const double spin_up = std::abs(s.mean("torque_z:impeller", 0.005, 0.02));
  const double late = std::abs(s.mean("torque_z:impeller", 0.15, 0.25));
  std::printf("  %s: impeller torque %.3g during the spin-up, %.3g after\n", method.c_str(), spin_up, late);
  EXPECT_LT(late, 0.05 * spin_up);
}

INSTANTIATE_TEST_SUITE_P(Methods, CentredPump, ::testing::Values("mps", "sph"));
