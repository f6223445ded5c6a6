/// \file test_arc.cpp
/// \brief Arc method: exactly the top row of a still lattice, the rim of a disc and the faces of a
/// wedge are free surface; wall particles are wet only under water.
#include <cpm/surface/free_surface.hpp>
#include <gtest/gtest.h>
#include <cmath>
#include <random>

using namespace cpm;

namespace {
struct Set {
  std::vector<Real> x, y, nx, ny;
  std::vector<std::int8_t> kind;
  void add(Real px, Real py, Kind k, Real qx = 0, Real qy = 0) { x.push_back(px), y.push_back(py), kind.push_back((std::int8_t)k), nx.push_back(qx), ny.push_back(qy); }
  std::vector<std::uint8_t> detect(Real l0, Real shrink_deg = 15)
  {
    neighbors::NeighborList nl;
    nl.build(x, y, x.size(), x.size(), 2.6 * l0);
    std::vector<std::uint8_t> f(x.size());
    surface::detect(x, y, kind, nx, ny, nl, surface::ArcParams{l0, shrink_deg * M_PI / 180, 1.2 * l0}, f);
    return f;
  }
};
} // namespace

TEST(Arc, GapPrimitive)
{
  Real c[2] = {0, M_PI}, h[2] = {M_PI / 2 + 0.01, M_PI / 2 + 0.01};
  EXPECT_FALSE(surface::arc_gap(c, h, 2, -M_PI, M_PI));
  Real c2[2] = {0, M_PI}, h2[2] = {M_PI / 2 - 0.01, M_PI / 2 + 0.01};
  EXPECT_TRUE(surface::arc_gap(c2, h2, 2, -M_PI, M_PI));
  Real c3[1] = {M_PI / 2}, h3[1] = {0.6};
  EXPECT_FALSE(surface::arc_gap(c3, h3, 1, M_PI / 2 - 0.5, M_PI / 2 + 0.5));
  EXPECT_TRUE(surface::arc_gap(c3, h3, 1, M_PI / 2 - 0.7, M_PI / 2 + 0.5));
}

TEST(Arc, StillLatticeInTankFlagsExactlyTheTopRow)
{
  for (Real jitter : {0.0, 0.1}) {
    const Real l0 = 0.01;
    const int nx = 30, ny = 15;
    Set s;
    std::mt19937 rng(5);
    std::uniform_real_distribution<Real> U(-jitter * l0, jitter * l0);
    for (int layer = 0; layer < 3; ++layer) {
      const Kind k = layer ? Kind::dummy : Kind::wall;
      for (int i = -layer; i <= nx + 1 + layer; ++i) s.add(i * l0, -layer * l0, k, 0, 1);
      for (int j = 1 - layer; j <= ny + 5; ++j) s.add(-layer * l0, j * l0, k, 1, 0), s.add((nx + 1 + layer) * l0, j * l0, k, -1, 0);
    }
    const std::size_t first_fluid = s.x.size();
    for (int i = 1; i <= nx; ++i)
      for (int j = 1; j <= ny; ++j) s.add(i * l0 + U(rng), j * l0 + U(rng), Kind::fluid);
    auto f = s.detect(l0);
    int top = 0, wrong = 0, wet = 0, dry = 0;
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if ((Kind)s.kind[i] == Kind::fluid) {
        const bool is_top = std::lround((s.y[i] - 0) / l0) == ny;
        if (f[i] != is_top) ++wrong;
        top += f[i];
      } else if ((Kind)s.kind[i] == Kind::wall) {
        // side walls: wet below the surface row; the bottom: wet between the side walls
        const bool side = s.y[i] > 0.5 * l0;
        const bool under = side ? s.y[i] < (ny - 0.5) * l0 : true; // the corners too: the dummies close their sector
        const bool corner = !side && (s.x[i] < 0.5 * l0 || s.x[i] > (nx + 0.5) * l0); // tangent: either state
        if (!corner && f[i] == under) ++wrong, std::printf("wall (%g, %g) flagged %s\n", s.x[i] / l0, s.y[i] / l0, f[i] ? "dry" : "wet");
        (f[i] ? dry : wet)++;
      }
    }
    EXPECT_EQ(wrong, 0) << "jitter " << jitter;
    EXPECT_EQ(top, nx);
    EXPECT_GT(wet, 0);
    EXPECT_GT(dry, 0);
    (void)first_fluid;
  }
}

TEST(Arc, DiscRimAndWedgeFaces)
{
  const Real l0 = 0.01;
  Set disc;
  for (int i = -12; i <= 12; ++i)
    for (int j = -12; j <= 12; ++j)
      if (std::hypot(i, j) <= 10.0) disc.add(i * l0, j * l0, Kind::fluid);
  auto f = disc.detect(l0);
  for (std::size_t i = 0; i < disc.x.size(); ++i) {
    const Real r = std::hypot(disc.x[i], disc.y[i]) / l0;
    if (r < 8.9) EXPECT_EQ(f[i], 0) << "interior particle at r = " << r;
    if (r > 9.6) EXPECT_EQ(f[i], 1) << "rim particle at r = " << r;
  }
  // a 90-degree wedge of fluid: y >= 0, x >= 0, x + y <= 15 l0 (the hypotenuse is a 45-degree face)
  Set wedge;
  for (int i = 0; i <= 15; ++i)
    for (int j = 0; i + j <= 15; ++j) wedge.add(i * l0, j * l0, Kind::fluid);
  f = wedge.detect(l0);
  for (std::size_t i = 0; i < wedge.x.size(); ++i) {
    const long a = std::lround(wedge.x[i] / l0), b = std::lround(wedge.y[i] / l0);
    const bool face = a == 0 || b == 0 || a + b == 15;
    EXPECT_EQ(f[i], face ? 1 : 0) << "(" << a << ", " << b << ")";
  }
}
