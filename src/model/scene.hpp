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
  std::string kernel = "standard";
  Real radius_density = 2.1;    // in l0
  Real radius_gradient = 2.1;   // in l0
  Real radius_laplacian = 3.1;  // in l0
  PressureSource source = PressureSource::Standard;
  Real source_beta = 0.5;
  Real source_gamma = 0.05;
  Real source_relaxation = 1.0;  // scales the standard source (Eq. 10); 1 = Eq. 10 as printed
  Real surface_threshold = 0.0;  // 0 = 0.97 (2D), 0.98 (3D)
  Real collision_distance = 0.5; // in l0; 0 = off
  Real wall_collision_distance = -1.0;  // in l0, against wall and dummy particles; < 0 = automatic
  Real collision_restitution = 0.2;
  bool clamp_negative_pressure = true;
  Real compressibility = 0.0;    // [1/Pa]
  PreconditionerChoice preconditioner = PreconditionerChoice::Jacobi;
  Real solver_tolerance = 1.0e-8;
  int solver_max_iterations = 2000;

  Real effective_surface_threshold(int dimension) const {
    return surface_threshold > 0.0 ? surface_threshold : (dimension == 3 ? 0.98 : 0.97);
  }
  // Against walls: in 3D a particle sliding along a wall lattice can sit in the grooves between
  // its rows (0.5 l0 from the nearest wall particles) or its holes (0.71 l0): 0.8 l0 closes both.
  // In 2D the gaps are the grooves' 0.5 l0, and the fluid-fluid distance is kept.
  Real effective_wall_collision_distance(int dimension) const {
    if (collision_distance == 0.0) return 0.0;
    if (wall_collision_distance >= 0.0) return wall_collision_distance;
    return dimension == 3 ? std::max(collision_distance, 0.8) : collision_distance;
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
  // Kernel support in units of l0 (the depth the dummy layers must reach).
  Real support_radius() const;
};

// A mesh shape (shape = "mesh"), voxelised on the global lattice by the geometry library:
// the file (resolved against the scene file's folder), its units and placement
// x' = R (units * scale * x) + translate (R: `rotate.angle` degrees about `rotate.axis` through
// `rotate.center`), the role, and in 2D the plane that cuts it (the cut is laid into z = 0).
struct MeshShape {
  std::string file;            // as written in the scene
  std::filesystem::path path;  // resolved
  LengthUnit units = LengthUnit::Metre;
  Real scale = 1.0;
  Vec3 translate{0.0, 0.0, 0.0};
  Vec3 rotate_axis{0.0, 0.0, 1.0};
  Real rotate_angle = 0.0;     // [deg]
  Vec3 rotate_center{0.0, 0.0, 0.0};
  Role role = Role::Solid;     // walls; a fluid region fills the inside
  Vec3 slice_normal{0.0, 0.0, 1.0};
  Real slice_offset = 0.0;
};

struct FluidRegion {
  ShapeKind shape = ShapeKind::Box;  // box | cylinder | annulus | mesh
  Vec3 min{}, max{};              // box: the faces; cylinder, annulus: the bounding box
  std::optional<MeshShape> mesh;  // shape = "mesh": the inside of the mesh
  // shape = "cylinder" (inner_radius = 0) | "annulus": inner_radius <= r < outer_radius from the
  // axis through `center` (2D: z; 3D: `axis`, within length / 2 of the centre along it).
  Vec3 center{0.0, 0.0, 0.0};
  Real inner_radius = 0.0, outer_radius = 0.0;
  Vec3 axis{0.0, 0.0, 1.0};
  Real length = 0.0;
  // cylinder, annulus: "lattice" (the global lattice) | "rings" (2D: concentric rings at spacing
  // l0 from the outer surface inwards, as ring-placed walls: no gap or overlap at a round wall).
  ParticlePlacement placement = ParticlePlacement::Lattice;
};

struct WallSpec {
  ShapeKind shape = ShapeKind::Tank;
  Vec3 min{}, max{};              // tank, box: the faces
  std::optional<MeshShape> mesh;  // shape = "mesh"
  Role role = Role::Solid;        // box, cylinder, mesh
  Vec3 center{0.0, 0.0, 0.0};     // cylinder: a point of the axis, the middle of its length
  Real radius = 0.0;
  Vec3 axis{0.0, 0.0, 1.0};       // 3D (unit); 2D: z
  Real length = 0.0;              // 3D
  // annulus: the fluid lies between inner_radius and outer_radius; layers inside the inner
  // surface and outside the outer one (a solid core in a container).
  Real inner_radius = 0.0, outer_radius = 0.0;
  // cylinder, annulus: "lattice" (the global lattice, as the fluid) | "rings" (2D: concentric
  // rings at spacing l0 behind each round surface, no staircase).
  ParticlePlacement placement = ParticlePlacement::Lattice;
};

// A body's motion (interfaces: Motions). Angles are stored in radians, speeds in rad/s.
struct MotionSpec {
  MotionType type = MotionType::Rotation;
  Vec3 center{0.0, 0.0, 0.0};     // rotation centre (the body frame's origin of rotation) [m]
  Vec3 axis{0.0, 0.0, 1.0};       // rotation / oscillation axis (unit); 2D rotations: z
  Real omega = 0.0;               // rotation: final rate; free_rotation: initial rate [rad/s]
  Real ramp_time = 0.0;           // rotation: omega (1 - cos(pi t / ramp)) / 2 until ramp [s]
  Real angle = 0.0;               // initial angle [rad]
  Vec3 velocity{0.0, 0.0, 0.0};   // translation [m/s]
  Real amplitude = 0.0;           // oscillation [m]
  Real frequency = 0.0;           // oscillation [Hz]
  Real phase = 0.0;               // oscillation [rad]: x = c + A sin(2 pi f t + phase) axis
  // table: the CSV (time, angle [deg]) about center/axis, or (time, x, y[, z]) displacements [m]
  std::string file;
  std::filesystem::path path;
  bool table_is_angle = true;
  std::vector<Real> table_time;
  std::vector<Vec3> table_value;  // angle (radians) in [0], or the displacement
  Real inertia = 0.0;             // free_rotation [kg m^2] (per metre of depth in 2D)
  Real torque = 0.0;              // free_rotation: motor (+) or brake (-) torque about axis [N m]
};

struct BodySpec {
  std::string name;
  WallSpec geometry;              // shape, its keys and role (default "solid")
  MotionSpec motion;
  // A body that can move (anything but a rotation or translation at zero speed).
  bool moves() const;
};

struct ProbeSpec {
  ProbeType type = ProbeType::SurgeFront;
  std::string body;  // body_load: the body's name
  std::string name;
  // surge_front
  std::optional<Real> wall;       // x of the face the column stands against
  int direction = 1;
  std::optional<Real> floor;      // y of the floor
  std::optional<Real> column_width;  // L of Martin & Moyce; default: the fluid's extent along x
  std::string reference;          // CSV (T, Z) to validate against, resolved to an absolute path
  // pressure
  Vec3 position{};
  std::optional<Real> radius;     // [m]; default r_e of the number density
  bool hydrostatic = false;       // expected = "hydrostatic": compare the mean with rho g (H - y)
  std::optional<Real> settle_time;  // statistics from this time on [s]; default end_time / 2
  Real noise_window = 0.05;       // width of the moving average the noise is measured about [s]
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

  std::string file_label() const { return file.string(); }
  // The largest operator radius of the scene's method, in l0: MPS r_e, SPH kernel support.
  Real operator_radius() const;
};

// Reads, applies the --set overrides (KEY=VALUE, see scene_overrides.hpp) and validates.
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
