#include "sim/scene_builder.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <unistd.h>
#include <numbers>
#include <unordered_map>
#include <variant>
#include <vector>

#include "model/motions.hpp"
#include "model/shapes.hpp"

namespace ringflow {

int dummy_layers_for_radius(Real radius_in_spacings) {
  // Layers sit 1, 2, ... spacings behind the wall layer; a layer at exactly r_max has zero weight.
  return std::max(0, static_cast<int>(std::ceil(radius_in_spacings - 1e-9)) - 1);
}

namespace {
// MemAvailable of /proc/meminfo, else the physical memory.
double available_memory_bytes() {
  if (std::FILE* f = std::fopen("/proc/meminfo", "r")) {
    char line[256];
    while (std::fgets(line, sizeof line, f)) {
      unsigned long long kb = 0;
      if (std::sscanf(line, "MemAvailable: %llu kB", &kb) == 1) {
        std::fclose(f);
        return static_cast<double>(kb) * 1024.0;
      }
    }
    std::fclose(f);
  }
  return static_cast<double>(sysconf(_SC_PHYS_PAGES)) * static_cast<double>(sysconf(_SC_PAGE_SIZE));
}

const MeshBuilder& require_mesh_builder(const MeshBuilder& b, const Scene& scene, const std::string& key) {
  if (!b.particles || !b.excluded)
    throw InputError(scene.file_label(), key + ".mesh", "mesh shapes need the geometry library (the ringflow executable has it)");
  return b;
}

// Removes the fluid particles within l0/2 of a wall or dummy particle or of an earlier fluid
// particle (overlapping regions), and within 0.8 l0 of a body particle (a body on rings or off
// the lattice meets the fluid's lattice there: on a shared lattice they are l0 apart), through a
// hash grid of cell l0.
void drop_close_fluid(ParticleSet& ps, Real l0) {
  struct KeyHash {
    std::size_t operator()(const std::array<long, 3>& k) const {
      return static_cast<std::size_t>(k[0] * 73856093L ^ k[1] * 19349663L ^ k[2] * 83492791L);
    }
  };
  std::unordered_map<std::array<long, 3>, std::vector<std::uint32_t>, KeyHash> grid;
  auto cell = [l0](Real x, Real y, Real z) {
    return std::array<long, 3>{static_cast<long>(std::floor(x / l0)), static_cast<long>(std::floor(y / l0)),
                               static_cast<long>(std::floor(z / l0))};
  };
  std::vector<std::uint8_t> drop(ps.size(), 0);
  auto close_to_any = [&](std::size_t i) {
    const auto c = cell(ps.x[i], ps.y[i], ps.z[i]);
    for (long dz = -1; dz <= 1; ++dz)
      for (long dy = -1; dy <= 1; ++dy)
        for (long dx = -1; dx <= 1; ++dx) {
          const auto it = grid.find({c[0] + dx, c[1] + dy, c[2] + dz});
          if (it == grid.end()) continue;
          for (auto j : it->second) {
            const Real ex = ps.x[i] - ps.x[j], ey = ps.y[i] - ps.y[j], ez = ps.z[i] - ps.z[j];
            const Real limit2 = ps.body[j] >= 0 ? 0.64 * l0 * l0 : 0.25 * l0 * l0;
            if (ex * ex + ey * ey + ez * ez < limit2) return true;
          }
        }
    return false;
  };
  for (std::size_t i = 0; i < ps.size(); ++i)
    if (!is_fluid(ps.kind[i])) grid[cell(ps.x[i], ps.y[i], ps.z[i])].push_back(static_cast<std::uint32_t>(i));
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (!is_fluid(ps.kind[i])) continue;
    if (close_to_any(i)) drop[i] = 1;
    else grid[cell(ps.x[i], ps.y[i], ps.z[i])].push_back(static_cast<std::uint32_t>(i));
  }
  ps.remove_flagged(drop);
}
}  // namespace

