// Neighbour search against brute force: random clouds, lattices, particles on cell faces.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <vector>

#include "neighbor/cell_list.hpp"

using namespace ringflow;

namespace {
struct Cloud {
  std::vector<Real> x, y, z;
  void add(Real a, Real b, Real c) { x.push_back(a); y.push_back(b); z.push_back(c); }
  std::size_t size() const { return x.size(); }
};

std::vector<std::set<std::uint32_t>> brute_force(const Cloud& c, Real radius) {
  std::vector<std::set<std::uint32_t>> out(c.size());
  for (std::size_t i = 0; i < c.size(); ++i)
    for (std::size_t j = 0; j < c.size(); ++j) {
      if (i == j) continue;
      const Real dx = c.x[j] - c.x[i], dy = c.y[j] - c.y[i], dz = c.z[j] - c.z[i];
      if (dx * dx + dy * dy + dz * dz < radius * radius) out[i].insert(static_cast<std::uint32_t>(j));
    }
  return out;
}

void expect_matches_brute_force(const Cloud& c, Real cell, Real radius, int dim) {
  CellList cells;
  cells.build(c.x.data(), c.y.data(), c.z.data(), c.size(), cell, dim);
  NeighborList nl;
  cells.neighbor_list(c.x.data(), c.y.data(), c.z.data(), radius, nl);
  const auto expected = brute_force(c, radius);
  ASSERT_EQ(nl.offsets.size(), c.size() + 1);
  std::size_t total = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    std::set<std::uint32_t> got(nl.indices.begin() + nl.offsets[i], nl.indices.begin() + nl.offsets[i + 1]);
    EXPECT_EQ(got.size(), nl.offsets[i + 1] - nl.offsets[i]) << "duplicate neighbour of " << i;
    EXPECT_EQ(got, expected[i]) << "particle " << i;
    total += expected[i].size();
  }
  EXPECT_EQ(nl.pairs(), total);
  // The counting sort visits every particle once.
  auto sorted = cells.sorted_indices();
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 0; i < sorted.size(); ++i) ASSERT_EQ(sorted[i], i);
}
}  // namespace

TEST(NeighborSearch, RandomCloud2DMatchesBruteForce) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<Real> u(-0.3, 0.7);
  Cloud c;
  for (int i = 0; i < 1500; ++i) c.add(u(rng), u(rng), 0.0);
  expect_matches_brute_force(c, 0.05, 0.05, 2);
  expect_matches_brute_force(c, 0.08, 0.05, 2);  // radius smaller than the cell
}

TEST(NeighborSearch, RandomCloud3DMatchesBruteForce) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<Real> u(0.0, 1.0);
  Cloud c;
  for (int i = 0; i < 2000; ++i) c.add(u(rng), u(rng), 0.5 * u(rng));
  expect_matches_brute_force(c, 0.12, 0.12, 3);
}

TEST(NeighborSearch, LatticeCountsAreExact) {
  // Square lattice, spacing 1, radius 2.1: every interior point has 12 neighbours
  // (4 at 1, 4 at sqrt 2, 4 at 2), a cubic one in 3D 32 (6 + 12 + 8 + 6).
  Cloud c2, c3;
  for (int j = 0; j < 11; ++j)
    for (int i = 0; i < 11; ++i) c2.add(i, j, 0.0);
  for (int k = 0; k < 7; ++k)
    for (int j = 0; j < 7; ++j)
      for (int i = 0; i < 7; ++i) c3.add(i, j, k);
  expect_matches_brute_force(c2, 2.1, 2.1, 2);
  expect_matches_brute_force(c3, 2.1, 2.1, 3);
  CellList cells;
  NeighborList nl;
  cells.build(c2.x.data(), c2.y.data(), c2.z.data(), c2.size(), 2.1, 2);
  cells.neighbor_list(c2.x.data(), c2.y.data(), c2.z.data(), 2.1, nl);
  const std::size_t centre = 5 * 11 + 5;
  EXPECT_EQ(nl.offsets[centre + 1] - nl.offsets[centre], 12u);
  cells.build(c3.x.data(), c3.y.data(), c3.z.data(), c3.size(), 2.1, 3);
  cells.neighbor_list(c3.x.data(), c3.y.data(), c3.z.data(), 2.1, nl);
  const std::size_t centre3 = (3 * 7 + 3) * 7 + 3;
  EXPECT_EQ(nl.offsets[centre3 + 1] - nl.offsets[centre3], 32u);
}

