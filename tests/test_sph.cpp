// Weakly compressible SPH: the five kernels (normalisation, gradient, support, symmetry), the
// interaction terms one by one on particle pairs, and coarse runs of every option of [sph].
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <tuple>

#include "case_run.hpp"
#include "model/scene.hpp"
#include "kernels/sph_kernels.hpp"
#include "sim/scene_builder.hpp"
#include "sim/solver_settings.hpp"
#include "sph/sph_solver.hpp"
#include "test_util.hpp"

using namespace ringflow;
using test::CaseRun;
using test::replace_once;

namespace {

// Sum of f over a square (cubic) lattice of spacing dx around the origin, offset by `shift`.
template <class F>
double lattice_sum(int d, double dx, double reach, double shift, F&& f) {
  const int n = static_cast<int>(std::ceil(reach / dx)) + 1;
  double sum = 0.0;
  for (int k = (d == 3 ? -n : 0); k <= (d == 3 ? n : 0); ++k)
    for (int j = -n; j <= n; ++j)
      for (int i = -n; i <= n; ++i) {
        const double x = i * dx + shift, y = j * dx + 0.5 * shift, z = d == 3 ? k * dx + 0.25 * shift : 0.0;
        sum += f(x, y, z);
      }
  return sum;
}

class SphKernelTest : public ::testing::TestWithParam<std::tuple<std::string, int>> {};

TEST_P(SphKernelTest, NormalisedCompactSmoothAndSymmetric) {
  const auto [name, d] = GetParam();
  const double h = 0.013;
  const auto kernel = kernels::make_sph_kernel(name, h, d);
  const double support = kernels::sph_support_ratio(name) * h;
  std::visit([&, d = d](const auto& k) {
    // Normalisation (Eq. 3): the integral of W over a fine lattice (h/20; h/10 in 3D) is 1.
    const double dx = h / (d == 3 ? 10.0 : 20.0);
    const double integral = lattice_sum(d, dx, support, 0.3 * dx, [&](double x, double y, double z) {
      return k.w(std::sqrt(x * x + y * y + z * z));
    }) * std::pow(dx, d);
    EXPECT_NEAR(integral, 1.0, 2e-3) << name << " " << d << "D";
    // Compact support: zero at and beyond the support, positive just inside.
    EXPECT_LT(k.w(support), 1e-30 * k.w(0.0));  // zero up to the rounding of r / h
    EXPECT_EQ(k.w(support * (1.0 + 1e-12)), 0.0);
    EXPECT_EQ(k.f(support * (1.0 + 1e-12)), 0.0);
    EXPECT_EQ(k.w(1.5 * support), 0.0);
    EXPECT_GT(k.w(0.999 * support), 0.0);
    EXPECT_GT(k.w(0.0), 0.0);  // finite at r = 0
    EXPECT_TRUE(std::isfinite(k.w(0.0)));
    // Monotone decreasing, and F = (1/r) dW/dr against a central difference.
    double previous = k.w(0.0);
    for (double q = 0.05; q < support / h - 0.01; q += 0.05) {
      const double r = q * h, e = 1e-7 * h;
      EXPECT_LE(k.w(r), previous * (1.0 + 1e-12)) << name << " q = " << q;
      previous = k.w(r);
      const double fd = (k.w(r + e) - k.w(r - e)) / (2.0 * e);
      EXPECT_NEAR(r * k.f(r), fd, 1e-5 * std::abs(k.w(0.0)) / h) << name << " q = " << q;
    }
    // Symmetry: on a full lattice around a particle the gradients cancel.
    const double l0 = h / 1.3;
    double gx = 0.0, gy = 0.0, gz = 0.0, scale = 0.0;
    lattice_sum(d, l0, support, 0.0, [&](double x, double y, double z) {
      const double r = std::sqrt(x * x + y * y + z * z);
      if (r > 0.0) {
        gx += x * k.f(r);
        gy += y * k.f(r);
        gz += z * k.f(r);
        scale += std::abs(x * k.f(r));
      }
      return 0.0;
    });
    EXPECT_LT(std::abs(gx) + std::abs(gy) + std::abs(gz), 1e-12 * scale) << name;
  }, kernel);
}

INSTANTIATE_TEST_SUITE_P(AllKernels, SphKernelTest,
                         ::testing::Combine(::testing::Values("gaussian", "cubic-spline", "quintic-spline", "wendland-c2",
                                                              "hyperbolic"),
                                            ::testing::Values(2, 3)));

// A bare 2D scene (no walls, no gravity) with SPH settings; particles are placed by the tests.
sph::SphSettings pair_settings(const std::vector<std::string>& overrides = {}) {
  const std::string text = R"(
[simulation]
method = "sph"
dimension = 2
spacing = 0.01
end_time = 1.0
[fluid]
kinematic_viscosity = 0.0
gravity = [0.0, 0.0]
[sph]
sound_speed = 20.0
density_diffusion = 0.0
artificial_viscosity = 0.0
[[fluid_region]]
min = [0.0, 0.0]
max = [0.1, 0.1]
)";
  return sph_settings(parse_scene_text(text, "pair.toml", overrides), 1.0);
}

struct Pair {
  ParticleSet ps;
  sph::SphSolver solver;
  // Two fluid particles 1 l0 apart along x.
  explicit Pair(const sph::SphSettings& s) : solver(s, ps) {
    ps.add({0.0, 0.0, 0.0}, ParticleKind::Fluid);
    ps.add({0.01, 0.0, 0.0}, ParticleKind::Fluid);
    solver.prepare();
  }
};

}  // namespace

