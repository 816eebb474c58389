// The structure-of-arrays particle store: every column moves together.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "core/particles.hpp"

using namespace ringflow;

namespace {
ParticleSet sample(std::size_t n) {
  ParticleSet ps;
  for (std::size_t i = 0; i < n; ++i) {
    ps.add({0.1 * i, 0.2 * i, 0.3 * i}, static_cast<ParticleKind>(i % 3), static_cast<std::int32_t>(i % 4) - 1);
    ps.vx.back() = 1.0 * i;
    ps.vy.back() = 2.0 * i;
    ps.vz.back() = 3.0 * i;
    ps.p.back() = 10.0 * i;
    ps.n.back() = 5.0 + i;
    ps.n_prev.back() = 6.0 + i;
    ps.n_prev2.back() = 7.0 + i;
    ps.free_surface.back() = i % 2;
  }
  return ps;
}

// Every column of particle k agrees with the values sample() gave the particle with its id.
void expect_consistent(const ParticleSet& ps) {
  for (std::size_t k = 0; k < ps.size(); ++k) {
    const double i = ps.id[k];
    EXPECT_DOUBLE_EQ(ps.x[k], 0.1 * i);
    EXPECT_DOUBLE_EQ(ps.y[k], 0.2 * i);
    EXPECT_DOUBLE_EQ(ps.z[k], 0.3 * i);
    EXPECT_DOUBLE_EQ(ps.vx[k], 1.0 * i);
    EXPECT_DOUBLE_EQ(ps.vy[k], 2.0 * i);
    EXPECT_DOUBLE_EQ(ps.vz[k], 3.0 * i);
    EXPECT_DOUBLE_EQ(ps.p[k], 10.0 * i);
    EXPECT_DOUBLE_EQ(ps.n[k], 5.0 + i);
    EXPECT_DOUBLE_EQ(ps.n_prev[k], 6.0 + i);
    EXPECT_DOUBLE_EQ(ps.n_prev2[k], 7.0 + i);
    EXPECT_EQ(ps.kind[k], ps.id[k] % 3);
    EXPECT_EQ(ps.body[k], static_cast<std::int32_t>(ps.id[k] % 4) - 1);
    EXPECT_EQ(ps.free_surface[k], ps.id[k] % 2);
  }
}
}  // namespace

TEST(Particles, IdsAreStableAndCountsByKind) {
  const auto ps = sample(30);
  for (std::size_t i = 0; i < ps.size(); ++i) EXPECT_EQ(ps.id[i], i);
  EXPECT_EQ(ps.count(ParticleKind::Fluid), 10u);
  EXPECT_EQ(ps.count(ParticleKind::Wall), 10u);
  EXPECT_EQ(ps.count(ParticleKind::Dummy), 10u);
}

TEST(Particles, PermuteMovesEveryColumnTogether) {
  auto ps = sample(1000);
  std::vector<std::uint32_t> order(ps.size());
  std::iota(order.begin(), order.end(), 0u);
  std::shuffle(order.begin(), order.end(), std::mt19937(7));
  ps.permute(order);
  for (std::size_t k = 0; k < ps.size(); ++k) EXPECT_EQ(ps.id[k], order[k]);
  expect_consistent(ps);
}

TEST(Particles, RemoveAndAssignKeepTheColumnsAligned) {
  auto ps = sample(100);
  std::vector<std::uint8_t> flag(ps.size(), 0);
  for (std::size_t i = 0; i < ps.size(); i += 7) flag[i] = 1;
  const std::size_t removed = ps.remove_flagged(flag);
  EXPECT_EQ(removed, 15u);
  EXPECT_EQ(ps.size(), 85u);
  for (auto id : ps.id) EXPECT_NE(id % 7, 0u);
  expect_consistent(ps);
  ParticleSet copy;
  copy.assign_state(ps);
  EXPECT_EQ(copy.size(), ps.size());
  expect_consistent(copy);
  copy.add({0, 0, 0}, ParticleKind::Fluid);
  EXPECT_EQ(copy.id.back(), 100u);  // new ids continue after the copied ones
}
