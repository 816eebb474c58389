#pragma once
// The scene's named choices as enums, each with its one list of names (the scene file's words):
// the solver options and length units here, shapes in model/shapes.hpp, motions in
// model/motions.hpp, probes in model/probes.hpp. Parsing, the resolved-scene writer and the
// generated key tables of docs/scene-format.md read these lists; sim/solver_settings.cpp maps
// the solver options onto the solvers' own types.
#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace ringflow {

enum class Method { Mps, Sph };
enum class PreconditionerChoice { Jacobi, IncompleteCholesky, TwoLevel };
enum class DiffusionTermChoice { Fourtakas, Molteni, Antuono };
enum class IntegratorChoice { Symplectic, Verlet };
enum class GradientChoice { Minimum, Corrected, CorrectedMinimum };
enum class SurfacePressureChoice { Zero, Extrapolated };
enum class WallVelocityChoice { Body, NoSlip };
enum class SphBoundaryChoice { Dynamic, Adami };
enum class LengthUnit { Metre, Centimetre, Millimetre, Inch };

template <class E>
struct ChoiceNames;  // static constexpr std::array<std::pair<E, const char*>, N> names

template <>
struct ChoiceNames<Method> {
  static constexpr std::array names{std::pair{Method::Mps, "mps"}, std::pair{Method::Sph, "sph"}};
};
template <>
struct ChoiceNames<PreconditionerChoice> {
  static constexpr std::array names{std::pair{PreconditionerChoice::Jacobi, "jacobi"},
                                    std::pair{PreconditionerChoice::IncompleteCholesky, "incomplete-cholesky"},
                                    std::pair{PreconditionerChoice::TwoLevel, "two-level"}};
};
template <>
struct ChoiceNames<DiffusionTermChoice> {
  static constexpr std::array names{std::pair{DiffusionTermChoice::Fourtakas, "fourtakas"},
                                    std::pair{DiffusionTermChoice::Molteni, "molteni"},
                                    std::pair{DiffusionTermChoice::Antuono, "antuono"}};
};
template <>
struct ChoiceNames<IntegratorChoice> {
  static constexpr std::array names{std::pair{IntegratorChoice::Symplectic, "symplectic"},
                                    std::pair{IntegratorChoice::Verlet, "verlet"}};
};

template <>
struct ChoiceNames<GradientChoice> {
  static constexpr std::array names{std::pair{GradientChoice::Minimum, "minimum"},
                                    std::pair{GradientChoice::Corrected, "corrected"},
                                    std::pair{GradientChoice::CorrectedMinimum, "corrected-minimum"}};
};

template <>
struct ChoiceNames<SurfacePressureChoice> {
  static constexpr std::array names{std::pair{SurfacePressureChoice::Zero, "zero"},
                                    std::pair{SurfacePressureChoice::Extrapolated, "extrapolated"}};
};

template <>
struct ChoiceNames<WallVelocityChoice> {
  static constexpr std::array names{std::pair{WallVelocityChoice::Body, "body"},
                                    std::pair{WallVelocityChoice::NoSlip, "no-slip"}};
};

template <>
struct ChoiceNames<SphBoundaryChoice> {
  static constexpr std::array names{std::pair{SphBoundaryChoice::Dynamic, "dynamic"},
                                    std::pair{SphBoundaryChoice::Adami, "adami"}};
};

template <>
struct ChoiceNames<LengthUnit> {
  static constexpr std::array names{std::pair{LengthUnit::Metre, "m"}, std::pair{LengthUnit::Centimetre, "cm"},
                                    std::pair{LengthUnit::Millimetre, "mm"}, std::pair{LengthUnit::Inch, "in"}};
};

// Metres per unit.
constexpr double metres_per(LengthUnit u) {
  switch (u) {
    case LengthUnit::Metre: return 1.0;
    case LengthUnit::Centimetre: return 0.01;
    case LengthUnit::Millimetre: return 0.001;
    case LengthUnit::Inch: return 0.0254;
  }
  return 1.0;
}

template <class E>
constexpr std::string_view name_of(E value) {
  for (const auto& [v, n] : ChoiceNames<E>::names)
    if (v == value) return n;
  return "?";
}

template <class E>
std::optional<E> choice_from_name(std::string_view name) {
  for (const auto& [v, n] : ChoiceNames<E>::names)
    if (name == n) return v;
  return std::nullopt;
}

template <class E>
std::vector<std::string> choice_names() {
  std::vector<std::string> out;
  for (const auto& [v, n] : ChoiceNames<E>::names) out.emplace_back(n);
  return out;
}

}  // namespace ringflow
