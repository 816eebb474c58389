#include "sph/sph_solver.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string_view>
#include <stdexcept>
#include <type_traits>

// GCC on x86-64 also compiles the SPH pair loop for x86-64-v4 (pair_rows_v4); elsewhere the
// baseline loop alone.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define RINGFLOW_PAIR_LOOP_V4 1
#else
#define RINGFLOW_PAIR_LOOP_V4 0
#endif

namespace ringflow::sph {

namespace {
constexpr long kReorderBuilds = 10;  // list builds between locality reorderings
}  // namespace

SphSolver::SphSolver(SphSettings settings, ParticleSet& particles) : s_(std::move(settings)), ps_(particles) {
  build_pipeline();
}

// The step, built once. Symplectic: neighbours, interaction, predictor (half step), neighbours
// (never reordered: the step-start state is indexed by particle), interaction, corrector.
// Verlet: neighbours, interaction, update.
void SphSolver::build_pipeline() {
  pipeline_.clear();
  const Real l0 = s_.spacing;
  std::ostringstream os;
  os << "cell list, Verlet list to " << (s_.support + s_.skin) / l0
     << " l0, rebuilt when a particle has moved half the skin (" << s_.skin / l0 << " l0), sorted by cell";
  const std::string neighbours = os.str();
  os.str("");
  os << "one pass: kernel " << s_.kernel_name << " (h = " << s_.h / l0 << " l0, support "
     << s_.support / l0 << " l0); continuity";
  if (s_.delta > 0.0)
    os << " + density diffusion ("
       << (s_.diffusion == DiffusionTerm::Fourtakas ? "Fourtakas 2019"
           : s_.diffusion == DiffusionTerm::Antuono ? "Antuono 2010, renormalised gradients"
                                                    : "Molteni & Colagrossi 2009")
       << ", delta = " << s_.delta << ")";
  else
    os << " (no density diffusion)";
  os << "; momentum: Tait pressure (c0 = " << s_.sound_speed << " m/s), artificial viscosity alpha = " << s_.alpha;
  os << (s_.viscosity > 0.0 ? ", laminar viscosity (Lo & Shao)" : ", no laminar viscosity") << ", gravity";
  pair_loop_ = pair_loop_isa();
  os << "; pair loop " << pair_loop_isa_name(pair_loop_);
  if (no_slip()) os << "; the laminar term's walls show the no-slip velocity";
  if (adami())
    os << "; boundaries: wall and dummy particles with the pressure extrapolated from the fluid (Adami et al. 2012), "
          "fixed positions";
  else
    os << "; boundaries: wall and dummy particles as dynamic boundary particles (continuity + equation of state, "
          "fixed positions, density >= rho0)";
  const std::string interaction = os.str();
  os.str("");
  os << "from the fluid within the kernel support (Shepard weights W, Adami, Hu & Adams 2012):";
  if (adami()) os << " the pressure (Eq. 27, p >= 0) and its density by the equation of state";
  if (adami() && no_slip()) os << ";";
  if (no_slip()) os << " the no-slip velocity u_b - (mean of u - u_b) for the laminar term (core/no_slip_wall.hpp)";
  const std::string walls = os.str();
  // The pass reads the wall values of the state it is evaluated at.
  const std::string gradient =
      "the renormalised density gradient L_i sum_j V_j (rho_j - rho_i) grad W of each fluid particle over its fluid "
      "neighbours (Antuono et al. 2010), for the density diffusion";
  const auto add_walls = [&](const std::string& text) {
    if (no_slip() || adami()) pipeline_.add("walls", text, [this](Real) { extrapolate_walls(); });
    if (renormalised_diffusion())
      pipeline_.add("density_gradient", text == walls ? gradient : "the same at the half step",
                    [this](Real) { density_gradient(); });
  };
  if (s_.integrator == Integrator::Symplectic) {
    pipeline_.add("neighbors", neighbours, [this](Real) { ensure_neighbors(true); });
    add_walls(walls);
    pipeline_.add("interaction", interaction, [this](Real) { interaction_pass(); });
    pipeline_.add("predictor", "symplectic: half step of positions, velocities and densities",
                  [this](Real dt) { symplectic_predictor(dt); });
    pipeline_.add("neighbors", "at the half step (rebuilt only if a particle moved half the skin)",
                  [this](Real) { ensure_neighbors(false); });
    add_walls("the same at the half step");
    pipeline_.add("interaction", "the same pass at the half step", [this](Real) { interaction_pass(); });
    pipeline_.add("corrector", "symplectic: rho^{n+1} = rho^n (2 - eps) / (2 + eps), positions and velocities",
                  [this](Real dt) { symplectic_corrector(dt); });
  } else {
    os.str("");
    os << "leapfrog over two steps, a first-order step every " << s_.verlet_steps << " steps";
    const std::string verlet = os.str();
    pipeline_.add("neighbors", neighbours, [this](Real) { ensure_neighbors(true); });
    add_walls(walls);
    pipeline_.add("interaction", interaction, [this](Real) { interaction_pass(); });
    pipeline_.add("verlet", verlet, [this](Real dt) { verlet_update(dt); });
  }
}

void SphSolver::prepare() {
  const std::size_t n = ps_.size();
  // Fluid starts in hydrostatic balance below the highest fluid particle (+ l0/2), from the Tait
  // equation inverted: rho = rho0 (1 + rho0 |g| depth / B)^(1/7); boundary particles at rho0.
  const Real g = std::sqrt(s_.gravity[0] * s_.gravity[0] + s_.gravity[1] * s_.gravity[1] + s_.gravity[2] * s_.gravity[2]);
  Real top = -1e300;
  auto height = [&](std::size_t i) {  // along -g
    return g > 0.0 ? -(s_.gravity[0] * ps_.x[i] + s_.gravity[1] * ps_.y[i] + s_.gravity[2] * ps_.z[i]) / g : 0.0;
  };
  for (std::size_t i = 0; i < n; ++i)
    if (is_fluid(ps_.kind[i])) top = std::max(top, height(i) + 0.5 * s_.spacing);
  for (std::size_t i = 0; i < n; ++i) {
    if (!(ps_.rho[i] > 0.0)) {
      ps_.rho[i] = s_.density;
      if (is_fluid(ps_.kind[i]) && g > 0.0)
        ps_.rho[i] = s_.density * std::pow(1.0 + s_.density * g * (top - height(i)) / s_.tait_b, 1.0 / 7.0);
    }
    ps_.rho_prev[i] = ps_.rho[i];
    ps_.vx_prev[i] = ps_.vx[i];
    ps_.vy_prev[i] = ps_.vy[i];
    ps_.vz_prev[i] = ps_.vz[i];
  }
  particles_changed();
  update_pressure();
}

void SphSolver::particles_changed() {
  const std::size_t n = ps_.size();
  for (auto* v : {&bx_, &by_, &bz_, &ax_, &ay_, &az_, &drho_, &x0_, &y0_, &z0_, &vx0_, &vy0_, &vz0_, &rho0_, &pressure_term_, &inv_rho_})
    v->resize(n);
  if (no_slip())
    for (auto* v : {&wvx_, &wvy_, &wvz_}) v->resize(n);
  if (renormalised_diffusion())
    for (auto* v : {&grx_, &gry_, &grz_}) v->resize(n);
  list_valid_ = false;
  moved2_ = -1.0;
}

void SphSolver::build_neighbors(bool reorder) {
  const std::size_t n = ps_.size();
  const Real radius = s_.support + s_.skin;
  cells_.build(ps_.x.data(), ps_.y.data(), ps_.z.data(), n, radius, s_.dimension);
  if (reorder) {  // memory follows space: neighbours sit close in the arrays
    ps_.permute(cells_.sorted_indices());
    cells_.build(ps_.x.data(), ps_.y.data(), ps_.z.data(), n, radius, s_.dimension);
    update_pressure();  // p / rho^2 and 1 / rho are indexed by particle: recompute them in the new order
  }
  list_at(ps_.x.data(), ps_.y.data(), ps_.z.data());
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    bx_[i] = ps_.x[i];
    by_[i] = ps_.y[i];
    bz_[i] = ps_.z[i];
  }
  list_valid_ = true;
  moved2_ = -1.0;
  ++list_builds_;
}