namespace {
int lattice_count(Real length, Real l0) { return static_cast<int>(std::floor(length / l0 + 1e-9)); }

void add_fluid_box(ParticleSet& ps, const FluidRegion& fr, Real l0, int d) {
  const int nx = lattice_count(fr.max[0] - fr.min[0], l0);
  const int ny = lattice_count(fr.max[1] - fr.min[1], l0);
  const int nz = d == 3 ? lattice_count(fr.max[2] - fr.min[2], l0) : 1;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const Vec3 p{fr.min[0] + (i + 0.5) * l0, fr.min[1] + (j + 0.5) * l0,
                     d == 3 ? fr.min[2] + (k + 0.5) * l0 : 0.0};
        ps.add(p, ParticleKind::Fluid);
      }
}

// A cylinder or annulus of fluid on the global lattice (i + 1/2) l0 (where mesh walls lie):
// inner_radius <= r < outer_radius from the axis, within length / 2 along it (3D).
void add_fluid_round(ParticleSet& ps, const FluidRegion& fr, Real l0, int d) {
  const AnnulusGeometry region = round_region_geometry(fr, d);
  long lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  for (int a = 0; a < d; ++a) {
    lo[a] = static_cast<long>(std::ceil(fr.min[a] / l0 - 0.5));
    hi[a] = static_cast<long>(std::floor(fr.max[a] / l0 - 0.5));
  }
  for (long k = lo[2]; k <= hi[2]; ++k)
    for (long j = lo[1]; j <= hi[1]; ++j)
      for (long i = lo[0]; i <= hi[0]; ++i) {
        const Vec3 p{(static_cast<Real>(i) + 0.5) * l0, (static_cast<Real>(j) + 0.5) * l0,
                     d == 3 ? (static_cast<Real>(k) + 0.5) * l0 : 0.0};
        if (region.holds(p)) ps.add(p, ParticleKind::Fluid);
      }
}

// 2D fluid on concentric rings (placement = "rings"): radii outer - (k + 1/2) l0 down to the
// inner radius, round(2 pi r / l0) particles on each (a centre particle when r < l0/4 is left).
// Ring walls sit at the same radial spacing, so no fluid particle is closer to them than l0.
void add_fluid_rings(ParticleSet& ps, const FluidRegion& fr, Real l0) {
  for (int k = 0;; ++k) {
    const Real r = fr.outer_radius - (k + 0.5) * l0;
    if (r <= fr.inner_radius) break;
    if (r < 0.25 * l0) {
      ps.add({fr.center[0], fr.center[1], 0.0}, ParticleKind::Fluid);
      break;
    }
    const int count = std::max(1, static_cast<int>(std::lround(2.0 * std::numbers::pi * r / l0)));
    const Real offset = 0.5 * (k % 2);  // stagger neighbouring rings
    for (int m = 0; m < count; ++m) {
      const Real phi = 2.0 * std::numbers::pi * (m + offset) / count;
      ps.add({fr.center[0] + r * std::cos(phi), fr.center[1] + r * std::sin(phi), 0.0}, ParticleKind::Fluid);
    }
  }
}

