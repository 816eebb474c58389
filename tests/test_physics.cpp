// Physics at coarse resolution: hydrostatic pressure, the dam-break front against Martin & Moyce,
// and each solver option of [mps] (collision, clamping, compressibility, preconditioner,
// surface threshold, viscosity switch, solver limits).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>
#include <tuple>

#include "io/hdf5_writer.hpp"
#include "io/reference_data.hpp"
#include "model/scene.hpp"
#include "mps/mps_solver.hpp"
#include "mps/operators.hpp"
#include "sim/runner.hpp"
#include "sim/scene_builder.hpp"
#include "sim/solver_settings.hpp"
#include "case_run.hpp"
#include "test_util.hpp"

using namespace ringflow;

namespace {
// The [mps] options these tests exercise one at a time start from the paper's standard MPS
// (standard kernel, Eq. 8 and 10, p = 0 on the surface, incompressible), not from the defaults.
constexpr const char* kStandardSource = "source = \"standard\"\nsource_relaxation = 0.2\n";
std::string hydrostatic_scene(const std::string& extra_mps = "") {
  const bool sets_compressibility = extra_mps.find("compressibility") != std::string::npos;
  return std::string(R"(
[simulation]
method = "mps"
dimension = 2
spacing = 0.01
end_time = 1.0
output_interval = 0.5
[fluid]
[mps]
kernel = "standard"
radius_density = 2.1
gradient = "minimum"
surface_pressure = "zero"
surface_count_threshold = 0.0
)") + kStandardSource + (sets_compressibility ? "" : "compressibility = 0.0\n") + extra_mps + R"(
[[fluid_region]]
min = [0.0, 0.0]
max = [0.1, 0.2]
[[wall]]
shape = "tank"
min = [0.0, 0.0]
max = [0.1, 0.3]
[[probe]]
type = "pressure"
name = "bottom"
position = [0.05, 0.025]
[[probe]]
type = "pressure"
name = "middle"
position = [0.05, 0.105]
)";
}

using test::replace_once;
using test::CaseRun;
using test::Series;
using test::read_series;

}  // namespace

TEST(Physics, HydrostaticPressureAfterSettling) {
  // 10 x 20 particles, H = 0.2 m. The kernel-weighted probe pressure, averaged over the second
  // half second, against rho g (H - y).
  CaseRun run("hydro", hydrostatic_scene());
  ASSERT_EQ(run.code, 0) << run.summary();
  const auto s = run.series();
  const double rho_g = 1000.0 * 9.8;
  const double bottom = s.mean("pressure:bottom", 0.5, 1.0), middle = s.mean("pressure:middle", 0.5, 1.0);
  EXPECT_NEAR(bottom, rho_g * (0.2 - 0.025), 0.05 * rho_g * 0.2) << "bottom";
  EXPECT_NEAR(middle, rho_g * (0.2 - 0.105), 0.05 * rho_g * 0.2) << "middle";
  // The column stays in the tank and at rest on average: nothing lost, no blow-up.
  EXPECT_EQ(run.summary_number("lost_particles"), 0.0);
  EXPECT_LT(s.mean("max_speed", 0.5, 1.0), 0.5);
}

TEST(Physics, CompressibilityLowersTheColumn) {
  // With alpha on the diagonal the fluid is compressible: the same pressure comes with a higher
  // density, so the column sinks (and the pressure at the bottom is still hydrostatic).
  CaseRun stiff("stiff", hydrostatic_scene(), {"simulation.end_time=0.5"});
  CaseRun soft("soft", hydrostatic_scene("compressibility = 2e-6\n"), {"simulation.end_time=0.5"});
  ASSERT_EQ(stiff.code, 0);
  ASSERT_EQ(soft.code, 0);
  auto top = [](const std::filesystem::path& h5) {
    const auto f = read_particle_file(h5);
    const auto& fr = f.frames.back();
    double sum = 0;
    int k = 0;
    for (std::size_t i = 0; i < fr.size(); ++i)
      if (fr.kind[i] == 0) {
        sum += fr.position[3 * i + 1];
        ++k;
      }
    return sum / k;  // mean height of the fluid particles
  };
  // Expected: density excess alpha p / relaxation ~ 1 % at the bottom -> the mean height drops ~0.4 mm.
  EXPECT_LT(top(soft.out / "particles.h5"), top(stiff.out / "particles.h5") - 2e-4);
  EXPECT_NEAR(soft.series().mean("pressure:bottom", 0.25, 0.5), 9800 * 0.175, 0.1 * 9800 * 0.2);
}

TEST(Physics, CoarseDamBreakFrontFollowsMartinMoyce) {
  // l0 = 0.01 m (20 x 40 fluid particles), front compared at the tabulated T with Z < 3.9.
  // Standard MPS runs ahead of the experiment (Kakuda 2015, Fig. 9); the bounds below fail if the
  // front is frozen, much too slow or much too fast.
  CaseRun run("front", test::coarse_dam_break(0.01, 0.35));
  ASSERT_EQ(run.code, 0) << run.summary();
  const double rms = run.summary_number("martin_moyce_rms");
  const double shifted = run.summary_number("martin_moyce_rms_shift_0.175");
  EXPECT_GE(run.summary_number("martin_moyce_points"), 12.0);
  EXPECT_EQ(run.summary_number("wall_penetrations"), 0.0);  // the 2D walls hold every particle
  EXPECT_LT(rms, 0.18);
  EXPECT_LT(shifted, 0.08);
  // The third-largest x (the peer codes' definition) under its own keys; measured 8.3 % raw and
  // 3.2 % shifted (the leading particle: 12.5 % and 4.5 %).
  EXPECT_EQ(run.summary_number("martin_moyce_third_points"), run.summary_number("martin_moyce_points"));
  EXPECT_LT(run.summary_number("martin_moyce_third_rms"), 0.13);
  EXPECT_LT(run.summary_number("martin_moyce_third_rms_shift_0.175"), 0.06);
  const auto s = run.series();
  EXPECT_NEAR(s.rows.front()[s.column("surge_front")], 0.2, 1e-12);  // Z = 1 at t = 0
  EXPECT_NEAR(s.rows.front()[s.column("surge_front_third")], 0.195, 1e-12);  // the last column's centres
  // And it is the standard MPS of the literature: within a few percent of Koshizuka & Oka's own
  // 1996 calculation (measured: 1.0 % RMS, 1.8 % max over 17 points).
  const auto ko = read_reference_csv(std::string(RINGFLOW_SOURCE_DIR) +
                                     "/cases/data/koshizuka_oka_1996_surge_front_mps_calc_pysph.csv");
  std::vector<Real> t, front;
  for (const auto& r : s.rows) {
    t.push_back(r[s.column("time")]);
    front.push_back(r[s.column("surge_front")]);
  }
  const auto vs_ko = compare_surge_front(ko, t, front, 0.2, 9.8, 3.9, 0.0);
  EXPECT_GE(vs_ko.points, 15u);
  EXPECT_LT(vs_ko.rms, 0.04);
  EXPECT_LT(vs_ko.max, 0.08);
}

