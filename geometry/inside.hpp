#pragma once
// The global lattice and the inside test: one ray per lattice row along +x through the mesh,
// crossings found by rasterising every triangle's (y, z) projection onto the rows with a
// tie-breaking (top-left) rule, so a row through an edge or a vertex is counted exactly once;
// the inside is filled between crossings by the winding number (consistently oriented meshes,
// overlapping shells allowed) or by parity. No loop over points x triangles. docs/geometry.md.
#include <array>
#include <cstdint>
#include <vector>

#include "geometry/mesh.hpp"

namespace ringflow::geometry {

// Points of the global lattice of spacing l0 at (i + 1/2) l0 along each axis (as the fluid
// lattice of docs/geometry.md: geometry conventions), i in [lo, lo + n). In 2D n[2] = 1, z = 0.
struct Lattice {
  Real spacing = 0.0;
  int dimension = 3;
  std::array<long, 3> lo{0, 0, 0};
  std::array<long, 3> n{0, 0, 0};
  Real coordinate(int axis, long i) const {
    return dimension == 2 && axis == 2 ? 0.0 : (static_cast<Real>(lo[axis] + i) + 0.5) * spacing;
  }
  std::size_t rows() const { return static_cast<std::size_t>(n[1]) * static_cast<std::size_t>(n[2]); }
  std::size_t points() const { return rows() * static_cast<std::size_t>(n[0]); }
};

// The lattice points within [min - margin, max + margin].
Lattice lattice_covering(const Vec3& min, const Vec3& max, Real spacing, int dimension, Real margin);

class RowCrossings {
 public:
  // `winding`: true fills by the winding number (nonzero = inside), false by parity.
  RowCrossings(const TriangleMesh& mesh, const Lattice& lattice, bool winding);

  // Inside flags of the n[0] points of row (j, k) (row = j + n[1] k) into `inside`.
  void classify_row(std::size_t row, std::vector<std::uint8_t>& inside) const;
  std::size_t crossings() const { return x_.size(); }

 private:
  const Lattice lattice_;
  bool winding_;
  std::vector<std::size_t> offset_;  // CSR over rows
  std::vector<Real> x_;
  std::vector<std::int8_t> sign_;  // +1 entering (normal towards -x), -1 leaving
};

// Inside flags of arbitrary points (same rays and tie rule as RowCrossings; points that share
// their (y, z) share a ray). Cost: the triangles' projected areas over a grid of the rays.
std::vector<std::uint8_t> inside_points(const TriangleMesh& mesh, const std::vector<Vec3>& points, bool winding);

}  // namespace ringflow::geometry
