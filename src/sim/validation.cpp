#include "sim/validation.hpp"

#include "sim/solver_settings.hpp"

#include <cmath>
#include <numbers>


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
      // No point of the table within the simulated time: no comparison (null), never an RMS of 0.
      auto value = [](const auto& c, Real v) { return c.points > 0 ? Json(v) : Json(nullptr); };
      validation.set(prefix + keys + "_rms", value(raw, raw.rms))
          .set(prefix + keys + "_max", value(raw, raw.max))
          .set(prefix + keys + "_points", static_cast<unsigned long>(raw.points))
          .set(prefix + keys + "_rms_shift_0.175", value(shifted, shifted.rms))
          .set(prefix + keys + "_max_shift_0.175", value(shifted, shifted.max));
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
  // Water rings: the ring's measures averaged from average_from on (model/probes.hpp, docs/pump.md).
  for (const auto& probe : probes.water_rings) {
    const auto st = probe.summary();
    Json block = Json::object();
    auto series = [](const std::vector<Real>& v) {
      Json a = Json::array();
      for (const Real x : v) a.push(std::isfinite(x) ? Json(x) : Json(nullptr));
      return a;
    };
    block.set("formed_time", st.formed_time >= 0.0 ? Json(st.formed_time) : Json(nullptr))
        .set("formed_fraction", probe.formed_fraction)
        .set("average_from", probe.average_from)
        .set("samples", static_cast<unsigned long>(st.samples))
        .set("water_volume", st.water)
        .set("ring_fraction", st.ring_fraction)
        .set("uniform_inner_radius", st.uniform_radius)
        .set("inner_radius", st.inner_radius)
        .set("uniform_thickness", probe.casing_radius - st.uniform_radius)
        .set("offset", st.offset)
        .set("offset_angle_deg", st.offset_angle);
    if (probe.has_impeller) {
      // The power number with the tip diameter D and n in rev/s: P / (rho n^3 D^5) in 3D, P' / (rho n^3 D^4)
      // in 2D (P' per metre of depth); the Reynolds number n D^2 / nu_eff with the method's viscosity.
      const Real D = 2.0 * probe.pump.impeller_radius;
      const Real n_rev = std::abs(sim.coupling().states()[probe.body_index].angular_velocity[2]) / (2.0 * std::numbers::pi);
      const int d = scene.simulation.dimension;
      Real nu = scene.fluid.kinematic_viscosity;
      std::string nu_from = "the fluid's kinematic viscosity (MPS has no artificial viscosity)";
      if (scene.simulation.method == Method::Sph) {
        // h and c0 as the run used them (its default c0 included).
        const sph::SphSettings sph = sph_settings(scene, built.expected_max_speed);
        nu += sph.alpha * sph.h * sph.sound_speed / (d == 3 ? 10.0 : 8.0);
        nu_from = d == 3 ? "nu + alpha h c0 / 10 (SPH artificial viscosity)" : "nu + alpha h c0 / 8 (SPH artificial viscosity)";
      }
      const Real power_number = n_rev > 0.0 ? st.power / (scene.fluid.density * n_rev * n_rev * n_rev * std::pow(D, d == 3 ? 5 : 4)) : 0.0;
      block.set("torque", st.torque)
          .set("power", st.power)
          .set("power_number", power_number)
          .set("tip_diameter", D)
          .set("rev_per_s", n_rev)
          .set("effective_viscosity", nu)
          .set("effective_viscosity_from", nu_from)
          .set("reynolds", nu > 0.0 ? n_rev * D * D / nu : 0.0)
          .set("cell_free_volume", probe.cell_free)
          .set("cell_volume_min", st.cell_min)
          .set("cell_volume_min_angle_deg", st.cell_min_angle)
          .set("cell_volume_max", st.cell_max)
          .set("cell_volume_max_angle_deg", st.cell_max_angle);
      // A centred impeller (2D): the inner radius of the ring turning with it as a solid body.
      const Vec3& axis_at = scene.bodies[probe.body_index].motion.center;
      if (d == 2 && std::hypot(axis_at[0] - probe.center[0], axis_at[1] - probe.center[1]) < 1e-9) {
        PumpParams q = probe.pump;
        q.casing_radius = probe.casing_radius;
        block.set("solid_body_inner_radius", solid_body_inner_radius(q, st.water));
      }
    }
    block.set("bin_angle_deg", series(st.bin_angle)).set("inner_radius_by_angle", series(st.inner_radius_by_angle));
    if (probe.has_impeller)
      block.set("tip_immersion_by_angle", series(st.tip_immersion_by_angle))
          .set("cell_volume_by_angle", series(st.cell_volume_by_angle));
    validation.set("water_ring:" + probe.name, block);
    any = true;
  }
  if (!any) return std::nullopt;
  // A run that ended early (unstable, interrupted) is compared over the time it simulated only.
  const RunResult& result = sim.result();
  if (result.status != "ok")
    validation.set("partial", "the run ended (" + result.status + ") at t = " + std::to_string(result.time) + " of " +
                                  std::to_string(scene.simulation.end_time) + " s: these figures cover that time only");
  return validation;
}

}  // namespace ringflow