// Each pair once, and only pairs with a fluid end (boundary pairs do not move relative to each
// other, so a wall far from the fluid costs nothing): a fluid pair in the row of its lower index,
// a fluid-boundary pair in the fluid particle's row. Boundary rows stay empty. The cell search
// writes this half list directly (`once`: the fluid).
void SphSolver::list_at(const Real* x, const Real* y, const Real* z) {
  const std::size_t n = ps_.size();
  query_.resize(n);
  for (std::size_t i = 0; i < n; ++i) query_[i] = is_fluid(ps_.kind[i]);
  cells_.neighbor_list(x, y, z, s_.support + s_.skin, query_.data(), neighbors_, 0.0, query_.data());
  ++list_version_;
  if (no_slip() || adami() || renormalised_diffusion()) number_slots();
}

void SphSolver::save_state(StateArchive& archive, const std::string& prefix) const {
  archive.put(prefix + "step_count", static_cast<std::int64_t>(step_count_));
  archive.put(prefix + "list_builds", static_cast<std::int64_t>(list_builds_));
  archive.put(prefix + "list_valid", static_cast<std::int64_t>(list_valid_));
  archive.put(prefix + "a_max", a_max_);
  archive.put(prefix + "mu_max", mu_max_);
  archive.put(prefix + "list_x", bx_);
  archive.put(prefix + "list_y", by_);
  archive.put(prefix + "list_z", bz_);
}

void SphSolver::restore_state(const StateArchive& archive, const std::string& prefix) {
  const std::size_t n = ps_.size();
  particles_changed();  // sizes the work arrays
  step_count_ = archive.integer(prefix + "step_count");
  list_builds_ = archive.integer(prefix + "list_builds");
  a_max_ = archive.real(prefix + "a_max");
  mu_max_ = archive.real(prefix + "mu_max");
  bx_ = archive.array<Real>(prefix + "list_x", n);
  by_ = archive.array<Real>(prefix + "list_y", n);
  bz_ = archive.array<Real>(prefix + "list_z", n);
  update_pressure();
  moved2_ = -1.0;
  list_valid_ = archive.integer(prefix + "list_valid") != 0;
  if (!list_valid_) return;
  // The list of the last build, from the positions it was built at.
  cells_.build(bx_.data(), by_.data(), bz_.data(), n, s_.support + s_.skin, s_.dimension);
  list_at(bx_.data(), by_.data(), bz_.data());
}

// Compact indices for the passes that scatter sums to one kind of particle: a fluid particle's
// slot among the fluid, a boundary particle's among the boundary particles in some fluid row (the
// only ones a fluid particle can reach before the next build). Their accumulators then hold a
// few columns per fluid particle or wall particle near the fluid, not per particle: a 3D tank's
// walls far outnumber its fluid. Vectors keep their capacity: no allocation once sized.
void SphSolver::number_slots() {
  const std::size_t n = ps_.size();
  slot_.assign(n, -1);
  fluid_of_slot_.clear();
  wall_of_slot_.clear();
  for (std::size_t i = 0; i < n; ++i)
    if (is_fluid(ps_.kind[i])) {
      slot_[i] = static_cast<std::int32_t>(fluid_of_slot_.size());
      fluid_of_slot_.push_back(static_cast<std::uint32_t>(i));
    }
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t s = neighbors_.offsets[i]; s < neighbors_.offsets[i + 1]; ++s) {
      const std::uint32_t j = neighbors_.indices[s];
      if (is_fluid(ps_.kind[j]) || slot_[j] >= 0) continue;
      slot_[j] = static_cast<std::int32_t>(wall_of_slot_.size());
      wall_of_slot_.push_back(j);
    }
  if (!adami()) return;
  // Until the next build no fluid particle reaches the boundary particles out of every row:
  // p = 0, rho0 (they may have been near the fluid before), which extrapolate_walls() leaves alone.
  for (std::size_t j = 0; j < n; ++j) {
    if (is_fluid(ps_.kind[j]) || slot_[j] >= 0) continue;
    ps_.p[j] = 0.0;
    ps_.rho[j] = s_.density;
    inv_rho_[j] = 1.0 / s_.density;
    pressure_term_[j] = 0.0;
  }
}

void SphSolver::ensure_neighbors(bool may_reorder) {
  if (list_valid_) {
    // The list holds every pair within support + skin at its build: it stays complete while no
    // particle has moved more than half the skin since. The integrator measured it where nothing
    // else moves the particles (no bodies); else a pass of its own.
    Real worst = moved2_;
    moved2_ = -1.0;
    if (worst < 0.0) {
      const std::size_t n = ps_.size();
      worst = 0.0;
#pragma omp parallel for reduction(max : worst) schedule(static)
      for (std::size_t i = 0; i < n; ++i) worst = std::max(worst, moved2(i));
    }
    if (4.0 * worst < s_.skin * s_.skin) return;
  }
  build_neighbors(may_reorder && list_builds_ % kReorderBuilds == 0);
}

