#pragma once
// The semi-implicit MPS step (Koshizuka & Oka 1996), built from the scene's pieces only:
//   explicit (gravity [+ viscosity, Eq. 9]) -> neighbours -> number density n* (Eq. 6) and free
//   surface -> pressure Poisson equation (source Eq. 10) -> pressure gradient (Eq. 8)
//   correction [-> collision model].
#include <cmath>
#include <string>
#include <vector>

#include "core/bodies.hpp"
#include "core/particles.hpp"
#include "core/no_slip_wall.hpp"
#include "core/reactions.hpp"
#include "core/stage.hpp"
#include "core/state_archive.hpp"
#include "kernels/registry.hpp"
#include "mps/lattice.hpp"
#include "mps/operators.hpp"
#include "mps/pressure_solver.hpp"
#include "mps/source_terms.hpp"
#include "neighbor/cell_list.hpp"

namespace ringflow::mps {

struct StepReport {
  SolveStats solve;
  std::size_t unknowns = 0;      // rows of the pressure system
  std::size_t surface_particles = 0;
  std::size_t list_rows = 0;     // particles with a neighbour row this step (fluid, bodies, walls near the fluid)
};

using ringflow::WallVelocity;  // what walls show the viscous term, Eq. (9) (core/no_slip_wall.hpp)

struct MpsSettings {
  int dimension = 2;
  Real spacing = 0.0;
  Real density = 1000.0;
  Real viscosity = 0.0;
  Vec3 gravity{};
  kernels::MpsWeight weight;
  LatticeConstants density_lattice, gradient_lattice, laplacian_lattice;
  GradientForm gradient_form{true, false};  // Eq. (8) with the minimum pressure
  Real surface_threshold = 0.97;
  // The Dirichlet value of a fluid particle on the free surface: 0 (the paper), or the pressure a
  // linear profile has at the particle when it vanishes half a spacing outside it, from the last
  // step's pressure gradient along the surface normal (docs/theory.md, "Free surface").
  bool extrapolate_surface_pressure = false;
  // > 0: a particle is on the free surface only if also fewer than this fraction of the lattice's
  // neighbour count lie within r_e (Tanaka & Masunaga 2010's count as an auxiliary criterion).
  Real surface_count_threshold = 0.0;
  WallVelocity wall_velocity = WallVelocity::Body;
  Real collision_distance = 0.0;  // [m]; 0 = off
  Real wall_collision_distance = 0.0;  // [m], between fluid and wall/dummy particles
  Real restitution = 0.2;
  bool clamp_negative_pressure = true;
  Real compressibility = 0.0;
  SourceTerm source = StandardSource{};
  Preconditioner preconditioner = Preconditioner::TwoLevel;
  Real solver_tolerance = 1e-8;
  int solver_max_iterations = 2000;
  int reorder_interval = 20;  // steps between locality reorderings
};

class MpsSolver {
 public:
  MpsSolver(MpsSettings settings, ParticleSet& particles);

  // Builds the neighbour list and number density of the initial state.
  void prepare();
  // Call after particles were added or removed between steps (keeps the density history).
  void particles_changed() { resize_work_arrays(); build_neighbors(false); }

  StepReport step(Real dt);

  // A checkpoint: besides the particle columns, the next step reads the neighbour list and cell
  // bins of this step (built at r*, not at the positions the step ended with), the step count
  // that times the reordering and Eq. (11)'s last step length. restore_state() replaces
  // prepare() after the particles were restored (the density history is in the columns).
  void save_state(StateArchive& archive, const std::string& prefix) const;
  void restore_state(const StateArchive& archive, const std::string& prefix);

  // dt from the CFL number, the viscous limit and dt_max.
  Real stable_dt(Real u_max, Real cfl, Real dt_max) const;

