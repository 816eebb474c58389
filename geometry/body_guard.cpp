#include "geometry/body_guard.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <sstream>
#include <stdexcept>
#include <unordered_map>
#include <utility>
#include <variant>
#include <vector>

#include "core/particles.hpp"
#include "geometry/distance.hpp"
#include "geometry/inside.hpp"
#include "geometry/mesh.hpp"
#include "geometry/scene_meshes.hpp"
#include "model/shapes.hpp"

namespace ringflow::geometry {

namespace {

// The material of one body in its reference frame.
class Shape {
 public:
  virtual ~Shape() = default;
  // True when q lies inside the material (signed distance < 0); then c is the nearest point of
  // the surface and n the unit normal there, from the material into the fluid.
  virtual bool penetration(const Vec3& q, Vec3& c, Vec3& n) const = 0;
  virtual std::string describe() const = 0;
};

// ---- primitives: exact (model/shapes.hpp) ----------------------------------------------------

class PrimitiveShape final : public Shape {
 public:
  explicit PrimitiveShape(PrimitiveGeometry g) : g_(std::move(g)) {}
  bool penetration(const Vec3& q, Vec3& c, Vec3& n) const override {
    return std::visit([&](const auto& g) { return g.penetration(q, c, n); }, g_);
  }
  std::string describe() const override {
    return std::visit([](const auto& g) { return g.describe(); }, g_);
  }

 private:
  PrimitiveGeometry g_;
};

// ---- meshes: FCL + pseudo-normals + a static grid --------------------------------------------

// The nearest point of triangle abc to p (Ericson, Real-Time Collision Detection 5.1.5) and its
// feature: 0 the face, 1 + i vertex i, 4 + i the edge from vertex i to vertex (i + 1) % 3.
Vec3 closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, int& feature) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const Real d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0.0 && d2 <= 0.0) {
    feature = 1;
    return a;
  }
  const Vec3 bp = p - b;
  const Real d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0.0 && d4 <= d3) {
    feature = 2;
    return b;
  }
  const Real vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    feature = 4;
    return a + ab * (d1 / (d1 - d3));
  }
  const Vec3 cp = p - c;
  const Real d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0.0 && d5 <= d6) {
    feature = 3;
    return c;
  }
  const Real vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    feature = 6;
    return a + ac * (d2 / (d2 - d6));
  }
  const Real va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    feature = 5;
    return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  }
  const Real denom = 1.0 / (va + vb + vc);
  feature = 0;
  return a + (ab * (vb * denom) + ac * (vc * denom));
}

// Separating-axis test of a triangle against an axis-aligned box (centre, half sizes).
bool triangle_box_overlap(const Vec3& center, const Vec3& half, const Vec3 (&t)[3]) {
  const Vec3 v[3] = {t[0] - center, t[1] - center, t[2] - center};
  const Vec3 e[3] = {v[1] - v[0], v[2] - v[1], v[0] - v[2]};
  auto separated = [&](const Vec3& axis) {
    const Real p0 = dot(v[0], axis), p1 = dot(v[1], axis), p2 = dot(v[2], axis);
    const Real r = half[0] * std::abs(axis[0]) + half[1] * std::abs(axis[1]) + half[2] * std::abs(axis[2]);
    return std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r;
  };
  for (int a = 0; a < 3; ++a) {
    Vec3 axis{0.0, 0.0, 0.0};
    axis[a] = 1.0;
    if (separated(axis)) return false;
    for (const auto& edge : e) {
      const Vec3 x = cross(axis, edge);
      if (dot(x, x) > 0.0 && separated(x)) return false;
    }
  }
  const Vec3 normal = cross(e[0], e[1]);
  return !(dot(normal, normal) > 0.0 && separated(normal));
}

// The cut of a mesh by z = 0 (z >= 0 counts as above, so every triangle with vertices on both
// sides gives one segment; the crossing of an edge is computed from its endpoints in index order,
// and a vertex at z = 0 is its own crossing, so neighbouring triangles share bitwise-equal points),
// welded by coordinates, zero-length segments dropped, each oriented so that its right-hand normal
// (dy, -dx) is the in-plane part of its triangle's normal.
struct Outline {
  std::vector<std::array<Real, 2>> points;
  std::vector<std::array<std::uint32_t, 2>> segments;
};