TEST(NeighborSearch, ParticlesExactlyOnCellFaces) {
  // Points on multiples of the cell size sit exactly on cell faces; neighbours at exactly the
  // radius are excluded (strict inequality), those just inside are found.
  Cloud c;
  const Real h = 0.25;
  for (int j = 0; j <= 8; ++j)
    for (int i = 0; i <= 8; ++i) c.add(i * h, j * h, 0.0);
  c.add(0.5 + 0.25 - 1e-12, 0.5, 0.0);
  expect_matches_brute_force(c, h, h, 2);
  expect_matches_brute_force(c, h, h * (1 - 1e-9), 2);
}

TEST(NeighborSearch, QueryMaskLeavesRowsEmpty) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<Real> u(0.0, 1.0);
  Cloud c;
  for (int i = 0; i < 400; ++i) c.add(u(rng), u(rng), 0.0);
  std::vector<std::uint8_t> query(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) query[i] = i % 3 != 0;
  CellList cells;
  cells.build(c.x.data(), c.y.data(), c.z.data(), c.size(), 0.1, 2);
  NeighborList full, masked;
  cells.neighbor_list(c.x.data(), c.y.data(), c.z.data(), 0.1, full);
  cells.neighbor_list(c.x.data(), c.y.data(), c.z.data(), 0.1, query.data(), masked);
  for (std::size_t i = 0; i < c.size(); ++i) {
    const auto n_masked = masked.offsets[i + 1] - masked.offsets[i];
    if (!query[i]) EXPECT_EQ(n_masked, 0u);
    else EXPECT_EQ(n_masked, full.offsets[i + 1] - full.offsets[i]);
  }
}

// The half list of the SPH pair passes: a neighbour j marked `once` appears in row i only when
// j > i, any other neighbour always, in the order of the full list; in 2D and in 3D.
TEST(NeighborSearch, HalfListKeepsEachMarkedPairOnceInTheRowOfItsLowerIndex) {
  for (int dimension : {2, 3}) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<Real> u(0.0, 1.0);
    Cloud c;
    for (int i = 0; i < 600; ++i) c.add(u(rng), u(rng), dimension == 3 ? u(rng) : 0.0);
    std::vector<std::uint8_t> query(c.size()), once(c.size());
    for (std::size_t i = 0; i < c.size(); ++i) {
      once[i] = i % 4 != 0;  // "fluid"
      query[i] = once[i];    // only fluid rows, as SPH asks
    }
    const Real radius = dimension == 3 ? 0.2 : 0.1;
    CellList cells;
    cells.build(c.x.data(), c.y.data(), c.z.data(), c.size(), radius, dimension);
    NeighborList full, half;
    cells.neighbor_list(c.x.data(), c.y.data(), c.z.data(), radius, query.data(), full);
    cells.neighbor_list(c.x.data(), c.y.data(), c.z.data(), radius, query.data(), half, 0.0, once.data());
    std::size_t marked_pairs = 0, listed_marked = 0;
    for (std::size_t i = 0; i < c.size(); ++i) {
      std::vector<std::uint32_t> expected;
      for (std::uint32_t s = full.offsets[i]; s < full.offsets[i + 1]; ++s) {
        const std::uint32_t j = full.indices[s];
        if (j > i || !once[j]) expected.push_back(j);
        if (once[j]) ++marked_pairs;
      }
      const std::vector<std::uint32_t> got(half.indices.begin() + half.offsets[i], half.indices.begin() + half.offsets[i + 1]);
      EXPECT_EQ(got, expected) << "row " << i << ", " << dimension << "D";
      for (std::uint32_t j : got) listed_marked += once[j];
    }
    ASSERT_GT(marked_pairs, 1000u);
    EXPECT_EQ(2 * listed_marked, marked_pairs);  // each marked pair once out of its two directions
  }
  CellList cells;
  Cloud c;
  c.add(0.0, 0.0, 0.0);
  cells.build(c.x.data(), c.y.data(), c.z.data(), c.size(), 0.1, 2);
  NeighborList nl;
  const std::uint8_t mark = 1;
  EXPECT_THROW(cells.neighbor_list(c.x.data(), c.y.data(), c.z.data(), 0.1, &mark, nl, 0.05, &mark), std::invalid_argument);
}

