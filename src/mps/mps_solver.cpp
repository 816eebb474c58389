#include "mps/mps_solver.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <variant>

#include "mps/operators.hpp"

namespace ringflow::mps {

namespace {

// Extra reach of the neighbour list beyond the largest radius, so that pairs that come within
// r_e during the pressure correction are still in the list used by the next explicit step.
constexpr Real kListSkin = 0.1;  // in spacings
// The side of the two-level preconditioner's aggregates, in spacings. On the 2D dam breaks (standard
// and default MPS, to 0.5 s) the solve's time per step is flat between 3.2 and 4 (from 2.5 to 4.5:
// 12.7 to 19.0 iterations, against 45 and 59 with Jacobi).
constexpr Real kCoarseCell = 3.5;
}  // namespace

MpsSolver::MpsSolver(MpsSettings settings, ParticleSet& particles) : s_(std::move(settings)), ps_(particles) {
  list_radius_ = std::max({s_.density_lattice.re, s_.gradient_lattice.re, s_.laplacian_lattice.re,
                           s_.collision_distance, s_.wall_collision_distance}) + kListSkin * s_.spacing;
  // The short operators (number density, gradient, collision) loop over the near part of each row;
  // it is measured at r*, where n* and the gradient are evaluated.
  near_radius_ = std::max({s_.density_lattice.re, s_.gradient_lattice.re, s_.collision_distance, s_.wall_collision_distance}) + kListSkin * s_.spacing;
  pcg_.preconditioner = s_.preconditioner;
  pcg_.tolerance = s_.solver_tolerance;
  pcg_.max_iterations = s_.solver_max_iterations;
  // The number of lattice points within r_e of an interior point (the count criterion's N0).
  const Real re = s_.density_lattice.re / s_.spacing;
  const int reach = static_cast<int>(std::ceil(re));
  for (int i = -reach; i <= reach; ++i)
    for (int j = -reach; j <= reach; ++j)
      for (int k = s_.dimension == 3 ? -reach : 0; k <= (s_.dimension == 3 ? reach : 0); ++k) {
        const Real r2 = static_cast<Real>(i * i + j * j + k * k);
        lattice_count_ += r2 > 0.0 && r2 < re * re;
      }
  build_pipeline();
}

// The step (Koshizuka & Oka 1996), built once: only the stages the settings need.
void MpsSolver::build_pipeline() {
  pipeline_.clear();
  const Real l0 = s_.spacing;
  const bool bodies = has_bodies();
  std::ostringstream os;
  auto text = [&os]() {
    std::string t = os.str();
    os.str("");
    return t;
  };
  if (s_.viscosity > 0.0) {
    if (no_slip()) {
      os << "no-slip wall velocity u_b - (Shepard mean of u - u_b over the fluid within r_e = "
         << s_.laplacian_lattice.re / l0 << " l0; Adami, Hu & Adams 2012, Eqs. 22-23, relative to the rigid motion)";
      pipeline_.add("wall_velocity", text(), [this](Real) { extrapolate_wall_velocity(); });
    }
    os << "Laplacian of the velocity (Eq. 9, r_e = " << s_.laplacian_lattice.re / l0 << " l0"
       << (no_slip() ? ", walls with the no-slip velocity)" : ")");
    pipeline_.add("viscosity", text(), [this](Real) { viscous_acceleration(); });
    if (bodies) {
      pipeline_.add("viscous_loads",
                    no_slip() ? "the viscous loads on the bodies (the reactions of the pair terms plus the rigid grad(u)^T "
                                "term, at the pairs' midpoints) and the viscous dissipation"
                              : "the viscous loads on the bodies (the pair terms with the body's rigid velocity at the fluid "
                                "particle) and the viscous dissipation",
                    [this](Real) {
                      add_viscous_body_loads();
                      measure_dissipation();
                    });
    }
  }
  os << "gravity" << (s_.viscosity > 0.0 ? " + viscosity" : "") << " -> u*, r*";
  pipeline_.add("explicit", text(), [this](Real dt) { explicit_step(dt); });
  os << "cell list, radius " << list_radius_ / l0 << " l0, reorder every " << s_.reorder_interval << " steps";
  pipeline_.add("neighbors", text(), [this](Real) {
    ++step_count_;
    build_neighbors(s_.reorder_interval > 0 && step_count_ % s_.reorder_interval == 0);
  });
  os << "n* (Eq. 6, kernel " << kernels::name_of(s_.weight) << ", r_e = " << s_.density_lattice.re / l0
     << " l0, n0 = " << s_.density_lattice.n0 << ") + free surface (n* < " << s_.surface_threshold << " n0";
  if (s_.surface_count_threshold > 0.0)
    os << " and fewer than " << s_.surface_count_threshold << " x " << lattice_count_ << " neighbours within r_e";
  os << ")";
  pipeline_.add("number_density", text(), [this](Real) { compute_number_density(); });
  os << "PPE (Laplacian Eq. 9, r_e = " << s_.laplacian_lattice.re / l0
     << " l0, lambda = " << s_.laplacian_lattice.lambda / (l0 * l0) << " l0^2) with the " << describe(s_.source)
     << (s_.compressibility > 0.0 ? ", compressibility on the diagonal" : "")
     << (s_.extrapolate_surface_pressure ? ", surface particles at the pressure extrapolated to l0/2 outside"
                                         : ", p = 0 on the free surface");
  pipeline_.add("assembly", text(), [this](Real dt) { assemble_pressure_system(dt); });
  os << "PCG (" << preconditioner_name(s_.preconditioner) << ", tol " << s_.solver_tolerance << ", warm start)"
     << (s_.clamp_negative_pressure ? ", negative pressures clamped" : "");
  pipeline_.add("solve", text(), [this](Real) { solve_pressure(); });
  if (bodies)
    pipeline_.add("pressure_loads", "the pressure loads on the bodies (the reactions of the Eq. 8 pair terms)",
                  [this](Real) { add_pressure_body_loads(); });
  os << "pressure gradient (Eq. 8, " << (s_.gradient_form.minimum ? "minimum pressure" : "p_hat = p_i")
     << (s_.gradient_form.corrected ? ", corrected by the moment matrix (Khayyer & Gotoh 2011)" : "")
     << ", r_e = " << s_.gradient_lattice.re / l0 << " l0) -> u, r";
  pipeline_.add("correction", text(), [this](Real dt) { correct(dt); });
  if (s_.collision_distance > 0.0) {
    os << "fluid pairs closer than " << s_.collision_distance / l0 << " l0, fluid-wall pairs closer than "
       << s_.wall_collision_distance / l0 << " l0, restitution " << s_.restitution
       << (bodies ? " (+ the collision loads on the bodies)" : "");
    pipeline_.add("collision", text(), [this](Real dt) { collide(dt); });
  }
  if (needs_history(s_.source))
    pipeline_.add("density_history", "the number densities n^k, n^(k-1) at the step's end (for Eq. 11)",
                  [this](Real dt) {
                    update_density_history();
                    last_dt_ = dt;  // the length of the step that n^k - n^(k-1) spans
                  });
}

Real MpsSolver::stable_dt(Real u_max, Real cfl, Real dt_max) const {
  Real dt = dt_max;
  if (u_max > 0.0) dt = std::min(dt, cfl * s_.spacing / u_max);
  // Explicit viscosity: diffusion number nu dt / l0^2 <= 0.2.
  if (s_.viscosity > 0.0) dt = std::min(dt, 0.2 * s_.spacing * s_.spacing / s_.viscosity);
  return dt;
}

void MpsSolver::resize_work_arrays() {
  const std::size_t n = ps_.size();
  ax_.resize(n);
  ay_.resize(n);
  az_.resize(n);
  if (s_.surface_count_threshold > 0.0) neighbor_count_.resize(n);
  if (no_slip()) {
    wvx_.resize(n);
    wvy_.resize(n);
    wvz_.resize(n);
  }
  row_of_.resize(n);
  dirichlet_.resize(n);
}

void MpsSolver::prepare() {
  resize_work_arrays();
  measure_resting_walls();
  build_neighbors(false);
  compute_number_density();
  // Eq. (11) history: n^0 is the initial state's own density, and the fluid was at rest before
  // the start, so the step before it had the same density (n^(-1) = n^0): no rate of change of n
  // at t = 0. Putting n0 there instead reads the lattice's deficit near a free surface
  // (n^0 < n0) as a compression rate (n^0 - n0) / dt and kicks the surface particles at the first
  // step (docs/testing.md: 0.49 m/s at the corners of a still column without gravity).
  const std::size_t n = ps_.size();
  for (std::size_t i = 0; i < n; ++i) {
    ps_.n_prev[i] = is_dummy(ps_.kind[i]) ? s_.density_lattice.n0 : ps_.n[i];
    ps_.n_prev2[i] = ps_.n_prev[i];
  }
}

void MpsSolver::update_density_history() {
  // n^k at the positions this step ended with (after the correction and collisions), over the
  // whole list: the pressure correction can bring a pair from beyond the near radius within r_e.
  const std::size_t n = ps_.size();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) ps_.n_prev2[i] = ps_.n_prev[i];
  const auto not_dummy = [&](std::size_t i) { return !is_dummy(ps_.kind[i]); };
  std::visit([&](const auto& w) {
    number_density(ps_, neighbors_, w, s_.density_lattice.re, ps_.n_prev.data(), not_dummy, false, s_.dimension);
  }, s_.weight);
  fill_rowless_walls(ps_.n_prev.data(), resting_n_by_id_);
}

