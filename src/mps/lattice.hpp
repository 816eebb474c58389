#pragma once
// n0 and lambda of the ideal initial lattice, one pair per radius (Koshizuka & Oka 1996).
#include "core/types.hpp"
#include "kernels/registry.hpp"

namespace ringflow::mps {

struct LatticeConstants {
  Real re = 0.0;      // radius [m]
  Real n0 = 0.0;      // Eq. (6) at an interior particle of the square/cubic lattice
  Real lambda = 0.0;  // Eq. (9): sum r^2 w / sum w [m^2]
};

LatticeConstants lattice_constants(const kernels::MpsWeight& w, int dimension, Real spacing, Real re);

}  // namespace ringflow::mps
