#pragma once
// Registry of MPS weight functions. Adding a kernel: one header like mps_standard.hpp (a struct
// with `name`, `description`, `r_min` and `Real operator()(Real r, Real re) const`) and one entry
// in the MpsWeight variant below; the names, the scene's choices and the docs follow from it. Hot loops are instantiated per
// kernel through std::visit, so a kernel costs no virtual call inside a neighbour loop.
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "kernels/mps_cubic.hpp"
#include "kernels/mps_hyperbolic.hpp"
#include "kernels/mps_kondo.hpp"
#include "kernels/mps_log.hpp"
#include "kernels/mps_standard.hpp"

namespace ringflow::kernels {

using MpsWeight = std::variant<StandardWeight, LogWeight, HyperbolicWeight, CubicWeight, KondoWeight>;

// Throws std::invalid_argument naming the known kernels when `name` is unknown.
MpsWeight make_mps_weight(std::string_view name, Real r_min);
std::vector<std::string> mps_weight_names();
std::string_view name_of(const MpsWeight& w);
std::string_view description_of(const MpsWeight& w);

inline Real evaluate(const MpsWeight& w, Real r, Real re) {
  return std::visit([&](const auto& k) { return k(r, re); }, w);
}

}  // namespace ringflow::kernels
