/// \file test_neighbor_list.cpp
/// \brief The cell list finds exactly the brute-force neighbour sets.
#include <cpm/neighbors/neighbor_list.hpp>
#include <gtest/gtest.h>
#include <algorithm>
#include <random>

using namespace cpm;

namespace {
void expect_brute_force(const neighbors::NeighborList &nl, const std::vector<Real> &x, const std::vector<Real> &y, std::size_t n_owned, Real r)
{
  std::size_t entries = 0;
  for (std::size_t i = 0; i < n_owned; ++i) {
    std::vector<std::size_t> got;
    for (std::size_t k = nl.begin(i); k < nl.end(i); ++k) got.push_back(nl[k]);
    std::vector<std::size_t> want;
    for (std::size_t j = 0; j < x.size(); ++j)
      if (j != i && std::hypot(x[j] - x[i], y[j] - y[i]) < r) want.push_back(j);
    std::sort(got.begin(), got.end());
    ASSERT_EQ(got, want) << "particle " << i;
    entries += want.size();
  }
  EXPECT_EQ(nl.size(), entries) << "the list holds exactly the neighbours, no spare entries";
}
} // namespace

TEST(NeighborList, MatchesBruteForce)
{
  std::mt19937 rng(2);
  std::uniform_real_distribution<Real> U(0, 1);
  std::vector<Real> x(2000), y(2000);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = U(rng), y[i] = 0.3 * U(rng);
  neighbors::NeighborList nl;
  nl.build(x, y, 1500, x.size(), 0.04);
  expect_brute_force(nl, x, y, 1500, 0.04);
}

TEST(NeighborList, RowlessParticlesHaveEmptyRowsAndStayInOthers)
{
  // every third owned particle rowless: its row is empty, every other row is the brute-force
  // set (rowless neighbours included), and the list holds nothing more
  std::mt19937 rng(3);
  std::uniform_real_distribution<Real> U(0, 1);
  std::vector<Real> x(2000), y(2000);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = U(rng), y[i] = 0.3 * U(rng);
  const std::size_t n_owned = 1500;
  std::vector<std::uint8_t> rowless(n_owned);
  for (std::size_t i = 0; i < n_owned; ++i) rowless[i] = i % 3 == 0;
  neighbors::NeighborList nl;
  nl.build(x, y, n_owned, x.size(), 0.04, rowless.data());
  std::size_t entries = 0, rowless_met = 0;
  for (std::size_t i = 0; i < n_owned; ++i) {
    std::vector<std::size_t> got, want;
    for (std::size_t k = nl.begin(i); k < nl.end(i); ++k) got.push_back(nl[k]), rowless_met += nl[k] < n_owned && rowless[nl[k]];
    if (!rowless[i])
      for (std::size_t j = 0; j < x.size(); ++j)
        if (j != i && std::hypot(x[j] - x[i], y[j] - y[i]) < 0.04) want.push_back(j);
    std::sort(got.begin(), got.end());
    ASSERT_EQ(got, want) << "particle " << i;
    entries += want.size();
  }
  EXPECT_EQ(nl.size(), entries);
  EXPECT_GT(rowless_met, 1000u) << "rowless particles are still other particles' neighbours";
}

TEST(NeighborList, RebuiltSmallerAndLargerStaysExact)
{
  // the list keeps its storage between builds (one build a step): a smaller set after a larger
  // one, then a denser one, must each give exactly their own neighbours
  std::mt19937 rng(5);
  std::uniform_real_distribution<Real> U(0, 1);
  neighbors::NeighborList nl;
  for (const std::size_t n : {2000, 300, 4000}) {
    std::vector<Real> x(n), y(n);
    for (std::size_t i = 0; i < n; ++i) x[i] = U(rng), y[i] = 0.3 * U(rng);
    const std::size_t n_owned = n * 3 / 4;
    nl.build(x, y, n_owned, n, 0.04);
    expect_brute_force(nl, x, y, n_owned, 0.04);
  }
}

TEST(NeighborList, CellOrderIsAStableSortByCell)
{
  // x-major cells of side `cell` from the lowest x and y; within a cell, the present order
  std::mt19937 rng(7);
  std::uniform_real_distribution<Real> U(0, 1);
  neighbors::NeighborList nl;
  const Real cell = 0.05;
  for (const std::size_t n : {1500, 200, 3000}) {
    std::vector<Real> x(n), y(n);
    for (std::size_t i = 0; i < n; ++i) x[i] = 2 * U(rng) - 0.5, y[i] = 0.4 * U(rng) + 0.1;
    std::vector<std::size_t> perm;
    nl.cell_order(x, y, n, cell, perm);
    const Real x0 = *std::min_element(x.begin(), x.end()), y0 = *std::min_element(y.begin(), y.end());
    const long ny = (long)std::floor((*std::max_element(y.begin(), y.end()) - y0) / cell) + 1;
    std::vector<long> key(n);
    for (std::size_t i = 0; i < n; ++i) key[i] = (long)std::floor((x[i] - x0) / cell) * ny + (long)std::floor((y[i] - y0) / cell);
    std::vector<std::size_t> want(n);
    for (std::size_t i = 0; i < n; ++i) want[i] = i;
    std::stable_sort(want.begin(), want.end(), [&](std::size_t a, std::size_t b) { return key[a] < key[b]; });
    ASSERT_EQ(perm, want) << n << " particles";
  }
}

TEST(NeighborList, BuildAfterCellOrderOnTheSameObject)
{
  // the integrator's order: cell_order (which reuses the cell buffers) on the owned particles,
  // then build over owned + ghosts with a different grid
  std::mt19937 rng(11);
  std::uniform_real_distribution<Real> U(0, 1);
  const std::size_t n = 2500, n_owned = 2000;
  std::vector<Real> x(n), y(n);
  for (std::size_t i = 0; i < n; ++i) x[i] = U(rng), y[i] = 0.3 * U(rng);
  neighbors::NeighborList nl;
  nl.build(x, y, n_owned, n, 0.04); // a previous step's list
  std::vector<std::size_t> perm;
  nl.cell_order(x, y, n_owned, 0.031, perm);
  std::vector<Real> px(x), py(y);
  for (std::size_t k = 0; k < n_owned; ++k) px[k] = x[perm[k]], py[k] = y[perm[k]];
  nl.build(px, py, n_owned, n, 0.04);
  expect_brute_force(nl, px, py, n_owned, 0.04);
}
