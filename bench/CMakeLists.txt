add_executable(ringflow_bench micro_bench.cpp)
# The pump step needs the geometry (meshes, guard) and rigid-body modules; the others the core only.
target_link_libraries(ringflow_bench PRIVATE ringflow_core ringflow_geometry ringflow_rigid benchmark::benchmark)
target_compile_definitions(ringflow_bench PRIVATE RINGFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