TEST(Physics, ClampingRemovesNegativePressures) {
  auto min_pressure = [](const std::filesystem::path& h5) {
    double m = 0;
    for (const auto& fr : read_particle_file(h5).frames)
      for (double p : fr.pressure) m = std::min(m, p);
    return m;
  };
  const std::vector<std::string> o = {"simulation.output_interval=0.01"};
  CaseRun clamped("clamped", test::coarse_dam_break(0.02, 0.2, "clamp_negative_pressure = true\n"), o);
  CaseRun signed_p("signed", test::coarse_dam_break(0.02, 0.2, "clamp_negative_pressure = false\n"), o);
  ASSERT_EQ(clamped.code, 0);
  ASSERT_EQ(signed_p.code, 0);
  EXPECT_EQ(min_pressure(clamped.out / "particles.h5"), 0.0);
  EXPECT_LT(min_pressure(signed_p.out / "particles.h5"), -1.0);
}

TEST(Physics, SolverLimitsAreReported) {
  CaseRun run("limits", test::coarse_dam_break(0.02, 0.05, "solver_max_iterations = 2\n"));
  ASSERT_EQ(run.code, 0);
  EXPECT_GT(run.summary_number("unconverged_solves"), 0.0);
  EXPECT_LE(run.summary_number("max_iterations"), 2.0);
  CaseRun loose("loose", test::coarse_dam_break(0.02, 0.05, "solver_tolerance = 1e-3\n"));
  CaseRun tight("tight", test::coarse_dam_break(0.02, 0.05, "solver_tolerance = 1e-10\n"));
  EXPECT_LT(loose.summary_number("mean_iterations"), tight.summary_number("mean_iterations"));
  // The pressure system holds the fluid below the surface and the walls near it, not the tank's
  // far walls or any dummy: fewer unknowns than fluid + wall particles, more than half the fluid.
  const double fluid = loose.summary_number("fluid"), wall = loose.summary_number("wall");
  const double unknowns = loose.summary_number("mean_unknowns");
  EXPECT_GT(unknowns, 0.5 * fluid);
  EXPECT_LT(unknowns, fluid + 0.5 * wall) << "fluid " << fluid << ", wall " << wall;
}

TEST(Physics, TimeStepFollowsCflAndDtMax) {
  CaseRun run("dt", test::coarse_dam_break(0.02, 0.3), {"simulation.cfl=0.1", "simulation.dt_max=2e-3"});
  ASSERT_EQ(run.code, 0);
  const auto s = run.series();
  const auto dt = s.column("dt"), v = s.column("max_speed");
  for (std::size_t k = 1; k < s.rows.size(); ++k) {
    EXPECT_LE(s.rows[k][dt], 2e-3 * (1 + 1e-9));
    // dt of step k comes from the speed at the end of step k - 1; in the last 10 steps a remainder
    // of up to a tenth of a step may be spread over them (at most 1/0.9 of the stable step).
    const double u = s.rows[k - 1][v];
    const double spread = k + 10 >= s.rows.size() ? 1.0 / 0.9 : 1.0;
    if (u > 0) EXPECT_LE(s.rows[k][dt], spread * 0.1 * 0.02 / u * (1 + 1e-9)) << k;
  }
  EXPECT_NEAR(s.rows.back()[s.column("time")], 0.3, 1e-12);
}

// The run ends on end_time in whole steps: no sliver and no halved last step (docs/theory.md).
TEST(Physics, TheLastStepsAreNeitherSliversNorHalves) {
  for (const double end : {0.01005, 0.0105, 0.01}) {
    CaseRun run("ending", hydrostatic_scene(), {"simulation.end_time=" + std::to_string(end), "simulation.dt_max=1e-3"});
    ASSERT_EQ(run.code, 0);
    const auto s = run.series();
    const auto dt = s.column("dt");
    double smallest = 1.0, largest = 0.0;
    for (std::size_t k = 1; k < s.rows.size(); ++k) {
      smallest = std::min(smallest, s.rows[k][dt]);
      largest = std::max(largest, s.rows[k][dt]);
    }
    EXPECT_NEAR(s.rows.back()[s.column("time")], end, 1e-12) << end;
    EXPECT_LE(largest, 1e-3 * (1 + 1e-12)) << end;  // dt_max holds
    EXPECT_GT(smallest, 0.9e-3) << end;             // 0.01005: 11 steps of 0.914 ms, not 10 and a sliver
  }
}

namespace {
mps::MpsSettings bare_settings(Real l0, int dimension = 2) {
  std::string text = R"(
[simulation]
method = "mps"
dimension = 2
spacing = 0.01
end_time = 1.0
[fluid]
kinematic_viscosity = 0.0
gravity = [0.0, 0.0]
[[fluid_region]]
min = [0.0, 0.0]
max = [0.1, 0.1]
)";
  if (dimension == 3) {
    text = replace_once(text, "dimension = 2", "dimension = 3");
    text = replace_once(text, "gravity = [0.0, 0.0]", "gravity = [0.0, 0.0, 0.0]");
    text = replace_once(text, "min = [0.0, 0.0]\nmax = [0.1, 0.1]", "min = [0.0, 0.0, 0.0]\nmax = [0.1, 0.1, 0.1]");
  }
  auto scene = parse_scene_text(text, "bare.toml", {"simulation.spacing=" + std::to_string(l0)});
  return mps_settings(scene);
}
}  // namespace

