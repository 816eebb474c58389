#include "geometry/inside.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace ringflow::geometry {

Lattice lattice_covering(const Vec3& min, const Vec3& max, Real spacing, int dimension, Real margin) {
  Lattice L;
  L.spacing = spacing;
  L.dimension = dimension;
  for (int a = 0; a < 3; ++a) {
    if (dimension == 2 && a == 2) {
      L.lo[a] = 0;
      L.n[a] = 1;
      continue;
    }
    // (i + 1/2) l0 >= min - margin  and  <= max + margin
    const long first = static_cast<long>(std::ceil((min[a] - margin) / spacing - 0.5));
    const long last = static_cast<long>(std::floor((max[a] + margin) / spacing - 0.5));
    L.lo[a] = first;
    L.n[a] = std::max(0L, last - first + 1);
  }
  return L;
}

namespace {
struct P2 {
  Real u, v;
};
bool less(const P2& a, const P2& b) { return a.u < b.u || (a.u == b.u && a.v < b.v); }
Real orient(const P2& a, const P2& b, const P2& s) { return (b.u - a.u) * (s.v - a.v) - (b.v - a.v) * (s.u - a.u); }
// The edge function of a -> b at s, computed from the endpoints in a fixed order so that the two
// triangles sharing an edge get exactly opposite values (bitwise), whatever the rounding.
Real edge(const P2& a, const P2& b, const P2& s) { return less(a, b) ? orient(a, b, s) : -orient(b, a, s); }
// Tie rule for s exactly on an edge, by the edge's direction in counter-clockwise traversal: the
// two triangles on either side of an edge traverse it in opposite directions, so exactly one of
// them takes the point (the rasteriser's top-left rule).
bool takes_tie(Real du, Real dv) { return dv < 0.0 || (dv == 0.0 && du > 0.0); }

struct Hit {
  std::size_t row;
  Real x;
  std::int8_t sign;
};

// The crossing of the ray (y, z) = q along +x with the triangle ABC, if the tie rule gives it to
// this triangle: its x and sign (+1 entering). `s` is the sign of the projected area.
bool ray_hit(const Vec3& A, const Vec3& B, const Vec3& C, const P2 (&p)[3], Real s, const P2& q, Real& x) {
  Real w[3];
  for (int e = 0; e < 3; ++e) {
    const P2& a = p[(e + 1) % 3];
    const P2& b = p[(e + 2) % 3];
    const Real f = s * edge(a, b, q);  // weight of vertex e
    w[e] = f;
    if (f < 0.0 || (f == 0.0 && !takes_tie(s * (b.u - a.u), s * (b.v - a.v)))) return false;
  }
  const Real sum = w[0] + w[1] + w[2];
  x = sum > 0.0 ? (w[0] * A[0] + w[1] * B[0] + w[2] * C[0]) / sum : (A[0] + B[0] + C[0]) / 3.0;
  return true;
}
}  // namespace

RowCrossings::RowCrossings(const TriangleMesh& mesh, const Lattice& lattice, bool winding)
    : lattice_(lattice), winding_(winding) {
  const Real l0 = lattice.spacing;
  const long ny = lattice.n[1], nz = lattice.n[2];
  std::vector<Hit> hits;
  hits.reserve(lattice.rows() * 2 + 16);
  for (const auto& t : mesh.triangles) {
    const Vec3& A = mesh.vertices[t[0]];
    const Vec3& B = mesh.vertices[t[1]];
    const Vec3& C = mesh.vertices[t[2]];
    const P2 p[3] = {{A[1], A[2]}, {B[1], B[2]}, {C[1], C[2]}};
    const Real area = orient(p[0], p[1], p[2]);
    if (area == 0.0) continue;  // edge-on to the rows: its neighbours decide
    const Real s = area > 0.0 ? 1.0 : -1.0;
    const std::int8_t sign = area > 0.0 ? -1 : 1;  // normal x > 0: the ray leaves the solid
    // Rows whose (y, z) lies in the projected bounding box.
    const Real umin = std::min({p[0].u, p[1].u, p[2].u}), umax = std::max({p[0].u, p[1].u, p[2].u});
    const Real vmin = std::min({p[0].v, p[1].v, p[2].v}), vmax = std::max({p[0].v, p[1].v, p[2].v});
    long j0 = static_cast<long>(std::ceil(umin / l0 - 0.5)) - lattice.lo[1];
    long j1 = static_cast<long>(std::floor(umax / l0 - 0.5)) - lattice.lo[1];
    long k0 = 0, k1 = 0;
    if (lattice.dimension == 3) {
      k0 = static_cast<long>(std::ceil(vmin / l0 - 0.5)) - lattice.lo[2];
      k1 = static_cast<long>(std::floor(vmax / l0 - 0.5)) - lattice.lo[2];
    } else if (!(vmin <= 0.0 && 0.0 <= vmax)) {
      continue;
    }
    j0 = std::max(j0, 0L);
    j1 = std::min(j1, ny - 1);
    k0 = std::max(k0, 0L);
    k1 = std::min(k1, nz - 1);
    for (long k = k0; k <= k1; ++k)
      for (long j = j0; j <= j1; ++j) {
        const P2 q{lattice.coordinate(1, j), lattice.coordinate(2, k)};
        Real x;
        if (!ray_hit(A, B, C, p, s, q, x)) continue;
        hits.push_back({static_cast<std::size_t>(j + ny * k), x, sign});
      }
  }
  std::sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) { return a.row < b.row || (a.row == b.row && a.x < b.x); });
  offset_.assign(lattice.rows() + 1, 0);
  for (const auto& h : hits) ++offset_[h.row + 1];
  std::partial_sum(offset_.begin(), offset_.end(), offset_.begin());
  x_.resize(hits.size());
  sign_.resize(hits.size());
  for (std::size_t i = 0; i < hits.size(); ++i) {
    x_[i] = hits[i].x;
    sign_[i] = hits[i].sign;
  }
}

