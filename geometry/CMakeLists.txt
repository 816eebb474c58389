# The geometry library: mesh import (assimp), inside test + distance (FCL), voxelisation on the
# global lattice, the parametric pump generator. It links ringflow_core; the core never links it.
find_package(assimp REQUIRED)
find_package(fcl REQUIRED)

add_library(ringflow_geometry
  mesh.cpp
  mesh_io.cpp
  inside.cpp
  distance.cpp
  voxelise.cpp
  voxel_cache.cpp
  pump.cpp
  scene_meshes.cpp
  body_guard.cpp
)
target_include_directories(ringflow_geometry PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                                     $<INSTALL_INTERFACE:include/ringflow>)
target_link_libraries(ringflow_geometry PUBLIC ringflow_core PRIVATE assimp::assimp fcl)
target_compile_options(ringflow_geometry PRIVATE ${RINGFLOW_WARNINGS})
