#include "kernels/registry.hpp"

#include <array>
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

// One entry per alternative of MpsWeight, in its order: the variant is the list.
template <std::size_t... I>
constexpr std::array<Entry, sizeof...(I)> entries(std::index_sequence<I...>) {
  return {Entry{std::variant_alternative_t<I, MpsWeight>::name, &make_kernel<std::variant_alternative_t<I, MpsWeight>>}...};
}
constexpr auto kEntries = entries(std::make_index_sequence<std::variant_size_v<MpsWeight>>{});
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