void MpsSolver::build_neighbors(bool reorder) {
  const std::size_t n = ps_.size();
  cells_.build(ps_.x.data(), ps_.y.data(), ps_.z.data(), n, list_radius_, s_.dimension);
  if (reorder) {
    // Sort the particle arrays by cell so that neighbours sit close in memory.
    ps_.permute(cells_.sorted_indices());
    reactions_.follow(ps_);  // the body particles' slots follow them
    cells_.build(ps_.x.data(), ps_.y.data(), ps_.z.data(), n, list_radius_, s_.dimension);
  }
  list_at(ps_.x.data(), ps_.y.data(), ps_.z.data());
  lx_.assign(ps_.x.begin(), ps_.x.end());  // for a checkpoint (capacity kept: no allocation once sized)
  ly_.assign(ps_.y.begin(), ps_.y.end());
  lz_.assign(ps_.z.begin(), ps_.z.end());
}

void MpsSolver::list_at(const Real* x, const Real* y, const Real* z) {
  const std::size_t n = ps_.size();
  // Dummy particles need no neighbours of their own: they only count in others' number density.
  // Nor do the resting walls far from everything that moves, the fluid and the bodies
  // (measure_resting_walls).
  query_.resize(n);
  moving_.resize(n);
  near_moving_.resize(n);
  for (std::size_t i = 0; i < n; ++i) moving_[i] = is_fluid(ps_.kind[i]) || ps_.body[i] >= 0;
  cells_.mark_near(moving_.data(), near_moving_.data());
  std::size_t rows = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t k = ps_.kind[i];
    const std::uint32_t id = ps_.id[i];
    const bool keeps_row = id >= keeps_row_by_id_.size() || keeps_row_by_id_[id];  // not measured yet: a row
    query_[i] = !is_dummy(k) && (moving_[i] || near_moving_[i] || keeps_row);
    rows += query_[i];
  }
  list_rows_ = rows;
  cells_.neighbor_list(x, y, z, list_radius_, query_.data(), neighbors_, near_radius_);
}