// Tait: p = B ((rho/rho0)^7 - 1). Boundary particles keep rho >= rho0 (dynamic boundary
// condition: a wall never pulls fluid towards itself).
inline void SphSolver::TaitUpdate::operator()(std::size_t i) const {
  if (!is_fluid(kind[i]) && rho[i] < rho0) rho[i] = rho0;
  const Real r = rho[i] * inv_rho0;
  const Real r2 = r * r, r4 = r2 * r2;
  p[i] = b * (r4 * r2 * r - 1.0);
  const Real inv = 1.0 / rho[i];
  inv_rho[i] = inv;
  pressure_term[i] = p[i] * inv * inv;
}

// Raw pointers: the compiler cannot tell the columns apart through ps_ and would reload them.
SphSolver::TaitUpdate SphSolver::tait_update() {
  return {s_.density, 1.0 / s_.density, s_.tait_b, ps_.rho.data(), ps_.p.data(), inv_rho_.data(), pressure_term_.data(),
          ps_.kind.data()};
}

void SphSolver::update_pressure() {
  const std::size_t n = ps_.size();
  const TaitUpdate tait = tait_update();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) tait(i);
}

void SphSolver::interact() {
  ensure_neighbors(false);
  update_pressure();
  if (no_slip() || adami()) extrapolate_walls();
  if (renormalised_diffusion()) density_gradient();
  interaction_pass();
}

void SphSolver::interaction_pass() {
  const bool three_d = s_.dimension == 3;
  std::visit([&](const auto& k) {
    if (no_slip()) three_d ? interact_with<true, true>(k) : interact_with<true, false>(k);
    else three_d ? interact_with<false, true>(k) : interact_with<false, false>(k);
  }, s_.kernel);
}

// The boundary particles' values from the fluid, with the kernel W as the Shepard weight over
// its support (Adami, Hu & Adams 2012):
//   no-slip velocity (core/no_slip_wall.hpp):  u_w = u_b(x_w) - sum_f W_wf (u_f - u_b(x_f)) / sum_f W_wf;
//   pressure (their Eq. 27):  p_w = (sum_f p_f W_wf + (g - a_w) . sum_f rho_f (x_w - x_f) W_wf) / sum_f W_wf,
// a_w the wall particle's acceleration (a body's centripetal omega x (omega x (x_w - c)); the
// angular and linear accelerations of a body are left out), and rho_w from p_w by the Tait
// equation. The wall keeps p_w >= 0 as the dynamic boundary keeps rho >= rho0: a wall never pulls
// the fluid towards itself. A boundary particle without fluid in reach keeps its velocity and
// gets p = 0, rho = rho0. Every fluid-boundary pair sits in the fluid particle's row of the pair
// list, so the sums are gathered there and scattered to the wall particle, into each thread's
// accumulators (the pass overwrites them next), then added in thread order: the same sums at a
// given thread count.
void SphSolver::extrapolate_walls() {
  constexpr std::size_t kSums = 8;  // W, W (u - u_b) [3], W p, W rho (x_w - x_f) [3]
  const bool velocity = no_slip(), pressure = adami();
  std::visit([&](const auto& kernel) {
    const Real* x = ps_.x.data();
    const Real* y = ps_.y.data();
    const Real* z = ps_.z.data();
    const Real* vx = ps_.vx.data();
    const Real* vy = ps_.vy.data();
    const Real* vz = ps_.vz.data();
    const std::uint8_t* kind = ps_.kind.data();
    const std::int32_t* body = ps_.body.data();
    const std::vector<BodyState>* states = has_bodies() ? body_states_ : nullptr;
    const auto& nl = neighbors_;
    const Real support2 = s_.support * s_.support;
    const std::int32_t* slot = slot_.data();
    const std::size_t slots = wall_of_slot_.size();
    const int threads = prepare_scatter();
#pragma omp parallel num_threads(threads)
    {
      Real* sum[kSums];
      const std::pair<std::size_t, std::size_t> rows = thread_scatter(kSums, slots, sum);
      for (std::size_t i = rows.first; i < rows.second; ++i) {
        const Vec3 xi{x[i], y[i], z[i]};
        const Real pi = ps_.p[i], rhoi = ps_.rho[i];
        for (std::uint32_t s = nl.offsets[i]; s < nl.offsets[i + 1]; ++s) {
          const std::uint32_t j = nl.indices[s];
          if (is_fluid(kind[j])) continue;
          const Real dx = xi[0] - x[j], dy = xi[1] - y[j], dz = xi[2] - z[j];
          const Real r2 = dx * dx + dy * dy + dz * dz;
          if (r2 >= support2) continue;
          const Real w = kernel.w(std::sqrt(r2));
          const auto k = static_cast<std::size_t>(slot[j]);  // every boundary particle in a row has one
          sum[0][k] += w;
          if (velocity) {
            // u_b at the fluid particle: the body's rigid motion there, or the wall's own velocity.
            const std::int32_t b = states ? body[j] : -1;
            const Vec3 ub = b >= 0 ? (*states)[static_cast<std::size_t>(b)].velocity_at(xi) : Vec3{vx[j], vy[j], vz[j]};
            sum[1][k] += w * (vx[i] - ub[0]);
            sum[2][k] += w * (vy[i] - ub[1]);
            sum[3][k] += w * (vz[i] - ub[2]);
          }
          if (pressure) {
            sum[4][k] += w * pi;
            const Real wr = -w * rhoi;  // x_w - x_f = -(dx, dy, dz)
            sum[5][k] += wr * dx;
            sum[6][k] += wr * dy;
            sum[7][k] += wr * dz;
          }
        }
      }
#pragma omp barrier
      const Real rho0 = s_.density, inv_b = 1.0 / s_.tait_b;
      const Vec3 g = s_.gravity;
      // The fluid shows the laminar term its own velocity. (The pass reads no other particle:
      // the boundary particles out of every fluid row were given p = 0, rho0 by number_slots().)
      if (velocity) {
        const std::size_t fluid = fluid_of_slot_.size();
#pragma omp for schedule(static) nowait
        for (std::size_t k = 0; k < fluid; ++k) {
          const std::uint32_t i = fluid_of_slot_[k];
          wvx_[i] = vx[i];
          wvy_[i] = vy[i];
          wvz_[i] = vz[i];
        }
      }
#pragma omp for schedule(static) nowait  // the region ends here: its join is the barrier
      for (std::size_t k = 0; k < slots; ++k) {
        const std::uint32_t j = wall_of_slot_[k];
        if (velocity) {
          wvx_[j] = vx[j];
          wvy_[j] = vy[j];
          wvz_[j] = vz[j];
        }
        Real t[kSums] = {};
        for (const auto& other : accumulators_)
          for (std::size_t c = 0; c < kSums; ++c) t[c] += other[c * slots + k];
        if (pressure) {
          Real p = 0.0;
          if (t[0] > 0.0) {
            Vec3 a{};  // the wall particle's acceleration: a body's centripetal one
            const std::int32_t b = states ? body[j] : -1;
            if (b >= 0) {
              const BodyState& st = (*states)[static_cast<std::size_t>(b)];
              const Vec3 u = st.velocity_at({x[j], y[j], z[j]});
              const Vec3 rel{u[0] - st.velocity[0], u[1] - st.velocity[1], u[2] - st.velocity[2]};  // omega x r
              const Vec3& om = st.angular_velocity;
              a = {om[1] * rel[2] - om[2] * rel[1], om[2] * rel[0] - om[0] * rel[2], om[0] * rel[1] - om[1] * rel[0]};
            }
            p = (t[4] + (g[0] - a[0]) * t[5] + (g[1] - a[1]) * t[6] + (g[2] - a[2]) * t[7]) / t[0];
            p = std::max(p, Real(0.0));
          }
          const Real rho = rho0 * std::pow(1.0 + p * inv_b, 1.0 / 7.0);
          ps_.p[j] = p;
          ps_.rho[j] = rho;
          inv_rho_[j] = 1.0 / rho;
          pressure_term_[j] = p / (rho * rho);
        }
        if (velocity && t[0] > 0.0) {  // no fluid in reach: its own velocity
          wvx_[j] -= t[1] / t[0];
          wvy_[j] -= t[2] / t[0];
          wvz_[j] -= t[3] / t[0];
        }
      }
    }
  }, s_.kernel);
}

