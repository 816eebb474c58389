#include "sim/validation.hpp"

#include <cmath>


namespace ringflow {

std::vector<ReferenceSeries> read_references(const ProbeSet& probes) {
  std::vector<ReferenceSeries> out(probes.surge_fronts.size());
  for (std::size_t k = 0; k < probes.surge_fronts.size(); ++k)
    if (!probes.surge_fronts[k].reference.empty()) out[k] = read_reference_csv(probes.surge_fronts[k].reference);
  return out;
}

std::optional<Json> validation_block(const Simulation& sim, const std::vector<ReferenceSeries>& references) {
  Json validation = Json::object();
  bool any = false;
  const Scene& scene = sim.scene();
  const BuiltScene& built = sim.built();
  const ProbeSet& probes = sim.probe_set();
  const ProbeRecorder& recorder = sim.probes();
  const Vec3& g = scene.fluid.gravity;
  const Real g_norm = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
  for (std::size_t k = 0; k < probes.surge_fronts.size(); ++k) {
    const auto& probe = probes.surge_fronts[k];
    const ReferenceSeries& reference = references[k];
    if (reference.x.empty()) continue;
    const std::string prefix = k == 0 ? "" : probe.column + ":";
    // Each front definition (model/probes.hpp) under its own keys: martin_moyce_* for the leading
    // particle, martin_moyce_third_* for the third-farthest.
    auto compare = [&](const std::string& column, const std::string& keys) {
      const std::vector<Real>& front = recorder.history(column);
      const auto raw = compare_surge_front(reference, recorder.times(), front, probe.column_width, g_norm, kMartinMoyceZMax, 0.0);
      const auto shifted = compare_surge_front(reference, recorder.times(), front, probe.column_width, g_norm,
                                               kMartinMoyceZMax, kMartinMoyceTimeShift);
      validation.set(prefix + keys + "_rms", raw.rms)
          .set(prefix + keys + "_max", raw.max)
          .set(prefix + keys + "_points", static_cast<unsigned long>(raw.points))
          .set(prefix + keys + "_rms_shift_0.175", shifted.rms)
          .set(prefix + keys + "_max_shift_0.175", shifted.max);
    };
    compare(probe.column, "martin_moyce");
    compare(probe.column_third, "martin_moyce_third");
    any = true;
  }
  // Pressure probes: noise (and the error of the mean against hydrostatics), normalised by rho g H.
  const Real column_height = built.fluid_max[1] - built.fluid_min[1];
  const Real rho_g_h = scene.fluid.density * g_norm * column_height;
  for (const auto& probe : probes.pressures) {
    const Real expected = probe.hydrostatic ? scene.fluid.density * g_norm * (built.fluid_max[1] - probe.position[1]) : 0.0;
    const auto st = pressure_statistics(recorder.times(), recorder.history(probe.column), probe.settle_time,
                                        probe.noise_window, rho_g_h, expected);
    if (st.samples == 0) continue;
    Json block = Json::object();
    block.set("mean_pa", st.mean).set("noise", st.noise).set("samples", static_cast<unsigned long>(st.samples));
    if (probe.hydrostatic) block.set("expected_pa", expected).set("mean_error", st.mean_error);
    validation.set(probe.column, block);
    any = true;
  }
  // Resting columns: the pressure of every particle against hydrostatics (model/probes.hpp).
  for (const auto& probe : probes.resting_columns) {
    const auto st = probe.statistics();
    Json block = Json::object();
    block.set("fluctuation", st.fluctuation)
        .set("mean_error", st.mean_error)
        .set("energy_ratio", st.energy_ratio)
        .set("drift", st.drift)
        .set("samples", static_cast<unsigned long>(st.samples))
        .set("particles", static_cast<unsigned long>(st.particles))
        .set("interior_surface_flags", st.misfires)
        .set("interior_surface_flags_max", st.most_misfires)
        .set("settle_time", probe.settle_time);
    validation.set("resting_column:" + probe.name, block);
    any = true;
  }
  if (!any) return std::nullopt;
  return validation;
}

}  // namespace ringflow
