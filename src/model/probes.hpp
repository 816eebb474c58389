#pragma once
// The probes a scene declares (docs/scene-format.md: probes): the types with their names and the spec.
// Their keys are in model/probes.cpp, their evaluation in sim/probes.cpp.
#include <optional>
#include <string>

#include "core/types.hpp"
#include "model/choices.hpp"

namespace ringflow {

enum class ProbeType { SurgeFront, Pressure, BodyLoad };
template <>
struct ChoiceNames<ProbeType> {
  static constexpr std::array names{std::pair{ProbeType::SurgeFront, "surge_front"}, std::pair{ProbeType::Pressure, "pressure"},
                                    std::pair{ProbeType::BodyLoad, "body_load"}};
};

struct ProbeSpec {
  ProbeType type = ProbeType::SurgeFront;
  std::string body;  // body_load: the body's name
  std::string name;
  // surge_front
  std::optional<Real> wall;       // x of the face the column stands against
  int direction = 1;
  std::optional<Real> floor;      // y of the floor
  std::optional<Real> column_width;  // L of Martin & Moyce; default: the fluid's extent along x
  std::string reference;          // CSV (T, Z) to validate against, resolved to an absolute path
  // pressure
  Vec3 position{};
  std::optional<Real> radius;     // [m]; default r_e of the number density
  bool hydrostatic = false;       // expected = "hydrostatic": compare the mean with rho g (H - y)
  std::optional<Real> settle_time;  // statistics from this time on [s]; default end_time / 2
  Real noise_window = 0.05;       // width of the moving average the noise is measured about [s]
};

}  // namespace ringflow
