// The stress tests' main: the executable's modules (geometry, Bullet, the guard) for every run.
#include <gtest/gtest.h>

#include "case_run.hpp"
#include "geometry/body_guard.hpp"
#include "geometry/pump.hpp"
#include "geometry/scene_meshes.hpp"
#include "rigid/rigid_world.hpp"

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ringflow::test::case_modules() = {
      ringflow::geometry::scene_mesh_builder(), ringflow::make_rigid_world,
      [](const ringflow::Scene& s) { return ringflow::geometry::make_penetration_guard(s); },
      [](const ringflow::Scene& s) { ringflow::geometry::ensure_pump_meshes(s.pump->design, s.pump->mesh_dir); }};
  return RUN_ALL_TESTS();
}