// The renormalised density gradient (Antuono et al. 2010; Randles & Libersky 1996's correction):
//   <grad rho>_i = L_i sum_j V_j (rho_j - rho_i) grad_i W_ij,  L_i = [sum_j V_j (r_j - r_i) (x) grad_i W_ij]^-1,
// over the fluid neighbours (V_j = m / rho_j), exact for a linear density field whatever the
// neighbourhood: at a free surface or a wall the truncated sums are corrected by L_i. Each pair is
// evaluated once and both ends get their share, in each thread's accumulators (the pass
// overwrites them next), added in thread order. A particle whose matrix is near singular (fewer
// than d independent directions among its neighbours: a drop, a thin jet) gets 0, and the
// diffusion is Molteni's there.
void SphSolver::density_gradient() {
  constexpr std::size_t kSums = 9;  // M: xx, xy, xz, yy, yz, zz; b: x, y, z
  std::visit([&](const auto& kernel) {
    const Real* x = ps_.x.data();
    const Real* y = ps_.y.data();
    const Real* z = ps_.z.data();
    const Real* rho = ps_.rho.data();
    const Real* inv_rho = inv_rho_.data();
    const std::uint8_t* kind = ps_.kind.data();
    const auto& nl = neighbors_;
    const Real support2 = s_.support * s_.support;
    const Real m = s_.mass;
    const bool three_d = s_.dimension == 3;
    const std::int32_t* slot = slot_.data();
    const std::size_t slots = fluid_of_slot_.size();
    const int threads = prepare_scatter();
#pragma omp parallel num_threads(threads)
    {
      Real* sum[kSums];
      const std::pair<std::size_t, std::size_t> rows = thread_scatter(kSums, slots, sum);
      // In 2D the z sums (columns 2, 4, 5, 8) stay 0 and are not read: the rows skip them.
      auto gather_rows = [&](auto three_d_tag) {
        constexpr bool ThreeD = decltype(three_d_tag)::value;
        for (std::size_t i = rows.first; i < rows.second; ++i) {
          const Real xi = x[i], yi = y[i], zi = ThreeD ? z[i] : 0.0, rhoi = rho[i], vi = m * inv_rho[i];
          for (std::uint32_t s = nl.offsets[i]; s < nl.offsets[i + 1]; ++s) {
            const std::uint32_t j = nl.indices[s];
            if (!is_fluid(kind[j])) continue;
            const Real dx = xi - x[j], dy = yi - y[j], dz = ThreeD ? zi - z[j] : 0.0;
            const Real r2 = dx * dx + dy * dy + dz * dz;
            if (r2 >= support2 || r2 <= 0.0) continue;
            // (r_j - r_i) (x) grad_i W_ij = -f d (x) d, d = r_i - r_j, at both ends; V_j at i, V_i at j.
            const Real f = kernel.f(std::sqrt(r2));
            const Real vj = m * inv_rho[j];
            const Real mi = -f * vj, mj = -f * vi;
            const auto a = static_cast<std::size_t>(slot[i]), b = static_cast<std::size_t>(slot[j]);
            const Real mxx = dx * dx, mxy = dx * dy, myy = dy * dy;
            sum[0][a] += mi * mxx, sum[1][a] += mi * mxy, sum[3][a] += mi * myy;
            sum[0][b] += mj * mxx, sum[1][b] += mj * mxy, sum[3][b] += mj * myy;
            // (rho_j - rho_i) grad_i W_ij at i; (rho_i - rho_j) grad_j W_ji, the same vector, at j.
            const Real drho = (rho[j] - rhoi) * f;
            sum[6][a] += vj * drho * dx, sum[7][a] += vj * drho * dy;
            sum[6][b] += vi * drho * dx, sum[7][b] += vi * drho * dy;
            if constexpr (ThreeD) {
              const Real mxz = dx * dz, myz = dy * dz, mzz = dz * dz;
              sum[2][a] += mi * mxz, sum[4][a] += mi * myz, sum[5][a] += mi * mzz;
              sum[2][b] += mj * mxz, sum[4][b] += mj * myz, sum[5][b] += mj * mzz;
              sum[8][a] += vj * drho * dz;
              sum[8][b] += vi * drho * dz;
            }
          }
        }
      };
      if (three_d) gather_rows(std::true_type{});
      else gather_rows(std::false_type{});
#pragma omp barrier
#pragma omp for schedule(static) nowait  // the region ends here: its join is the barrier
      for (std::size_t k = 0; k < slots; ++k) {
        const std::uint32_t i = fluid_of_slot_[k];
        grx_[i] = gry_[i] = grz_[i] = 0.0;
        Real t[kSums] = {};
        for (const auto& other : accumulators_)
          for (std::size_t c = 0; c < kSums; ++c) t[c] += other[c * slots + k];
        // M is symmetric positive semi-definite; solve M g = b (L = M^-1). A full neighbourhood on
        // the lattice gives M = I: "near singular" is det M below 1e-3 of that scale.
        if (three_d) {
          const Real c00 = t[3] * t[5] - t[4] * t[4], c01 = t[2] * t[4] - t[1] * t[5], c02 = t[1] * t[4] - t[2] * t[3];
          const Real det = t[0] * c00 + t[1] * c01 + t[2] * c02;
          const Real scale = (t[0] + t[3] + t[5]) / 3.0;
          if (!(det > 1e-3 * scale * scale * scale)) continue;
          const Real c11 = t[0] * t[5] - t[2] * t[2], c12 = t[1] * t[2] - t[0] * t[4], c22 = t[0] * t[3] - t[1] * t[1];
          const Real inv = 1.0 / det;
          grx_[i] = inv * (c00 * t[6] + c01 * t[7] + c02 * t[8]);
          gry_[i] = inv * (c01 * t[6] + c11 * t[7] + c12 * t[8]);
          grz_[i] = inv * (c02 * t[6] + c12 * t[7] + c22 * t[8]);
        } else {
          const Real det = t[0] * t[3] - t[1] * t[1];
          const Real scale = 0.5 * (t[0] + t[3]);
          if (!(det > 1e-3 * scale * scale)) continue;
          const Real inv = 1.0 / det;
          grx_[i] = inv * (t[3] * t[6] - t[1] * t[7]);
          gry_[i] = inv * (t[0] * t[7] - t[1] * t[6]);
        }
      }
    }
  }, s_.kernel);
}