void MpsSolver::measure_resting_walls() {
  const std::size_t n = ps_.size();
  std::uint32_t ids = 0;
  for (std::size_t i = 0; i < n; ++i) ids = std::max(ids, ps_.id[i] + 1);
  keeps_row_by_id_.assign(ids, 1);  // until measured: a row
  resting_n_by_id_.assign(ids, 0.0);
  resting_count_by_id_.assign(ids, 0.0);
  // Every resting wall particle's neighbours among the resting walls and dummies (the fluid and
  // the bodies are never near a wall without a row), summed in the order of their ids: the same
  // sums whatever the particles' order (a restart measures them again).
  CellList cells;
  cells.build(ps_.x.data(), ps_.y.data(), ps_.z.data(), n, list_radius_, s_.dimension);
  std::vector<std::uint8_t> resting(n);
  for (std::size_t i = 0; i < n; ++i) resting[i] = is_wall(ps_.kind[i]) && ps_.body[i] < 0;
  NeighborList list;
  cells.neighbor_list(ps_.x.data(), ps_.y.data(), ps_.z.data(), s_.density_lattice.re, resting.data(), list);
  const Real re = s_.density_lattice.re, limit = s_.surface_threshold * s_.density_lattice.n0;
  const bool by_count = s_.surface_count_threshold > 0.0;
  const Real count_limit = s_.surface_count_threshold * lattice_count_;
  std::visit([&](const auto& w) {
#pragma omp parallel
    {
      std::vector<std::pair<std::uint32_t, Real>> terms;
#pragma omp for schedule(static)
      for (std::size_t i = 0; i < n; ++i) {
        if (!resting[i]) continue;
        terms.clear();
        for (std::uint32_t s = list.offsets[i]; s < list.offsets[i + 1]; ++s) {
          const std::uint32_t j = list.indices[s];
          if (is_fluid(ps_.kind[j]) || ps_.body[j] >= 0) continue;
          const Real dx = ps_.x[j] - ps_.x[i], dy = ps_.y[j] - ps_.y[i], dz = ps_.z[j] - ps_.z[i];
          terms.emplace_back(ps_.id[j], w(std::sqrt(dx * dx + dy * dy + dz * dz), re));
        }
        std::sort(terms.begin(), terms.end());
        Real sum = 0.0;
        for (const auto& t : terms) sum += t.second;
        const std::uint32_t id = ps_.id[i];
        resting_n_by_id_[id] = sum;
        resting_count_by_id_[id] = static_cast<Real>(terms.size());
        // Not on the surface by the walls alone (compute_number_density's criteria): it takes part
        // in the pressure system without any fluid near, so it keeps its row.
        const bool surface = sum < limit && (!by_count || static_cast<Real>(terms.size()) < count_limit);
        keeps_row_by_id_[id] = !surface;
      }
    }
  }, s_.weight);
}

void MpsSolver::fill_rowless_walls(Real* out, const std::vector<Real>& value_by_id) const {
  const std::size_t n = ps_.size();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i)
    if (!query_[i] && is_wall(ps_.kind[i])) out[i] = value_by_id[ps_.id[i]];
}

void MpsSolver::save_state(StateArchive& archive, const std::string& prefix) const {
  archive.put(prefix + "step_count", static_cast<std::int64_t>(step_count_));
  archive.put(prefix + "last_dt", last_dt_);
  archive.put(prefix + "list_x", lx_);
  archive.put(prefix + "list_y", ly_);
  archive.put(prefix + "list_z", lz_);
}

void MpsSolver::restore_state(const StateArchive& archive, const std::string& prefix) {
  const std::size_t n = ps_.size();
  step_count_ = archive.integer(prefix + "step_count");
  last_dt_ = archive.real(prefix + "last_dt");
  lx_ = archive.array<Real>(prefix + "list_x", n);
  ly_ = archive.array<Real>(prefix + "list_y", n);
  lz_ = archive.array<Real>(prefix + "list_z", n);
  resize_work_arrays();
  measure_resting_walls();
  // The list and bins of the step that wrote the checkpoint, from the positions it saw then.
  cells_.build(lx_.data(), ly_.data(), lz_.data(), n, list_radius_, s_.dimension);
  list_at(lx_.data(), ly_.data(), lz_.data());
}

// The no-slip wall of Adami, Hu & Adams (2012; core/no_slip_wall.hpp) with the MPS weight of the
// Laplacian over r_e. Dummies have no neighbour list (build_neighbors): the sums walk the cell
// list, whose cells are at least r_e plus the list's skin wide, so the pairs the fluid's rows hold
// are all found.
void MpsSolver::extrapolate_wall_velocity() {
  const auto& lap = s_.laplacian_lattice;
  std::visit([&](const auto& w) {
    const auto weight = [&](Real r) { return w(r, lap.re); };
    extrapolate_no_slip_velocity(ps_, cells_, lap.re, weight, has_bodies() ? body_states_ : nullptr, scratch_flags_,
                                 wvx_.data(), wvy_.data(), wvz_.data());
  }, s_.weight);
}

void MpsSolver::viscous_acceleration() {
  // Eq. (9) on each velocity component, over every neighbour: walls carry their velocity, or
  // with wall_velocity = no-slip the extrapolation above.
  const auto fluid = [&](std::size_t i) { return is_fluid(ps_.kind[i]); };
  const auto any = [](std::size_t) { return true; };
  const auto& lap = s_.laplacian_lattice;
  const bool mirrored = no_slip();
  const Real* ux = mirrored ? wvx_.data() : ps_.vx.data();
  const Real* uy = mirrored ? wvy_.data() : ps_.vy.data();
  const Real* uz = mirrored ? wvz_.data() : ps_.vz.data();
  std::visit([&](const auto& w) {
    laplacian_vector(ps_, neighbors_, w, lap.re, lap.n0, lap.lambda, s_.dimension, ux, uy, uz, ax_.data(), ay_.data(),
                     az_.data(), fluid, any);
  }, s_.weight);
}

void MpsSolver::explicit_step(Real dt) {
  const std::size_t n = ps_.size();
  const bool viscous = s_.viscosity > 0.0;  // ax_ holds the Laplacian of the velocity
  const Real nu = s_.viscosity;
  const Vec3 g = s_.gravity;
  const bool three_d = s_.dimension == 3;
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    if (!is_fluid(ps_.kind[i])) continue;
    const Real axi = g[0] + (viscous ? nu * ax_[i] : 0.0);
    const Real ayi = g[1] + (viscous ? nu * ay_[i] : 0.0);
    const Real azi = three_d ? g[2] + (viscous ? nu * az_[i] : 0.0) : 0.0;
    ps_.vx[i] += dt * axi;
    ps_.vy[i] += dt * ayi;
    ps_.vz[i] += dt * azi;
    ps_.x[i] += dt * ps_.vx[i];
    ps_.y[i] += dt * ps_.vy[i];
    ps_.z[i] += dt * ps_.vz[i];
  }
}