TEST(Sph, PressureRepelsAndConservesMomentum) {
  Pair pair(pair_settings());
  pair.ps.rho[0] = pair.ps.rho[1] = 1010.0;  // compressed: p > 0
  pair.solver.interact();
  EXPECT_GT(pair.ps.p[0], 0.0);
  EXPECT_LT(pair.solver.ax()[0], 0.0);  // particle 0 (left) is pushed left
  EXPECT_NEAR(pair.solver.ax()[0], -pair.solver.ax()[1], 1e-12 * std::abs(pair.solver.ax()[0]));
  EXPECT_EQ(pair.solver.density_rate()[0], 0.0);  // at rest: no density change
}

TEST(Sph, ContinuityRaisesTheDensityOfApproachingParticles) {
  Pair pair(pair_settings());
  pair.ps.vx[0] = 0.1;
  pair.ps.vx[1] = -0.1;
  pair.solver.interact();
  EXPECT_GT(pair.solver.density_rate()[0], 0.0);
  EXPECT_DOUBLE_EQ(pair.solver.density_rate()[0], pair.solver.density_rate()[1]);
}

TEST(Sph, ArtificialViscosityActsOnApproachOnly) {
  auto decel = [](Real alpha, Real v) {
    Pair pair(pair_settings({"sph.artificial_viscosity=" + std::to_string(alpha)}));
    pair.ps.vx[0] = v;
    pair.ps.vx[1] = -v;
    pair.solver.interact();
    return pair.solver.ax()[0];
  };
  EXPECT_EQ(decel(0.0, 0.1), 0.0);
  EXPECT_LT(decel(0.3, 0.1), 0.0);   // approaching: slowed
  EXPECT_EQ(decel(0.3, -0.1), 0.0);  // separating: untouched (Monaghan)
}

TEST(Sph, LaminarViscosityDampsShear) {
  auto shear_accel = [](Real nu) {
    Pair pair(pair_settings({"fluid.kinematic_viscosity=" + std::to_string(nu), "sph.artificial_viscosity=0.3"}));
    pair.ps.vy[0] = 0.1;  // sliding past each other: no approach, so no artificial viscosity
    pair.ps.vy[1] = -0.1;
    pair.solver.interact();
    return pair.solver.ay()[0];
  };
  const Real inviscid = shear_accel(0.0);
  const Real viscous = shear_accel(1e-3);
  EXPECT_EQ(inviscid, 0.0);
  EXPECT_LT(viscous, 0.0);
}

namespace {
// A 2D block of fluid (10 x 6 particles, l0 = 1 cm, at rest density) over a body block (10 x 3,
// its top row the wall layer), the fluid sheared along x, the body translating at v_body; one
// symplectic step of the viscous SPH pass with `wall` as [sph] wall_velocity.
struct SphShearOverBody {
  ParticleSet ps;
  std::vector<BodyState> states{1};
  Real dt = 1e-5;
  Vec3 fluid_momentum_gain{}, body_force{};
  std::vector<std::string> stages;
  SphShearOverBody(const std::string& wall, Vec3 v_body) {
    const Real l0 = 0.01;
    for (int i = 0; i < 10; ++i) {
      for (int k = 0; k < 3; ++k) {
        ps.add({i * l0, -(k + 0.5) * l0, 0.0}, k == 0 ? ParticleKind::Wall : ParticleKind::Dummy);
        ps.body.back() = 0;
        ps.vx.back() = v_body[0];
      }
      for (int k = 0; k < 6; ++k) {
        ps.add({i * l0, (k + 0.5) * l0, 0.0}, ParticleKind::Fluid);
        ps.vx.back() = 0.02 * (k + 1) + 0.003 * i;
        ps.vy.back() = 0.001 * (i - 4.5);
      }
    }
    states[0].velocity = v_body;
    const Real m = 1000.0 * l0 * l0;
    auto fluid_momentum = [&] {
      Vec3 sum{};
      for (std::size_t i = 0; i < ps.size(); ++i)
        if (is_fluid(ps.kind[i])) sum[0] += m * ps.vx[i], sum[1] += m * ps.vy[i];
      return sum;
    };
    const Vec3 before = fluid_momentum();
    sph::SphSolver solver(pair_settings({"fluid.kinematic_viscosity=1e-3", "sph.wall_velocity=\"" + wall + "\""}), ps);
    solver.set_body_states(states);
    solver.prepare();
    solver.step(dt);
    stages = solver.pipeline().names();
    const Vec3 after = fluid_momentum();
    for (int a = 0; a < 2; ++a) fluid_momentum_gain[a] = after[a] - before[a];
    const BodyReactions& r = solver.body_reactions();
    for (std::size_t k = 0; k < r.size(); ++k) body_force[0] += r.fx[k], body_force[1] += r.fy[k];
  }
};
}  // namespace

TEST(Sph, NoSlipWallVelocityIsAStageAndItsLoadIsTheFluidsReaction) {
  // As for MPS (Physics.NoSlipWallVelocityIsAStageAndItsLoadIsTheFluidsReaction): every pair
  // term between fluid and body passes momentum without loss, the fluid's gain over the step is
  // minus the body's load (of the half step's pass) times dt, with either wall velocity; the
  // no-slip one puts about twice the shear on the wall layer. Symplectic: the wall velocity is
  // extrapolated before each of the two passes.
  const Vec3 v_body{0.01, 0.0, 0.0};
  SphShearOverBody body("body", v_body), no_slip("no-slip", v_body);
  EXPECT_EQ(std::count(body.stages.begin(), body.stages.end(), "walls"), 0);
  EXPECT_EQ(no_slip.stages, (std::vector<std::string>{"neighbors", "walls", "interaction", "predictor", "neighbors",
                                                      "walls", "interaction", "corrector"}));
  for (const SphShearOverBody* run : {&body, &no_slip})
    for (int a = 0; a < 2; ++a)
      EXPECT_NEAR(run->fluid_momentum_gain[a] + run->dt * run->body_force[a], 0.0,
                  1e-6 * std::abs(run->dt * run->body_force[0])) << a;
  EXPECT_GT(body.body_force[0], 0.0);  // the faster fluid drags the body along +x
  const Real ratio = no_slip.body_force[0] / body.body_force[0];
  std::printf("  body drag %.4e N/m (body), %.4e N/m (no-slip): x %.2f\n", body.body_force[0], no_slip.body_force[0], ratio);
  EXPECT_GT(ratio, 1.5);
  EXPECT_LT(ratio, 3.0);
}

