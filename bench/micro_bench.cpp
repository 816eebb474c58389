// Micro benchmarks of the hot pieces (make bench writes bench/results/micro.json with the machine
// and the commit): the neighbour search on the 2D dam break (l0 = 0.008 m, 2,682 particles) and
// the 3D one (203,160), the kernels, one MPS step with its assembly and solve, the SPH interaction
// pass, one step of the 2D pump (its body placement and penetration guard) and one output frame.
#include <benchmark/benchmark.h>

#include <chrono>
#include <filesystem>

#include <omp.h>
#include <random>

#include "geometry/body_guard.hpp"
#include "geometry/pump.hpp"
#include "geometry/scene_meshes.hpp"
#include "io/hdf5_writer.hpp"
#include "kernels/registry.hpp"
#include "kernels/sph_kernels.hpp"
#include "model/scene.hpp"
#include "rigid/rigid_world.hpp"
#include "sim/simulation.hpp"
#include "mps/mps_solver.hpp"
#include "sim/scene_builder.hpp"
#include "sim/solver_settings.hpp"
#include "sph/sph_solver.hpp"

using namespace ringflow;

namespace {
Scene dam_break_scene() {
  return load_scene(RINGFLOW_SOURCE_DIR "/cases/dam_break_2d.toml");
}
}  // namespace

static void BM_NeighborList(benchmark::State& state) {
  auto built = build_scene(dam_break_scene());
  auto& ps = built.particles;
  CellList cells;
  NeighborList nl;
  for (auto _ : state) {
    cells.build(ps.x.data(), ps.y.data(), ps.z.data(), ps.size(), 3.2 * 0.008, 2);
    cells.neighbor_list(ps.x.data(), ps.y.data(), ps.z.data(), 3.2 * 0.008, nl);
    benchmark::DoNotOptimize(nl.indices.data());
  }
  state.counters["pairs"] = static_cast<double>(nl.pairs());
}
BENCHMARK(BM_NeighborList);

// Brings the solver to the collapsing column at t = 0.1 s (200 steps of 5e-4 s), then times one
// step from that same state per iteration; the last step's report.
static mps::StepReport time_steps_from_collapse(benchmark::State& state, mps::MpsSolver& solver, ParticleSet& particles) {
  solver.prepare();
  for (int k = 0; k < 200; ++k) solver.step(5e-4);
  ParticleSet start;
  start.assign_state(particles);
  mps::StepReport report;
  for (auto _ : state) {
    state.PauseTiming();
    particles.assign_state(start);
    solver.particles_changed();
    state.ResumeTiming();
    report = solver.step(5e-4);
  }
  return report;
}

// One MPS step of the 2D dam break, Jacobi (arg 0), IC(0) (arg 1) or two-level (arg 2, the
// default), with its stages' times.
static void BM_MpsStep(benchmark::State& state) {
  Scene scene = dam_break_scene();
  scene.mps.preconditioner = state.range(0) == 0   ? PreconditionerChoice::Jacobi
                             : state.range(0) == 1 ? PreconditionerChoice::IncompleteCholesky
                                                   : PreconditionerChoice::TwoLevel;
  auto built = build_scene(scene);
  mps::MpsSolver solver(mps_settings(scene), built.particles);
  const mps::StepReport report = time_steps_from_collapse(state, solver, built.particles);
  state.counters["cg_iterations"] = report.solve.iterations;
  // The pressure system's rows against the fluid and wall particles: walls and dummies far from
  // the water and the free surface are not unknowns.
  state.counters["unknowns"] = static_cast<double>(report.unknowns);
  state.counters["fluid_and_wall"] = static_cast<double>(built.particles.size() - built.particles.count(ParticleKind::Dummy));
  const auto& t = solver.pipeline();
  const double steps = static_cast<double>(state.iterations()) + 200.0;
  state.counters["neighbors_ms"] = 1e3 * t.seconds("neighbors") / steps;
  state.counters["assembly_ms"] = 1e3 * t.seconds("assembly") / steps;
  state.counters["solve_ms"] = 1e3 * t.seconds("solve") / steps;
}
BENCHMARK(BM_MpsStep)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);  // 0 Jacobi, 1 IC(0), 2 two-level

