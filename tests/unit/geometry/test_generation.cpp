/// \file test_generation.cpp
/// \brief Wall, dummy and fluid generation: spacing, corners without gaps or doubles, dummy links.
#include <cpm/case/case_loader.hpp>
#include <cpm/case/flume_geometry.hpp>
#include <cpm/geometry/particle_generation.hpp>
#include <gtest/gtest.h>
#include <cmath>
#include <map>

using namespace cpm;

namespace {
casefile::CaseSpec tank(Real l0)
{
  casefile::CaseSpec s;
  s.resolution.l0 = l0;
  casefile::WallSpec w;
  w.name = "tank";
  w.points = {{0, 0.5}, {0, 0}, {1, 0}, {1, 0.5}};
  s.geometry.walls.push_back(w);
  casefile::FluidRegionSpec f;
  f.lo = {0, 0}, f.hi = {1, 0.3};
  s.geometry.fluid.push_back(f);
  return s;
}
Real min_pair_distance(const std::vector<geometry::GeneratedParticle> &g)
{
  Real m = 1e300;
  for (std::size_t a = 0; a < g.size(); ++a)
    for (std::size_t b = a + 1; b < g.size(); ++b) m = std::min(m, std::hypot(g[a].x - g[b].x, g[a].y - g[b].y));
  return m;
}
} // namespace

TEST(Generation, TankCountsSpacingAndCorners)
{
  const Real l0 = 0.05;
  auto g = geometry::generate(tank(l0));
  int nf = 0, nw = 0, nd = 0;
  for (const auto &p : g) (p.kind == Kind::fluid ? nf : p.kind == Kind::wall ? nw : nd)++;
  EXPECT_EQ(nf, 19 * 6);               // x = l0 .. 1 - l0, y = l0 .. 0.3
  EXPECT_EQ(nw, 10 + 20 + 10 + 1);     // 41 points along the U
  EXPECT_NEAR(min_pair_distance(g), l0, 1e-9) << "no doubles anywhere";
  // the mitred corner fills the square below-left of the tank: (-l0,-l0), (-2l0,-l0), (-l0,-2l0), (-2l0,-2l0)
  for (auto [cx, cy] : {std::pair{-1, -1}, {-2, -1}, {-1, -2}, {-2, -2}, {21, -2}, {22, -1}}) {
    bool found = false;
    for (const auto &p : g) found |= std::hypot(p.x - cx * l0, p.y - cy * l0) < 1e-9 && p.kind == Kind::dummy;
    EXPECT_TRUE(found) << "dummy at (" << cx << ", " << cy << ") l0";
  }
  for (const auto &p : g) {
    if (p.kind != Kind::dummy) continue;
    ASSERT_GE(p.link, 0);
    const auto &w = g[p.link];
    EXPECT_EQ(w.kind, Kind::wall);
    EXPECT_LE(std::hypot(w.x - p.x, w.y - p.y), 2 * std::sqrt(2.0) * l0 + 1e-9);
  }
  // normals point into the fluid
  for (const auto &p : g)
    if (p.kind == Kind::wall) EXPECT_GT(p.nx * (0.5 - p.x) + p.ny * (0.25 - p.y), 0);
}

TEST(Generation, ConvexCornerAndSlopedWall)
{
  // a step: floor, up a 45-degree slope, crest, down: fluid above (left of travel)
  casefile::CaseSpec s;
  s.resolution.l0 = 0.02;
  casefile::WallSpec w;
  w.name = "bed";
  w.points = {{0, 0}, {0.4, 0}, {0.6, 0.2}, {0.8, 0.2}, {1.0, 0.0}, {1.4, 0.0}};
  s.geometry.walls.push_back(w);
  casefile::FluidRegionSpec f;
  f.lo = {0, 0}, f.hi = {0.3, 0.1};
  s.geometry.fluid.push_back(f);
  auto g = geometry::generate(s);
  EXPECT_GT(min_pair_distance(g), 0.5 * 0.02);
  // every wall particle has a dummy within 1.5 l0 below it (no gap in the first dummy layer)
  for (const auto &p : g) {
    if (p.kind != Kind::wall) continue;
    Real best = 1e300;
    for (const auto &q : g)
      if (q.kind == Kind::dummy) best = std::min(best, std::hypot(q.x - p.x, q.y - p.y));
    EXPECT_LT(best, 1.5 * 0.02) << "wall at (" << p.x << ", " << p.y << ")";
  }
}