namespace {
// A 2D fluid block (10 x 8 particles, l0 = 1 cm) resting at hydrostatic density (prepare()) on a
// wall block of 10 x 3 (the wall layer and two dummy rows), optionally a body turning at omega
// about `center`; one interact() with [sph] boundary = "adami". Returns the wall pressures by
// particle and the particles.
struct AdamiWalls {
  ParticleSet ps;
  std::vector<BodyState> states{1};
  sph::SphSettings settings;
  AdamiWalls(bool turning, Vec3 center, Real omega) {
    const Real l0 = 0.01;
    for (int i = 0; i < 10; ++i) {
      for (int k = 0; k < 3; ++k) {
        ps.add({i * l0, -(k + 0.5) * l0, 0.0}, k == 0 ? ParticleKind::Wall : ParticleKind::Dummy);
        if (turning) ps.body.back() = 0;
      }
      for (int k = 0; k < 8; ++k) ps.add({i * l0, (k + 0.5) * l0, 0.0}, ParticleKind::Fluid);
    }
    settings = pair_settings({"fluid.gravity=[0.0, -9.8]", "sph.boundary=\"adami\""});
    sph::SphSolver solver(settings, ps);
    states[0].center = center;
    states[0].angular_velocity = {0.0, 0.0, omega};
    if (turning) solver.set_body_states(states);
    solver.prepare();
    solver.interact();
  }
};
}  // namespace

TEST(Sph, AdamiWallPressureExtrapolatesTheFluidsWithGravityAndTheWallsAcceleration) {
  // Adami, Hu & Adams (2012), Eq. 27: p_w = (sum_f p_f W + (g - a_w) . sum_f rho_f (x_w - x_f) W)
  // / sum_f W. Under a fluid at rest in hydrostatic balance it is the hydrostatic pressure
  // continued into the wall, rho0 g (H - y_w) (H = 8 l0; the fluid's Tait densities exceed rho0
  // by up to 0.2 % at c0 = 20 m/s, which the gravity term carries: measured within 0.05 % of
  // rho0 g H); a wall particle out of the fluid's reach (the third
  // row, 3 l0 below the first fluid row, the support 2.6 l0) gets p = 0 and rho0.
  const Real l0 = 0.01, rho0 = 1000.0, g = 9.8, depth = 0.08;
  AdamiWalls rest(false, {}, 0.0);
  int checked = 0;
  for (std::size_t j = 0; j < rest.ps.size(); ++j) {
    if (is_fluid(rest.ps.kind[j])) continue;
    const Real y = rest.ps.y[j];
    if (y < -2.0 * l0) {
      EXPECT_EQ(rest.ps.p[j], 0.0);
      EXPECT_EQ(rest.ps.rho[j], rho0);
      continue;
    }
    EXPECT_NEAR(rest.ps.p[j], rho0 * g * (depth - y), 1e-3 * rho0 * g * depth) << "y = " << y;
    // Its density follows from the Tait equation.
    EXPECT_NEAR(rest.ps.p[j], rest.settings.tait_b * (std::pow(rest.ps.rho[j] / rho0, 7.0) - 1.0), 1e-9 * rho0 * g * depth);
    ++checked;
  }
  EXPECT_EQ(checked, 20);
  // A turning body: a_w = omega x (omega x (x_w - c)), here omega^2 (c - x_w) (centre above the
  // block: an extra 4-5 m/s^2 pressing the wall), against the sum evaluated directly.
  const Vec3 c{0.05, 1.0, 0.0};
  const Real omega = 2.0;
  AdamiWalls turning(true, c, omega);
  const auto kernel = rest.settings.kernel;
  checked = 0;
  for (std::size_t j = 0; j < turning.ps.size(); ++j) {
    if (is_fluid(turning.ps.kind[j]) || turning.ps.y[j] < -2.0 * l0) continue;
    const Real ax = omega * omega * (c[0] - turning.ps.x[j]), ay = omega * omega * (c[1] - turning.ps.y[j]);
    Real sw = 0.0, sp = 0.0;
    for (std::size_t f = 0; f < turning.ps.size(); ++f) {
      if (!is_fluid(turning.ps.kind[f])) continue;
      const Real dx = turning.ps.x[j] - turning.ps.x[f], dy = turning.ps.y[j] - turning.ps.y[f];
      const Real w = std::visit([&](const auto& k) { return k.w(std::hypot(dx, dy)); }, kernel);
      sw += w;
      sp += w * (turning.ps.p[f] + turning.ps.rho[f] * ((0.0 - ax) * dx + (-g - ay) * dy));
    }
    ASSERT_GT(sw, 0.0);
    EXPECT_NEAR(turning.ps.p[j], sp / sw, 1e-9 * rho0 * g * depth);
    EXPECT_GT(turning.ps.p[j], rho0 * g * (depth - turning.ps.y[j]) * 1.001);  // pressed harder than at rest
    ++checked;
  }
  EXPECT_EQ(checked, 20);
}

