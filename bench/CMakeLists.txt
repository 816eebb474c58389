add_executable(ringflow_bench micro_bench.cpp)
target_link_libraries(ringflow_bench PRIVATE ringflow_core benchmark::benchmark)
target_compile_definitions(ringflow_bench PRIVATE RINGFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