PairTerms SphSolver::pair_terms() const {
  const Real m = s_.mass, h = s_.h, c0 = s_.sound_speed;
  PairTerms t;
  t.m = m;
  t.continuity = {m};
  // delta h c0 x 2 (psi) x m (V_b = m / rho_b); the hydrostatic density gradient rho0 g / c0^2.
  t.diffusion = {s_.delta > 0.0, s_.diffusion == DiffusionTerm::Fourtakas, 2.0 * s_.delta * h * c0 * m,
                 s_.density * s_.gravity[0] / (c0 * c0), s_.density * s_.gravity[1] / (c0 * c0),
                 s_.density * s_.gravity[2] / (c0 * c0), renormalised_diffusion()};
  t.artificial_viscosity = {2.0 * (s_.alpha * c0), h};
  t.laminar = {s_.viscosity > 0.0, 4.0 * s_.viscosity * m};
  return t;
}

namespace {

// The pair loop of the interaction pass over the rows [first, last) of the half list: the terms
// of pair_terms() applied to each pair within the support in turn, both particles' sums added to
// the thread's accumulators. In 2D (ThreeD false) every z is 0: the loop reads no z component of
// j and adds none into j, and the pair's z differences are the constant 0, so that the sums are
// the 3D loop's to the bit (each z term it added was 0 x 0). Compiled twice (pair_rows below).
template <bool NoSlip, bool ThreeD, class K>
struct PairLoop {
  const K* kernel;
  const PairTerms* terms;
  const Real *x, *y, *z, *vx, *vy, *vz;
  const Real *wvx, *wvy, *wvz;  // what each particle shows the laminar term: its velocity, or a wall's u_w
  const Real *rho, *pt, *inv_rho;
  const Real *grx, *gry, *grz;  // the renormalised density gradients (Antuono), or null
  const std::uint8_t* kind;
  const std::uint32_t *offsets, *indices;
  Real support2, eta2;

  [[gnu::always_inline]] inline void rows(std::size_t first, std::size_t last, Real* const* sums, Real& mu_max_out) const {
    // Locals, not members: a store into the sums cannot alias them, so nothing is reloaded per pair.
    const Real *x_ = x, *y_ = y, *z_ = z, *vx_ = vx, *vy_ = vy, *vz_ = vz;
    const Real *wvx_ = wvx, *wvy_ = wvy, *wvz_ = wvz, *rho_ = rho, *pt_ = pt, *inv_rho_ = inv_rho;
    const Real *grx_ = grx, *gry_ = gry, *grz_ = grz;
    const std::uint8_t* kind_ = kind;
    const std::uint32_t *offsets_ = offsets, *indices_ = indices;
    const Real support2_ = support2, eta2_ = eta2;
    const bool renormalised = grx_ != nullptr;
    const K k = *kernel;
    const PairTerms t = *terms;
    const Real m = t.m;
    Real mu_max = mu_max_out;
    Real* a_rho = sums[0];
    Real* a_x = sums[1];
    Real* a_y = sums[2];
    Real* a_z = sums[3];
    for (std::size_t i = first; i < last; ++i) {
      const Real xi = x_[i], yi = y_[i], zi = z_[i];
      const Real vxi = vx_[i], vyi = vy_[i], vzi = vz_[i];
      const Real rhoi = rho_[i], pti = pt_[i], inv_rhoi = inv_rho_[i];
      Real drho = 0.0, axi = 0.0, ayi = 0.0, azi = 0.0;
      for (std::uint32_t s = offsets_[i]; s < offsets_[i + 1]; ++s) {
        const std::uint32_t j = indices_[s];  // i is fluid; j a fluid particle after it or a boundary one
        Pair p;
        p.dx = xi - x_[j], p.dy = yi - y_[j], p.dz = ThreeD ? zi - z_[j] : 0.0;
        p.r2 = ThreeD ? p.dx * p.dx + p.dy * p.dy + p.dz * p.dz : p.dx * p.dx + p.dy * p.dy;
        // A pair at r = 0 (two particles on one spot) needs no test: every term it adds is a
        // product with r^2 or a component of r_i - r_j, so +-0, which leaves every sum as it was.
        if (p.r2 >= support2_) continue;
        p.f = k.f(std::sqrt(p.r2));
        p.dvx = vxi - vx_[j], p.dvy = vyi - vy_[j], p.dvz = ThreeD ? vzi - vz_[j] : 0.0;
        p.vdotr = ThreeD ? p.dvx * p.dx + p.dvy * p.dy + p.dvz * p.dz : p.dvx * p.dx + p.dvy * p.dy;
        if constexpr (NoSlip) {
          p.wdvx = vxi - wvx_[j], p.wdvy = vyi - wvy_[j], p.wdvz = ThreeD ? vzi - wvz_[j] : 0.0;
        } else {
          p.wdvx = p.dvx, p.wdvy = p.dvy, p.wdvz = p.dvz;
        }
        p.inv_r2e = 1.0 / (p.r2 + eta2_);
        p.rho_i = rhoi, p.rho_j = rho_[j], p.inv_rho_i = inv_rhoi, p.inv_rho_j = inv_rho_[j];
        p.fluid_j = is_fluid(kind_[j]);
        p.linear = renormalised && p.fluid_j
                       ? 0.5 * ((grx_[i] + grx_[j]) * p.dx + (gry_[i] + gry_[j]) * p.dy +
                                (ThreeD ? (grz_[i] + grz_[j]) * p.dz : 0.0))
                       : 0.0;
        const Real continuity = t.continuity.rate(p);
        drho += continuity;
        a_rho[j] += continuity;
        t.diffusion.template add<ThreeD>(p, drho, a_rho[j]);
        Real bracket = t.pressure.bracket(pti, pt_[j]);
        t.artificial_viscosity.add(p, bracket, mu_max);
        Real fx = -m * bracket * p.f * p.dx, fy = -m * bracket * p.f * p.dy, fz = -m * bracket * p.f * p.dz;
        t.laminar.add(p, fx, fy, fz);
        axi += fx;
        ayi += fy;
        azi += fz;
        a_x[j] -= fx;
        a_y[j] -= fy;
        if constexpr (ThreeD) a_z[j] -= fz;
      }
      a_rho[i] += drho;
      a_x[i] += axi;
      a_y[i] += ayi;
      if constexpr (ThreeD) a_z[i] += azi;
    }
    mu_max_out = mu_max;
  }
};

// The loop for any x86-64 (SSE2), and where the processor has AVX-512 (x86-64-v4) the same loop
// compiled for it, chosen at run time. The scalar code is the same operations in the same order:
// the build never contracts a * b + c into a fused multiply-add (-ffp-contract=off), so both give
// the same bits (tested: SphPairLoop.*); the second has 32 vector registers instead of 16, so
// fewer of the pair's live values spill.
template <class Loop>
[[gnu::noinline]] void pair_rows(const Loop& loop, std::size_t first, std::size_t last, Real* const* sums, Real& mu_max) {
  loop.rows(first, last, sums, mu_max);
}
#if RINGFLOW_PAIR_LOOP_V4
template <class Loop>
[[gnu::noinline, gnu::target("arch=x86-64-v4")]] void pair_rows_v4(const Loop& loop, std::size_t first, std::size_t last,
                                                                   Real* const* sums, Real& mu_max) {
  loop.rows(first, last, sums, mu_max);
}
#endif

PairLoopIsa default_pair_loop_isa() {
#if RINGFLOW_PAIR_LOOP_V4
  const char* forced = std::getenv("RINGFLOW_PAIR_LOOP");  // "baseline": the SSE2 loop (benchmarks)
  if (forced != nullptr && std::string_view(forced) == "baseline") return PairLoopIsa::Baseline;
  if (__builtin_cpu_supports("x86-64-v4")) return PairLoopIsa::X86_64_V4;
#endif
  return PairLoopIsa::Baseline;
}

PairLoopIsa& pair_loop_isa_setting() {
  static PairLoopIsa isa = default_pair_loop_isa();
  return isa;
}

}  // namespace

