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
  // floor() without the library call that x86-64's baseline instruction set needs for it (one per
  // coordinate of every point, every build): truncate, then step down below a negative integer.
  const Real t = std::clamp<Real>((v - origin_[axis]) * inv_cell_size_, -1.0, static_cast<Real>(dims_[axis]));
  auto c = static_cast<std::int64_t>(t);
  c -= t < static_cast<Real>(c);
  return std::clamp<std::int64_t>(c, 0, dims_[axis] - 1);
}

void CellList::build(const Real* x, const Real* y, const Real* z, std::size_t count, Real cell_size,
                     int dimension) {
  if (!(cell_size > 0.0)) throw std::invalid_argument("CellList: cell size must be positive");
  dimension_ = dimension;
  cell_size_ = cell_size;
  inv_cell_size_ = 1.0 / cell_size;
  count_ = count;
  // The bounding box, every axis in one pass (one parallel region, not one per axis).
  Real lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  if (count > 0) {
    const bool three_d = dimension == 3;
    const Real big = std::numeric_limits<Real>::max();
    Real mnx = big, mny = big, mnz = big, mxx = -big, mxy = -big, mxz = -big;
    int non_finite = 0;
#pragma omp parallel for reduction(min : mnx, mny, mnz) reduction(max : mxx, mxy, mxz) reduction(| : non_finite)
    for (std::size_t i = 0; i < count; ++i) {
      const Real zi = three_d ? z[i] : 0.0;
      non_finite |= !std::isfinite(x[i]) | !std::isfinite(y[i]) | !std::isfinite(zi);  // min/max would skip a NaN
      mnx = std::min(mnx, x[i]), mxx = std::max(mxx, x[i]);
      mny = std::min(mny, y[i]), mxy = std::max(mxy, y[i]);
      mnz = std::min(mnz, zi), mxz = std::max(mxz, zi);
    }
    if (non_finite) throw NumericalError("non-finite particle position");
    lo[0] = mnx, lo[1] = mny, hi[0] = mxx, hi[1] = mxy;
    if (three_d) lo[2] = mnz, hi[2] = mxz;
  }
  std::size_t cells = 1;
  for (int a = 0; a < 3; ++a) {
    origin_[a] = lo[a];
    dims_[a] = (a == 2 && dimension == 2) ? 1 : static_cast<std::int64_t>(std::floor((hi[a] - lo[a]) * inv_cell_size_)) + 1;
    cells *= static_cast<std::size_t>(dims_[a]);
  }
  if (cells > std::numeric_limits<std::uint32_t>::max() / 2)
    throw NumericalError("particles spread over too many neighbour cells (a runaway particle)");

  cell_of_.resize(count);
  cell_start_.assign(cells + 1, 0);
  source_start_.clear();  // a source binning belongs to one build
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

void partition_near(const Real* x, const Real* y, const Real* z, Real near_radius, NeighborList& nl) {
  const std::size_t count = nl.offsets.size() - 1;
  nl.near_end.resize(count);
  nl.near_radius = near_radius;
  const Real r2 = near_radius * near_radius;
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < count; ++i) {
    std::uint32_t lo = nl.offsets[i], hi = nl.offsets[i + 1];
    while (lo < hi) {
      const std::uint32_t j = nl.indices[lo];
      const Real dx = x[j] - x[i], dy = y[j] - y[i], dz = z[j] - z[i];
      if (dx * dx + dy * dy + dz * dz < r2) {
        ++lo;
      } else {
        std::swap(nl.indices[lo], nl.indices[--hi]);
      }
    }
    nl.near_end[i] = lo;
  }
}

void CellList::neighbor_list(const Real* x, const Real* y, const Real* z, Real radius, NeighborList& out) {
  neighbor_list(x, y, z, radius, nullptr, out);
}

