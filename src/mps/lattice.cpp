#include "mps/lattice.hpp"

#include <cmath>
#include <stdexcept>

namespace ringflow::mps {

LatticeConstants lattice_constants(const kernels::MpsWeight& w, int dimension, Real spacing, Real re) {
  if (!(spacing > 0.0) || !(re > 0.0)) throw std::invalid_argument("lattice_constants: spacing and radius must be positive");
  const int reach = static_cast<int>(std::ceil(re / spacing)) + 1;
  const int reach_z = dimension == 3 ? reach : 0;
  Real sum_w = 0.0, sum_r2w = 0.0;
  for (int k = -reach_z; k <= reach_z; ++k)
    for (int j = -reach; j <= reach; ++j)
      for (int i = -reach; i <= reach; ++i) {
        if (i == 0 && j == 0 && k == 0) continue;
        const Real r2 = spacing * spacing * static_cast<Real>(i * i + j * j + k * k);
        const Real r = std::sqrt(r2);
        if (r >= re) continue;
        const Real wij = kernels::evaluate(w, r, re);
        sum_w += wij;
        sum_r2w += r2 * wij;
      }
  if (!(sum_w > 0.0)) throw std::invalid_argument("lattice_constants: radius holds no lattice neighbour");
  return {re, sum_w, sum_r2w / sum_w};
}

}  // namespace ringflow::mps