Outline cut_at_z0(const TriangleMesh& mesh) {
  Outline out;
  std::map<std::array<Real, 2>, std::uint32_t> index;
  auto weld = [&](const std::array<Real, 2>& p) {
    const auto it = index.find(p);
    if (it != index.end()) return it->second;
    const auto i = static_cast<std::uint32_t>(out.points.size());
    out.points.push_back(p);
    index.emplace(p, i);
    return i;
  };
  auto crossing = [&](std::uint32_t u, std::uint32_t v) -> std::array<Real, 2> {
    if (u > v) std::swap(u, v);
    const Vec3& A = mesh.vertices[u];
    const Vec3& B = mesh.vertices[v];
    if (A[2] == 0.0) return {A[0], A[1]};
    if (B[2] == 0.0) return {B[0], B[1]};
    const Real t = A[2] / (A[2] - B[2]);
    return {A[0] + t * (B[0] - A[0]), A[1] + t * (B[1] - A[1])};
  };
  for (const auto& tri : mesh.triangles) {
    const Vec3* v[3] = {&mesh.vertices[tri[0]], &mesh.vertices[tri[1]], &mesh.vertices[tri[2]]};
    const bool above[3] = {(*v[0])[2] >= 0.0, (*v[1])[2] >= 0.0, (*v[2])[2] >= 0.0};
    if (above[0] == above[1] && above[1] == above[2]) continue;
    std::uint32_t ends[2];
    int k = 0;
    for (int e = 0; e < 3; ++e)
      if (above[e] != above[(e + 1) % 3]) ends[k++] = weld(crossing(tri[e], tri[(e + 1) % 3]));
    if (ends[0] == ends[1]) continue;
    const Vec3 normal = cross(*v[1] - (*v[0]), *v[2] - (*v[0]));
    const auto& a = out.points[ends[0]];
    const auto& b = out.points[ends[1]];
    const Real side = (b[1] - a[1]) * normal[0] - (b[0] - a[0]) * normal[1];
    if (side == 0.0) continue;
    if (side < 0.0) std::swap(ends[0], ends[1]);
    out.segments.push_back({ends[0], ends[1]});
  }
  return out;
}

// The outline extruded to an open prism z in [-Z, Z], oriented outward as the outline.
TriangleMesh prism_of(const Outline& outline, Real Z) {
  TriangleMesh m;
  for (const auto& p : outline.points) {
    m.vertices.push_back({p[0], p[1], -Z});
    m.vertices.push_back({p[0], p[1], Z});
  }
  for (const auto& s : outline.segments) {
    const std::uint32_t a0 = 2 * s[0], a1 = a0 + 1, b0 = 2 * s[1], b1 = b0 + 1;
    m.triangles.push_back({a0, b0, b1});
    m.triangles.push_back({a0, b1, a1});
  }
  return m;
}

enum : std::uint8_t { kFluidCell = 0, kMaterialCell = 1, kSurfaceCell = 2 };

class MeshShapeGuard final : public Shape {
 public:
  MeshShapeGuard(const TriangleMesh& loaded, bool solid, Real l0, int d, const std::string& file, const std::string& key)
      : solid_(solid), d_(d) {
    const MeshReport report = analyse(loaded);
    require_closed(report, file, key + ".mesh");
    if (!report.oriented)
      throw InputError(file, key + ".mesh",
                       "the penetration guard needs a consistently oriented mesh (" + std::to_string(report.flipped_edges) +
                           " edges traversed the same way by both triangles)");
    orientation_ = report.volume >= 0.0 ? 1.0 : -1.0;
    source_triangles_ = loaded.triangles.size();
    if (d == 2) {
      const Outline outline = cut_at_z0(loaded);
      if (outline.segments.empty()) throw InputError(file, key + ".mesh", "the 2D slice (z = 0 after laying it) does not cut the mesh");
      segments_ = outline.segments.size();
      Real extent = l0;
      for (const auto& p : outline.points) extent = std::max({extent, std::abs(p[0]), std::abs(p[1])});
      mesh_ = prism_of(outline, 4.0 * extent);
    } else {
      mesh_ = loaded;
    }
    distance_ = std::make_unique<SurfaceDistance>(mesh_);
    build_normals();
    build_grid(l0);
  }

