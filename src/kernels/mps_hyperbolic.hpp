#pragma once
// Non-singular "hyperbolic-shaped" weight of Yang, Peng & Liu (2014), with q = 2r/r_e:
// w = q^3 - 6q + 6 for q < 1, (2 - q)^3 for 1 <= q < 2, 0 beyond; w(0) = 6.
#include <string_view>

#include "core/types.hpp"

namespace ringflow::kernels {

struct HyperbolicWeight {
  static constexpr std::string_view name = "hyperbolic";
  static constexpr std::string_view description = "q^3 - 6q + 6 | (2 - q)^3, q = 2r/r_e (non-singular)";
  Real r_min = 0.0;  // unused: finite at r = 0

  // Both branches evaluated and one selected: the operators' pair loops meet q < 1 and q >= 1 in
  // no order a predictor could learn, and a multiply by 2 / r_e (hoisted out of those loops)
  // replaces a division per pair.
  Real operator()(Real r, Real re) const {
    const Real q = r * (2.0 / re);
    const Real s = 2.0 - q;
    const Real inner = q * q * q - 6.0 * q + 6.0, outer = s * s * s;
    return r >= re ? 0.0 : (q < 1.0 ? inner : outer);
  }
};

}  // namespace ringflow::kernels
