#pragma once
// Weakly compressible SPH (Monaghan 1994), built from the scene's pieces only:
//   neighbours (Verlet list with a skin) -> one interaction pass: continuity (Eq. 5 form) with
//   optional density diffusion, momentum with the Tait pressure, artificial viscosity [+ laminar
//   viscosity] and gravity -> integrator (symplectic: two passes a step; Verlet: one).
// Boundaries: the MPS wall and dummy particles, as dynamic boundary particles (Crespo et al.
// 2007): their density follows the continuity equation, their pressure the equation of state,
// their positions are fixed. In the laminar term they show their own velocity, or with
// wall_velocity = NoSlip the no-slip extrapolation of Adami et al. 2012 (core/no_slip_wall.hpp).
#include <string>
#include <utility>
#include <vector>

#include "core/bodies.hpp"
#include "core/no_slip_wall.hpp"
#include "core/particles.hpp"
#include "core/reactions.hpp"
#include "core/stage.hpp"
#include "core/state_archive.hpp"
#include "kernels/sph_kernels.hpp"
#include "neighbor/cell_list.hpp"
#include "sph/pair_terms.hpp"

namespace ringflow::sph {


enum class Integrator { Symplectic, Verlet };
// The pressure of the wall, dummy and body particles: their own density through the equation of
// state, the density following the continuity equation (dynamic boundary particles, Crespo et
// al. 2007), or extrapolated from the fluid (Adami, Hu & Adams 2012, Eq. 27).
enum class Boundary { Dynamic, Adami };
enum class DiffusionTerm { Molteni, Fourtakas, Antuono };

struct SphSettings {
  int dimension = 2;
  Real spacing = 0.0;
  Real density = 1000.0;   // rho0
  Real viscosity = 0.0;    // laminar kinematic viscosity; 0 = no laminar term
  WallVelocity wall_velocity = WallVelocity::Body;  // what boundary particles show the laminar term
  Boundary boundary = Boundary::Dynamic;
  Vec3 gravity{};
  std::string kernel_name = "wendland-c2";
  kernels::SphKernel kernel = kernels::SphWendlandC2(1.0, 2);
  Real h = 0.0;            // smoothing length
  Real support = 0.0;      // kernel support radius [m]
  Real sound_speed = 0.0;  // c0
  Real tait_b = 0.0;       // B = c0^2 rho0 / 7
  Real alpha = 0.01;       // artificial viscosity
  Real delta = 0.1;        // density diffusion; 0 = off
  DiffusionTerm diffusion = DiffusionTerm::Fourtakas;
  Integrator integrator = Integrator::Symplectic;
  int verlet_steps = 40;
  Real mass = 0.0;         // rho0 l0^d, the same for every particle
  Real skin = 0.0;         // neighbour-list skin [m]
};

// The instruction set the interaction pass's pair loop runs in: any x86-64 (SSE2), or AVX-512
// (x86-64-v4) where the processor has it, chosen at run time; both give the same bits.
enum class PairLoopIsa { Baseline, X86_64_V4 };
const char* pair_loop_isa_name(PairLoopIsa isa);

class SphSolver {
 public:
  SphSolver(SphSettings settings, ParticleSet& particles);

  // Sets the densities to rho0 (pressure 0) unless already set, and builds the first list.
  void prepare();
  void particles_changed();
  void step(Real dt);
  // A checkpoint: besides the particle columns, the next step reads the Verlet list (from the
  // positions of its last build), the step and build counts, and the time-step limits of the
  // last interaction. restore_state() replaces prepare() after the particles were restored.
  void save_state(StateArchive& archive, const std::string& prefix) const;
  void restore_state(const StateArchive& archive, const std::string& prefix);
  // dt = cfl min(h / (c0 + max(u_max, mu_max)), sqrt(h / a_max)) [, 0.125 h^2 / nu], <= dt_max.
  Real stable_dt(Real u_max, Real cfl, Real dt_max) const;

  const SphSettings& settings() const { return s_; }
  // The stages step() runs, in order, with their timers.
  const Pipeline& pipeline() const { return pipeline_; }
  // What a step writes: positions, velocities, densities, pressures and the Verlet integrator's
  // previous values (a reordering of the lists changes the layout: every column then). In 2D the
  // z columns stay 0.
  ColumnSet changed_columns() const {
    using C = Column;
    return s_.dimension == 3 ? column_set({C::X, C::Y, C::Z, C::Vx, C::Vy, C::Vz, C::P, C::Rho, C::RhoPrev, C::VxPrev,
                                           C::VyPrev, C::VzPrev})
                             : column_set({C::X, C::Y, C::Vx, C::Vy, C::P, C::Rho, C::RhoPrev, C::VxPrev, C::VyPrev});
  }
  Pipeline& pipeline() { return pipeline_; }
  long list_builds() const { return list_builds_; }
  // The pass's pair list: each pair with a fluid end once (within support + skin at its build).
  const NeighborList& pair_list() const { return neighbors_; }
  Real max_acceleration() const { return a_max_; }

  // Rigid bodies: the states of the step about to run (the velocity of each body's rigid motion
  // enters the laminar load), one per body; an empty list turns the loads off. After step() (or
  // interact()), body_reactions() holds the fluid's force on each body particle from the last
  // interaction pass: the pair forces (pressure, artificial and laminar viscosity) that the fluid
  // particles exert on it (the coupling sums them into force and torque per body).
  void set_body_states(const std::vector<BodyState>& states) { body_states_ = &states; }
  const BodyReactions& body_reactions() const { return reactions_.reactions(); }