// A box or cylinder wall on the global lattice, as a mesh wall: a solid gets the wall layer
// (depth < l0) and dummies (depth < depth_max) inside, a container outside.
void add_primitive_wall(ParticleSet& ps, const WallSpec& w, Real l0, int d, Real depth_max, std::int32_t body) {
  const PrimitiveGeometry shape = primitive_geometry(w, d);
  Vec3 mn, mx;
  std::visit([&](const auto& g) { g.bounds(mn, mx); }, shape);
  const bool solid = w.role == Role::Solid;
  const Real margin = solid ? 0.0 : depth_max;
  long lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  for (int a = 0; a < d; ++a) {
    lo[a] = static_cast<long>(std::ceil((mn[a] - margin) / l0 - 0.5));
    hi[a] = static_cast<long>(std::floor((mx[a] + margin) / l0 - 0.5));
  }
  for (long k = lo[2]; k <= hi[2]; ++k)
    for (long j = lo[1]; j <= hi[1]; ++j)
      for (long i = lo[0]; i <= hi[0]; ++i) {
        const Vec3 p{(static_cast<Real>(i) + 0.5) * l0, (static_cast<Real>(j) + 0.5) * l0,
                     d == 3 ? (static_cast<Real>(k) + 0.5) * l0 : 0.0};
        const Real s = std::visit([&](const auto& g) { return g.signed_distance(p); }, shape);
        const Real depth = solid ? -s : s;
        // A point on the surface (a face on the lattice) is wall: without it that face would
        // have only dummies, which carry no pressure, and the fluid would go through.
        const Real tie = 1e-9 * l0;
        if (depth < -tie || depth >= depth_max - tie) continue;
        ps.add(p, depth < l0 - tie ? ParticleKind::Wall : ParticleKind::Dummy, body);
      }
}

// 2D round walls on concentric rings (placement = "rings"): behind each round surface of radius
// R, layers at R -+ (k + 1/2) l0 on the material side (the wall layer k = 0, dummies deeper, down
// to depth_max), each with round(2 pi r / l0) evenly spaced particles: no staircase, so a
// rotating wall presents the same surface at every angle.
void add_ring_wall(ParticleSet& ps, const WallSpec& w, Real l0, Real depth_max, std::int32_t body) {
  struct Surface {
    Real radius;
    int side;  // +1: material outside (a container's wall), -1: inside (a solid)
  };
  std::vector<Surface> surfaces;
  if (w.shape == ShapeKind::Annulus) surfaces = {{w.inner_radius, -1}, {w.outer_radius, +1}};
  else surfaces = {{w.radius, w.role == Role::Solid ? -1 : +1}};
  for (const Surface& sf : surfaces)
    for (int k = 0;; ++k) {
      const Real depth = (k + 0.5) * l0;
      if (depth >= depth_max) break;
      const Real r = sf.radius + sf.side * depth;
      if (r < 0.25 * l0) {  // the centre of a thin solid
        if (r > -0.5 * l0) ps.add({w.center[0], w.center[1], 0.0}, k == 0 ? ParticleKind::Wall : ParticleKind::Dummy, body);
        break;
      }
      const int count = std::max(3, static_cast<int>(std::lround(2.0 * std::numbers::pi * r / l0)));
      for (int m = 0; m < count; ++m) {
        const Real phi = 2.0 * std::numbers::pi * m / count;
        ps.add({w.center[0] + r * std::cos(phi), w.center[1] + r * std::sin(phi), 0.0},
               k == 0 ? ParticleKind::Wall : ParticleKind::Dummy, body);
      }
    }
}

// An open box: floor and side walls. Along each axis the points are the interior lattice
// min + (i + 1/2) l0 and the layers min - (k + 1/2) l0 and max + (k + 1/2) l0 outside the faces
// (none above the top: the box is open), so the first layer sits l0/2 outside every inner face
// (the faces across are on the lattice: tank_on_lattice). The depth of a point is its largest
// distance past a face (Chebyshev), which fills the corners; depth < l0 is the wall layer,
// deeper points are dummies.
struct AxisPoint {
  Real coordinate, depth;
};

std::vector<AxisPoint> axis_points(Real mn, Real mx, Real l0, int layers, bool upper_layers) {
  std::vector<AxisPoint> points;
  for (int k = layers - 1; k >= 0; --k) points.push_back({mn - (k + 0.5) * l0, (k + 0.5) * l0});
  const int n = lattice_count(mx - mn, l0);
  for (int i = 0; i < n; ++i) points.push_back({mn + (i + 0.5) * l0, 0.0});
  if (upper_layers)
    for (int k = 0; k < layers; ++k) points.push_back({mx + (k + 0.5) * l0, (k + 0.5) * l0});
  return points;
}

