#pragma once
// Turns a scene into particles: fluid regions on the global lattice, tanks as one wall layer
// plus dummy layers deep enough for the largest operator radius (docs/geometry.md: geometry conventions).
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/bodies.hpp"
#include "core/particles.hpp"
#include "model/scene.hpp"

namespace ringflow {

// The open boxes that hold the fluid: used to tell a particle that went over the top of a wall
// (lost, counted) from one that went through it (a numerical failure).
struct TankRegion {
  Vec3 min{}, max{};  // inner faces; max[1] is the top of the side walls
  Real wall_depth = 0.0;  // thickness of wall + dummy layers [m]
};

// The particles of one [[body]] as built (before any reordering).
struct BodyParticles {
  std::size_t first = 0, count = 0, walls = 0;
  Real max_radius = 0.0;  // largest distance of a body particle from the motion's centre [m]
};

struct BuiltScene {
  ParticleSet particles;
  std::vector<BodyParticles> bodies;  // one per [[body]]
  std::vector<TankRegion> tanks;
  Real expected_max_speed = 0.0;  // sqrt(2 g H), H the fluid height above its lowest particle
  Vec3 fluid_min{}, fluid_max{};  // bounding box of the fluid regions
};

// Number of dummy layers behind the wall layer so that a wall particle's neighbourhood of radius
// r_max (in spacings) is complete.
int dummy_layers_for_radius(Real radius_in_spacings);

// Mesh shapes (shape = "mesh") are voxelised by the geometry library, which the core does not
// link: the run is handed a builder (geometry::scene_mesh_builder(), sim/modules.hpp). Without
// one a scene with a mesh shape is an input error.
struct MeshRequest {
  const MeshShape* shape = nullptr;
  std::string scene_file, key;  // for messages: "FILE: KEY.mesh: reason"
  bool fill = false;            // a fluid region: the inside as fluid (no layers)
  Real spacing = 0.0;
  int dimension = 3;
  Real radius = 3.1;            // largest operator radius in spacings (the layer depth)
};
struct MeshParticles {
  std::vector<Vec3> position;
  std::vector<std::uint8_t> kind;  // ParticleKind
};
// flags[i] = 1 where points[i] lies inside the solid (or outside the container) `shape`.
struct MeshBuilder {
  std::function<MeshParticles(const MeshRequest&)> particles;
  std::function<std::vector<std::uint8_t>(const MeshRequest&, const std::vector<Vec3>& points)> excluded;
};

// Bodies are built in their reference frame and placed at `body_states` (their pose at t = 0,
// one per [[body]]); without them, at the pose as written (no initial angle). `meshes` voxelises
// mesh shapes (none: a mesh shape is an input error).
BuiltScene build_scene(const Scene& scene, const std::vector<BodyState>& body_states = {},
                       const MeshBuilder& meshes = {});

}  // namespace ringflow
