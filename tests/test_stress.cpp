// Stress tests (docs/testing.md): the solver at the edges of its settings. Each run either ends
// with its particles conserved and nothing non-finite, or stops with exit code 3 and a message
// (its last good frame written); where there is physics to check it is checked (energy bounded
// by the potential energy released, free fall, a still fluid staying still, hydrostatic pressure,
// no drift of a body's pose). `make test` runs the quick set; `make stress` runs them at full
// size (RINGFLOW_STRESS=full: finer spacings, longer times, 10^4 revolutions, the hydrostatic
// column for 60 s and the 2D pump for 2 s).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <numbers>

#include "case_run.hpp"
#include "io/hdf5_writer.hpp"
#include "model/scene.hpp"
#include "rigid/rigid_world.hpp"

namespace ringflow {
namespace {

using test::CaseRun;

bool full() {
  const char* mode = std::getenv("RINGFLOW_STRESS");
  return mode && std::string(mode) == "full";
}

const std::filesystem::path kCases = std::filesystem::path(RINGFLOW_SOURCE_DIR) / "cases";

std::string case_text(const std::string& name) { return test::read_file(kCases / name); }

// The case file's relative paths (reference data, meshes) resolved from its own folder.
std::string absolute_paths(const std::string& text) {
  std::string out = text;
  for (const std::string rel : {"\"data/", "\"../meshes/"}) {
    std::string abs(1, '"');  // (not "\"" + string: GCC 12 warns falsely, -Wrestrict)
    abs += (kCases / rel.substr(1)).lexically_normal().string();
    std::string next;
    std::size_t from = 0;
    for (std::size_t pos; (pos = out.find(rel, from)) != std::string::npos; from = pos + rel.size())
      next += out.substr(from, pos - from) + abs;
    out = next + out.substr(from);
  }
  return out;
}

// Ends in 0 with the fluid conserved and the series finite, or in 3 with a message and a last
// frame that is finite. Returns the largest kinetic energy of the series.
double expect_conserved_or_stopped(const CaseRun& run, const std::string& what) {
  EXPECT_TRUE(run.code == 0 || run.code == 3) << what << ": exit " << run.code;
  const std::string summary = run.summary();
  const test::Series s = run.series();
  EXPECT_FALSE(s.rows.empty()) << what;
  const auto fluid = s.column("fluid_particles"), speed = s.column("max_speed"), energy = s.column("kinetic_energy");
  const double lost = run.summary_number("lost_particles");
  double most_energy = 0.0;
  for (const auto& row : s.rows) {
    EXPECT_TRUE(std::isfinite(row[speed]) && std::isfinite(row[energy])) << what << " at t = " << row[1];
    most_energy = std::max(most_energy, row[energy]);
  }
  // Mass: every particle there at the start is in the tank or counted as lost over its top.
  EXPECT_EQ(s.rows.back()[fluid] + lost, s.rows.front()[fluid]) << what;
  if (run.code == 3) {
    EXPECT_NE(summary.find("\"status\": \"unstable\""), std::string::npos) << what;
    EXPECT_EQ(summary.find("\"message\": \"\""), std::string::npos) << what;
    const ParticleFile file = read_particle_file(run.out / "particles.h5");
    for (const Real v : file.frames.back().position) EXPECT_TRUE(std::isfinite(v)) << what << ": last frame";
  } else {
    EXPECT_NE(summary.find("\"status\": \"ok\""), std::string::npos) << what;
  }
  return most_energy;
}

TEST(Stress, CflFromATenthToOneRunsOrStopsCleanlyWithTheEnergyBounded) {
  const double spacing = full() ? 0.008 : 0.016, end = full() ? 1.0 : 0.3;
  // The column (0.2 m x 0.4 m, 80 kg per metre) can release at most M g (its centre's height).
  const double released = 1000.0 * 0.2 * 0.4 * 9.8 * 0.2;
  for (const char* file : {"dam_break_2d.toml", "dam_break_2d_sph.toml"}) {
    for (const double cfl : {0.1, 0.25, 0.5, 1.0}) {
      const std::string what = std::string(file) + " at cfl " + std::to_string(cfl);
      CaseRun run("stress_cfl", absolute_paths(case_text(file)),
                  {"simulation.cfl=" + std::to_string(cfl), "simulation.spacing=" + std::to_string(spacing),
                   "simulation.end_time=" + std::to_string(end)});
      const double most_energy = expect_conserved_or_stopped(run, what);
      // A run that ends well has not made energy (one that stopped was caught making it).
      if (run.code == 0) {
        EXPECT_LE(most_energy, 1.05 * released) << what;
      }
      if (cfl <= 0.1) {
        EXPECT_EQ(run.code, 0) << what << ": a small step must run";
      }
    }
  }
}

TEST(Stress, VeryCoarseAndVeryFineSpacingsRunOrStopCleanly) {
  const double released = 1000.0 * 0.2 * 0.4 * 9.8 * 0.2;
  // 4 x 8 particles; and 100 x 200 (20,000), briefly.
  for (const auto& [spacing, end] : {std::pair{0.05, full() ? 1.0 : 0.3}, std::pair{0.002, full() ? 0.1 : 0.004}}) {
    for (const char* file : {"dam_break_2d.toml", "dam_break_2d_sph.toml"}) {
      const std::string what = std::string(file) + " at l0 = " + std::to_string(spacing);
      CaseRun run("stress_spacing", absolute_paths(case_text(file)),
                  {"simulation.spacing=" + std::to_string(spacing), "simulation.end_time=" + std::to_string(end)});
      const double most_energy = expect_conserved_or_stopped(run, what);
      if (run.code == 0) {
        EXPECT_LE(most_energy, 1.05 * released) << what;
      }
    }
  }
}

double fastest_of(const CaseRun& run) {
  const test::Series s = run.series();
  double fastest = 0.0;
  for (const auto& row : s.rows) fastest = std::max(fastest, row[s.column("max_speed")]);
  return fastest;
}

TEST(Stress, WithoutGravityAStillColumnStaysStill) {
  // SPH, and MPS with the standard source of Eq. 10 (the default MPS: the test below).
  for (const auto& [what, method] : {std::pair{"sph", "simulation.method=sph"}, std::pair{"mps standard", "mps.source=standard"}}) {
    CaseRun run("stress_no_gravity", test::coarse_dam_break(0.02, full() ? 2.0 : 0.3),
                {"fluid.gravity=[0.0, 0.0]", "simulation.speed_limit=1.0", method, "sph.sound_speed=10.0"});
    expect_conserved_or_stopped(run, what);
    ASSERT_EQ(run.code, 0) << what;
    EXPECT_LT(fastest_of(run), 1e-3) << what << ": a fluid at rest with nothing acting on it started to move";
  }
}

// The default MPS (Eq. 11) without gravity: a defect found by this stress test (docs/testing.md)
// threw the corner particles where the still column's free surface meets a wall off at 0.49 m/s in
// the first step, because Eq. 11's history started with n0 for the step before t = 0 and read the
// lattice's deficit at the surface, (n^0 - n0) / dt, as a compression rate.
TEST(Stress, WithoutGravityTheDefaultMpsKeepsAStillColumnStill) {
  CaseRun run("stress_no_gravity_mps", test::coarse_dam_break(0.02, full() ? 2.0 : 0.3),
              {"fluid.gravity=[0.0, 0.0]", "simulation.speed_limit=1.0"});
  expect_conserved_or_stopped(run, "default mps");
  ASSERT_EQ(run.code, 0);
  EXPECT_LT(fastest_of(run), 1e-3) << "a fluid at rest with nothing acting on it started to move";
}

TEST(Stress, ASingleParticleFallsFreely) {
  // From y0 = 0.91 m the particle falls 0.6 m in 0.35 s: still 0.3 m above the floor's reach.
  const double l0 = 0.02, y0 = 0.9 + 0.5 * l0, t = full() ? 0.35 : 0.2;
  for (const char* method : {"mps", "sph"}) {
    std::string scene = test::coarse_dam_break(l0, t);
    scene = test::replace_once(scene, "min = [0.0, 0.0]\nmax = [0.2, 0.4]", "min = [0.3, 0.9]\nmax = [0.32, 0.92]");
    CaseRun run("stress_one_particle", scene, {std::string("simulation.method=") + method, "sph.sound_speed=10.0",
                                               "simulation.speed_limit=10.0"});
    ASSERT_EQ(run.code, 0) << method << ": " << run.summary();
    EXPECT_EQ(run.summary_number("fluid"), 1.0);
    const ParticleFile file = read_particle_file(run.out / "particles.h5");
    const FrameData& last = file.frames.back();
    std::size_t k = 0;
    while (last.kind[k] != 0) ++k;
    const double drop = 0.5 * 9.8 * last.time * last.time;
    // Explicit steps of at most dt_max = 1 ms: y is within g dt t / 2 of the exact fall.
    EXPECT_NEAR(last.position[3 * k + 1], y0 - drop, 0.5 * 9.8 * 1e-3 * last.time + 1e-9) << method;
    EXPECT_NEAR(last.position[3 * k], 0.31, 1e-12) << method << ": nothing pushes it sideways";
    EXPECT_NEAR(last.velocity[3 * k + 1], -9.8 * last.time, 1e-9) << method;
  }
}

TEST(Stress, ATankWithoutFluidAndAFluidCarvedAwayByASolidAreRefusedBeforeTheyStart) {
  const std::string tank = test::coarse_dam_break(0.02, 0.1);
  // A region smaller than a lattice cell holds no particle; a region wholly inside a wall or a
  // body holds none once they are carved out (a fill partly carved, as in the pump, stays valid).
  const std::string tiny = test::replace_once(tank, "max = [0.2, 0.4]", "max = [0.005, 0.005]");
  const std::string solid = tank + "[[wall]]\nshape = \"box\"\nmin = [-0.05, -0.05]\nmax = [0.3, 0.5]\n";
  const std::string body = tank + "[[body]]\nname = \"b\"\nshape = \"box\"\nmin = [-0.05, -0.05]\nmax = [0.3, 0.5]\n"
                                  "[body.motion]\ntype = \"rotation\"\ncenter = [0.1, 0.2]\nrpm = 10.0\n";
  for (const std::string& scene : {tiny, solid, body}) {
    const auto dir = test::temp_dir("stress_no_fluid");
    test::write_file(dir / "case.toml", scene);
    RunOptions o;
    o.scene = dir / "case.toml";
    o.out_dir = dir / "out";
    o.quiet = true;
    o.modules = test::case_modules();
    try {
      run_case(o);
      ADD_FAILURE() << "a scene without fluid ran";
    } catch (const InputError& e) {
      EXPECT_EQ(e.key().rfind("fluid_region", 0), 0u) << e.what();
      const bool says_empty = std::string(e.reason()).find("no fluid particle") != std::string::npos ||
                              std::string(e.reason()).find("holds no particle") != std::string::npos;
      EXPECT_TRUE(says_empty) << e.what();
    }
    EXPECT_FALSE(std::filesystem::exists(dir / "out"));
    std::filesystem::remove_all(dir);
  }
}

TEST(Stress, ManyRevolutionsOfABodyLeaveNoPoseDrift) {
  // 2400 rpm in steps of 0.1 ms (40 per revolution): 10^3 revolutions (10^4 with make stress).
  const long revolutions = full() ? 10000 : 1000;
  Scene scene = parse_scene_text(test::coarse_dam_break(0.02, 1.0) +
                                     "[[body]]\nname = \"rotor\"\nshape = \"box\"\nmin = [0.4, 0.4]\nmax = [0.6, 0.6]\n"
                                     "[body.motion]\ntype = \"rotation\"\ncenter = [0.5, 0.5]\nrpm = 2400.0\n",
                                 "stress.toml");
  RigidWorld world(scene);
  const double dt = 1e-4, omega = 2400.0 * 2.0 * std::numbers::pi / 60.0;
  const long steps = revolutions * 250;
  double t = 0.0;
  const Vec3 q{0.6, 0.6, 0.0};  // a corner, 0.1 sqrt(2) m from the centre
  for (long k = 0; k < steps; ++k) {
    world.advance(t, dt, {});
    t = static_cast<double>(k + 1) * dt;  // the time as the run loop keeps it: no summed round-off either
  }
  const BodyState& s = world.states()[0];
  EXPECT_NEAR(s.angle, omega * t, 1e-9 * omega * t);
  const Vec3 x = s.place(q);
  EXPECT_NEAR(std::hypot(x[0] - 0.5, x[1] - 0.5), 0.1 * std::sqrt(2.0), 1e-12);
  // After whole revolutions the corner is back where it started (to the angle's round-off).
  EXPECT_NEAR(x[0], 0.6, 1e-9);
  EXPECT_NEAR(x[1], 0.6, 1e-9);
  const auto& r = s.rotation;
  EXPECT_NEAR(r[0] * r[0] + r[3] * r[3], 1.0, 1e-14);
  EXPECT_NEAR(r[0] * r[1] + r[3] * r[4], 0.0, 1e-14);
}

TEST(Stress, ThePumpAtTwiceTheDesignSpeedRunsOrStopsCleanly) {
  // 4800 rpm reached after 3 ms, held for 3 ms (make stress: 0.2 s, 15 revolutions).
  CaseRun run("stress_pump_speed", absolute_paths(case_text("liquid_ring_pump_2d.toml")),
              {"pump.rpm=4800.0", "pump.ramp_time=0.003", full() ? "simulation.end_time=0.2" : "simulation.end_time=0.006"});
  expect_conserved_or_stopped(run, "pump at 4800 rpm");
  // It must run: from rest, the time step is set by the impeller's speed at the step's end (a
  // 3 ms ramp used to turn the impeller through its water in the first step, exit 3 at step 2).
  EXPECT_EQ(run.code, 0) << run.summary();
  EXPECT_NE(run.summary().find("\"mean_torque\""), std::string::npos);
}

TEST(Stress, LongRunsStayPhysical) {
  if (!full()) GTEST_SKIP() << "make stress: the hydrostatic column for 60 s, the 2D pump for 2 s";
  {
    // 60 s of a resting column: its pressure stays hydrostatic, its energy small, nothing drifts.
    CaseRun run("stress_long_column", absolute_paths(case_text("hydrostatic_2d.toml")),
                {"simulation.end_time=60.0", "simulation.output_interval=1.0", "simulation.timeseries_interval=0.01"});
    expect_conserved_or_stopped(run, "hydrostatic column, 60 s");
    ASSERT_EQ(run.code, 0);
    EXPECT_LT(std::abs(run.summary_number("mean_error")), 0.02);  // the first pressure probe's, / rho g H
    EXPECT_LT(run.summary_number("energy_ratio"), 0.01);
    EXPECT_LT(std::abs(run.summary_number("drift")), 0.01);
  }
  {
    // 2 s of the pump (60 revolutions at 2400 rpm): the ring stays formed.
    CaseRun run("stress_long_pump", absolute_paths(case_text("liquid_ring_pump_2d.toml")),
                {"simulation.end_time=2.0", "simulation.output_interval=0.1", "simulation.timeseries_interval=0.001"});
    expect_conserved_or_stopped(run, "pump, 2 s");
    ASSERT_EQ(run.code, 0);
    EXPECT_GT(run.summary_number("ring_fraction"), 0.85);
  }
}

}  // namespace
}  // namespace ringflow
