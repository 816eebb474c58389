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

  Real operator()(Real r, Real re) const {
    if (r >= re) return 0.0;
    const Real q = 2.0 * r / re;
    if (q < 1.0) return q * q * q - 6.0 * q + 6.0;
    const Real s = 2.0 - q;
    return s * s * s;
  }
};

}  // namespace ringflow::kernels