  const MpsSettings& settings() const { return s_; }
  // The last step's pressure system A p = b (its rows are the unknowns' particles); for the
  // benchmarks that try other solvers on it (bench/amg_bench.cpp).
  const CsrMatrix& pressure_matrix() const { return matrix_; }
  const std::vector<Real>& pressure_rhs() const { return rhs_; }
  // The aggregates of the last solve's rows, when the preconditioner is two-level; else null.
  const CoarseSpace* pressure_coarse_space() const {
    return s_.preconditioner == Preconditioner::TwoLevel ? &coarse_ : nullptr;
  }
  // The stages step() runs, in order, with their timers (built from the settings and the bodies).
  const Pipeline& pipeline() const { return pipeline_; }
  // What a step writes: positions, velocities, pressures, the number densities of Eq. (11)'s
  // history and the free-surface flags (a reordering changes the layout: every column then). In
  // 2D the z columns stay 0.
  ColumnSet changed_columns() const {
    using C = Column;
    return s_.dimension == 3
               ? column_set({C::X, C::Y, C::Z, C::Vx, C::Vy, C::Vz, C::P, C::N, C::NPrev, C::NPrev2, C::FreeSurface})
               : column_set({C::X, C::Y, C::Vx, C::Vy, C::P, C::N, C::NPrev, C::NPrev2, C::FreeSurface});
  }
  Pipeline& pipeline() { return pipeline_; }

  // Rigid bodies: the states of the step about to run (the velocity of each body's rigid motion
  // enters the viscous load), one per body; an empty list turns the load passes off. After
  // step(), body_reactions() holds the fluid's force on each body particle: the reactions of the
  // viscous (Eq. 9), pressure-gradient (Eq. 8) and collision pair terms between fluid particles
  // and the body's particles (the coupling sums them into force and torque per body).
  void set_body_states(const std::vector<BodyState>& states) {
    body_states_ = &states;
    build_pipeline();
  }
  const BodyReactions& body_reactions() const { return reactions_.reactions(); }
  // With bodies and viscosity: the viscous dissipation of the last step [W] (W/m in 2D): the
  // pair terms' sum over pairs with a fluid end of m nu (2d/(lambda n0)) w_ij |u_j - u_i|^2 (fluid
  // pairs once), plus the power of the traction part the pair terms lack on moving bodies (see
  // add_viscous_body_loads). It balances the shaft power with dKE/dt (docs/bodies.md).
  Real viscous_dissipation() const { return dissipation_; }
  // ... and the rate at which the pressure correction and the collision model changed the fluid's
  // kinetic energy in the last step [W] (W/m in 2D): the work of the body's pressure and
  // collision loads plus the schemes' own (non-conservative) work.
  Real pressure_power() const { return pressure_power_; }
  Real collision_power() const { return collision_power_; }
  const CellList& cells() const { return cells_; }
  const NeighborList& neighbors() const { return neighbors_; }
  // Particles with a neighbour row in the last list: the fluid, body particles, and the wall
  // particles that have fluid or a body particle within a cell of them (or could carry a pressure
  // of their own).
  std::size_t list_rows() const { return list_rows_; }
  Real list_radius() const { return list_radius_; }
  Real particle_mass() const { return s_.density * std::pow(s_.spacing, s_.dimension); }