  bool penetration(const Vec3& q, Vec3& c, Vec3& n) const override {
    if (solid_ && dot(q - sphere_center_, q - sphere_center_) > sphere_radius2_) return false;
    long cell[3];
    const std::uint8_t label = cell_label(q, cell);
    if (label == kFluidCell) return false;
    if (label == kSurfaceCell && lower_bound(q, cell) > 0.0) return false;
    Nearest near = nearest(q);
    if (label == kSurfaceCell && (near.side == 0.0 || (near.side < 0.0) != solid_)) return false;
    const Vec3 w = near.point - q;  // out of the material
    const Real dist = norm(w);
    const Vec3 outward = near.pseudo * orientation_;  // of the mesh
    n = dist > 1e-12 * cell_ ? w * (1.0 / dist) : (solid_ ? outward : outward * -1.0);
    if (d_ == 2) n = unit({n[0], n[1], 0.0});
    c = near.point;
    return true;
  }

  std::string describe() const override {
    std::ostringstream os;
    os.precision(3);
    if (d_ == 2)
      os << "FCL BVH of the 2D cut (" << segments_ << " outline segments of " << source_triangles_ << " triangles)";
    else
      os << "FCL BVH of " << mesh_.triangles.size() << " triangles";
    os << " (" << (solid_ ? "solid" : "container") << "), pseudo-normal sign, grid " << n_[0] << " x " << n_[1];
    if (d_ == 3) os << " x " << n_[2];
    os << " of " << cell_ * 1e3 << " mm (" << 100.0 * static_cast<Real>(surface_cells_) / static_cast<Real>(labels_.size())
       << " % near the surface, signed distance at their " << node_queries_ << " corners)";
    return os.str();
  }

 private:
  struct Nearest {
    Vec3 point;
    Vec3 pseudo;  // the pseudo-normal of the nearest feature, as the triangles are oriented
    Real side;    // (q - point) . pseudo * orientation: < 0 inside the mesh
  };
  // FCL finds the triangle; its nearest point and feature are recomputed exactly here.
  Nearest nearest(const Vec3& q) const {
    const SurfaceDistance::Closest hit = distance_->closest(q);
    const auto& t = mesh_.triangles[hit.triangle];
    int feature = 0;
    Nearest out{};
    out.point = closest_on_triangle(q, mesh_.vertices[t[0]], mesh_.vertices[t[1]], mesh_.vertices[t[2]], feature);
    if (d_ == 2) out.point[2] = 0.0;
    out.pseudo = feature == 0   ? face_normal_[hit.triangle]
                 : feature <= 3 ? vertex_normal_[t[feature - 1]]
                                : edge_normal_[3 * hit.triangle + static_cast<std::size_t>(feature - 4)];
    out.side = dot(q - out.point, out.pseudo) * orientation_;
    return out;
  }
  // The signed distance from the material (> 0 in the fluid) is 1-Lipschitz: at least
  // phi(corner) - |q - corner| for every corner of q's cell (phi stored at the corners of the
  // cells the surface touches, rounded down to float).
  Real lower_bound(const Vec3& q, const long (&cell)[3]) const {
    Real best = -INFINITY;
    const long kmax = d_ == 3 ? 1 : 0;
    for (long dk = 0; dk <= kmax; ++dk)
      for (long dj = 0; dj <= 1; ++dj)
        for (long di = 0; di <= 1; ++di) {
          const long i = cell[0] + di, j = cell[1] + dj, k = cell[2] + dk;
          const Vec3 x = node_position(i, j, k);
          const Vec3 r = q - x;
          best = std::max(best, static_cast<Real>(node_phi_[node_index(i, j, k)]) - norm(r));
        }
    return best - 1e-9 * cell_;
  }

