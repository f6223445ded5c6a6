// Flume expansion against flume.md's polyline table, the section variants and the still water.
#include <cpm/case/case_loader.hpp>
#include <cpm/case/flume_geometry.hpp>
#include <gtest/gtest.h>
#include <cmath>

using namespace cpm::casefile;

namespace {
FlumeSpec s1_flume()
{
  FlumeSpec f;
  f.enabled = true;
  f.bed = {{0, 0}, {7, 0}, {15, 0.4}};
  f.depth = 0.22;
  f.seawall.type = SeawallSpec::Type::section;
  f.seawall.slope = 0.076 / 0.3;
  return f;
}
} // namespace

TEST(FlumeGeometry, S1SectionIsFlumeMdTable)
{
  std::vector<Point> prof;
  std::vector<FaceSpec> faces;
  std::string why;
  ASSERT_TRUE(seawall_profile(s1_flume(), &prof, &faces, &why)) << why;
  const std::vector<Point> table = {{0, 0}, {7, 0}, {10.6, 0.18}, {10.9, 0.256}, {10.948, 0.256}, {11.045, 0.202}, {15, 0.4}};
  ASSERT_EQ(prof.size(), table.size());
  for (std::size_t i = 0; i < table.size(); ++i) {
    EXPECT_NEAR(prof[i][0], table[i][0], 1e-3) << i; // the table is given to the millimetre
    EXPECT_NEAR(prof[i][1], table[i][1], 1e-3) << i;
  }
  ASSERT_EQ(faces.size(), 3u);
  EXPECT_EQ(faces[0].name, "seaward");
  EXPECT_NEAR(faces[0].points.back()[0], 10.9, 1e-12);
  EXPECT_EQ(faces[2].name, "lee");
  EXPECT_NEAR(faces[2].points.front()[0], 10.948, 1e-12);
  // the heel lies on the 1:20 beach and on the 1:1.8 lee face
  const Point h = faces[2].points.back();
  EXPECT_NEAR(h[1], (h[0] - 7) / 20, 1e-12);
  EXPECT_NEAR(0.256 - h[1], (h[0] - 10.948) / 1.8, 1e-12);
}

TEST(FlumeGeometry, SectionsS2ToS5MoveOnlyTheToe)
{
  for (double s : {0.5, 1.0, 2.0}) {
    FlumeSpec f = s1_flume();
    f.seawall.slope = s;
    std::vector<Point> prof;
    std::vector<FaceSpec> faces;
    std::string why;
    ASSERT_TRUE(seawall_profile(f, &prof, &faces, &why)) << why;
    const Point toe = faces[0].points.front();
    // flume.md: x2 = (s x3 - 0.606) / (s - 0.05), z2 = (x2 - 7) / 20
    EXPECT_NEAR(toe[0], (s * 10.9 - 0.606) / (s - 0.05), 1e-9) << s;
    EXPECT_NEAR(toe[1], (toe[0] - 7) / 20, 1e-12);
    EXPECT_NEAR(faces[2].points.front()[0], 10.948, 1e-12);
  }
  FlumeSpec f = s1_flume();
  f.seawall.vertical = true;
  std::vector<Point> prof;
  std::vector<FaceSpec> faces;
  std::string why;
  ASSERT_TRUE(seawall_profile(f, &prof, &faces, &why)) << why;
  EXPECT_NEAR(faces[0].points.front()[0], 10.9, 1e-12);
  EXPECT_NEAR(faces[0].points.back()[0], 10.9, 1e-12);
  EXPECT_NEAR(profile_height(prof, 10.9), 0.256, 1e-12); // the top of the vertical face
  // the other reading: the toe stays at z = 0.18
  f.seawall.vertical = false, f.seawall.slope = 1.0, f.seawall.toe = SeawallSpec::Toe::level;
  ASSERT_TRUE(seawall_profile(f, &prof, &faces, &why)) << why;
  EXPECT_NEAR(faces[0].points.back()[1], 0.256, 1e-12);
  const auto &sf = faces[0].points; // platform at 0.18 from x = 10.6, toe at x = 10.9 - 0.076
  ASSERT_EQ(sf.size(), 3u);
  EXPECT_NEAR(sf[0][0], 10.6, 1e-12);
  EXPECT_NEAR(sf[1][0], 10.824, 1e-12);
  EXPECT_NEAR(sf[1][1], 0.18, 1e-12);
}

TEST(FlumeGeometry, PlaneBeachAndShoreline)
{
  FlumeSpec f;
  f.bed = {{0, 0}, {5, 0}, {10, 0.25}};
  f.depth = 0.1;
  std::vector<Point> prof;
  std::vector<FaceSpec> faces;
  std::string why;
  ASSERT_TRUE(seawall_profile(f, &prof, &faces, &why));
  EXPECT_TRUE(faces.empty());
  EXPECT_NEAR(shoreline_x(prof, 0.1, 0.0), 7.0, 1e-12);
  EXPECT_NEAR(profile_height(prof, 6.0), 0.05, 1e-12);
}

