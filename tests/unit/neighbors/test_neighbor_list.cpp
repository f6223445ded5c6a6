/// \file test_neighbor_list.cpp
/// \brief The cell list finds exactly the brute-force neighbour sets.
#include <cpm/neighbors/neighbor_list.hpp>
#include <gtest/gtest.h>
#include <algorithm>
#include <random>

using namespace cpm;

TEST(NeighborList, MatchesBruteForce)
{
  std::mt19937 rng(2);
  std::uniform_real_distribution<Real> U(0, 1);
  std::vector<Real> x(2000), y(2000);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = U(rng), y[i] = 0.3 * U(rng);
  const std::size_t n_owned = 1500;
  neighbors::NeighborList nl;
  nl.build(x, y, n_owned, x.size(), 0.04);
  for (std::size_t i = 0; i < n_owned; ++i) {
    std::vector<std::size_t> got;
    for (std::size_t k = nl.begin(i); k < nl.end(i); ++k) got.push_back(nl[k]);
    std::vector<std::size_t> want;
    for (std::size_t j = 0; j < x.size(); ++j)
      if (j != i && std::hypot(x[j] - x[i], y[j] - y[i]) < 0.04) want.push_back(j);
    std::sort(got.begin(), got.end());
    ASSERT_EQ(got, want) << "particle " << i;
  }
}
