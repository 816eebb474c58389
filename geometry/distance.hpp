#pragma once
// Unsigned distance from a point to a triangle mesh, through FCL's BVH distance query
// (fcl::BVHModel<OBBRSS> against a sphere of zero radius at the point). The FCL types stay in
// distance.cpp. Thread-safe: distance() may be called from several threads at once.
#include <cstddef>
#include <memory>

#include "geometry/mesh.hpp"

namespace ringflow::geometry {

class SurfaceDistance {
 public:
  explicit SurfaceDistance(const TriangleMesh& mesh);
  ~SurfaceDistance();
  SurfaceDistance(const SurfaceDistance&) = delete;
  SurfaceDistance& operator=(const SurfaceDistance&) = delete;

  // Distance [m] from p to the nearest point of the surface.
  Real distance(const Vec3& p) const;

  // The nearest point of the surface and the triangle (index into mesh.triangles) it lies on,
  // as FCL reports them (enable_nearest_points). No allocation; thread-safe as distance().
  struct Closest {
    Real distance = 0.0;
    Vec3 point{};
    std::size_t triangle = 0;
  };
  Closest closest(const Vec3& p) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ringflow::geometry