  void build_normals() {
    const std::size_t nt = mesh_.triangles.size();
    face_normal_.resize(nt);
    edge_normal_.assign(3 * nt, Vec3{0.0, 0.0, 0.0});
    vertex_normal_.assign(mesh_.vertices.size(), Vec3{0.0, 0.0, 0.0});
    std::unordered_map<std::uint64_t, Vec3> edges;
    auto edge_key = [](std::uint32_t a, std::uint32_t b) {
      return (static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
    };
    for (std::size_t i = 0; i < nt; ++i) {
      const auto& t = mesh_.triangles[i];
      const Vec3 v[3] = {mesh_.vertices[t[0]], mesh_.vertices[t[1]], mesh_.vertices[t[2]]};
      face_normal_[i] = unit(cross(v[1] - v[0], v[2] - v[0]));
      for (int e = 0; e < 3; ++e) {
        Vec3& sum = edges[edge_key(t[e], t[(e + 1) % 3])];
        sum = sum + face_normal_[i];
        const Vec3 a = unit(v[(e + 1) % 3] - v[e]), b = unit(v[(e + 2) % 3] - v[e]);
        const Real angle = std::acos(std::clamp(dot(a, b), -1.0, 1.0));
        vertex_normal_[t[e]] = vertex_normal_[t[e]] + face_normal_[i] * angle;
      }
    }
    for (std::size_t i = 0; i < nt; ++i)
      for (int e = 0; e < 3; ++e)
        edge_normal_[3 * i + static_cast<std::size_t>(e)] = edges[edge_key(mesh_.triangles[i][e], mesh_.triangles[i][(e + 1) % 3])];
    // Only the direction matters for the sign; n falls back on it for a point on the surface.
    for (auto& e : edge_normal_) e = unit(e);
    for (auto& v : vertex_normal_) v = unit(v);
  }

  void build_grid(Real l0) {
    Vec3 mn{INFINITY, INFINITY, INFINITY}, mx{-INFINITY, -INFINITY, -INFINITY};
    for (const auto& v : mesh_.vertices)
      for (int a = 0; a < 3; ++a) mn[a] = std::min(mn[a], v[a]), mx[a] = std::max(mx[a], v[a]);
    if (d_ == 2) mn[2] = mx[2] = 0.0;
    sphere_center_ = (mn + mx) * 0.5;
    sphere_radius2_ = dot(mx - sphere_center_, mx - sphere_center_) * (1.0 + 1e-9) + 1e-18;
    // Cells of l0/2 (3D) or l0/4 (2D), at most 2^23 of them.
    cell_ = d_ == 3 ? 0.5 * l0 : 0.25 * l0;
    const Real cells = (mx[0] - mn[0] + 3.0 * cell_) * (mx[1] - mn[1] + 3.0 * cell_) *
                       (d_ == 3 ? mx[2] - mn[2] + 3.0 * cell_ : cell_) / (cell_ * cell_ * cell_);
    constexpr Real kMaxCells = 8388608.0;
    if (cells > kMaxCells) cell_ *= d_ == 3 ? std::cbrt(cells / kMaxCells) : std::sqrt(cells / kMaxCells);
    for (int a = 0; a < 3; ++a) {
      origin_[a] = mn[a] - cell_;
      n_[a] = static_cast<long>(std::floor((mx[a] + cell_ - origin_[a]) / cell_)) + 1;
    }
    if (d_ == 2) origin_[2] = -0.5 * cell_, n_[2] = 1;
    inv_cell_ = 1.0 / cell_;
    const std::size_t total = static_cast<std::size_t>(n_[0] * n_[1] * n_[2]);
    labels_.assign(total, kFluidCell);
    // Cells the surface touches (triangle-box overlap against slightly enlarged cells).
    const Real grow = 1e-6 * cell_;
    const Vec3 half{0.5 * cell_ + grow, 0.5 * cell_ + grow, 0.5 * cell_ + grow};
    for (const auto& t : mesh_.triangles) {
      const Vec3 v[3] = {mesh_.vertices[t[0]], mesh_.vertices[t[1]], mesh_.vertices[t[2]]};
      long lo[3], hi[3];
      for (int a = 0; a < 3; ++a) {
        const Real a0 = std::min({v[0][a], v[1][a], v[2][a]}) - grow, a1 = std::max({v[0][a], v[1][a], v[2][a]}) + grow;
        lo[a] = std::max(0L, static_cast<long>(std::floor((a0 - origin_[a]) * inv_cell_)));
        hi[a] = std::min(n_[a] - 1, static_cast<long>(std::floor((a1 - origin_[a]) * inv_cell_)));
      }
      for (long k = lo[2]; k <= hi[2]; ++k)
        for (long j = lo[1]; j <= hi[1]; ++j)
          for (long i = lo[0]; i <= hi[0]; ++i) {
            const std::size_t id = index(i, j, k);
            if (labels_[id] == kSurfaceCell) continue;
            if (triangle_box_overlap(cell_center(i, j, k), half, v)) labels_[id] = kSurfaceCell;
          }
    }
    // The other cells in connected components (faces shared), one inside test per component.
    std::vector<std::int32_t> component(total, -1);
    std::vector<Vec3> representative;
    std::vector<std::size_t> stack;
    for (std::size_t start = 0; start < total; ++start) {
      if (labels_[start] == kSurfaceCell || component[start] >= 0) continue;
      const auto c = static_cast<std::int32_t>(representative.size());
      const long i0 = static_cast<long>(start % static_cast<std::size_t>(n_[0]));
      const long j0 = static_cast<long>((start / static_cast<std::size_t>(n_[0])) % static_cast<std::size_t>(n_[1]));
      const long k0 = static_cast<long>(start / static_cast<std::size_t>(n_[0] * n_[1]));
      representative.push_back(cell_center(i0, j0, k0));
      if (d_ == 2) representative.back()[2] = 0.0;
      component[start] = c;
      stack.assign(1, start);
      while (!stack.empty()) {
        const std::size_t id = stack.back();
        stack.pop_back();
        const long i = static_cast<long>(id % static_cast<std::size_t>(n_[0]));
        const long j = static_cast<long>((id / static_cast<std::size_t>(n_[0])) % static_cast<std::size_t>(n_[1]));
        const long k = static_cast<long>(id / static_cast<std::size_t>(n_[0] * n_[1]));
        const long nb[6][3] = {{i - 1, j, k}, {i + 1, j, k}, {i, j - 1, k}, {i, j + 1, k}, {i, j, k - 1}, {i, j, k + 1}};
        for (const auto& m : nb) {
          if (m[0] < 0 || m[1] < 0 || m[2] < 0 || m[0] >= n_[0] || m[1] >= n_[1] || m[2] >= n_[2]) continue;
          const std::size_t nid = index(m[0], m[1], m[2]);
          if (labels_[nid] == kSurfaceCell || component[nid] >= 0) continue;
          component[nid] = c;
          stack.push_back(nid);
        }
      }
    }
    const std::vector<std::uint8_t> inside = inside_points(mesh_, representative, true);
    surface_cells_ = 0;
    for (std::size_t id = 0; id < total; ++id) {
      if (labels_[id] == kSurfaceCell) {
        ++surface_cells_;
        continue;
      }
      labels_[id] = (inside[static_cast<std::size_t>(component[id])] != 0) == solid_ ? kMaterialCell : kFluidCell;
    }
    // The signed distance at the corners of the surface cells.
    node_n_[0] = n_[0] + 1, node_n_[1] = n_[1] + 1, node_n_[2] = d_ == 3 ? n_[2] + 1 : 1;
    node_phi_.assign(static_cast<std::size_t>(node_n_[0] * node_n_[1] * node_n_[2]), -INFINITY);
    std::vector<std::size_t> needed;
    std::vector<std::uint8_t> mark(node_phi_.size(), 0);
    for (long k = 0; k < n_[2]; ++k)
      for (long j = 0; j < n_[1]; ++j)
        for (long i = 0; i < n_[0]; ++i) {
          if (labels_[index(i, j, k)] != kSurfaceCell) continue;
          for (long dk = 0; dk <= (d_ == 3 ? 1 : 0); ++dk)
            for (long dj = 0; dj <= 1; ++dj)
              for (long di = 0; di <= 1; ++di) {
                const std::size_t nid = node_index(i + di, j + dj, k + dk);
                if (!mark[nid]) mark[nid] = 1, needed.push_back(nid);
              }
        }
    const auto count = static_cast<std::ptrdiff_t>(needed.size());
#pragma omp parallel for schedule(dynamic, 256)
    for (std::ptrdiff_t m = 0; m < count; ++m) {
      const std::size_t nid = needed[static_cast<std::size_t>(m)];
      const long i = static_cast<long>(nid % static_cast<std::size_t>(node_n_[0]));
      const long j = static_cast<long>((nid / static_cast<std::size_t>(node_n_[0])) % static_cast<std::size_t>(node_n_[1]));
      const long k = static_cast<long>(nid / static_cast<std::size_t>(node_n_[0] * node_n_[1]));
      const Vec3 x = node_position(i, j, k);
      const Nearest near = nearest(x);
      const Real dist = norm(x - near.point);
      const Real phi_mesh = near.side < 0.0 ? -dist : dist;  // > 0 outside the mesh
      const Real phi = solid_ ? phi_mesh : -phi_mesh;
      float f = static_cast<float>(phi);
      if (static_cast<Real>(f) > phi) f = std::nextafter(f, -INFINITY);
      node_phi_[nid] = f;
    }
    node_queries_ = needed.size();
  }

  std::size_t index(long i, long j, long k) const {
    return static_cast<std::size_t>(i + n_[0] * (j + n_[1] * k));
  }
  Vec3 cell_center(long i, long j, long k) const {
    return {origin_[0] + (static_cast<Real>(i) + 0.5) * cell_, origin_[1] + (static_cast<Real>(j) + 0.5) * cell_,
            origin_[2] + (static_cast<Real>(k) + 0.5) * cell_};
  }
  std::size_t node_index(long i, long j, long k) const {
    return static_cast<std::size_t>(i + node_n_[0] * (j + node_n_[1] * k));
  }
  Vec3 node_position(long i, long j, long k) const {
    return {origin_[0] + static_cast<Real>(i) * cell_, origin_[1] + static_cast<Real>(j) * cell_,
            d_ == 3 ? origin_[2] + static_cast<Real>(k) * cell_ : 0.0};
  }
  std::uint8_t cell_label(const Vec3& q, long (&c)[3]) const {
    c[0] = c[1] = c[2] = 0;
    for (int a = 0; a < d_; ++a) {
      const Real f = std::floor((q[a] - origin_[a]) * inv_cell_);
      if (!(f >= 0.0 && f < static_cast<Real>(n_[a]))) return solid_ ? kFluidCell : kMaterialCell;
      c[a] = static_cast<long>(f);
    }
    return labels_[index(c[0], c[1], c[2])];
  }

  bool solid_;
  int d_;
  Real orientation_ = 1.0;  // +1: the mesh's normals point out of its inside
  std::size_t source_triangles_ = 0, segments_ = 0;
  TriangleMesh mesh_;  // 3D: the mesh; 2D: the prism of its cut
  std::unique_ptr<SurfaceDistance> distance_;
  std::vector<Vec3> face_normal_, edge_normal_, vertex_normal_;
  Vec3 sphere_center_{};
  Real sphere_radius2_ = 0.0;
  Vec3 origin_{};
  long n_[3] = {0, 0, 0};
  Real cell_ = 0.0, inv_cell_ = 0.0;
  std::vector<std::uint8_t> labels_;
  std::size_t surface_cells_ = 0;
  long node_n_[3] = {0, 0, 0};
  std::vector<float> node_phi_;  // the cells' corners; -inf where not needed
  std::size_t node_queries_ = 0;
};

// ---- the guard -------------------------------------------------------------------------------

struct GuardedBody {
  std::size_t index;  // in scene.bodies (and in the states)
  std::string name;
  std::unique_ptr<Shape> shape;
};

class BodyGuard final : public PenetrationGuard {
 public:
  BodyGuard(std::vector<GuardedBody> bodies, Real tolerance, int d)
      : bodies_(std::move(bodies)), tolerance_(tolerance), tolerance2_(tolerance * tolerance), d_(d) {}