PairLoopIsa SphSolver::pair_loop_isa() { return pair_loop_isa_setting(); }

bool SphSolver::set_pair_loop_isa(PairLoopIsa isa) {
  if (isa == PairLoopIsa::X86_64_V4) {
#if RINGFLOW_PAIR_LOOP_V4
    if (!__builtin_cpu_supports("x86-64-v4")) return false;
#else
    return false;
#endif
  }
  pair_loop_isa_setting() = isa;
  return true;
}

const char* pair_loop_isa_name(PairLoopIsa isa) {
  return isa == PairLoopIsa::X86_64_V4 ? "x86-64-v4 (AVX-512)" : "x86-64 (SSE2)";
}

// The interaction pass: each pair (i < j, or fluid i and boundary j) once, through PairLoop; both
// particles' sums go to the thread's own accumulators (density rate, acceleration), added up
// afterwards in thread order: no races, no atomics, and the same sums at a given thread count.
template <bool NoSlip, bool ThreeD, class K>
void SphSolver::interact_with(const K& kernel) {
  const bool renormalised = renormalised_diffusion();
  const PairTerms terms = pair_terms();
  const Real eta2 = 0.01 * s_.h * s_.h;  // the eta^2 of 1 / (r^2 + eta^2)
  const Real* vx = ps_.vx.data();
  const Real* vy = ps_.vy.data();
  const Real* vz = ps_.vz.data();
  const PairLoop<NoSlip, ThreeD, K> loop{&kernel,
                                         &terms,
                                         ps_.x.data(),
                                         ps_.y.data(),
                                         ps_.z.data(),
                                         vx,
                                         vy,
                                         vz,
                                         NoSlip ? wvx_.data() : vx,
                                         NoSlip ? wvy_.data() : vy,
                                         NoSlip ? wvz_.data() : vz,
                                         ps_.rho.data(),
                                         pressure_term_.data(),
                                         inv_rho_.data(),
                                         renormalised ? grx_.data() : nullptr,
                                         renormalised ? gry_.data() : nullptr,
                                         renormalised ? grz_.data() : nullptr,
                                         ps_.kind.data(),
                                         neighbors_.offsets.data(),
                                         neighbors_.indices.data(),
                                         s_.support * s_.support,
                                         eta2};
  const bool v4 = pair_loop_ == PairLoopIsa::X86_64_V4;  // as the pipeline says (build_pipeline)
  Real a_max2 = 0.0, mu_max = 0.0;
  const int threads = prepare_scatter();
#pragma omp parallel num_threads(threads) reduction(max : a_max2, mu_max)
  {
    // A static partition balanced by pair count: each thread sums its rows in a fixed order,
    // so that a run is bit-reproducible at a given thread count.
    Real* sums[4];
    const std::pair<std::size_t, std::size_t> rows = thread_scatter(4, ps_.size(), sums);
#if RINGFLOW_PAIR_LOOP_V4
    if (v4) pair_rows_v4(loop, rows.first, rows.second, sums, mu_max);
    else pair_rows(loop, rows.first, rows.second, sums, mu_max);
#else
    (void)v4;
    pair_rows(loop, rows.first, rows.second, sums, mu_max);
#endif
#pragma omp barrier
    reduce_accumulators(a_max2);
  }
  a_max_ = std::sqrt(a_max2);
  mu_max_ = mu_max;
  body_loads_of_pass();
  if (has_bodies() && terms.laminar.on) laminar_body_loads(kernel, terms.laminar.coef, eta2);
}

// The sums over the threads' accumulators, gravity, and the largest acceleration (inside the
// pass's parallel region). A body particle keeps its sum (the fluid's force on it per unit mass;
// it does not move) for the loads; other boundary particles get 0.
void SphSolver::reduce_accumulators(Real& a_max2) {
  const std::size_t n = ps_.size();
  const auto count = static_cast<std::int64_t>(n);
  const std::uint8_t* kind = ps_.kind.data();
  const std::int32_t* body = ps_.body.data();
  const bool bodies = has_bodies();
  const Real gx = s_.gravity[0], gy = s_.gravity[1], gz = s_.gravity[2];
#pragma omp for schedule(static) nowait  // the last loop of the pass's region: its join is the barrier
  for (std::int64_t ii = 0; ii < count; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    Real d = 0.0, ax = 0.0, ay = 0.0, az = 0.0;
    for (const auto& other : accumulators_) {
      d += other[i];
      ax += other[n + i];
      ay += other[2 * n + i];
      az += other[3 * n + i];
    }
    drho_[i] = d;
    if (!is_fluid(kind[i])) {  // boundary particles do not move
      const bool keep = bodies && body[i] >= 0;
      ax_[i] = keep ? ax : 0.0;
      ay_[i] = keep ? ay : 0.0;
      az_[i] = keep ? az : 0.0;
    } else {
      ax += gx;
      ay += gy;
      az += gz;
      ax_[i] = ax;
      ay_[i] = ay;
      az_[i] = az;
      a_max2 = std::max(a_max2, ax * ax + ay * ay + az * az);
    }
  }
}