TEST(FlumeGeometry, CaseExpandsIntoWallsWaterAndLatticeAtStillLevel)
{
  const std::string text = R"(
case: {name: t}
flume: {bed: [[0, 0], [7, 0], [15, 0.4]], wall_height: 0.6}
water: {depth: 0.256}
seawall: {slope: 0.25333333}
wave: {type: paddle, height: 0.0589}
resolution: {l0: 0.01}
time: {end: 1}
probes:
  - {name: p7, type: pressure, face: seaward, fraction: 0.76667}
  - {name: p11, type: pressure, face: lee, x: 11.01}
  - {name: seaward, type: force, face: seaward}
  - {name: ov, type: overtopping}
)";
  auto r = load_case_text(text, "t.yaml", {});
  ASSERT_TRUE(r.ok) << (r.errors.empty() ? "" : r.errors[0]);
  const auto &g = r.spec.geometry;
  ASSERT_EQ(g.walls.size(), 2u);
  EXPECT_EQ(g.walls[1].name, "paddle");
  EXPECT_EQ(g.walls[1].body, 1);
  ASSERT_EQ(g.fluid.size(), 1u);
  // a lattice row exactly at the still level 0.256 (not a multiple of l0)
  const double oy = g.fluid[0].lattice_origin[1];
  EXPECT_NEAR(std::remainder(0.256 - oy, 0.01), 0.0, 1e-12);
  EXPECT_NEAR(r.spec.probes[0].point[0], 10.83, 1e-3);                        // p7 of flume.md
  EXPECT_NEAR(r.spec.probes[0].point[1], 0.2383, 1e-3);
  EXPECT_NEAR(r.spec.probes[1].point[1], 0.2215, 1e-3);                        // p11
  EXPECT_NEAR(r.spec.probes[3].x, 10.948, 1e-12);                              // P4
  // round trip of the resolved case
  auto again = load_case_text(r.resolved_yaml, "resolved.yaml", {});
  ASSERT_TRUE(again.ok) << (again.errors.empty() ? "" : again.errors[0]);
  auto body = [](const std::string &y) { return y.substr(y.find("\ncase:")); };
  EXPECT_EQ(body(again.resolved_yaml), body(r.resolved_yaml));
  // the section from the command line: sensors placed by fraction stay on the face
  auto s5 = load_case_text(text, "t.yaml", {"seawall.slope=vertical"});
  ASSERT_TRUE(s5.ok) << (s5.errors.empty() ? "" : s5.errors[0]);
  EXPECT_NEAR(s5.spec.probes[0].point[0], 10.9, 1e-12);
}

TEST(FlumeGeometry, BadFlumesAreRefusedWithTheKey)
{
  const std::string base = "case: {name: t}\nflume: {bed: [[0, 0], [7, 0], [15, 0.4]]}\nwater: {depth: 0.22}\nresolution: {l0: 0.01}\ntime: {end: 1}\n";
  auto bad = [&](const std::string &extra, const std::vector<std::string> &ov, const std::string &needle) {
    auto r = load_case_text(base + extra, "f.yaml", ov);
    ASSERT_FALSE(r.ok) << extra;
    bool found = false;
    for (const auto &e : r.errors) found |= e.find(needle) != std::string::npos;
    EXPECT_TRUE(found) << "wanted '" << needle << "' in: " << r.errors[0];
  };
  bad("seawall: {slope: steep}\n", {}, "seawall.slope");
  bad("wave: {type: paddle}\n", {}, "wave.height: missing required key");
  bad("wave: {type: paddle, height: 0.2}\n", {}, "H/h must be <= 0.8");
  bad("wave: {type: solitary, height: 0.05}\n", {}, "wave.crest_x");
  // the still shoreline of this bed is at x = 11.4; the wave's 1% half-length is 1.6 m
  bad("wave: {type: solitary, height: 0.05, crest_x: 10.0}\n", {}, "closer to the still shoreline");
  bad("", {"flume.bed=[[0, 0], [0, 1]]"}, "x must increase");
  bad("", {"water.depth=0.59"}, "flume.wall_height");
  bad("geometry: {walls: [], fluid: []}\n", {}, "either 'geometry' or 'flume'");
  bad("probes: [{name: f, type: force, face: seaward}]\n", {}, "unknown face");
  bad("seawall: {slope: 0.25}\nprobes: [{name: p, type: pressure, face: seaward, x: 12}]\n", {}, "is not on face");
}