TEST(Generation, SegmentsCrossing)
{
  geometry::Segment s{0, 0, 1, 0};
  EXPECT_TRUE(geometry::crosses(s, 0.5, 0.1, 0.5, -0.1));
  EXPECT_FALSE(geometry::crosses(s, 0.5, 0.1, 0.5, 0.01));
  EXPECT_FALSE(geometry::crosses(s, 1.5, 0.1, 1.5, -0.1));
  EXPECT_NEAR(geometry::distance_to_segment(s, 0.5, 0.3), 0.3, 1e-15);
  EXPECT_NEAR(geometry::distance_to_segment(s, 2, 0), 1.0, 1e-15);
}

TEST(Generation, WaterMeetsASlopingBedWithoutAGap)
{
  // Over a sloping bed the lattice columns meet the wall line at every height. The lowest
  // particle of a column must sit l0 from the wall on average (the wall particle's half cell
  // plus the particle's own), as on a flat bed: a mean gap makes the water settle and the
  // density term drive a current (docs/seawall.md section 7). A 0.75 l0 clearance gave 1.25 l0.
  for (const Real slope : {0.05, 0.2533}) {
    const Real l0 = 0.02, cos_t = 1.0 / std::hypot(1.0, slope);
    casefile::CaseSpec s;
    s.resolution.l0 = l0;
    casefile::WallSpec w;
    w.name = "bed";
    w.points = {{-0.2, -0.2 * slope}, {2.2, 2.2 * slope}};
    s.geometry.walls.push_back(w);
    casefile::FluidRegionSpec f; // the water above the bed line, 0 <= x <= 2
    f.shape = casefile::FluidRegionSpec::Shape::polygon;
    f.polygon = {{0, -0.01}, {2, 2 * slope - 0.01}, {2, 0.8}, {0, 0.8}};
    s.geometry.fluid.push_back(f);
    const auto g = geometry::generate(s);
    std::map<long, Real> lowest; // column index -> normal distance of its lowest particle
    for (const auto &p : g) {
      if (p.kind != Kind::fluid) continue;
      const long c = std::lround(p.x / l0);
      const Real d = (p.y - slope * p.x) * cos_t;
      auto it = lowest.find(c);
      if (it == lowest.end() || d < it->second) lowest[c] = d;
    }
    ASSERT_GE(lowest.size(), 100u); // the columns x = 0 ... 2 (those on the region's edges may fall out)
    Real mean = 0, dmin = 1e300;
    for (const auto &[c, d] : lowest) mean += d / lowest.size(), dmin = std::min(dmin, d);
    EXPECT_NEAR(mean / l0, 1.0, 0.05) << "slope " << slope << ": mean distance of the first layer from the wall";
    EXPECT_GT(dmin, 0.5 * l0) << "slope " << slope << ": inside the wall particles' half cell";
  }
}

TEST(Generation, StillWaterMeetsAVerticalSeawallAtTheStillLevel)
{
  // T2's flume on S5: the vertical face rises through the still level at the shoreline. The water
  // must fill the beach up to the face's foot and stop at the still level against it (it once
  // ran the bed in a straight line to the crest: the beach in front of the wall dry, a wedge of
  // water above the still level at the face).
  const std::string text = R"(
case: {name: s5}
flume: {bed: [[0, 0], [7, 0], [15, 0.4]], wall_height: 0.6}
water: {depth: 0.22}
seawall: {slope: vertical, crest: [10.9, 0.256]}
wave: {type: none}
resolution: {l0: 0.02}
time: {end: 1}
)";
  auto r = casefile::load_case_text(text, "s5.yaml", {});
  ASSERT_TRUE(r.ok) << (r.errors.empty() ? "" : r.errors[0]);
  const Real l0 = 0.02, h0 = 0.22, face = 10.9;
  const auto bed = [](Real x) { return x < 7 ? 0.0 : 0.05 * (x - 7); };
  std::size_t strip = 0;
  for (const auto &p : geometry::generate(r.spec)) {
    if (p.kind != Kind::fluid) continue;
    EXPECT_LE(p.y, h0 + 1e-9) << "fluid above the still level at x = " << p.x;
    EXPECT_LT(p.x, face) << "fluid behind the face at y = " << p.y;
    if (p.x > 10.0) ++strip;
  }
  // every lattice point of the strip 10 < x < 10.9 more than l0/2 from the bed and the face,
  // up to the row at the still level (rows at h0 - k l0, columns at multiples of l0)
  std::size_t expected = 0;
  for (long c = std::lround(10.0 / l0) + 1; c * l0 < face; ++c)
    for (long k = 0; h0 - k * l0 > bed(c * l0); ++k) {
      const Real x = c * l0, y = h0 - k * l0;
      const Real d_bed = (y - bed(x)) / std::hypot(1.0, 0.05);
      if (d_bed > 0.5 * l0 && face - x > 0.5 * l0) ++expected;
    }
  EXPECT_GT(expected, 80u);
  EXPECT_EQ(strip, expected) << "the water over the beach in front of the face";
}