  // The right-hand side at the current state without advancing it (prepare() first): the
  // pressure from the current densities, the walls' extrapolated values and the density
  // gradients where the scene uses them, then one interaction pass giving the acceleration of
  // the fluid particles and the density rate of all (what a step integrates; the benchmark
  // times the pass with it).
  void interact();
  // The pair loop's instruction set for the solvers built from now on (a solver keeps the one it
  // was built with); set_pair_loop_isa returns false, and changes nothing, where the processor
  // lacks it.
  static PairLoopIsa pair_loop_isa();
  static bool set_pair_loop_isa(PairLoopIsa isa);
  const std::vector<Real>& density_rate() const { return drho_; }
  const std::vector<Real>& ax() const { return ax_; }
  const std::vector<Real>& ay() const { return ay_; }
  const std::vector<Real>& az() const { return az_; }

 private:
  void ensure_neighbors(bool may_reorder);
  // Particle i's squared displacement since the list was built.
  Real moved2(std::size_t i) const {
    const Real dx = ps_.x[i] - bx_[i], dy = ps_.y[i] - by_[i], dz = ps_.z[i] - bz_[i];
    return dx * dx + dy * dy + dz * dz;
  }
  void build_neighbors(bool reorder);
  // The Verlet and pair lists from the binned positions x, y, z (a build's, or a checkpoint's).
  void list_at(const Real* x, const Real* y, const Real* z);
  void update_pressure();
  // update_pressure's work on one particle, for the integrators to apply in their own loop as
  // soon as a particle's density is new (one pass over the particles a step instead of two).
  struct TaitUpdate {
    Real rho0, inv_rho0, b;
    Real *rho, *p, *inv_rho, *pressure_term;
    const std::uint8_t* kind;
    void operator()(std::size_t i) const;
  };
  TaitUpdate tait_update();
  void build_pipeline();
  void symplectic_predictor(Real dt);
  void symplectic_corrector(Real dt);
  void verlet_update(Real dt);
  void interaction_pass();
  // The laminar term needs the no-slip wall velocity (wall_velocity = NoSlip with viscosity).
  bool no_slip() const { return s_.wall_velocity == WallVelocity::NoSlip && s_.viscosity > 0.0; }
  bool adami() const { return s_.boundary == Boundary::Adami; }
  // The boundary particles' values from the fluid around them, before each interaction pass:
  // the no-slip velocity and/or the pressure (and density) of Adami et al.
  void extrapolate_walls();
  // Antuono et al. 2010: the renormalised density gradient of each fluid particle, before each
  // interaction pass (the density diffusion takes the pair's linear part out).
  bool renormalised_diffusion() const { return s_.delta > 0.0 && s_.diffusion == DiffusionTerm::Antuono; }
  void density_gradient();
  PairTerms pair_terms() const;
  template <bool NoSlip, bool ThreeD, class K>
  void interact_with(const K& kernel);
  void reduce_accumulators(Real& a_max2);
  void body_loads_of_pass();
  template <class K>
  void laminar_body_loads(const K& kernel, Real lam_coef, Real eta2);
  bool has_bodies() const { return body_states_ && !body_states_->empty(); }
  void partition_rows(int threads);
  int prepare_scatter();
  std::pair<std::size_t, std::size_t> thread_scatter(std::size_t columns, std::size_t n, Real** sum);
  void number_slots();

  SphSettings s_;
  ParticleSet& ps_;
  CellList cells_;
  NeighborList neighbors_;   // each pair with a fluid end once, in the row of its lower index
  std::vector<std::vector<Real>> accumulators_;  // per thread: density rate, acceleration x, y, z
  PairLoopIsa pair_loop_ = PairLoopIsa::Baseline;  // the pass's loop, chosen when the pipeline is built
  std::vector<std::size_t> partition_;  // per thread: its first row of the interaction pass (+ the end)
  long list_version_ = 0, partition_list_ = -1;  // list_at() calls; the one partition_ was made for
  std::vector<std::uint8_t> query_;
  std::vector<Real> bx_, by_, bz_;  // positions at the last list build
  std::vector<Real> ax_, ay_, az_, drho_;
  std::vector<Real> x0_, y0_, z0_, vx0_, vy0_, vz0_, rho0_;  // symplectic: the state at the step start
  std::vector<Real> pressure_term_;  // p / rho^2
  std::vector<Real> inv_rho_;
  std::vector<Real> wvx_, wvy_, wvz_;  // no-slip: the velocity each particle shows the laminar term
  std::vector<Real> grx_, gry_, grz_;  // Antuono diffusion: <grad rho>^L of each fluid particle
  // number_slots(): compact indices of the fluid, and of the boundary particles in fluid rows.
  std::vector<std::int32_t> slot_;
  std::vector<std::uint32_t> fluid_of_slot_, wall_of_slot_;
  Real a_max_ = 0.0, mu_max_ = 0.0;
  const std::vector<BodyState>* body_states_ = nullptr;
  ReactionBuffer reactions_;  // the fluid's force on each body particle (core/reactions.hpp)
  long step_count_ = 0;
  long list_builds_ = 0;
  bool list_valid_ = false;
  // The largest moved2() after the last position update, where the integrator measured it (no
  // body moves particles between its update and the next list check), else -1.
  Real moved2_ = -1.0;
  Pipeline pipeline_;
};

}  // namespace ringflow::sph