  std::size_t correct(ParticleSet& ps, const std::vector<BodyState>& states) override {
    for (const auto& b : bodies_)
      if (b.index >= states.size())
        throw std::invalid_argument("penetration guard: " + std::to_string(states.size()) + " body states for body " +
                                    std::to_string(b.index) + " (\"" + b.name + "\")");
    const auto n = static_cast<std::ptrdiff_t>(ps.size());
    std::size_t corrected = 0;
    Real deepest2 = 0.0;
#pragma omp parallel for schedule(dynamic, 512) reduction(+ : corrected) reduction(max : deepest2)
    for (std::ptrdiff_t i = 0; i < n; ++i) {
      const auto u = static_cast<std::size_t>(i);
      if (!is_fluid(ps.kind[u])) continue;
      Vec3 x{ps.x[u], ps.y[u], ps.z[u]};
      bool moved = false;
      for (const auto& b : bodies_) {
        const BodyState& st = states[b.index];
        Vec3 q = st.to_reference(x);
        if (d_ == 2) q[2] = 0.0;
        Vec3 c, nr;
        if (!b.shape->penetration(q, c, nr)) continue;
        const Vec3 depth = q - c;
        if (dot(depth, depth) <= tolerance2_) continue;  // not yet past the wall layer's mid-line
        deepest2 = std::max(deepest2, dot(depth, depth));
        // Back along the normal to the tolerance depth, no further: the least move that stops
        // the particle going deeper. Putting it out at the surface + l0/2 moved particles that
        // sat in the notches of a turning lattice body (0.5-0.6 l0 below the mesh surface) by
        // about l0, onto a fluid neighbour, and the pair's pressure and collision then kicked
        // both (the 2D pump slice's blow-up, docs/pump.md).
        x = st.place(c - nr * tolerance_);
        if (d_ == 2) x[2] = 0.0;
        const auto& r = st.rotation;
        Vec3 nw{r[0] * nr[0] + r[1] * nr[1] + r[2] * nr[2], r[3] * nr[0] + r[4] * nr[1] + r[5] * nr[2],
                r[6] * nr[0] + r[7] * nr[1] + r[8] * nr[2]};
        if (d_ == 2) nw[2] = 0.0;
        const Vec3 vb = st.velocity_at(x);
        Vec3 v{ps.vx[u], ps.vy[u], ps.vz[u]};
        const Real vn = dot(v - vb, nw);
        v = v - nw * vn;
        ps.vx[u] = v[0];
        ps.vy[u] = v[1];
        ps.vz[u] = d_ == 2 ? ps.vz[u] : v[2];
        moved = true;
      }
      if (moved) {
        ps.x[u] = x[0];
        ps.y[u] = x[1];
        ps.z[u] = x[2];
        ++corrected;
      }
    }
    deepest_ = std::sqrt(deepest2);
    return corrected;
  }
  Real deepest() const override { return deepest_; }

