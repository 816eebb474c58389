#pragma once
// The parametric liquid-ring pump as numbers: its design (PumpParams, shared with the mesh
// generator geometry/pump.hpp), the checks a design must pass, the blade shape, and the scene's
// `[pump]` section (PumpSpec), which the scene model expands into the casing, the impeller body,
// the water and the probes (docs/pump.md). No mesh here: the geometry module writes the meshes
// (geometry::ensure_pump_meshes) into the folder pump_mesh_dir() names.
//
// Frame: casing axis along z through the origin, impeller axis at (eccentricity, 0), both centred
// on z = 0; lengths in metres. The impeller turns counter-clockwise about +z; forward-curved blades
// (blade_angle > 0) lean towards the turning direction at the tip.
#include <filesystem>
#include <optional>
#include <string>

#include "core/types.hpp"

namespace ringflow {

struct PumpParams {
  int blades = 12;
  Real eccentricity = 0.006;      // impeller axis offset along x [m]
  Real impeller_radius = 0.048;   // blade tip radius [m]
  Real hub_radius = 0.02;         // [m]
  Real casing_radius = 0.06;      // [m]
  Real length = 0.05;             // impeller axial length [m]
  Real blade_thickness = 0.0045;  // [m], normal to the blade
  Real blade_angle = 0.0;         // [deg] between the blade and the radial direction at the tip
  Real clearance = 0.001;         // axial clearance at each end: the casing is length + 2 clearance long
  int hub_segments = 96;          // facets of the hub circle
  int blade_segments = 16;        // facets along a blade
  int casing_segments = 192;      // facets of the casing circle

  Real tip_gap() const { return casing_radius - impeller_radius - eccentricity; }  // narrowest [m]
};

// The first problem of a design as (key, reason), the key as in [pump] ("blade_thickness"), or
// nothing when the design can be built.
struct PumpProblem {
  std::string key, reason;
};
std::optional<PumpProblem> check_pump(const PumpParams& p);

// The angle between the blade and the radial direction at radius r [rad]: 0 at the hub, growing
// linearly to blade_angle at the tip.
Real blade_psi(const PumpParams& p, Real r);
// The centreline angle of a blade at radius r relative to its root (0 for radial blades).
Real blade_turn(const PumpParams& p, Real r);
// Half the angular width of a blade at radius r (its thickness across the centreline).
Real blade_half_angle(const PumpParams& p, Real r);
// True when (x, y), in the impeller's own frame (its axis at the origin, blade 0 along +x), lies
// in the impeller's material: the hub disc or a blade. Exact for the generator's shape up to its
// facets.
bool impeller_contains(const PumpParams& p, Real x, Real y);
// The impeller's cross-section area [m^2] (hub plus blades, by quadrature).
Real impeller_area(const PumpParams& p);

// The blades' cross-section area at radii above r from the impeller's axis [m^2].
Real blade_area_beyond(const PumpParams& p, Real r);
// A centred impeller turning with its casing as one solid body: the inner free-surface radius r_i
// with pi (R^2 - r_i^2) = water_area + blade_area_beyond(r_i) (2D; in 3D the water's volume over
// the impeller's length), by fixed-point iteration.
Real solid_body_inner_radius(const PumpParams& p, Real water_area);

// The scene's [pump] section.
struct PumpSpec {
  PumpParams design;
  std::optional<Real> fill;        // water volume / free casing volume (casing minus impeller)
  std::optional<Real> fill_level;  // or: the still water's level, y from the casing axis [m]
  Real rpm = 2400.0;               // impeller [rev/min]
  Real ramp_time = 0.05;           // spin-up of impeller and casing [s]
  Real casing_rpm = 0.0;           // the casing's own spin (0: at rest) [rev/min]
  Real level = 0.0;                // resolved: the water level y [m]
  std::filesystem::path mesh_dir;  // where impeller.stl and casing.stl are (pump_mesh_dir)
  // What the expansion added to the scene (resolved_scene_toml writes [pump] instead).
  std::size_t first_wall = 0, walls = 0, first_body = 0, bodies = 0, first_region = 0, regions = 0, first_probe = 0,
              probes = 0;
};

// A short hash of the design, naming its mesh folder.
std::string pump_design_key(const PumpParams& p);
// $RINGFLOW_CACHE_DIR/pumps/<key>, else $XDG_CACHE_HOME/ringflow/pumps/<key>, else
// $HOME/.cache/ringflow/pumps/<key> (a relative .ringflow-cache when none is set).
std::filesystem::path pump_mesh_dir(const PumpParams& p);

// The water level y [m] at which the lattice of spacing l0 holds fill x the free casing area (2D)
// or volume (3D: the cavity of length + 2 clearance, the impeller over its length only).
Real pump_fill_level(const PumpParams& p, Real fill, Real l0, int dimension);

}  // namespace ringflow