TEST(Sph, FourtakasDiffusionLeavesAHydrostaticDensityAlone) {
  // Two particles one above the other with the hydrostatic density difference of c0 = 20 m/s:
  // rho_below - rho_above = rho0 g l0 / c0^2. Molteni & Colagrossi's term diffuses it away;
  // Fourtakas et al.'s term removes the hydrostatic part first and leaves it.
  auto rate = [](const std::string& term) {
    auto s = pair_settings({"sph.density_diffusion=0.1", "sph.density_diffusion_term=" + term, "fluid.gravity=[0.0, -9.8]"});
    ParticleSet ps;
    sph::SphSolver solver(s, ps);
    ps.add({0.0, 0.0, 0.0}, ParticleKind::Fluid);
    ps.add({0.0, 0.01, 0.0}, ParticleKind::Fluid);
    ps.rho[0] = 1000.0 + 1000.0 * 9.8 * 0.01 / 400.0;
    ps.rho[1] = 1000.0;
    solver.prepare();
    solver.interact();
    return solver.density_rate()[0];
  };
  EXPECT_LT(rate("molteni"), 0.0);  // the denser lower particle loses density
  EXPECT_NEAR(rate("fourtakas"), 0.0, 1e-9);
}

TEST(Sph, AntuonoDiffusionLeavesALinearDensityFieldAlone) {
  // A block of 8 x 8 (x 8) particles at rest, no walls, no gravity, with a density linear in x, y
  // (and z). Molteni's term (and Fourtakas's, whose hydrostatic part is 0 without gravity) diffuses
  // it at the block's edges, where the neighbourhood is one-sided; Antuono's, with the
  // renormalised gradients taken out, leaves it alone everywhere, and still diffuses a curved field.
  for (const int d : {2, 3}) {
    SCOPED_TRACE(d);
    auto largest_rate = [&](const std::string& term, bool curved) {
      std::vector<std::string> o{"sph.density_diffusion=0.1", "sph.density_diffusion_term=" + term};
      if (d == 3) o.push_back("simulation.dimension=3"), o.push_back("fluid.gravity=[0.0, 0.0, 0.0]"),
                  o.push_back("fluid_region[0].min=[0.0, 0.0, 0.0]"), o.push_back("fluid_region[0].max=[0.1, 0.1, 0.1]");
      ParticleSet ps;
      sph::SphSolver solver(pair_settings(o), ps);
      const Real l0 = 0.01;
      for (int i = 0; i < 8; ++i)
        for (int j = 0; j < 8; ++j)
          for (int k = 0; k < (d == 3 ? 8 : 1); ++k) {
            ps.add({i * l0, j * l0, k * l0}, ParticleKind::Fluid);
            ps.rho.back() = curved ? 1000.0 * (1.0 + 1e-3 * i * i) : 1000.0 * (1.0 + 1e-3 * i + 2e-3 * j + 0.5e-3 * k);
          }
      solver.prepare();
      solver.interact();
      Real worst = 0.0;
      for (std::size_t i = 0; i < ps.size(); ++i) worst = std::max(worst, std::abs(solver.density_rate()[i]));
      return worst;
    };
    const Real molteni = largest_rate("molteni", false), fourtakas = largest_rate("fourtakas", false);
    const Real antuono = largest_rate("antuono", false), curved = largest_rate("antuono", true);
    std::printf("  %dD: largest density rate %.3e (molteni), %.3e (fourtakas), %.3e (antuono); curved field %.3e\n", d,
                molteni, fourtakas, antuono, curved);
    EXPECT_GT(molteni, 0.0);
    EXPECT_NEAR(fourtakas, molteni, 1e-12 * molteni);
    EXPECT_LT(antuono, 1e-9 * molteni);
    EXPECT_GT(curved, 0.1 * molteni);
  }
}

namespace {
std::string coarse_sph_dam_break(double end_time, const std::string& extra_sph = "") {
  std::ostringstream os;
  os << "[simulation]\nmethod = \"sph\"\ndimension = 2\nspacing = 0.02\nend_time = " << end_time
     << "\noutput_interval = 0.1\n[fluid]\nkinematic_viscosity = 0.0\n[sph]\n"
     << extra_sph << "\n[[fluid_region]]\nmin = [0.0, 0.0]\nmax = [0.2, 0.4]\n"
     << "[[wall]]\nshape = \"tank\"\nmin = [0.0, 0.0]\nmax = [0.8, 1.0]\n"
     << "[[probe]]\ntype = \"surge_front\"\nreference = \"" << RINGFLOW_SOURCE_DIR
     << "/cases/data/martin_moyce_1952_surge_front_2d_n2-2_a2.25in_table.csv\"\n"
     << "[[probe]]\ntype = \"pressure\"\nname = \"bottom\"\nposition = [0.1, 0.03]\n";
  return os.str();
}
}  // namespace

class SphDamBreak : public ::testing::TestWithParam<std::tuple<std::string, std::string>> {};

TEST_P(SphDamBreak, CoarseFrontFollowsMartinMoyceAndWallsHold) {
  // l0 = 0.02 m (10 x 20 fluid particles) to t = 0.3 s (T = 2.1): the front against the
  // experiment; no particle in or through a wall; density within the weakly compressible range.
  const auto [kernel, integrator] = GetParam();
  CaseRun run("sph_" + kernel + "_" + integrator,
              coarse_sph_dam_break(0.3, "kernel = \"" + kernel + "\"\nintegrator = \"" + integrator + "\"\n"));
  ASSERT_EQ(run.code, 0) << run.summary();
  // Measured: 3.9 % (quintic) to 7.1 % (Wendland) RMS over 12 points, the same for both integrators.
  EXPECT_GE(run.summary_number("martin_moyce_points"), 12.0);
  EXPECT_LT(run.summary_number("martin_moyce_rms"), 0.1) << run.summary();
  EXPECT_EQ(run.summary_number("wall_penetrations"), 0.0);
  EXPECT_EQ(run.summary_number("lost_particles"), 0.0);
  const auto s = run.series();
  EXPECT_GT(s.rows.back()[s.column("surge_front")], 0.5);  // moved from 0.2 m well towards the far wall
  // The pressure under the collapsing column stays positive on average and bounded.
  const double bottom = s.mean("pressure:bottom", 0.0, 0.3);
  EXPECT_GT(bottom, 0.0);
  EXPECT_LT(bottom, 1000 * 9.8 * 0.4);
}

