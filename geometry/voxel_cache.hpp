#pragma once
// A cache of voxelisations: one HDF5 particle file per key under the cache folder, named by a hash
// of the key, the full key stored in the file's `scene` attribute and compared on load (so a name
// collision is a miss, never a wrong hit). The key holds the mesh file's content hash and size, the
// placement, spacing, dimension, radius, role and fill: a changed mesh is a miss.
#include <filesystem>
#include <optional>
#include <string>

#include "geometry/mesh.hpp"
#include "geometry/voxelise.hpp"

namespace ringflow::geometry {

// $RINGFLOW_CACHE_DIR, else $XDG_CACHE_HOME/ringflow/voxels, else $HOME/.cache/ringflow/voxels.
std::filesystem::path default_cache_dir();

std::string cache_key(const std::filesystem::path& mesh_file, const Placement& placement, const VoxelOptions& options);

// The cached voxels for the key, or nothing (missing, unreadable or another key).
std::optional<Voxels> cache_load(const std::filesystem::path& dir, const std::string& key);
// Stores atomically (written under a private name, then renamed). Failures are not errors: the
// cache is an optimisation; returns false when nothing was stored.
bool cache_store(const std::filesystem::path& dir, const std::string& key, const Voxels& voxels, const VoxelOptions& options);

// Writes the voxels as a particle file (same layout as particles.h5, one frame) plus its XDMF:
// `file` is DIR/STEM.h5.
void write_voxels(const std::filesystem::path& file, const Voxels& voxels, const VoxelOptions& options,
                  const std::string& description);

}  // namespace ringflow::geometry