TEST(Physics, CollisionModelExchangesApproachVelocity) {
  const Real l0 = 0.01;
  // Two particles 0.3 l0 apart approaching head-on (both on the free surface, so p = 0 and only
  // the collision model acts); returns their velocities after one step.
  auto head_on = [&](Real distance, Real e, ParticleKind other, bool* collision_stage = nullptr) {
    auto s = bare_settings(l0);
    s.collision_distance = distance;
    s.wall_collision_distance = distance;
    s.restitution = e;
    ParticleSet ps;
    ps.add({0.0, 0.0, 0.0}, ParticleKind::Fluid);
    ps.add({0.3 * l0, 0.0, 0.0}, other);
    ps.vx[0] = 0.1;
    ps.vx[1] = other == ParticleKind::Fluid ? -0.1 : 0.0;
    mps::MpsSolver solver(s, ps);
    solver.prepare();
    solver.step(1e-4);
    if (collision_stage) *collision_stage = solver.pipeline().has("collision") && solver.pipeline().find("collision")->calls == 1;
    return std::pair{ps.vx[0], ps.vx[1]};
  };
  for (const Real e : {0.2, 1.0}) {
    // Equal masses: the approach speed 0.2 becomes a separation speed e * 0.2, momentum kept.
    const auto [a, b] = head_on(0.5 * l0, e, ParticleKind::Fluid);
    EXPECT_NEAR(b - a, e * 0.2, 1e-12);
    EXPECT_NEAR(a + b, 0.0, 1e-12);
    // A wall particle does not move: the fluid particle bounces back with e times its speed.
    const auto [f, w] = head_on(0.5 * l0, e, ParticleKind::Wall);
    EXPECT_NEAR(f, -e * 0.1, 1e-12);
    EXPECT_EQ(w, 0.0);
  }
  bool collided = true;
  const auto [a, b] = head_on(0.0, 0.2, ParticleKind::Fluid, &collided);  // off: they pass through
  EXPECT_DOUBLE_EQ(a, 0.1);
  EXPECT_DOUBLE_EQ(b, -0.1);
  EXPECT_FALSE(collided);  // no collision stage ran
  head_on(0.5 * l0, 0.2, ParticleKind::Fluid, &collided);
  EXPECT_TRUE(collided);
}

TEST(Physics, WallCollisionDistanceClosesTheGapsOfA3DWallLattice) {
  // A fluid particle falling onto a square lattice of wall particles, either over the groove
  // between two rows (0.5 l0 from the nearest wall particles in the plane) or over the hole at the
  // centre of a lattice square (0.71 l0). The fluid-fluid distance of 0.5 l0 lets it through; the
  // 3D default of 0.8 l0 for walls holds it above the plane (each step removes most of what is
  // left of its approach speed, the more the closer it gets).
  const Real l0 = 0.01;
  auto height_after_falling = [&](Real wall_distance, Real dx, Real dz) {
    auto s = bare_settings(l0, 3);
    s.collision_distance = 0.5 * l0;
    s.wall_collision_distance = wall_distance * l0;
    s.restitution = 0.2;
    ParticleSet ps;
    for (int i = -3; i <= 3; ++i)
      for (int k = -3; k <= 3; ++k) ps.add({i * l0, 0.0, k * l0}, ParticleKind::Wall);
    ps.add({dx * l0, 0.5 * l0, dz * l0}, ParticleKind::Fluid);
    ps.vy.back() = -0.1;  // 0.01 l0 per step: it would cross the plane in 50 steps
    mps::MpsSolver solver(s, ps);
    solver.prepare();
    for (int k = 0; k < 100; ++k) solver.step(1e-3);
    for (std::size_t i = 0; i < ps.size(); ++i)  // the solver reorders the arrays for locality
      if (is_fluid(ps.kind[i])) return ps.y[i] / l0;
    return 1e9;
  };
  for (const auto [dx, dz] : {std::pair{0.5, 0.0}, std::pair{0.5, 0.5}}) {
    EXPECT_LT(height_after_falling(0.5, dx, dz), -0.4) << dx << ", " << dz;  // slips through
    const Real stopped = height_after_falling(0.8, dx, dz);
    EXPECT_GT(stopped, 0.2) << dx << ", " << dz;                            // held above the plane
    EXPECT_LT(stopped, 1.0) << dx << ", " << dz;                            // no kick
  }
}

TEST(Physics, InviscidScenesSkipTheViscousPass) {
  // The stages that ran: no viscous stage without viscosity, one call per step with it; the
  // Eq. (11) history only with that source.
  auto s = bare_settings(0.01);
  s.source = mps::StandardSource{};
  ParticleSet ps;
  ps.add({0.0, 0.0, 0.0}, ParticleKind::Fluid);
  ps.add({0.01, 0.0, 0.0}, ParticleKind::Fluid);
  mps::MpsSolver solver(s, ps);
  solver.prepare();
  solver.step(1e-4);
  EXPECT_FALSE(solver.pipeline().has("viscosity"));
  EXPECT_FALSE(solver.pipeline().has("density_history"));
  EXPECT_EQ(solver.pipeline().find("explicit")->calls, 1);
  EXPECT_EQ(solver.pipeline().names(), (std::vector<std::string>{"explicit", "neighbors", "number_density", "assembly",
                                                                 "solve", "correction", "collision"}));
  s.viscosity = 1e-6;
  s.source = mps::KondoKoshizukaSource{};
  mps::MpsSolver viscous(s, ps);
  viscous.prepare();
  viscous.step(1e-4);
  viscous.step(1e-4);
  ASSERT_TRUE(viscous.pipeline().has("viscosity"));
  EXPECT_EQ(viscous.pipeline().find("viscosity")->calls, 2);
  EXPECT_EQ(viscous.pipeline().find("density_history")->calls, 2);
  EXPECT_FALSE(viscous.pipeline().has("viscous_loads"));  // no bodies
}

