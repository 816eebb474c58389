#pragma once
// The primitive shapes of [[wall]], [[body]] and [[fluid_region]] (docs/scene-format.md: shapes), one home
// each: signed distance, the nearest surface point of a point inside the material (with the
// normal into the fluid), bounds and description. The scene builder lays wall, dummy and fluid
// particles with them and the penetration guard (geometry/body_guard.cpp) puts particles back
// with them. Meshes have their home in geometry/ (assimp + FCL). Adding a primitive shape: one
// class here, its name in model/choices.hpp and its keys in model/scene.cpp.
#include <string>
#include <variant>

#include "core/types.hpp"
#include "model/scene.hpp"

namespace ringflow {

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
