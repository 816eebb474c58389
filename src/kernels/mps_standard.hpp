#pragma once
// Standard MPS weight, Eq. (7), Koshizuka & Oka 1996: w = r_e/r - 1 for r < r_e, else 0.
// Singular at r = 0: r is clamped at r_min (0.01 l0) to avoid a division by zero.
#include <algorithm>
#include <string_view>

#include "core/types.hpp"

namespace ringflow::kernels {

struct StandardWeight {
  static constexpr std::string_view name = "standard";
  static constexpr std::string_view description = "r_e/r - 1 (Eq. 7, singular, clamped at 0.01 l0)";
  Real r_min = 0.0;  // clamp [m]

  Real operator()(Real r, Real re) const {
    if (r >= re) return 0.0;
    return re / std::max(r, r_min) - 1.0;
  }
};

}  // namespace ringflow::kernels
