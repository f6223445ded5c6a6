// The probes' pure parts: the gauge surface from bins and the force integral.
#include <cpm/probes/probe_set.hpp>
#include <gtest/gtest.h>
#include <cmath>
#include <limits>

using namespace cpm::probes;
constexpr double E = -std::numeric_limits<double>::max();

TEST(GaugeSurface, ColumnFromTheBedIgnoresSpray)
{
  double s;
  // bed 0.1, l0 0.01: particles at bins 1..4 (top 0.14), spray at bin 9
  std::vector<double> bins = {E, 0.11, 0.12, 0.13, 0.14, E, E, E, E, 0.19, E};
  EXPECT_TRUE(gauge_surface(bins, 0.1, &s));
  EXPECT_DOUBLE_EQ(s, 0.14);
  bins[5] = E, bins[6] = 0.16; // one empty bin is a gap in the column, not its end
  EXPECT_TRUE(gauge_surface(bins, 0.1, &s));
  EXPECT_DOUBLE_EQ(s, 0.16);
  // dry: only spray above the bed
  std::vector<double> dry = {E, E, E, E, 0.14, 0.15, E};
  EXPECT_FALSE(gauge_surface(dry, 0.1, &s));
  EXPECT_DOUBLE_EQ(s, 0.1);
}

TEST(ForceIntegral, HydrostaticVerticalWall)
{
  // a vertical wall at the right of water of depth h: F = rho g h^2 / 2 towards +x, no vertical part
  const double rho = 1000, g = 9.81, h = 0.5, l0 = 0.01;
  std::vector<std::array<double, 4>> samples;
  for (int k = 0; k <= 50; ++k) {
    const double z = k * l0;
    samples.push_back({z, rho * g * (h - z), -1.0, 0.0}); // normal into the water: -x
  }
  double fx, fy;
  integrate_force(samples, &fx, &fy);
  EXPECT_NEAR(fx, 0.5 * rho * g * h * h, 1e-9); // linear pressure: the trapezoid rule is exact
  EXPECT_NEAR(fy, 0.0, 1e-12);
  // a 1:4 seaward face: the water pushes landward and down
  std::vector<std::array<double, 4>> face;
  const double n = std::hypot(0.25, 1.0);
  for (int k = 0; k <= 10; ++k) face.push_back({k * 0.1, 100.0, -0.25 / n, 1.0 / n});
  integrate_force(face, &fx, &fy);
  EXPECT_NEAR(fx, 100.0 * 0.25 / n, 1e-12);
  EXPECT_NEAR(fy, -100.0 / n, 1e-12);
}

TEST(LowestWall, BedOfAGeneralGeometry)
{
  std::vector<cpm::casefile::WallSpec> walls(1);
  walls[0].points = {{0, 1}, {0, 0}, {2, 0.2}, {2, 1}};
  EXPECT_NEAR(lowest_wall_height(walls, 1.0), 0.1, 1e-12);
}
