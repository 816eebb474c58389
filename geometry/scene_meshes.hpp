#pragma once
// Scene integration: the mesh builder of the scene builder (sim/scene_builder.hpp), so that
// `[[wall]] shape = "mesh"` and `[[fluid_region]] shape = "mesh"` are voxelised on the scene's
// lattice (with the voxel cache). The core never links this; the executable hands it to the run.
#include "geometry/mesh.hpp"
#include "model/scene.hpp"
#include "sim/scene_builder.hpp"

namespace ringflow::geometry {

MeshBuilder scene_mesh_builder();

// The placement of a scene mesh (units, scale, rotate, translate).
Placement placement_of(const MeshShape& shape, int dimension);

// Lays the plane n . x = offset into z = 0 (a rotation taking n to +z, then a shift along z): the
// 2D lattice plane. Used for the slice of 2D scenes and `voxelise --dimension 2`.
void lay_slice(TriangleMesh& mesh, const Vec3& normal, Real offset);

// A scene mesh as placed, and in 2D laid so that its slice plane is z = 0. Warns on stderr about
// dropped degenerate triangles.
TriangleMesh load_scene_mesh(const MeshShape& shape, int dimension, const std::string& key);

}  // namespace ringflow::geometry
