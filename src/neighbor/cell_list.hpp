#pragma once
// Cell-linked list with a counting sort of the particles by cell, radius queries in 2D and 3D,
// and neighbour lists in compressed-sparse-row form. Buffers keep their capacity between builds.
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "core/types.hpp"

namespace ringflow {

// Neighbours of particle i are indices[offsets[i] .. offsets[i+1]), the particle itself excluded,
// in increasing order of cell and, within a cell, of particle index.
struct NeighborList {
  std::vector<std::uint32_t> offsets;
  std::vector<std::uint32_t> indices;
  // After partition_near(): the neighbours closer than near_radius come first in each row and
  // end at near_end[i]; otherwise near_end is empty.
  std::vector<std::uint32_t> near_end;
  Real radius = 0.0;
  Real near_radius = 0.0;
  std::size_t pairs() const { return indices.size(); }
  std::uint32_t end(std::size_t i, bool near_only) const { return near_only ? near_end[i] : offsets[i + 1]; }
};

// Reorders each row so that the neighbours within `near_radius` come first (a short loop for the
// operators with a small radius: number density and gradient use 2.1 l0 of a 3.2 l0 list).
void partition_near(const Real* x, const Real* y, const Real* z, Real near_radius, NeighborList& nl);

class CellList {
 public:
  // Bins the points into cubic cells of edge `cell_size` (the largest search radius).
  void build(const Real* x, const Real* y, const Real* z, std::size_t count, Real cell_size, int dimension);

  // All j != i with |r_j - r_i| < radius (radius <= cell size), in CSR form.
  void neighbor_list(const Real* x, const Real* y, const Real* z, Real radius, NeighborList& out);
  // Same, but only particles with query[i] != 0 get neighbours (the others get an empty row), and
  // with near_radius > 0 each row is partitioned as by partition_near() in the same pass. With
  // `once`, a neighbour j with once[j] != 0 is listed in row i only if j > i: a pair of such
  // particles appears once, in the row of its lower index (a half list for the symmetric pair
  // passes), in the order the full list would give it. Not with near_radius.
  void neighbor_list(const Real* x, const Real* y, const Real* z, Real radius, const std::uint8_t* query,
                     NeighborList& out, Real near_radius = 0.0, const std::uint8_t* once = nullptr);

  // near[i] = 1 where a point with source[j] != 0 lies in point i's cell or one next to it (so
  // every source point within one cell size of i is among them), else 0.
  void mark_near(const std::uint8_t* source, std::uint8_t* near);

  // Keeps, cell by cell in the binned order, the points with source[j] != 0 alone, and flags the
  // cells that hold one. Then source_near(p) says whether any of them is p's cell or one next to
  // it, the cells for_each_within(p, ...) scans (where it says no, for_each_within finds no source
  // point at all), and for_each_source_within(p, ...) visits the source points that
  // for_each_within(p, ...) would, in the same order, without reading the others (the no-slip
  // wall's sums over the fluid).
  void bin_sources(const std::uint8_t* source);
  bool source_near(const Vec3& p) const;
  template <class F>
  void for_each_source_within(const Vec3& p, Real radius, const Real* x, const Real* y, const Real* z, F&& f) const;

  // Calls f(j) for every binned point within `radius` of the point p (radius <= cell size).
  template <class F>
  void for_each_within(const Vec3& p, Real radius, const Real* x, const Real* y, const Real* z, F&& f) const;

  // The particle indices sorted by cell: the permutation that makes memory follow space.
  const std::vector<std::uint32_t>& sorted_indices() const { return sorted_; }
  std::size_t cell_count() const { return cell_start_.empty() ? 0 : cell_start_.size() - 1; }
  Real cell_size() const { return cell_size_; }

 private:
  std::int64_t cell_coord(Real v, int axis) const;
  // Calls f(cell) for p's cell and the cells next to it (within the grid) until f returns true;
  // says whether it did.
  template <class F>
  bool any_cell_around(const Vec3& p, F&& f) const;
  // Calls f(j) for the points j of the cells around p (CSR `start`, `points`) within `radius`.
  template <class F>
  void scan_within(const Vec3& p, Real radius, const Real* x, const Real* y, const Real* z,
                   const std::uint32_t* start, const std::uint32_t* points, F&& f) const;
  std::size_t cell_index(std::int64_t cx, std::int64_t cy, std::int64_t cz) const {
    return static_cast<std::size_t>((cz * dims_[1] + cy) * dims_[0] + cx);
  }