TEST(Physics, RestingWallsFarFromTheWaterGetNoNeighbourRow) {
  // A low column in a tall 2D tank (3D: a short box): the side walls above the water have no
  // fluid within a cell, so they get no neighbour row; their number density is still that of
  // their wall and dummy neighbours (a brute-force sum over every particle), they are on the
  // surface (no unknown), and every wall with fluid within the list radius has its row. (The
  // walls that the neighbour count keeps off the surface, in the tank's corners, keep theirs.)
  for (const int dim : {2, 3}) {
    SCOPED_TRACE(dim);
    const std::string text = dim == 2 ? R"(
[simulation]
method = "mps"
dimension = 2
spacing = 0.01
end_time = 0.01
[[fluid_region]]
min = [0.0, 0.0]
max = [0.2, 0.1]
[[wall]]
shape = "tank"
min = [0.0, 0.0]
max = [0.2, 0.6]
)"
                                      : R"(
[simulation]
method = "mps"
dimension = 3
spacing = 0.02
end_time = 0.01
[fluid]
gravity = [0.0, -9.8, 0.0]
[[fluid_region]]
min = [0.0, 0.0, 0.0]
max = [0.2, 0.1, 0.1]
[[wall]]
shape = "tank"
min = [0.0, 0.0, 0.0]
max = [0.2, 0.5, 0.1]
)";
    auto scene = parse_scene_text(text, "tall.toml");
    auto built = build_scene(scene);
    ParticleSet& ps = built.particles;
    mps::MpsSolver solver(mps_settings(scene), ps);
    solver.prepare();
    for (int k = 0; k < 5; ++k) solver.step(1e-3);
    std::size_t non_dummy = 0;
    for (std::size_t i = 0; i < ps.size(); ++i) non_dummy += !is_dummy(ps.kind[i]);
    EXPECT_LT(solver.list_rows(), non_dummy);
    const auto& nl = solver.neighbors();
    const Real re = solver.settings().density_lattice.re, list = solver.list_radius();
    const Real limit = solver.settings().surface_threshold * solver.settings().density_lattice.n0;
    std::size_t rowless = 0;
    for (std::size_t i = 0; i < ps.size(); ++i) {
      if (!is_wall(ps.kind[i])) continue;
      Real n = 0.0, nearest_fluid = 1e300;
      for (std::size_t j = 0; j < ps.size(); ++j) {
        if (j == i) continue;
        const Real r = std::sqrt((ps.x[j] - ps.x[i]) * (ps.x[j] - ps.x[i]) + (ps.y[j] - ps.y[i]) * (ps.y[j] - ps.y[i]) +
                                 (ps.z[j] - ps.z[i]) * (ps.z[j] - ps.z[i]));
        if (r < re) n += std::visit([&](const auto& w) { return w(r, re); }, solver.settings().weight);
        if (is_fluid(ps.kind[j])) nearest_fluid = std::min(nearest_fluid, r);
      }
      // The solver's n is of the positions the list was built at (r* of the last step): the
      // walls do not move, and the fluid is what moved since, so compare the walls' own sums.
      if (nl.offsets[i] == nl.offsets[i + 1]) {
        ++rowless;
        EXPECT_GE(nearest_fluid, 0.9 * list) << i;  // no fluid within the list radius (it moved a little since)
        EXPECT_NEAR(ps.n[i], n, 1e-12 * n) << i;
        EXPECT_LT(ps.n[i], limit) << i;
        EXPECT_TRUE(ps.free_surface[i]) << i;
      } else if (nearest_fluid >= 1.2 * re) {
        EXPECT_NEAR(ps.n[i], n, 1e-12 * n) << i;  // a wall with a row but no fluid within r_e
      }
    }
    EXPECT_GT(rowless, 10u);
  }
}

TEST(Physics, PreconditionersGiveTheSamePressure) {
  std::vector<std::vector<Real>> pressures;
  for (const char* pc : {"jacobi", "incomplete-cholesky", "two-level"}) {
    auto scene = parse_scene_text(hydrostatic_scene(), "hydro.toml",
                                  {std::string("mps.preconditioner=") + pc, "mps.solver_tolerance=1e-12"});
    auto built = build_scene(scene);
    mps::MpsSolver solver(mps_settings(scene), built.particles);
    solver.prepare();
    for (int k = 0; k < 5; ++k) solver.step(1e-3);
    pressures.push_back(built.particles.p);
  }
  const Real scale = *std::max_element(pressures[0].begin(), pressures[0].end());
  EXPECT_GT(scale, 100.0);
  for (std::size_t k = 1; k < pressures.size(); ++k) {
    ASSERT_EQ(pressures[0].size(), pressures[k].size());
    for (std::size_t i = 0; i < pressures[0].size(); ++i) EXPECT_NEAR(pressures[0][i], pressures[k][i], 1e-6 * scale) << k;
  }
}

TEST(Physics, SurfaceThresholdSelectsTheDirichletParticles) {
  std::vector<std::size_t> surface;
  for (const char* thr : {"0.9", "0.97", "0.999"}) {
    auto scene = parse_scene_text(hydrostatic_scene(), "hydro.toml", {std::string("mps.surface_threshold=") + thr});
    auto built = build_scene(scene);
    mps::MpsSolver solver(mps_settings(scene), built.particles);
    solver.prepare();
    surface.push_back(solver.step(1e-4).surface_particles);
  }
  EXPECT_LE(surface[0], surface[1]);
  EXPECT_LT(surface[1], surface[2]);
  // At 0.97 the fluid's top row (10) and the walls above the water are surface; the interior is not.
  EXPECT_GE(surface[1], 10u);
}

TEST(Physics, FirstPressureScalesWithDensityAndSourceRelaxation) {
  // From rest with a zero warm start the pressure equation is linear in rho * c (Eq. 9, 10):
  // halving the density or using c = 0.5 halves the first pressure field.
  auto first_pressure = [](const std::vector<std::string>& overrides) {
    auto scene = parse_scene_text(hydrostatic_scene(), "hydro.toml", overrides);
    auto built = build_scene(scene);
    mps::MpsSolver solver(mps_settings(scene), built.particles);
    solver.prepare();
    solver.step(1e-3);
    return built.particles.p;
  };
  const auto base = first_pressure({"mps.source_relaxation=1.0", "mps.solver_tolerance=1e-12"});
  const auto half_c = first_pressure({"mps.source_relaxation=0.5", "mps.solver_tolerance=1e-12"});
  const auto half_rho = first_pressure({"mps.source_relaxation=1.0", "fluid.density=500", "mps.solver_tolerance=1e-12"});
  const Real scale = *std::max_element(base.begin(), base.end());
  ASSERT_GT(scale, 1.0);
  for (std::size_t i = 0; i < base.size(); ++i) {
    EXPECT_NEAR(half_c[i], 0.5 * base[i], 1e-6 * scale);
    EXPECT_NEAR(half_rho[i], 0.5 * base[i], 1e-6 * scale);
  }
}