void MpsSolver::compute_number_density() {
  const auto not_dummy = [&](std::size_t i) { return !is_dummy(ps_.kind[i]); };
  // Tanaka & Masunaga (2010) count the neighbours within r_e: a particle whose number density is
  // low because its neighbours sit a little farther off, not because they are missing, is kept
  // inside the fluid. The count comes from the same pass over the list.
  const bool by_count = s_.surface_count_threshold > 0.0;
  std::visit([&](const auto& w) {
    number_density(ps_, neighbors_, w, s_.density_lattice.re, ps_.n.data(), not_dummy, true, s_.dimension,
                   by_count ? neighbor_count_.data() : nullptr);
  }, s_.weight);
  fill_rowless_walls(ps_.n.data(), resting_n_by_id_);
  const Real limit = s_.surface_threshold * s_.density_lattice.n0;
  const std::size_t n = ps_.size();
  if (by_count) {
    fill_rowless_walls(neighbor_count_.data(), resting_count_by_id_);
    const Real count_limit = s_.surface_count_threshold * lattice_count_;
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i)
      ps_.free_surface[i] = !is_dummy(ps_.kind[i]) && ps_.n[i] < limit && neighbor_count_[i] < count_limit;
    return;
  }
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) ps_.free_surface[i] = !is_dummy(ps_.kind[i]) && ps_.n[i] < limit;
}

void MpsSolver::assemble_pressure_system(Real dt) {
  const std::size_t n = ps_.size();
  // Unknowns: fluid and wall particles that are not on the free surface. Dummies never take part,
  // and wall particles far from the fluid have a low n* and drop out as "surface" (p = 0). A
  // particle with no fluid or wall neighbour within r_e (a fluid particle that ended up among
  // dummies) has no Laplacian stencil: it is left out too (p = 0) rather than giving an empty row.
  const Real re_lap2 = s_.laplacian_lattice.re * s_.laplacian_lattice.re;
  auto has_stencil = [&](std::size_t i) {
    for (std::uint32_t s = neighbors_.offsets[i]; s < neighbors_.offsets[i + 1]; ++s) {
      const std::uint32_t j = neighbors_.indices[s];
      if (is_dummy(ps_.kind[j])) continue;
      const Real dx = ps_.x[j] - ps_.x[i], dy = ps_.y[j] - ps_.y[i], dz = ps_.z[j] - ps_.z[i];
      if (dx * dx + dy * dy + dz * dz < re_lap2) return true;
    }
    return false;
  };
  // Which particles are unknowns, in parallel (the stencil test reads the neighbour list), then
  // their numbers in index order.
  unknown_.resize(n);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) unknown_[i] = !is_dummy(ps_.kind[i]) && !ps_.free_surface[i] && has_stencil(i);
  std::size_t rows = 0;
  particle_of_row_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    row_of_[i] = unknown_[i] ? static_cast<std::int32_t>(rows) : -1;
    if (unknown_[i]) particle_of_row_[rows++] = static_cast<std::uint32_t>(i);
  }
  surface_dirichlet_values();
  matrix_.rows = rows;
  matrix_.row_ptr.resize(rows + 1);
  row_size_.resize(rows);
  rhs_.resize(rows);
  solution_.resize(rows);

  const Real re = s_.laplacian_lattice.re;
  const Real re2 = re * re;
  const Real* x = ps_.x.data();
  const Real* y = ps_.y.data();
  const Real* z = ps_.z.data();
  const auto& nl = neighbors_;
  const auto rows_i = static_cast<std::int64_t>(rows);

  // Pass 1: row sizes.
#pragma omp parallel for schedule(dynamic, 32)
  for (std::int64_t r = 0; r < rows_i; ++r) {
    const std::uint32_t i = particle_of_row_[r];
    std::int32_t k = 1;
    for (std::uint32_t s = nl.offsets[i]; s < nl.offsets[i + 1]; ++s) {
      const std::uint32_t j = nl.indices[s];
      if (row_of_[j] < 0) continue;
      const Real dx = x[j] - x[i], dy = y[j] - y[i], dz = z[j] - z[i];
      k += dx * dx + dy * dy + dz * dz < re2;
    }
    row_size_[r] = k;
  }
  matrix_.row_ptr[0] = 0;
  for (std::size_t r = 0; r < rows; ++r) matrix_.row_ptr[r + 1] = matrix_.row_ptr[r] + row_size_[r];
  const auto nnz = static_cast<std::size_t>(matrix_.row_ptr[rows]);
  matrix_.col.resize(nnz);
  matrix_.val.resize(nnz);

  std::visit([&](const auto& w, const auto& source) { assemble_rows(w, source, dt); }, s_.weight, s_.source);
}

