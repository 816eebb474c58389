#include "core/bodies.hpp"

namespace ringflow {

namespace {
BodyModules& installed() {
  static BodyModules modules;
  return modules;
}
}  // namespace

void set_body_modules(BodyModules modules) { installed() = std::move(modules); }
const BodyModules& body_modules() { return installed(); }

}  // namespace ringflow