TEST(Physics, ViscousStepMatchesTheLaplacianOfAShearFlow) {
  // A lattice block with u_x = a y^2 and no gravity: after one short step the centre particle
  // has gained dt * nu * 2a (the MPS Laplacian is exact for a quadratic field on the lattice;
  // the pressure that the shear causes is second order in dt and negligible here).
  const Real l0 = 0.01, nu = 1e-2, a = 100.0, dt = 1e-5;
  auto s = bare_settings(l0);
  s.viscosity = nu;
  s.collision_distance = 0.0;
  ParticleSet ps;
  std::size_t centre = 0;
  for (int j = -8; j <= 8; ++j)
    for (int i = -8; i <= 8; ++i) {
      if (i == 0 && j == 0) centre = ps.size();
      ps.add({i * l0, j * l0, 0.0}, ParticleKind::Fluid);
      ps.vx.back() = a * (j * l0) * (j * l0);
    }
  const Real u0 = ps.vx[centre];
  mps::MpsSolver solver(s, ps);
  solver.prepare();
  solver.step(dt);
  std::size_t k = 0;
  while (ps.id[k] != centre) ++k;  // the step may reorder the arrays
  EXPECT_NEAR(ps.vx[k] - u0, dt * nu * 2 * a, 0.02 * dt * nu * 2 * a);
  // Inviscid: no change at all.
  s.viscosity = 0.0;
  ParticleSet still;
  still.add({0.0, 0.0, 0.0}, ParticleKind::Fluid);
  still.add({l0, 0.0, 0.0}, ParticleKind::Fluid);
  still.vx[1] = 1.0;
  mps::MpsSolver inviscid(s, still);
  inviscid.prepare();
  inviscid.step(dt);
  EXPECT_DOUBLE_EQ(still.vx[0], 0.0);
}

TEST(Physics, LargerRadiiGetDeeperDummyLayers) {
  auto scene = parse_scene_text(hydrostatic_scene(), "hydro.toml", {"mps.radius_laplacian=4.1"});
  const auto deep = build_scene(scene);
  const auto normal = build_scene(parse_scene_text(hydrostatic_scene(), "hydro.toml"));
  // 0.1 x 0.3 tank at l0 = 0.01: floor (10 + 2 layers) x layers + 2 sides x 30 x layers.
  auto walls = [](const BuiltScene& b) {
    return b.particles.count(ParticleKind::Wall) + b.particles.count(ParticleKind::Dummy);
  };
  EXPECT_EQ(walls(normal), (10u + 2u * 4u) * 4u + 2u * 30u * 4u);
  EXPECT_EQ(walls(deep), (10u + 2u * 5u) * 5u + 2u * 30u * 5u);
  EXPECT_EQ(deep.particles.count(ParticleKind::Wall), normal.particles.count(ParticleKind::Wall));
  // And the run works with them (the Laplacian's lattice constants follow the radius).
  const auto settings = mps_settings(scene);
  EXPECT_NEAR(settings.laplacian_lattice.re, 0.041, 1e-12);
  EXPECT_GT(settings.laplacian_lattice.n0, mps_settings(parse_scene_text(hydrostatic_scene(), "hydro.toml"))
                                               .laplacian_lattice.n0);
}

TEST(Physics, ThreeDimensionalDamBreakRunsOnTheSameCodePath) {
  // The 2D column extruded 0.1 m in z between tank walls, l0 = 0.02 m: 10 x 20 x 5 fluid.
  const std::string scene = std::string(R"(
[simulation]
method = "mps"
dimension = 3
spacing = 0.02
end_time = 0.2
output_interval = 0.1
[fluid]
gravity = [0.0, -9.8, 0.0]
[mps]
source_relaxation = 0.2
[[fluid_region]]
min = [0.0, 0.0, 0.0]
max = [0.2, 0.4, 0.1]
[[wall]]
shape = "tank"
min = [0.0, 0.0, 0.0]
max = [0.8, 1.0, 0.1]
[[probe]]
type = "surge_front"
reference = ")") + RINGFLOW_SOURCE_DIR + "/cases/data/martin_moyce_1952_surge_front_2d_n2-2_a2.25in_table.csv\"\n";
  const auto built = build_scene(parse_scene_text(scene, "dam3d.toml"));
  EXPECT_EQ(built.particles.count(ParticleKind::Fluid), 1000u);
  // Wall layer: floor 42 x 7, x-walls 2 x 50 x 7, z-walls 2 x 50 x 40; 4 layers in all.
  EXPECT_EQ(built.particles.count(ParticleKind::Wall), 294u + 700u + 4000u);
  EXPECT_EQ(built.particles.count(ParticleKind::Wall) + built.particles.count(ParticleKind::Dummy),
            48u * 13u * 4u + 2u * 4u * 50u * 13u + 2u * 4u * 50u * 40u);

  CaseRun run("dam3d", scene);
  ASSERT_EQ(run.code, 0) << run.summary();
  EXPECT_EQ(run.summary_number("martin_moyce_points"), 6.0);  // T <= 0.2 s * sqrt(2g/L) = 1.98
  EXPECT_LT(run.summary_number("martin_moyce_rms"), 0.25);
  const auto file = read_particle_file(run.out / "particles.h5");
  const auto& last = file.frames.back();
  double zmin = 1, zmax = -1, xmax = 0;
  for (std::size_t i = 0; i < last.size(); ++i)
    if (last.kind[i] == 0) {
      zmin = std::min(zmin, last.position[3 * i + 2]);
      zmax = std::max(zmax, last.position[3 * i + 2]);
      xmax = std::max(xmax, last.position[3 * i]);
    }
  EXPECT_GT(zmin, -0.02);  // held by the front and back walls
  EXPECT_LT(zmax, 0.12);
  EXPECT_GT(xmax, 0.4);  // the column has collapsed
}

