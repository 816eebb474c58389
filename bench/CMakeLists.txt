add_executable(ringflow_bench micro_bench.cpp)
# The pump step needs the geometry (meshes, guard) and rigid-body modules; the others the core only.
target_link_libraries(ringflow_bench PRIVATE ringflow_core ringflow_geometry ringflow_rigid benchmark::benchmark)
target_compile_definitions(ringflow_bench PRIVATE RINGFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# hypre's BoomerAMG against the PCG (make bench-amg): optional, never needed by the core. Debian's
# libhypre-dev is built with MPI, so the target links MPI too.
if(RINGFLOW_HYPRE)
  find_path(HYPRE_INCLUDE_DIR HYPRE.h PATH_SUFFIXES hypre REQUIRED)
  find_library(HYPRE_LIBRARY HYPRE REQUIRED)
  find_package(MPI REQUIRED COMPONENTS CXX)
  add_executable(ringflow_amg_bench amg_bench.cpp)
  target_include_directories(ringflow_amg_bench SYSTEM PRIVATE ${HYPRE_INCLUDE_DIR})
  target_link_libraries(ringflow_amg_bench PRIVATE ringflow_core ringflow_geometry ringflow_rigid ${HYPRE_LIBRARY} MPI::MPI_CXX)
  target_compile_definitions(ringflow_amg_bench PRIVATE RINGFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
