#include "kernels/registry.hpp"

#include <functional>
#include <stdexcept>
#include <utility>

namespace ringflow::kernels {

namespace {
struct Entry {
  std::string_view name;
  MpsWeight (*make)(Real r_min);
};

template <class K>
MpsWeight make_kernel(Real r_min) {
  K k;
  k.r_min = r_min;
  return k;
}

constexpr Entry kEntries[] = {
    {StandardWeight::name, &make_kernel<StandardWeight>},
    {LogWeight::name, &make_kernel<LogWeight>},
    {HyperbolicWeight::name, &make_kernel<HyperbolicWeight>},
    {CubicWeight::name, &make_kernel<CubicWeight>},
    {KondoWeight::name, &make_kernel<KondoWeight>},
};
}  // namespace

MpsWeight make_mps_weight(std::string_view name, Real r_min) {
  for (const auto& e : kEntries)
    if (e.name == name) return e.make(r_min);
  std::string known;
  for (const auto& e : kEntries) known += (known.empty() ? "" : ", ") + std::string(e.name);
  throw std::invalid_argument("unknown MPS kernel '" + std::string(name) + "' (known: " + known + ")");
}

std::vector<std::string> mps_weight_names() {
  std::vector<std::string> names;
  for (const auto& e : kEntries) names.emplace_back(e.name);
  return names;
}

std::string_view name_of(const MpsWeight& w) {
  return std::visit([](const auto& k) { return std::decay_t<decltype(k)>::name; }, w);
}

std::string_view description_of(const MpsWeight& w) {
  return std::visit([](const auto& k) { return std::decay_t<decltype(k)>::description; }, w);
}

}  // namespace ringflow::kernels
