#pragma once
// The probes of a scene (docs/scene-format.md: probes), one home: the types with their names, the
// spec as the scene declares it, and what each type measures (its columns and their values);
// their keys are parsed and written in model/probes.cpp. Adding a probe type: its enum value,
// name, fields and evaluator here, its keys, evaluation and construction in probes.cpp.
// sim/probes.hpp records them over a run.
#include <optional>
#include <string>
#include <vector>

#include "core/bodies.hpp"
#include "core/particles.hpp"
#include "core/types.hpp"
#include "kernels/registry.hpp"
#include "model/choices.hpp"
#include "model/pump.hpp"

namespace ringflow {

enum class ProbeType { SurgeFront, Pressure, BodyLoad, RestingColumn, WaterHeight, WaterRing };
template <>
struct ChoiceNames<ProbeType> {
  static constexpr std::array names{std::pair{ProbeType::SurgeFront, "surge_front"}, std::pair{ProbeType::Pressure, "pressure"},
                                    std::pair{ProbeType::BodyLoad, "body_load"},
                                    std::pair{ProbeType::RestingColumn, "resting_column"},
                                    std::pair{ProbeType::WaterHeight, "water_height"},
                                    std::pair{ProbeType::WaterRing, "water_ring"}};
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
  // pressure; water_height (position: the gauge's foot on the floor, radius: about its vertical line)
  Vec3 position{};
  std::optional<Real> radius;     // [m]; default r_e of the number density (water_height: 2 l0)
  bool hydrostatic = false;       // expected = "hydrostatic": compare the mean with rho g (H - y)
  std::optional<Real> settle_time;  // statistics from this time on [s]; default end_time / 2
  Real noise_window = 0.05;       // width of the moving average the noise is measured about [s]
  bool fluid_only = false;        // pressure: average the fluid particles only (sample = "fluid")
  bool water_fraction = false;    // water_height: the level where the water fraction falls to 1/2
  // resting_column (settle_time as above, default 1 s)
  Real sample_interval = 0.02;    // between the pressure samples of every particle [s]
  Real depth_fraction = 0.8;      // the statistics take the particles below this fraction of H
  Real interior_depth = 3.0;      // a surface flag deeper than this below the top is a misfire [l0]
  // water_ring (position: a point of the casing axis; body: the impeller, optional)
  int bins = 36;                  // angular bins about the casing axis
  Real casing_radius = 0.0;       // [m]
  Real cavity_length = 0.0;       // 3D: the casing cavity's axial length [m]
  std::optional<PumpParams> impeller;  // the impeller's design (blades, radii, thickness, angle), with `body`
  Real formed_fraction = 0.85;    // the ring counts as formed once ring_fraction reaches this (docs/pump.md)
  std::optional<Real> average_from;  // the summary's averages from this time on [s]
};

// Leading edge of the fluid on the floor, two ways, both over the fluid particles within 3 l0 of
// the floor and measured from `wall` along `direction`:
//   leading  the farthest particle, ignoring up to two detached ones (a particle more than 2 l0
//            ahead of the next one), plus l0/2 for the particle's own extent, so Z = 1 at t = 0;
//   third    the third-farthest particle centre (the nearest of them when fewer than three):
//            the definition by which public peer codes (DualSPHysics, MPS-Basic) were scored on
//            Martin & Moyce, so that their errors and ringflow's compare.
// Columns `column` and `column_third` [m].
struct SurgeFrontProbe {
  std::string column, column_third;
  Real wall = 0.0, floor = 0.0, spacing = 0.0, column_width = 0.0;
  int direction = 1;
  std::string reference;  // absolute path, or empty
  struct Fronts {
    Real leading = 0.0, third = 0.0;  // [m] from the wall; 0 without fluid on the floor
  };
  Fronts evaluate(const ParticleSet& ps) const;
};

// Kernel-weighted mean pressure of the fluid and wall particles within `radius` of `position`
// (0 when none); with `fluid_only`, of the fluid particles alone (SPH's boundary particles carry a
// pressure from their own density, not the wall's: docs/scene-format.md, `sample`).
struct PressureProbe {
  std::string name, column;
  Vec3 position{};
  Real radius = 0.0;
  kernels::MpsWeight weight;
  bool hydrostatic = false, fluid_only = false;
  Real settle_time = 0.0, noise_window = 0.05;
  Real evaluate(const ParticleSet& ps) const;
};

// Water height at a vertical gauge through `position` (its foot: x, z and the floor's height y;
// in 2D the line is x = position[0]), by one of two definitions (docs/scene-format.md, `level`):
//   top particle    the highest fluid particle whose horizontal distance from the line is below
//                   `radius`, plus l0/2 for the particle's extent; like the wave gauges of most
//                   public codes it counts every particle above the gauge, a detached drop included;
//   water fraction  the top of the water standing on the floor: scanning up the line from l0/2
//                   above the foot in steps of l0/8, the water fraction (a Wendland C2
//                   interpolation l0^d sum_j W(|x - x_j|) of the fluid particles with support
//                   `radius`, whose mean over a lattice is exactly 1) must reach 1/2 within
//                   `radius` of that start (the water's bottom; SPH's boundary particles hold the
//                   water up to about 1.5 l0 off the floor), else the line is dry; the level is
//                   where it first falls below 1/2 again (linear between samples). Spray and sheets
//                   above an air gap do not count. At a flat surface it is the top particle's
//                   centre plus l0/2, as the other.
// Both less the foot's height position[1]; 0 when no water is on the line. Column `column` [m].
struct WaterHeightProbe {
  std::string name, column;
  Vec3 position{};
  Real radius = 0.0, spacing = 0.0;
  int dimension = 2;
  bool water_fraction = false;
  Real evaluate(const ParticleSet& ps) const;

