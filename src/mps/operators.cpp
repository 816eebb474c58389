#include "mps/operators.hpp"

#include <variant>

namespace ringflow::mps {

namespace {
constexpr auto every = [](std::size_t) { return true; };
}

void number_density_all(const ParticleSet& ps, const NeighborList& nl, const kernels::MpsWeight& w, Real re,
                        Real* out) {
  std::visit([&](const auto& k) { number_density(ps, nl, k, re, out, every); }, w);
}

void gradient_all(const ParticleSet& ps, const NeighborList& nl, const kernels::MpsWeight& w, Real re, Real n0,
                  int dimension, const Real* phi, GradientForm form, Real* gx, Real* gy, Real* gz) {
  std::visit([&](const auto& k) { gradient(ps, nl, k, re, n0, dimension, phi, form, gx, gy, gz, every, every); },
             w);
}

void laplacian_all(const ParticleSet& ps, const NeighborList& nl, const kernels::MpsWeight& w, Real re, Real n0,
                   Real lambda, int dimension, const Real* phi, Real* out) {
  std::visit([&](const auto& k) { laplacian(ps, nl, k, re, n0, lambda, dimension, phi, out, every, every); }, w);
}

}  // namespace ringflow::mps
