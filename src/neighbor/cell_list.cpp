#include "neighbor/cell_list.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <omp.h>

namespace ringflow {

std::int64_t CellList::cell_coord(Real v, int axis) const {
  // Points outside the binned box (queries only) are clamped to the border cells: a border cell
  // plus its neighbour ring still covers every binned point within one cell size of them.
  const auto c = static_cast<std::int64_t>(std::floor((v - origin_[axis]) * inv_cell_size_));
  return std::clamp<std::int64_t>(c, 0, dims_[axis] - 1);
}

void CellList::build(const Real* x, const Real* y, const Real* z, std::size_t count, Real cell_size,
                     int dimension) {
  if (!(cell_size > 0.0)) throw std::invalid_argument("CellList: cell size must be positive");
  dimension_ = dimension;
  cell_size_ = cell_size;
  inv_cell_size_ = 1.0 / cell_size;
  count_ = count;
  const Real* coords[3] = {x, y, z};
  Real lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  for (int a = 0; a < 3; ++a) {
    if (count == 0 || (a == 2 && dimension == 2)) continue;
    Real mn = std::numeric_limits<Real>::max(), mx = std::numeric_limits<Real>::lowest();
    const Real* c = coords[a];
#pragma omp parallel for reduction(min : mn) reduction(max : mx)
    for (std::size_t i = 0; i < count; ++i) {
      mn = std::min(mn, c[i]);
      mx = std::max(mx, c[i]);
    }
    if (!std::isfinite(mn) || !std::isfinite(mx)) throw std::runtime_error("CellList: non-finite position");
    lo[a] = mn;
    hi[a] = mx;
  }
  std::size_t cells = 1;
  for (int a = 0; a < 3; ++a) {
    origin_[a] = lo[a];
    dims_[a] = (a == 2 && dimension == 2) ? 1 : static_cast<std::int64_t>(std::floor((hi[a] - lo[a]) * inv_cell_size_)) + 1;
    cells *= static_cast<std::size_t>(dims_[a]);
  }
  if (cells > std::numeric_limits<std::uint32_t>::max() / 2)
    throw std::runtime_error("CellList: particles spread over too many cells (runaway particle?)");

  cell_of_.resize(count);
  cell_start_.assign(cells + 1, 0);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < count; ++i) {
    const std::int64_t cz = dimension == 3 ? cell_coord(z[i], 2) : 0;
    cell_of_[i] = static_cast<std::uint32_t>(cell_index(cell_coord(x[i], 0), cell_coord(y[i], 1), cz));
  }
  // Counting sort by cell (serial: it is a single pass over the particles).
  for (std::size_t i = 0; i < count; ++i) ++cell_start_[cell_of_[i] + 1];
  for (std::size_t c = 0; c < cells; ++c) cell_start_[c + 1] += cell_start_[c];
  cursor_.assign(cell_start_.begin(), cell_start_.end() - 1);
  sorted_.resize(count);
  for (std::size_t i = 0; i < count; ++i) sorted_[cursor_[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
}

void CellList::neighbor_list(const Real* x, const Real* y, const Real* z, Real radius, NeighborList& out) {
  neighbor_list(x, y, z, radius, nullptr, out);
}

void CellList::neighbor_list(const Real* x, const Real* y, const Real* z, Real radius, const std::uint8_t* query,
                             NeighborList& out) {
  if (radius > cell_size_ * (1.0 + 1e-12))
    throw std::invalid_argument("CellList: query radius larger than the cell size");
  out.radius = radius;
  out.offsets.resize(count_ + 1);
  out.offsets[0] = 0;
  // One pass: each thread takes a contiguous block of particles and collects their neighbours
  // in its own buffer (kept between calls); then the blocks are concatenated in order.
  const int threads = omp_get_max_threads();
  if (static_cast<int>(thread_buffers_.size()) < threads) thread_buffers_.resize(static_cast<std::size_t>(threads));
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
    const std::size_t begin = count_ * static_cast<std::size_t>(t) / static_cast<std::size_t>(nt);
    const std::size_t end = count_ * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(nt);
    auto& buf = thread_buffers_[static_cast<std::size_t>(t)];
    buf.clear();
    for (std::size_t i = begin; i < end; ++i) {
      const std::size_t before = buf.size();
      if (!query || query[i])
        for_each_within({x[i], y[i], z[i]}, radius, x, y, z, [&](std::uint32_t j) {
          if (j != i) buf.push_back(j);
        });
      out.offsets[i + 1] = static_cast<std::uint32_t>(buf.size() - before);
    }
#pragma omp barrier
#pragma omp single
    {
      for (std::size_t i = 0; i < count_; ++i) out.offsets[i + 1] += out.offsets[i];
      out.indices.resize(out.offsets[count_]);
    }
    if (end > begin) std::copy(buf.begin(), buf.end(), out.indices.begin() + out.offsets[begin]);
  }
}

}  // namespace ringflow