// The pressure of each particle that is not an unknown: 0, or for a fluid particle on the free
// surface with `extrapolate_surface_pressure` the value of a linear profile that vanishes half a
// spacing outside it: p_i = max(0, (l0/2) n_i . grad p_i), n_i the inward unit normal (towards
// the neighbours' centroid, sum_j w_ij r_ij over the number-density radius) and grad p_i the
// corrected gradient (p_hat_i = p_i) of the last step's pressures at the positions r*. With
// p = 0 at the particle itself the flat surface of a resting column sits l0/2 too low (its
// pressure is low by rho g l0/2 everywhere), and a particle that crosses the surface threshold
// jumps between p = 0 and the interior value, kicking the surface.
void MpsSolver::surface_dirichlet_values() {
  // With p = 0 on the surface the values stay the zeros they were sized with: nothing to do.
  if (!s_.extrapolate_surface_pressure) return;
  const std::size_t n = ps_.size();
  const auto& g = s_.gradient_lattice;
  const Real re_n2 = s_.density_lattice.re * s_.density_lattice.re, re_g2 = g.re * g.re;
  const Real half_spacing = 0.5 * s_.spacing;
  const auto not_dummy = [&](std::size_t j) { return !is_dummy(ps_.kind[j]); };
  const auto& nl = neighbors_;
  const Real* p = ps_.p.data();
  std::visit([&](const auto& w) {
#pragma omp parallel for schedule(dynamic, 32)
    for (std::size_t i = 0; i < n; ++i) {
      dirichlet_[i] = 0.0;
      if (row_of_[i] >= 0 || !is_fluid(ps_.kind[i])) continue;
      Real sx = 0.0, sy = 0.0, sz = 0.0;  // towards the neighbours
      Real gx = 0.0, gy = 0.0, gz = 0.0;  // the gradient's pair sum
      for (std::uint32_t k = nl.offsets[i]; k < nl.near_end[i]; ++k) {
        const std::uint32_t j = nl.indices[k];
        const Real dx = ps_.x[j] - ps_.x[i], dy = ps_.y[j] - ps_.y[i], dz = ps_.z[j] - ps_.z[i];
        const Real r2 = dx * dx + dy * dy + dz * dz;
        if (r2 <= 0.0) continue;
        if (r2 < re_n2) {
          const Real wn = w(std::sqrt(r2), s_.density_lattice.re);
          sx += wn * dx;
          sy += wn * dy;
          sz += wn * dz;
        }
        if (r2 < re_g2 && not_dummy(j)) {
          const Real f = (p[j] - p[i]) / r2 * w(std::sqrt(r2), g.re);
          gx += f * dx;
          gy += f * dy;
          gz += f * dz;
        }
      }
      const Real s_norm = std::sqrt(sx * sx + sy * sy + sz * sz);
      if (!(s_norm > 0.0)) continue;
      gradient_factor(ps_, nl, w, g.re, g.n0, s_.dimension, GradientForm{false, true, s_.gradient_form.min_eigenvalue}, i, not_dummy, true)
          .apply(gx, gy, gz);
      dirichlet_[i] = std::max(Real(0), half_spacing * (sx * gx + sy * gy + sz * gz) / s_norm);
    }
  }, s_.weight);
}

// Pass 2: values. Eq. (9) + the source, divided by -1 to make the matrix positive definite:
//   (2d/(lambda n0 rho)) [ sum_j w_ij (p_i - p_j) ] + (alpha/dt^2) p_i = source_i
// Neighbours that are not unknowns (the free surface) add to the diagonal, and their Dirichlet
// value times a_ij to the right-hand side; dummies are left out.
template <class W, class S>
void MpsSolver::assemble_rows(const W& w, const S& source, Real dt) {
  const std::size_t rows = matrix_.rows;
  const Real re = s_.laplacian_lattice.re;
  const Real re2 = re * re;
  const Real* x = ps_.x.data();
  const Real* y = ps_.y.data();
  const Real* z = ps_.z.data();
  const auto& nl = neighbors_;
  const auto rows_i = static_cast<std::int64_t>(rows);
  const Real coef = 2.0 * s_.dimension / (s_.laplacian_lattice.lambda * s_.laplacian_lattice.n0 * s_.density);
  const Real diag_extra = s_.compressibility / (dt * dt);
  const Real n0 = s_.density_lattice.n0;
  const auto source_scale = source.scale(dt, last_dt_);
  const bool sort_rows = s_.preconditioner == Preconditioner::IncompleteCholesky;
#pragma omp parallel for schedule(dynamic, 32)
  for (std::int64_t r = 0; r < rows_i; ++r) {
    const std::uint32_t i = particle_of_row_[r];
    std::int32_t* cols = matrix_.col.data() + matrix_.row_ptr[r];
    Real* vals = matrix_.val.data() + matrix_.row_ptr[r];
    std::int32_t k = 0;
    Real diag = 0.0, boundary = 0.0;
    for (std::uint32_t s = nl.offsets[i]; s < nl.offsets[i + 1]; ++s) {
      const std::uint32_t j = nl.indices[s];
      if (is_dummy(ps_.kind[j])) continue;
      const Real dx = x[j] - x[i], dy = y[j] - y[i], dz = z[j] - z[i];
      const Real r2 = dx * dx + dy * dy + dz * dz;
      if (r2 >= re2) continue;
      const Real a = coef * w(std::sqrt(r2), re);
      diag += a;
      if (row_of_[j] >= 0) {
        cols[k] = row_of_[j];
        vals[k] = -a;
        ++k;
      } else {
        boundary += a * dirichlet_[j];
      }
    }
    cols[k] = static_cast<std::int32_t>(r);
    vals[k] = diag + diag_extra;
    ++k;
    // Columns in increasing order: the incomplete Cholesky factor relies on it (Jacobi does not).
    for (std::int32_t a = 1; sort_rows && a < k; ++a) {
      const std::int32_t c = cols[a];
      const Real v = vals[a];
      std::int32_t b = a - 1;
      while (b >= 0 && cols[b] > c) {
        cols[b + 1] = cols[b];
        vals[b + 1] = vals[b];
        --b;
      }
      cols[b + 1] = c;
      vals[b + 1] = v;
    }
    rhs_[r] = source.rhs(ps_.n[i], ps_.n_prev[i], ps_.n_prev2[i], n0, source_scale) + boundary;
    solution_[r] = ps_.p[i];  // warm start from the last pressure
  }
}

void MpsSolver::solve_pressure() {
  if (s_.preconditioner == Preconditioner::TwoLevel) {
    aggregate_by_cells(ps_.x.data(), ps_.y.data(), ps_.z.data(), particle_of_row_.data(), matrix_.rows,
                       kCoarseCell * s_.spacing, s_.dimension, coarse_);
  }
  report_.solve = pcg_.solve(matrix_, rhs_, solution_, &coarse_);
  report_.unknowns = matrix_.rows;
  report_.list_rows = list_rows_;
  const std::size_t n = ps_.size();
  const bool clamp = s_.clamp_negative_pressure;
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t r = row_of_[i];
    Real p = r >= 0 ? solution_[r] : dirichlet_[i];
    if (clamp && p < 0.0) p = 0.0;
    ps_.p[i] = p;
  }
}

