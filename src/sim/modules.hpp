#pragma once
// The optional modules a run is handed (never installed in globals): the geometry library's mesh
// voxeliser (assimp + FCL), the rigid-body world (Bullet) and the penetration guard (FCL). The
// core links none of them; the ringflow executable passes all three (app/main.cpp), a test or a
// C++ program passes what its scenes need. A scene that needs a missing module is an input error.
#include <functional>
#include <memory>

#include "core/bodies.hpp"
#include "model/scene.hpp"
#include "sim/scene_builder.hpp"

namespace ringflow {

struct Modules {
  MeshBuilder meshes;  // shape = "mesh"
  std::function<std::unique_ptr<BodyDynamics>(const Scene&)> dynamics;  // [[body]]
  // For the bodies that move (a body at rest gets no guard).
  std::function<std::unique_ptr<PenetrationGuard>(const Scene&)> guard;
  // [pump]: writes the design's meshes into scene.pump->mesh_dir when they are missing
  // (geometry::ensure_pump_meshes).
  std::function<void(const Scene&)> pump_meshes;
};

}  // namespace ringflow
