#pragma once
// The scene file (TOML) as typed structs, parsed once, with strict validation: unknown keys,
// wrong types, missing required keys and impossible values raise InputError(FILE, KEY, reason).
// The keys of [simulation], [fluid], [mps] and [sph] are one table each (model/keys.hpp): their
// defaults are the member initialisers below, and the table drives the parser, the resolved
// writer and the key tables of docs/scene-format.md.
#include <filesystem>
#include <optional>
#include <algorithm>
#include <string>
#include <vector>

#include "core/types.hpp"
#include "model/choices.hpp"
#include "mps/source_terms.hpp"
#include "model/motions.hpp"
#include "model/probes.hpp"
#include "model/pump.hpp"
#include "model/shapes.hpp"

namespace ringflow {

struct SimulationParams {
  std::string name;    // default: the scene file's stem
  Method method = Method::Mps;
  int dimension = 2;
  Real spacing = 0.0;
  Real end_time = 0.0;
  Real cfl = 0.2;
  Real dt_max = 1.0e-3;
  Real output_interval = 0.02;
  Real timeseries_interval = 0.0;
  Real speed_limit = 0.0;  // 0 = 10 x the expected maximum speed
};

struct FluidParams {
  Real density = 1000.0;
  Real kinematic_viscosity = 1.0e-6;
  Vec3 gravity{0.0, -9.8, 0.0};
};

struct MpsParams {
  // The defaults are the configuration the study (docs/validation/mps.md) found best on the
  // resting column, the dam break and Taylor-Couette together: the stabilised MPS of the paper
  // (hyperbolic kernel, Eq. 11) with a number-density radius of 3.1 l0, the corrected gradient,
  // the extrapolated surface pressure, the neighbour-count surface criterion and water's
  // compressibility. The paper's standard MPS is
  // cases/dam_break_2d_standard.toml.
  std::string kernel = "hyperbolic";
  Real radius_density = 3.1;    // in l0
  Real radius_gradient = 2.1;   // in l0
  Real radius_laplacian = 3.1;  // in l0
  mps::SourceTerm source = mps::KondoKoshizukaSource{};  // with its parameters (mps/source_terms.hpp)
  GradientChoice gradient = GradientChoice::CorrectedMinimum;  // the pressure gradient's form
  Real surface_threshold = 0.0;  // 0 = 0.97 (2D), 0.98 (3D)
  Real surface_count_threshold = 0.85;  // 0 = off (Tanaka & Masunaga 2010's auxiliary count)
  SurfacePressureChoice surface_pressure = SurfacePressureChoice::Extrapolated;
  // The velocity wall and body particles show the viscous term (Eq. 9): their own (the body's
  // rigid motion), or the no-slip extrapolation of Adami, Hu & Adams (2012).
  WallVelocityChoice wall_velocity = WallVelocityChoice::Body;
  Real collision_distance = 0.5; // in l0; 0 = off
  Real wall_collision_distance = -1.0;  // in l0, against wall and dummy particles; < 0 = automatic
  Real collision_restitution = 0.2;
  bool clamp_negative_pressure = true;
  Real compressibility = 4.5e-10;  // [1/Pa], water's (about 4.6e-10 at 20 C)
  PreconditionerChoice preconditioner = PreconditionerChoice::TwoLevel;
  Real solver_tolerance = 1.0e-8;
  int solver_max_iterations = 2000;

  Real effective_surface_threshold(int dimension) const {
    return surface_threshold > 0.0 ? surface_threshold : (dimension == 3 ? 0.98 : 0.97);
  }
  // Against walls: in 3D a particle sliding along a wall lattice can sit in the grooves between
  // its rows (0.5 l0 from the nearest wall particles) or its holes (0.71 l0): 0.8 l0 closes both.
  // In 2D the gap is the groove between two columns of the wall and dummy lattice, 0.5 l0 from
  // both: a particle pushed into it at 0.5 l0 goes through, since the dummies exert no pressure
  // (three 2D dam breaks of other aspect ratios did, at t = 1.0-2.95 s, with the corrected
  // gradient); 0.7 l0 closes it and stays below the 1 l0 at which fluid rests on a wall.
  Real effective_wall_collision_distance(int dimension) const {
    if (collision_distance == 0.0) return 0.0;
    if (wall_collision_distance >= 0.0) return wall_collision_distance;
    return std::max(collision_distance, dimension == 3 ? 0.8 : 0.7);
  }
  Real largest_radius() const;
};

struct SphParams {
  std::string kernel = "wendland-c2";
  Real smoothing_ratio = 1.3;     // h / l0
  Real sound_speed = 0.0;         // c0 [m/s]; 0 = 10 x the expected maximum speed
  Real artificial_viscosity = 0.01;
  Real density_diffusion = 0.1;   // delta; 0 = off
  DiffusionTermChoice density_diffusion_term = DiffusionTermChoice::Fourtakas;
  IntegratorChoice integrator = IntegratorChoice::Symplectic;
  int verlet_steps = 40;          // Verlet: a first-order step every verlet_steps steps
  Real neighbor_skin = 0.1;       // the pair list's skin, a fraction of the kernel support
  // The velocity boundary particles show the laminar term, as [mps] wall_velocity.
  WallVelocityChoice wall_velocity = WallVelocityChoice::Body;
  SphBoundaryChoice boundary = SphBoundaryChoice::Dynamic;  // the boundary particles' pressure
  // Kernel support in units of l0 (the depth the dummy layers must reach).
  Real support_radius() const;
};




struct BodySpec {
  std::string name;
  WallSpec geometry;              // shape, its keys and role (default "solid")
  MotionSpec motion;
  // A body that can move (anything but a rotation or translation at zero speed).
  bool moves() const;
};


struct Scene {
  std::filesystem::path file;  // the scene file as given
  SimulationParams simulation;
  FluidParams fluid;
  MpsParams mps;
  SphParams sph;
  std::vector<FluidRegion> fluid_regions;
  std::vector<WallSpec> walls;
  std::vector<BodySpec> bodies;
  std::vector<ProbeSpec> probes;
  // [pump]: the parametric pump; its casing, impeller, water and probes are in the lists above
  // (the ranges PumpSpec records), its meshes in pump->mesh_dir once the geometry module wrote them.
  std::optional<PumpSpec> pump;

  // Keys that were accepted but have no effect with the choices made (e.g. a parameter of another
  // pressure source), as "FILE: KEY: reason"; the run prints them and lists them in summary.json.
  std::vector<std::string> notes;

  std::string file_label() const { return file.string(); }
  // The largest operator radius of the scene's method, in l0: MPS r_e, SPH kernel support.
  Real operator_radius() const;
};

// Reads, applies the --set overrides (KEY=VALUE, see model/overrides.hpp) and validates.
Scene load_scene(const std::filesystem::path& file, const std::vector<std::string>& overrides = {});
Scene parse_scene_text(const std::string& text, const std::filesystem::path& file_label,
                       const std::vector<std::string>& overrides = {});

// The key tables of [simulation], [fluid], [mps] and [sph] as Markdown (docs/scene-format.md
// holds them between "<!-- keys: SECTION -->" markers; `ringflow keys` prints them).
std::vector<std::string> key_table_sections();
std::string key_table_markdown(const std::string& section);

// The scene with every default filled in, as TOML (stored in particles.h5 and the summary).
std::string resolved_scene_toml(const Scene& scene);

}  // namespace ringflow
