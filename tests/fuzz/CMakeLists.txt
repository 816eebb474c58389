# libFuzzer targets (make fuzz; tests/fuzz/harness.hpp): the scene parser, the --set parser, the
# mesh loader. Their regression inputs (tests/fuzz/<target>/) also run in the ordinary test suite.
foreach(target scene override)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE ringflow_core)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
add_executable(fuzz_mesh fuzz_mesh.cpp)
target_link_libraries(fuzz_mesh PRIVATE ringflow_geometry)
target_link_options(fuzz_mesh PRIVATE -fsanitize=fuzzer)
