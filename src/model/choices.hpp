#pragma once
// The scene's named choices as enums, each with its one list of names (the scene file's words).
// Parsing, the resolved-scene writer and the generated key tables of docs/scene-format.md all
// read these lists; sim/solver_settings.cpp maps them onto the solvers' own types.
#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace ringflow {

enum class Method { Mps, Sph };
enum class PressureSource { Standard, KondoKoshizuka };
enum class PreconditionerChoice { Jacobi, IncompleteCholesky };
enum class DiffusionTermChoice { Fourtakas, Molteni };
enum class IntegratorChoice { Symplectic, Verlet };
enum class ShapeKind { Tank, Box, Cylinder, Annulus, Mesh };
// A solid gets its wall and dummy layers inside its surface, a container outside (the inside is
// fluid domain).
enum class Role { Solid, Container };
// Round shapes: on the global lattice, or (2D) on concentric rings.
enum class ParticlePlacement { Lattice, Rings };
enum class MotionType { Rotation, Translation, Oscillation, Table, FreeRotation };
enum class ProbeType { SurgeFront, Pressure, BodyLoad };
enum class LengthUnit { Metre, Centimetre, Millimetre, Inch };

template <class E>
struct ChoiceNames;  // static constexpr std::array<std::pair<E, const char*>, N> names

template <>
struct ChoiceNames<Method> {
  static constexpr std::array names{std::pair{Method::Mps, "mps"}, std::pair{Method::Sph, "sph"}};
};
template <>
struct ChoiceNames<PressureSource> {
  static constexpr std::array names{std::pair{PressureSource::Standard, "standard"},
                                    std::pair{PressureSource::KondoKoshizuka, "kondo-koshizuka"}};
};
template <>
struct ChoiceNames<PreconditionerChoice> {
  static constexpr std::array names{std::pair{PreconditionerChoice::Jacobi, "jacobi"},
                                    std::pair{PreconditionerChoice::IncompleteCholesky, "incomplete-cholesky"}};
};
template <>
struct ChoiceNames<DiffusionTermChoice> {
  static constexpr std::array names{std::pair{DiffusionTermChoice::Fourtakas, "fourtakas"},
                                    std::pair{DiffusionTermChoice::Molteni, "molteni"}};
};
template <>
struct ChoiceNames<IntegratorChoice> {
  static constexpr std::array names{std::pair{IntegratorChoice::Symplectic, "symplectic"},
                                    std::pair{IntegratorChoice::Verlet, "verlet"}};
};

template <>
struct ChoiceNames<ShapeKind> {
  static constexpr std::array names{std::pair{ShapeKind::Tank, "tank"}, std::pair{ShapeKind::Box, "box"},
                                    std::pair{ShapeKind::Cylinder, "cylinder"}, std::pair{ShapeKind::Annulus, "annulus"},
                                    std::pair{ShapeKind::Mesh, "mesh"}};
};
template <>
struct ChoiceNames<Role> {
  static constexpr std::array names{std::pair{Role::Solid, "solid"}, std::pair{Role::Container, "container"}};
};
template <>
struct ChoiceNames<ParticlePlacement> {
  static constexpr std::array names{std::pair{ParticlePlacement::Lattice, "lattice"},
                                    std::pair{ParticlePlacement::Rings, "rings"}};
};
template <>
struct ChoiceNames<MotionType> {
  static constexpr std::array names{std::pair{MotionType::Rotation, "rotation"}, std::pair{MotionType::Translation, "translation"},
                                    std::pair{MotionType::Oscillation, "oscillation"}, std::pair{MotionType::Table, "table"},
                                    std::pair{MotionType::FreeRotation, "free_rotation"}};
};
template <>
struct ChoiceNames<ProbeType> {
  static constexpr std::array names{std::pair{ProbeType::SurgeFront, "surge_front"}, std::pair{ProbeType::Pressure, "pressure"},
                                    std::pair{ProbeType::BodyLoad, "body_load"}};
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
