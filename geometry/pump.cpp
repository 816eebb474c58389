#include "geometry/pump.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <system_error>
#include <stdexcept>
#include <vector>

namespace ringflow::geometry {

namespace {
constexpr Real kPi = 3.14159265358979323846;

Real psi(const PumpParams& p, Real r) { return ringflow::blade_psi(p, r); }

struct P2 {
  Real x, y;
};

// A 2D outline (counter-clockwise) and its triangulation, extruded along z.
TriangleMesh extrude(const std::vector<P2>& pts, const std::vector<Triangle>& cap, Real z0, Real z1, Real dx) {
  TriangleMesh m;
  const auto n = static_cast<std::uint32_t>(pts.size());
  for (const auto& q : pts) m.vertices.push_back({q.x + dx, q.y, z0});
  for (const auto& q : pts) m.vertices.push_back({q.x + dx, q.y, z1});
  for (const auto& t : cap) {
    m.triangles.push_back({t[0] + n, t[1] + n, t[2] + n});  // top: normal +z
    m.triangles.push_back({t[0], t[2], t[1]});              // bottom: normal -z
  }
  return m;
}
}  // namespace

void validate(const PumpParams& p) {
  if (const auto problem = check_pump(p)) {
    std::string flag = "--" + problem->key;
    std::replace(flag.begin(), flag.end(), '_', '-');
    throw std::invalid_argument(flag + ": " + problem->reason);
  }
}

TriangleMesh make_impeller(const PumpParams& p) {
  validate(p);
  const int m = p.blade_segments;
  std::vector<P2> pts;
  std::vector<Triangle> cap;
  const auto polar = [](Real r, Real th) { return P2{r * std::cos(th), r * std::sin(th)}; };
  // Blade b: sides at angle theta_c(r) -+ alpha(r), alpha from the chord t / cos(psi).
  struct Side {
    std::vector<std::uint32_t> lo, hi;  // point indices from root to tip
  };
  std::vector<Side> sides(static_cast<std::size_t>(p.blades));
  std::vector<std::uint32_t> hub;  // hub circle points, counter-clockwise (the fan's rim)
  const std::uint32_t centre = 0;
  pts.push_back({0.0, 0.0});
  const Real step = 2.0 * kPi / p.hub_segments;
  for (int b = 0; b < p.blades; ++b) {
    const Real theta_b = 2.0 * kPi * b / p.blades;
    Side& s = sides[static_cast<std::size_t>(b)];
    for (int i = 0; i <= m; ++i) {
      const Real r = p.hub_radius + (p.impeller_radius - p.hub_radius) * i / m;
      const Real alpha = std::asin(std::min(1.0, p.blade_thickness / (2.0 * r * std::cos(psi(p, r)))));
      const Real th = theta_b + blade_turn(p, r);
      s.lo.push_back(static_cast<std::uint32_t>(pts.size()));
      pts.push_back(polar(r, th - alpha));
      s.hi.push_back(static_cast<std::uint32_t>(pts.size()));
      pts.push_back(polar(r, th + alpha));
    }
    hub.push_back(s.lo[0]);
    hub.push_back(s.hi[0]);
    // Hub arc to the next blade's root.
    const Real a_end = 2.0 * kPi * (b + 1) / p.blades - std::asin(p.blade_thickness / (2.0 * p.hub_radius));
    const Real a_start = theta_b + std::asin(p.blade_thickness / (2.0 * p.hub_radius));
    const int segs = std::max(1, static_cast<int>(std::ceil((a_end - a_start) / step)));
    for (int k = 1; k < segs; ++k) {
      hub.push_back(static_cast<std::uint32_t>(pts.size()));
      pts.push_back(polar(p.hub_radius, a_start + (a_end - a_start) * k / segs));
    }
    // Blade strip: quads lo[i], lo[i+1], hi[i+1], hi[i] (counter-clockwise).
    for (int i = 0; i < m; ++i) {
      const auto u = static_cast<std::size_t>(i);
      cap.push_back({s.lo[u], s.lo[u + 1], s.hi[u + 1]});
      cap.push_back({s.lo[u], s.hi[u + 1], s.hi[u]});
    }
  }
  for (std::size_t i = 0; i < hub.size(); ++i) cap.push_back({centre, hub[i], hub[(i + 1) % hub.size()]});

  // The outline, counter-clockwise: per blade the low side out, the high side back, the hub arc.
  std::vector<std::uint32_t> outline;
  std::size_t h = 0;  // position in `hub`
  for (int b = 0; b < p.blades; ++b) {
    const Side& s = sides[static_cast<std::size_t>(b)];
    for (int i = 0; i <= m; ++i) outline.push_back(s.lo[static_cast<std::size_t>(i)]);
    for (int i = m; i >= 0; --i) outline.push_back(s.hi[static_cast<std::size_t>(i)]);
    h += 2;
    while (h < hub.size() && hub[h] != sides[static_cast<std::size_t>((b + 1) % p.blades)].lo[0]) outline.push_back(hub[h++]);
  }
  TriangleMesh mesh = extrude(pts, cap, -0.5 * p.length, 0.5 * p.length, p.eccentricity);
  const auto n = static_cast<std::uint32_t>(pts.size());
  for (std::size_t i = 0; i < outline.size(); ++i) {
    const std::uint32_t a = outline[i], c = outline[(i + 1) % outline.size()];
    mesh.triangles.push_back({a, c, c + n});
    mesh.triangles.push_back({a, c + n, a + n});
  }
  // The centre vertex is only used by the caps; every other point is on the outline.
  return mesh;
}

TriangleMesh make_casing(const PumpParams& p) {
  validate(p);
  std::vector<P2> pts{{0.0, 0.0}};
  std::vector<Triangle> cap;
  const int n = p.casing_segments;
  for (int i = 0; i < n; ++i) {
    const Real th = 2.0 * kPi * i / n;
    pts.push_back({p.casing_radius * std::cos(th), p.casing_radius * std::sin(th)});
  }
  for (int i = 0; i < n; ++i)
    cap.push_back({0u, static_cast<std::uint32_t>(1 + i), static_cast<std::uint32_t>(1 + (i + 1) % n)});
  const Real half = 0.5 * p.length + p.clearance;
  TriangleMesh mesh = extrude(pts, cap, -half, half, 0.0);
  const auto m = static_cast<std::uint32_t>(pts.size());
  for (int i = 0; i < n; ++i) {
    const auto a = static_cast<std::uint32_t>(1 + i), c = static_cast<std::uint32_t>(1 + (i + 1) % n);
    mesh.triangles.push_back({a, c, c + m});
    mesh.triangles.push_back({a, c + m, a + m});
  }
  return mesh;
}

void write_pump_geometry(const PumpParams& p, const std::filesystem::path& dir) {
  const TriangleMesh impeller = make_impeller(p);
  const TriangleMesh casing = make_casing(p);
  std::filesystem::create_directories(dir);
  write_stl_binary(impeller, dir / "impeller.stl", "ringflow impeller");
  write_stl_binary(casing, dir / "casing.stl", "ringflow casing");
}

void ensure_pump_meshes(const PumpParams& p, const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  if (fs::exists(dir / "impeller.stl") && fs::exists(dir / "casing.stl")) return;
  fs::create_directories(dir.parent_path());
  std::random_device rd;
  const fs::path tmp = dir.parent_path() / (dir.filename().string() + ".tmp" + std::to_string(rd()));
  write_pump_geometry(p, tmp);
  std::error_code ec;
  fs::rename(tmp, dir, ec);  // another run may have put the same meshes there first
  if (ec) fs::remove_all(tmp, ec);
  if (!fs::exists(dir / "impeller.stl") || !fs::exists(dir / "casing.stl"))
    throw std::runtime_error("cannot write the pump meshes into " + dir.string());
}

}  // namespace ringflow::geometry