void MpsSolver::correct(Real dt) {
  const auto fluid = [&](std::size_t i) { return is_fluid(ps_.kind[i]); };
  const auto not_dummy = [&](std::size_t j) { return !is_dummy(ps_.kind[j]); };
  const auto& g = s_.gradient_lattice;
  std::visit([&](const auto& w) {
    gradient(ps_, neighbors_, w, g.re, g.n0, s_.dimension, ps_.p.data(), s_.gradient_form, ax_.data(), ay_.data(),
             az_.data(), fluid, not_dummy, true);
  }, s_.weight);
  const Real f = -dt / s_.density;
  const std::size_t n = ps_.size();
  const bool energy = has_bodies();
  Real ke_change = 0.0;  // sum |u + du|^2 - |u|^2 over the fluid (bodies only: the power diagnostics)
#pragma omp parallel for schedule(static) reduction(+ : ke_change)
  for (std::size_t i = 0; i < n; ++i) {
    if (!is_fluid(ps_.kind[i])) continue;
    const Real dvx = f * ax_[i], dvy = f * ay_[i], dvz = s_.dimension == 3 ? f * az_[i] : 0.0;
    if (energy) ke_change += dvx * (2.0 * ps_.vx[i] + dvx) + dvy * (2.0 * ps_.vy[i] + dvy) + dvz * (2.0 * ps_.vz[i] + dvz);
    ps_.vx[i] += dvx;
    ps_.vy[i] += dvy;
    ps_.vz[i] += dvz;
    ps_.x[i] += dt * dvx;
    ps_.y[i] += dt * dvy;
    ps_.z[i] += dt * dvz;
  }
  pressure_power_ = 0.5 * particle_mass() * ke_change / dt;
}

void MpsSolver::collide(Real dt) {
  // Pairs closer than the collision distance that approach each other exchange the normal part of
  // their relative velocity with restitution e; wall and dummy particles act as infinite mass.
  // Each particle sums its own changes (Jacobi), so the loop is parallel without locks.
  const std::size_t n = ps_.size();
  const Real d2 = s_.collision_distance * s_.collision_distance;
  const Real d2_wall = s_.wall_collision_distance * s_.wall_collision_distance;
  const Real e1 = 1.0 + s_.restitution;
  const auto& nl = neighbors_;
  const bool loads = has_bodies();
  const Real impulse_to_force = -particle_mass() / dt;  // the body gets -m dv / dt
  Real ke_change = 0.0;
  // One parallel region: the velocity changes, then (after the loop's barrier: every pair has
  // read the velocities) their application.
#pragma omp parallel
  {
    Real* sums = loads ? reactions_.thread_sums(omp_get_thread_num()) : nullptr;
#pragma omp for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    ax_[i] = ay_[i] = az_[i] = 0.0;
    if (!is_fluid(ps_.kind[i])) continue;
    for (std::uint32_t s = nl.offsets[i]; s < nl.near_end[i]; ++s) {
      const std::uint32_t j = nl.indices[s];
      const Real dx = ps_.x[j] - ps_.x[i], dy = ps_.y[j] - ps_.y[i], dz = ps_.z[j] - ps_.z[i];
      const Real r2 = dx * dx + dy * dy + dz * dz;
      const bool fluid_pair = is_fluid(ps_.kind[j]);
      if (r2 >= (fluid_pair ? d2 : d2_wall) || r2 <= 0.0) continue;
      const Real r = std::sqrt(r2);
      const Real ex = dx / r, ey = dy / r, ez = dz / r;
      const Real approach = (ps_.vx[i] - ps_.vx[j]) * ex + (ps_.vy[i] - ps_.vy[j]) * ey + (ps_.vz[i] - ps_.vz[j]) * ez;
      if (approach <= 0.0) continue;
      const Real share = fluid_pair ? 0.5 : 1.0;  // equal masses, or an immovable wall
      const Real dv = -e1 * share * approach;
      ax_[i] += dv * ex;
      ay_[i] += dv * ey;
      az_[i] += dv * ez;
      if (loads && ps_.body[j] >= 0)
        add_reaction(sums, reactions_.slot(j), impulse_to_force * dv * ex, impulse_to_force * dv * ey,
                     impulse_to_force * dv * ez);
    }
  }
#pragma omp for schedule(static) reduction(+ : ke_change)
  for (std::size_t i = 0; i < n; ++i) {
    if (!is_fluid(ps_.kind[i])) continue;
    if (loads) ke_change += ax_[i] * (2.0 * ps_.vx[i] + ax_[i]) + ay_[i] * (2.0 * ps_.vy[i] + ay_[i]) + az_[i] * (2.0 * ps_.vz[i] + az_[i]);
    ps_.vx[i] += ax_[i];
    ps_.vy[i] += ay_[i];
    ps_.vz[i] += az_[i];
    ps_.x[i] += dt * ax_[i];
    ps_.y[i] += dt * ay_[i];
    ps_.z[i] += dt * az_[i];
  }
  }
  collision_power_ = 0.5 * particle_mass() * ke_change / dt;
}

// The reactions of the step's pair terms on the body particles (core/reactions.hpp): each pass
// adds into its thread's own sums, reduced in thread order at the end of the step.
void MpsSolver::reset_body_loads() { reactions_.index(ps_, has_bodies(), omp_get_max_threads()); }