INSTANTIATE_TEST_SUITE_P(KernelsAndIntegrators, SphDamBreak,
                         ::testing::Combine(::testing::Values("gaussian", "cubic-spline", "quintic-spline", "wendland-c2",
                                                              "hyperbolic"),
                                            ::testing::Values("symplectic", "verlet")));

TEST(Sph, RestingColumnStaysAtRestWithHydrostaticPressure) {
  // 0.1 x 0.2 m at l0 = 0.01 m for 0.5 s, every diffusion term and both boundaries: the bottom
  // probe against rho g (H - y); the column neither drifts nor boils.
  for (const char* term : {"fourtakas", "molteni", "antuono"})
    for (const char* boundary : {"dynamic", "adami"}) {
      const std::string sph = std::string("density_diffusion_term = \"") + term + "\"\nboundary = \"" + boundary + "\"\n";
      const std::string text = replace_once(
          replace_once(replace_once(coarse_sph_dam_break(0.5, sph), "spacing = 0.02", "spacing = 0.01"), "max = [0.2, 0.4]",
                       "max = [0.1, 0.2]"),
          "max = [0.8, 1.0]", "max = [0.1, 0.3]");
      CaseRun run(std::string("sph_rest_") + term + "_" + boundary,
                  replace_once(text, "position = [0.1, 0.03]", "position = [0.05, 0.03]"));
      ASSERT_EQ(run.code, 0) << run.summary();
      const auto s = run.series();
      const double bottom = s.mean("pressure:bottom", 0.25, 0.5) / (1000 * 9.8 * (0.2 - 0.03)) - 1.0;
      const double speed = s.mean("max_speed", 0.25, 0.5);
      std::printf("  %s, %s: bottom probe %+.3f of rho g (H - y), largest speed %.4f m/s\n", term, boundary, bottom, speed);
      EXPECT_NEAR(bottom, 0.0, 0.06) << term << " " << boundary;
      EXPECT_LT(speed, 0.05 * std::sqrt(9.8 * 0.2)) << term << " " << boundary;
    }
}

TEST(Sph, AdamiBoundaryDamBreakFollowsMartinMoyceAndWallsHold) {
  // The coarse dam break of SphDamBreak with the extrapolated wall pressure, both integrators:
  // the walls hold without the dynamic boundary's density rise.
  for (const char* integrator : {"symplectic", "verlet"}) {
    CaseRun run(std::string("sph_adami_") + integrator,
                coarse_sph_dam_break(0.3, std::string("boundary = \"adami\"\nintegrator = \"") + integrator + "\"\n"));
    ASSERT_EQ(run.code, 0) << run.summary();
    std::printf("  %s: front RMS %.3f against Martin & Moyce\n", integrator, run.summary_number("martin_moyce_rms"));
    EXPECT_GE(run.summary_number("martin_moyce_points"), 12.0);
    EXPECT_LT(run.summary_number("martin_moyce_rms"), 0.1) << run.summary();
    EXPECT_EQ(run.summary_number("wall_penetrations"), 0.0);
    EXPECT_EQ(run.summary_number("lost_particles"), 0.0);
    const double bottom = run.series().mean("pressure:bottom", 0.0, 0.3);
    EXPECT_GT(bottom, 0.0);
    EXPECT_LT(bottom, 1000 * 9.8 * 0.4);
  }
}

TEST(Sph, OptionsReachTheSolver) {
  Scene scene = parse_scene_text(coarse_sph_dam_break(0.1), "sph.toml",
                                 {"sph.sound_speed=50", "sph.integrator=verlet", "sph.verlet_steps=25",
                                  "sph.density_diffusion=0", "sph.smoothing_ratio=1.2"});
  const auto s = sph_settings(scene, 2.8);
  EXPECT_DOUBLE_EQ(s.sound_speed, 50.0);
  EXPECT_DOUBLE_EQ(s.h, 1.2 * 0.02);
  EXPECT_EQ(s.verlet_steps, 25);
  ParticleSet ps;
  sph::SphSolver solver(s, ps);
  EXPECT_EQ(s.delta, 0.0);
  EXPECT_EQ(s.integrator, sph::Integrator::Verlet);
  // Verlet: one interaction a step; the symplectic scheme's two passes and half-step stages are
  // not built.
  EXPECT_EQ(solver.pipeline().names(), (std::vector<std::string>{"neighbors", "interaction", "verlet"}));
  EXPECT_EQ(s.boundary, sph::Boundary::Dynamic);
  EXPECT_EQ(s.wall_velocity, WallVelocity::Body);
  // The extrapolated boundary adds the "walls" stage before the pass; so does the no-slip wall,
  // with viscosity only (without, the laminar term it serves is not built).
  const auto adami = sph_settings(parse_scene_text(coarse_sph_dam_break(0.1), "sph.toml",
                                                   {"sph.integrator=verlet", "sph.boundary=adami"}), 2.8);
  EXPECT_EQ(adami.boundary, sph::Boundary::Adami);
  EXPECT_EQ(sph::SphSolver(adami, ps).pipeline().names(), (std::vector<std::string>{"neighbors", "walls", "interaction", "verlet"}));
  const auto inviscid = sph_settings(parse_scene_text(coarse_sph_dam_break(0.1), "sph.toml",
                                                      {"sph.integrator=verlet", "sph.wall_velocity=no-slip"}), 2.8);
  EXPECT_EQ(inviscid.wall_velocity, WallVelocity::NoSlip);
  EXPECT_EQ(sph::SphSolver(inviscid, ps).pipeline().names(), (std::vector<std::string>{"neighbors", "interaction", "verlet"}));
  EXPECT_THROW(parse_scene_text(coarse_sph_dam_break(0.1), "sph.toml", {"sph.boundary=mirror"}), InputError);
  // Antuono's diffusion computes the renormalised density gradients before each pass; with
  // delta = 0 there is no diffusion and no such stage.
  const auto antuono = sph_settings(parse_scene_text(coarse_sph_dam_break(0.1), "sph.toml",
                                                     {"sph.integrator=verlet", "sph.density_diffusion_term=antuono"}), 2.8);
  EXPECT_EQ(antuono.diffusion, sph::DiffusionTerm::Antuono);
  EXPECT_EQ(sph::SphSolver(antuono, ps).pipeline().names(),
            (std::vector<std::string>{"neighbors", "density_gradient", "interaction", "verlet"}));
  auto off = antuono;
  off.delta = 0.0;
  EXPECT_EQ(sph::SphSolver(off, ps).pipeline().names(), (std::vector<std::string>{"neighbors", "interaction", "verlet"}));
  // The automatic sound speed: 10 x the expected maximum speed.
  const auto automatic = sph_settings(parse_scene_text(coarse_sph_dam_break(0.1), "sph.toml"), 2.8);
  EXPECT_DOUBLE_EQ(automatic.sound_speed, 28.0);
  // The dummy layers reach the kernel support: 2h = 2.6 l0 -> wall + 2 dummy layers; 3h -> 3.
  EXPECT_DOUBLE_EQ(scene.operator_radius(), 2.4);
  Scene quintic = parse_scene_text(coarse_sph_dam_break(0.1), "sph.toml", {"sph.kernel=quintic-spline"});
  EXPECT_DOUBLE_EQ(quintic.operator_radius(), 3.0 * 1.3);
  EXPECT_GT(build_scene(quintic).particles.count(ParticleKind::Dummy), build_scene(scene).particles.count(ParticleKind::Dummy));
}