// The reactions of the pass on the body particles: m times a body particle's sum (every pair
// term's force on it), in particle order.
void SphSolver::body_loads_of_pass() {
  reactions_.index(ps_, has_bodies(), omp_get_max_threads());
  if (reactions_.empty()) return;
  const Real m = s_.mass;
  for (std::size_t i = 0; i < ps_.size(); ++i) {
    const std::int32_t k = reactions_.slot(i);
    if (k < 0 || is_fluid(ps_.kind[i])) continue;
    reactions_.add(k, m * ax_[i], m * ay_[i], m * az_[i]);
  }
}

// The laminar term's load on a body, as in MPS (MpsSolver::add_viscous_body_loads). The pass gave
// body particle j the exact reaction a (v_i - u'_j) of what fluid particle i received
// (a = -m scale > 0, u'_j = v_j or the no-slip u_w); the grad(u)^T part of the traction, which a
// rigid body also feels, adds a (v_j - u_b(x_i)), u_b(x_i) the body's rigid motion at the fluid
// particle: for wall_velocity = body the load becomes a (v_i - u_b(x_i)), and a rigidly
// co-rotating fluid exerts none. With the no-slip wall the whole laminar load acts at the pair's
// midpoint, on the wall surface that Adami's extrapolation mirrors about: the moment
// (x_i - x_j) / 2 x f_j is added. Each thread adds into its own sums, reduced in thread order.
template <class K>
void SphSolver::laminar_body_loads(const K& kernel, Real lam_coef, Real eta2) {
  const auto count = static_cast<std::int64_t>(ps_.size());
  const Real* x = ps_.x.data();
  const Real* y = ps_.y.data();
  const Real* z = ps_.z.data();
  const Real* rho = ps_.rho.data();
  const std::int32_t* body = ps_.body.data();
  const Real support2 = s_.support * s_.support;
  const Real m = s_.mass;
  const auto& nl = neighbors_;
  const auto& states = *body_states_;
  const bool mid = no_slip();
#pragma omp parallel
  {
    Real* sums = reactions_.thread_sums(omp_get_thread_num());
#pragma omp for schedule(static) nowait  // the region ends here: its join is the barrier
    for (std::int64_t ii = 0; ii < count; ++ii) {
      const auto i = static_cast<std::size_t>(ii);
      const Vec3 xi{x[i], y[i], z[i]};
      for (std::uint32_t s = nl.offsets[i]; s < nl.offsets[i + 1]; ++s) {
        const std::uint32_t j = nl.indices[s];
        if (body[j] < 0) continue;
        const Real dx = xi[0] - x[j], dy = xi[1] - y[j], dz = xi[2] - z[j];
        const Real r2 = dx * dx + dy * dy + dz * dz;
        if (r2 >= support2 || r2 <= 0.0) continue;
        const Real scale = lam_coef * r2 * kernel.f(std::sqrt(r2)) / (r2 + eta2) / (rho[i] + rho[j]);
        const Vec3 ub = states[static_cast<std::size_t>(body[j])].velocity_at(xi);
        const Real a = -m * scale;
        const std::int32_t k = reactions_.slot(j);
        add_reaction(sums, k, a * (ps_.vx[j] - ub[0]), a * (ps_.vy[j] - ub[1]), a * (ps_.vz[j] - ub[2]));
        if (mid) {
          const Real fx = a * (ps_.vx[i] - wvx_[j] + ps_.vx[j] - ub[0]);
          const Real fy = a * (ps_.vy[i] - wvy_[j] + ps_.vy[j] - ub[1]);
          const Real fz = a * (ps_.vz[i] - wvz_[j] + ps_.vz[j] - ub[2]);
          add_moment(sums, k, 0.5 * (dy * fz - dz * fy), 0.5 * (dz * fx - dx * fz), 0.5 * (dx * fy - dy * fx));
        }
      }
    }
  }
  reactions_.reduce();
}

// Before a parallel region of `threads` that scatters pair sums: one accumulator per thread and
// the row partition of the list (computed again only for a new list or team).
int SphSolver::prepare_scatter() {
  const int threads = omp_get_max_threads();
  accumulators_.resize(static_cast<std::size_t>(threads));
  if (partition_list_ != list_version_ || partition_.size() != static_cast<std::size_t>(threads) + 1) {
    partition_rows(threads);
    partition_list_ = list_version_;
  }
  return threads;
}

// Called by every thread of the region prepare_scatter() sized: zeroes this thread's `columns`
// columns of n sums each (n: the particles, or the slots of number_slots()), points sum[k] at
// them, and returns the thread's rows [first, second).
std::pair<std::size_t, std::size_t> SphSolver::thread_scatter(std::size_t columns, std::size_t n, Real** sum) {
  const int me = omp_get_thread_num();
  std::vector<Real>& acc = accumulators_[static_cast<std::size_t>(me)];
  acc.assign(columns * n, 0.0);
  for (std::size_t k = 0; k < columns; ++k) sum[k] = acc.data() + k * n;
  return {partition_[static_cast<std::size_t>(me)], partition_[static_cast<std::size_t>(me) + 1]};
}

void SphSolver::partition_rows(int threads) {
  // Row i costs its pairs plus a fixed overhead: the cumulative cost offsets[i] + i rises with i,
  // and thread k takes the rows where it crosses k / threads of the total.
  const std::size_t n = ps_.size();
  const auto& offsets = neighbors_.offsets;
  const double total = static_cast<double>(offsets[n]) + static_cast<double>(n);
  partition_.resize(static_cast<std::size_t>(threads) + 1);
  partition_[0] = 0;
  for (int k = 1; k < threads; ++k) {
    const double target = total * k / threads;
    std::size_t lo = partition_[static_cast<std::size_t>(k) - 1], hi = n;
    while (lo < hi) {  // the first row whose cumulative cost reaches the target
      const std::size_t mid = (lo + hi) / 2;
      if (static_cast<double>(offsets[mid]) + static_cast<double>(mid) < target) lo = mid + 1;
      else hi = mid;
    }
    partition_[static_cast<std::size_t>(k)] = lo;
  }
  partition_[static_cast<std::size_t>(threads)] = n;
}

