#pragma once
// What the time loop needs of a method: MPS and SPH behind one face (sim/ builds their settings
// from the scene; the solvers themselves never see it).
#include <memory>
#include <vector>

#include "core/bodies.hpp"
#include "core/particles.hpp"
#include "core/reactions.hpp"
#include "core/stage.hpp"
#include "core/state_archive.hpp"
#include "model/scene.hpp"
#include "mps/pressure_solver.hpp"

namespace ringflow {

class MethodSolver {
 public:
  virtual ~MethodSolver() = default;
  virtual void prepare() = 0;
  virtual void step(Real dt) = 0;  // throws NumericalError
  virtual Real stable_dt(Real u_max, Real cfl, Real dt_max) const = 0;
  virtual void particles_changed() = 0;
  // The particle columns a step may write (the rest keep their values while the particles keep
  // their layout, ParticleSet::layout()): what the run copies after each good step.
  virtual ColumnSet changed_columns() const = 0;
  // A checkpoint (io/checkpoint_file.hpp): what the next step reads beyond the particle columns.
  // restore_state() takes the place of prepare() once the particles are restored.
  virtual void save_state(StateArchive& archive) const = 0;
  virtual void restore_state(const StateArchive& archive) = 0;
  virtual const Pipeline& pipeline() const = 0;
  virtual Pipeline& pipeline() = 0;  // a restart restores the stages' counters
  virtual void set_body_states(const std::vector<BodyState>& states) = 0;
  // The fluid's force on each body particle over the last step (core/reactions.hpp).
  virtual const BodyReactions& body_reactions() const = 0;
  // The pressure solve of the last step (MPS), or null.
  virtual const mps::SolveStats* last_solve() const { return nullptr; }
  // The last step's pressure system (MPS), or null: for benchmarks of other solvers.
  virtual const mps::CsrMatrix* pressure_matrix() const { return nullptr; }
  virtual const std::vector<Real>* pressure_rhs() const { return nullptr; }
  // ... and the aggregates of its rows (the two-level preconditioner's coarse space), or null.
  virtual const mps::CoarseSpace* pressure_coarse_space() const { return nullptr; }
  // Rows of the last step's pressure system (MPS): the particles that carry an unknown pressure.
  virtual std::size_t last_unknowns() const { return 0; }
  // Particles with a neighbour row in the last step's list (MPS: the resting walls far from the
  // fluid have none).
  virtual std::size_t last_list_rows() const { return 0; }
  // MPS with viscosity: the power diagnostics of the last step (sim/coupling.hpp).
  virtual bool measures_dissipation() const { return false; }
  virtual Real viscous_dissipation() const { return 0.0; }
  virtual Real pressure_power() const { return 0.0; }
  virtual Real collision_power() const { return 0.0; }
};

// The scene's method on `particles`; expected_max_speed sets SPH's automatic sound speed.
std::unique_ptr<MethodSolver> make_method(const Scene& scene, Real expected_max_speed, ParticleSet& particles);

}  // namespace ringflow