void CellList::mark_near(const std::uint8_t* source, std::uint8_t* near) {
  const std::size_t cells = cell_count();
  cell_flag_.assign(cells, 0);
  for (std::size_t i = 0; i < count_; ++i)
    if (source[i]) cell_flag_[cell_of_[i]] = 1;
  // A cell is near if it or a neighbouring cell holds a source: the flags dilated by one cell
  // along x, then y, then z (the 3 x 3 (x 3) block, once per cell instead of once per point).
  cell_near_.resize(cells);
  const std::int64_t nx = dims_[0], ny = dims_[1], nz = dims_[2];
  const auto dilate = [&](const std::vector<std::uint8_t>& from, std::vector<std::uint8_t>& to, std::int64_t stride,
                          std::int64_t extent) {
    for (std::size_t c = 0; c < cells; ++c) {
      const std::int64_t along = (static_cast<std::int64_t>(c) / stride) % extent;
      std::uint8_t f = from[c];
      if (along > 0) f |= from[c - static_cast<std::size_t>(stride)];
      if (along + 1 < extent) f |= from[c + static_cast<std::size_t>(stride)];
      to[c] = f;
    }
  };
  dilate(cell_flag_, cell_near_, 1, nx);
  dilate(cell_near_, cell_flag_, nx, ny);
  if (dimension_ == 3) dilate(cell_flag_, cell_near_, nx * ny, nz);
  else cell_near_.swap(cell_flag_);
  const auto points = static_cast<std::int64_t>(count_);
#pragma omp parallel for schedule(static)
  for (std::int64_t ii = 0; ii < points; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    near[i] = cell_near_[cell_of_[i]];
  }
}

void CellList::bin_sources(const std::uint8_t* source) {
  const std::size_t cells = cell_count();
  source_cell_.assign(cells, 0);
  source_start_.resize(cells + 1);
  source_sorted_.clear();
  source_sorted_.reserve(count_);
  source_start_[0] = 0;
  for (std::size_t c = 0; c < cells; ++c) {
    for (std::uint32_t s = cell_start_[c]; s < cell_start_[c + 1]; ++s)
      if (source[sorted_[s]]) source_sorted_.push_back(sorted_[s]);
    source_start_[c + 1] = static_cast<std::uint32_t>(source_sorted_.size());
    source_cell_[c] = source_start_[c + 1] > source_start_[c];
  }
}

bool CellList::source_near(const Vec3& p) const {
  if (count_ == 0) return false;
  return any_cell_around(p, [&](std::size_t cell) { return source_cell_[cell] != 0; });
}

void CellList::gather_candidates(const Vec3& p, const Real* x, const Real* y, const Real* z, const std::uint8_t* once,
                                 Candidates& c) const {
  const std::size_t centre =
      cell_index(cell_coord(p[0], 0), cell_coord(p[1], 1), dimension_ == 3 ? cell_coord(p[2], 2) : 0);
  if (centre == c.cell) return;
  c.cell = centre;
  std::size_t total = 0;
  any_cell_around(p, [&](std::size_t cell) {
    total += cell_start_[cell + 1] - cell_start_[cell];
    return false;
  });
  if (c.index.size() < total) {
    c.x.resize(total);
    c.y.resize(total);
    c.z.resize(total);
    c.index.resize(total);
    c.once.resize(total);
  }
  std::size_t k = 0;
  any_cell_around(p, [&](std::size_t cell) {
    for (std::uint32_t s = cell_start_[cell]; s < cell_start_[cell + 1]; ++s, ++k) {
      const std::uint32_t j = sorted_[s];
      c.x[k] = x[j];
      c.y[k] = y[j];
      if (dimension_ == 3) c.z[k] = z[j];
      c.index[k] = j;
      if (once) c.once[k] = once[j];
    }
    return false;
  });
  c.count = k;
}