// The viscous load. The pair term of Eq. (9) between fluid particle i and body particle j,
// m nu (2d/(lambda n0)) (u'_j - u_i) w_ij on i (u'_j what j shows the viscous term: its own
// velocity u_j, or the no-slip u_w of extrapolate_wall_velocity), is the mu grad(u) part of the
// traction only; its mu grad(u)^T part, which a Newtonian fluid also exerts on a rigid body, is
// missing, and a fluid turning rigidly with the body would still pull on it (by 2 mu V omega in
// the continuum, V the volume inside the wetted surface). The load on j is therefore two terms,
// with a = m nu (2d/(lambda n0)) w_ij:
//   f_j = a (u_i - u'_j)           the exact reaction of what i receives from j, and
//       + a (u_j - u_b(x_i))       the grad(u)^T part: the body's rigid motion u_b(x) =
//                                  v + omega x (x - c) between j and i (fluid-independent),
// written here as a (u_i - u_b(x_i)) + a (u_j - u'_j). The second term is zero for translation,
// and cancels the first in rigid co-rotation (u_i = u_b(x_i), u'_j = u_j): no torque on a drum
// that turns with its water. With u'_j = u_j (wall_velocity = body) it is the traction at the
// body's rigid velocity of the fluid particle, for Taylor-Couette the exact -4 pi mu B in the
// continuum (docs/bodies.md: Loads). Since the first term is exactly opposite to the fluid's
// pair term, momentum passes between fluid and body without loss; the power of the second, which
// the fluid does not feel, is rigid_power_ (see the dissipation diagnostic), so that
// shaft power = dissipation + dKE/dt holds to round-off with either wall velocity.
// Where it acts: with wall_velocity = body at the body particle (x_j). With the no-slip wall
// velocity at the pair's midpoint (x_i + x_j) / 2: Adami's extrapolation mirrors the fluid about
// the wall surface, which lies between the two, and the traction acts on that surface. At x_j the
// torque's lever is short by about a wall layer: the grad(u)^T term's torque on the Taylor-Couette
// rotor came out 12 % below -2 mu V omega at l0 = 2 mm (9 to 18 % at 1.5 to 3 mm), at the
// midpoint within 0.5 % of it at 1.5, 2 and 3 mm (docs/validation/bodies.md). The force is the
// same either way; the midpoint adds the moment (x_i - x_j) / 2 x f_j about the particle.
void MpsSolver::add_viscous_body_loads() {
  const auto& lap = s_.laplacian_lattice;
  const Real coef = particle_mass() * s_.viscosity * 2.0 * s_.dimension / (lap.lambda * lap.n0);
  const Real re2 = lap.re * lap.re;
  const std::size_t n = ps_.size();
  const auto& nl = neighbors_;
  const auto& states = *body_states_;
  const Real* ux = no_slip() ? wvx_.data() : ps_.vx.data();
  const Real* uy = no_slip() ? wvy_.data() : ps_.vy.data();
  const Real* uz = no_slip() ? wvz_.data() : ps_.vz.data();
  const bool mid = no_slip();
  Real rigid_power = 0.0;
  std::visit([&](const auto& w) {
#pragma omp parallel
    {
      Real* sums = reactions_.thread_sums(omp_get_thread_num());
#pragma omp for schedule(static) reduction(+ : rigid_power)
    for (std::size_t i = 0; i < n; ++i) {
      if (!is_fluid(ps_.kind[i])) continue;
      const Vec3 xi{ps_.x[i], ps_.y[i], ps_.z[i]};
      for (std::uint32_t s = nl.offsets[i]; s < nl.offsets[i + 1]; ++s) {
        const std::uint32_t j = nl.indices[s];
        const std::int32_t b = ps_.body[j];
        if (b < 0) continue;
        const Real dx = ps_.x[j] - xi[0], dy = ps_.y[j] - xi[1], dz = ps_.z[j] - xi[2];
        const Real r2 = dx * dx + dy * dy + dz * dz;
        if (r2 >= re2) continue;
        const Real a = coef * w(std::sqrt(r2), lap.re);
        const Vec3 ub = states[static_cast<std::size_t>(b)].velocity_at(xi);
        // (u_j - u'_j is exactly 0 with wall_velocity = body: the sums are those of the traction alone.)
        const Vec3 f{a * (ps_.vx[i] - ub[0]) + a * (ps_.vx[j] - ux[j]), a * (ps_.vy[i] - ub[1]) + a * (ps_.vy[j] - uy[j]),
                     a * (ps_.vz[i] - ub[2]) + a * (ps_.vz[j] - uz[j])};
        add_reaction(sums, reactions_.slot(j), f[0], f[1], f[2]);
        if (mid) add_moment(sums, reactions_.slot(j), -0.5 * (dy * f[2] - dz * f[1]), -0.5 * (dz * f[0] - dx * f[2]),
                            -0.5 * (dx * f[1] - dy * f[0]));
        // The grad(u)^T term's power through the shaft (the fluid does not receive it), at the
        // rigid velocity of the point it acts at.
        const Vec3 ul = lever_velocity(j, ub);
        const Real ex = ps_.vx[j] - ub[0], ey = ps_.vy[j] - ub[1], ez = ps_.vz[j] - ub[2];
        rigid_power += a * (ex * ul[0] + ey * ul[1] + ez * ul[2]);
      }
    }
    }
  }, s_.weight);
  rigid_power_ = rigid_power;
}