TEST(Physics, KondoKoshizukaSourceSuppressesThePressureNoise) {
  // The paper's claim 2 (Fig. 7, 8) on a resting column, source terms as printed (no relaxation):
  // the standard source (Eq. 10) gives a bottom pressure whose fluctuation exceeds its mean;
  // Eq. (11) brings it down by an order of magnitude (measured at l0 = 0.01 m: 2,413 Pa -> 159 Pa
  // about a mean of 1,689 / 1,688 Pa against the exact 1,715 Pa).
  auto probe_stats = [](const std::string& source) {
    const std::string text = replace_once(hydrostatic_scene(), kStandardSource, "source = \"" + source + "\"\n");
    CaseRun run("noise_" + source, text);
    EXPECT_EQ(run.code, 0) << source << ": " << run.summary();
    const auto s = run.series();
    const auto t = s.column("time"), p = s.column("pressure:bottom");
    double sum = 0, sum2 = 0;
    int n = 0;
    for (const auto& r : s.rows)
      if (r[t] > 0.5) {
        sum += r[p];
        sum2 += r[p] * r[p];
        ++n;
      }
    const double mean = sum / n;
    return std::pair{mean, std::sqrt(std::max(0.0, sum2 / n - mean * mean))};
  };
  const auto [mean_standard, noise_std] = probe_stats("standard");
  const auto [mean_kk, noise_kk] = probe_stats("kondo-koshizuka");
  const double exact = 1000.0 * 9.8 * (0.2 - 0.025);
  EXPECT_NEAR(mean_kk, exact, 0.05 * exact);
  EXPECT_GT(noise_std, 0.5 * exact);
  EXPECT_LT(noise_kk, 0.25 * exact);
  EXPECT_LT(noise_kk, 0.3 * noise_std);
  EXPECT_NEAR(mean_standard, exact, 0.1 * exact);  // the standard source's mean is right, its noise is not
}

TEST(Physics, KondoKoshizukaHistoryFollowsTheSteps) {
  // n^k and n^{k-1} are the number densities at the positions the last two steps ended with; at
  // the start n^0 is the initial state's own, and the step before had the same (the fluid was at
  // rest before the start: no rate of change of n at t = 0).
  auto scene = parse_scene_text(hydrostatic_scene(), "hydro.toml",
                                {"mps.source=kondo-koshizuka", "mps.source_relaxation=1.0"});
  auto built = build_scene(scene);
  auto& ps = built.particles;
  mps::MpsSolver solver(mps_settings(scene), ps);
  solver.prepare();
  const Real n0 = solver.settings().density_lattice.n0;
  for (std::size_t i = 0; i < ps.size(); ++i)
    if (!is_dummy(ps.kind[i])) {
      EXPECT_DOUBLE_EQ(ps.n_prev[i], ps.n[i]);
      EXPECT_DOUBLE_EQ(ps.n_prev2[i], ps.n[i]);
    }
  std::vector<Real> after_first;
  solver.step(1e-3);
  after_first = ps.n_prev;
  solver.step(1e-3);
  // The second step moved the first step's density one slot back.
  for (std::size_t i = 0; i < ps.size(); ++i)
    if (!is_dummy(ps.kind[i])) EXPECT_DOUBLE_EQ(ps.n_prev2[i], after_first[i]);
  // And n^k is the number density at the current positions.
  std::vector<Real> fresh(ps.size());
  CellList cells;
  NeighborList nl;
  cells.build(ps.x.data(), ps.y.data(), ps.z.data(), ps.size(), 0.021, 2);
  cells.neighbor_list(ps.x.data(), ps.y.data(), ps.z.data(), 0.021, nl);
  mps::number_density_all(ps, nl, solver.settings().weight, 0.021, fresh.data());
  for (std::size_t i = 0; i < ps.size(); ++i)
    if (!is_dummy(ps.kind[i])) EXPECT_NEAR(ps.n_prev[i], fresh[i], 1e-9 * n0);
}

TEST(Physics, HydrostaticProbesReportMeanErrorAndNoise) {
  CaseRun run("hydro_probes",
              replace_once(replace_once(hydrostatic_scene(), kStandardSource, "source = \"kondo-koshizuka\"\n"),
                           "name = \"bottom\"\n", "name = \"bottom\"\nexpected = \"hydrostatic\"\n"));
  ASSERT_EQ(run.code, 0);
  const std::string s = run.summary();
  const auto block = s.find("\"pressure:bottom\": {");
  ASSERT_NE(block, std::string::npos) << s;
  const auto number_after = [&](const std::string& key) {
    const auto pos = s.find("\"" + key + "\": ", block);
    return std::stod(s.substr(pos + key.size() + 4));
  };
  EXPECT_NEAR(number_after("expected_pa"), 1000 * 9.8 * (0.2 - 0.025), 1e-6);
  EXPECT_LT(std::fabs(number_after("mean_error")), 0.05);
  EXPECT_GT(number_after("noise"), 0.0);
  EXPECT_LT(number_after("noise"), 0.3);
  // The middle probe has no expectation: noise only.
  const auto middle = s.find("\"pressure:middle\": {");
  ASSERT_NE(middle, std::string::npos);
  EXPECT_EQ(s.substr(middle, 200).find("mean_error"), std::string::npos);
}

TEST(Physics, BodiesWithoutTheRigidBodyModuleAreAnInputError) {
  // The core alone (this test binary links neither Bullet nor FCL) refuses a scene with a body,
  // naming the key, before anything is written; the dam break beside it needs neither.
  const auto dir = test::temp_dir("no_modules");
  test::write_file(dir / "case.toml", R"(
[simulation]
method = "mps"
dimension = 2
spacing = 0.02
end_time = 0.01
[[fluid_region]]
min = [0.0, 0.0]
max = [0.2, 0.2]
[[wall]]
shape = "tank"
min = [0.0, 0.0]
max = [0.6, 0.4]
[[body]]
name = "post"
shape = "cylinder"
center = [0.4, 0.1]
radius = 0.04
motion = { type = "rotation", center = [0.4, 0.1], rpm = 30.0 }
)");
  RunOptions o;
  o.scene = dir / "case.toml";
  o.out_dir = dir / "out";
  o.quiet = true;
  try {
    run_case(o);
    ADD_FAILURE() << "a body ran without the rigid-body module";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "body");
    EXPECT_NE(e.reason().find("rigid-body module"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "summary.json"));
  std::filesystem::remove_all(dir);
}