// A tank on the lattice: the upper inner faces across (x, and z in 3D) at min + n l0, n the whole
// spacings the inner extent holds. With a width that is not a whole number of spacings the interior
// lattice min + (i + 1/2) l0 would otherwise end up to 1.5 l0 short of the far wall's first layer:
// a hole at the floor's corner through which a particle falls (measured: the 0.2 m column at
// l0 = 16 mm, 12.5 spacings, lost its corner particle). The tank gets narrower by less than l0.
WallSpec tank_on_lattice(const WallSpec& w, Real l0, int d) {
  WallSpec t = w;
  for (int a : {0, 2}) {
    if (a == 2 && d != 3) continue;
    t.max[a] = w.min[a] + lattice_count(w.max[a] - w.min[a], l0) * l0;
  }
  return t;
}

void add_tank(ParticleSet& ps, const WallSpec& w, Real l0, int d, int layers) {
  const auto xs = axis_points(w.min[0], w.max[0], l0, layers, true);
  const auto ys = axis_points(w.min[1], w.max[1], l0, layers, false);
  const auto zs = d == 3 ? axis_points(w.min[2], w.max[2], l0, layers, true) : std::vector<AxisPoint>{{0.0, 0.0}};
  for (const auto& pz : zs)
    for (const auto& py : ys)
      for (const auto& px : xs) {
        const Real depth = std::max({px.depth, py.depth, pz.depth});
        if (depth <= 0.0) continue;  // inside the tank
        ps.add({px.coordinate, py.coordinate, pz.coordinate}, depth < l0 ? ParticleKind::Wall : ParticleKind::Dummy);
      }
}
}  // namespace

namespace {

// One build: the scene's fluid, walls and bodies laid into `out`, in this order (the fluid first,
// so that the walls and bodies can remove what lies in them).
class SceneBuild {
 public:
  SceneBuild(const Scene& scene, const std::vector<BodyState>& body_states, const MeshBuilder& meshes)
      : scene_(scene), meshes_(meshes), l0_(scene.simulation.spacing), d_(scene.simulation.dimension),
        operator_radius_(scene.operator_radius()), layers_(1 + dummy_layers_for_radius(operator_radius_)) {
    poses_ = body_states;
    if (poses_.size() != scene.bodies.size()) {  // no dynamics given: the bodies as written
      poses_.assign(scene.bodies.size(), BodyState{});
      for (std::size_t b = 0; b < scene.bodies.size(); ++b)
        poses_[b].reference_center = poses_[b].center = scene.bodies[b].motion.center;
    }
  }

  BuiltScene run() {
    check_particle_budget();
    for (std::size_t r = 0; r < scene_.fluid_regions.size(); ++r) add_fluid(scene_.fluid_regions[r], r);
    for (std::size_t k = 0; k < scene_.walls.size(); ++k) remove_fluid_in(scene_.walls[k], wall_key(k), nullptr);
    for (std::size_t b = 0; b < scene_.bodies.size(); ++b) remove_fluid_in(scene_.bodies[b].geometry, body_key(b), &poses_[b]);
    for (std::size_t k = 0; k < scene_.walls.size(); ++k) add_solid(scene_.walls[k], wall_key(k), -1);
    for (std::size_t b = 0; b < scene_.bodies.size(); ++b) add_body(b);
    if (off_lattice_) drop_close_fluid(out_.particles, l0_);
    if (out_.particles.count(ParticleKind::Fluid) == 0)
      throw InputError(scene_.file_label(), "fluid_region", "the fluid regions hold no fluid particle (inside the walls)");
    fluid_bounds();
    expected_speed();
    return std::move(out_);
  }

