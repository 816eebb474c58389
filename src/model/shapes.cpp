#include "model/shapes.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "model/keys.hpp"

namespace ringflow {

namespace {

// A unit vector perpendicular to the unit vector a.
Vec3 perpendicular(const Vec3& a) {
  const Vec3 e = std::abs(a[0]) < 0.9 ? Vec3{1.0, 0.0, 0.0} : Vec3{0.0, 1.0, 0.0};
  return unit(e - a * dot(e, a));
}

// Cylindrical coordinates about an axis: s along it, r from it, u the radial unit vector.
struct Radial {
  Real s, r;
  Vec3 u;
};
Radial radial(const Vec3& q, const Vec3& center, const Vec3& axis, int d) {
  Vec3 v = q - center;
  Radial out{};
  if (d == 2) v[2] = 0.0;
  out.s = d == 3 ? dot(v, axis) : 0.0;
  const Vec3 w = d == 3 ? v - axis * out.s : v;
  out.r = norm(w);
  out.u = out.r > 0.0 ? w * (1.0 / out.r) : (d == 3 ? perpendicular(axis) : Vec3{1.0, 0.0, 0.0});
  return out;
}

// The distance from the axis and the position along it, as the lattice builders measure them.
void axial(const Vec3& p, const Vec3& center, const Vec3& axis, int d, Real& r, Real& along) {
  Vec3 v{p[0] - center[0], p[1] - center[1], d == 3 ? p[2] - center[2] : 0.0};
  along = d == 3 ? v[0] * axis[0] + v[1] * axis[1] + v[2] * axis[2] : 0.0;
  for (int a = 0; a < 3; ++a) v[a] -= d == 3 ? along * axis[a] : 0.0;
  r = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

// The signed distance of a finite round shape from its radial part q0 (3D: capped at length / 2).
Real capped(Real q0, Real along, Real half, int d) {
  if (d == 2) return q0;
  const Real q1 = std::abs(along) - half;
  const Real ox = std::max(q0, 0.0), oy = std::max(q1, 0.0);
  return std::sqrt(ox * ox + oy * oy) + std::min(std::max(q0, q1), 0.0);
}

Vec3 axis_of(const Vec3& axis, int d) { return d == 3 ? axis : Vec3{0.0, 0.0, 1.0}; }
Vec3 in_plane(Vec3 c, int d) {
  if (d == 2) c[2] = 0.0;
  return c;
}

}  // namespace

void round_bounds(const Vec3& center, const Vec3& axis, Real radius, Real length, int d, Vec3& mn, Vec3& mx) {
  for (int a = 0; a < 3; ++a) {
    const Real half = a >= d ? 0.0
                      : d == 2 ? radius
                               : radius * std::sqrt(std::max(0.0, 1.0 - axis[a] * axis[a])) + 0.5 * length * std::abs(axis[a]);
    mn[a] = center[a] - half;
    mx[a] = center[a] + half;
  }
}

// ---- box ------------------------------------------------------------------------------------

BoxGeometry::BoxGeometry(const Vec3& min, const Vec3& max, Role role, int d)
    : min_(min), max_(max), solid_(role != Role::Container), d_(d) {}

Real BoxGeometry::signed_distance(const Vec3& p) const {
  Real outside = 0.0, inside = -INFINITY;
  for (int a = 0; a < d_; ++a) {
    const Real e = std::max(min_[a] - p[a], p[a] - max_[a]);
    outside += e > 0.0 ? e * e : 0.0;
    inside = std::max(inside, e);
  }
  return outside > 0.0 ? std::sqrt(outside) : inside;
}

bool BoxGeometry::penetration(const Vec3& q, Vec3& c, Vec3& n) const {
  if (solid_) {
    Real best = INFINITY;
    int axis = -1;
    Real side = 0.0;
    for (int a = 0; a < d_; ++a) {
      const Real lo = q[a] - min_[a], hi = max_[a] - q[a];
      if (!(lo > 0.0 && hi > 0.0)) return false;
      if (lo < best) best = lo, axis = a, side = -1.0;
      if (hi < best) best = hi, axis = a, side = 1.0;
    }
    c = q;
    c[axis] = side > 0.0 ? max_[axis] : min_[axis];
    n = {0.0, 0.0, 0.0};
    n[axis] = side;
    return true;
  }
  bool outside = false;
  c = q;
  for (int a = 0; a < d_; ++a) {
    if (q[a] < min_[a]) c[a] = min_[a], outside = true;
    if (q[a] > max_[a]) c[a] = max_[a], outside = true;
  }
  if (!outside) return false;
  n = unit(c - q);
  return true;
}

void BoxGeometry::bounds(Vec3& mn, Vec3& mx) const {
  mn = min_;
  mx = max_;
}

std::string BoxGeometry::describe() const { return std::string("exact box distance (") + (solid_ ? "solid" : "container") + ")"; }

// ---- cylinder -------------------------------------------------------------------------------

CylinderGeometry::CylinderGeometry(const Vec3& center, const Vec3& axis, Real radius, Real length, Role role, int d)
    : center_(in_plane(center, d)), axis_(axis_of(axis, d)), radius_(radius), half_(0.5 * length),
      solid_(role != Role::Container), d_(d) {}

Real CylinderGeometry::signed_distance(const Vec3& p) const {
  Real r = 0.0, along = 0.0;
  axial(p, center_, axis_, d_, r, along);
  return capped(r - radius_, along, half_, d_);
}

bool CylinderGeometry::penetration(const Vec3& q, Vec3& c, Vec3& n) const {
  const Radial p = radial(q, center_, axis_, d_);
  const Vec3 foot = center_ + axis_ * p.s;  // on the axis, level with q
  if (solid_) {
    const Real dr = radius_ - p.r, ds = half_ - std::abs(p.s);
    if (!(dr > 0.0) || (d_ == 3 && !(ds > 0.0))) return false;
    if (d_ == 2 || dr <= ds) {
      c = foot + p.u * radius_;
      n = p.u;
    } else {
      const Real side = p.s >= 0.0 ? 1.0 : -1.0;
      c = q + axis_ * (side * half_ - p.s);
      n = axis_ * side;
    }
    if (d_ == 2) c[2] = q[2];
    return true;
  }
  const bool out_r = p.r > radius_, out_s = d_ == 3 && std::abs(p.s) > half_;
  if (!out_r && !out_s) return false;
  const Real s = d_ == 3 ? std::clamp(p.s, -half_, half_) : 0.0;
  c = center_ + axis_ * s + p.u * std::min(p.r, radius_);
  if (d_ == 2) c[2] = q[2];
  n = unit(c - q);
  return true;
}

void CylinderGeometry::bounds(Vec3& mn, Vec3& mx) const { round_bounds(center_, axis_, radius_, 2.0 * half_, d_, mn, mx); }

std::string CylinderGeometry::describe() const {
  return std::string("exact cylinder distance (") + (solid_ ? "solid" : "container") + (d_ == 3 ? ", with caps" : "") + ")";
}

// ---- annulus --------------------------------------------------------------------------------

AnnulusGeometry::AnnulusGeometry(const Vec3& center, const Vec3& axis, Real inner, Real outer, Real length, int d)
    : center_(in_plane(center, d)), axis_(axis_of(axis, d)), inner_(inner), outer_(outer), half_(0.5 * length), d_(d) {}

Real AnnulusGeometry::signed_distance(const Vec3& p) const {
  Real r = 0.0, along = 0.0;
  axial(p, center_, axis_, d_, r, along);
  return capped(std::max(inner_ - r, r - outer_), along, half_, d_);
}

// The fluid is inner <= r <= outer (3D: |s| <= length / 2): the nearest point of it clamps r (and
// s) in the (r, s) half-plane.
bool AnnulusGeometry::penetration(const Vec3& q, Vec3& c, Vec3& n) const {
  const Radial p = radial(q, center_, axis_, d_);
  const bool out_s = d_ == 3 && std::abs(p.s) > half_;
  if (!(p.r < inner_ || p.r > outer_ || out_s)) return false;
  const Real s = d_ == 3 ? std::clamp(p.s, -half_, half_) : 0.0;
  c = center_ + axis_ * s + p.u * std::clamp(p.r, inner_, outer_);
  if (d_ == 2) c[2] = q[2];
  n = unit(c - q);
  return true;
}

bool AnnulusGeometry::holds(const Vec3& p) const {
  Real r = 0.0, along = 0.0;
  axial(p, center_, axis_, d_, r, along);
  if (d_ == 3 && !(std::abs(along) < half_)) return false;
  return r >= inner_ && r < outer_;
}

void AnnulusGeometry::bounds(Vec3& mn, Vec3& mx) const { round_bounds(center_, axis_, outer_, 2.0 * half_, d_, mn, mx); }

std::string AnnulusGeometry::describe() const {
  return d_ == 3 ? "exact annulus distance (3D: closed at its ends)" : "exact annulus distance";
}

PrimitiveGeometry primitive_geometry(const WallSpec& w, int d) {
  switch (w.shape) {
    case ShapeKind::Box: return BoxGeometry(w.min, w.max, w.role, d);
    case ShapeKind::Cylinder: return CylinderGeometry(w.center, w.axis, w.radius, w.length, w.role, d);
    case ShapeKind::Annulus: return AnnulusGeometry(w.center, w.axis, w.inner_radius, w.outer_radius, w.length, d);
    default: break;
  }
  throw std::invalid_argument("\"" + std::string(name_of(w.shape)) + "\" is not a primitive shape");
}

AnnulusGeometry round_region_geometry(const FluidRegion& r, int d) {
  return AnnulusGeometry(r.center, r.axis, r.inner_radius, r.outer_radius, r.length, d);
}

// ---- keys -----------------------------------------------------------------------------------

namespace model_detail {

void parse_box(Reader& r, int d, Vec3& mn, Vec3& mx) {
  mn = r.vec("min", d);
  mx = r.vec("max", d);
  for (int a = 0; a < d; ++a)
    if (!(mx[a] > mn[a])) r.fail("max", "must exceed min along every axis (axis " + std::to_string(a) + ")");
}

// shape = "mesh" keys (docs/scene-format.md: shapes). The file must exist; reading and voxelising it is
// the geometry library's work when the scene is built.
MeshShape parse_mesh_shape(Reader& r, int d, const std::filesystem::path& file_path, bool with_role) {
  const std::string file = file_path.string();
  MeshShape m;
  m.file = r.string("mesh");
  m.path = file_path.parent_path() / m.file;
  std::error_code ec;
  const auto status = std::filesystem::status(m.path, ec);
  if (!std::filesystem::exists(status)) r.fail("mesh", "mesh file not found: " + m.path.string());
  if (std::filesystem::is_directory(status)) r.fail("mesh", "is a directory, not a mesh file: " + m.path.string());
  if (!std::filesystem::is_regular_file(status))
    r.fail("mesh", "is not a regular file (a device or a pipe), not a mesh file: " + m.path.string());
  m.units = choose<LengthUnit>(r, "units", m.units);
  m.scale = r.real("scale", m.scale);
  if (!(m.scale > 0.0)) r.fail("scale", "must be positive");
  m.translate = r.vec("translate", d, m.translate);
  if (const toml::table* rot = r.subtable("rotate")) {
    Reader rr(*rot, r.key("rotate"), file);
    if (d == 3) {
      m.rotate_axis = rr.vec("axis", 3);
      if (m.rotate_axis[0] == 0.0 && m.rotate_axis[1] == 0.0 && m.rotate_axis[2] == 0.0) rr.fail("axis", "must not be zero");
    }
    m.rotate_angle = rr.real("angle");
    m.rotate_center = rr.vec("center", d, m.rotate_center);
    rr.finish();
  }
  if (with_role) m.role = choose<Role>(r, "role", m.role);
  if (d == 2) {
    if (const toml::table* sl = r.subtable("slice")) {
      Reader sr(*sl, r.key("slice"), file);
      m.slice_normal = sr.vec("normal", 3, m.slice_normal);
      if (m.slice_normal[0] == 0.0 && m.slice_normal[1] == 0.0 && m.slice_normal[2] == 0.0) sr.fail("normal", "must not be zero");
      m.slice_offset = sr.real("offset", m.slice_offset);
      sr.finish();
    }
  } else if (r.has("slice")) {
    r.fail("slice", "only a 2D scene cuts a mesh by a plane");
  }
  return m;
}

// The shape keys of a [[wall]] or a [[body]] (docs/scene-format.md: shapes).
void parse_solid_shape(Reader& r, int d, const std::filesystem::path& file_path, WallSpec& w, bool body) {
  if (body) {
    const std::string hint = r.string("shape") == "tank" ? " (a tank is a static wall)" : "";
    w.shape = choose<ShapeKind>(r, "shape", std::nullopt, {ShapeKind::Box, ShapeKind::Cylinder, ShapeKind::Annulus, ShapeKind::Mesh},
                                hint);
  } else {
    w.shape = choose<ShapeKind>(r, "shape", ShapeKind::Tank);
  }
  if (w.shape == ShapeKind::Mesh) {
    w.mesh = parse_mesh_shape(r, d, file_path, true);
    w.role = w.mesh->role;
  } else if (w.shape == ShapeKind::Cylinder || w.shape == ShapeKind::Annulus) {
    if (w.shape == ShapeKind::Cylinder) {
      w.role = choose<Role>(r, "role", w.role);
      w.radius = r.real("radius");
      if (!(w.radius > 0.0)) r.fail("radius", "must be positive");
    } else {
      w.role = Role::Container;  // the annulus is the fluid's region; its material lies outside it
      w.inner_radius = r.real("inner_radius");
      w.outer_radius = r.real("outer_radius");
      if (!(w.inner_radius > 0.0)) r.fail("inner_radius", "must be positive (a cylinder container has no inner surface)");
      if (!(w.outer_radius > w.inner_radius)) r.fail("outer_radius", "must exceed inner_radius");
    }
    w.center = r.vec("center", d);
    w.placement = choose<ParticlePlacement>(r, "placement", w.placement);
    if (d == 3) {
      if (w.placement == ParticlePlacement::Rings) r.fail("placement", "\"rings\" is available in 2D only");
      w.axis = unit_axis(r, "axis", w.axis);
      w.length = r.real("length");
      if (!(w.length > 0.0)) r.fail("length", "must be positive");
    }
  } else {
    if (w.shape == ShapeKind::Box) w.role = choose<Role>(r, "role", w.role);
    parse_box(r, d, w.min, w.max);
  }
}

FluidRegion parse_fluid_region(Reader& r, int d, const std::filesystem::path& file_path, Real l0) {
  FluidRegion fr;
  fr.shape = choose<ShapeKind>(r, "shape", ShapeKind::Box,
                               {ShapeKind::Box, ShapeKind::Cylinder, ShapeKind::Annulus, ShapeKind::Mesh});
  if (fr.shape == ShapeKind::Mesh) {
    fr.mesh = parse_mesh_shape(r, d, file_path, false);
  } else if (fr.shape == ShapeKind::Cylinder || fr.shape == ShapeKind::Annulus) {
    fr.center = r.vec("center", d);
    if (fr.shape == ShapeKind::Cylinder) {
      fr.outer_radius = r.real("radius");
      if (!(fr.outer_radius > 0.0)) r.fail("radius", "must be positive");
    } else {
      fr.inner_radius = r.real("inner_radius");
      fr.outer_radius = r.real("outer_radius");
      if (!(fr.inner_radius >= 0.0)) r.fail("inner_radius", "must not be negative");
      if (!(fr.outer_radius > fr.inner_radius)) r.fail("outer_radius", "must exceed inner_radius");
    }
    fr.placement = choose<ParticlePlacement>(r, "placement", fr.placement);
    if (d == 3 && fr.placement == ParticlePlacement::Rings) r.fail("placement", "\"rings\" is available in 2D only");
    if (d == 3) {
      fr.axis = r.vec("axis", 3, fr.axis);
      const Real n = std::sqrt(fr.axis[0] * fr.axis[0] + fr.axis[1] * fr.axis[1] + fr.axis[2] * fr.axis[2]);
      if (!(n > 0.0)) r.fail("axis", "must not be zero");
      for (auto& c : fr.axis) c /= n;
      fr.length = r.real("length");
      if (!(fr.length > 0.0)) r.fail("length", "must be positive");
    }
    round_bounds(fr.center, fr.axis, fr.outer_radius, fr.length, d, fr.min, fr.max);
  } else {
    parse_box(r, d, fr.min, fr.max);
    for (int a = 0; a < d; ++a)
      if (fr.max[a] - fr.min[a] < l0 * (1.0 - 1e-9))
        r.fail("max", "region thinner than one spacing along axis " + std::to_string(a) + ": it holds no particle");
  }
  return fr;
}

toml::table write_mesh_shape(const MeshShape& ms, bool with_role, int d) {
  toml::table t{{"shape", "mesh"}, {"mesh", ms.file}, {"units", str(name_of(ms.units))}, {"scale", ms.scale}, {"translate", vector_array(ms.translate, d)}};
  if (ms.rotate_angle != 0.0) {
    toml::table rot{{"angle", ms.rotate_angle}, {"center", vector_array(ms.rotate_center, d)}};
    if (d == 3) {
      toml::array axis;
      for (Real c : ms.rotate_axis) axis.push_back(c);
      rot.insert("axis", axis);
    }
    t.insert("rotate", rot);
  }
  if (with_role) t.insert("role", str(name_of(ms.role)));
  if (d == 2) {
    toml::array normal;
    for (Real c : ms.slice_normal) normal.push_back(c);
    t.insert("slice", toml::table{{"normal", normal}, {"offset", ms.slice_offset}});
  }
  return t;
}

namespace {
// The keys of a cylinder (radius) or an annulus (inner and outer radius) about `center`.
toml::table write_round(ShapeKind shape, const Vec3& center, ParticlePlacement placement, Real radius, Real inner, Real outer,
                        const Vec3& axis, Real length, int d) {
  toml::table t{{"shape", str(name_of(shape))}, {"center", vector_array(center, d)}, {"placement", str(name_of(placement))}};
  if (shape == ShapeKind::Cylinder) {
    t.insert("radius", radius);
  } else {
    t.insert("inner_radius", inner);
    t.insert("outer_radius", outer);
  }
  if (d == 3) {
    t.insert("axis", vector_array(axis, 3));
    t.insert("length", length);
  }
  return t;
}
}  // namespace

toml::table write_fluid_region(const FluidRegion& fr, int d) {
  if (fr.mesh) return write_mesh_shape(*fr.mesh, false, d);
  if (fr.shape == ShapeKind::Cylinder || fr.shape == ShapeKind::Annulus)
    return write_round(fr.shape, fr.center, fr.placement, fr.outer_radius, fr.inner_radius, fr.outer_radius, fr.axis, fr.length, d);
  return toml::table{{"shape", str(name_of(fr.shape))}, {"min", vector_array(fr.min, d)}, {"max", vector_array(fr.max, d)}};
}

toml::table write_solid_shape(const WallSpec& w, int d) {
  if (w.mesh) return write_mesh_shape(*w.mesh, true, d);
  if (w.shape == ShapeKind::Cylinder || w.shape == ShapeKind::Annulus) {
    toml::table t = write_round(w.shape, w.center, w.placement, w.radius, w.inner_radius, w.outer_radius, w.axis, w.length, d);
    if (w.shape == ShapeKind::Cylinder) t.insert("role", str(name_of(w.role)));
    return t;
  }
  if (w.shape == ShapeKind::Box)
    return toml::table{{"shape", "box"}, {"role", str(name_of(w.role))}, {"min", vector_array(w.min, d)}, {"max", vector_array(w.max, d)}};
  return toml::table{{"shape", str(name_of(w.shape))}, {"min", vector_array(w.min, d)}, {"max", vector_array(w.max, d)}};
}

}  // namespace model_detail

}  // namespace ringflow