// What a scene without viscosity saves: the same step (Jacobi) with the case's nu = 1e-6 m^2/s
// (arg 0: the viscous pass and its stage run) and with nu = 0 (arg 1: no viscous stage at all).
static void BM_MpsStepViscosity(benchmark::State& state) {
  Scene scene = dam_break_scene();
  if (state.range(0) == 1) scene.fluid.kinematic_viscosity = 0.0;
  auto built = build_scene(scene);
  mps::MpsSolver solver(mps_settings(scene), built.particles);
  time_steps_from_collapse(state, solver, built.particles);
  const double steps = static_cast<double>(state.iterations()) + 200.0;
  state.counters["viscosity_ms"] = 1e3 * solver.pipeline().seconds("viscosity") / steps;
  state.counters["stages"] = static_cast<double>(solver.pipeline().size());
}
BENCHMARK(BM_MpsStepViscosity)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);



// One SPH interaction pass (density rate + acceleration, each pair once) on the SPH dam break at
// t = 0.1 s, the neighbour list built: the hot path of cases/dam_break_2d_sph.toml.
// Arg 0: the pair loop for any x86-64 (SSE2); 1: the AVX-512 (x86-64-v4) one, skipped where the
// processor lacks it. The run time picks 1 where it can (sph::SphSolver::pair_loop_isa).
static void BM_SphInteraction(benchmark::State& state) {
  const sph::PairLoopIsa chosen = sph::SphSolver::pair_loop_isa();
  const auto isa = state.range(0) ? sph::PairLoopIsa::X86_64_V4 : sph::PairLoopIsa::Baseline;
  if (!sph::SphSolver::set_pair_loop_isa(isa)) {
    state.SkipWithError("no AVX-512 (x86-64-v4) on this processor");
    return;
  }
  state.SetLabel(sph::pair_loop_isa_name(isa));
  const Scene scene = load_scene(RINGFLOW_SOURCE_DIR "/cases/dam_break_2d_sph.toml");
  auto built = build_scene(scene);
  sph::SphSolver solver(sph_settings(scene, built.expected_max_speed), built.particles);
  solver.prepare();
  for (int k = 0; k < 1500; ++k) solver.step(7e-5);
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) solver.interact();
  const double seconds_per_pass = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() /
                                  static_cast<double>(state.iterations());
  const auto& ps = built.particles;
  state.counters["fluid"] = static_cast<double>(ps.count(ParticleKind::Fluid));
  // The pairs the pass visits (each once: both particles get their share) and those within the
  // kernel's support (the rest are the Verlet skin's). An interaction is one particle-neighbour
  // term, so a pair within the support is two (the count of a code that visits each pair from both
  // ends, as issue 15 counts it); ns_per_interaction is per interaction and per core (the time of
  // interact(), its pressure update and list check included, x the threads).
  const NeighborList& nl = solver.pair_list();
  const Real support2 = solver.settings().support * solver.settings().support;
  std::size_t inside = 0;
  for (std::size_t i = 0; i < ps.size(); ++i)
    for (std::uint32_t s = nl.offsets[i]; s < nl.offsets[i + 1]; ++s) {
      const std::uint32_t j = nl.indices[s];
      const Real dx = ps.x[i] - ps.x[j], dy = ps.y[i] - ps.y[j], dz = ps.z[i] - ps.z[j];
      inside += dx * dx + dy * dy + dz * dz < support2;
    }
  state.counters["listed_pairs"] = static_cast<double>(nl.pairs());
  state.counters["pairs_in_support"] = static_cast<double>(inside);
  state.counters["interactions"] = 2.0 * static_cast<double>(inside);
  state.counters["threads"] = omp_get_max_threads();
  state.counters["ns_per_interaction"] = 1e9 * seconds_per_pass * omp_get_max_threads() / (2.0 * static_cast<double>(inside));
  sph::SphSolver::set_pair_loop_isa(chosen);
}
BENCHMARK(BM_SphInteraction)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

