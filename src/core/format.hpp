#pragma once
// Vectors in messages and descriptions: "(x, y)" in 2D, "(x, y, z)" in 3D.
#include <sstream>
#include <string>

#include "core/types.hpp"

namespace ringflow {

// `brackets` gives the opening and closing characters; `precision` the significant digits.
inline std::string format_vector(const Vec3& v, int dimension, const char* brackets = "()", int precision = 6) {
  std::ostringstream os;
  os.precision(precision);
  os << brackets[0] << v[0] << ", " << v[1];
  if (dimension == 3) os << ", " << v[2];
  os << brackets[1];
  return os.str();
}

}  // namespace ringflow
