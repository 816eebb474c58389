#include "geometry/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <optional>
#include <unordered_map>

#include "model/shapes.hpp"

namespace ringflow::geometry {

Real units_factor(const std::string& units) {
  if (const auto u = choice_from_name<LengthUnit>(units)) return metres_per(*u);
  throw std::invalid_argument("unknown units '" + units + "' (expected m, cm, mm or in)");
}

std::string Placement::key() const {
  std::ostringstream os;
  os << std::setprecision(17) << "scale=" << scale << " translate=" << translate[0] << "," << translate[1] << ","
     << translate[2] << " rotate=" << rotate_axis[0] << "," << rotate_axis[1] << "," << rotate_axis[2] << ":"
     << rotate_angle_deg << "@" << rotate_center[0] << "," << rotate_center[1] << "," << rotate_center[2];
  return os.str();
}

namespace {
Vec3 midpoint(const Vec3& a, const Vec3& b) { return {(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2}; }

struct VecHash {
  std::size_t operator()(const Vec3& v) const {
    std::size_t h = 1469598103934665603ull;
    for (Real c : v) {
      const Real z = c == 0.0 ? 0.0 : c;  // -0 and +0 weld
      std::uint64_t bits;
      std::memcpy(&bits, &z, sizeof bits);
      h = (h ^ bits) * 1099511628211ull;
    }
    return h;
  }
};
struct VecEq {
  bool operator()(const Vec3& a, const Vec3& b) const { return a[0] == b[0] && a[1] == b[1] && a[2] == b[2]; }
};
}  // namespace

std::size_t weld_and_clean(TriangleMesh& mesh) {
  // Vertices within 1e-9 of the bounding box's diagonal are one vertex: a closed mesh whose
  // shared vertices were stored with round-off differences (a pole written once per triangle,
  // 1e-17 m apart) stays closed. A grid of that cell size finds them: a match lies in the vertex's
  // cell or a neighbouring one.
  Vec3 lo{0.0, 0.0, 0.0}, hi{0.0, 0.0, 0.0};
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      lo[a] = i == 0 ? mesh.vertices[i][a] : std::min(lo[a], mesh.vertices[i][a]);
      hi[a] = i == 0 ? mesh.vertices[i][a] : std::max(hi[a], mesh.vertices[i][a]);
    }
  const Real diagonal = norm(hi - lo);
  const Real tolerance = diagonal > 0.0 ? 1e-9 * diagonal : 0.0;
  std::unordered_map<Vec3, std::uint32_t, VecHash, VecEq> cells;  // cell (integral coordinates) -> first vertex
  cells.reserve(mesh.vertices.size());
  std::vector<Vec3> welded;
  std::vector<std::uint32_t> remap(mesh.vertices.size());
  auto cell_of = [&](const Vec3& v) {
    Vec3 c;
    for (int a = 0; a < 3; ++a) c[a] = tolerance > 0.0 ? std::floor((v[a] - lo[a]) / tolerance) : v[a];
    return c;
  };
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    Vec3 v = mesh.vertices[i];
    for (auto& c : v)
      if (c == 0.0) c = 0.0;
    const Vec3 cell = cell_of(v);
    std::optional<std::uint32_t> match;
    const int reach = tolerance > 0.0 ? 1 : 0;
    for (int dx = -reach; dx <= reach && !match; ++dx)
      for (int dy = -reach; dy <= reach && !match; ++dy)
        for (int dz = -reach; dz <= reach && !match; ++dz) {
          const auto it = cells.find(Vec3{cell[0] + dx, cell[1] + dy, cell[2] + dz});
          if (it == cells.end()) continue;
          const Vec3& w = welded[it->second];
          if (std::abs(w[0] - v[0]) <= tolerance && std::abs(w[1] - v[1]) <= tolerance &&
              std::abs(w[2] - v[2]) <= tolerance)
            match = it->second;
        }
    if (!match) {
      match = static_cast<std::uint32_t>(welded.size());
      welded.push_back(v);
      cells.emplace(cell, *match);  // a second vertex in a cell (farther than the tolerance) is found by its own cell
    }
    remap[i] = *match;
  }
  std::size_t dropped = 0;
  std::vector<Triangle> kept;
  kept.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    const Triangle w{remap[t[0]], remap[t[1]], remap[t[2]]};
    if (w[0] == w[1] || w[1] == w[2] || w[0] == w[2]) {
      ++dropped;
      continue;
    }
    const Vec3 n = cross(welded[w[1]] - welded[w[0]], welded[w[2]] - welded[w[0]]);
    const Real longest = std::max({norm(welded[w[1]] - welded[w[0]]), norm(welded[w[2]] - welded[w[1]]),
                                   norm(welded[w[0]] - welded[w[2]])});
    // Zero area, or slivers whose area is at rounding level of their longest edge.
    if (!(norm(n) > 1e-12 * longest * longest)) {
      ++dropped;
      continue;
    }
    kept.push_back(w);
  }
  mesh.vertices = std::move(welded);
  mesh.triangles = std::move(kept);
  return dropped;
}

