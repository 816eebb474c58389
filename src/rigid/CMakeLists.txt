# The rigid-body module: BodyDynamics on Bullet. The only target that links Bullet; no Bullet
# header appears in its public headers. Bullet is Debian's double-precision build (libbullet-dev:
# lib*-float64, see /usr/lib/x86_64-linux-gnu/cmake/bullet/BulletConfig-float64.cmake), compiled
# against with BT_USE_DOUBLE_PRECISION so btScalar is double.
find_path(RINGFLOW_BULLET_INCLUDE_DIR btBulletDynamicsCommon.h PATH_SUFFIXES bullet)
find_library(RINGFLOW_BULLET_LINEARMATH LinearMath-float64)
find_library(RINGFLOW_BULLET_COLLISION BulletCollision-float64)
find_library(RINGFLOW_BULLET_DYNAMICS BulletDynamics-float64)
foreach(bullet_part RINGFLOW_BULLET_INCLUDE_DIR RINGFLOW_BULLET_LINEARMATH RINGFLOW_BULLET_COLLISION RINGFLOW_BULLET_DYNAMICS)
  if(NOT ${bullet_part})
    message(FATAL_ERROR "ringflow_rigid: Bullet (double precision) not found (${bullet_part}): "
      "install the Debian package libbullet-dev (scripts/install-deps.sh), which provides "
      "/usr/include/bullet and libLinearMath-float64, libBulletCollision-float64, libBulletDynamics-float64")
  endif()
endforeach()

add_library(ringflow_rigid
  rigid_world.cpp
)
target_link_libraries(ringflow_rigid
  PUBLIC ringflow_core
  PRIVATE ${RINGFLOW_BULLET_DYNAMICS} ${RINGFLOW_BULLET_COLLISION} ${RINGFLOW_BULLET_LINEARMATH})
target_include_directories(ringflow_rigid SYSTEM PRIVATE ${RINGFLOW_BULLET_INCLUDE_DIR})
target_compile_definitions(ringflow_rigid PRIVATE BT_USE_DOUBLE_PRECISION)
target_compile_options(ringflow_rigid PRIVATE ${RINGFLOW_WARNINGS})
