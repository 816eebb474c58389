#pragma once
// The solvers' settings from a scene: the only place where the scene's choices become the
// numerical core's types (mps/ and sph/ never see the scene file).
#include "model/scene.hpp"
#include "mps/mps_solver.hpp"
#include "sph/sph_solver.hpp"

namespace ringflow {

mps::MpsSettings mps_settings(const Scene& scene);
// expected_max_speed picks c0 = 10 x it when sph.sound_speed = 0; throws InputError when both are 0.
sph::SphSettings sph_settings(const Scene& scene, Real expected_max_speed);

}  // namespace ringflow