namespace {
// Makes room for `more` entries after the first `used` of v (growing geometrically, so that the
// buffers stop growing after the first steps).
inline std::uint32_t* room(std::vector<std::uint32_t>& v, std::size_t used, std::size_t more) {
  if (v.size() < used + more) v.resize(std::max(used + more, 2 * v.size()));
  return v.data() + used;
}

// The squared distances of the candidates from p, as scan_within computes them (in 2D every z is 0
// and is not read).
template <bool ThreeD>
inline Real distance2(const Real* cx, const Real* cy, const Real* cz, std::size_t s, Real px, Real py, Real pz) {
  const Real ex = cx[s] - px, ey = cy[s] - py;
  if constexpr (ThreeD) {
    const Real ez = cz[s] - pz;
    return ex * ex + ey * ey + ez * ez;
  } else {
    return ex * ex + ey * ey;
  }
}

// Row i's neighbours among the candidates, in their order: each candidate is written and the
// write position moves on only if it is kept, so the loop has no branch on the outcome (which,
// for points at random distances, the processor cannot predict). With `once` a marked neighbour
// below i is left out. Returns the number written.
template <bool ThreeD, bool Once>
std::size_t scan_candidates(const Real* cx, const Real* cy, const Real* cz, const std::uint32_t* cj,
                            const std::uint8_t* conce, std::size_t count, Real px, Real py, Real pz,
                            std::uint32_t self, Real r2, std::uint32_t* out) {
  std::size_t kept = 0;
  for (std::size_t s = 0; s < count; ++s) {
    const std::uint32_t j = cj[s];
    bool keep = j != self;
    if constexpr (Once) keep = keep & !((j < self) & (conce[s] != 0));
    const Real d2 = distance2<ThreeD>(cx, cy, cz, s, px, py, pz);
    out[kept] = j;
    kept += keep & (d2 < r2);
  }
  return kept;
}

// A row's neighbours split, in place, into those closer than sqrt(near2) and then the others,
// each part in the row's order, without a branch on the outcome; `far` is scratch of the row's
// length. The distances are computed as the scan computes them. Splitting the row (about a third
// of the candidates in 2D) costs less than splitting in the scan. Returns the near count.
template <bool ThreeD>
std::size_t split_near(std::uint32_t* row, std::size_t count, const Real* x, const Real* y, const Real* z, Real px,
                       Real py, Real pz, Real near2, std::uint32_t* far) {
  std::size_t near = 0, rest = 0;
  for (std::size_t k = 0; k < count; ++k) {
    const std::uint32_t j = row[k];
    const bool close = distance2<ThreeD>(x, y, z, j, px, py, pz) < near2;
    row[near] = j;
    far[rest] = j;
    near += close;
    rest += !close;
  }
  std::copy(far, far + rest, row + near);
  return near;
}
}  // namespace

