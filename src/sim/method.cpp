#include "sim/method.hpp"

#include <stdexcept>

#include "mps/mps_solver.hpp"
#include "sim/solver_settings.hpp"
#include "sph/sph_solver.hpp"

namespace ringflow {

namespace {

class MpsMethod final : public MethodSolver {
 public:
  MpsMethod(mps::MpsSettings s, ParticleSet& ps) : solver_(std::move(s), ps) {}
  void prepare() override { solver_.prepare(); }
  void step(Real dt) override {
    const mps::StepReport report = solver_.step(dt);
    solve_ = report.solve;
    unknowns_ = report.unknowns;
    list_rows_ = report.list_rows;
  }
  Real stable_dt(Real u_max, Real cfl, Real dt_max) const override { return solver_.stable_dt(u_max, cfl, dt_max); }
  void particles_changed() override { solver_.particles_changed(); }
  ColumnSet changed_columns() const override { return solver_.changed_columns(); }
  void save_state(StateArchive& archive) const override {
    solver_.save_state(archive, "mps/");
    archive.put("mps/last_iterations", static_cast<std::int64_t>(solve_.iterations));
    archive.put("mps/last_residual", solve_.residual);
    archive.put("mps/last_converged", static_cast<std::int64_t>(solve_.converged));
    archive.put("mps/last_unknowns", static_cast<std::int64_t>(unknowns_));
  }
  void restore_state(const StateArchive& archive) override {
    solver_.restore_state(archive, "mps/");
    solve_.iterations = static_cast<int>(archive.integer("mps/last_iterations"));
    solve_.residual = archive.real("mps/last_residual");
    solve_.converged = archive.integer("mps/last_converged") != 0;
    unknowns_ = static_cast<std::size_t>(archive.integer("mps/last_unknowns"));
  }
  const Pipeline& pipeline() const override { return solver_.pipeline(); }
  Pipeline& pipeline() override { return solver_.pipeline(); }
  void set_body_states(const std::vector<BodyState>& states) override { solver_.set_body_states(states); }
  const BodyReactions& body_reactions() const override { return solver_.body_reactions(); }
  const mps::SolveStats* last_solve() const override { return &solve_; }
  const mps::CsrMatrix* pressure_matrix() const override { return &solver_.pressure_matrix(); }
  const std::vector<Real>* pressure_rhs() const override { return &solver_.pressure_rhs(); }
  const mps::CoarseSpace* pressure_coarse_space() const override { return solver_.pressure_coarse_space(); }
  std::size_t last_unknowns() const override { return unknowns_; }
  std::size_t last_list_rows() const override { return list_rows_; }
  bool measures_dissipation() const override { return solver_.settings().viscosity > 0.0; }
  Real viscous_dissipation() const override { return solver_.viscous_dissipation(); }
  Real pressure_power() const override { return solver_.pressure_power(); }
  Real collision_power() const override { return solver_.collision_power(); }

 private:
  mps::MpsSolver solver_;
  mps::SolveStats solve_;
  std::size_t unknowns_ = 0, list_rows_ = 0;
};

class SphMethod final : public MethodSolver {
 public:
  SphMethod(sph::SphSettings s, ParticleSet& ps) : solver_(std::move(s), ps) {}
  void prepare() override { solver_.prepare(); }
  void step(Real dt) override { solver_.step(dt); }
  Real stable_dt(Real u_max, Real cfl, Real dt_max) const override { return solver_.stable_dt(u_max, cfl, dt_max); }
  void particles_changed() override { solver_.particles_changed(); }
  ColumnSet changed_columns() const override { return solver_.changed_columns(); }
  void save_state(StateArchive& archive) const override { solver_.save_state(archive, "sph/"); }
  void restore_state(const StateArchive& archive) override { solver_.restore_state(archive, "sph/"); }
  const Pipeline& pipeline() const override { return solver_.pipeline(); }
  Pipeline& pipeline() override { return solver_.pipeline(); }
  void set_body_states(const std::vector<BodyState>& states) override { solver_.set_body_states(states); }
  const BodyReactions& body_reactions() const override { return solver_.body_reactions(); }

 private:
  sph::SphSolver solver_;
};

}  // namespace

std::unique_ptr<MethodSolver> make_method(const Scene& scene, Real expected_max_speed, ParticleSet& particles) {
  try {
    if (scene.simulation.method == Method::Sph)
      return std::make_unique<SphMethod>(sph_settings(scene, expected_max_speed), particles);
    return std::make_unique<MpsMethod>(mps_settings(scene), particles);
  } catch (const std::invalid_argument& e) {
    throw InputError(scene.file_label(), std::string(name_of(scene.simulation.method)), e.what());
  }
}

}  // namespace ringflow