TEST(Physics, NeighbourCountKeepsAStretchedInteriorParticleInsideTheFluid) {
  // A fluid particle in a full lattice whose neighbours within r_e all sit 4 % farther off: its
  // number density falls to about 0.89 n0 (below 0.97 n0: the number-density criterion calls it
  // surface), but all 12 neighbours are still within r_e = 2.1 l0, so with the neighbour count
  // (surface_count_threshold = 0.85) it stays inside.
  const Real l0 = 0.01;
  auto surface_flag = [&](Real count_threshold, bool upper_half_empty = false) {
    auto s = bare_settings(l0);
    s.surface_count_threshold = count_threshold;
    s.collision_distance = 0.0;
    ParticleSet ps;
    ps.add({0.0, 0.0, 0.0}, ParticleKind::Fluid);
    for (int i = -4; i <= 4; ++i)
      for (int j = -4; j <= 4; ++j) {
        if ((i == 0 && j == 0) || (upper_half_empty && j > 0)) continue;
        const Real r = std::hypot(i, j);
        const Real stretch = r < 2.1 ? 1.04 : 1.0;
        ps.add({i * l0 * stretch, j * l0 * stretch, 0.0}, ParticleKind::Wall);  // walls do not move
      }
    mps::MpsSolver solver(s, ps);
    solver.prepare();
    for (std::size_t i = 0; i < ps.size(); ++i)
      if (is_fluid(ps.kind[i])) return std::pair{ps.free_surface[i] != 0, ps.n[i] / solver.settings().density_lattice.n0};
    return std::pair{false, 0.0};
  };
  const auto [flagged, ratio] = surface_flag(0.0);
  EXPECT_TRUE(flagged);
  EXPECT_LT(ratio, 0.97);
  EXPECT_GT(ratio, 0.85);
  EXPECT_FALSE(surface_flag(0.85).first);
  // A true surface (nothing above the particle): 7 of 12 neighbours, flagged by both criteria.
  EXPECT_TRUE(surface_flag(0.85, true).first);
}

TEST(Physics, CorrectedPressureGradientCalmsTheRestingColumn) {
  // Eq. (8) misjudges the pressure gradient where a particle's neighbourhood is one-sided (the
  // top rows, and the rows above the floor whose dummies the gradient leaves out), so a column
  // at rest keeps stirring. The moment-matrix correction on the minimum-pressure form
  // (`gradient = "corrected-minimum"`) halves the motion and the pressure fluctuation on this
  // 10 x 20 column (measured: energy ratio 2.3e-3 -> 1.24e-3, fluctuation 0.080 -> 0.046 rho g H).
  auto column = [](const std::string& gradient) {
    CaseRun run("gradient_" + gradient, hydrostatic_scene() + "[[probe]]\ntype = \"resting_column\"\nname = \"column\"\n"
                                                                "settle_time = 0.5\n",
                {"mps.gradient=" + gradient});
    EXPECT_EQ(run.code, 0) << gradient << ": " << run.summary();
    return std::pair{run.summary_number("energy_ratio"), run.summary_number("fluctuation")};
  };
  const auto [energy_plain, fluct_plain] = column("minimum");
  const auto [energy_corrected, fluct_corrected] = column("corrected-minimum");
  EXPECT_LT(energy_corrected, 0.7 * energy_plain);
  EXPECT_LT(fluct_corrected, 0.75 * fluct_plain);
  EXPECT_LT(fluct_corrected, 0.06);
}

TEST(Physics, GradientChoiceReachesTheSolver) {
  const std::vector<std::tuple<std::string, bool, bool>> forms{
      {"minimum", true, false}, {"corrected", false, true}, {"corrected-minimum", true, true}};
  for (const auto& [name, minimum, corrected] : forms) {
    const auto scene = parse_scene_text(hydrostatic_scene(), "hydro.toml", {"mps.gradient=" + name});
    const auto settings = mps_settings(scene);
    EXPECT_EQ(settings.gradient_form.minimum, minimum) << name;
    EXPECT_EQ(settings.gradient_form.corrected, corrected) << name;
    auto built = build_scene(scene);
    mps::MpsSolver solver(settings, built.particles);
    const std::string text = solver.pipeline().find("correction")->description;
    EXPECT_EQ(text.find("moment matrix") != std::string::npos, corrected) << text;
  }
  EXPECT_THROW(parse_scene_text(hydrostatic_scene(), "hydro.toml", {"mps.gradient=khayyer"}), InputError);
}

namespace {
// A 2D block of fluid (10 x 6 particles, l0 = 1 cm) over a body block (10 x 4, its top row the
// wall layer, the rest dummies), the fluid with a sheared velocity, the body translating at
// v_body. All particles are on the free surface (threshold above n0): p = 0, and the step is
// the viscous term alone.
struct ShearOverBody {
  ParticleSet ps;
  std::vector<BodyState> states{1};
  Real dt = 1e-4;
  Vec3 fluid_momentum_before{}, fluid_momentum_after{}, body_force{};
  std::vector<std::string> stages;
  ShearOverBody(mps::WallVelocity choice, Vec3 v_body) {
    const Real l0 = 0.01;
    auto s = bare_settings(l0);
    s.viscosity = 1e-3;
    s.collision_distance = s.wall_collision_distance = 0.0;
    s.surface_threshold = 2.0;
    s.wall_velocity = choice;
    for (int i = 0; i < 10; ++i) {
      for (int k = 0; k < 4; ++k) {
        ps.add({i * l0, -(k + 0.5) * l0, 0.0}, k == 0 ? ParticleKind::Wall : ParticleKind::Dummy);
        ps.body.back() = 0;
        ps.vx.back() = v_body[0];
        ps.vy.back() = v_body[1];
      }
      for (int k = 0; k < 6; ++k) {
        ps.add({i * l0, (k + 0.5) * l0, 0.0}, ParticleKind::Fluid);
        ps.vx.back() = 0.02 * (k + 1) + 0.003 * i;  // sheared, not uniform along the wall
        ps.vy.back() = 0.001 * (i - 4.5);
      }
    }
    states[0].velocity = v_body;
    const Real m = 1000.0 * l0 * l0;
    for (std::size_t i = 0; i < ps.size(); ++i)
      if (is_fluid(ps.kind[i])) {
        fluid_momentum_before[0] += m * ps.vx[i];
        fluid_momentum_before[1] += m * ps.vy[i];
      }
    mps::MpsSolver solver(s, ps);
    solver.set_body_states(states);
    solver.prepare();
    solver.step(dt);
    stages = solver.pipeline().names();
    for (std::size_t i = 0; i < ps.size(); ++i)
      if (is_fluid(ps.kind[i])) {
        fluid_momentum_after[0] += m * ps.vx[i];
        fluid_momentum_after[1] += m * ps.vy[i];
      }
    const BodyReactions& r = solver.body_reactions();
    for (std::size_t k = 0; k < r.size(); ++k) {
      body_force[0] += r.fx[k];
      body_force[1] += r.fy[k];
    }
  }
};
}  // namespace

