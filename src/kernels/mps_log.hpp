#pragma once
// Logarithmic MPS weight: w = ln(r_e/r) for r < r_e (only weakly singular; clamped at r_min).
// The exact form of Kakuda et al. (2012) was not available: see docs/theory.md.
#include <algorithm>
#include <cmath>
#include <string_view>

#include "core/types.hpp"

namespace ringflow::kernels {

struct LogWeight {
  static constexpr std::string_view name = "log";
  static constexpr std::string_view description = "ln(r_e/r) (weakly singular, clamped at 0.01 l0)";
  Real r_min = 0.0;

  Real operator()(Real r, Real re) const {
    if (r >= re) return 0.0;
    return std::log(re / std::max(r, r_min));
  }
};

}  // namespace ringflow::kernels
