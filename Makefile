# ringflow: `make run` (install what is missing, build Release, run the default case) and
# `make test` (install, build, run the test suite).
BUILD_DIR ?= build
BUILD_TYPE ?= Release
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
CASE ?= cases/dam_break_2d.toml
CASE_NAME = $(basename $(notdir $(CASE)))
OUT ?= out/$(CASE_NAME)
CMAKE_FLAGS ?=

.PHONY: all deps configure build run test bench study-mps study-sph study-bodies study-pump clean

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

bench: build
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
	rm -rf $(BUILD_DIR) $(BUILD_DIR).configure.log