// bin_sources: the searches over the source points alone visit what a full search would keep of
// them, in its order (the no-slip wall's sums are then the same to the bit), and source_near agrees.
TEST(NeighborSearch, SourceSearchVisitsTheSourcePointsAFullSearchFindsInItsOrder) {
  for (int dimension : {2, 3}) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<Real> u(0.0, 1.0);
    Cloud c;
    for (int i = 0; i < 800; ++i) c.add(u(rng), dimension == 3 ? u(rng) : 0.5 * u(rng), dimension == 3 ? u(rng) : 0.0);
    std::vector<std::uint8_t> source(c.size());
    for (std::size_t i = 0; i < c.size(); ++i) source[i] = c.x[i] < 0.6 && i % 3 != 0;
    const Real radius = 0.15;
    CellList cells;
    cells.build(c.x.data(), c.y.data(), c.z.data(), c.size(), 0.16, dimension);
    cells.bin_sources(source.data());
    std::size_t visited = 0, near = 0;
    for (std::size_t i = 0; i < c.size(); ++i) {
      const Vec3 p{c.x[i], c.y[i], c.z[i]};
      std::vector<std::uint32_t> full, only;
      cells.for_each_within(p, radius, c.x.data(), c.y.data(), c.z.data(), [&](std::uint32_t j) {
        if (source[j]) full.push_back(j);
      });
      cells.for_each_source_within(p, radius, c.x.data(), c.y.data(), c.z.data(), [&](std::uint32_t j) { only.push_back(j); });
      EXPECT_EQ(only, full) << "point " << i << ", " << dimension << "D";
      if (!full.empty()) EXPECT_TRUE(cells.source_near(p));
      visited += only.size();
      near += cells.source_near(p);
    }
    EXPECT_GT(visited, 2000u);
    EXPECT_LT(near, c.size());  // points beyond x = 0.6 + two cells have no source near
    // A new build drops the binning: a search over stale sources is refused.
    cells.build(c.x.data(), c.y.data(), c.z.data(), c.size(), 0.16, dimension);
    EXPECT_THROW(cells.for_each_source_within({0.5, 0.25, 0.0}, radius, c.x.data(), c.y.data(), c.z.data(),
                                              [](std::uint32_t) {}),
                 std::logic_error);
  }
}

TEST(NeighborSearch, RejectsRadiusLargerThanCell) {
  Cloud c;
  c.add(0, 0, 0);
  c.add(1, 0, 0);
  CellList cells;
  cells.build(c.x.data(), c.y.data(), c.z.data(), c.size(), 0.5, 2);
  NeighborList nl;
  EXPECT_THROW(cells.neighbor_list(c.x.data(), c.y.data(), c.z.data(), 0.6, nl), std::invalid_argument);
}

TEST(NeighborSearch, NearPartitionPutsCloseNeighborsFirst) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<Real> u(0.0, 1.0);
  Cloud c;
  for (int i = 0; i < 800; ++i) c.add(u(rng), u(rng), 0.0);
  CellList cells;
  cells.build(c.x.data(), c.y.data(), c.z.data(), c.size(), 0.1, 2);
  NeighborList fused, separate;
  cells.neighbor_list(c.x.data(), c.y.data(), c.z.data(), 0.1, nullptr, fused, 0.06);
  cells.neighbor_list(c.x.data(), c.y.data(), c.z.data(), 0.1, separate);
  partition_near(c.x.data(), c.y.data(), c.z.data(), 0.06, separate);
  const auto near = brute_force(c, 0.06);
  const auto all = brute_force(c, 0.1);
  for (const NeighborList* nl : {&fused, &separate}) {
    for (std::size_t i = 0; i < c.size(); ++i) {
      const std::set<std::uint32_t> first(nl->indices.begin() + nl->offsets[i], nl->indices.begin() + nl->near_end[i]);
      const std::set<std::uint32_t> every(nl->indices.begin() + nl->offsets[i], nl->indices.begin() + nl->offsets[i + 1]);
      EXPECT_EQ(first, near[i]);
      EXPECT_EQ(every, all[i]);
    }
  }
}