namespace {
/// Fluid particles of T3's flume (zero freeboard) started directly with a wave of height H, or
/// with no wave (H = 0) over the same bed.
std::vector<geometry::GeneratedParticle> t3_direct_fill(Real l0, Real H)
{
  const std::string wave = H > 0 ? "wave: {type: solitary, height: " + std::to_string(H) + ", crest_x: 5.9}\n" : "wave: {type: none}\n";
  const std::string text = "case: {name: t3d}\n"
                           "flume: {bed: [[4.01, 0], [7, 0], [15, 0.4]], wall_height: 0.6}\n"
                           "water: {depth: 0.256}\n"
                           "seawall: {slope: 0.25333, crest: [10.9, 0.256]}\n" +
                           wave + "resolution: {l0: " + std::to_string(l0) + "}\ntime: {end: 1}\n";
  auto r = casefile::load_case_text(text, "t3d.yaml", {});
  EXPECT_TRUE(r.ok) << (r.errors.empty() ? "" : r.errors[0]);
  std::vector<geometry::GeneratedParticle> fluid;
  for (const auto &p : geometry::generate(r.spec))
    if (p.kind == Kind::fluid) fluid.push_back(p);
  return fluid;
}
} // namespace

TEST(Generation, DirectSolitaryWaveHoldsItsBulgeAndLeavesTheLeeDry)
{
  // The placed wave's top is rounded to the nearest lattice row, so the fill holds the bulge
  // V = 4 sqrt(H h^3 / 3) less only the tails thinner than l0/2 (97.8% at l0 = 0.01, from the
  // sech^2 profile); the rows below the surface alone held 78%. With zero freeboard the still
  // water ends at the crest: the wave's tail once let the fill run over it onto the lee side.
  const Real l0 = 0.01, h = 0.256, H = 0.0589, crest_seaward = 10.9;
  const auto wave = t3_direct_fill(l0, H), still = t3_direct_fill(l0, 0);
  const Real V = 4 * std::sqrt(H * h * h * h / 3), held = (Real(wave.size()) - Real(still.size())) * l0 * l0;
  EXPECT_NEAR(held / V, 0.978, 0.01) << "the placed wave's volume against its bulge";
  const Real k = std::sqrt(3 * H / (4 * h * h * h));
  Real top = 0;
  for (const auto &p : wave) {
    EXPECT_LE(p.x, crest_seaward + 1e-9) << "water behind the crest at y = " << p.y;
    const Real eta = H / std::pow(std::cosh(k * (p.x - 5.9)), 2);
    EXPECT_LE(p.y, h + eta + 0.5 * l0 + 1e-9) << "more than half a spacing above the wave at x = " << p.x;
    if (std::fabs(p.x - 5.9) < 0.5 * l0) top = std::max(top, p.y);
  }
  EXPECT_NEAR(top, h + H, 0.5 * l0 + 1e-9) << "the crest column's top particle";
  // the initial pressure is hydrostatic below h0 + direct_fill_rise: that must be each column's top
  std::map<long long, std::pair<Real, Real>> columns; // lattice column -> (x, top y)
  for (const auto &p : wave) {
    auto &c = columns.try_emplace(std::llround(p.x / l0), p.x, p.y).first->second;
    c.second = std::max(c.second, p.y);
  }
  for (const auto &[key, c] : columns) {
    const Real eta = H / std::pow(std::cosh(k * (c.first - 5.9)), 2);
    EXPECT_NEAR(c.second, h + casefile::direct_fill_rise(eta, l0), 1e-9) << "the top of the column at x = " << c.first;
  }
  for (const auto &p : still) EXPECT_LE(p.x, crest_seaward + 1e-9) << "still water behind the crest";
}
