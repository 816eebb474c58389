#pragma once
// Weight w = r_e/r + r/r_e - 2 for r < r_e (singular like Eq. 7, but with a zero slope at r_e;
// clamped at r_min).
#include <algorithm>
#include <string_view>

#include "core/types.hpp"

namespace ringflow::kernels {

struct KondoWeight {
  static constexpr std::string_view name = "kondo";
  static constexpr std::string_view description = "r_e/r + r/r_e - 2 (singular, clamped at 0.01 l0)";
  Real r_min = 0.0;

  Real operator()(Real r, Real re) const {
    if (r >= re) return 0.0;
    const Real rc = std::max(r, r_min);
    return re / rc + rc / re - 2.0;
  }
};

}  // namespace ringflow::kernels
