#pragma once
// The shapes of [[fluid_region]], [[wall]] and [[body]] (docs/scene-format.md: shapes), one home:
// their kinds with the names the scene uses, their specs, and for the primitives (box, cylinder,
// annulus) the geometry: signed distance, the nearest surface point of a point inside the
// material (with the normal into the fluid), bounds and description. The scene builder lays wall,
// dummy and fluid particles with them and the penetration guard (geometry/body_guard.cpp) puts
// particles back with them; their keys are parsed and written in model/shapes.cpp. Meshes have
// their geometry in geometry/ (assimp + FCL). Adding a primitive shape: its kind, spec fields and
// class here, its keys in shapes.cpp.
#include <filesystem>
#include <optional>
#include <string>
#include <variant>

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


// Box, cylinder and annulus: the shapes with a geometry class below.
constexpr bool is_primitive(ShapeKind k) { return k == ShapeKind::Box || k == ShapeKind::Cylinder || k == ShapeKind::Annulus; }

// An axis-aligned box; `role` says which side is material.
class BoxGeometry {
 public:
  BoxGeometry(const Vec3& min, const Vec3& max, Role role, int dimension);
  // Negative inside the box, exact.
  Real signed_distance(const Vec3& p) const;
  // True when q lies in the material; then c is the nearest surface point and n the unit normal
  // there, from the material into the fluid.
  bool penetration(const Vec3& q, Vec3& c, Vec3& n) const;
  void bounds(Vec3& mn, Vec3& mx) const;
  std::string describe() const;

 private:
  Vec3 min_, max_;
  bool solid_;
  int d_;
};

// A circle (2D, axis z) or a finite cylinder (3D, `axis` unit, `length` along it).
class CylinderGeometry {
 public:
  CylinderGeometry(const Vec3& center, const Vec3& axis, Real radius, Real length, Role role, int dimension);
  Real signed_distance(const Vec3& p) const;  // negative inside the cylinder
  bool penetration(const Vec3& q, Vec3& c, Vec3& n) const;
  void bounds(Vec3& mn, Vec3& mx) const;
  std::string describe() const;

 private:
  Vec3 center_, axis_;
  Real radius_, half_;
  bool solid_;
  int d_;
};

// The region inner <= r <= outer about an axis (3D: within length / 2 along it): fluid inside,
// material outside (inside the inner surface and outside the outer one).
class AnnulusGeometry {
 public:
  AnnulusGeometry(const Vec3& center, const Vec3& axis, Real inner, Real outer, Real length, int dimension);
  Real signed_distance(const Vec3& p) const;  // negative inside the annulus (the fluid's side)
  bool penetration(const Vec3& q, Vec3& c, Vec3& n) const;
  void bounds(Vec3& mn, Vec3& mx) const;
  std::string describe() const;
  // inner <= r < outer and, in 3D, |s| < length / 2: the rule for fluid points.
  bool holds(const Vec3& p) const;

 private:
  Vec3 center_, axis_;
  Real inner_, outer_, half_;
  int d_;
};

using PrimitiveGeometry = std::variant<BoxGeometry, CylinderGeometry, AnnulusGeometry>;

// The geometry of a box, cylinder or annulus wall or body; throws std::invalid_argument for a
// tank or a mesh (not primitives of this kind).
PrimitiveGeometry primitive_geometry(const WallSpec& w, int dimension);
// The geometry of a cylinder or annulus fluid region (a cylinder is an annulus with inner 0).
AnnulusGeometry round_region_geometry(const FluidRegion& r, int dimension);

// The bounding box of a round shape of `radius` about `center` and the unit `axis` (3D: within
// length / 2 along it; 2D: the axis is z).
void round_bounds(const Vec3& center, const Vec3& axis, Real radius, Real length, int dimension, Vec3& mn, Vec3& mx);

}  // namespace ringflow
