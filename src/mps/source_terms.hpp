#pragma once
// Source terms of the pressure Poisson equation, one small value type each: the right-hand side
// of particle i's row (times -1, like the matrix), from its number density n* after the explicit
// step and its history, with its scene name and its keys. A new source is one type here and one
// entry in SourceTerm: the scene's `[mps] source` choices, its keys, the resolved scene and the
// key table of docs/scene-format.md follow from them (model/keys.cpp), and the assembly loop is
// compiled once per source (std::visit outside the loop, as the weights).
#include <array>
#include <sstream>
#include <string>
#include <string_view>
#include <variant>

#include "core/types.hpp"

namespace ringflow::mps {

// A parameter of a source in the scene's [mps] table: its key, the member it sets, the valid
// interval (lo, hi; closed or open at each end) and its meaning for the docs.
template <class S>
struct SourceParameter {
  std::string_view key;
  Real S::*member;
  Real lo, hi;
  bool lo_closed, hi_closed;
  std::string_view meaning;
};

// Eq. (10), Koshizuka & Oka 1996: (n* - n0) / (n0 dt^2), optionally scaled by a relaxation
// factor in (0, 1] (1 = as printed).
struct StandardSource {
  Real relaxation = 1.0;
  static constexpr std::string_view name = "standard";
  static constexpr bool needs_history = false;
  static constexpr std::array<SourceParameter<StandardSource>, 1> parameters() {
    return {{{"source_relaxation", &StandardSource::relaxation, 0.0, 1.0, false, true,
              "*ringflow extension*: factor c on the standard source; 1 = Eq. 10 as printed, 0.2 in the "
              "Koshizuka lab's codes and in `cases/dam_break_2d.toml` (see theory.md, \"Stability\")"}}};
  }
  std::string describe() const {
    std::ostringstream os;
    os << "standard source (Eq. 10";
    if (relaxation != 1.0) os << " x " << relaxation;
    os << ")";
    return os.str();
  }
  // scale = relaxation / dt^2, computed once per assembly (the last step's length plays no part).
  Real scale(Real dt, Real /*dt_last*/) const { return relaxation / (dt * dt); }
  Real rhs(Real n_star, Real /*n_k*/, Real /*n_k1*/, Real n0, Real scale) const { return (n_star - n0) / n0 * scale; }
};

// Eq. (11), Kondo & Koshizuka 2011: the second difference of n over the last two steps plus
// beta times the first difference and gamma times the deviation from n0, over n0 dt^2, in its
// variable-step form (docs/theory.md): the history difference n^k - n^(k-1) is a rate over the
// last step's length, so it enters scaled by r = dt / dt_last. With a constant step (r = 1) this
// is Eq. 11 as printed; without r, a step cut by the CFL rule to a quarter multiplies the history
// term by 16 and the pressure jumps (measured on the 2D pump slice, docs/pump.md).
struct KondoKoshizukaSource {
  Real beta = 0.5, gamma = 0.05;
  static constexpr std::string_view name = "kondo-koshizuka";
  static constexpr bool needs_history = true;
  static constexpr std::array<SourceParameter<KondoKoshizukaSource>, 2> parameters() {
    return {{{"source_beta", &KondoKoshizukaSource::beta, 0.0, 1e300, true, true, "β of Eq. 11"},
             {"source_gamma", &KondoKoshizukaSource::gamma, 0.0, 1e300, true, true, "γ of Eq. 11"}}};
  }
  std::string describe() const {
    std::ostringstream os;
    os << "Kondo-Koshizuka source (Eq. 11, beta = " << beta << ", gamma = " << gamma << ")";
    return os.str();
  }
  struct Scale {
    Real inv_dt2;  // 1 / dt^2
    Real ratio;    // r = dt / dt_last
  };
  Scale scale(Real dt, Real dt_last) const { return {1.0 / (dt * dt), dt_last > 0.0 ? dt / dt_last : 1.0}; }
  // [(n* - n^k) - (1 - beta) r (n^k - n^(k-1)) + gamma (n^k - n0)] / (n0 dt^2); for r = 1 the
  // printed (n* - 2 n^k + n^(k-1)) + beta (n^k - n^(k-1)) + gamma (n^k - n0).
  Real rhs(Real n_star, Real n_k, Real n_k1, Real n0, const Scale& sc) const {
    return ((n_star - n_k) - (1.0 - beta) * sc.ratio * (n_k - n_k1) + gamma * (n_k - n0)) * sc.inv_dt2 / n0;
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
