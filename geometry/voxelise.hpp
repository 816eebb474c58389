#pragma once
// Voxelisation of a closed mesh on the global lattice (docs/geometry.md: geometry conventions):
// - solid: lattice points inside the surface at depth < l0 are wall particles, deeper ones within
//   the layer depth (1 + R) l0 dummy particles, deeper ones are dropped;
// - container: the same layers outside the surface; the inside is fluid domain (filled with fluid
//   particles when asked).
// The sign comes from the row crossings (inside.hpp), the depth from FCL (distance.hpp), queried
// only in blocks of the lattice that can lie within the layer depth of the surface.
#include <cstdint>
#include <string>
#include <vector>

#include "core/particles.hpp"
#include "geometry/mesh.hpp"
#include "model/shapes.hpp"

namespace ringflow::geometry {

// Role (solid | container) is the scene's (model/choices.hpp).
Role parse_role(const std::string& role);  // "solid" | "container"; throws std::invalid_argument

struct VoxelOptions {
  Real spacing = 0.0;    // l0 [m]
  int dimension = 3;     // 2: the lattice plane z = 0 (the mesh placed so that its slice is there)
  Real radius = 3.1;     // largest operator radius in spacings: the layers reach (1 + radius) l0 deep
  Role role = Role::Solid;
  bool fill = false;     // container: fill the inside with fluid particles
  double memory_limit_bytes = 0.0;  // 0: RINGFLOW_MEMORY_LIMIT (bytes) or the available memory
  Real layer_depth() const { return (1.0 + radius) * spacing; }
  std::string key() const;  // canonical text (for cache keys)
};

struct VoxelStats {
  std::size_t lattice_points = 0, rows = 0, crossings = 0;
  std::size_t blocks = 0, near_blocks = 0, distance_queries = 0;
  std::size_t fluid = 0, wall = 0, dummy = 0;
  double estimate_bytes = 0.0;
  double seconds = 0.0;
  bool winding = true;   // filled by the winding number (false: parity, the mesh is not oriented)
  bool from_cache = false;
};

struct Voxels {
  std::vector<Vec3> position;
  std::vector<std::uint8_t> kind;  // ParticleKind
  VoxelStats stats;
  std::size_t size() const { return kind.size(); }
};

// Memory the voxelisation needs [bytes] (lattice bookkeeping, crossings, particles), and the
// particle count it expects.
double estimate_bytes(const MeshReport& report, const VoxelOptions& options, double* particles = nullptr);
// The memory a voxelisation may use [bytes]: options.memory_limit_bytes, else RINGFLOW_MEMORY_LIMIT,
// else MemAvailable of /proc/meminfo.
double memory_available(const VoxelOptions& options);

// Voxelises a closed mesh. Throws InputError(file, key, ...) for an open mesh (require_closed),
// bad options, or a voxelisation that would not fit in memory (with the estimate).
Voxels voxelise(const TriangleMesh& mesh, const MeshReport& report, const VoxelOptions& options,
                const std::string& file, const std::string& key);

// The particles as a ParticleSet (body index for every particle).
void append_to(const Voxels& voxels, ParticleSet& ps, std::int32_t body = -1);

}  // namespace ringflow::geometry