static void BM_CellBuild(benchmark::State& state) {
  auto built = build_scene(dam_break_scene());
  auto& ps = built.particles;
  CellList cells;
  for (auto _ : state) cells.build(ps.x.data(), ps.y.data(), ps.z.data(), ps.size(), 3.2 * 0.008, 2);
}
BENCHMARK(BM_CellBuild);

static void BM_NeighborListMasked(benchmark::State& state) {
  auto built = build_scene(dam_break_scene());
  auto& ps = built.particles;
  CellList cells;
  NeighborList nl;
  std::vector<std::uint8_t> query(ps.size());
  for (std::size_t i = 0; i < ps.size(); ++i) query[i] = !is_dummy(ps.kind[i]);
  cells.build(ps.x.data(), ps.y.data(), ps.z.data(), ps.size(), 3.2 * 0.008, 2);
  for (auto _ : state) {
    // 0: plain list; 1: list with the near part (2.2 l0) first, as the MPS step builds it
    cells.neighbor_list(ps.x.data(), ps.y.data(), ps.z.data(), 3.2 * 0.008, query.data(), nl,
                        state.range(0) ? 2.2 * 0.008 : 0.0);
  }
}
BENCHMARK(BM_NeighborListMasked)->Arg(0)->Arg(1);


static void BM_NeighborListEvolved(benchmark::State& state) {
  const Scene scene = dam_break_scene();
  auto built = build_scene(scene);
  mps::MpsSolver solver(mps_settings(scene), built.particles);
  solver.prepare();
  for (int k = 0; k < 200; ++k) solver.step(5e-4);
  auto& ps = built.particles;
  CellList cells;
  NeighborList nl;
  std::vector<std::uint8_t> query(ps.size());
  for (std::size_t i = 0; i < ps.size(); ++i) query[i] = !is_dummy(ps.kind[i]);
  for (auto _ : state) {
    cells.build(ps.x.data(), ps.y.data(), ps.z.data(), ps.size(), 3.2 * 0.008, 2);
    cells.neighbor_list(ps.x.data(), ps.y.data(), ps.z.data(), 3.2 * 0.008, query.data(), nl, 2.2 * 0.008);
  }
  state.counters["pairs"] = static_cast<double>(nl.pairs());
}
BENCHMARK(BM_NeighborListEvolved);

// The 3D dam break (cases/dam_break_3d.toml, 203,160 particles): cell bins and the MPS list.
static void BM_NeighborList3D(benchmark::State& state) {
  const Scene scene = load_scene(RINGFLOW_SOURCE_DIR "/cases/dam_break_3d.toml");
  auto built = build_scene(scene);
  auto& ps = built.particles;
  const Real l0 = scene.simulation.spacing;
  CellList cells;
  NeighborList nl;
  std::vector<std::uint8_t> query(ps.size());
  for (std::size_t i = 0; i < ps.size(); ++i) query[i] = !is_dummy(ps.kind[i]);
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    cells.build(ps.x.data(), ps.y.data(), ps.z.data(), ps.size(), 3.2 * l0, 3);
    cells.neighbor_list(ps.x.data(), ps.y.data(), ps.z.data(), 3.2 * l0, query.data(), nl, 2.2 * l0);
  }
  const double seconds_per_build = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() /
                                   static_cast<double>(state.iterations());
  state.counters["particles"] = static_cast<double>(ps.size());
  state.counters["pairs"] = static_cast<double>(nl.pairs());
  // Wall time (the threads together) per listed pair, the cell bins included.
  state.counters["ns_per_pair"] = 1e9 * seconds_per_build / static_cast<double>(nl.pairs());
}
BENCHMARK(BM_NeighborList3D)->Unit(benchmark::kMillisecond);

