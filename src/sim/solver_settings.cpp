#include "sim/solver_settings.hpp"

#include <cmath>

#include "kernels/registry.hpp"
#include "kernels/sph_kernels.hpp"

namespace ringflow {

mps::MpsSettings mps_settings(const Scene& scene) {
  mps::MpsSettings s;
  const auto& m = scene.mps;
  s.dimension = scene.simulation.dimension;
  s.spacing = scene.simulation.spacing;
  s.density = scene.fluid.density;
  s.viscosity = scene.fluid.kinematic_viscosity;
  s.gravity = scene.fluid.gravity;
  s.weight = kernels::make_mps_weight(m.kernel, 0.01 * s.spacing);
  s.density_lattice = mps::lattice_constants(s.weight, s.dimension, s.spacing, m.radius_density * s.spacing);
  s.gradient_lattice = mps::lattice_constants(s.weight, s.dimension, s.spacing, m.radius_gradient * s.spacing);
  s.laplacian_lattice = mps::lattice_constants(s.weight, s.dimension, s.spacing, m.radius_laplacian * s.spacing);
  s.gradient_form.minimum = m.gradient != GradientChoice::Corrected;
  s.gradient_form.corrected = m.gradient != GradientChoice::Minimum;
  s.surface_threshold = m.effective_surface_threshold(s.dimension);
  s.surface_count_threshold = m.surface_count_threshold;
  s.extrapolate_surface_pressure = m.surface_pressure == SurfacePressureChoice::Extrapolated;
  s.wall_velocity = m.wall_velocity == WallVelocityChoice::NoSlip ? mps::WallVelocity::NoSlip : mps::WallVelocity::Body;
  s.collision_distance = m.collision_distance * s.spacing;
  s.wall_collision_distance = m.effective_wall_collision_distance(s.dimension) * s.spacing;
  s.restitution = m.collision_restitution;
  s.clamp_negative_pressure = m.clamp_negative_pressure;
  s.compressibility = m.compressibility;
  s.source = m.source;
  switch (m.preconditioner) {
    case PreconditionerChoice::Jacobi: s.preconditioner = mps::Preconditioner::Jacobi; break;
    case PreconditionerChoice::IncompleteCholesky: s.preconditioner = mps::Preconditioner::IncompleteCholesky; break;
    case PreconditionerChoice::TwoLevel: s.preconditioner = mps::Preconditioner::TwoLevel; break;
  }
  s.solver_tolerance = m.solver_tolerance;
  s.solver_max_iterations = m.solver_max_iterations;
  return s;
}

sph::SphSettings sph_settings(const Scene& scene, Real expected_max_speed) {
  const auto& sp = scene.sph;
  sph::SphSettings s;
  s.dimension = scene.simulation.dimension;
  s.spacing = scene.simulation.spacing;
  s.density = scene.fluid.density;
  s.viscosity = scene.fluid.kinematic_viscosity;
  s.gravity = scene.fluid.gravity;
  s.kernel_name = sp.kernel;
  s.h = sp.smoothing_ratio * s.spacing;
  s.kernel = kernels::make_sph_kernel(sp.kernel, s.h, s.dimension);
  s.support = kernels::sph_support_ratio(sp.kernel) * s.h;
  s.sound_speed = sp.sound_speed > 0.0 ? sp.sound_speed : 10.0 * expected_max_speed;
  if (!(s.sound_speed > 0.0))
    throw InputError(scene.file_label(), "sph.sound_speed",
                     "the expected maximum speed is 0 (no gravity or no fluid height): set sph.sound_speed");
  s.tait_b = s.sound_speed * s.sound_speed * s.density / 7.0;
  s.alpha = sp.artificial_viscosity;
  s.delta = sp.density_diffusion;
  s.diffusion = sp.density_diffusion_term == DiffusionTermChoice::Molteni   ? sph::DiffusionTerm::Molteni
                : sp.density_diffusion_term == DiffusionTermChoice::Antuono ? sph::DiffusionTerm::Antuono
                                                                            : sph::DiffusionTerm::Fourtakas;
  s.integrator = sp.integrator == IntegratorChoice::Verlet ? sph::Integrator::Verlet : sph::Integrator::Symplectic;
  s.wall_velocity = sp.wall_velocity == WallVelocityChoice::NoSlip ? WallVelocity::NoSlip : WallVelocity::Body;
  s.boundary = sp.boundary == SphBoundaryChoice::Adami ? sph::Boundary::Adami : sph::Boundary::Dynamic;
  s.verlet_steps = sp.verlet_steps;
  s.mass = s.density * std::pow(s.spacing, s.dimension);
  s.skin = sp.neighbor_skin * s.support;
  return s;
}

}  // namespace ringflow