 private:
  Real fraction_level(const ParticleSet& ps) const;
  // The fluid particles near the line, as (height, horizontal distance squared), sorted by height;
  // kept between calls so that the time loop does not allocate once it has grown.
  mutable std::vector<std::pair<Real, Real>> near_;
};

// The fluid's load on a body (columns force_x:<body>, force_y (, force_z, torque_x, torque_y in
// 3D), torque_z, power, omega along the motion's axis, angle).
struct BodyLoadProbe {
  std::string body;
  std::size_t index = 0;  // in the scene's [[body]] order
  Vec3 axis{0.0, 0.0, 1.0};
  int dimension = 2;
  std::vector<std::string> columns() const;
  void evaluate(const BodyLoad& load, const BodyState& state, std::vector<double>& out) const;
};

// A column of fluid at rest, the pressure of every fluid particle against rho g (H - y), H the
// top of the fluid regions: sampled every `sample_interval` from `settle_time` on, per particle
// (by id) the mean and variance of its pressure and its mean height. At the end, over the
// particles whose mean height is below depth_fraction H (docs/scene-format.md):
//   fluctuation  RMS over them of each one's temporal standard deviation, / (rho g H);
//   mean_error   mean over them of |time-mean p - rho g (H - y)|, / (rho g H);
//   drift        the mean pressure of the window's second half less the first half's, / (rho g H);
//   energy_ratio the fluid's kinetic energy per unit mass over g H / 2, averaged over the samples.
// Every step its column counts the fluid particles flagged as free surface deeper than
// interior_depth l0 below the top (misfires of the surface detection inside the fluid).
struct RestingColumnProbe {
  std::string name, column;
  Real settle_time = 1.0, sample_interval = 0.02, end_time = 0.0;
  Real bottom = 0.0, top = 0.0, depth_fraction = 0.8, interior_depth = 0.0;  // [m]
  Real rho_g = 0.0, g = 0.0;
  struct Statistics {
    Real fluctuation = 0.0, mean_error = 0.0, drift = 0.0, energy_ratio = 0.0;
    std::size_t samples = 0, particles = 0;
    long misfires = 0, most_misfires = 0;  // after settle_time: over all steps, in one step
  };
  // Per step (time t): the misfire count for the column, and a sample when one is due.
  double evaluate(const ParticleSet& ps, Real t);
  Statistics statistics() const;
  void reserve(std::size_t ids);
  // Its accumulators (a checkpoint), under `prefix`.
  void save_state(StateArchive& archive, const std::string& prefix) const;
  void restore_state(const StateArchive& archive, const std::string& prefix);

