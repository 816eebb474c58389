#pragma once
// Structure-of-arrays particle storage, one code path for 2D and 3D (z = 0 in 2D).
#include <array>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "core/types.hpp"

namespace ringflow {

class StateArchive;

// The columns of a ParticleSet, in its order (real_columns(), then the integer columns), and a
// set of them as bits: what a method's step may write (MethodSolver::changed_columns()), so that
// copying the state after a good step copies only those.
enum class Column : std::uint32_t {
  X, Y, Z, Vx, Vy, Vz, P, N, NPrev, NPrev2, Rho, RhoPrev, VxPrev, VyPrev, VzPrev, Qx, Qy, Qz,
  Kind, FreeSurface, Id, Body, Count
};
using ColumnSet = std::uint32_t;
constexpr ColumnSet column_set(std::initializer_list<Column> columns) {
  ColumnSet set = 0;
  for (Column c : columns) set |= 1u << static_cast<std::uint32_t>(c);
  return set;
}
constexpr ColumnSet kAllColumns = (1u << static_cast<std::uint32_t>(Column::Count)) - 1;
constexpr bool has_column(ColumnSet set, Column c) { return (set >> static_cast<std::uint32_t>(c)) & 1u; }

class ParticleSet {
 public:
  // Columns. Every per-particle quantity lives here so that reordering moves all of them.
  std::vector<Real> x, y, z;      // position [m]
  std::vector<Real> vx, vy, vz;   // velocity [m/s]
  std::vector<Real> p;            // pressure [Pa]
  std::vector<Real> n;            // particle number density (MPS) [-]
  std::vector<Real> n_prev;       // number density at the end of the last step (Eq. 11: n^k)
  std::vector<Real> n_prev2;      // ... and of the step before (Eq. 11: n^{k-1})
  std::vector<Real> rho;          // density (SPH) [kg/m^3]
  std::vector<Real> rho_prev;     // SPH Verlet integrator: density and velocity of the step before
  std::vector<Real> vx_prev, vy_prev, vz_prev;
  std::vector<Real> qx, qy, qz;   // body particles: coordinates in the body's reference frame [m]
  std::vector<std::uint8_t> kind; // ParticleKind
  std::vector<std::uint8_t> free_surface;  // 1 where the particle is on the free surface
  std::vector<std::uint32_t> id;  // stable id, assigned at creation
  std::vector<std::int32_t> body; // body index, -1 for none

  std::size_t size() const { return x.size(); }
  // Every Real column, for the operations that treat them alike.
  std::array<std::vector<Real>*, 18> real_columns() {
    return {&x, &y, &z, &vx, &vy, &vz, &p, &n, &n_prev, &n_prev2, &rho, &rho_prev, &vx_prev, &vy_prev, &vz_prev, &qx, &qy, &qz};
  }
  std::array<const std::vector<Real>*, 18> real_columns() const {
    return {&x, &y, &z, &vx, &vy, &vz, &p, &n, &n_prev, &n_prev2, &rho, &rho_prev, &vx_prev, &vy_prev, &vz_prev, &qx, &qy, &qz};
  }
  void reserve(std::size_t count);
  // A body particle's reference coordinates start as its position.
  void add(const Vec3& position, ParticleKind k, std::int32_t body_index = -1);
  std::size_t count(ParticleKind k) const;

  // Applies new_index -> old_index, i.e. after the call particle i is the old particle order[i].
  // scratch buffers are kept between calls (no allocation once sized).
  void permute(const std::vector<std::uint32_t>& order);

  // Copies every column of `other` (sizes adjust; no allocation when the capacity suffices).
  void assign_state(const ParticleSet& other);
  // assign_state in parts, for threads to share: size_like(other) once, then copy_range(other,
  // first, last) over ranges that together cover every particle.
  void size_like(const ParticleSet& other);
  void copy_range(const ParticleSet& other, std::size_t first, std::size_t last, ColumnSet columns = kAllColumns);

  // Changes whenever particles are added, removed, reordered or replaced (not when a column's
  // values change): a copy taken at the same layout holds the same particles in the same places.
  std::uint64_t layout() const { return layout_; }

  // Removes the particles whose flag is set, keeping the order of the others.
  std::size_t remove_flagged(const std::vector<std::uint8_t>& flag);

  // Every column, in the current order, and the next id, under `prefix` (a checkpoint).
  void save(StateArchive& archive, const std::string& prefix) const;
  void restore(const StateArchive& archive, const std::string& prefix);

 private:
  std::vector<Real> scratch_real_;
  std::vector<std::uint32_t> scratch_u32_;
  std::uint32_t next_id_ = 0;
  std::uint64_t layout_ = 0;
};

// The Column values of the real columns are their places in real_columns(); the integer columns follow.
static_assert(static_cast<std::size_t>(Column::Kind) ==
              std::tuple_size_v<decltype(std::declval<ParticleSet&>().real_columns())>);

inline bool is_fluid(std::uint8_t k) { return k == static_cast<std::uint8_t>(ParticleKind::Fluid); }
inline bool is_wall(std::uint8_t k) { return k == static_cast<std::uint8_t>(ParticleKind::Wall); }
inline bool is_dummy(std::uint8_t k) { return k == static_cast<std::uint8_t>(ParticleKind::Dummy); }

}  // namespace ringflow
