#include "model/shapes.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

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

}  // namespace ringflow