  std::vector<std::string> describe() const override {
    std::vector<std::string> lines;
    for (const auto& b : bodies_) lines.push_back(b.name + ": " + b.shape->describe());
    return lines;
  }

 private:
  std::vector<GuardedBody> bodies_;
  Real tolerance_;   // depth below the surface that a particle is held at
  Real tolerance2_;  // squared depth below the surface that counts as a penetration
  int d_;
  Real deepest_ = 0.0;  // of the last correct()
};

}  // namespace

std::unique_ptr<PenetrationGuard> make_penetration_guard(const Scene& scene) {
  return make_penetration_guard(scene, kDefaultPenetrationTolerance);
}

std::unique_ptr<PenetrationGuard> make_penetration_guard(const Scene& scene, Real tolerance) {
  const int d = scene.simulation.dimension;
  const Real l0 = scene.simulation.spacing;
  std::vector<GuardedBody> bodies;
  for (std::size_t i = 0; i < scene.bodies.size(); ++i) {
    const BodySpec& b = scene.bodies[i];
    if (!b.moves()) continue;
    const WallSpec& w = b.geometry;
    const std::string key = "body[" + std::to_string(i) + "]";
    GuardedBody g{i, b.name, nullptr};
    if (is_primitive(w.shape)) {
      g.shape = std::make_unique<PrimitiveShape>(primitive_geometry(w, d));
    } else if (w.shape == ShapeKind::Mesh && w.mesh) {
      const TriangleMesh mesh = load_scene_mesh(*w.mesh, d, key);
      g.shape = std::make_unique<MeshShapeGuard>(mesh, w.mesh->role != Role::Container, l0, d, w.mesh->path.string(), key);
    } else {
      throw InputError(scene.file_label(), key + ".shape", "\"" + std::string(name_of(w.shape)) + "\" cannot be a body");
    }
    bodies.push_back(std::move(g));
  }
  if (bodies.empty()) return nullptr;
  return std::make_unique<BodyGuard>(std::move(bodies), tolerance * l0, d);
}

}  // namespace ringflow::geometry
