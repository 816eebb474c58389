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

// Calls f.template operator()<ThreeD>() with ThreeD = (dimension == 3). In 2D every z is 0: the
// pair loops compiled with ThreeD false read no z and add no z term (each such term of the 3D form
// is an exact 0, so the sums are the same to the bit).
template <class F>
decltype(auto) by_dimension(int dimension, F&& f) {
  return dimension == 3 ? f.template operator()<true>() : f.template operator()<false>();
}

// |r_j - r_i|^2, without the z term in 2D (by_dimension).
template <bool ThreeD>
inline Real distance2(const Real* x, const Real* y, const Real* z, std::uint32_t j, Real xi, Real yi, Real zi) {
  const Real dx = x[j] - xi, dy = y[j] - yi;
  Real r2 = dx * dx + dy * dy;
  if constexpr (ThreeD) {
    const Real dz = z[j] - zi;
    r2 += dz * dz;
  }
  return r2;
}

// Eq. (6): n_i = sum_{j != i} w(|r_j - r_i|), over every neighbour kind. Computed where
// `want(i)` holds; others are left untouched. With `within_count`, the number of those neighbours
// within r_e goes there in the same pass.
template <class K, class Want>
void number_density(const ParticleSet& ps, const NeighborList& nl, const K& w, Real re, Real* out, Want&& want,
                    bool near_only = false, int dimension = 3, Real* within_count = nullptr) {
  const std::size_t count = ps.size();
  const Real* x = ps.x.data();
  const Real* y = ps.y.data();
  const Real* z = ps.z.data();
  const Real re2 = re * re;
  by_dimension(dimension, [&]<bool ThreeD>() {
#pragma omp parallel for schedule(dynamic, 32)
    for (std::size_t i = 0; i < count; ++i) {
      if (!want(i)) continue;
      Real sum = 0.0, within = 0.0;
      const std::uint32_t end = nl.end(i, near_only);
      for (std::uint32_t s = nl.offsets[i]; s < end; ++s) {
        const Real r2 = distance2<ThreeD>(x, y, z, nl.indices[s], x[i], y[i], z[i]);
        if (r2 < re2) {  // the list reaches past r_e
          sum += w(std::sqrt(r2), re);
          within += 1.0;
        }
      }
      out[i] = sum;
      if (within_count) within_count[i] = within;
    }
  });
}

// How the gradient of Eq. (8) is formed. `minimum`: phi_hat_i = min(phi_i, min_j phi_j)
// (Koshizuka's repulsive form for pressure), else phi_hat_i = phi_i. `corrected`: the sum is
// multiplied by the inverse of the particle's moment matrix (Khayyer & Gotoh 2011),
//   C_i = [ (1/n0) sum_j w_ij r_ij (x) r_ij / |r_ij|^2 ]^-1,
// in place of d I, so that with phi_hat_i = phi_i a linear field is reproduced exactly also where
// the neighbourhood is truncated (free surface, walls with dummies left out); on a full lattice
// C_i = d I and the two forms agree.
struct GradientForm {
  bool minimum = false;
  bool corrected = false;
  // The smallest eigenvalue of the moment matrix at which the correction applies, relative to the
  // full lattice's n0/d (a flat free surface has 0.5): below it (a splash, a thin film, a corner
  // of a few particles) Eq. (8)'s d/n0 is kept, so that C amplifies by at most 1/min_eigenvalue.
  // Measured with the corrected-minimum form (docs/validation/mps.md): a determinant test at 5 %
  // of the lattice's blew cases/dam_break_2d.toml up at t = 0.34 s; 0.2, 0.3 and 0.4 here all
  // run it and three other aspect ratios stably, 0.4 with the calmest column.
  Real min_eigenvalue = 0.4;
};