void RowCrossings::classify_row(std::size_t row, std::vector<std::uint8_t>& inside) const {
  const long nx = lattice_.n[0];
  inside.assign(static_cast<std::size_t>(nx), 0);
  std::size_t c = offset_[row];
  const std::size_t end = offset_[row + 1];
  int count = 0;
  for (long i = 0; i < nx; ++i) {
    const Real x = lattice_.coordinate(0, i);
    while (c < end && x_[c] < x) {
      count += winding_ ? sign_[c] : 1;
      ++c;
    }
    inside[static_cast<std::size_t>(i)] = winding_ ? count != 0 : (count & 1) != 0;
  }
}

}  // namespace ringflow::geometry

namespace ringflow::geometry {

std::vector<std::uint8_t> inside_points(const TriangleMesh& mesh, const std::vector<Vec3>& points, bool winding) {
  std::vector<std::uint8_t> inside(points.size(), 0);
  if (points.empty()) return inside;
  // Rays: the distinct (y, z) of the points, bucketed in a grid of about one ray per cell.
  std::vector<std::size_t> order(points.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return points[a][1] < points[b][1] || (points[a][1] == points[b][1] && points[a][2] < points[b][2]);
  });
  std::vector<P2> rays;
  std::vector<std::size_t> ray_of(points.size());
  for (std::size_t i : order) {
    const P2 q{points[i][1], points[i][2]};
    if (rays.empty() || rays.back().u != q.u || rays.back().v != q.v) rays.push_back(q);
    ray_of[i] = rays.size() - 1;
  }
  Real umin = INFINITY, umax = -INFINITY, vmin = INFINITY, vmax = -INFINITY;
  for (const auto& q : rays) {
    umin = std::min(umin, q.u);
    umax = std::max(umax, q.u);
    vmin = std::min(vmin, q.v);
    vmax = std::max(vmax, q.v);
  }
  const long side = std::max(1L, static_cast<long>(std::sqrt(static_cast<double>(rays.size()))));
  const Real cu = std::max((umax - umin) / static_cast<Real>(side), 1e-12), cv = std::max((vmax - vmin) / static_cast<Real>(side), 1e-12);
  auto cell_u = [&](Real u) { return std::clamp(static_cast<long>(std::floor((u - umin) / cu)), 0L, side - 1); };
  auto cell_v = [&](Real v) { return std::clamp(static_cast<long>(std::floor((v - vmin) / cv)), 0L, side - 1); };
  std::vector<std::vector<std::uint32_t>> cells(static_cast<std::size_t>(side * side));
  for (std::size_t r = 0; r < rays.size(); ++r)
    cells[static_cast<std::size_t>(cell_u(rays[r].u) + side * cell_v(rays[r].v))].push_back(static_cast<std::uint32_t>(r));
  std::vector<Hit> hits;
  for (const auto& t : mesh.triangles) {
    const Vec3& A = mesh.vertices[t[0]];
    const Vec3& B = mesh.vertices[t[1]];
    const Vec3& C = mesh.vertices[t[2]];
    const P2 p[3] = {{A[1], A[2]}, {B[1], B[2]}, {C[1], C[2]}};
    const Real area = orient(p[0], p[1], p[2]);
    if (area == 0.0) continue;
    const Real s = area > 0.0 ? 1.0 : -1.0;
    const std::int8_t sign = area > 0.0 ? -1 : 1;
    const Real tu0 = std::min({p[0].u, p[1].u, p[2].u}), tu1 = std::max({p[0].u, p[1].u, p[2].u});
    const Real tv0 = std::min({p[0].v, p[1].v, p[2].v}), tv1 = std::max({p[0].v, p[1].v, p[2].v});
    if (tu1 < umin || tu0 > umax || tv1 < vmin || tv0 > vmax) continue;
    for (long cv_i = cell_v(tv0); cv_i <= cell_v(tv1); ++cv_i)
      for (long cu_i = cell_u(tu0); cu_i <= cell_u(tu1); ++cu_i)
        for (auto r : cells[static_cast<std::size_t>(cu_i + side * cv_i)]) {
          const P2& q = rays[r];
          if (q.u < tu0 || q.u > tu1 || q.v < tv0 || q.v > tv1) continue;
          Real x;
          if (ray_hit(A, B, C, p, s, q, x)) hits.push_back({r, x, sign});
        }
  }
  std::sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) { return a.row < b.row || (a.row == b.row && a.x < b.x); });
  std::vector<std::size_t> offset(rays.size() + 1, 0);
  for (const auto& h : hits) ++offset[h.row + 1];
  std::partial_sum(offset.begin(), offset.end(), offset.begin());
  for (std::size_t i = 0; i < points.size(); ++i) {
    int count = 0;
    for (std::size_t c = offset[ray_of[i]]; c < offset[ray_of[i] + 1] && hits[c].x < points[i][0]; ++c)
      count += winding ? hits[c].sign : 1;
    inside[i] = winding ? count != 0 : (count & 1) != 0;
  }
  return inside;
}

}  // namespace ringflow::geometry