TEST(Physics, NoSlipWallVelocityIsAStageAndItsLoadIsTheFluidsReaction) {
  // The viscous pair terms between fluid and body particles pass momentum without loss: the
  // fluid's momentum change over the step is minus the body's load times dt (the fluid pairs
  // cancel among themselves), with the body's own velocity at its particles ("body") and with
  // Adami's no-slip extrapolation ("no-slip"), which puts about twice the shear on the wall layer.
  const Vec3 v_body{0.01, 0.0, 0.0};
  ShearOverBody body(mps::WallVelocity::Body, v_body), no_slip(mps::WallVelocity::NoSlip, v_body);
  EXPECT_EQ(std::count(body.stages.begin(), body.stages.end(), "wall_velocity"), 0);
  EXPECT_EQ(std::count(no_slip.stages.begin(), no_slip.stages.end(), "wall_velocity"), 1);
  EXPECT_LT(std::find(no_slip.stages.begin(), no_slip.stages.end(), "wall_velocity"),
            std::find(no_slip.stages.begin(), no_slip.stages.end(), "viscosity"));
  for (const ShearOverBody* run : {&body, &no_slip})
    for (int a = 0; a < 2; ++a) {
      const Real gained = run->fluid_momentum_after[a] - run->fluid_momentum_before[a];
      EXPECT_NEAR(gained + run->dt * run->body_force[a], 0.0, 1e-6 * std::abs(run->dt * run->body_force[0])) << a;
    }
  // The fluid moves faster than the body: the body is dragged along (+x), harder with no-slip.
  EXPECT_GT(body.body_force[0], 0.0);
  const Real ratio = no_slip.body_force[0] / body.body_force[0];
  std::printf("  body drag %.4e N/m (body), %.4e N/m (no-slip): x %.2f\n", body.body_force[0], no_slip.body_force[0], ratio);
  EXPECT_GT(ratio, 1.5);
  EXPECT_LT(ratio, 3.0);
}

TEST(Physics, DefaultMpsStaysStableInDamBreaksOfOtherAspectRatios) {
  // The stabilised default must hold long after the impact in any dam break, not only the shipped
  // one: columns of width : height 1 : 2, 1 : 1 and 2 : 1 in tanks 4 column widths long, run to
  // 2 s past the impact on the far wall (front speed about 2 sqrt(g H)), at a coarse l0 = 2 cm.
  // With the fluid-wall collision distance of 0.5 l0 (the 2D default before issue 12) the 1 : 2
  // and 1 : 1 columns stop at t = 1.20 and 1.04 s, a particle through the wall (measured; also
  // at l0 = 8 mm, docs/validation/mps-column.md).
  struct Column {
    double width, height;
  };
  for (const Column c : {Column{0.2, 0.4}, Column{0.2, 0.2}, Column{0.4, 0.2}}) {
    const double tank = 4.0 * c.width;
    const double end = (tank - c.width) / (2.0 * std::sqrt(9.8 * c.height)) + 2.0;
    std::ostringstream scene;
    scene << "[simulation]\nmethod = \"mps\"\ndimension = 2\nspacing = 0.02\nend_time = " << end
          << "\noutput_interval = 0.5\n[fluid]\n[mps]\nsolver_tolerance = 1.0e-5\n[[fluid_region]]\nmin = [0.0, 0.0]\nmax = ["
          << c.width << ", " << c.height << "]\n[[wall]]\nshape = \"tank\"\nmin = [0.0, 0.0]\nmax = [" << tank << ", 1.0]\n";
    CaseRun run("aspect", scene.str());
    EXPECT_EQ(run.code, 0) << c.width << " x " << c.height << ": " << run.summary();
    EXPECT_NEAR(run.summary_number("simulated_time"), end, 1e-4 * end);  // ran to the end
  }
}

TEST(Physics, ExtrapolatedSurfacePressurePutsTheSurfaceWhereTheWaterEnds) {
  // With p = 0 at the centres of the top particles the resting column's pressure is that of a
  // surface l0/2 too low: low by rho g l0/2 everywhere, l0/(2H) = 2.5 % of rho g H on this
  // 10 x 20 column (measured 2.2 %). `surface_pressure = "extrapolated"` gives the surface
  // particles the pressure of a profile that vanishes l0/2 outside them (measured 0.84 %).
  auto mean_error = [](const std::string& surface) {
    CaseRun run("surface_" + surface,
                hydrostatic_scene() + "[[probe]]\ntype = \"resting_column\"\nname = \"column\"\nsettle_time = 0.5\n",
                {"mps.gradient=corrected-minimum", "mps.surface_pressure=" + surface});
    EXPECT_EQ(run.code, 0) << surface << ": " << run.summary();
    return run.summary_number("mean_error");
  };
  const double zero = mean_error("zero"), extrapolated = mean_error("extrapolated");
  EXPECT_GT(zero, 0.015);
  EXPECT_LT(zero, 0.035);
  EXPECT_LT(extrapolated, 0.5 * zero);
  // And the pipeline says which condition it applies.
  for (const std::string surface : {"zero", "extrapolated"}) {
    const auto scene = parse_scene_text(hydrostatic_scene(), "hydro.toml", {"mps.surface_pressure=" + surface});
    auto built = build_scene(scene);
    mps::MpsSolver solver(mps_settings(scene), built.particles);
    const std::string text = solver.pipeline().find("assembly")->description;
    EXPECT_EQ(text.find("extrapolated") != std::string::npos, surface == "extrapolated") << text;
  }
}
