#include "geometry/scene_meshes.hpp"

#include <cmath>
#include <cstdio>
#include <iomanip>
#include <sstream>

#include "geometry/inside.hpp"
#include "geometry/voxel_cache.hpp"
#include "geometry/voxelise.hpp"
#include "sim/scene_builder.hpp"

namespace ringflow::geometry {

Placement placement_of(const MeshShape& m, int dimension) {
  Placement p;
  p.scale = metres_per(m.units) * m.scale;
  p.translate = m.translate;
  p.rotate_axis = dimension == 2 ? Vec3{0.0, 0.0, 1.0} : m.rotate_axis;
  p.rotate_angle_deg = m.rotate_angle;
  p.rotate_center = m.rotate_center;
  return p;
}

void lay_slice(TriangleMesh& mesh, const Vec3& normal, Real offset) {
  const Real len = std::sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]);
  const Vec3 n{normal[0] / len, normal[1] / len, normal[2] / len};
  const Vec3 axis{n[1], -n[0], 0.0};  // n x z
  const Real s = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1]);
  Placement p;
  if (s > 1e-15) {
    p.rotate_axis = axis;
    p.rotate_angle_deg = std::atan2(s, n[2]) * 180.0 / M_PI;
  } else if (n[2] < 0.0) {
    p.rotate_axis = {1.0, 0.0, 0.0};
    p.rotate_angle_deg = 180.0;
  }
  p.translate = {0.0, 0.0, -offset};
  apply_placement(mesh, p);
}

namespace {

std::string slice_key(const MeshShape& m, int dimension) {
  if (dimension != 2) return "";
  std::ostringstream os;
  os << std::setprecision(17) << " slice=" << m.slice_normal[0] << "," << m.slice_normal[1] << "," << m.slice_normal[2]
     << ":" << m.slice_offset;
  return os.str();
}

struct Loaded {
  TriangleMesh mesh;
  MeshReport report;
};

Loaded load_closed(const MeshRequest& q) {
  Loaded l;
  l.mesh = load_scene_mesh(*q.shape, q.dimension, q.key);
  l.report = analyse(l.mesh);
  require_closed(l.report, q.shape->path.string(), q.key + ".mesh");
  return l;
}

MeshParticles build_particles(const MeshRequest& q) {
  const MeshShape& m = *q.shape;
  VoxelOptions o;
  o.spacing = q.spacing;
  o.dimension = q.dimension;
  o.radius = q.radius;
  o.role = q.fill ? Role::Container : m.role;
  o.fill = q.fill;
  const std::filesystem::path cache_dir = default_cache_dir();
  const std::string key = cache_key(m.path, placement_of(m, q.dimension), o) + slice_key(m, q.dimension);
  std::optional<Voxels> v = cache_load(cache_dir, key);
  if (!v) {
    const Loaded l = load_closed(q);
    v = voxelise(l.mesh, l.report, o, m.path.string(), q.key + ".mesh");
    cache_store(cache_dir, key, *v, o);
  }
  MeshParticles out;
  out.position = std::move(v->position);
  out.kind = std::move(v->kind);
  return out;
}

std::vector<std::uint8_t> build_excluded(const MeshRequest& q, const std::vector<Vec3>& points) {
  const Loaded l = load_closed(q);
  std::vector<std::uint8_t> flags = inside_points(l.mesh, points, l.report.oriented);
  if (q.shape->role == Role::Container)
    for (auto& f : flags) f = !f;
  return flags;
}
}  // namespace

TriangleMesh load_scene_mesh(const MeshShape& shape, int dimension, const std::string& key) {
  ImportResult r = import_mesh(shape.path, placement_of(shape, dimension), key + ".mesh");
  if (r.degenerate_dropped > 0)
    std::fprintf(stderr, "%s: %s.mesh: warning: dropped %zu degenerate triangles (zero area or repeated vertices)\n",
                 shape.path.c_str(), key.c_str(), r.degenerate_dropped);
  if (dimension == 2) lay_slice(r.mesh, shape.slice_normal, shape.slice_offset);
  return std::move(r.mesh);
}

MeshBuilder scene_mesh_builder() {
  MeshBuilder b;
  b.particles = build_particles;
  b.excluded = build_excluded;
  return b;
}

}  // namespace ringflow::geometry
