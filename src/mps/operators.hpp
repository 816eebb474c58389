#pragma once
// The MPS particle-interaction models: number density (Eq. 6), gradient (Eq. 8) and
// Laplacian (Eq. 9), Koshizuka & Oka 1996. Templates over the weight so the neighbour loops
// are compiled per kernel; filters choose which neighbours take part (e.g. no dummies).
#include <array>
#include <cmath>
#include <cstdint>

#include "core/particles.hpp"
#include "kernels/registry.hpp"
#include "neighbor/cell_list.hpp"

namespace ringflow::mps {

// Eq. (6): n_i = sum_{j != i} w(|r_j - r_i|), over every neighbour kind. Computed where
// `want(i)` holds; others are left untouched.
template <class K, class Want>
void number_density(const ParticleSet& ps, const NeighborList& nl, const K& w, Real re, Real* out, Want&& want,
                    bool near_only = false) {
  const std::size_t count = ps.size();
  const Real* x = ps.x.data();
  const Real* y = ps.y.data();
  const Real* z = ps.z.data();
  const Real re2 = re * re;
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < count; ++i) {
    if (!want(i)) continue;
    Real sum = 0.0;
    const std::uint32_t end = nl.end(i, near_only);
    for (std::uint32_t s = nl.offsets[i]; s < end; ++s) {
      const std::uint32_t j = nl.indices[s];
      const Real dx = x[j] - x[i], dy = y[j] - y[i], dz = z[j] - z[i];
      const Real r2 = dx * dx + dy * dy + dz * dz;
      if (r2 < re2) sum += w(std::sqrt(r2), re);  // the list reaches past r_e
    }
    out[i] = sum;
  }
}

// Eq. (8): grad phi_i = (d/n0) sum_j (phi_j - phi_hat_i) r_ij / |r_ij|^2 w_ij over neighbours
// with use(j). With use_minimum, phi_hat_i = min(phi_i, min_j phi_j) (Koshizuka's repulsive form
// for pressure); otherwise phi_hat_i = phi_i.
template <class K, class Want, class Use>
void gradient(const ParticleSet& ps, const NeighborList& nl, const K& w, Real re, Real n0, int dimension,
              const Real* phi, bool use_minimum, Real* gx, Real* gy, Real* gz, Want&& want, Use&& use,
              bool near_only = false) {
  const std::size_t count = ps.size();
  const Real* x = ps.x.data();
  const Real* y = ps.y.data();
  const Real* z = ps.z.data();
  const Real coef = static_cast<Real>(dimension) / n0;
  const Real re2 = re * re;
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < count; ++i) {
    if (!want(i)) continue;
    Real phi_hat = phi[i];
    const std::uint32_t end = nl.end(i, near_only);
    if (use_minimum) {
      for (std::uint32_t s = nl.offsets[i]; s < end; ++s) {
        const std::uint32_t j = nl.indices[s];
        if (!use(j)) continue;
        const Real dx = x[j] - x[i], dy = y[j] - y[i], dz = z[j] - z[i];
        if (dx * dx + dy * dy + dz * dz < re2 && phi[j] < phi_hat) phi_hat = phi[j];
      }
    }
    Real sx = 0.0, sy = 0.0, sz = 0.0;
    for (std::uint32_t s = nl.offsets[i]; s < end; ++s) {
      const std::uint32_t j = nl.indices[s];
      if (!use(j)) continue;
      const Real dx = x[j] - x[i], dy = y[j] - y[i], dz = z[j] - z[i];
      const Real r2 = dx * dx + dy * dy + dz * dz;
      if (r2 >= re2 || r2 <= 0.0) continue;
      const Real f = (phi[j] - phi_hat) / r2 * w(std::sqrt(r2), re);
      sx += f * dx;
      sy += f * dy;
      sz += f * dz;
    }
    gx[i] = coef * sx;
    gy[i] = coef * sy;
    gz[i] = coef * sz;
  }
}

// Eq. (9): lap phi_i = (2d/(lambda n0)) sum_j (phi_j - phi_i) w_ij over neighbours with use(j),
// for C fields at once (one weight per pair): C = 1 for a scalar, 3 for a velocity.
template <int C, class K, class Want, class Use>
void laplacian_fields(const ParticleSet& ps, const NeighborList& nl, const K& w, Real re, Real n0, Real lambda,
                      int dimension, const std::array<const Real*, C>& phi, const std::array<Real*, C>& out,
                      Want&& want, Use&& use) {
  const std::size_t count = ps.size();
  const Real* x = ps.x.data();
  const Real* y = ps.y.data();
  const Real* z = ps.z.data();
  const Real coef = 2.0 * static_cast<Real>(dimension) / (lambda * n0);
  const Real re2 = re * re;
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < count; ++i) {
    if (!want(i)) continue;
    std::array<Real, C> sum{};
    for (std::uint32_t s = nl.offsets[i]; s < nl.offsets[i + 1]; ++s) {
      const std::uint32_t j = nl.indices[s];
      if (!use(j)) continue;
      const Real dx = x[j] - x[i], dy = y[j] - y[i], dz = z[j] - z[i];
      const Real r2 = dx * dx + dy * dy + dz * dz;
      if (r2 >= re2) continue;
      const Real wij = w(std::sqrt(r2), re);
      for (int c = 0; c < C; ++c) sum[c] += (phi[c][j] - phi[c][i]) * wij;
    }
    for (int c = 0; c < C; ++c) out[c][i] = coef * sum[c];
  }
}

template <class K, class Want, class Use>
void laplacian(const ParticleSet& ps, const NeighborList& nl, const K& w, Real re, Real n0, Real lambda,
               int dimension, const Real* phi, Real* out, Want&& want, Use&& use) {
  laplacian_fields<1>(ps, nl, w, re, n0, lambda, dimension, {phi}, {out}, want, use);
}

template <class K, class Want, class Use>
void laplacian_vector(const ParticleSet& ps, const NeighborList& nl, const K& w, Real re, Real n0, Real lambda,
                      int dimension, const Real* fx, const Real* fy, const Real* fz, Real* ox, Real* oy, Real* oz,
                      Want&& want, Use&& use) {
  laplacian_fields<3>(ps, nl, w, re, n0, lambda, dimension, {fx, fy, fz}, {ox, oy, oz}, want, use);
}

// Convenience wrappers over every neighbour and every particle, dispatching on the kernel.
void number_density_all(const ParticleSet& ps, const NeighborList& nl, const kernels::MpsWeight& w, Real re,
                        Real* out);
void gradient_all(const ParticleSet& ps, const NeighborList& nl, const kernels::MpsWeight& w, Real re, Real n0,
                  int dimension, const Real* phi, bool use_minimum, Real* gx, Real* gy, Real* gz);
void laplacian_all(const ParticleSet& ps, const NeighborList& nl, const kernels::MpsWeight& w, Real re, Real n0,
                   Real lambda, int dimension, const Real* phi, Real* out);

}  // namespace ringflow::mps
