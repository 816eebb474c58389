cmake_minimum_required(VERSION 3.22)
project(ringflow VERSION 0.1.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(RINGFLOW_NATIVE "Compile with -march=native" OFF)
option(RINGFLOW_BUILD_TESTS "Build the test suite" ON)
option(RINGFLOW_BUILD_BENCH "Build the micro benchmarks" ON)
# `make bench-amg`: hypre's BoomerAMG against the PCG on the MPS pressure systems (libhypre-dev).
option(RINGFLOW_HYPRE "Build the hypre BoomerAMG benchmark (bench/amg_bench.cpp)" OFF)
# `make test-sanitize`: every target with AddressSanitizer and UndefinedBehaviorSanitizer.
set(RINGFLOW_SANITIZE "" CACHE STRING "Sanitizers for every target, e.g. address,undefined")
# `make fuzz` (clang): the libFuzzer targets of tests/fuzz, every target instrumented for them.
option(RINGFLOW_FUZZ "Build the libFuzzer targets (clang)" OFF)

set(RINGFLOW_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  add_compile_options(-O3)
endif()
# Nothing reads errno after a math call: without it std::sqrt is the one instruction (no branch to
# the library for a negative argument), and loops over it vectorise; the results are the same.
add_compile_options(-fno-math-errno)
# Never a * b + c as one fused multiply-add: the code compiled here gives the baseline's bits in
# any instruction set (-march=native, or the SPH pair loop's x86-64-v4 clone chosen at run time,
# src/sph; the C library's own routines may still differ between processors).
add_compile_options(-ffp-contract=off)
if(RINGFLOW_NATIVE)
  add_compile_options(-march=native)
endif()
if(RINGFLOW_SANITIZE)
  add_compile_options(-fsanitize=${RINGFLOW_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${RINGFLOW_SANITIZE})
endif()
if(RINGFLOW_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "RINGFLOW_FUZZ needs clang (CMAKE_CXX_COMPILER=clang++): libFuzzer is part of clang")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(tomlplusplus REQUIRED)

# The solver core: particles, neighbour search, kernels, MPS, scene and output.
# It must never link Bullet, assimp or FCL (a dam break does not pay for them).
add_library(ringflow_core
  src/core/particles.cpp
  src/neighbor/cell_list.cpp
  src/kernels/registry.cpp
  src/mps/lattice.cpp
  src/mps/operators.cpp
  src/mps/pressure_solver.cpp
  src/mps/mps_solver.cpp
  src/sph/sph_solver.cpp
  src/model/scene.cpp
  src/model/keys.cpp
  src/model/shapes.cpp
  src/model/motions.cpp
  src/model/probes.cpp
  src/model/overrides.cpp
  src/model/pump.cpp
  src/model/water_ring.cpp
  src/io/hdf5_writer.cpp
  src/io/text_output.cpp
  src/io/json_reader.cpp
  src/io/reference_data.cpp
  src/io/checkpoint_file.cpp
  src/sim/scene_builder.cpp
  src/sim/solver_settings.cpp
  src/sim/method.cpp
  src/sim/coupling.cpp
  src/sim/probes.cpp
  src/sim/health.cpp
  src/sim/simulation.cpp
  src/sim/core_share.cpp
  src/sim/observers.cpp
  src/sim/validation.cpp
  src/sim/runner.cpp
)
target_include_directories(ringflow_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/src>
                                                 $<INSTALL_INTERFACE:include/ringflow>)
target_include_directories(ringflow_core SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
target_link_libraries(ringflow_core PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX tomlplusplus::tomlplusplus ${HDF5_C_LIBRARIES})
target_compile_definitions(ringflow_core PUBLIC RINGFLOW_VERSION="${PROJECT_VERSION}" ${HDF5_DEFINITIONS})
target_compile_options(ringflow_core PRIVATE ${RINGFLOW_WARNINGS})

# Geometry (assimp + FCL): mesh import, voxelisation, the pump generator. Only the executable
# and the geometry tests link it.
add_subdirectory(geometry)
# Rigid bodies (Bullet): BodyDynamics for [[body]]. Only the executable and its tests link it.
add_subdirectory(src/rigid)

# `ringflow sweep` (src/sweep): points as child `ringflow run` processes. MPI, when Debian's Open
# MPI is installed, only spreads the points over ranks: the solver never links it.
add_library(ringflow_sweep src/sweep/sweep.cpp src/sweep/run_sweep.cpp)
target_link_libraries(ringflow_sweep PUBLIC ringflow_core)
target_compile_options(ringflow_sweep PRIVATE ${RINGFLOW_WARNINGS})
target_compile_definitions(ringflow_sweep PRIVATE RINGFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
find_package(MPI COMPONENTS CXX QUIET)

add_executable(ringflow src/app/main.cpp)
target_link_libraries(ringflow PRIVATE ringflow_core ringflow_geometry ringflow_rigid ringflow_sweep)
if(MPI_CXX_FOUND)
  target_link_libraries(ringflow PRIVATE MPI::MPI_CXX)
  target_compile_definitions(ringflow PRIVATE RINGFLOW_WITH_MPI)
  message(STATUS "ringflow sweep: MPI ${MPI_CXX_VERSION} (mpirun -n N ringflow sweep ...)")
else()
  message(STATUS "ringflow sweep: no MPI found (libopenmpi-dev); sweeps run locally only")
endif()
target_compile_options(ringflow PRIVATE ${RINGFLOW_WARNINGS})

# The package: `cmake --install build --prefix P` installs the executable, the headers (under
# include/ringflow, as the sources include them), the libraries and ringflowConfig.cmake, so
# that find_package(ringflow) gives ringflow::core, ringflow::geometry and ringflow::rigid
# (examples/ builds against it).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set_target_properties(ringflow_core PROPERTIES EXPORT_NAME core)
set_target_properties(ringflow_geometry PROPERTIES EXPORT_NAME geometry)
set_target_properties(ringflow_rigid PROPERTIES EXPORT_NAME rigid)
install(TARGETS ringflow_core ringflow_geometry ringflow_rigid EXPORT ringflowTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS ringflow RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES scripts/plot_sweep.py DESTINATION ${CMAKE_INSTALL_DATADIR}/ringflow)  # the sweep's plots
install(DIRECTORY src/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ringflow
        FILES_MATCHING PATTERN "*.hpp" PATTERN "app" EXCLUDE)
install(DIRECTORY geometry/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ringflow/geometry FILES_MATCHING PATTERN "*.hpp")
install(EXPORT ringflowTargets NAMESPACE ringflow:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ringflow)
configure_package_config_file(cmake/ringflowConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/ringflowConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ringflow)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/ringflowConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/ringflowConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/ringflowConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ringflow)

if(RINGFLOW_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(RINGFLOW_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

if(RINGFLOW_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()
