#include "sim/scene_builder.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace ringflow {

int dummy_layers_for_radius(Real radius_in_spacings) {
  // Layers sit 1, 2, ... spacings behind the wall layer; a layer at exactly r_max has zero weight.
  return std::max(0, static_cast<int>(std::ceil(radius_in_spacings - 1e-9)) - 1);
}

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

// An open box: floor and side walls. Along each axis the points are the interior lattice
// min + (i + 1/2) l0 and the layers min - (k + 1/2) l0 and max + (k + 1/2) l0 outside the faces
// (none above the top: the box is open), so the first layer sits l0/2 outside every inner face
// even when the box is not a whole number of spacings. The depth of a point is its largest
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

BuiltScene build_scene(const Scene& scene) {
  BuiltScene out;
  const Real l0 = scene.simulation.spacing;
  const int d = scene.simulation.dimension;
  const int layers = 1 + dummy_layers_for_radius(scene.mps.largest_radius());

  out.fluid_min = scene.fluid_regions.front().min;
  out.fluid_max = scene.fluid_regions.front().max;
  for (const auto& fr : scene.fluid_regions) {
    add_fluid_box(out.particles, fr, l0, d);
    for (int a = 0; a < 3; ++a) {
      out.fluid_min[a] = std::min(out.fluid_min[a], fr.min[a]);
      out.fluid_max[a] = std::max(out.fluid_max[a], fr.max[a]);
    }
  }
  for (const auto& w : scene.walls) {
    add_tank(out.particles, w, l0, d, layers);
    out.tanks.push_back({w.min, w.max, layers * l0});
  }

  // Expected maximum speed: free fall over the fluid's height along gravity.
  const Vec3& g = scene.fluid.gravity;
  const Real g_norm = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
  if (g_norm > 0.0) {
    Real lo = INFINITY, hi = -INFINITY;
    const ParticleSet& ps = out.particles;
    for (std::size_t i = 0; i < ps.size(); ++i) {
      if (!is_fluid(ps.kind[i])) continue;
      const Real h = -(g[0] * ps.x[i] + g[1] * ps.y[i] + g[2] * ps.z[i]) / g_norm;  // height along -g
      lo = std::min(lo, h);
      hi = std::max(hi, h);
    }
    // The fluid's top surface is half a spacing above its highest particle.
    const Real height = std::isfinite(lo) ? hi - lo + 0.5 * l0 : 0.0;
    out.expected_max_speed = std::sqrt(2.0 * g_norm * height);
  }
  return out;
}

}  // namespace ringflow
