#pragma once
// Non-singular cubic weight of Shakibaeinia & Jin (2010): w = (1 - r/r_e)^3 for r < r_e; w(0) = 1.
#include <string_view>

#include "core/types.hpp"

namespace ringflow::kernels {

struct CubicWeight {
  static constexpr std::string_view name = "cubic";
  static constexpr std::string_view description = "(1 - r/r_e)^3 (Shakibaeinia & Jin 2010, non-singular)";
  Real r_min = 0.0;  // unused: finite at r = 0

  Real operator()(Real r, Real re) const {
    if (r >= re) return 0.0;
    const Real s = 1.0 - r / re;
    return s * s * s;
  }
};

}  // namespace ringflow::kernels
