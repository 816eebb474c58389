#include "geometry/voxel_cache.hpp"

#include <unistd.h>

#include <cstdlib>
#include <system_error>

#include "io/hdf5_writer.hpp"

namespace ringflow::geometry {

std::filesystem::path default_cache_dir() {
  if (const char* d = std::getenv("RINGFLOW_CACHE_DIR"); d && *d) return d;
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return std::filesystem::path(x) / "ringflow" / "voxels";
  if (const char* h = std::getenv("HOME"); h && *h) return std::filesystem::path(h) / ".cache" / "ringflow" / "voxels";
  return std::filesystem::temp_directory_path() / "ringflow-cache" / "voxels";
}

std::string cache_key(const std::filesystem::path& mesh_file, const Placement& placement, const VoxelOptions& options) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(mesh_file, ec);
  return "ringflow-voxels v1 mesh=" + file_hash(mesh_file) + " bytes=" + std::to_string(ec ? 0 : size) + " " +
         placement.key() + " " + options.key();
}

namespace {
void write_particles(const std::filesystem::path& dir, const std::string& stem, const Voxels& voxels,
                     const VoxelOptions& options, const std::string& scene_text) {
  ParticleSet ps;
  append_to(voxels, ps);
  FileAttributes attrs;
  attrs.method = "voxelise";
  attrs.dimension = options.dimension;
  attrs.spacing = options.spacing;
  attrs.scene = scene_text;
  attrs.version = RINGFLOW_VERSION;
  ParticleWriter writer;
  writer.open(dir, stem, attrs);
  writer.write_frame(ps, 0.0, 0);
  writer.finish();
}
}  // namespace

std::optional<Voxels> cache_load(const std::filesystem::path& dir, const std::string& key) {
  const auto file = dir / (text_hash(key) + ".h5");
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) return std::nullopt;
  try {
    const ParticleFile f = read_particle_file(file, true);
    if (f.scene != key || f.frames.size() != 1) return std::nullopt;
    const FrameData& fr = f.frames[0];
    Voxels v;
    v.position.resize(fr.size());
    for (std::size_t i = 0; i < fr.size(); ++i) v.position[i] = {fr.position[3 * i], fr.position[3 * i + 1], fr.position[3 * i + 2]};
    v.kind = fr.kind;
    for (auto k : v.kind) {
      if (k == static_cast<std::uint8_t>(ParticleKind::Fluid)) ++v.stats.fluid;
      else if (k == static_cast<std::uint8_t>(ParticleKind::Wall)) ++v.stats.wall;
      else ++v.stats.dummy;
    }
    v.stats.from_cache = true;
    return v;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

bool cache_store(const std::filesystem::path& dir, const std::string& key, const Voxels& voxels, const VoxelOptions& options) {
  try {
    std::filesystem::create_directories(dir);
    const std::string name = text_hash(key);
    const std::string stem = name + ".tmp" + std::to_string(::getpid());
    write_particles(dir, stem, voxels, options, key);
    std::filesystem::remove(dir / (stem + ".xdmf"));
    std::filesystem::rename(dir / (stem + ".h5"), dir / (name + ".h5"));
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

void write_voxels(const std::filesystem::path& file, const Voxels& voxels, const VoxelOptions& options,
                  const std::string& description) {
  std::filesystem::path dir = file.parent_path();
  if (dir.empty()) dir = ".";
  std::filesystem::create_directories(dir);
  std::string stem = file.filename().string();
  if (stem.size() > 3 && stem.substr(stem.size() - 3) == ".h5") stem = stem.substr(0, stem.size() - 3);
  write_particles(dir, stem, voxels, options, description);
}

}  // namespace ringflow::geometry