 private:
  // Refuses, before anything is allocated, a scene whose particles cannot fit in memory (a spacing
  // typed in the wrong unit): an upper estimate of the particle count from the bounding boxes of
  // the fluid regions and of the primitive walls and bodies with their layers, at the least a
  // particle costs with its neighbour list and pressure row (about 0.6 kB in 2D, 2 kB in 3D),
  // against the memory available. Mesh shapes are left to the voxeliser's own memory guard.
  void check_particle_budget() const {
    const Real margin = layers_ * l0_;
    auto lattice_points = [&](const Vec3& mn, const Vec3& mx, Real pad) {
      double count = 1.0;
      for (int a = 0; a < d_; ++a) count *= std::max(1.0, std::ceil((mx[a] - mn[a] + 2.0 * pad) / l0_));
      return count;
    };
    auto shape_points = [&](const WallSpec& w) {
      if (w.shape == ShapeKind::Mesh) return 0.0;
      Vec3 mn = w.min, mx = w.max;
      if (w.shape == ShapeKind::Cylinder || w.shape == ShapeKind::Annulus)
        round_bounds(w.center, w.axis, std::max(w.radius, w.outer_radius), w.length, d_, mn, mx);
      return lattice_points(mn, mx, margin);
    };
    double estimate = 0.0;
    for (const FluidRegion& fr : scene_.fluid_regions)
      if (fr.shape != ShapeKind::Mesh) estimate += lattice_points(fr.min, fr.max, 0.0);
    for (const WallSpec& w : scene_.walls) estimate += shape_points(w);
    for (const BodySpec& b : scene_.bodies) estimate += shape_points(b.geometry);
    const double bytes_per_particle = d_ == 2 ? 600.0 : 2000.0;
    const double available = available_memory_bytes();
    const double ids = 4.0e9;  // particle ids are 32-bit
    if (estimate * bytes_per_particle > available || estimate > ids) {
      char reason[320];
      std::snprintf(reason, sizeof reason,
                    "the scene would hold up to %.3g particles at spacing %g m (about %.3g GiB), more than %s "
                    "(%.3g GiB available); use a larger spacing",
                    estimate, l0_, estimate * bytes_per_particle / 1073741824.0,
                    estimate > ids ? "32-bit particle ids allow" : "this machine's memory", available / 1073741824.0);
      throw InputError(scene_.file_label(), "simulation.spacing", reason);
    }
  }

  static std::string wall_key(std::size_t k) { return "wall[" + std::to_string(k) + "]"; }
  static std::string body_key(std::size_t b) { return "body[" + std::to_string(b) + "]"; }

  MeshRequest request(const MeshShape& m, const std::string& key, bool fill) const {
    MeshRequest q;
    q.shape = &m;
    q.scene_file = scene_.file_label();
    q.key = key;
    q.fill = fill;
    q.spacing = l0_;
    q.dimension = d_;
    q.radius = operator_radius_;
    return q;
  }

  void add_fluid(const FluidRegion& fr, std::size_t r) {
    const bool round = fr.shape == ShapeKind::Cylinder || fr.shape == ShapeKind::Annulus;
    if (fr.mesh) {
      const std::string key = "fluid_region[" + std::to_string(r) + "]";
      const MeshParticles mp = require_mesh_builder(meshes_, scene_, key).particles(request(*fr.mesh, key, true));
      for (std::size_t i = 0; i < mp.position.size(); ++i)
        if (mp.kind[i] == static_cast<std::uint8_t>(ParticleKind::Fluid)) out_.particles.add(mp.position[i], ParticleKind::Fluid);
      off_lattice_ = true;
    } else if (round && fr.placement == ParticlePlacement::Rings) {
      add_fluid_rings(out_.particles, fr, l0_);
      off_lattice_ = true;
    } else if (round) {
      add_fluid_round(out_.particles, fr, l0_, d_);
      off_lattice_ = true;  // on the global lattice: drop points that coincide with other regions
    } else {
      add_fluid_box(out_.particles, fr, l0_, d_);
    }
  }

