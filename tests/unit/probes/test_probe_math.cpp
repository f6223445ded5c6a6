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

namespace {
/// Fluid particles on the lattice under y = level + sum_m c_m cos(m pi x / L), the top one of each
/// column on the surface itself and flagged free surface; interior particles unflagged.
cpm::particles::ParticleStore tank_surface(double L, double l0, double level, const std::vector<std::pair<int, double>> &modes)
{
  cpm::particles::ParticleStore ps;
  for (double x = 0.5 * l0; x < L; x += l0) {
    double top = level;
    for (const auto &[m, c] : modes) top += c * std::cos(m * M_PI * x / L);
    for (double y = 0.5 * l0; y < top - 0.5 * l0; y += l0) {
      cpm::particles::ParticleRecord r{};
      r.x = x, r.y = y, r.kind = (int)cpm::Kind::fluid;
      ps.push_back(r);
      ps.free_surface.back() = 0;
    }
    cpm::particles::ParticleRecord r{};
    r.x = x, r.y = top, r.kind = (int)cpm::Kind::fluid;
    ps.push_back(r);
    ps.free_surface.back() = 1;
  }
  return ps;
}
} // namespace

TEST(SurfaceMode, FitsTheRequestedModeAmongOthers)
{
  // the first mode next to modes 0, 2 and 3 (a standing wave's second-order harmonic among them):
  // exact, because the fitted modes span the surface; walls and interior particles ignored
  const double L = 1.0, l0 = 0.01;
  auto ps = tank_surface(L, l0, 0.5, {{1, 0.0318}, {2, 0.004}, {3, -0.002}});
  cpm::particles::ParticleRecord w{};
  w.x = 0.3, w.y = 0.9, w.kind = (int)cpm::Kind::wall; // a dry wall particle high up: not surface water
  ps.push_back(w);
  ps.free_surface.back() = 1;
  cpm::casefile::ProbeSpec p;
  p.type = cpm::casefile::ProbeSpec::Type::surface_mode, p.x_min = 0, p.x_max = L, p.mode = 1;
  const int modes = 4;
  std::vector<double> sums(mode_fit_size(modes), 0.0);
  accumulate_mode_fit(ps, p, modes, sums.data());
  double a, level;
  solve_mode_fit(sums.data(), modes, 1, &a, &level);
  EXPECT_NEAR(a, 0.0318, 1e-12);
  EXPECT_NEAR(level, 0.5, 1e-12);
  solve_mode_fit(sums.data(), modes, 2, &a, &level);
  EXPECT_NEAR(a, 0.004, 1e-12);
  // two ranks' halves summed give the same fit as one rank's whole
  cpm::particles::ParticleStore left, right;
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    cpm::particles::ParticleRecord r{};
    r.x = ps.x[i], r.y = ps.y[i], r.kind = ps.kind[i];
    auto &half = ps.x[i] < 0.37 ? left : right;
    half.push_back(r);
    half.free_surface.back() = ps.free_surface[i];
  }
  std::vector<double> s2(mode_fit_size(modes), 0.0);
  accumulate_mode_fit(left, p, modes, s2.data());
  accumulate_mode_fit(right, p, modes, s2.data());
  double a2, level2;
  solve_mode_fit(s2.data(), modes, 1, &a2, &level2);
  EXPECT_NEAR(a2, 0.0318, 1e-12);
}

TEST(SurfaceMode, TooFewSurfaceParticlesGiveNaN)
{
  auto ps = tank_surface(1.0, 0.1, 0.5, {{1, 0.03}}); // 10 surface particles for 5 modes: 2 per mode is the least
  cpm::casefile::ProbeSpec p;
  p.x_min = 0, p.x_max = 1.0, p.mode = 1;
  const int modes = 8; // 9 unknowns need 18
  std::vector<double> sums(mode_fit_size(modes), 0.0);
  accumulate_mode_fit(ps, p, modes, sums.data());
  double a, level;
  solve_mode_fit(sums.data(), modes, 1, &a, &level);
  EXPECT_TRUE(std::isnan(a) && std::isnan(level));
  p.x_min = 0.6; // and only the particles within [x_min, x_max] count
  std::fill(sums.begin(), sums.end(), 0.0);
  accumulate_mode_fit(ps, p, 4, sums.data());
  solve_mode_fit(sums.data(), 4, 1, &a, &level);
  EXPECT_TRUE(std::isnan(a));
}
