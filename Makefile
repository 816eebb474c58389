# ringflow: `make run` (install what is missing, build Release, run the default case) and
# `make test` (install, build, run the test suite).
BUILD_DIR ?= build
BUILD_TYPE ?= Release
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
CASE ?= cases/dam_break_2d.toml
CASE_NAME = $(basename $(notdir $(CASE)))
OUT ?= out/$(CASE_NAME)
CMAKE_FLAGS ?=

.PHONY: all deps configure build run test bench study-mps study-sph study-bodies study-pump clean \
        test-sanitize test-sanitize-quick fuzz stress bench-accuracy bench-scaling bench-amg

all: build

deps:
	@scripts/install-deps.sh

configure: deps
	@cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) $(CMAKE_FLAGS) > $(BUILD_DIR).configure.log 2>&1 \
	  || { cat $(BUILD_DIR).configure.log; exit 1; }

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

run: build
	@$(BUILD_DIR)/ringflow run $(CASE) --out $(OUT); status=$$?; \
	  /usr/bin/python3 scripts/report.py $(OUT) || true; exit $$status

test: build
	@cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

# Run time against error (docs/benchmarks.md): the 2D dam break at four spacings for three
# methods, resumable, the page regenerated from the stored runs in bench/results/accuracy/.
bench-accuracy: build
	@/usr/bin/python3 scripts/bench_accuracy.py

# Time per step against particle count (2D and 3D, over a decade) and threads (1 and 2), with the
# memory per particle (docs/benchmarks.md); resumable, REPEAT rounds.
REPEAT ?= 3
bench-scaling: build
	@/usr/bin/python3 scripts/bench_scaling.py --repeat $(REPEAT)

# hypre's BoomerAMG against the PCG on the 3D dam break's and the 3D pump's pressure systems
# (docs/benchmarks.md): an optional build in build-amg/ (Debian's hypre brings MPI), one rank
# (PCG at 1 and 2 threads, AMG on 1 rank), then two ranks; bench/results/amg.csv.
AMG_DIR ?= build-amg
MPIRUN_ENV = OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
bench-amg:
	@scripts/install-deps.sh --hypre
	@cmake -S . -B $(AMG_DIR) -DCMAKE_BUILD_TYPE=Release -DRINGFLOW_HYPRE=ON -DRINGFLOW_BUILD_TESTS=OFF \
	  > $(AMG_DIR).configure.log 2>&1 || { cat $(AMG_DIR).configure.log; exit 1; }
	@cmake --build $(AMG_DIR) -j $(JOBS) --target ringflow_amg_bench
	@mkdir -p bench/results
	@echo 'system,particles,unknowns,nonzeros,solver,cores,iterations,residual,copy_ms,setup_ms,solve_ms,total_ms' > bench/results/amg.csv
	@$(AMG_DIR)/bench/ringflow_amg_bench --csv bench/results/amg.csv
	@$(MPIRUN_ENV) mpirun -n 2 --bind-to none $(AMG_DIR)/bench/ringflow_amg_bench --csv bench/results/amg.csv

# The stress tests at full size (tests/test_stress.cpp; their quick set runs in make test).
stress: build
	@cd $(BUILD_DIR) && RINGFLOW_STRESS=full ./tests/ringflow_stress_tests

# The test suite under AddressSanitizer and UndefinedBehaviorSanitizer (GCC), in build-sanitize/.
SANITIZE_DIR ?= build-sanitize
SANITIZE_FLAGS = -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRINGFLOW_SANITIZE=address,undefined -DRINGFLOW_BUILD_BENCH=OFF
# Leaks are reported too; the suppressions cover what the Debian libraries keep until exit.
SANITIZE_ENV = ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
               LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp
test-sanitize: deps
	@cmake -S . -B $(SANITIZE_DIR) $(SANITIZE_FLAGS) > $(SANITIZE_DIR).configure.log 2>&1 || { cat $(SANITIZE_DIR).configure.log; exit 1; }
	@cmake --build $(SANITIZE_DIR) -j $(JOBS)
	@cd $(SANITIZE_DIR) && $(SANITIZE_ENV) ctest --output-on-failure -j $(JOBS)

# CI's short sanitized subset: the core test binary's parsers, operators, solvers, output and
# checkpoint tests (no geometry or rigid-body libraries to build).
SANITIZE_QUICK = NeighborSearch*:MpsOperators*:Kernels*:Pcg*:CoarseSpace*:Scene*:Output*:Particles*:Health*:Probes*:WaterRing*:Fuzz*:Sph*:Pump*
test-sanitize-quick: deps
	@cmake -S . -B $(SANITIZE_DIR) $(SANITIZE_FLAGS) > $(SANITIZE_DIR).configure.log 2>&1 || { cat $(SANITIZE_DIR).configure.log; exit 1; }
	@cmake --build $(SANITIZE_DIR) -j $(JOBS) --target ringflow_tests
	@cd $(SANITIZE_DIR) && $(SANITIZE_ENV) OMP_WAIT_POLICY=passive ./tests/ringflow_tests --gtest_filter='$(SANITIZE_QUICK)' --gtest_brief=1

# libFuzzer (clang): the scene parser, the --set parser and the mesh loader, FUZZ_SECONDS each.
FUZZ_DIR ?= build-fuzz
FUZZ_SECONDS ?= 60
fuzz:
	@scripts/install-deps.sh --fuzz
	@cmake -S . -B $(FUZZ_DIR) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
	  -DRINGFLOW_FUZZ=ON -DRINGFLOW_BUILD_TESTS=OFF -DRINGFLOW_BUILD_BENCH=OFF > $(FUZZ_DIR).configure.log 2>&1 \
	  || { cat $(FUZZ_DIR).configure.log; exit 1; }
	@cmake --build $(FUZZ_DIR) -j $(JOBS) --target fuzz_scene fuzz_override fuzz_mesh
	@scripts/run_fuzzers.sh $(FUZZ_DIR) $(FUZZ_SECONDS)

# The micro benchmarks (bench/micro_bench.cpp) into bench/results/micro.json (with the machine,
# the date and the commit), then the dam break's wall time (bench/run_dam_break.sh).
bench: build
	@mkdir -p bench/results
	@$(BUILD_DIR)/bench/ringflow_bench --benchmark_out=bench/results/micro.json --benchmark_out_format=json \
	  --benchmark_context=commit=$$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
	@bench/run_dam_break.sh

study-mps: build
	@/usr/bin/python3 scripts/study_mps.py && /usr/bin/python3 scripts/study_mps_column.py

study-sph: build
	@/usr/bin/python3 scripts/study_sph.py

study-bodies: build
	@/usr/bin/python3 scripts/study_bodies.py

study-pump: build
	@/usr/bin/python3 scripts/study_pump.py

clean:
	rm -rf $(BUILD_DIR) $(BUILD_DIR).configure.log $(SANITIZE_DIR) $(SANITIZE_DIR).configure.log $(FUZZ_DIR) $(FUZZ_DIR).configure.log