  // Fluid in walls and bodies: region points inside a solid or outside a container are no fluid.
  // Bodies are tested in their reference frame, at their initial pose.
  void remove_fluid_in(const WallSpec& w, const std::string& key, const BodyState* pose) {
    if (w.shape == ShapeKind::Tank) {
      // The fluid regions lie inside the tank as written (model/scene.cpp); a point past the face
      // the tank's walls stand at on the lattice (tank_on_lattice), closer than l0 to its first
      // layer, is no fluid.
      const WallSpec t = tank_on_lattice(w, l0_, d_);
      const ParticleSet& ps = out_.particles;
      std::vector<std::uint8_t> excluded(ps.size(), 0);
      const Real tie = 1e-9 * l0_;
      for (std::size_t i = 0; i < ps.size(); ++i)
        excluded[i] = ps.x[i] > t.max[0] - 0.5 * l0_ + tie || (d_ == 3 && ps.z[i] > t.max[2] - 0.5 * l0_ + tie);
      out_.particles.remove_flagged(excluded);
      return;
    }
    const ParticleSet& ps = out_.particles;
    auto reference_point = [&](std::size_t i) {
      const Vec3 p{ps.x[i], ps.y[i], ps.z[i]};
      return pose ? pose->to_reference(p) : p;
    };
    if (w.mesh) {
      std::vector<Vec3> points;
      points.reserve(ps.size());
      for (std::size_t i = 0; i < ps.size(); ++i) points.push_back(reference_point(i));
      const auto flags = require_mesh_builder(meshes_, scene_, key).excluded(request(*w.mesh, key, false), points);
      out_.particles.remove_flagged(flags);
      return;
    }
    std::vector<std::uint8_t> excluded(ps.size(), 0);
    const PrimitiveGeometry shape = primitive_geometry(w, d_);
    for (std::size_t i = 0; i < ps.size(); ++i) {
      const Vec3 q = reference_point(i);
      const Real sd = std::visit([&](const auto& g) { return g.signed_distance(q); }, shape);
      excluded[i] = w.role == Role::Solid ? sd < 0.0 : sd > 0.0;
    }
    out_.particles.remove_flagged(excluded);
  }

  // Walls and bodies: a wall layer and dummy layers down to the operator radius.
  void add_solid(const WallSpec& w, const std::string& key, std::int32_t body) {
    if (w.mesh) {
      const MeshParticles mp = require_mesh_builder(meshes_, scene_, key).particles(request(*w.mesh, key, false));
      for (std::size_t i = 0; i < mp.position.size(); ++i)
        out_.particles.add(mp.position[i], static_cast<ParticleKind>(mp.kind[i]), body);
      off_lattice_ = true;
    } else if (is_primitive(w.shape)) {
      const Real depth = (1.0 + operator_radius_) * l0_;
      if (w.placement == ParticlePlacement::Rings && w.shape != ShapeKind::Box) add_ring_wall(out_.particles, w, l0_, depth, body);
      else add_primitive_wall(out_.particles, w, l0_, d_, depth, body);
      off_lattice_ = true;
    } else {
      const WallSpec t = tank_on_lattice(w, l0_, d_);
      add_tank(out_.particles, t, l0_, d_, layers_);
      out_.tanks.push_back({t.min, t.max, layers_ * l0_});
    }
  }