Real SphSolver::stable_dt(Real u_max, Real cfl, Real dt_max) const {
  Real dt = s_.h / (s_.sound_speed + std::max(u_max, mu_max_));
  if (a_max_ > 0.0) dt = std::min(dt, std::sqrt(s_.h / a_max_));
  if (s_.viscosity > 0.0) dt = std::min(dt, 0.125 * s_.h * s_.h / s_.viscosity);
  return std::min(cfl * dt, dt_max);
}

void SphSolver::step(Real dt) {
  pipeline_.run(dt);
  ++step_count_;
}

void SphSolver::verlet_update(Real dt) {
  const std::size_t n = ps_.size();
  // Verlet (Verlet 1967, as in DualSPHysics): v^{n+1} = v^{n-1} + 2 dt a^n,
  // r^{n+1} = r^n + dt v^n + dt^2/2 a^n, rho^{n+1} = rho^{n-1} + 2 dt D^n; every verlet_steps
  // steps v^{n+1} = v^n + dt a^n, rho^{n+1} = rho^n + dt D^n, which keeps the two interleaved
  // solutions from drifting apart.
  const bool first_order = step_count_ % s_.verlet_steps == 0;
  const Real half_dt2 = 0.5 * dt * dt;
  const Real rho_dt = first_order ? dt : 2.0 * dt, v_dt = first_order ? dt : 2.0 * dt;
  Real* x = ps_.x.data();
  Real* y = ps_.y.data();
  Real* z = ps_.z.data();
  Real* vx = ps_.vx.data();
  Real* vy = ps_.vy.data();
  Real* vz = ps_.vz.data();
  Real* vx_prev = ps_.vx_prev.data();
  Real* vy_prev = ps_.vy_prev.data();
  Real* vz_prev = ps_.vz_prev.data();
  Real* rho = ps_.rho.data();
  Real* rho_prev = ps_.rho_prev.data();
  const Real* drho = drho_.data();
  const Real* ax = ax_.data();
  const Real* ay = ay_.data();
  const Real* az = az_.data();
  const std::uint8_t* kind = ps_.kind.data();
  const bool walls_extrapolated = adami();  // their density is not integrated (extrapolate_walls)
  const bool three_d = s_.dimension == 3;   // in 2D z, v_z and their previous values stay 0: left alone
  const bool measure = !has_bodies();       // the fluid is all that moves: the next list check reads worst
  const TaitUpdate tait = tait_update();
  Real worst = 0.0;
#pragma omp parallel for reduction(max : worst) schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    if (!walls_extrapolated || is_fluid(kind[i])) {
      const Real rho_now = rho[i];
      rho[i] = (first_order ? rho_now : rho_prev[i]) + rho_dt * drho[i];
      rho_prev[i] = rho_now;
    }
    tait(i);
    if (!is_fluid(kind[i])) continue;
    const Real ux = vx[i], uy = vy[i];
    x[i] += dt * ux + half_dt2 * ax[i];
    y[i] += dt * uy + half_dt2 * ay[i];
    // first order: from v^n; otherwise the leapfrog from v^{n-1}
    vx[i] = (first_order ? ux : vx_prev[i]) + v_dt * ax[i];
    vy[i] = (first_order ? uy : vy_prev[i]) + v_dt * ay[i];
    vx_prev[i] = ux;
    vy_prev[i] = uy;
    if (three_d) {
      const Real uz = vz[i];
      z[i] += dt * uz + half_dt2 * az[i];
      vz[i] = (first_order ? uz : vz_prev[i]) + v_dt * az[i];
      vz_prev[i] = uz;
    }
    if (measure) worst = std::max(worst, moved2(i));
  }
  moved2_ = measure ? worst : -1.0;
}

void SphSolver::symplectic_predictor(Real dt) {
  // Symplectic position Verlet (Leimkuhler 1996, as in DualSPHysics): a predictor half step,
  // a second interaction at the half step, and a corrector with the density update of
  // Monaghan's form rho^{n+1} = rho^n (2 - eps) / (2 + eps), eps = -(D^{n+1/2} / rho^{n+1/2}) dt.
  const std::size_t n = ps_.size();
  const Real half = 0.5 * dt;
  const bool walls_extrapolated = adami();  // their density is not integrated (extrapolate_walls)
  const TaitUpdate tait = tait_update();
  const bool measure = !has_bodies();  // as in verlet_update
  Real worst = 0.0;
#pragma omp parallel for reduction(max : worst) schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    if (!walls_extrapolated || is_fluid(ps_.kind[i])) {
      rho0_[i] = ps_.rho[i];
      ps_.rho[i] += half * drho_[i];
    }
    tait(i);
    if (!is_fluid(ps_.kind[i])) continue;
    x0_[i] = ps_.x[i];
    y0_[i] = ps_.y[i];
    z0_[i] = ps_.z[i];
    vx0_[i] = ps_.vx[i];
    vy0_[i] = ps_.vy[i];
    vz0_[i] = ps_.vz[i];
    ps_.x[i] += half * ps_.vx[i];
    ps_.y[i] += half * ps_.vy[i];
    ps_.z[i] += half * ps_.vz[i];
    ps_.vx[i] += half * ax_[i];
    ps_.vy[i] += half * ay_[i];
    ps_.vz[i] += half * az_[i];
    if (measure) worst = std::max(worst, moved2(i));
  }
  moved2_ = measure ? worst : -1.0;
}

// The list may have been rebuilt at the half step (a fast particle), but never reordered: x0_...
// are indexed by particle.
void SphSolver::symplectic_corrector(Real dt) {
  const std::size_t n = ps_.size();
  const Real half = 0.5 * dt;
  const bool walls_extrapolated = adami();
  const TaitUpdate tait = tait_update();
  const bool measure = !has_bodies();  // as in verlet_update
  Real worst = 0.0;
#pragma omp parallel for reduction(max : worst) schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    if (!walls_extrapolated || is_fluid(ps_.kind[i])) {
      const Real eps = -drho_[i] / ps_.rho[i] * dt;
      ps_.rho[i] = rho0_[i] * (2.0 - eps) / (2.0 + eps);
    }
    tait(i);
    if (!is_fluid(ps_.kind[i])) continue;
    const Real vx = vx0_[i] + dt * ax_[i], vy = vy0_[i] + dt * ay_[i], vz = vz0_[i] + dt * az_[i];
    ps_.x[i] = x0_[i] + half * (vx + vx0_[i]);
    ps_.y[i] = y0_[i] + half * (vy + vy0_[i]);
    ps_.z[i] = z0_[i] + half * (vz + vz0_[i]);
    ps_.vx[i] = vx;
    ps_.vy[i] = vy;
    ps_.vz[i] = vz;
    if (measure) worst = std::max(worst, moved2(i));
  }
  moved2_ = measure ? worst : -1.0;
}

}  // namespace ringflow::sph