  int dimension_ = 2;
  Real cell_size_ = 0.0;
  Real inv_cell_size_ = 0.0;
  Vec3 origin_{};
  std::int64_t dims_[3] = {1, 1, 1};
  std::vector<std::uint32_t> cell_of_;     // cell of each particle
  std::vector<std::uint32_t> cell_start_;  // CSR offsets of the cells into sorted_
  std::vector<std::uint32_t> sorted_;      // particle indices sorted by cell
  std::vector<std::uint32_t> cursor_;      // counting-sort scratch
  std::vector<std::uint8_t> cell_flag_;    // mark_near scratch: cells that hold a source point
  std::vector<std::uint8_t> cell_near_;    // ... and those that hold one or have a neighbour that does
  std::vector<std::uint8_t> source_cell_;  // bin_sources: cells that hold a source point
  std::vector<std::uint32_t> source_start_, source_sorted_;  // bin_sources: CSR of the source points
  std::size_t count_ = 0;
  // The points of the cells around one cell, gathered contiguously in the order scan_within
  // visits them: the rows of a cell's particles (consecutive once sorted by cell) scan this copy
  // without branching, instead of chasing the cells' index lists for every row.
  struct Candidates {
    std::size_t cell = static_cast<std::size_t>(-1);  // the centre cell they were gathered for
    std::size_t count = 0;
    std::vector<Real> x, y, z;
    std::vector<std::uint32_t> index;
    std::vector<std::uint8_t> once;  // once[index] for the half list
  };
  // Gathers the candidates of the cells around p's cell into c unless they are there already.
  void gather_candidates(const Vec3& p, const Real* x, const Real* y, const Real* z, const std::uint8_t* once,
                         Candidates& c) const;

  std::vector<std::vector<std::uint32_t>> thread_buffers_;  // one per OpenMP thread
  std::vector<std::vector<std::uint32_t>> thread_far_;      // far part of the current row
  std::vector<Candidates> thread_candidates_;
  std::vector<std::uint32_t> row_at_;  // where each row starts in its thread's buffer
  std::vector<std::vector<std::uint32_t>> thread_rows_;  // the rows each thread found, in its order
};

template <class F>
bool CellList::any_cell_around(const Vec3& p, F&& f) const {
  const std::int64_t c[3] = {cell_coord(p[0], 0), cell_coord(p[1], 1), dimension_ == 3 ? cell_coord(p[2], 2) : 0};
  const std::int64_t reach_z = dimension_ == 3 ? 1 : 0;
  for (std::int64_t dz = -reach_z; dz <= reach_z; ++dz) {
    const std::int64_t cz = c[2] + dz;
    if (cz < 0 || cz >= dims_[2]) continue;
    for (std::int64_t dy = -1; dy <= 1; ++dy) {
      const std::int64_t cy = c[1] + dy;
      if (cy < 0 || cy >= dims_[1]) continue;
      for (std::int64_t dx = -1; dx <= 1; ++dx) {
        const std::int64_t cx = c[0] + dx;
        if (cx >= 0 && cx < dims_[0] && f(cell_index(cx, cy, cz))) return true;
      }
    }
  }
  return false;
}

template <class F>
void CellList::scan_within(const Vec3& p, Real radius, const Real* x, const Real* y, const Real* z,
                           const std::uint32_t* start, const std::uint32_t* points, F&& f) const {
  const Real r2 = radius * radius;
  const bool three_d = dimension_ == 3;  // in 2D every z is 0: not read
  any_cell_around(p, [&](std::size_t cell) {
    for (std::uint32_t s = start[cell]; s < start[cell + 1]; ++s) {
      const std::uint32_t j = points[s];
      const Real ex = x[j] - p[0], ey = y[j] - p[1], ez = three_d ? z[j] - p[2] : 0.0;
      if (ex * ex + ey * ey + ez * ez < r2) f(j);
    }
    return false;
  });
}

template <class F>
void CellList::for_each_within(const Vec3& p, Real radius, const Real* x, const Real* y, const Real* z,
                               F&& f) const {
  if (count_ == 0) return;
  scan_within(p, radius, x, y, z, cell_start_.data(), sorted_.data(), f);
}

template <class F>
void CellList::for_each_source_within(const Vec3& p, Real radius, const Real* x, const Real* y, const Real* z,
                                      F&& f) const {
  if (count_ == 0) return;
  if (source_start_.size() != cell_count() + 1)
    throw std::logic_error("CellList: for_each_source_within without bin_sources since the last build");
  scan_within(p, radius, x, y, z, source_start_.data(), source_sorted_.data(), f);
}

}  // namespace ringflow