// Kernel evaluation: 2^16 distances in (0, r_e) per iteration, MPS weights (Arg: the registry's
// index) and the SPH Wendland C2 kernel with its gradient factor (Arg 5).
static void BM_Kernel(benchmark::State& state) {
  std::mt19937 random(1);
  std::uniform_real_distribution<Real> u(0.1, 3.1);
  std::vector<Real> r(1u << 16);
  for (auto& v : r) v = u(random) * 0.008;
  const char* names[] = {"standard", "log", "hyperbolic", "cubic", "kondo"};
  const int which = static_cast<int>(state.range(0));
  Real sum = 0.0;
  if (which < 5) {
    const auto w = kernels::make_mps_weight(names[which], 0.1 * 0.008);
    for (auto _ : state) {
      for (const Real d : r) sum += kernels::evaluate(w, d, 3.1 * 0.008);
      benchmark::DoNotOptimize(sum);
    }
    state.SetLabel(names[which]);
  } else {
    const kernels::SphWendlandC2 k(1.3 * 0.008, 2);
    for (auto _ : state) {
      for (const Real d : r) sum += k.w(d) + k.f(d);
      benchmark::DoNotOptimize(sum);
    }
    state.SetLabel("sph wendland-c2 (W and F)");
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(r.size()));
}
BENCHMARK(BM_Kernel)->DenseRange(0, 5);

// One step of the 2D pump (cases/liquid_ring_pump_2d.toml at t = 0.01 s, 2400 rpm ramping):
// the whole step, and per step the body placement ("bodies") and the penetration guard.
// Arg 1 holds the impeller at rest (omega = 0): a body that does not move is not placed and gets
// no guard, so its step has neither stage (the saving of a resting body).
static void BM_PumpStep(benchmark::State& state) {
  Modules modules{geometry::scene_mesh_builder(), make_rigid_world,
                  [](const Scene& s) { return geometry::make_penetration_guard(s); },
                  [](const Scene& s) { geometry::ensure_pump_meshes(s.pump->design, s.pump->mesh_dir); }};
  Scene scene = load_scene(RINGFLOW_SOURCE_DIR "/cases/liquid_ring_pump_2d.toml", {"simulation.end_time=1.0"});
  if (state.range(0) == 1)
    for (auto& body : scene.bodies) body.motion.omega = 0.0;
  Simulation sim(std::move(scene), modules);
  sim.prepare();
  while (sim.time() < 0.01) sim.step();
  const auto before = sim.stage_seconds();
  const long steps0 = sim.step_count();
  for (auto _ : state) sim.step();
  const auto after = sim.stage_seconds();
  const double steps = static_cast<double>(sim.step_count() - steps0);
  for (std::size_t k = 0; k < after.size(); ++k)
    if (after[k].first == "bodies_s" || after[k].first == "penetration_guard_s")
      state.counters[after[k].first.substr(0, after[k].first.size() - 2) + "_us"] = 1e6 * (after[k].second - before[k].second) / steps;
  state.counters["particles"] = static_cast<double>(sim.particles().size());
}
BENCHMARK(BM_PumpStep)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// What a dam break does not pay: building the pump's rigid-body world (Bullet) and its
// penetration guard (FCL distance objects from the impeller mesh, assimp), once per run.
static void BM_PumpModulesSetup(benchmark::State& state) {
  Scene scene = load_scene(RINGFLOW_SOURCE_DIR "/cases/liquid_ring_pump_2d.toml");
  geometry::ensure_pump_meshes(scene.pump->design, scene.pump->mesh_dir);
  for (auto _ : state) {
    auto world = make_rigid_world(scene);
    auto guard = geometry::make_penetration_guard(scene);
    benchmark::DoNotOptimize(world.get());
    benchmark::DoNotOptimize(guard.get());
  }
}
BENCHMARK(BM_PumpModulesSetup)->Unit(benchmark::kMillisecond);

// One particles.h5 frame of the 2D dam break (2,682 particles) written and flushed.
static void BM_OutputFrame(benchmark::State& state) {
  auto built = build_scene(dam_break_scene());
  const auto dir = std::filesystem::temp_directory_path() / "ringflow_bench_frame";
  std::filesystem::create_directories(dir);
  {
    ParticleWriter writer;
    writer.open(dir, "particles", {"mps", 2, 0.008, "", "bench"});
    long step = 0;
    for (auto _ : state) writer.write_frame(built.particles, 0.0, step++);
    writer.finish();
  }
  state.counters["bytes"] = static_cast<double>(std::filesystem::file_size(dir / "particles.h5")) / static_cast<double>(state.iterations());
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_OutputFrame)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
