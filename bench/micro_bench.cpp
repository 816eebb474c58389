// Micro benchmarks of the hot pieces on the 2D dam-break geometry (l0 = 0.008 m, 2,682 particles).
#include <benchmark/benchmark.h>

#include "model/scene.hpp"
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

// One step from the same state (the collapsing column at t = 0.1 s) every iteration.
static void BM_MpsStep(benchmark::State& state) {
  Scene scene = dam_break_scene();
  scene.mps.preconditioner = state.range(0) == 0 ? PreconditionerChoice::Jacobi : PreconditionerChoice::IncompleteCholesky;
  auto built = build_scene(scene);
  mps::MpsSolver solver(mps_settings(scene), built.particles);
  solver.prepare();
  for (int k = 0; k < 200; ++k) solver.step(5e-4);
  ParticleSet start;
  start.assign_state(built.particles);
  int iterations = 0;
  for (auto _ : state) {
    state.PauseTiming();
    built.particles.assign_state(start);
    solver.particles_changed();
    state.ResumeTiming();
    iterations = solver.step(5e-4).solve.iterations;
  }
  state.counters["cg_iterations"] = iterations;
  const auto& t = solver.pipeline();
  const double steps = static_cast<double>(state.iterations()) + 200.0;
  state.counters["neighbors_ms"] = 1e3 * t.seconds("neighbors") / steps;
  state.counters["solve_ms"] = 1e3 * t.seconds("solve") / steps;
}
BENCHMARK(BM_MpsStep)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);  // 0 Jacobi, 1 incomplete Cholesky



// One SPH interaction pass (density rate + acceleration, each pair once) on the SPH dam break at
// t = 0.1 s, the neighbour list built: the hot path of cases/dam_break_2d_sph.toml.
static void BM_SphInteraction(benchmark::State& state) {
  const Scene scene = load_scene(RINGFLOW_SOURCE_DIR "/cases/dam_break_2d_sph.toml");
  auto built = build_scene(scene);
  sph::SphSolver solver(sph_settings(scene, built.expected_max_speed), built.particles);
  solver.prepare();
  for (int k = 0; k < 1500; ++k) solver.step(7e-5);
  for (auto _ : state) solver.interact();
  const auto& ps = built.particles;
  state.counters["fluid"] = static_cast<double>(ps.count(ParticleKind::Fluid));
}
BENCHMARK(BM_SphInteraction)->Unit(benchmark::kMicrosecond);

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
BENCHMARK_MAIN();