// The symmetric moment matrix sum_j w_ij r_ij (x) r_ij / |r_ij|^2 of the correction, and its
// inverse scaled by n0 (C_i above). `invert` returns false when the matrix is near-singular (a
// particle with its neighbours on a line or a plane, or too few of them; GradientForm's
// min_eigenvalue): the caller then keeps
// the uncorrected d I, rather than amplifying a one-sided sum without bound.
struct MomentMatrix {
  Real xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0;
  void add(Real dx, Real dy, Real dz, Real weight_over_r2) {
    xx += weight_over_r2 * dx * dx;
    xy += weight_over_r2 * dx * dy;
    xz += weight_over_r2 * dx * dz;
    yy += weight_over_r2 * dy * dy;
    yz += weight_over_r2 * dy * dz;
    zz += weight_over_r2 * dz * dz;
  }
  // Whether every eigenvalue exceeds t: M - t I positive definite (Sylvester's criterion).
  bool eigenvalues_above(int dimension, Real t) const {
    const Real a = xx - t, b = yy - t;
    if (!(a > 0.0) || !(a * b - xy * xy > 0.0)) return false;
    if (dimension == 2) return true;
    const Real c = zz - t;
    return a * (b * c - yz * yz) - xy * (xy * c - yz * xz) + xz * (xy * yz - b * xz) > 0.0;
  }
  // The inverse scaled by n0, C = n0 M^-1, when the smallest eigenvalue of M exceeds min_relative
  // times the full lattice's n0/d; the amplification of C over Eq. (8)'s d I is then at most
  // 1/min_relative in any direction.
  bool invert(int dimension, Real n0, Real min_relative, MomentMatrix& inv) const {
    if (!eigenvalues_above(dimension, min_relative * n0 / static_cast<Real>(dimension))) return false;
    if (dimension == 2) {
      const Real s = n0 / (xx * yy - xy * xy);
      inv = MomentMatrix{s * yy, -s * xy, 0.0, s * xx, 0.0, 0.0};
      return true;
    }
    const Real c_xx = yy * zz - yz * yz, c_xy = xz * yz - xy * zz, c_xz = xy * yz - xz * yy;
    const Real s = n0 / (xx * c_xx + xy * c_xy + xz * c_xz);
    inv = MomentMatrix{s * c_xx, s * c_xy, s * c_xz, s * (xx * zz - xz * xz), s * (xy * xz - xx * yz),
                       s * (xx * yy - xy * xy)};
    return true;
  }
  // The factor that turns sum_j (...) r_ij/|r_ij|^2 w_ij into the gradient: C_i/n0 where
  // `corrected` and the matrix is regular enough (invert), Eq. (8)'s d/n0 otherwise.
  MomentMatrix gradient_factor(int dimension, Real n0, bool corrected, Real min_relative) const {
    const Real plain = static_cast<Real>(dimension) / n0;
    MomentMatrix inv;
    if (!corrected || !invert(dimension, n0, min_relative, inv))
      return MomentMatrix{plain, 0.0, 0.0, plain, 0.0, dimension == 3 ? plain : 0.0};
    const Real to_gradient = 1.0 / n0;
    return MomentMatrix{inv.xx * to_gradient, inv.xy * to_gradient, inv.xz * to_gradient,
                        inv.yy * to_gradient, inv.yz * to_gradient, inv.zz * to_gradient};
  }
  void apply(Real& vx, Real& vy, Real& vz) const {
    const Real ox = xx * vx + xy * vy + xz * vz, oy = xy * vx + yy * vy + yz * vz, oz = xz * vx + yz * vy + zz * vz;
    vx = ox;
    vy = oy;
    vz = oz;
  }
};

// The factor that turns particle i's sum_j (...) r_ij/|r_ij|^2 w_ij into its gradient: d/n0 for
// Eq. (8), or the correction C_i/n0 where `form.corrected` and the moment matrix is regular.
// Returned as a matrix in both cases (d/n0 on the diagonal when uncorrected).
template <class K, class Use>
MomentMatrix gradient_factor(const ParticleSet& ps, const NeighborList& nl, const K& w, Real re, Real n0,
                             int dimension, GradientForm form, std::size_t i, Use&& use, bool near_only) {
  MomentMatrix m;
  const Real re2 = re * re;
  const std::uint32_t end = nl.end(i, near_only);
  for (std::uint32_t s = nl.offsets[i]; form.corrected && s < end; ++s) {
    const std::uint32_t j = nl.indices[s];
    if (!use(j)) continue;
    const Real dx = ps.x[j] - ps.x[i], dy = ps.y[j] - ps.y[i], dz = ps.z[j] - ps.z[i];
    const Real r2 = dx * dx + dy * dy + dz * dz;
    if (r2 >= re2 || r2 <= 0.0) continue;
    m.add(dx, dy, dz, w(std::sqrt(r2), re) / r2);
  }
  return m.gradient_factor(dimension, n0, form.corrected, form.min_eigenvalue);
}