TEST(NeighborSearch, MarkNearFlagsThePointsWhoseCellOrANeighbouringOneHoldsASource) {
  // mark_near dilates the cells' flags one cell along each axis; source_near() answers the same
  // question cell by cell around a point. Both, and the distance they promise, in 2D and 3D.
  for (const int d : {2, 3}) {
    std::mt19937 rng(11 + d);
    std::uniform_real_distribution<Real> u(0.0, 1.0);
    Cloud c;
    for (int i = 0; i < 3000; ++i) c.add(u(rng), u(rng), d == 3 ? u(rng) : 0.0);
    std::vector<std::uint8_t> source(c.size(), 0), near(c.size(), 7);
    for (std::size_t i = 0; i < c.size(); ++i) source[i] = u(rng) < 0.01;
    CellList cells;
    const Real h = 0.07;
    cells.build(c.x.data(), c.y.data(), c.z.data(), c.size(), h, d);
    cells.mark_near(source.data(), near.data());
    cells.bin_sources(source.data());
    std::size_t flagged = 0;
    for (std::size_t i = 0; i < c.size(); ++i) {
      ASSERT_EQ(near[i] != 0, cells.source_near({c.x[i], c.y[i], c.z[i]})) << d << "D, point " << i;
      flagged += near[i];
      for (std::size_t j = 0; j < c.size(); ++j) {
        if (!source[j]) continue;
        const Real dx = c.x[j] - c.x[i], dy = c.y[j] - c.y[i], dz = c.z[j] - c.z[i];
        if (dx * dx + dy * dy + dz * dz < h * h) ASSERT_EQ(near[i], 1) << d << "D, point " << i;
      }
    }
    EXPECT_GT(flagged, c.size() / 20);
    EXPECT_LT(flagged, c.size());
  }
}

TEST(NeighborSearch, NonFinitePositionsAreANumericalError) {
  Cloud c;
  c.add(0, 0, 0);
  c.add(std::nan(""), 0, 0);
  CellList cells;
  EXPECT_THROW(cells.build(c.x.data(), c.y.data(), c.z.data(), c.size(), 0.5, 2), NumericalError);
}

TEST(NeighborSearch, SourceCellsSayWhereARadiusSearchCanFindASourcePoint) {
  // Sources in one corner of a random 3D cloud; query points anywhere, some moved off their
  // binned place by up to a tenth of a cell (as a wall particle between list builds): where
  // source_near says no, a search of the cell size finds no source point, and where a source
  // point is within the cell size, it says yes.
  std::mt19937 rng(3);
  std::uniform_real_distribution<Real> u(0.0, 1.0), jitter(-0.01, 0.01);
  Cloud c;
  for (int i = 0; i < 2000; ++i) c.add(u(rng), u(rng), u(rng));
  std::vector<std::uint8_t> source(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) source[i] = c.x[i] < 0.3 && c.y[i] < 0.4;
  const Real cell = 0.1;
  CellList cells;
  cells.build(c.x.data(), c.y.data(), c.z.data(), c.size(), cell, 3);
  cells.bin_sources(source.data());
  std::size_t said_no = 0, said_yes = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Vec3 p{c.x[i] + jitter(rng), c.y[i] + jitter(rng), c.z[i] + jitter(rng)};
    bool found = false;
    cells.for_each_within(p, cell, c.x.data(), c.y.data(), c.z.data(), [&](std::uint32_t j) { found = found || source[j]; });
    bool within = false;
    for (std::size_t j = 0; j < c.size(); ++j) {
      const Real dx = c.x[j] - p[0], dy = c.y[j] - p[1], dz = c.z[j] - p[2];
      within = within || (source[j] && dx * dx + dy * dy + dz * dz < cell * cell);
    }
    EXPECT_EQ(found, within) << i;
    if (cells.source_near(p)) {
      ++said_yes;
    } else {
      ++said_no;
      EXPECT_FALSE(found) << i;
    }
  }
  EXPECT_GT(said_no, 1000u);  // most of the cloud is far from the corner
  EXPECT_GT(said_yes, 100u);
}