void CellList::neighbor_list(const Real* x, const Real* y, const Real* z, Real radius, const std::uint8_t* query,
                             NeighborList& out, Real near_radius, const std::uint8_t* once) {
  if (radius > cell_size_ * (1.0 + 1e-12))
    throw std::invalid_argument("CellList: query radius larger than the cell size");
  if (once && near_radius > 0.0) throw std::invalid_argument("CellList: a half list has no near part");
  out.radius = radius;
  out.offsets.resize(count_ + 1);
  out.offsets[0] = 0;
  // One pass: each thread takes a contiguous block of particles and collects their neighbours
  // in its own buffer (kept between calls); then the blocks are concatenated in order.
  const int threads = omp_get_max_threads();
  if (static_cast<int>(thread_buffers_.size()) < threads) {
    thread_buffers_.resize(static_cast<std::size_t>(threads));
    thread_far_.resize(static_cast<std::size_t>(threads));
    thread_candidates_.resize(static_cast<std::size_t>(threads));
    thread_rows_.resize(static_cast<std::size_t>(threads));
  }
  const bool split = near_radius > 0.0;
  const Real r2 = radius * radius, near2 = near_radius * near_radius;
  out.near_radius = split ? near_radius : 0.0;
  if (split) out.near_end.resize(count_);
  else out.near_end.clear();
  const bool three_d = dimension_ == 3;
  using Scan = std::size_t (*)(const Real*, const Real*, const Real*, const std::uint32_t*, const std::uint8_t*,
                               std::size_t, Real, Real, Real, std::uint32_t, Real, std::uint32_t*);
  const Scan scan = three_d ? (once ? scan_candidates<true, true> : scan_candidates<true, false>)
                            : (once ? scan_candidates<false, true> : scan_candidates<false, false>);
  const auto split_row = three_d ? split_near<true> : split_near<false>;
  row_at_.resize(count_);
  // The rows are found in the binned order, cell by cell, so that the particles of a cell share
  // one gathering of their candidates whatever the particles' order. Threads take chunks of that
  // order as they come (the searched rows cluster in space, in the fluid: equal blocks of it left
  // one thread with most of them), keep their rows in their own buffers (kept between calls), and
  // copy them to their places in the index-ordered list once the offsets are known. A row's
  // contents do not depend on which thread found it.
  constexpr std::size_t kChunk = 64;
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num();
    // Work on local vectors (swapped in and out, no allocation): vectors whose headers share a
    // cache line with another thread's would make the threads fight over it.
    std::vector<std::uint32_t> buf, far, mine;
    buf.swap(thread_buffers_[static_cast<std::size_t>(t)]);
    far.swap(thread_far_[static_cast<std::size_t>(t)]);
    mine.swap(thread_rows_[static_cast<std::size_t>(t)]);
    mine.clear();
    mine.reserve(count_);  // once: a thread may find every row
    Candidates& cand = thread_candidates_[static_cast<std::size_t>(t)];
    cand.cell = static_cast<std::size_t>(-1);  // gathered from another build's bins
    std::size_t used = 0;
    const auto chunks = static_cast<std::int64_t>((count_ + kChunk - 1) / kChunk);
#pragma omp for schedule(dynamic, 1) nowait
    for (std::int64_t chunk = 0; chunk < chunks; ++chunk) {
      const std::size_t begin = static_cast<std::size_t>(chunk) * kChunk, end = std::min(count_, begin + kChunk);
      for (std::size_t s = begin; s < end; ++s) {
        const std::uint32_t i = sorted_[s];
        mine.push_back(i);  // capacity kept between calls
        row_at_[i] = static_cast<std::uint32_t>(used);
        std::size_t length = 0;
        if (!query || query[i]) {
          const Real xi = x[i], yi = y[i], zi = three_d ? z[i] : 0.0;
          gather_candidates({xi, yi, zi}, x, y, z, once, cand);
          std::uint32_t* row = room(buf, used, cand.count);
          length = scan(cand.x.data(), cand.y.data(), cand.z.data(), cand.index.data(), cand.once.data(), cand.count,
                        xi, yi, zi, i, r2, row);
          // Row-local for now: converted to an absolute position once the offsets are known.
          if (split)
            out.near_end[i] = static_cast<std::uint32_t>(split_row(row, length, x, y, z, xi, yi, zi, near2, room(far, 0, length)));
        } else if (split) {
          out.near_end[i] = 0;
        }
        used += length;
        out.offsets[i + 1] = static_cast<std::uint32_t>(length);
      }
    }
#pragma omp barrier
#pragma omp single
    {
      for (std::size_t i = 0; i < count_; ++i) out.offsets[i + 1] += out.offsets[i];
      out.indices.resize(out.offsets[count_]);
    }
    for (const std::uint32_t i : mine) {
      const std::uint32_t* row = buf.data() + row_at_[i];
      std::copy(row, row + (out.offsets[i + 1] - out.offsets[i]), out.indices.begin() + out.offsets[i]);
      if (split) out.near_end[i] += out.offsets[i];
    }
    mine.swap(thread_rows_[static_cast<std::size_t>(t)]);
    buf.swap(thread_buffers_[static_cast<std::size_t>(t)]);
    far.swap(thread_far_[static_cast<std::size_t>(t)]);
  }
}

}  // namespace ringflow
