#pragma once
// Triangle meshes: import (STL ASCII/binary, OBJ through assimp), units and placement, and the
// report (triangles, bounding box, volume, closed, consistently oriented, where the holes are).
// Methods and conventions: docs/geometry.md.
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/types.hpp"

namespace ringflow::geometry {

using Triangle = std::array<std::uint32_t, 3>;

// An indexed triangle mesh in metres. Vertices are welded (identical coordinates share an index),
// so edges can be matched to find holes and orientation flips.
struct TriangleMesh {
  std::vector<Vec3> vertices;
  std::vector<Triangle> triangles;
};

// Units of a mesh file: the factor to metres. "m" | "cm" | "mm" | "in"; throws std::invalid_argument.
Real units_factor(const std::string& units);  // "m" | "cm" | "mm" | "in"; throws std::invalid_argument

// How a mesh file is placed in the scene: x' = R (s x) + t, R a rotation by `angle_deg` about
// `axis` through `center` (the right-hand rule).
struct Placement {
  Real scale = 1.0;  // units factor times any extra scale
  Vec3 translate{0.0, 0.0, 0.0};
  Vec3 rotate_axis{0.0, 0.0, 1.0};
  Real rotate_angle_deg = 0.0;
  Vec3 rotate_center{0.0, 0.0, 0.0};
  // A canonical text of the placement (for cache keys).
  std::string key() const;
};

struct ImportResult {
  TriangleMesh mesh;
  std::size_t file_triangles = 0;        // as read from the file
  std::size_t degenerate_dropped = 0;    // zero area or repeated vertices
  std::string format;                    // "stl-ascii" | "stl-binary" | "obj" | other assimp formats
};

// Reads a mesh file and applies the placement. Throws InputError(FILE, KEY, reason) for a missing,
// empty, unreadable or truncated file and for a mesh without any usable triangle. Degenerate
// triangles are dropped and counted (the caller warns). `key` names the scene key or option that
// gave the file (e.g. "wall[0].mesh" or "MESH").
ImportResult import_mesh(const std::filesystem::path& file, const Placement& placement, const std::string& key = "mesh");

struct MeshReport {
  std::size_t triangles = 0, vertices = 0;
  Vec3 min{}, max{};
  Real volume = 0.0;        // signed (divergence theorem); > 0 for outward normals
  Real area = 0.0;
  Vec3 centroid{};          // of the enclosed volume (valid for a closed mesh)
  bool closed = false;      // every edge shared by exactly two triangles
  bool oriented = false;    // ... and traversed in opposite directions by them
  std::size_t boundary_edges = 0;     // edges with one triangle (holes)
  std::size_t nonmanifold_edges = 0;  // edges with more than two triangles
  std::size_t flipped_edges = 0;      // edges both triangles traverse the same way
  std::optional<Vec3> hole_at;        // the midpoint of one boundary edge
  std::optional<Vec3> problem_at;     // the midpoint of one non-manifold or flipped edge
};

MeshReport analyse(const TriangleMesh& mesh);

// Throws InputError(file, key, "...") unless the mesh is closed; the message gives the number of
// hole edges and a coordinate of one of them.
void require_closed(const MeshReport& report, const std::string& file, const std::string& key);

// Welds identical vertices and drops degenerate triangles (returns the number dropped).
std::size_t weld_and_clean(TriangleMesh& mesh);

// Applies the placement to every vertex.
void apply_placement(TriangleMesh& mesh, const Placement& placement);

// Writers (meshes made here: the pump generator, test meshes).
void write_stl_binary(const TriangleMesh& mesh, const std::filesystem::path& file, const std::string& name = "ringflow");
void write_stl_ascii(const TriangleMesh& mesh, const std::filesystem::path& file, const std::string& name = "ringflow");
void write_obj(const TriangleMesh& mesh, const std::filesystem::path& file);

// 64-bit content hash (FNV-1a) of a file's bytes, as 16 hex digits.
std::string file_hash(const std::filesystem::path& file);
std::string text_hash(const std::string& text);

}  // namespace ringflow::geometry
