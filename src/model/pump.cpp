#include "model/pump.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <vector>

namespace ringflow {

namespace {
Real rad(Real deg) { return deg * std::numbers::pi / 180.0; }
}  // namespace

std::optional<PumpProblem> check_pump(const PumpParams& p) {
  auto problem = [](const char* key, const char* reason) { return std::optional<PumpProblem>{PumpProblem{key, reason}}; };
  if (p.blades < 1) return problem("blades", "must be at least 1");
  if (!(p.hub_radius > 0.0)) return problem("hub_radius", "must be positive");
  if (!(p.impeller_radius > p.hub_radius)) return problem("impeller_radius", "must exceed the hub radius");
  if (!(p.length > 0.0)) return problem("length", "must be positive");
  if (!(p.blade_thickness > 0.0)) return problem("blade_thickness", "must be positive");
  if (!(p.clearance >= 0.0)) return problem("clearance", "must not be negative");
  if (!(p.eccentricity >= 0.0)) return problem("eccentricity", "must not be negative");
  if (!(std::abs(p.blade_angle) <= 75.0)) return problem("blade_angle", "must lie within [-75, 75] degrees");
  if (!(p.impeller_radius + p.eccentricity < p.casing_radius))
    return problem("casing_radius", "the impeller (radius + eccentricity) must fit inside the casing");
  // Blades may not touch each other on the hub: their roots take 2 asin(t / 2 r_h) each.
  if (!(p.blade_thickness < 2.0 * p.hub_radius) ||
      !(p.blades * 2.0 * std::asin(p.blade_thickness / (2.0 * p.hub_radius)) < 1.6 * std::numbers::pi))
    return problem("blade_thickness", "the blades overlap on the hub (too many or too thick)");
  if (p.hub_segments < 8 || p.blade_segments < 1 || p.casing_segments < 8) return problem("segments", "too few facets");
  return std::nullopt;
}

Real blade_psi(const PumpParams& p, Real r) {
  return rad(p.blade_angle) * (r - p.hub_radius) / (p.impeller_radius - p.hub_radius);
}

Real blade_turn(const PumpParams& p, Real r) {
  // Simpson's rule on dtheta/dr = tan(psi(r)) / r from the hub to r.
  if (p.blade_angle == 0.0 || r <= p.hub_radius) return 0.0;
  const int n = 64;
  const Real h = (r - p.hub_radius) / n;
  Real s = 0.0;
  for (int i = 0; i <= n; ++i) {
    const Real ri = p.hub_radius + i * h;
    const Real f = std::tan(blade_psi(p, ri)) / ri;
    s += f * (i == 0 || i == n ? 1.0 : (i % 2 ? 4.0 : 2.0));
  }
  return s * h / 3.0;
}

Real blade_half_angle(const PumpParams& p, Real r) {
  return std::asin(std::min<Real>(1.0, p.blade_thickness / (2.0 * r * std::cos(blade_psi(p, r)))));
}

bool impeller_contains(const PumpParams& p, Real x, Real y) {
  const Real r = std::hypot(x, y);
  if (r < p.hub_radius) return true;
  if (r > p.impeller_radius) return false;
  const Real pitch = 2.0 * std::numbers::pi / p.blades;
  Real a = std::atan2(y, x) - blade_turn(p, r);
  a -= pitch * std::round(a / pitch);  // relative to the nearest blade's centreline
  return std::abs(a) <= blade_half_angle(p, r);
}

Real impeller_area(const PumpParams& p) {
  const int n = 400;
  const Real h = (p.impeller_radius - p.hub_radius) / n;
  Real blades = 0.0;
  for (int i = 0; i < n; ++i) {
    const Real r = p.hub_radius + (i + 0.5) * h;
    blades += 2.0 * blade_half_angle(p, r) * r * h;
  }
  return std::numbers::pi * p.hub_radius * p.hub_radius + p.blades * blades;
}

Real blade_area_beyond(const PumpParams& p, Real r) {
  const Real lo = std::max(r, p.hub_radius);
  if (lo >= p.impeller_radius) return 0.0;
  const int n = 400;
  const Real h = (p.impeller_radius - lo) / n;
  Real area = 0.0;
  for (int i = 0; i < n; ++i) {
    const Real ri = lo + (i + 0.5) * h;
    area += 2.0 * blade_half_angle(p, ri) * ri * h;
  }
  return p.blades * area;
}

Real solid_body_inner_radius(const PumpParams& p, Real water_area) {
  const Real R2 = p.casing_radius * p.casing_radius;
  Real r = std::sqrt(std::max<Real>(0.0, R2 - water_area / std::numbers::pi));
  for (int k = 0; k < 100; ++k) {
    const Real next = std::sqrt(std::max<Real>(0.0, R2 - (water_area + blade_area_beyond(p, r)) / std::numbers::pi));
    if (std::abs(next - r) < 1e-12) return next;
    r = next;
  }
  return r;
}

std::string pump_design_key(const PumpParams& p) {
  char text[512];
  std::snprintf(text, sizeof text, "%d|%.9g|%.9g|%.9g|%.9g|%.9g|%.9g|%.9g|%.9g|%d|%d|%d", p.blades, p.eccentricity,
                p.impeller_radius, p.hub_radius, p.casing_radius, p.length, p.blade_thickness, p.blade_angle, p.clearance,
                p.hub_segments, p.blade_segments, p.casing_segments);
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a
  for (const char* c = text; *c; ++c) {
    h ^= static_cast<unsigned char>(*c);
    h *= 1099511628211ull;
  }
  char key[32];
  std::snprintf(key, sizeof key, "pump-%016llx", static_cast<unsigned long long>(h));
  return key;
}

std::filesystem::path pump_mesh_dir(const PumpParams& p) {
  std::filesystem::path root;
  if (const char* d = std::getenv("RINGFLOW_CACHE_DIR"); d && *d) root = std::filesystem::path(d) / "pumps";
  else if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) root = std::filesystem::path(x) / "ringflow" / "pumps";
  else if (const char* home = std::getenv("HOME"); home && *home)
    root = std::filesystem::path(home) / ".cache" / "ringflow" / "pumps";
  else root = ".ringflow-cache/pumps";
  return root / pump_design_key(p);
}

