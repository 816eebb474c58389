#pragma once
// The parametric liquid-ring pump: an impeller (hub with N blades, extruded along z) and a
// cylindrical casing cavity. Frame: casing axis along z through the origin, impeller axis at
// (eccentricity, 0), both centred on z = 0; lengths in metres. The impeller turns counter-clockwise
// about +z; forward-curved blades (blade_angle > 0) lean towards the turning direction at the tip.
// Defaults: a small pump (casing radius 60 mm), docs/geometry.md.
#include <filesystem>
#include <string>

#include "geometry/mesh.hpp"

namespace ringflow::geometry {

struct PumpParams {
  int blades = 12;
  Real eccentricity = 0.008;     // impeller axis offset along x [m]
  Real impeller_radius = 0.05;   // blade tip radius [m]
  Real hub_radius = 0.02;        // [m]
  Real casing_radius = 0.06;     // [m]
  Real length = 0.05;            // impeller axial length [m]
  Real blade_thickness = 0.003;  // [m], normal to the blade
  Real blade_angle = 0.0;        // [deg] between the blade and the radial direction at the tip
  Real clearance = 0.001;        // axial clearance at each end: the casing is length + 2 clearance long
  int hub_segments = 96;         // facets of the hub circle
  int blade_segments = 16;       // facets along a blade
  int casing_segments = 192;     // facets of the casing circle
};

// Throws std::invalid_argument naming the parameter for an impossible pump (blades that overlap
// on the hub, an impeller that does not fit in the casing, ...).
void validate(const PumpParams& p);

TriangleMesh make_impeller(const PumpParams& p);  // closed, outward normals
TriangleMesh make_casing(const PumpParams& p);    // closed cylinder (a container: the cavity)

// The centreline angle of a blade at radius r relative to its root (0 for radial blades).
Real blade_turn(const PumpParams& p, Real r);

// Writes DIR/impeller.stl and DIR/casing.stl (binary STL).
void write_pump_geometry(const PumpParams& p, const std::filesystem::path& dir);

}  // namespace ringflow::geometry
