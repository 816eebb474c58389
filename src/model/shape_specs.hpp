#pragma once
// The shapes of [[fluid_region]], [[wall]] and [[body]] as the scene declares them (docs/scene-format.md:
// shapes): the kinds, roles and placements with their names, and the specs. Their geometry is in
// model/shapes.hpp, their keys in model/shapes.cpp.
#include <filesystem>
#include <optional>
#include <string>

#include "core/types.hpp"
#include "model/choices.hpp"

namespace ringflow {

enum class ShapeKind { Tank, Box, Cylinder, Annulus, Mesh };
// A solid gets its wall and dummy layers inside its surface, a container outside (the inside is
// fluid domain).
enum class Role { Solid, Container };
// Round shapes: on the global lattice, or (2D) on concentric rings.
enum class ParticlePlacement { Lattice, Rings };

template <>
struct ChoiceNames<ShapeKind> {
  static constexpr std::array names{std::pair{ShapeKind::Tank, "tank"}, std::pair{ShapeKind::Box, "box"},
                                    std::pair{ShapeKind::Cylinder, "cylinder"}, std::pair{ShapeKind::Annulus, "annulus"},
                                    std::pair{ShapeKind::Mesh, "mesh"}};
};
template <>
struct ChoiceNames<Role> {
  static constexpr std::array names{std::pair{Role::Solid, "solid"}, std::pair{Role::Container, "container"}};
};
template <>
struct ChoiceNames<ParticlePlacement> {
  static constexpr std::array names{std::pair{ParticlePlacement::Lattice, "lattice"},
                                    std::pair{ParticlePlacement::Rings, "rings"}};
};

// A mesh shape (shape = "mesh"), voxelised on the global lattice by the geometry library:
// the file (resolved against the scene file's folder), its units and placement
// x' = R (units * scale * x) + translate (R: `rotate.angle` degrees about `rotate.axis` through
// `rotate.center`), the role, and in 2D the plane that cuts it (the cut is laid into z = 0).
struct MeshShape {
  std::string file;            // as written in the scene
  std::filesystem::path path;  // resolved
  LengthUnit units = LengthUnit::Metre;
  Real scale = 1.0;
  Vec3 translate{0.0, 0.0, 0.0};
  Vec3 rotate_axis{0.0, 0.0, 1.0};
  Real rotate_angle = 0.0;     // [deg]
  Vec3 rotate_center{0.0, 0.0, 0.0};
  Role role = Role::Solid;     // walls; a fluid region fills the inside
  Vec3 slice_normal{0.0, 0.0, 1.0};
  Real slice_offset = 0.0;
};

struct FluidRegion {
  ShapeKind shape = ShapeKind::Box;  // box | cylinder | annulus | mesh
  Vec3 min{}, max{};              // box: the faces; cylinder, annulus: the bounding box
  std::optional<MeshShape> mesh;  // shape = "mesh": the inside of the mesh
  // shape = "cylinder" (inner_radius = 0) | "annulus": inner_radius <= r < outer_radius from the
  // axis through `center` (2D: z; 3D: `axis`, within length / 2 of the centre along it).
  Vec3 center{0.0, 0.0, 0.0};
  Real inner_radius = 0.0, outer_radius = 0.0;
  Vec3 axis{0.0, 0.0, 1.0};
  Real length = 0.0;
  // cylinder, annulus: "lattice" (the global lattice) | "rings" (2D: concentric rings at spacing
  // l0 from the outer surface inwards, as ring-placed walls: no gap or overlap at a round wall).
  ParticlePlacement placement = ParticlePlacement::Lattice;
};

struct WallSpec {
  ShapeKind shape = ShapeKind::Tank;
  Vec3 min{}, max{};              // tank, box: the faces
  std::optional<MeshShape> mesh;  // shape = "mesh"
  Role role = Role::Solid;        // box, cylinder, mesh
  Vec3 center{0.0, 0.0, 0.0};     // cylinder: a point of the axis, the middle of its length
  Real radius = 0.0;
  Vec3 axis{0.0, 0.0, 1.0};       // 3D (unit); 2D: z
  Real length = 0.0;              // 3D
  // annulus: the fluid lies between inner_radius and outer_radius; layers inside the inner
  // surface and outside the outer one (a solid core in a container).
  Real inner_radius = 0.0, outer_radius = 0.0;
  // cylinder, annulus: "lattice" (the global lattice, as the fluid) | "rings" (2D: concentric
  // rings at spacing l0 behind each round surface, no staircase).
  ParticlePlacement placement = ParticlePlacement::Lattice;
};

}  // namespace ringflow