 private:
  struct Track {
    long n = 0;
    Real mean = 0.0, m2 = 0.0, y = 0.0;  // Welford's running mean and sum of squares; mean height
  };
  std::vector<Track> tracks_;            // by particle id
  Real half_count_[2] = {0.0, 0.0}, half_total_[2] = {0.0, 0.0};  // pressure samples of each half
  Real energy_sum_ = 0.0;
  std::size_t samples_ = 0;
  Real next_sample_ = -1.0;
  long misfires_ = 0, most_misfires_ = 0;
};

// The water ring of a liquid-ring pump, about the casing axis (z through `center`), from the fluid
// particles at every step (docs/pump.md: the measures and their definitions):
//   ring_fraction      the share of the water at r >= r_u - l0/2, r_u the inner radius of a uniform
//                      ring of the same water against the casing (blades ignored; the margin l0/2
//                      is the particles' distance from a surface);
//   ring_inner_radius  the mean over the angular bins of each bin's inner radius, the radius that
//                      holds its water as a full ring sector against the casing;
//   ring_offset        the offset from the casing axis of the circle fitted to those radii;
//   cell_volume_min/max (with an impeller) the gas volume of the cells between blades, smallest
//                      and largest: the free cell volume less the water in it [m^3; 2D m^2].
// From `average_from` on it averages per angular bin the inner radius, the blade tips'
// immersion (tip radius - inner radius there) and the gas-cell volume by cell angle, and the
// impeller's torque and power (summary.json).
struct WaterRingProbe {
  std::string name;
  Vec3 center{};
  int bins = 36, dimension = 2;
  Real casing_radius = 0.0, cavity_length = 1.0, spacing = 0.0, formed_fraction = 0.85, average_from = 0.0;
  bool has_impeller = false;
  std::size_t body_index = 0;
  PumpParams pump;
  Real cell_free = 0.0;  // free volume of one cell [m^3; 2D m^2]
  std::vector<std::string> columns() const;
  void evaluate(const ParticleSet& ps, Real t, const std::vector<BodyLoad>& loads, const std::vector<BodyState>& states,
                std::vector<double>& out);
  void reserve();
  struct Summary {
    Real formed_time = -1.0;  // first time ring_fraction >= formed_fraction; -1: never
    Real ring_fraction = 0.0, inner_radius = 0.0, uniform_radius = 0.0, offset = 0.0, offset_angle = 0.0;
    Real cell_min = 0.0, cell_max = 0.0, cell_min_angle = 0.0, cell_max_angle = 0.0;  // from the by-angle mean
    Real torque = 0.0, power = 0.0, water = 0.0;  // water: the fluid's volume [m^3; 2D m^2]
    std::size_t samples = 0;
    std::vector<Real> bin_angle, inner_radius_by_angle, tip_immersion_by_angle, cell_volume_by_angle;
  };
  Summary summary() const;
  // Its averages so far (a checkpoint), under `prefix`.
  void save_state(StateArchive& archive, const std::string& prefix) const;
  void restore_state(const StateArchive& archive, const std::string& prefix);

 private:
  Real turn_at(Real r) const;  // blade_turn from a table (reserve), linear between 256 radii
  std::vector<Real> turn_table_;
  std::vector<Real> bin_water_, cell_water_;
  std::vector<Real> sum_radius_, sum_immersion_, sum_cell_;
  std::vector<long> n_immersion_, n_cell_;
  Real sum_fraction_ = 0.0, sum_inner_ = 0.0, sum_offset_x_ = 0.0, sum_offset_y_ = 0.0, sum_torque_ = 0.0,
       sum_power_ = 0.0, last_uniform_ = 0.0, last_water_ = 0.0;
  std::size_t samples_ = 0;
  Real formed_time_ = -1.0;
};

struct ProbeSet {
  std::vector<SurgeFrontProbe> surge_fronts;
  std::vector<PressureProbe> pressures;
  std::vector<BodyLoadProbe> body_loads;
  std::vector<RestingColumnProbe> resting_columns;
  std::vector<WaterHeightProbe> water_heights;
  std::vector<WaterRingProbe> water_rings;
  // The columns in order, and which of them keep a history (the surge fronts and pressures: their
  // validation reads it).
  std::vector<std::string> columns() const;
  std::vector<std::uint8_t> keeps_history() const;
  // Appends one value per column; loads and states: one per body (empty without bodies).
  void evaluate(const ParticleSet& ps, Real time, const std::vector<BodyLoad>& loads,
                const std::vector<BodyState>& states, std::vector<double>& out);
  // The accumulators of the probes that average over the run (a checkpoint).
  void save_state(StateArchive& archive) const;
  void restore_state(const StateArchive& archive);
};

struct Scene;
// Builds the probes of a scene; `fluid_min`/`fluid_max` give the defaults (wall, floor, L).
ProbeSet make_probes(const Scene& scene, const Vec3& fluid_min, const Vec3& fluid_max);

}  // namespace ringflow
