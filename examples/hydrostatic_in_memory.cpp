// A scene built in code (no TOML file), run in memory, a probe read back: a water column at rest
// in a tank, its bottom pressure against rho g (H - y). Builds against the installed package:
//   cmake --install build --prefix /tmp/ringflow && cmake -S examples -B /tmp/example \
//     -DCMAKE_PREFIX_PATH=/tmp/ringflow && cmake --build /tmp/example && /tmp/example/hydrostatic_in_memory
#include <cmath>
#include <cstdio>

#include "model/scene.hpp"
#include "sim/simulation.hpp"

int main() {
  using namespace ringflow;
  Scene scene;
  scene.file = "(in code)";  // names the scene in messages
  scene.simulation.name = "hydrostatic_in_memory";
  scene.simulation.method = Method::Mps;
  scene.simulation.dimension = 2;
  scene.simulation.spacing = 0.02;  // l0 [m]
  scene.simulation.end_time = 0.6;  // [s]
  scene.mps.source = mps::StandardSource{0.2};  // Eq. (10) x 0.2
  FluidRegion water;
  water.min = {0.0, 0.0, 0.0};
  water.max = {0.2, 0.4, 0.0};
  scene.fluid_regions.push_back(water);
  WallSpec tank;
  tank.shape = ShapeKind::Tank;
  tank.min = {0.0, 0.0, 0.0};
  tank.max = {0.2, 0.6, 0.0};
  scene.walls.push_back(tank);
  ProbeSpec bottom;
  bottom.type = ProbeType::Pressure;
  bottom.name = "bottom";
  bottom.position = {0.1, 0.05, 0.0};
  bottom.hydrostatic = true;
  scene.probes.push_back(bottom);

  Simulation sim(scene);  // a dam break needs no modules (no meshes, no bodies)
  const RunResult& result = sim.run();
  const auto& times = sim.probes().times();
  const auto& pressure = sim.probes().history("pressure:bottom");
  double mean = 0.0;
  int samples = 0;
  for (std::size_t k = 0; k < times.size(); ++k)
    if (times[k] >= 0.3) {
      mean += pressure[k];
      ++samples;
    }
  mean /= samples;
  const double expected = 1000.0 * 9.8 * (0.4 - 0.05);
  std::printf("%s: %ld steps, %zu fluid particles, status %s\n", scene.simulation.name.c_str(), result.steps, result.fluid,
              result.status.c_str());
  std::printf("bottom pressure over t >= 0.3 s: %.0f Pa (rho g (H - y) = %.0f Pa, %+.1f %%)\n", mean, expected,
              100.0 * (mean - expected) / expected);
  return result.status == "ok" && std::abs(mean - expected) < 0.1 * expected ? 0 : 1;
}
