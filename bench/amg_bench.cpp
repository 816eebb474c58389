// hypre's BoomerAMG against ringflow's PCG (Jacobi, IC(0), two-level) on MPS pressure systems (issue 15,
// item 3; `make bench-amg`, docs/benchmarks.md). An optional target: the core never links hypre
// (Debian builds it with MPI and without OpenMP, so its parallelism is MPI ranks).
//
// The systems are the ones the solver assembled in a step of the 3D dam break (l0 = 8 mm, after
// 40 steps: the column collapsing) and of the 3D pump (cases/liquid_ring_pump_3d_coarse.toml,
// after 3 steps). Each solver starts from x = 0 and stops at the case's relative residual
// |b - A x| / |b| <= 1e-5; the residual is checked with ringflow's own product afterwards. The
// MPS matrix changes every step, so hypre pays, per step, the copy into its IJ matrix, the AMG
// setup and the solve: all three are timed. Run on one rank, it times PCG at 1 and 2 threads and
// hypre on 1 rank; under `mpirun -n 2`, hypre on 2 ranks (one thread each). Medians of 5 solves.
//
// Usage: ringflow_amg_bench [--systems dam,pump] [--csv FILE]   (rank 0 appends to FILE)
#include <HYPRE.h>
#include <HYPRE_parcsr_ls.h>
#include <mpi.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "geometry/body_guard.hpp"
#include "geometry/pump.hpp"
#include "geometry/scene_meshes.hpp"
#include "model/scene.hpp"
#include "mps/mps_solver.hpp"
#include "rigid/rigid_world.hpp"
#include "sim/scene_builder.hpp"
#include "sim/simulation.hpp"
#include "sim/solver_settings.hpp"

using namespace ringflow;

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return 1e3 * std::chrono::duration<double>(Clock::now() - t0).count(); }

struct System {
  std::string name;
  std::size_t particles = 0;
  mps::CsrMatrix a;
  std::vector<Real> b;
  mps::CoarseSpace coarse;  // the two-level preconditioner's aggregates of the rows
};

// Both cases run the default preconditioner, two-level, so the solver built their aggregates.
mps::CoarseSpace coarse_space_of(const mps::CoarseSpace* c) {
  if (c == nullptr) {
    std::fprintf(stderr, "amg_bench: the case does not use the two-level preconditioner: no aggregates\n");
    std::exit(1);
  }
  return *c;
}

System dam_break_3d() {
  const Scene scene = load_scene(RINGFLOW_SOURCE_DIR "/cases/dam_break_3d.toml");
  auto built = build_scene(scene);
  mps::MpsSolver solver(mps_settings(scene), built.particles);
  solver.prepare();
  for (int k = 0; k < 40; ++k) solver.step(1e-3);  // the case's dt_max, its step at this stage
  return {"3D dam break, l0 = 8 mm, t = 0.04 s", built.particles.size(), solver.pressure_matrix(), solver.pressure_rhs(),
          coarse_space_of(solver.pressure_coarse_space())};
}

System pump_3d() {
  Modules modules{geometry::scene_mesh_builder(), make_rigid_world,
                  [](const Scene& s) { return geometry::make_penetration_guard(s); },
                  [](const Scene& s) { geometry::ensure_pump_meshes(s.pump->design, s.pump->mesh_dir); }};
  Simulation sim(load_scene(RINGFLOW_SOURCE_DIR "/cases/liquid_ring_pump_3d_coarse.toml"), modules);
  sim.prepare();
  for (int k = 0; k < 3; ++k) sim.step();
  return {"3D pump, l0 = 1.5 mm, step 3", sim.particles().size(), *sim.method().pressure_matrix(),
          *sim.method().pressure_rhs(), coarse_space_of(sim.method().pressure_coarse_space())};
}

// Columns in increasing order within each row: the IC(0) factor needs it (the assembly sorts only
// when the scene's preconditioner is IC(0); both cases here use two-level).
void sort_rows(mps::CsrMatrix& a) {
  std::vector<std::pair<std::int32_t, Real>> row;
  for (std::size_t i = 0; i < a.rows; ++i) {
    row.clear();
    for (auto k = a.row_ptr[i]; k < a.row_ptr[i + 1]; ++k) row.emplace_back(a.col[k], a.val[k]);
    std::sort(row.begin(), row.end());
    for (std::size_t k = 0; k < row.size(); ++k) {
      a.col[a.row_ptr[i] + static_cast<std::int32_t>(k)] = row[k].first;
      a.val[a.row_ptr[i] + static_cast<std::int32_t>(k)] = row[k].second;
    }
  }
}