// The discrete budget of the viscous term, with a = m nu (2d/(lambda n0)) w_ij and u'_j as above.
// The fluid's kinetic energy changes by -1/2 sum_fluid pairs a |u_j - u_i|^2 (each pair once:
// the fluid pairs are antisymmetric) + sum_wall pairs a (u'_j - u_i) . u_i, the shaft puts in
// -sum_body j f_j . u_j. What goes neither way is dissipated:
//   D = 1/2 sum_fluid a |u_j - u_i|^2 + sum_wall a (u'_j - u_i) . (u_j - u_i) - rigid_power_,
// the wall pairs' term with the velocity of the point the load acts at: the wall particle's own
// u_j (0 on a static wall), or with no-slip on a body the rigid velocity at the pair's midpoint,
// (u_j + u_b(x_i)) / 2 (see add_viscous_body_loads; rigid_power_ likewise). With u'_j = u_j it
// is a |u_j - u_i|^2; with the no-slip u'_j it is about twice that (u'_j - u_i ~ 2 (u_j - u_i)),
// the shear the wall layer now carries.
void MpsSolver::measure_dissipation() {
  const auto& lap = s_.laplacian_lattice;
  const Real coef = particle_mass() * s_.viscosity * 2.0 * s_.dimension / (lap.lambda * lap.n0);
  const Real re2 = lap.re * lap.re;
  const std::size_t n = ps_.size();
  const auto& nl = neighbors_;
  const Real* ux = no_slip() ? wvx_.data() : ps_.vx.data();
  const Real* uy = no_slip() ? wvy_.data() : ps_.vy.data();
  const Real* uz = no_slip() ? wvz_.data() : ps_.vz.data();
  const bool mid = no_slip();
  Real sum = 0.0;
  std::visit([&](const auto& w) {
#pragma omp parallel for schedule(static) reduction(+ : sum)
    for (std::size_t i = 0; i < n; ++i) {
      if (!is_fluid(ps_.kind[i])) continue;
      for (std::uint32_t s = nl.offsets[i]; s < nl.offsets[i + 1]; ++s) {
        const std::uint32_t j = nl.indices[s];
        const Real dx = ps_.x[j] - ps_.x[i], dy = ps_.y[j] - ps_.y[i], dz = ps_.z[j] - ps_.z[i];
        const Real r2 = dx * dx + dy * dy + dz * dz;
        if (r2 >= re2) continue;
        // A fluid pair once, from its lower index (its two halves are equal).
        if (is_fluid(ps_.kind[j]) && j < i) continue;
        const Real wij = w(std::sqrt(r2), lap.re);
        const Real ux_ = ps_.vx[j] - ps_.vx[i], uy_ = ps_.vy[j] - ps_.vy[i], uz_ = ps_.vz[j] - ps_.vz[i];
        if (is_fluid(ps_.kind[j])) {
          sum += wij * (ux_ * ux_ + uy_ * uy_ + uz_ * uz_);
        } else {
          const Real sx = ux[j] - ps_.vx[i], sy = uy[j] - ps_.vy[i], sz = uz[j] - ps_.vz[i];
          if (mid && ps_.body[j] >= 0) {
            const Vec3 ul = lever_velocity(j, (*body_states_)[static_cast<std::size_t>(ps_.body[j])].velocity_at(
                                                  {ps_.x[i], ps_.y[i], ps_.z[i]}));
            sum += wij * (sx * (ul[0] - ps_.vx[i]) + sy * (ul[1] - ps_.vy[i]) + sz * (ul[2] - ps_.vz[i]));
          } else {
            sum += wij * (sx * ux_ + sy * uy_ + sz * uz_);
          }
        }
      }
    }
  }, s_.weight);
  dissipation_ = coef * sum - rigid_power_;
}

// The pressure-gradient pair term of Eq. (8) in the form the fluid feels it (p_hat_i, and the
// correction matrix when chosen): -(m/rho) F_i (p_j - p_hat_i) r_ij/|r_ij|^2 w_ij on i, with
// F_i = d/n0 or C_i/n0 (mps/operators.hpp), the opposite on the body.
void MpsSolver::add_pressure_body_loads() {
  const auto& g = s_.gradient_lattice;
  const Real coef = particle_mass() / s_.density;
  const auto not_dummy = [&](std::size_t j) { return !is_dummy(ps_.kind[j]); };
  const Real re2 = g.re * g.re;
  const std::size_t n = ps_.size();
  const auto& nl = neighbors_;
  const Real* p = ps_.p.data();
  // Only fluid particles with a body wall particle in or next to their cell can have one among
  // their neighbours (the cells and the list are binned at the same positions, r*).
  scratch_flags_.resize(n);
  near_flags_.resize(n);
  for (std::size_t j = 0; j < n; ++j) scratch_flags_[j] = ps_.body[j] >= 0 && !is_dummy(ps_.kind[j]);
  cells_.mark_near(scratch_flags_.data(), near_flags_.data());
  std::visit([&](const auto& w) {
#pragma omp parallel
    {
      Real* sums = reactions_.thread_sums(omp_get_thread_num());
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      if (!is_fluid(ps_.kind[i]) || !near_flags_[i]) continue;
      bool near_body = false;
      Real p_hat = p[i];
      for (std::uint32_t s = nl.offsets[i]; s < nl.offsets[i + 1]; ++s) {
        const std::uint32_t j = nl.indices[s];
        if (is_dummy(ps_.kind[j])) continue;
        const Real dx = ps_.x[j] - ps_.x[i], dy = ps_.y[j] - ps_.y[i], dz = ps_.z[j] - ps_.z[i];
        if (dx * dx + dy * dy + dz * dz >= re2) continue;
        if (s_.gradient_form.minimum) p_hat = std::min(p_hat, p[j]);
        near_body = near_body || ps_.body[j] >= 0;
      }
      if (!near_body) continue;
      const MomentMatrix factor =
          gradient_factor(ps_, nl, w, g.re, g.n0, s_.dimension, s_.gradient_form, i, not_dummy, true);
      for (std::uint32_t s = nl.offsets[i]; s < nl.offsets[i + 1]; ++s) {
        const std::uint32_t j = nl.indices[s];
        if (ps_.body[j] < 0 || is_dummy(ps_.kind[j])) continue;
        const Real dx = ps_.x[j] - ps_.x[i], dy = ps_.y[j] - ps_.y[i], dz = ps_.z[j] - ps_.z[i];
        const Real r2 = dx * dx + dy * dy + dz * dz;
        if (r2 >= re2 || r2 <= 0.0) continue;
        const Real a = coef * (p[j] - p_hat) / r2 * w(std::sqrt(r2), g.re);
        Real fx = a * dx, fy = a * dy, fz = a * dz;
        factor.apply(fx, fy, fz);
        add_reaction(sums, reactions_.slot(j), fx, fy, fz);
      }
    }
    }
  }, s_.weight);
}

StepReport MpsSolver::step(Real dt) {
  reset_body_loads();
  pressure_power_ = collision_power_ = 0.0;
  pipeline_.run(dt);
  report_.surface_particles = 0;
  for (std::size_t i = 0; i < ps_.size(); ++i) report_.surface_particles += ps_.free_surface[i];
  reactions_.reduce();
  return report_;
}

}  // namespace ringflow::mps