TEST(Sph, SummaryHasTheSphTimingAndNoPressureSolver) {
  CaseRun run("sph_summary", coarse_sph_dam_break(0.05));
  ASSERT_EQ(run.code, 0) << run.summary();
  const std::string summary = run.summary();
  EXPECT_NE(summary.find("\"method\": \"sph\""), std::string::npos);
  EXPECT_NE(summary.find("\"kernel\": \"wendland-c2\""), std::string::npos);
  EXPECT_NE(summary.find("\"interaction_s\""), std::string::npos);
  EXPECT_EQ(summary.find("\"pressure_solver\""), std::string::npos);
}

TEST(Sph, ResultsDoNotDependOnTheParticleOrder) {
  // The solver reorders the particles by cell at its first list build and every tenth one after;
  // everything indexed by particle must follow. Two copies of a coarse dam break, one shuffled
  // first, must end in the same state, particle by particle (up to the order of summation).
  const Scene scene = parse_scene_text(coarse_sph_dam_break(0.1), "order.toml");
  auto run = [&](bool shuffle) {
    BuiltScene built = build_scene(scene);
    ParticleSet& ps = built.particles;
    if (shuffle) {
      std::vector<std::uint32_t> order(ps.size());
      for (std::uint32_t i = 0; i < order.size(); ++i) order[i] = i;
      std::mt19937 rng(7);
      std::shuffle(order.begin(), order.end(), rng);
      ps.permute(order);
    }
    sph::SphSolver solver(sph_settings(scene, built.expected_max_speed), ps);
    solver.prepare();
    for (int k = 0; k < 300; ++k) solver.step(1e-4);
    EXPECT_GE(solver.list_builds(), 3);
    std::vector<std::array<double, 3>> by_id(ps.size());
    for (std::size_t i = 0; i < ps.size(); ++i) by_id[ps.id[i]] = {ps.x[i], ps.y[i], ps.rho[i]};
    return by_id;
  };
  const auto a = run(false), b = run(true);
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(a[i][c] - b[i][c]) / (c == 2 ? 1000.0 : 0.02));
  EXPECT_LT(worst, 1e-9);
}

TEST(Sph, NeighborSkinChangesTheRunTimeNotTheResult) {
  // sph.neighbor_skin: a wider skin lists more pairs and rebuilds the list less often; the pairs
  // within the support, and so the state, are the same up to the order of summation.
  auto run = [](const char* skin) {
    const Scene scene = parse_scene_text(coarse_sph_dam_break(0.1), "skin.toml", {std::string("sph.neighbor_skin=") + skin});
    BuiltScene built = build_scene(scene);
    const auto settings = sph_settings(scene, built.expected_max_speed);
    EXPECT_DOUBLE_EQ(settings.skin, std::stod(skin) * settings.support);
    ParticleSet& ps = built.particles;
    sph::SphSolver solver(settings, ps);
    solver.prepare();
    for (int k = 0; k < 300; ++k) solver.step(1e-4);
    std::vector<std::array<double, 3>> by_id(ps.size());
    for (std::size_t i = 0; i < ps.size(); ++i) by_id[ps.id[i]] = {ps.x[i], ps.y[i], ps.rho[i]};
    return std::tuple{by_id, solver.list_builds(), solver.pair_list().pairs()};
  };
  const auto [narrow, narrow_builds, narrow_pairs] = run("0.05");
  const auto [wide, wide_builds, wide_pairs] = run("0.4");
  EXPECT_GT(narrow_builds, 2 * wide_builds);
  EXPECT_GT(wide_pairs, narrow_pairs + narrow_pairs / 4);  // (1.4 / 1.05)^2 = 1.78 x the area
  double worst = 0.0;
  for (std::size_t i = 0; i < narrow.size(); ++i)
    for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(narrow[i][c] - wide[i][c]) / (c == 2 ? 1000.0 : 0.02));
  EXPECT_LT(worst, 1e-9);
  EXPECT_THROW(parse_scene_text(coarse_sph_dam_break(0.1), "skin.toml", {"sph.neighbor_skin=0"}), InputError);
}