 private:
  void build_pipeline();
  bool has_bodies() const { return body_states_ && !body_states_->empty(); }
  bool no_slip() const { return s_.wall_velocity == WallVelocity::NoSlip; }
  // The rigid velocity of the point a viscous body load acts at (add_viscous_body_loads), for body
  // particle j and the body's rigid velocity ub_i at the fluid particle: body particle j's own,
  // or with no-slip the midpoint's, (u_j + u_b(x_i)) / 2 (u_b is linear in x).
  Vec3 lever_velocity(std::size_t j, const Vec3& ub_i) const {
    if (!no_slip()) return {ps_.vx[j], ps_.vy[j], ps_.vz[j]};
    return {0.5 * (ps_.vx[j] + ub_i[0]), 0.5 * (ps_.vy[j] + ub_i[1]), 0.5 * (ps_.vz[j] + ub_i[2])};
  }
  void resize_work_arrays();
  void build_neighbors(bool reorder);
  // The neighbour list from the binned positions x, y, z (the step's, or a checkpoint's).
  void list_at(const Real* x, const Real* y, const Real* z);
  void update_density_history();
  // The number density (and neighbour count) of each resting wall particle from the walls and
  // dummies alone, by particle id: what it is while no fluid comes near.
  void measure_resting_walls();
  // Sets out[i] = value for the resting wall particles without a row this step.
  void fill_rowless_walls(Real* out, const std::vector<Real>& value_by_id) const;
  void extrapolate_wall_velocity();
  void viscous_acceleration();
  void explicit_step(Real dt);
  void compute_number_density();
  void assemble_pressure_system(Real dt);
  template <class W, class S>
  void assemble_rows(const W& w, const S& source, Real dt);
  void surface_dirichlet_values();
  void solve_pressure();
  void correct(Real dt);
  void collide(Real dt);
  void reset_body_loads();
  void add_viscous_body_loads();
  void measure_dissipation();
  void add_pressure_body_loads();

  MpsSettings s_;
  ParticleSet& ps_;
  Real list_radius_ = 0.0;
  Real near_radius_ = 0.0;
  CellList cells_;
  NeighborList neighbors_;
  long step_count_ = 0;
  std::vector<Real> lx_, ly_, lz_;  // the positions the neighbour list and cells were built at

  std::vector<std::uint8_t> query_;  // which particles get a neighbour list
  // A resting wall particle (no body) with no fluid or body particle in or next to its cell gets
  // no row: its number density is then that of the resting walls and dummies alone, measured once
  // (by particle id),
  // and on the surface it carries no pressure, so no operator needs its row. One that its walls
  // and dummies alone keep off the surface (a concave corner by the neighbour count) takes part
  // in the pressure system and keeps its row (keeps_row_by_id_).
  std::vector<std::uint8_t> moving_, near_moving_, keeps_row_by_id_;
  std::vector<std::uint8_t> scratch_flags_, near_flags_;  // the body-load and wall-velocity passes: who is near whom
  std::vector<Real> resting_n_by_id_, resting_count_by_id_;
  std::size_t list_rows_ = 0;
  std::vector<Real> ax_, ay_, az_;  // per-particle work arrays (accelerations, gradients)
  // wall_velocity = no-slip: the velocity each particle shows the viscous term, a fluid
  // particle's own, a wall or body particle's extrapolation (extrapolate_wall_velocity).
  std::vector<Real> wvx_, wvy_, wvz_;
  std::vector<Real> neighbor_count_;  // particles within r_e of the number density (count criterion)
  Real lattice_count_ = 0.0;           // ... at an interior particle of the lattice
  std::vector<std::uint8_t> unknown_;  // whether each particle is a pressure unknown this step
  std::vector<std::int32_t> row_of_;  // particle -> pressure unknown, -1 when none
  std::vector<Real> dirichlet_;       // the pressure of each particle that is not an unknown
  std::vector<std::uint32_t> particle_of_row_;
  std::vector<std::int32_t> row_size_;
  CsrMatrix matrix_;
  CoarseSpace coarse_;  // the two-level preconditioner's aggregates (solve_pressure)
  std::vector<Real> rhs_, solution_;
  PcgSolver pcg_;
  Pipeline pipeline_;
  StepReport report_;
  const std::vector<BodyState>* body_states_ = nullptr;
  ReactionBuffer reactions_;
  Real dissipation_ = 0.0, pressure_power_ = 0.0, collision_power_ = 0.0, rigid_power_ = 0.0;
  Real last_dt_ = 0.0;  // the last completed step's length (Eq. 11's history rate); 0 before the first
};

}  // namespace ringflow::mps
