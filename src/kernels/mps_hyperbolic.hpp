#pragma once
// Non-singular "hyperbolic-shaped" weight of Yang, Peng & Liu (2014), with q = 2r/r_e:
// w = q^3 - 6q + 6 for q < 1, (2 - q)^3 for 1 <= q < 2, 0 beyond; w(0) = 6.
#include <bit>
#include <cstdint>
#include <string_view>

#include "core/types.hpp"

namespace ringflow::kernels {

struct HyperbolicWeight {
  static constexpr std::string_view name = "hyperbolic";
  static constexpr std::string_view description = "q^3 - 6q + 6 | (2 - q)^3, q = 2r/r_e (non-singular)";
  Real r_min = 0.0;  // unused: finite at r = 0

  // Both branches evaluated and one picked by a bit mask: the operators' pair loops meet q < 1
  // and q >= 1 in no order a predictor could learn (a ternary here was compiled to a branch that
  // mispredicted about every other pair), and a multiply by 2 / r_e (hoisted out of those loops)
  // replaces a division per pair. The result is one of the two values (or +0 beyond r_e) to the bit.
  Real operator()(Real r, Real re) const {
    const Real q = r * (2.0 / re);
    const Real s = 2.0 - q;
    const Real inner = q * q * q - 6.0 * q + 6.0, outer = s * s * s;
    const std::uint64_t in_core = -static_cast<std::uint64_t>(q < 1.0);
    const std::uint64_t in_support = -static_cast<std::uint64_t>(r < re);
    const std::uint64_t bits =
        ((std::bit_cast<std::uint64_t>(inner) & in_core) | (std::bit_cast<std::uint64_t>(outer) & ~in_core)) & in_support;
    return std::bit_cast<Real>(bits);
  }
};

}  // namespace ringflow::kernels