TEST(SphPairTerms, EachTermOnItsOwn) {
  // One pair, fluid j below fluid i (dx = r_i - r_j = (0, 0.01)), a kernel gradient factor f < 0
  // as every kernel has; each term of the fused pass evaluated alone.
  sph::Pair p{};
  p.dx = 0.0, p.dy = 0.01, p.dz = 0.0, p.r2 = 1e-4, p.f = -50.0;
  p.inv_r2e = 1.0 / (p.r2 + 1e-7);
  p.rho_i = 1000.0, p.rho_j = 1000.0, p.inv_rho_i = p.inv_rho_j = 1e-3;
  p.fluid_j = true;
  // Continuity: approaching (v_ij . r_ij < 0) compresses both particles.
  p.dvy = -0.1, p.vdotr = p.dvy * p.dy;
  EXPECT_GT((sph::Continuity{0.064}.rate(p)), 0.0);
  // Artificial viscosity: only for approaching pairs, raising the bracket, recording -mu.
  Real bracket = 0.0, mu_max = 0.0;
  sph::ArtificialViscosity{2.0 * 0.01 * 30.0, 0.0104}.add(p, bracket, mu_max);
  EXPECT_GT(bracket, 0.0);
  EXPECT_GT(mu_max, 0.0);
  sph::Pair separating = p;
  separating.dvy = 0.1, separating.vdotr = 0.1 * 0.01;
  bracket = 0.0;
  sph::ArtificialViscosity{2.0 * 0.3, 0.0104}.add(separating, bracket, mu_max);
  EXPECT_EQ(bracket, 0.0);
  // Density diffusion: with j denser by the hydrostatic difference rho0 g.(r_j - r_i) / c0^2
  // (g = -9.8 y, c0 = 30 m/s), Fourtakas's term vanishes; Molteni's does not.
  const Real c0 = 30.0;
  p.rho_j = 1000.0 + 1000.0 * 9.8 * 0.01 / (c0 * c0);
  const sph::DensityDiffusion fourtakas{true, true, 2.0 * 0.1 * 0.0104 * c0 * 0.064, 0.0, 1000.0 * -9.8 / (c0 * c0), 0.0};
  Real rate_i = 0.0, rate_j = 0.0;
  fourtakas.add<true>(p, rate_i, rate_j);
  EXPECT_NEAR(rate_i, 0.0, 1e-12);
  EXPECT_NEAR(rate_j, 0.0, 1e-12);
  sph::DensityDiffusion molteni = fourtakas;
  molteni.fourtakas = false;
  molteni.add<true>(p, rate_i, rate_j);
  EXPECT_GT(rate_i, 0.0);  // i, the lighter one, gains density
  EXPECT_LT(rate_j, 0.0);
  // The 2D form leaves out the z product, which is 0 in 2D: the same rates to the bit.
  sph::Pair oblique = p;
  oblique.dx = 0.004;
  ASSERT_EQ(oblique.dz, 0.0);
  Real rate_i_3d = 0.0, rate_j_3d = 0.0, rate_i_2d = 0.0, rate_j_2d = 0.0;
  sph::DensityDiffusion inclined = fourtakas;
  inclined.hx = 0.3 * inclined.hy;  // gravity with an x part, so the 2D sum keeps two terms
  inclined.add<true>(oblique, rate_i_3d, rate_j_3d);
  inclined.add<false>(oblique, rate_i_2d, rate_j_2d);
  EXPECT_EQ(rate_i_2d, rate_i_3d);
  EXPECT_EQ(rate_j_2d, rate_j_3d);
  EXPECT_NE(rate_i_2d, 0.0);
  // Off, or against a boundary particle: nothing.
  rate_i = rate_j = 0.0;
  sph::DensityDiffusion off = molteni;
  off.on = false;
  off.add<true>(p, rate_i, rate_j);
  sph::Pair wall = p;
  wall.fluid_j = false;
  molteni.add<true>(wall, rate_i, rate_j);
  EXPECT_EQ(rate_i, 0.0);
  EXPECT_EQ(rate_j, 0.0);
  // Laminar viscosity: a shear velocity gives a force along it, opposing it; off gives none.
  // It reads v_i - u'_j, u'_j what j shows it (a no-slip wall's u_w), not v_i - v_j.
  sph::Pair shear = p;
  shear.dvx = 0.0, shear.dvy = 0.0, shear.vdotr = 0.0;
  shear.wdvx = 0.1, shear.wdvy = 0.0, shear.wdvz = 0.0;
  Real fx = 0.0, fy = 0.0, fz = 0.0;
  sph::LaminarViscosity{true, 4.0 * 1e-6 * 0.064}.add(shear, fx, fy, fz);
  EXPECT_LT(fx, 0.0);
  EXPECT_EQ(fy, 0.0);
  Real gx = 0.0, gy = 0.0, gz = 0.0;
  sph::LaminarViscosity{false, 1.0}.add(shear, gx, gy, gz);
  EXPECT_EQ(gx, 0.0);
}

namespace {
// Restores the process-wide pair-loop setting when a test ends.
struct PairLoopIsaGuard {
  sph::PairLoopIsa saved = sph::SphSolver::pair_loop_isa();
  ~PairLoopIsaGuard() { sph::SphSolver::set_pair_loop_isa(saved); }
};

// A coarse 3D column for the pair loop's 3D instance: 6 x 6 x 12 fluid particles in a tank.
std::string coarse_sph_dam_break_3d(double end_time, const std::string& extra_sph = "") {
  std::ostringstream os;
  os << "[simulation]\nmethod = \"sph\"\ndimension = 3\nspacing = 0.02\nend_time = " << end_time
     << "\noutput_interval = 0.1\n[fluid]\nkinematic_viscosity = 0.0\ngravity = [0.0, -9.8, 0.0]\n[sph]\n"
     << extra_sph << "\n[[fluid_region]]\nmin = [0.0, 0.0, 0.0]\nmax = [0.12, 0.24, 0.12]\n"
     << "[[wall]]\nshape = \"tank\"\nmin = [0.0, 0.0, 0.0]\nmax = [0.4, 0.4, 0.12]\n";
  return os.str();
}
}  // namespace

