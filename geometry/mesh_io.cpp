// Mesh import through assimp, with the file checks assimp does not make (empty, truncated STL).
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <string>

#include "geometry/mesh.hpp"

namespace ringflow::geometry {

namespace {
std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// STL: binary if the size matches 84 + 50 n for the count in the header; otherwise ASCII, which
// must start with "solid" and end with "endsolid". Returns the format name or throws.
std::string check_stl(const std::filesystem::path& file, std::uintmax_t size, const std::string& key) {
  std::ifstream in(file, std::ios::binary);
  std::string head(std::min<std::uintmax_t>(size, 84), '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  std::uint32_t count = 0;
  if (size >= 84) std::memcpy(&count, head.data() + 80, 4);
  const bool binary_size_matches = size >= 84 && size == 84 + 50ull * count;
  std::size_t first = 0;
  while (first < head.size() && std::isspace(static_cast<unsigned char>(head[first]))) ++first;
  const bool starts_solid = lower(head.substr(first, 5)) == "solid";
  if (binary_size_matches) return "stl-binary";
  if (!starts_solid) {
    if (size < 84) throw InputError(file.string(), key, "truncated binary STL: " + std::to_string(size) + " bytes, shorter than the 84-byte header");
    throw InputError(file.string(), key,
                     "truncated binary STL, or not an STL file: the header announces " + std::to_string(count) + " triangles (" +
                         std::to_string(84 + 50ull * count) + " bytes) but the file has " + std::to_string(size) + " bytes");
  }
  // ASCII: the last word must be the endsolid line.
  const std::uintmax_t tail_size = std::min<std::uintmax_t>(size, 512);
  in.clear();
  in.seekg(static_cast<std::streamoff>(size - tail_size));
  std::string tail(tail_size, '\0');
  in.read(tail.data(), static_cast<std::streamsize>(tail_size));
  if (lower(tail).find("endsolid") == std::string::npos)
    throw InputError(file.string(), key, "truncated ASCII STL: no 'endsolid' at the end of the file");
  return "stl-ascii";
}
}  // namespace

ImportResult import_mesh(const std::filesystem::path& file, const Placement& placement, const std::string& key) {
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) throw InputError(file.string(), key, "mesh file not found");
  if (std::filesystem::is_directory(file, ec)) throw InputError(file.string(), key, "is a directory, not a mesh file");
  if (!std::filesystem::is_regular_file(file, ec))
    throw InputError(file.string(), key, "is not a regular file (a device or a pipe), not a mesh file");
  const std::uintmax_t size = std::filesystem::file_size(file, ec);
  if (ec) throw InputError(file.string(), key, "cannot read the mesh file (" + ec.message() + ")");
  {
    std::ifstream probe(file, std::ios::binary);
    if (!probe) throw InputError(file.string(), key, "cannot open the mesh file (permissions?)");
  }
  if (size == 0) throw InputError(file.string(), key, "empty mesh file (0 bytes)");

  const std::string ext = lower(file.extension().string());
  ImportResult result;
  if (ext == ".stl") result.format = check_stl(file, size, key);
  else if (ext == ".obj") result.format = "obj";
  else result.format = ext.empty() ? "unknown" : ext.substr(1);

  Assimp::Importer importer;
  // No assimp post-processing that changes the geometry (no joining or degenerate removal): that
  // is done here, counted. Triangulate splits polygons (OBJ quads); PreTransformVertices applies
  // node transforms (OBJ groups).
  const aiScene* scene = importer.ReadFile(file.string(), aiProcess_Triangulate | aiProcess_PreTransformVertices);
  if (scene == nullptr) {
    std::string why = importer.GetErrorString();
    if (why.empty()) why = "unknown reason";
    throw InputError(file.string(), key, "cannot read the mesh (" + why + ")");
  }
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    const auto base = static_cast<std::uint32_t>(result.mesh.vertices.size());
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D& p = mesh->mVertices[v];
      result.mesh.vertices.push_back({static_cast<Real>(p.x), static_cast<Real>(p.y), static_cast<Real>(p.z)});
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines
      ++result.file_triangles;
      result.mesh.triangles.push_back({base + face.mIndices[0], base + face.mIndices[1], base + face.mIndices[2]});
    }
  }
  if (result.file_triangles == 0) throw InputError(file.string(), key, "the file holds no triangles");
  result.degenerate_dropped = weld_and_clean(result.mesh);
  if (result.mesh.triangles.empty())
    throw InputError(file.string(), key,
                     "no usable triangle: all " + std::to_string(result.file_triangles) + " triangles are degenerate (zero area)");
  for (const auto& v : result.mesh.vertices)
    for (Real c : v)
      if (!std::isfinite(c)) throw InputError(file.string(), key, "a vertex coordinate is not finite (NaN or infinity)");
  try {
    apply_placement(result.mesh, placement);
  } catch (const std::invalid_argument& e) {
    throw InputError(file.string(), key, e.what());
  }
  return result;
}

}  // namespace ringflow::geometry