void apply_placement(TriangleMesh& mesh, const Placement& p) {
  // Rodrigues' rotation matrix.
  Vec3 k = p.rotate_axis;
  const Real kn = norm(k);
  Real R[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  if (p.rotate_angle_deg != 0.0) {
    if (!(kn > 0.0)) throw std::invalid_argument("rotation axis is zero");
    for (auto& c : k) c /= kn;
    const Real a = p.rotate_angle_deg * M_PI / 180.0, c = std::cos(a), s = std::sin(a), C = 1.0 - c;
    R[0][0] = c + k[0] * k[0] * C;
    R[0][1] = k[0] * k[1] * C - k[2] * s;
    R[0][2] = k[0] * k[2] * C + k[1] * s;
    R[1][0] = k[1] * k[0] * C + k[2] * s;
    R[1][1] = c + k[1] * k[1] * C;
    R[1][2] = k[1] * k[2] * C - k[0] * s;
    R[2][0] = k[2] * k[0] * C - k[1] * s;
    R[2][1] = k[2] * k[1] * C + k[0] * s;
    R[2][2] = c + k[2] * k[2] * C;
  }
  const bool rotate = p.rotate_angle_deg != 0.0;
  for (auto& v : mesh.vertices) {
    Vec3 x{v[0] * p.scale, v[1] * p.scale, v[2] * p.scale};
    if (rotate) {
      const Vec3 r = x - p.rotate_center;
      for (int i = 0; i < 3; ++i) x[i] = p.rotate_center[i] + R[i][0] * r[0] + R[i][1] * r[1] + R[i][2] * r[2];
    }
    for (int i = 0; i < 3; ++i) v[i] = x[i] + p.translate[i];
  }
  if (p.scale < 0.0)  // a mirror turns the orientation inside out
    for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
}

MeshReport analyse(const TriangleMesh& mesh) {
  MeshReport r;
  r.triangles = mesh.triangles.size();
  r.vertices = mesh.vertices.size();
  r.min = {INFINITY, INFINITY, INFINITY};
  r.max = {-INFINITY, -INFINITY, -INFINITY};
  for (const auto& v : mesh.vertices)
    for (int a = 0; a < 3; ++a) {
      r.min[a] = std::min(r.min[a], v[a]);
      r.max[a] = std::max(r.max[a], v[a]);
    }
  // Volume and centroid relative to the bounding-box centre (less cancellation).
  const Vec3 o{(r.min[0] + r.max[0]) / 2, (r.min[1] + r.max[1]) / 2, (r.min[2] + r.max[2]) / 2};
  Real vol6 = 0.0;
  Vec3 moment{0, 0, 0};
  for (const auto& t : mesh.triangles) {
    const Vec3 a = mesh.vertices[t[0]] - o, b = mesh.vertices[t[1]] - o, c = mesh.vertices[t[2]] - o;
    const Real v = dot(a, cross(b, c));
    vol6 += v;
    for (int i = 0; i < 3; ++i) moment[i] += v * (a[i] + b[i] + c[i]);
    r.area += 0.5 * norm(cross(b - a, c - a));
  }
  r.volume = vol6 / 6.0;
  for (int i = 0; i < 3; ++i) r.centroid[i] = o[i] + (vol6 != 0.0 ? moment[i] / (4.0 * vol6) : 0.0);

  // Edges: key (lo, hi) -> uses and the sum of directions (+1 lo->hi, -1 hi->lo).
  struct EdgeUse {
    int uses = 0, direction = 0;
  };
  std::unordered_map<std::uint64_t, EdgeUse> edges;
  edges.reserve(mesh.triangles.size() * 2);
  for (const auto& t : mesh.triangles)
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = t[e], b = t[(e + 1) % 3];
      const std::uint64_t key = (static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
      auto& u = edges[key];
      ++u.uses;
      u.direction += a < b ? 1 : -1;
    }
  for (const auto& [key, u] : edges) {
    const Vec3 m = midpoint(mesh.vertices[key >> 32], mesh.vertices[key & 0xffffffffu]);
    if (u.uses == 1) {
      ++r.boundary_edges;
      if (!r.hole_at || m < *r.hole_at) r.hole_at = m;  // deterministic choice
    } else if (u.uses > 2) {
      ++r.nonmanifold_edges;
      if (!r.problem_at) r.problem_at = m;
    } else if (u.direction != 0) {
      ++r.flipped_edges;
      if (!r.problem_at) r.problem_at = m;
    }
  }
  r.closed = !mesh.triangles.empty() && r.boundary_edges == 0 && r.nonmanifold_edges == 0;
  r.oriented = r.closed && r.flipped_edges == 0;
  return r;
}

void require_closed(const MeshReport& report, const std::string& file, const std::string& key) {
  if (report.boundary_edges > 0) {
    std::ostringstream os;
    os << std::setprecision(6) << "the mesh is not closed: " << report.boundary_edges
       << " hole edges (edges of a single triangle), one at (" << (*report.hole_at)[0] << ", " << (*report.hole_at)[1]
       << ", " << (*report.hole_at)[2] << ") m";
    throw InputError(file, key, os.str());
  }
  if (report.nonmanifold_edges > 0) {
    std::ostringstream os;
    os << std::setprecision(6) << "the mesh is not closed: " << report.nonmanifold_edges
       << " non-manifold edges (shared by more than two triangles), one at (" << (*report.problem_at)[0] << ", "
       << (*report.problem_at)[1] << ", " << (*report.problem_at)[2] << ") m";
    throw InputError(file, key, os.str());
  }
  // Closed, but with faces back to back: no inside, no particle.
  const Real extent = std::max({report.max[0] - report.min[0], report.max[1] - report.min[1], report.max[2] - report.min[2]});
  if (!(std::abs(report.volume) > 1e-9 * extent * extent * extent))
    throw InputError(file, key, "the mesh is closed but encloses no volume (its faces lie back to back)");
}

namespace {
void write_or_throw(std::ofstream& out, const std::filesystem::path& file) {
  if (!out) throw std::runtime_error(file.string() + ": cannot write the mesh file");
}
Vec3 unit_normal(const TriangleMesh& m, const Triangle& t) {
  Vec3 n = cross(m.vertices[t[1]] - m.vertices[t[0]], m.vertices[t[2]] - m.vertices[t[0]]);
  const Real l = norm(n);
  if (l > 0)
    for (auto& c : n) c /= l;
  return n;
}
}  // namespace

void write_stl_binary(const TriangleMesh& mesh, const std::filesystem::path& file, const std::string& name) {
  std::ofstream out(file, std::ios::binary);
  write_or_throw(out, file);
  char header[80] = {};
  std::snprintf(header, sizeof header, "binary STL %s", name.c_str());
  out.write(header, 80);
  const auto n = static_cast<std::uint32_t>(mesh.triangles.size());
  out.write(reinterpret_cast<const char*>(&n), 4);
  for (const auto& t : mesh.triangles) {
    float buf[12];
    const Vec3 nn = unit_normal(mesh, t);
    for (int i = 0; i < 3; ++i) buf[i] = static_cast<float>(nn[i]);
    for (int v = 0; v < 3; ++v)
      for (int i = 0; i < 3; ++i) buf[3 + 3 * v + i] = static_cast<float>(mesh.vertices[t[v]][i]);
    out.write(reinterpret_cast<const char*>(buf), sizeof buf);
    const std::uint16_t attr = 0;
    out.write(reinterpret_cast<const char*>(&attr), 2);
  }
  write_or_throw(out, file);
}

void write_stl_ascii(const TriangleMesh& mesh, const std::filesystem::path& file, const std::string& name) {
  std::ofstream out(file);
  write_or_throw(out, file);
  out << std::setprecision(9) << "solid " << name << "\n";
  for (const auto& t : mesh.triangles) {
    const Vec3 n = unit_normal(mesh, t);
    out << "  facet normal " << static_cast<float>(n[0]) << " " << static_cast<float>(n[1]) << " "
        << static_cast<float>(n[2]) << "\n    outer loop\n";
    for (int v = 0; v < 3; ++v) {
      const Vec3& p = mesh.vertices[t[v]];
      out << "      vertex " << static_cast<float>(p[0]) << " " << static_cast<float>(p[1]) << " "
          << static_cast<float>(p[2]) << "\n";
    }
    out << "    endloop\n  endfacet\n";
  }
  out << "endsolid " << name << "\n";
  write_or_throw(out, file);
}

void write_obj(const TriangleMesh& mesh, const std::filesystem::path& file) {
  std::ofstream out(file);
  write_or_throw(out, file);
  out << std::setprecision(9);
  for (const auto& v : mesh.vertices)
    out << "v " << static_cast<float>(v[0]) << " " << static_cast<float>(v[1]) << " " << static_cast<float>(v[2]) << "\n";
  for (const auto& t : mesh.triangles) out << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
  write_or_throw(out, file);
}

namespace {
std::uint64_t fnv1a(const char* data, std::size_t n, std::uint64_t h = 1469598103934665603ull) {
  for (std::size_t i = 0; i < n; ++i) h = (h ^ static_cast<unsigned char>(data[i])) * 1099511628211ull;
  return h;
}
std::string hex(std::uint64_t h) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}
}  // namespace

std::string file_hash(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(file.string() + ": cannot read");
  std::uint64_t h = 1469598103934665603ull;
  std::vector<char> buf(1 << 16);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    h = fnv1a(buf.data(), static_cast<std::size_t>(in.gcount()), h);
  }
  return hex(h);
}

std::string text_hash(const std::string& text) { return hex(fnv1a(text.data(), text.size())); }

}  // namespace ringflow::geometry
