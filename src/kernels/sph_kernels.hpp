#pragma once
// SPH smoothing kernels W(r, h) in 2D and 3D, with the factor F(r) = (1/r) dW/dr so that
// grad_a W_ab = r_ab F(|r_ab|) (r_ab = r_a - r_b). Each kernel is a small value type whose
// normalisation constant is fixed at construction for the dimension; q = r / h.
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <optional>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "core/types.hpp"

namespace ringflow::kernels {

// Gaussian (the paper's Fig. 2), truncated at q = 3 and renormalised so that its integral is
// exactly 1: sigma = 1 / (pi h^2 (1 - e^-9)) in 2D; in 3D the truncated integral is
// pi^{3/2} h^3 (erf 3 - (6/sqrt pi) e^-9).
struct SphGaussian {
  static constexpr std::string_view name = "gaussian";
  static constexpr Real support_ratio = 3.0;  // support / h
  static constexpr Real kSupport = 3.0;  // in h
  Real h = 1.0, inv_h = 1.0, sigma = 1.0;
  SphGaussian(Real h_, int d) : h(h_), inv_h(1.0 / h_) {
    const Real e9 = std::exp(-9.0);
    sigma = d == 3 ? 1.0 / (std::pow(std::numbers::pi, 1.5) * h * h * h * (std::erf(3.0) - 6.0 / std::sqrt(std::numbers::pi) * e9))
                   : 1.0 / (std::numbers::pi * h * h * (1.0 - e9));
  }
  Real w(Real r) const {
    const Real q = r * inv_h;
    return q < kSupport ? sigma * std::exp(-q * q) : 0.0;
  }
  Real f(Real r) const {  // dW/dr / r = -2 sigma e^{-q^2} / h^2
    const Real q = r * inv_h;
    return q < kSupport ? -2.0 * sigma * std::exp(-q * q) * inv_h * inv_h : 0.0;
  }
};

// Cubic B-spline (Monaghan & Lattanzio 1985): sigma = 10/(7 pi h^2), 1/(pi h^3).
struct SphCubicSpline {
  static constexpr std::string_view name = "cubic-spline";
  static constexpr Real support_ratio = 2.0;  // support / h
  static constexpr Real kSupport = 2.0;
  Real h = 1.0, inv_h = 1.0, sigma = 1.0;
  SphCubicSpline(Real h_, int d) : h(h_), inv_h(1.0 / h_) {
    sigma = d == 3 ? 1.0 / (std::numbers::pi * h * h * h) : 10.0 / (7.0 * std::numbers::pi * h * h);
  }
  Real w(Real r) const {
    const Real q = r * inv_h;
    if (q < 1.0) return sigma * (1.0 - 1.5 * q * q + 0.75 * q * q * q);
    if (q < 2.0) return sigma * 0.25 * (2.0 - q) * (2.0 - q) * (2.0 - q);
    return 0.0;
  }
  Real f(Real r) const {
    const Real q = r * inv_h;
    // dW/dq = sigma (-3q + 9/4 q^2) for q < 1, -3/4 sigma (2-q)^2 for q < 2; F = dW/dq / (q h^2).
    if (q < 1.0) return sigma * (-3.0 + 2.25 * q) * inv_h * inv_h;
    if (q < 2.0) return -0.75 * sigma * (2.0 - q) * (2.0 - q) / (q + 1e-300) * inv_h * inv_h;
    return 0.0;
  }
};

// Quintic spline (Morris et al. 1997): sigma = 7/(478 pi h^2), 1/(120 pi h^3) (the integral test
// measures 1.0028 with the 3/(359 pi h^3) found in some texts).
struct SphQuinticSpline {
  static constexpr std::string_view name = "quintic-spline";
  static constexpr Real support_ratio = 3.0;  // support / h
  static constexpr Real kSupport = 3.0;
  Real h = 1.0, inv_h = 1.0, sigma = 1.0;
  SphQuinticSpline(Real h_, int d) : h(h_), inv_h(1.0 / h_) {
    sigma = d == 3 ? 1.0 / (120.0 * std::numbers::pi * h * h * h) : 7.0 / (478.0 * std::numbers::pi * h * h);
  }
  static Real p5(Real a) { const Real a2 = a * a; return a2 * a2 * a; }
  static Real p4(Real a) { const Real a2 = a * a; return a2 * a2; }
  Real w(Real r) const {
    const Real q = r * inv_h;
    if (q >= 3.0) return 0.0;
    Real s = p5(3.0 - q);
    if (q < 2.0) s -= 6.0 * p5(2.0 - q);
    if (q < 1.0) s += 15.0 * p5(1.0 - q);
    return sigma * s;
  }
  Real f(Real r) const {
    const Real q = r * inv_h;
    if (q >= 3.0) return 0.0;
    Real s = -5.0 * p4(3.0 - q);
    if (q < 2.0) s += 30.0 * p4(2.0 - q);
    if (q < 1.0) s -= 75.0 * p4(1.0 - q);
    return sigma * s / (q + 1e-300) * inv_h * inv_h;  // s -> 0 like q as q -> 0
  }
};

// Wendland C2 (Wendland 1995; the quintic Wendland of DualSPHysics):
// W = sigma (1 - q/2)^4 (2q + 1), sigma = 7/(4 pi h^2), 21/(16 pi h^3).
struct SphWendlandC2 {
  static constexpr std::string_view name = "wendland-c2";
  static constexpr Real support_ratio = 2.0;  // support / h
  static constexpr Real kSupport = 2.0;
  Real h = 1.0, inv_h = 1.0, sigma = 1.0;
  Real half_inv_h = 0.5, f_scale = -5.0;  // 1/(2h) and -5 sigma / h^2, for f
  SphWendlandC2(Real h_, int d) : h(h_), inv_h(1.0 / h_) {
    sigma = d == 3 ? 21.0 / (16.0 * std::numbers::pi * h * h * h) : 7.0 / (4.0 * std::numbers::pi * h * h);
    half_inv_h = 0.5 * inv_h;
    f_scale = -5.0 * sigma * inv_h * inv_h;
  }
  Real w(Real r) const {
    const Real q = r * inv_h;
    if (q >= 2.0) return 0.0;
    const Real a = 1.0 - 0.5 * q;
    return sigma * a * a * a * a * (2.0 * q + 1.0);
  }
  Real f(Real r) const {  // dW/dq = -5 sigma q (1 - q/2)^3, so F = -5 sigma (1 - q/2)^3 / h^2
    // Two multiplications deep after a = 1 - q/2, not five: f follows the square root in every
    // pair of the SPH pass, so its latency is the pass's.
    const Real a = 1.0 - r * half_inv_h;
    if (!(a > 0.0)) return 0.0;
    return (f_scale * a) * (a * a);
  }
};

// The non-singular hyperbolic-shaped kernel (Yang, Peng & Liu 2014; the seed digest's form):
// W = sigma (q^3 - 6q + 6) for q < 1, sigma (2 - q)^3 for q < 2, sigma = 1/(3 pi h^2), 15/(62 pi h^3).
struct SphHyperbolic {
  static constexpr std::string_view name = "hyperbolic";
  static constexpr Real support_ratio = 2.0;  // support / h
  static constexpr Real kSupport = 2.0;
  Real h = 1.0, inv_h = 1.0, sigma = 1.0;
  SphHyperbolic(Real h_, int d) : h(h_), inv_h(1.0 / h_) {
    sigma = d == 3 ? 15.0 / (62.0 * std::numbers::pi * h * h * h) : 1.0 / (3.0 * std::numbers::pi * h * h);
  }
  Real w(Real r) const {
    const Real q = r * inv_h;
    if (q < 1.0) return sigma * (q * q * q - 6.0 * q + 6.0);
    if (q < 2.0) return sigma * (2.0 - q) * (2.0 - q) * (2.0 - q);
    return 0.0;
  }
  Real f(Real r) const {
    const Real q = r * inv_h;
    // dW/dq = sigma (3q^2 - 6) for q < 1 (not 0 at q = 0: a cusp, the force stays finite and
    // repulsive), -3 sigma (2 - q)^2 for q < 2.
    if (q < 1.0) return sigma * (3.0 * q * q - 6.0) / (q + 1e-12) * inv_h * inv_h;
    if (q < 2.0) return -3.0 * sigma * (2.0 - q) * (2.0 - q) / q * inv_h * inv_h;
    return 0.0;
  }
};

using SphKernel = std::variant<SphGaussian, SphCubicSpline, SphQuinticSpline, SphWendlandC2, SphHyperbolic>;

// The registry, read off the variant: a new kernel is its struct above (with `name`,
// `support_ratio`, a (h, dimension) constructor, W and f) and its entry in SphKernel.
inline const std::vector<std::string>& sph_kernel_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    [&]<std::size_t... I>(std::index_sequence<I...>) {
      (out.emplace_back(std::variant_alternative_t<I, SphKernel>::name), ...);
    }(std::make_index_sequence<std::variant_size_v<SphKernel>>{});
    return out;
  }();
  return names;
}

// Support radius in units of h; throws std::invalid_argument for an unknown name.
inline Real sph_support_ratio(const std::string& name) {
  Real ratio = 0.0;
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    ((name == std::variant_alternative_t<I, SphKernel>::name ? (ratio = std::variant_alternative_t<I, SphKernel>::support_ratio, 0) : 0), ...);
  }(std::make_index_sequence<std::variant_size_v<SphKernel>>{});
  if (!(ratio > 0.0)) throw std::invalid_argument("unknown SPH kernel \"" + name + "\"");
  return ratio;
}

inline SphKernel make_sph_kernel(const std::string& name, Real h, int dimension) {
  std::optional<SphKernel> kernel;
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    ((name == std::variant_alternative_t<I, SphKernel>::name ? (kernel.emplace(std::variant_alternative_t<I, SphKernel>(h, dimension)), 0) : 0), ...);
  }(std::make_index_sequence<std::variant_size_v<SphKernel>>{});
  if (!kernel) throw std::invalid_argument("unknown SPH kernel \"" + name + "\"");
  return *kernel;
}

}  // namespace ringflow::kernels