// Eq. (8): grad phi_i = (d/n0) sum_j (phi_j - phi_hat_i) r_ij / |r_ij|^2 w_ij over neighbours
// with use(j), in the form `form` (above).
template <class K, class Want, class Use>
void gradient(const ParticleSet& ps, const NeighborList& nl, const K& w, Real re, Real n0, int dimension,
              const Real* phi, GradientForm form, Real* gx, Real* gy, Real* gz, Want&& want, Use&& use,
              bool near_only = false) {
  const std::size_t count = ps.size();
  const Real* x = ps.x.data();
  const Real* y = ps.y.data();
  const Real* z = ps.z.data();
  const Real re2 = re * re;
  by_dimension(dimension, [&]<bool ThreeD>() {
#pragma omp parallel for schedule(dynamic, 32)
    for (std::size_t i = 0; i < count; ++i) {
      if (!want(i)) continue;
      Real phi_hat = phi[i];
      const std::uint32_t end = nl.end(i, near_only);
      const Real xi = x[i], yi = y[i], zi = z[i];
      if (form.minimum) {
        for (std::uint32_t s = nl.offsets[i]; s < end; ++s) {
          const std::uint32_t j = nl.indices[s];
          if (!use(j)) continue;
          if (distance2<ThreeD>(x, y, z, j, xi, yi, zi) < re2 && phi[j] < phi_hat) phi_hat = phi[j];
        }
      }
      Real sx = 0.0, sy = 0.0, sz = 0.0;
      MomentMatrix m;  // the correction's moment matrix, summed in the same pass (gradient_factor)
      for (std::uint32_t s = nl.offsets[i]; s < end; ++s) {
        const std::uint32_t j = nl.indices[s];
        if (!use(j)) continue;
        const Real dx = x[j] - xi, dy = y[j] - yi, dz = ThreeD ? z[j] - zi : 0.0;
        Real r2 = dx * dx + dy * dy;
        if constexpr (ThreeD) r2 += dz * dz;
        if (r2 >= re2 || r2 <= 0.0) continue;
        const Real wij = w(std::sqrt(r2), re);
        const Real f = (phi[j] - phi_hat) / r2 * wij;
        sx += f * dx;
        sy += f * dy;
        if constexpr (ThreeD) sz += f * dz;
        if (form.corrected) {
          if constexpr (ThreeD) {
            m.add(dx, dy, dz, wij / r2);
          } else {  // the 2D inverse reads xx, xy and yy alone
            const Real wr = wij / r2;
            m.xx += wr * dx * dx;
            m.xy += wr * dx * dy;
            m.yy += wr * dy * dy;
          }
        }
      }
      m.gradient_factor(dimension, n0, form.corrected, form.min_eigenvalue).apply(sx, sy, sz);
      gx[i] = sx;
      gy[i] = sy;
      gz[i] = sz;
    }
  });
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
  // A velocity (C = 3) in 2D: its z component is 0 everywhere, and so is its Laplacian (written,
  // not summed).
  const int summed = C == 3 && dimension != 3 ? 2 : C;
  by_dimension(dimension, [&]<bool ThreeD>() {
#pragma omp parallel for schedule(dynamic, 32)
    for (std::size_t i = 0; i < count; ++i) {
      if (!want(i)) continue;
      std::array<Real, C> sum{};
      const Real xi = x[i], yi = y[i], zi = z[i];
      for (std::uint32_t s = nl.offsets[i]; s < nl.offsets[i + 1]; ++s) {
        const std::uint32_t j = nl.indices[s];
        if (!use(j)) continue;
        const Real r2 = distance2<ThreeD>(x, y, z, j, xi, yi, zi);
        if (r2 >= re2) continue;
        const Real wij = w(std::sqrt(r2), re);
        if constexpr (C == 3 && !ThreeD) {
          sum[0] += (phi[0][j] - phi[0][i]) * wij;
          sum[1] += (phi[1][j] - phi[1][i]) * wij;
        } else {
          for (int c = 0; c < C; ++c) sum[c] += (phi[c][j] - phi[c][i]) * wij;
        }
      }
      for (int c = 0; c < summed; ++c) out[c][i] = coef * sum[c];
      for (int c = summed; c < C; ++c) out[c][i] = 0.0;
    }
  });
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
                  int dimension, const Real* phi, GradientForm form, Real* gx, Real* gy, Real* gz);
void laplacian_all(const ParticleSet& ps, const NeighborList& nl, const kernels::MpsWeight& w, Real re, Real n0,
                   Real lambda, int dimension, const Real* phi, Real* out);

}  // namespace ringflow::mps
