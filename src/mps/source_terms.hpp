#pragma once
// Source terms of the pressure Poisson equation, one small value type each: the right-hand side
// of particle i's row (times -1, like the matrix), from its number density n* after the explicit
// step and its history. A new source is one type here and one entry in SourceTerm; the
// assembly loop is compiled once per source (std::visit outside the loop, as the weights).
#include <sstream>
#include <string>
#include <variant>

#include "core/types.hpp"

namespace ringflow::mps {

// Eq. (10), Koshizuka & Oka 1996: (n* - n0) / (n0 dt^2), optionally scaled by a relaxation
// factor in (0, 1] (1 = as printed).
struct StandardSource {
  Real relaxation = 1.0;
  static constexpr bool needs_history = false;
  std::string describe() const {
    std::ostringstream os;
    os << "standard source (Eq. 10";
    if (relaxation != 1.0) os << " x " << relaxation;
    os << ")";
    return os.str();
  }
  // scale = relaxation / dt^2, computed once per assembly.
  Real scale(Real dt) const { return relaxation / (dt * dt); }
  Real rhs(Real n_star, Real /*n_k*/, Real /*n_k1*/, Real n0, Real scale) const { return (n_star - n0) / n0 * scale; }
};

// Eq. (11), Kondo & Koshizuka 2011: the second difference of n over the last two steps plus
// beta times the first difference and gamma times the deviation from n0, over n0 dt^2. Every
// term uses the current dt: the second difference assumes a constant step (docs/theory.md).
struct KondoKoshizukaSource {
  Real beta = 0.5, gamma = 0.05;
  static constexpr bool needs_history = true;
  std::string describe() const {
    std::ostringstream os;
    os << "Kondo-Koshizuka source (Eq. 11, beta = " << beta << ", gamma = " << gamma << ")";
    return os.str();
  }
  Real scale(Real dt) const { return dt; }
  Real rhs(Real n_star, Real n_k, Real n_k1, Real n0, Real dt) const {
    return ((n_star - 2.0 * n_k + n_k1) + beta * (n_k - n_k1) + gamma * (n_k - n0)) / (n0 * dt * dt);
  }
};

using SourceTerm = std::variant<StandardSource, KondoKoshizukaSource>;

inline bool needs_history(const SourceTerm& s) {
  return std::visit([](const auto& t) { return t.needs_history; }, s);
}
inline std::string describe(const SourceTerm& s) {
  return std::visit([](const auto& t) { return t.describe(); }, s);
}

}  // namespace ringflow::mps
