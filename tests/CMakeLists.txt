find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(ringflow_tests
  test_neighbor.cpp
  test_operators.cpp
  test_pressure_solver.cpp
  test_scene.cpp
  test_output.cpp
  test_physics.cpp
  test_cli.cpp
  test_health.cpp
  test_probes.cpp
  test_particles.cpp
  test_sph.cpp
  test_sweep.cpp
  test_threads.cpp
  test_fuzz_regressions.cpp
  test_bad_input.cpp
)
target_link_libraries(ringflow_tests PRIVATE ringflow_core ringflow_sweep GTest::gtest GTest::gtest_main)
if(MPI_CXX_FOUND)
  target_compile_definitions(ringflow_tests PRIVATE RINGFLOW_TEST_MPI)
endif()
if(RINGFLOW_SANITIZE)
  target_compile_definitions(ringflow_tests PRIVATE RINGFLOW_SANITIZED)
endif()
target_compile_definitions(ringflow_tests PRIVATE
  RINGFLOW_BINARY="$<TARGET_FILE:ringflow>"
  RINGFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(ringflow_tests ringflow)
# ctest -j2 runs two test processes on two cores: passive OpenMP waiting keeps a test that waits at
# a barrier from spinning away the core the other test needs.
gtest_discover_tests(ringflow_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 ENVIRONMENT "OMP_WAIT_POLICY=passive")

# Geometry (links assimp and FCL through ringflow_geometry; the core tests above do not).
add_executable(ringflow_geometry_tests
  test_geometry.cpp
  test_geometry_cli.cpp
  test_fuzz_mesh_regressions.cpp
  test_geometry_scene.cpp
  test_body_guard.cpp
)
target_link_libraries(ringflow_geometry_tests PRIVATE ringflow_geometry GTest::gtest GTest::gtest_main)
target_compile_options(ringflow_geometry_tests PRIVATE ${RINGFLOW_WARNINGS})
target_compile_definitions(ringflow_geometry_tests PRIVATE
  RINGFLOW_BINARY="$<TARGET_FILE:ringflow>"
  RINGFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(ringflow_geometry_tests ringflow)
gtest_discover_tests(ringflow_geometry_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 ENVIRONMENT "OMP_WAIT_POLICY=passive")

# Rigid bodies (links Bullet through ringflow_rigid): motion laws, the Bullet world, BodyState.
add_executable(ringflow_rigid_tests
  test_rigid.cpp
)
target_link_libraries(ringflow_rigid_tests PRIVATE ringflow_rigid GTest::gtest GTest::gtest_main)
target_compile_options(ringflow_rigid_tests PRIVATE ${RINGFLOW_WARNINGS})
gtest_discover_tests(ringflow_rigid_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 ENVIRONMENT "OMP_WAIT_POLICY=passive")

# Bodies coupled to the fluid: runs with the executable's modules (Bullet + FCL) installed.
add_executable(ringflow_body_tests
  test_bodies.cpp
  test_restart.cpp
)
target_link_libraries(ringflow_body_tests PRIVATE ringflow_core ringflow_rigid ringflow_geometry GTest::gtest GTest::gtest_main)
target_compile_options(ringflow_body_tests PRIVATE ${RINGFLOW_WARNINGS})
target_compile_definitions(ringflow_body_tests PRIVATE
  RINGFLOW_BINARY="$<TARGET_FILE:ringflow>"
  RINGFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(ringflow_body_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 ENVIRONMENT "OMP_WAIT_POLICY=passive")

# Stress tests (tests/test_stress.cpp): the quick set here; `make stress` runs the binary with
# RINGFLOW_STRESS=full. Linked as the body tests (the pump and bodies need Bullet and FCL).
add_executable(ringflow_stress_tests test_stress.cpp test_stress_main.cpp)
target_link_libraries(ringflow_stress_tests PRIVATE ringflow_core ringflow_rigid ringflow_geometry GTest::gtest)
target_compile_options(ringflow_stress_tests PRIVATE ${RINGFLOW_WARNINGS})
target_compile_definitions(ringflow_stress_tests PRIVATE RINGFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(ringflow_stress_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 ENVIRONMENT "OMP_WAIT_POLICY=passive")

# The installed package: cmake --install into a temporary prefix, then examples/ configured with
# find_package(ringflow), built and run (a scene built in code, run in memory, a probe read).
# (Not in a sanitized or fuzzing build: the installed libraries would need the sanitizer runtime
# that the example does not link.)
if(NOT RINGFLOW_SANITIZE AND NOT RINGFLOW_FUZZ)
add_test(NAME Package.ExampleBuildsAgainstTheInstalledPackage
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/package_example.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(Package.ExampleBuildsAgainstTheInstalledPackage PROPERTIES TIMEOUT 300)
endif()

# The layering of docs/architecture.md, checked on the sources.
add_test(NAME Architecture.LayersIncludeDownwardOnly COMMAND bash ${PROJECT_SOURCE_DIR}/tests/check_layers.sh ${PROJECT_SOURCE_DIR})
