#pragma once
// The parametric liquid-ring pump: an impeller (hub with N blades, extruded along z) and a
// cylindrical casing cavity. Frame: casing axis along z through the origin, impeller axis at
// (eccentricity, 0), both centred on z = 0; lengths in metres. The impeller turns counter-clockwise
// about +z; forward-curved blades (blade_angle > 0) lean towards the turning direction at the tip.
// Defaults: docs/pump.md (model/pump.hpp).
#include <filesystem>
#include <string>

#include "geometry/mesh.hpp"
#include "model/pump.hpp"

namespace ringflow::geometry {

using ringflow::PumpParams;  // the design (model/pump.hpp)
using ringflow::blade_turn;

// Throws std::invalid_argument naming the parameter for an impossible pump (blades that overlap
// on the hub, an impeller that does not fit in the casing, ...).
void validate(const PumpParams& p);

TriangleMesh make_impeller(const PumpParams& p);  // closed, outward normals
TriangleMesh make_casing(const PumpParams& p);    // closed cylinder (a container: the cavity)

// Writes DIR/impeller.stl and DIR/casing.stl (binary STL).
void write_pump_geometry(const PumpParams& p, const std::filesystem::path& dir);

// The meshes of the design in `dir` (pump_mesh_dir): written when missing, through a temporary
// folder renamed into place, so that parallel runs of one design never read a half-written file.
void ensure_pump_meshes(const PumpParams& p, const std::filesystem::path& dir);

}  // namespace ringflow::geometry