  // A body: its particles built in its reference frame, placed at the initial pose.
  void add_body(std::size_t b) {
    const std::size_t first = out_.particles.size();
    add_solid(scene_.bodies[b].geometry, body_key(b), static_cast<std::int32_t>(b));
    BodyParticles info;
    info.first = first;
    info.count = out_.particles.size() - first;
    ParticleSet& ps = out_.particles;
    const Vec3& c = scene_.bodies[b].motion.center;
    for (std::size_t i = first; i < ps.size(); ++i) {
      // Reference coordinates as generated; the position at the initial pose.
      const Vec3 x = poses_[b].place({ps.qx[i], ps.qy[i], ps.qz[i]});
      ps.x[i] = x[0];
      ps.y[i] = x[1];
      ps.z[i] = x[2];
      const Vec3 v = poses_[b].velocity_at(x);
      ps.vx[i] = v[0];
      ps.vy[i] = v[1];
      ps.vz[i] = v[2];
      const Real ex = ps.qx[i] - c[0], ey = ps.qy[i] - c[1], ez = ps.qz[i] - c[2];
      info.max_radius = std::max(info.max_radius, std::sqrt(ex * ex + ey * ey + ez * ez));
      info.walls += is_wall(ps.kind[i]);
    }
    if (info.count == 0) throw InputError(scene_.file_label(), body_key(b), "the body holds no particle at this spacing");
    out_.bodies.push_back(info);
  }

  // Bounding box of the fluid: the regions' faces (boxes), the particles +- l0/2 (other shapes).
  void fluid_bounds() {
    out_.fluid_min = {INFINITY, INFINITY, INFINITY};
    out_.fluid_max = {-INFINITY, -INFINITY, -INFINITY};
    for (const auto& fr : scene_.fluid_regions)
      if (fr.shape == ShapeKind::Box)
        for (int a = 0; a < 3; ++a) {
          out_.fluid_min[a] = std::min(out_.fluid_min[a], fr.min[a]);
          out_.fluid_max[a] = std::max(out_.fluid_max[a], fr.max[a]);
        }
    for (std::size_t i = 0; i < out_.particles.size(); ++i) {
      if (!is_fluid(out_.particles.kind[i])) continue;
      const Real p[3] = {out_.particles.x[i], out_.particles.y[i], out_.particles.z[i]};
      for (int a = 0; a < d_; ++a) {
        out_.fluid_min[a] = std::min(out_.fluid_min[a], p[a] - 0.5 * l0_);
        out_.fluid_max[a] = std::max(out_.fluid_max[a], p[a] + 0.5 * l0_);
      }
    }
    for (int a = d_; a < 3; ++a) out_.fluid_min[a] = out_.fluid_max[a] = 0.0;
  }

  // Expected maximum speed: free fall over the fluid's height along gravity, or the fastest body
  // surface (docs/scene-format.md: the expected maximum speed).
  void expected_speed() {
    const Vec3& g = scene_.fluid.gravity;
    const Real g_norm = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    if (g_norm > 0.0) {
      Real lo = INFINITY, hi = -INFINITY;
      const ParticleSet& ps = out_.particles;
      for (std::size_t i = 0; i < ps.size(); ++i) {
        if (!is_fluid(ps.kind[i])) continue;
        const Real h = -(g[0] * ps.x[i] + g[1] * ps.y[i] + g[2] * ps.z[i]) / g_norm;  // height along -g
        lo = std::min(lo, h);
        hi = std::max(hi, h);
      }
      // The fluid's top surface is half a spacing above its highest particle.
      const Real height = std::isfinite(lo) ? hi - lo + 0.5 * l0_ : 0.0;
      out_.expected_max_speed = std::sqrt(2.0 * g_norm * height);
    }
    for (std::size_t b = 0; b < scene_.bodies.size(); ++b)
      out_.expected_max_speed =
          std::max(out_.expected_max_speed, max_surface_speed(scene_.bodies[b].motion, out_.bodies[b].max_radius));
  }

  const Scene& scene_;
  const MeshBuilder& meshes_;
  const Real l0_;
  const int d_;
  const Real operator_radius_;
  const int layers_;
  std::vector<BodyState> poses_;
  bool off_lattice_ = false;  // particles off the box lattice: drop fluid that comes too close
  BuiltScene out_;
};

}  // namespace

BuiltScene build_scene(const Scene& scene, const std::vector<BodyState>& body_states, const MeshBuilder& mesh_builder) {
  return SceneBuild(scene, body_states, mesh_builder).run();
}

}  // namespace ringflow
