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

TEST(Arc, PseudoAngleIsMonotoneInTheAngle)
{
  EXPECT_EQ(surface::pseudo_angle(1, 0), 0);
  EXPECT_EQ(surface::pseudo_angle(0, 2), 1);
  EXPECT_EQ(surface::pseudo_angle(-3, 0), 2);
  EXPECT_EQ(surface::pseudo_angle(0, -1), 3);
  Real last = -1;
  for (int k = 0; k < 10000; ++k) {
    const Real a = 2 * M_PI * k / 10000, p = surface::pseudo_angle(std::cos(a), std::sin(a));
    EXPECT_GT(p, last) << "angle " << a;
    EXPECT_LT(p, 4);
    last = p;
  }
}

TEST(Arc, IntervalGapPrimitive)
{
  Real s[2] = {2.1, 0}, e[2] = {4, 2.2};
  EXPECT_FALSE(surface::interval_gap(s, e, 2, 4));
  Real s2[2] = {0, 2.3}, e2[2] = {2.2, 4};
  EXPECT_TRUE(surface::interval_gap(s2, e2, 2, 4));
  Real s3[1] = {0.2}, e3[1] = {1};
  EXPECT_TRUE(surface::interval_gap(s3, e3, 1, 0.9)); // the sector's start is open
  Real s4[1] = {0}, e4[1] = {0.9};
  EXPECT_FALSE(surface::interval_gap(s4, e4, 1, 0.9));
  EXPECT_TRUE(surface::interval_gap(s4, e4, 1, 0.95));
  EXPECT_TRUE(surface::interval_gap(s4, e4, 0, 0.5)); // nothing covers
}

namespace {
/// An independent oracle, in angles: a sector [lo, lo + width] is covered by arcs c +- h iff lo
/// is covered and so is every arc end inside it (the point just past it). Returns -1 when a test
/// point lies within 1e-9 rad of an arc's edge (a near-tangency either answer may round to).
int oracle_gap(const std::vector<Real> &c, const std::vector<Real> &h, Real lo, Real width)
{
  const auto covered = [&](Real a, std::size_t own, bool *near) {
    bool in = false;
    for (std::size_t k = 0; k < c.size(); ++k) {
      if (k == own) continue; // the point just past an arc's own end is outside it
      const Real off = std::remainder(a - c[k], 2 * M_PI), margin = h[k] - std::fabs(off);
      if (std::fabs(margin) < 1e-9) *near = true;
      in |= margin > 0;
    }
    return in;
  };
  bool near = false, gap = !covered(lo + 1e-12, c.size(), &near);
  for (std::size_t k = 0; k < c.size(); ++k) {
    const Real end = std::remainder(c[k] + h[k] - lo, 2 * M_PI), rel = end < 0 ? end + 2 * M_PI : end;
    if (rel < width) gap |= !covered(lo + rel + 1e-12, k, &near);
  }
  return near ? -1 : gap;
}
} // namespace

TEST(Arc, RandomNeighbourhoodsAgreeWithAnAngleOracle)
{
  // a fluid particle, or a wall particle with a random inward normal, among random fluid
  // neighbours: the flag must be the oracle's gap over the whole circle or the wall's sector
  const Real l0 = 0.01, R = l0, tol = 0.02, shrink = 15 * M_PI / 180;
  std::mt19937 rng(11);
  std::uniform_real_distribution<Real> U(-2 * l0, 2 * l0), A(-M_PI, M_PI);
  std::uniform_int_distribution<int> N(3, 30);
  int decided = 0, gaps = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    Set s;
    const bool wall = trial % 2;
    const Real na = A(rng);
    s.add(0, 0, wall ? Kind::wall : Kind::fluid, std::cos(na), std::sin(na));
    const int m = N(rng);
    std::vector<Real> c, h;
    for (int q = 0; q < m; ++q) {
      const Real px = U(rng), py = U(rng), d = std::hypot(px, py);
      s.add(px, py, Kind::fluid);
      if (d > 0 && d < 2 * R) c.push_back(std::atan2(py, px)), h.push_back(std::acos(d / (2 * R)) + tol);
    }
    const int want = wall ? oracle_gap(c, h, na - 0.5 * M_PI + shrink, M_PI - 2 * shrink) : oracle_gap(c, h, -M_PI, 2 * M_PI);
    if (want < 0) continue;
    ++decided, gaps += want;
    const auto f = s.detect(l0, 15);
    EXPECT_EQ(f[0], want) << "trial " << trial << (wall ? " (wall)" : " (fluid)") << " with " << c.size() << " arcs";
  }
  EXPECT_GT(decided, 3900);
  EXPECT_GT(gaps, 500); // both answers are exercised
  EXPECT_LT(gaps, decided - 500);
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