Real pump_fill_level(const PumpParams& p, Real fill, Real l0, int dimension) {
  // Free lattice points per row j (y = (j + 1/2) l0) of the cross-section, with and without the
  // impeller; in 3D the impeller's layers and the clearance layers weigh by their counts.
  const long n = static_cast<long>(std::ceil(p.casing_radius / l0));
  const Real R2 = p.casing_radius * p.casing_radius;
  std::vector<double> with(static_cast<std::size_t>(2 * n)), without(static_cast<std::size_t>(2 * n));
  for (long j = -n; j < n; ++j)
    for (long i = -n; i < n; ++i) {
      const Real x = (static_cast<Real>(i) + 0.5) * l0, y = (static_cast<Real>(j) + 0.5) * l0;
      if (x * x + y * y >= R2) continue;
      without[static_cast<std::size_t>(j + n)] += 1.0;
      if (!impeller_contains(p, x - p.eccentricity, y)) with[static_cast<std::size_t>(j + n)] += 1.0;
    }
  double layers_with = 1.0, layers_without = 0.0;
  if (dimension == 3) {
    const Real half = 0.5 * p.length + p.clearance;
    layers_with = layers_without = 0.0;
    for (long k = -static_cast<long>(std::ceil(half / l0)); (static_cast<Real>(k) + 0.5) * l0 < half; ++k) {
      const Real z = (static_cast<Real>(k) + 0.5) * l0;
      if (z <= -half) continue;
      (std::abs(z) < 0.5 * p.length ? layers_with : layers_without) += 1.0;
    }
  }
  std::vector<double> row(static_cast<std::size_t>(2 * n));
  double total = 0.0;
  for (std::size_t j = 0; j < row.size(); ++j) {
    row[j] = layers_with * with[j] + layers_without * without[j];
    total += row[j];
  }
  const double target = fill * total;
  double below = 0.0, best = target;  // level at the casing's bottom: nothing below
  long best_j = -n;
  for (long j = -n; j < n; ++j) {
    below += row[static_cast<std::size_t>(j + n)];
    if (std::abs(below - target) < best) {
      best = std::abs(below - target);
      best_j = j + 1;
    }
  }
  return static_cast<Real>(best_j) * l0;
}

}  // namespace ringflow