std::string pair_loop_variant_name(const ::testing::TestParamInfo<std::tuple<int, std::vector<std::string>>>& info) {
  static const char* const names[] = {"Verlet2D", "CubicMolteni2D", "AntuonoAdami2D", "NoSlipLaminarHyperbolic2D",
                                      "Verlet3D", "NoSlipLaminarAdami3D"};
  return names[info.index];
}

class SphPairLoop : public ::testing::TestWithParam<std::tuple<int, std::vector<std::string>>> {};

TEST_P(SphPairLoop, TheAvx512LoopGivesTheBaselinesBits) {
  // The interaction pass's pair loop runs as compiled for any x86-64 or, where the processor has
  // AVX-512, as compiled for x86-64-v4; the build never fuses a multiply and an add, so both must
  // leave the same state, to the bit, after 400 steps (their list builds included).
  const auto& [dimension, overrides] = GetParam();
  const PairLoopIsaGuard restore;
  if (!sph::SphSolver::set_pair_loop_isa(sph::PairLoopIsa::X86_64_V4)) GTEST_SKIP() << "no AVX-512 (x86-64-v4) here";
  const std::string text = dimension == 3 ? coarse_sph_dam_break_3d(0.1) : coarse_sph_dam_break(0.1);
  const Scene scene = parse_scene_text(text, "isa.toml", overrides);
  auto run = [&](sph::PairLoopIsa isa) {
    EXPECT_TRUE(sph::SphSolver::set_pair_loop_isa(isa));
    BuiltScene built = build_scene(scene);
    ParticleSet& ps = built.particles;
    sph::SphSolver solver(sph_settings(scene, built.expected_max_speed), ps);
    solver.prepare();
    for (int k = 0; k < 400; ++k) solver.step(1e-4);
    EXPECT_GE(solver.list_builds(), 2);
    std::vector<double> state;
    for (const auto* column : {&ps.x, &ps.y, &ps.z, &ps.vx, &ps.vy, &ps.vz, &ps.rho, &ps.p})
      state.insert(state.end(), column->begin(), column->end());
    return state;
  };
  const auto baseline = run(sph::PairLoopIsa::Baseline);
  const auto v4 = run(sph::PairLoopIsa::X86_64_V4);
  ASSERT_EQ(baseline.size(), v4.size());
  std::size_t differing = 0;
  for (std::size_t i = 0; i < baseline.size(); ++i) differing += std::memcmp(&baseline[i], &v4[i], sizeof(double)) != 0;
  EXPECT_EQ(differing, 0u) << "of " << baseline.size() << " values";
}

INSTANTIATE_TEST_SUITE_P(
    Variants, SphPairLoop,
    ::testing::Values(std::tuple{2, std::vector<std::string>{"sph.integrator=verlet"}},
                      std::tuple{2, std::vector<std::string>{"sph.kernel=cubic-spline", "sph.density_diffusion_term=molteni"}},
                      std::tuple{2, std::vector<std::string>{"sph.density_diffusion_term=antuono", "sph.boundary=adami"}},
                      std::tuple{2, std::vector<std::string>{"fluid.kinematic_viscosity=1e-3", "sph.wall_velocity=no-slip",
                                                             "sph.kernel=hyperbolic"}},
                      std::tuple{3, std::vector<std::string>{"sph.integrator=verlet"}},
                      std::tuple{3, std::vector<std::string>{"fluid.kinematic_viscosity=1e-3", "sph.wall_velocity=no-slip",
                                                             "sph.boundary=adami"}}),
    pair_loop_variant_name);

TEST(SphPairLoop, TheInstructionSetIsNamedAndAMissingOneRefused) {
  const PairLoopIsaGuard restore;
  EXPECT_TRUE(sph::SphSolver::set_pair_loop_isa(sph::PairLoopIsa::Baseline));
  EXPECT_EQ(sph::SphSolver::pair_loop_isa(), sph::PairLoopIsa::Baseline);
  EXPECT_STREQ(sph::pair_loop_isa_name(sph::PairLoopIsa::Baseline), "x86-64 (SSE2)");
  EXPECT_STREQ(sph::pair_loop_isa_name(sph::PairLoopIsa::X86_64_V4), "x86-64-v4 (AVX-512)");
  // Refused where the processor lacks it, and then the setting stays as it was.
  const bool has_v4 = sph::SphSolver::set_pair_loop_isa(sph::PairLoopIsa::X86_64_V4);
  EXPECT_EQ(sph::SphSolver::pair_loop_isa(), has_v4 ? sph::PairLoopIsa::X86_64_V4 : sph::PairLoopIsa::Baseline);
  // The pipeline says which loop the pass runs.
  sph::SphSolver::set_pair_loop_isa(sph::PairLoopIsa::Baseline);
  ParticleSet ps;
  const auto settings = sph_settings(parse_scene_text(coarse_sph_dam_break(0.1), "isa.toml"), 2.8);
  const auto describe = [&] {
    const sph::SphSolver solver(settings, ps);  // named: the loop below reads its pipeline
    for (const auto& stage : solver.pipeline().stages())
      if (stage.name == "interaction") return stage.description;
    return std::string();
  };
  EXPECT_NE(describe().find("pair loop x86-64 (SSE2)"), std::string::npos) << describe();
  if (has_v4) {
    sph::SphSolver::set_pair_loop_isa(sph::PairLoopIsa::X86_64_V4);
    EXPECT_NE(describe().find("pair loop x86-64-v4 (AVX-512)"), std::string::npos) << describe();
  }
}