Real relative_residual(const mps::CsrMatrix& a, const std::vector<Real>& b, const std::vector<Real>& x) {
  std::vector<Real> ax(a.rows);
  a.multiply(x.data(), ax.data());
  Real rr = 0.0, bb = 0.0;
  for (std::size_t i = 0; i < a.rows; ++i) {
    rr += (b[i] - ax[i]) * (b[i] - ax[i]);
    bb += b[i] * b[i];
  }
  return std::sqrt(rr / bb);
}

struct Timing {
  std::string solver;
  int cores = 1;
  int iterations = 0;
  Real residual = 0.0;
  double copy_ms = 0.0, setup_ms = 0.0, solve_ms = 0.0;
  double total() const { return copy_ms + setup_ms + solve_ms; }
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

constexpr int kRepetitions = 5;
constexpr Real kTolerance = 1e-5;

Timing time_pcg(const System& s, mps::Preconditioner pc, int threads) {
  omp_set_num_threads(threads);
  mps::PcgSolver pcg;
  pcg.preconditioner = pc;
  pcg.tolerance = kTolerance;
  std::vector<double> solve;
  Timing t;
  t.solver = pc == mps::Preconditioner::Jacobi ? "PCG, Jacobi" : pc == mps::Preconditioner::IncompleteCholesky ? "PCG, IC(0)" : "PCG, two-level";
  t.cores = threads;
  std::vector<Real> x;
  for (int r = 0; r < kRepetitions; ++r) {
    x.assign(s.a.rows, 0.0);
    const auto t0 = Clock::now();
    const mps::SolveStats stats = pcg.solve(s.a, s.b, x, &s.coarse);
    solve.push_back(ms_since(t0));
    t.iterations = stats.iterations;
  }
  t.solve_ms = median(solve);  // the factorisations of IC(0) and of the coarse matrix are inside solve()
  t.residual = relative_residual(s.a, s.b, x);
  return t;
}

// BoomerAMG's settings: HMIS coarsening, extended+i interpolation truncated to 2 entries, strong
// threshold 0.8, aggressive coarsening on the first level: the cheapest setup of those tried on
// the 3D dam break (docs/benchmarks.md; the MPS matrix has about 107 entries a row, which makes a
// classical setup costly). Each can be changed through the environment (AMG_COARSEN, AMG_INTERP,
// AMG_PMAX, AMG_STRONG, AMG_AGG) to try others.
struct AmgOptions {
  int coarsen = 10, interp = 6, p_max = 2, aggressive = 1;
  double strong = 0.8;
};
const AmgOptions& amg_options() {
  static const AmgOptions o = [] {
    AmgOptions a;
    auto get = [](const char* name, auto fallback) {
      const char* v = std::getenv(name);
      return v ? static_cast<decltype(fallback)>(std::atof(v)) : fallback;
    };
    a.coarsen = get("AMG_COARSEN", a.coarsen);
    a.interp = get("AMG_INTERP", a.interp);
    a.p_max = get("AMG_PMAX", a.p_max);
    a.aggressive = get("AMG_AGG", a.aggressive);
    a.strong = get("AMG_STRONG", a.strong);
    return a;
  }();
  return o;
}

Timing time_boomeramg(const System& s, int rank, int ranks) {
  const auto rows = static_cast<HYPRE_BigInt>(s.a.rows);
  const HYPRE_BigInt lower = rows * rank / ranks, upper = rows * (rank + 1) / ranks - 1;
  std::vector<double> copy, setup, solve;
  Timing t;
  t.solver = "BoomerAMG-PCG (hypre)";
  t.cores = ranks;
  std::vector<Real> x(s.a.rows, 0.0);
  for (int r = 0; r < kRepetitions; ++r) {
    MPI_Barrier(MPI_COMM_WORLD);
    auto t0 = Clock::now();
    HYPRE_IJMatrix ij;
    HYPRE_IJMatrixCreate(MPI_COMM_WORLD, lower, upper, lower, upper, &ij);
    HYPRE_IJMatrixSetObjectType(ij, HYPRE_PARCSR);
    std::vector<HYPRE_Int> sizes;
    for (HYPRE_BigInt i = lower; i <= upper; ++i) sizes.push_back(s.a.row_ptr[i + 1] - s.a.row_ptr[i]);
    HYPRE_IJMatrixSetRowSizes(ij, sizes.data());
    HYPRE_IJMatrixInitialize(ij);
    std::vector<HYPRE_BigInt> cols;
    for (HYPRE_BigInt i = lower; i <= upper; ++i) {
      const HYPRE_Int count = s.a.row_ptr[i + 1] - s.a.row_ptr[i];
      cols.assign(s.a.col.begin() + s.a.row_ptr[i], s.a.col.begin() + s.a.row_ptr[i + 1]);
      HYPRE_BigInt row = i;
      HYPRE_IJMatrixSetValues(ij, 1, const_cast<HYPRE_Int*>(&count), &row, cols.data(), s.a.val.data() + s.a.row_ptr[i]);
    }
    HYPRE_IJMatrixAssemble(ij);
    HYPRE_ParCSRMatrix parcsr;
    HYPRE_IJMatrixGetObject(ij, reinterpret_cast<void**>(&parcsr));
    HYPRE_IJVector bv, xv;
    std::vector<HYPRE_BigInt> index;
    for (HYPRE_BigInt i = lower; i <= upper; ++i) index.push_back(i);
    std::vector<Real> zero(index.size(), 0.0);
    for (HYPRE_IJVector* v : {&bv, &xv}) {
      HYPRE_IJVectorCreate(MPI_COMM_WORLD, lower, upper, v);
      HYPRE_IJVectorSetObjectType(*v, HYPRE_PARCSR);
      HYPRE_IJVectorInitialize(*v);
    }
    HYPRE_IJVectorSetValues(bv, static_cast<HYPRE_Int>(index.size()), index.data(), s.b.data() + lower);
    HYPRE_IJVectorSetValues(xv, static_cast<HYPRE_Int>(index.size()), index.data(), zero.data());
    HYPRE_IJVectorAssemble(bv);
    HYPRE_IJVectorAssemble(xv);
    HYPRE_ParVector bp, xp;
    HYPRE_IJVectorGetObject(bv, reinterpret_cast<void**>(&bp));
    HYPRE_IJVectorGetObject(xv, reinterpret_cast<void**>(&xp));
    copy.push_back(ms_since(t0));

    t0 = Clock::now();
    HYPRE_Solver amg, pcg;
    HYPRE_BoomerAMGCreate(&amg);
    HYPRE_BoomerAMGSetCoarsenType(amg, amg_options().coarsen);
    HYPRE_BoomerAMGSetInterpType(amg, amg_options().interp);
    HYPRE_BoomerAMGSetPMaxElmts(amg, amg_options().p_max);
    HYPRE_BoomerAMGSetStrongThreshold(amg, amg_options().strong);
    HYPRE_BoomerAMGSetAggNumLevels(amg, amg_options().aggressive);
    HYPRE_BoomerAMGSetRelaxType(amg, 6);         // symmetric hybrid Gauss-Seidel (SPD for PCG)
    HYPRE_BoomerAMGSetNumSweeps(amg, 1);
    HYPRE_BoomerAMGSetMaxIter(amg, 1);           // one V-cycle per PCG iteration
    HYPRE_BoomerAMGSetTol(amg, 0.0);
    HYPRE_BoomerAMGSetPrintLevel(amg, 0);
    HYPRE_ParCSRPCGCreate(MPI_COMM_WORLD, &pcg);
    HYPRE_PCGSetTol(pcg, kTolerance);
    HYPRE_PCGSetTwoNorm(pcg, 1);
    HYPRE_PCGSetMaxIter(pcg, 2000);
    HYPRE_PCGSetPrecond(pcg, reinterpret_cast<HYPRE_PtrToSolverFcn>(HYPRE_BoomerAMGSolve),
                        reinterpret_cast<HYPRE_PtrToSolverFcn>(HYPRE_BoomerAMGSetup), amg);
    HYPRE_ParCSRPCGSetup(pcg, parcsr, bp, xp);
    setup.push_back(ms_since(t0));
    t0 = Clock::now();
    HYPRE_ParCSRPCGSolve(pcg, parcsr, bp, xp);
    solve.push_back(ms_since(t0));
    HYPRE_Int iterations = 0;
    HYPRE_PCGGetNumIterations(pcg, &iterations);
    t.iterations = static_cast<int>(iterations);
    std::vector<Real> mine(index.size());
    HYPRE_IJVectorGetValues(xv, static_cast<HYPRE_Int>(index.size()), index.data(), mine.data());
    std::vector<int> counts(static_cast<std::size_t>(ranks)), starts(static_cast<std::size_t>(ranks));
    for (int k = 0; k < ranks; ++k) {
      starts[static_cast<std::size_t>(k)] = static_cast<int>(rows * k / ranks);
      counts[static_cast<std::size_t>(k)] = static_cast<int>(rows * (k + 1) / ranks) - starts[static_cast<std::size_t>(k)];
    }
    MPI_Allgatherv(mine.data(), static_cast<int>(mine.size()), MPI_DOUBLE, x.data(), counts.data(), starts.data(),
                   MPI_DOUBLE, MPI_COMM_WORLD);
    HYPRE_ParCSRPCGDestroy(pcg);
    HYPRE_BoomerAMGDestroy(amg);
    HYPRE_IJVectorDestroy(bv);
    HYPRE_IJVectorDestroy(xv);
    HYPRE_IJMatrixDestroy(ij);
  }
  t.copy_ms = median(copy);
  t.setup_ms = median(setup);
  t.solve_ms = median(solve);
  t.residual = relative_residual(s.a, s.b, x);
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  HYPRE_Init();
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  std::string systems = "dam,pump", csv;
  for (int k = 1; k + 1 < argc; ++k) {
    if (std::string(argv[k]) == "--systems") systems = argv[k + 1];
    if (std::string(argv[k]) == "--csv") csv = argv[k + 1];
  }
  const int cores = omp_get_num_procs();
  for (const std::string which : {"dam", "pump"}) {
    if (systems.find(which) == std::string::npos) continue;
    omp_set_num_threads(ranks == 1 ? cores : 1);  // building the state
    System s = which == "dam" ? dam_break_3d() : pump_3d();
    sort_rows(s.a);
    std::vector<Timing> timings;
    if (ranks == 1) {
      for (const int threads : {1, 2})
        for (const auto pc : {mps::Preconditioner::Jacobi, mps::Preconditioner::IncompleteCholesky, mps::Preconditioner::TwoLevel})
          if (threads <= cores) timings.push_back(time_pcg(s, pc, threads));
    }
    omp_set_num_threads(1);
    timings.push_back(time_boomeramg(s, rank, ranks));
    if (rank != 0) continue;
    const AmgOptions& o = amg_options();
    std::printf("%s: %zu particles, %zu unknowns, %zu nonzeros; BoomerAMG: coarsen %d, interp %d, Pmax %d, strong %g, "
                "aggressive levels %d\n", s.name.c_str(), s.particles, s.a.rows, s.a.val.size(), o.coarsen, o.interp, o.p_max,
                o.strong, o.aggressive);
    std::printf("  %-24s %5s %6s %10s %9s %9s %9s %9s\n", "solver", "cores", "iter", "residual", "copy ms", "setup ms",
                "solve ms", "total ms");
    for (const Timing& t : timings)
      std::printf("  %-24s %5d %6d %10.2e %9.2f %9.2f %9.2f %9.2f\n", t.solver.c_str(), t.cores, t.iterations, t.residual,
                  t.copy_ms, t.setup_ms, t.solve_ms, t.total());
    std::fflush(stdout);
    if (!csv.empty()) {
      std::ofstream out(csv, std::ios::app);
      for (const Timing& t : timings)
        out << '"' << s.name << "\"," << s.particles << ',' << s.a.rows << ',' << s.a.val.size() << ",\"" << t.solver << "\","
            << t.cores << ',' << t.iterations << ',' << t.residual << ',' << t.copy_ms << ',' << t.setup_ms << ','
            << t.solve_ms << ',' << t.total() << '\n';
    }
  }
  HYPRE_Finalize();
  MPI_Finalize();
  return 0;
}
