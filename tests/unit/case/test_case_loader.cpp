// Unit tests for the strict YAML case loader (cpm_case). Pure C++: no PETSc, no MPI.
#include <cpm/case/case_loader.hpp>

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

using namespace cpm::casefile;

namespace {

const std::string kFile = "cases/x.yaml";

const std::string kBase = R"(case: {name: tiny_tank}
fluid: {density: 1000, viscosity: 1.0e-6, gravity: [0, -9.81]}
geometry:
  walls:
    - {name: tank, points: [[0, 0.5], [0, 0], [1, 0], [1, 0.5]], fluid_side: left}
  fluid:
    - {box: [[0, 0], [1, 0.3]]}
resolution: {l0: 0.05}
time: {end: 0.1, dt: 0.002, mode: fixed}
probes:
  - {name: pbottom, type: pressure, point: [0.5, 0.0]}
output: {dir: out/tiny}
)";

/// A case that sets (nearly) every key to a non-default value.
const std::string kRich = R"(case: {name: rich.case-1, description: "two regions \"quoted\"\nsecond line"}
fluid: {density: 998.2, viscosity: 0.1, gravity: [0.1, -9.80665]}
geometry:
  walls:
    - {name: tank, points: [[0, 2], [0, 0], [4, 0], [4, 2]]}
    - {name: lid, points: [[0, 2], [4, 2]], fluid_side: right}
    - name: ring
      points: [[1.5, 1.5], [2.5, 1.5], [2.5, 1.8], [1.5, 1.5]]
  fluid:
    - box: [[0, 0], [1, 0.6]]
      wave: {amplitude: -0.05, mode: 3}
    - polygon: [[2, 0], [3.5, 0], [3.5, 0.5], [2.7, 0.9]]
  domain: [[-0.5, -0.5], [4.5, 3]]
resolution: {l0: 0.0123456789012345}
time: {end: 2.5, mode: adaptive, dt: 0.001, cfl: 0.3, cfl_max: 0.9, on_cfl_breach: stop}
numerics:
  weight: quartic
  support_ratio: 3.1
  density_ratio: 2.9
  arc_radius_ratio: 1.25
  wet_sector_shrink_deg: 7.5
  source: mixed
  density_weight: 0.3
  artificial_viscosity: 1.0e-5
  hyperviscosity: 2.5e-3
  surface_distance_ratio: 0.375
  regularisation_dt: 2.5e-4
  dry_wall_surface: false
  min_neighbors: 12
  rcond_min: 1.0e-4
  shifting: {enabled: false, coefficient: 0.1, max_fraction: 0.25, surface_tangential: false}
  collision: {enabled: false, distance_ratio: 0.5, restitution: 0.7, per_second: false}
  on_penetration: reflect
probes:
  - {name: front_r, type: front, direction: -x, origin: 4}
  - {name: col1, type: column_height, x: 1.7, width: 0.05}
  - {name: p1, type: pressure, point: [0.3, 0.1]}
  - {name: ke, type: kinetic_energy}
  - {name: vol, type: volume}
  - {name: slosh3, type: surface_mode, x_min: 0.5, x_max: 2.5, mode: 3}
output: {dir: "out/rich dir", snapshot_interval: 0.05, timeseries_interval: 0.001, monitor_every: 0}
petsc:
  ppe:
    ksp_type: gmres
    pc_hypre_boomeramg_agg_nl: 1
  ppe_ksp_rtol: 1.0e-8
  log_view:
  ppe_ksp_monitor: True
)";

LoadResult load(const std::string &text, const std::vector<std::string> &ov = {}) { return load_case_text(text, kFile, ov); }
LoadResult with(const std::vector<std::string> &ov) { return load(kBase, ov); }

std::string all(const LoadResult &r) {
  std::string s;
  for (const auto &e : r.errors) s += e + "\n";
  return s;
}

/// Fails unless some error message contains `needle`.
::testing::AssertionResult has_error(const LoadResult &r, const std::string &needle) {
  if (r.ok) return ::testing::AssertionFailure() << "loaded without errors, expected: " << needle;
  for (const auto &e : r.errors)
    if (e.find(needle) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "no error contains '" << needle << "'; errors:\n" << all(r);
}

std::string replace(std::string s, const std::string &from, const std::string &to) {
  const auto pos = s.find(from);
  if (pos == std::string::npos) ADD_FAILURE() << "test bug: '" << from << "' not in text";
  else s.replace(pos, from.size(), to);
  return s;
}

void expect_same(const CaseSpec &a, const CaseSpec &b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.description, b.description);
  EXPECT_EQ(a.fluid.density, b.fluid.density);
  EXPECT_EQ(a.fluid.viscosity, b.fluid.viscosity);
  EXPECT_EQ(a.fluid.gravity, b.fluid.gravity);
  ASSERT_EQ(a.geometry.walls.size(), b.geometry.walls.size());
  for (std::size_t i = 0; i < a.geometry.walls.size(); ++i) {
    EXPECT_EQ(a.geometry.walls[i].name, b.geometry.walls[i].name);
    EXPECT_EQ(a.geometry.walls[i].points, b.geometry.walls[i].points);
    EXPECT_EQ(a.geometry.walls[i].fluid_side, b.geometry.walls[i].fluid_side);
  }
  ASSERT_EQ(a.geometry.fluid.size(), b.geometry.fluid.size());
  for (std::size_t i = 0; i < a.geometry.fluid.size(); ++i) {
    const auto &x = a.geometry.fluid[i], &y = b.geometry.fluid[i];
    EXPECT_EQ(x.shape, y.shape);
    EXPECT_EQ(x.lo, y.lo);
    EXPECT_EQ(x.hi, y.hi);
    EXPECT_EQ(x.polygon, y.polygon);
    EXPECT_EQ(x.wave_amplitude, y.wave_amplitude);
    EXPECT_EQ(x.wave_mode, y.wave_mode);
  }
  EXPECT_EQ(a.geometry.domain_lo, b.geometry.domain_lo);
  EXPECT_EQ(a.geometry.domain_hi, b.geometry.domain_hi);
  EXPECT_EQ(a.geometry.domain_given, b.geometry.domain_given);
  EXPECT_EQ(a.resolution.l0, b.resolution.l0);
  EXPECT_EQ(a.time.end, b.time.end);
  EXPECT_EQ(a.time.mode, b.time.mode);
  EXPECT_EQ(a.time.dt, b.time.dt);
  EXPECT_EQ(a.time.cfl, b.time.cfl);
  EXPECT_EQ(a.time.cfl_max, b.time.cfl_max);
  EXPECT_EQ(a.time.on_cfl_breach, b.time.on_cfl_breach);
  const auto &m = a.numerics, &n = b.numerics;
  EXPECT_EQ(m.weight, n.weight);
  EXPECT_EQ(m.support_ratio, n.support_ratio);
  EXPECT_EQ(m.density_ratio, n.density_ratio);
  EXPECT_EQ(m.arc_radius_ratio, n.arc_radius_ratio);
  EXPECT_EQ(m.wet_sector_shrink_deg, n.wet_sector_shrink_deg);
  EXPECT_EQ(m.source, n.source);
  EXPECT_EQ(m.density_weight, n.density_weight);
  EXPECT_EQ(m.artificial_viscosity, n.artificial_viscosity);
  EXPECT_EQ(m.hyperviscosity, n.hyperviscosity);
  EXPECT_EQ(m.surface_distance_ratio, n.surface_distance_ratio);
  EXPECT_EQ(m.regularisation_dt, n.regularisation_dt);
  EXPECT_EQ(m.dry_wall_surface, n.dry_wall_surface);
  EXPECT_EQ(m.min_neighbors, n.min_neighbors);
  EXPECT_EQ(m.rcond_min, n.rcond_min);
  EXPECT_EQ(m.shifting.enabled, n.shifting.enabled);
  EXPECT_EQ(m.shifting.coefficient, n.shifting.coefficient);
  EXPECT_EQ(m.shifting.max_fraction, n.shifting.max_fraction);
  EXPECT_EQ(m.shifting.surface_tangential, n.shifting.surface_tangential);
  EXPECT_EQ(m.collision.enabled, n.collision.enabled);
  EXPECT_EQ(m.collision.distance_ratio, n.collision.distance_ratio);
  EXPECT_EQ(m.collision.restitution, n.collision.restitution);
  EXPECT_EQ(m.collision.per_second, n.collision.per_second);
  EXPECT_EQ(m.on_penetration, n.on_penetration);
  ASSERT_EQ(a.probes.size(), b.probes.size());
  for (std::size_t i = 0; i < a.probes.size(); ++i) {
    const auto &p = a.probes[i], &q = b.probes[i];
    EXPECT_EQ(p.type, q.type);
    EXPECT_EQ(p.name, q.name);
    EXPECT_EQ(p.point, q.point);
    EXPECT_EQ(p.x, q.x);
    EXPECT_EQ(p.width, q.width);
    EXPECT_EQ(p.direction, q.direction);
    EXPECT_EQ(p.origin, q.origin);
    EXPECT_EQ(p.x_min, q.x_min);
    EXPECT_EQ(p.x_max, q.x_max);
    EXPECT_EQ(p.mode, q.mode);
  }
  EXPECT_EQ(a.output.dir, b.output.dir);
  EXPECT_EQ(a.output.snapshot_interval, b.output.snapshot_interval);
  EXPECT_EQ(a.output.timeseries_interval, b.output.timeseries_interval);
  EXPECT_EQ(a.output.monitor_every, b.output.monitor_every);
  EXPECT_EQ(a.petsc_options, b.petsc_options);
}

/// A temporary file removed at scope exit.
struct TempFile {
  std::string path;
  explicit TempFile(const std::string &bytes) {
    char tmpl[] = "/tmp/cpm_case_test_XXXXXX";
    const int fd = mkstemp(tmpl);
    if (fd < 0) {
      ADD_FAILURE() << "mkstemp failed";
      return;
    }
    path = tmpl;
    if (!bytes.empty() && write(fd, bytes.data(), bytes.size()) != static_cast<ssize_t>(bytes.size())) ADD_FAILURE() << "write failed";
    close(fd);
  }
  ~TempFile() {
    if (!path.empty()) std::remove(path.c_str());
  }
};

} // namespace

// ---- valid cases ---------------------------------------------------------------------------------

TEST(CaseLoader, MinimalCaseLoadsWithDefaults) {
  const LoadResult r = load(kBase);
  ASSERT_TRUE(r.ok) << all(r);
  EXPECT_TRUE(r.errors.empty());
  const CaseSpec &s = r.spec;
  const CaseSpec d; // the documented defaults
  EXPECT_EQ(s.source_file, kFile);
  EXPECT_EQ(s.name, "tiny_tank");
  EXPECT_EQ(s.description, "");
  EXPECT_EQ(s.fluid.density, 1000.0);
  EXPECT_EQ(s.fluid.viscosity, 1.0e-6);
  EXPECT_EQ(s.fluid.gravity, (Point{0.0, -9.81}));
  ASSERT_EQ(s.geometry.walls.size(), 1u);
  EXPECT_EQ(s.geometry.walls[0].name, "tank");
  EXPECT_EQ(s.geometry.walls[0].points.size(), 4u);
  EXPECT_EQ(s.geometry.walls[0].points[2], (Point{1.0, 0.0}));
  EXPECT_EQ(s.geometry.walls[0].fluid_side, WallSpec::Side::left);
  ASSERT_EQ(s.geometry.fluid.size(), 1u);
  EXPECT_EQ(s.geometry.fluid[0].shape, FluidRegionSpec::Shape::box);
  EXPECT_EQ(s.geometry.fluid[0].hi, (Point{1.0, 0.3}));
  EXPECT_EQ(s.geometry.fluid[0].wave_amplitude, 0.0);
  EXPECT_EQ(s.geometry.fluid[0].wave_mode, 1);
  EXPECT_FALSE(s.geometry.domain_given);
  // default domain: bounding box of walls + fluid grown by 4 l0
  EXPECT_DOUBLE_EQ(s.geometry.domain_lo[0], -0.2);
  EXPECT_DOUBLE_EQ(s.geometry.domain_lo[1], -0.2);
  EXPECT_DOUBLE_EQ(s.geometry.domain_hi[0], 1.2);
  EXPECT_DOUBLE_EQ(s.geometry.domain_hi[1], 0.7);
  EXPECT_EQ(s.resolution.l0, 0.05);
  EXPECT_EQ(s.time.end, 0.1);
  EXPECT_EQ(s.time.dt, 0.002);
  EXPECT_EQ(s.time.mode, TimeSpec::Mode::fixed);
  EXPECT_EQ(s.time.cfl, d.time.cfl);
  EXPECT_EQ(s.time.cfl_max, d.time.cfl_max);
  EXPECT_EQ(s.time.on_cfl_breach, d.time.on_cfl_breach);
  EXPECT_EQ(s.numerics.weight, d.numerics.weight);
  EXPECT_EQ(s.numerics.support_ratio, 3.1);
  EXPECT_EQ(s.numerics.density_ratio, 2.1);
  EXPECT_EQ(s.numerics.min_neighbors, 6);
  EXPECT_EQ(s.numerics.rcond_min, 1.0e-6);
  EXPECT_TRUE(s.numerics.shifting.enabled);
  EXPECT_TRUE(s.numerics.collision.enabled);
  EXPECT_EQ(s.numerics.on_penetration, NumericsSpec::Penetration::stop);
  ASSERT_EQ(s.probes.size(), 1u);
  EXPECT_EQ(s.probes[0].name, "pbottom");
  EXPECT_EQ(s.probes[0].type, ProbeSpec::Type::pressure);
  EXPECT_EQ(s.probes[0].point, (Point{0.5, 0.0}));
  EXPECT_EQ(s.output.dir, "out/tiny");
  EXPECT_EQ(s.output.snapshot_interval, 0.0);
  EXPECT_EQ(s.output.monitor_every, 10);
  EXPECT_TRUE(s.petsc_options.empty());
  EXPECT_FALSE(r.resolved_yaml.empty());
}

TEST(CaseLoader, RichCaseLoads) {
  const LoadResult r = load(kRich);
  ASSERT_TRUE(r.ok) << all(r);
  const CaseSpec &s = r.spec;
  EXPECT_EQ(s.name, "rich.case-1");
  EXPECT_EQ(s.description, "two regions \"quoted\"\nsecond line");
  EXPECT_EQ(s.numerics.regularisation_dt, 2.5e-4);
  EXPECT_EQ(s.numerics.surface_distance_ratio, 0.375);
  EXPECT_FALSE(s.numerics.collision.per_second);
  EXPECT_EQ(s.geometry.walls[1].fluid_side, WallSpec::Side::right);
  EXPECT_EQ(s.geometry.walls[2].points.size(), 4u); // closed polyline is allowed
  EXPECT_EQ(s.geometry.fluid[0].wave_amplitude, -0.05);
  EXPECT_EQ(s.geometry.fluid[0].wave_mode, 3);
  EXPECT_EQ(s.geometry.fluid[1].shape, FluidRegionSpec::Shape::polygon);
  EXPECT_EQ(s.geometry.fluid[1].polygon.size(), 4u);
  EXPECT_TRUE(s.geometry.domain_given);
  EXPECT_EQ(s.geometry.domain_hi, (Point{4.5, 3.0}));
  EXPECT_EQ(s.time.on_cfl_breach, TimeSpec::CflBreach::stop);
  EXPECT_EQ(s.numerics.weight, NumericsSpec::Weight::quartic);
  EXPECT_EQ(s.numerics.source, NumericsSpec::Source::mixed);
  EXPECT_FALSE(s.numerics.dry_wall_surface);
  EXPECT_EQ(s.numerics.min_neighbors, 12);
  EXPECT_EQ(s.numerics.on_penetration, NumericsSpec::Penetration::reflect);
  ASSERT_EQ(s.probes.size(), 6u);
  EXPECT_EQ(s.probes[0].direction, ProbeSpec::Direction::minus_x);
  EXPECT_EQ(s.probes[0].origin, 4.0);
  EXPECT_EQ(s.probes[1].x, 1.7);
  EXPECT_EQ(s.probes[1].width, 0.05);
  EXPECT_EQ(s.probes[3].type, ProbeSpec::Type::kinetic_energy);
  EXPECT_EQ(s.probes[5].type, ProbeSpec::Type::surface_mode);
  EXPECT_EQ(s.probes[5].x_min, 0.5);
  EXPECT_EQ(s.probes[5].x_max, 2.5);
  EXPECT_EQ(s.probes[5].mode, 3);
  EXPECT_EQ(s.output.dir, "out/rich dir");
  EXPECT_EQ(s.output.monitor_every, 0);
}

TEST(CaseLoader, EmptyBlocksCountAsEmpty) {
  const LoadResult r = load(kBase + "numerics:\npetsc:\n  # ppe_ksp_type: cg\n");
  ASSERT_TRUE(r.ok) << all(r);
  EXPECT_TRUE(r.spec.petsc_options.empty());
  EXPECT_EQ(r.spec.numerics.support_ratio, 3.1);
}

TEST(CaseLoader, RangeBoundariesAreAccepted) {
  const LoadResult r = with({"time.cfl=1", "time.cfl_max=1", "numerics.support_ratio=2", "numerics.density_ratio=2",
                             "numerics.min_neighbors=60", "numerics.wet_sector_shrink_deg=45", "numerics.arc_radius_ratio=0.5",
                             "numerics.shifting.max_fraction=0.5", "numerics.collision.restitution=0", "fluid.viscosity=0",
                             "time.dt=0.1", "output.snapshot_interval=0", "output.monitor_every=0"});
  EXPECT_TRUE(r.ok) << all(r);
}

// ---- message format --------------------------------------------------------------------------------

TEST(CaseLoader, MessageFormatNamesFileAndKey) {
  const LoadResult r = load(replace(kBase, "l0: 0.05", "l0: -0.01"));
  ASSERT_FALSE(r.ok);
  ASSERT_EQ(r.errors.size(), 1u) << all(r);
  EXPECT_EQ(r.errors[0], "cases/x.yaml: resolution.l0: must be > 0, got -0.01");
}

TEST(CaseLoader, UnknownKeyListsAllowedKeys) {
  const LoadResult r = load(replace(kBase, "mode: fixed", "mode: fixed, foo: 1"));
  ASSERT_EQ(r.errors.size(), 1u) << all(r);
  EXPECT_EQ(r.errors[0], "cases/x.yaml: time.foo: unknown key (allowed: end, mode, dt, cfl, cfl_max, on_cfl_breach)");
}

TEST(CaseLoader, EnumMessageListsAllowedValues) {
  const LoadResult r = load(kBase + "numerics: {weight: gauss}\n");
  ASSERT_EQ(r.errors.size(), 1u) << all(r);
  EXPECT_EQ(r.errors[0], "cases/x.yaml: numerics.weight: unknown value 'gauss' (allowed: mps, quartic)");
}

TEST(CaseLoader, NotANumberMessage) {
  const LoadResult r = load(replace(kBase, "density: 1000", "density: abc"));
  ASSERT_EQ(r.errors.size(), 1u) << all(r);
  EXPECT_EQ(r.errors[0], "cases/x.yaml: fluid.density: expected a number, got 'abc'");
}

TEST(CaseLoader, MultipleErrorsAreAllReported) {
  std::string t = replace(kBase, "l0: 0.05", "l0: 0");
  t = replace(t, "density: 1000", "density: -1");
  t = replace(t, "mode: fixed", "mode: fixd");
  t += "bogus: 1\nnumerics: {weight: gauss, shifting: {enabled: maybe}}\n";
  const LoadResult r = load(t);
  EXPECT_GE(r.errors.size(), 6u) << all(r);
  EXPECT_TRUE(has_error(r, "resolution.l0: must be > 0, got 0"));
  EXPECT_TRUE(has_error(r, "fluid.density: must be > 0, got -1"));
  EXPECT_TRUE(has_error(r, "time.mode: unknown value 'fixd' (allowed: fixed, adaptive)"));
  EXPECT_TRUE(has_error(r, "bogus: unknown key"));
  EXPECT_TRUE(has_error(r, "numerics.weight: unknown value 'gauss'"));
  EXPECT_TRUE(has_error(r, "numerics.shifting.enabled: expected a boolean, got 'maybe' (allowed: true, false)"));
}

// ---- enum and range errors (parameterised) -------------------------------------------------------

struct BadValue {
  std::string override_;
  std::string expected;
};
void PrintTo(const BadValue &b, std::ostream *os) { *os << b.override_; }

class EnumErrors : public ::testing::TestWithParam<BadValue> {};
TEST_P(EnumErrors, Reported) { EXPECT_TRUE(has_error(with({GetParam().override_}), GetParam().expected)); }
INSTANTIATE_TEST_SUITE_P(
    CaseLoader, EnumErrors,
    ::testing::Values(BadValue{"numerics.weight=gauss", "numerics.weight: unknown value 'gauss' (allowed: mps, quartic)"},
                      BadValue{"time.mode=fix", "time.mode: unknown value 'fix' (allowed: fixed, adaptive)"},
                      BadValue{"time.on_cfl_breach=abort", "time.on_cfl_breach: unknown value 'abort' (allowed: warn, stop)"},
                      BadValue{"numerics.source=div", "numerics.source: unknown value 'div' (allowed: divergence, density, mixed)"},
                      BadValue{"numerics.on_penetration=bounce", "numerics.on_penetration: unknown value 'bounce' (allowed: stop, reflect)"},
                      BadValue{"geometry.walls.0.fluid_side=inside", "geometry.walls.0.fluid_side: unknown value 'inside' (allowed: left, right)"},
                      BadValue{"probes.0.type=presure", "probes.0.type: unknown value 'presure' (allowed: front, column_height, pressure, kinetic_energy, volume, gauge, force, overtopping, runup, surface_mode)"},
                      BadValue{"probes.0={name: f, type: front, direction: +y}", "probes.0.direction: unknown value '+y' (allowed: +x, -x)"},
                      BadValue{"numerics.weight=[mps]", "numerics.weight: expected one of mps, quartic, got a list"},
                      BadValue{"numerics.dry_wall_surface=yes", "numerics.dry_wall_surface: expected a boolean, got 'yes'"},
                      BadValue{"numerics.collision.enabled=1", "numerics.collision.enabled: expected a boolean, got '1'"}));

class RangeErrors : public ::testing::TestWithParam<BadValue> {};
TEST_P(RangeErrors, Reported) { EXPECT_TRUE(has_error(with({GetParam().override_}), GetParam().expected)); }
INSTANTIATE_TEST_SUITE_P(
    CaseLoader, RangeErrors,
    ::testing::Values(BadValue{"resolution.l0=0", "resolution.l0: must be > 0, got 0"},
                      BadValue{"time.end=0", "time.end: must be > 0, got 0"},
                      BadValue{"time.end=-1", "time.end: must be > 0, got -1"},
                      BadValue{"time.dt=0", "time.dt: must be > 0, got 0"},
                      BadValue{"time.cfl=0", "time.cfl: must be in (0, 1], got 0"},
                      BadValue{"time.cfl_max=1.5", "time.cfl_max: must be in (0, 1], got 1.5"},
                      BadValue{"fluid.density=0", "fluid.density: must be > 0, got 0"},
                      BadValue{"fluid.viscosity=-1e-6", "fluid.viscosity: must be >= 0, got -1e-6"},
                      BadValue{"numerics.support_ratio=4.5", "numerics.support_ratio: must be in [2, 4], got 4.5"},
                      BadValue{"numerics.surface_distance_ratio=-0.5", "numerics.surface_distance_ratio: must be in [0, 1], got -0.5"},
                      BadValue{"numerics.surface_distance_ratio=1.5", "numerics.surface_distance_ratio: must be in [0, 1], got 1.5"},
                      BadValue{"numerics.density_ratio=1.4", "numerics.density_ratio: must be in [1.5, 4], got 1.4"},
                      BadValue{"numerics.arc_radius_ratio=2", "numerics.arc_radius_ratio: must be in [0.5, 1.5], got 2"},
                      BadValue{"numerics.wet_sector_shrink_deg=46", "numerics.wet_sector_shrink_deg: must be in [0, 45], got 46"},
                      BadValue{"numerics.density_weight=-0.1", "numerics.density_weight: must be >= 0"},
                      BadValue{"numerics.artificial_viscosity=-1", "numerics.artificial_viscosity: must be >= 0"},
                      BadValue{"numerics.min_neighbors=4", "numerics.min_neighbors: must be in [5, 60], got 4"},
                      BadValue{"numerics.min_neighbors=6.5", "numerics.min_neighbors: expected an integer, got '6.5'"},
                      BadValue{"numerics.min_neighbors=99999999999999999999", "numerics.min_neighbors: integer out of range"},
                      BadValue{"numerics.rcond_min=1", "numerics.rcond_min: must be in (0, 1), got 1"},
                      BadValue{"numerics.rcond_min=0", "numerics.rcond_min: must be in (0, 1), got 0"},
                      BadValue{"numerics.shifting.coefficient=-1", "numerics.shifting.coefficient: must be >= 0"},
                      BadValue{"numerics.shifting.max_fraction=0.6", "numerics.shifting.max_fraction: must be in [0, 0.5], got 0.6"},
                      BadValue{"numerics.collision.distance_ratio=1", "numerics.collision.distance_ratio: must be in (0, 1), got 1"},
                      BadValue{"numerics.collision.restitution=1.1", "numerics.collision.restitution: must be in [0, 1], got 1.1"},
                      BadValue{"probes.0={name: m, type: surface_mode, x_min: 0, x_max: 1, mode: 0}", "probes.0.mode: must be in [1, 50], got 0"},
                      BadValue{"probes.0={name: m, type: surface_mode, x_min: 0, x_max: 1, mode: 1.5}", "probes.0.mode: expected an integer, got '1.5'"},
                      BadValue{"probes.0={name: m, type: surface_mode, x_min: 1, x_max: 1}", "probes.0.x_max: must be > x_min (1), got 1"},
                      BadValue{"probes.0={name: m, type: surface_mode, x_max: 1}", "probes.0.x_min: missing required key"},
                      BadValue{"probes.0={name: m, type: front, mode: 2}", "probes.0.mode: not used by probe type 'front' (allowed: name, type, direction, origin)"},
                      BadValue{"output.snapshot_interval=-1", "output.snapshot_interval: must be >= 0"},
                      BadValue{"output.timeseries_interval=-1", "output.timeseries_interval: must be >= 0"},
                      BadValue{"output.monitor_every=-1", "output.monitor_every: must be >= 0, got -1"},
                      BadValue{"output.dir=''", "output.dir: must not be empty"},
                      BadValue{"geometry.fluid.0.wave={amplitude: 0.01, mode: 0}", "geometry.fluid.0.wave.mode: must be >= 1, got 0"},
                      BadValue{"geometry.fluid.0.wave={amplitude: 0.3}", "geometry.fluid.0.wave.amplitude: |amplitude| must be < the box height 0.3"}));

class TypeErrors : public ::testing::TestWithParam<BadValue> {};
TEST_P(TypeErrors, Reported) { EXPECT_TRUE(has_error(with({GetParam().override_}), GetParam().expected)); }
INSTANTIATE_TEST_SUITE_P(
    CaseLoader, TypeErrors,
    ::testing::Values(BadValue{"fluid.density=1e999", "fluid.density: number out of range (must be a finite double), got '1e999'"},
                      BadValue{"fluid.density=nan", "fluid.density: expected a finite number, got 'nan'"},
                      BadValue{"fluid.density=.inf", "fluid.density: expected a finite number, got '.inf'"},
                      BadValue{"fluid.density=12abc", "fluid.density: expected a number, got '12abc'"},
                      BadValue{"fluid.density=0x10", "fluid.density: expected a number, got '0x10'"},
                      BadValue{"fluid.density={a: 1}", "fluid.density: expected a number, got a mapping"},
                      BadValue{"fluid.density=", "fluid.density: expected a number, got nothing (null)"},
                      BadValue{"fluid.gravity=[0, -9.81, 0]", "fluid.gravity: expected a point [x, y], got a list of 3 values"},
                      BadValue{"time=5", "time: expected a mapping, got '5'"},
                      BadValue{"case.name=[a]", "case.name: expected a string, got a list"},
                      BadValue{"case.name=tiny tank", "case.name: invalid name 'tiny tank'"},
                      BadValue{"geometry.walls=tank", "geometry.walls: expected a list, got 'tank'"}));

// ---- structure ---------------------------------------------------------------------------------

TEST(CaseLoader, UnknownKeysAtSeveralDepths) {
  std::string t = replace(kBase, "fluid_side: left}", "fluid_side: left, colour: red}");
  t = replace(t, "point: [0.5, 0.0]}", "point: [0.5, 0.0], size: 1}");
  t += "extra: 1\nnumerics: {shifting: {enable: false}}\n";
  const LoadResult r = load(t);
  EXPECT_TRUE(has_error(r, "cases/x.yaml: extra: unknown key (allowed: case, fluid, geometry, flume, seawall, water, wave, resolution, time, numerics, balance, probes, output, petsc)"));
  EXPECT_TRUE(has_error(r, "geometry.walls.0.colour: unknown key (allowed: name, points, fluid_side)"));
  EXPECT_TRUE(has_error(r, "numerics.shifting.enable: unknown key (allowed: enabled, scaling, coefficient, max_fraction, surface_tangential)"));
  EXPECT_TRUE(has_error(r, "probes.0.size: unknown key (allowed: name, type, point, face, x, fraction)"));
  EXPECT_EQ(r.errors.size(), 4u) << all(r);
}

TEST(CaseLoader, MissingRequiredKeys) {
  const LoadResult r = load("fluid: {density: 1000}\n");
  EXPECT_TRUE(has_error(r, "cases/x.yaml: case.name: missing required key"));
  EXPECT_TRUE(has_error(r, "geometry: missing required key"));
  EXPECT_TRUE(has_error(r, "resolution.l0: missing required key"));
  EXPECT_TRUE(has_error(r, "time.end: missing required key"));
  const LoadResult g = with({"geometry={}"});
  EXPECT_TRUE(has_error(g, "geometry.walls: missing required key"));
  EXPECT_TRUE(has_error(g, "geometry.fluid: missing required key"));
  EXPECT_TRUE(has_error(with({"geometry.walls=[]"}), "geometry.walls: needs at least 1 wall"));
  EXPECT_TRUE(has_error(with({"geometry.fluid=[]"}), "geometry.fluid: needs at least 1 fluid region"));
}

TEST(CaseLoader, DuplicateKeyIsAnError) {
  const LoadResult r = load(replace(kBase, "l0: 0.05}", "l0: 0.05, l0: 0.02}"));
  EXPECT_TRUE(has_error(r, "cases/x.yaml: resolution.l0: duplicate key"));
}

TEST(CaseLoader, EmptyAndNonMappingDocuments) {
  EXPECT_TRUE(has_error(load(""), "cases/x.yaml: the case file has no content"));
  EXPECT_TRUE(has_error(load("# only a comment\n\n"), "has no content"));
  const LoadResult l = load("- a\n- b\n");
  ASSERT_EQ(l.errors.size(), 1u);
  EXPECT_TRUE(has_error(l, "cases/x.yaml: the case file must be a mapping (key: value) at the top level, got a list"));
  EXPECT_TRUE(has_error(load("just text"), "must be a mapping (key: value) at the top level, got 'just text'"));
  EXPECT_TRUE(has_error(load(kBase + "---\nb: 1\n"), "contains more than one YAML document"));
}

TEST(CaseLoader, SyntaxErrorHasLineNumber) {
  const LoadResult r = load("case: {name: x}\nfluid: {density: 1000\ntime: {end: 1}\n");
  ASSERT_EQ(r.errors.size(), 1u) << all(r);
  EXPECT_EQ(r.errors[0].rfind("cases/x.yaml: line ", 0), 0u) << r.errors[0];
  EXPECT_NE(r.errors[0].find("YAML syntax error: "), std::string::npos) << r.errors[0];
  const LoadResult r2 = load("case: {name: x}\ntime:\n  end: 1\n   dt: 2\n");
  ASSERT_EQ(r2.errors.size(), 1u) << all(r2);
  EXPECT_NE(r2.errors[0].find("line 4, column"), std::string::npos) << r2.errors[0];
}

TEST(CaseLoader, InvalidTextRejectedWithoutCrash) {
  EXPECT_TRUE(has_error(load("case: {name: \xff}\n"), "cases/x.yaml: not valid UTF-8 (byte offset 13)"));
  EXPECT_TRUE(has_error(load(std::string("case: {name: a\0b}\n", 18)), "line 1, column 15: control character 0x00"));
  // alias loop and alias bombs must not hang or crash
  EXPECT_FALSE(load("a: &x [*x]\n").ok);
  EXPECT_TRUE(has_error(load(kBase + "petsc: &x {a: *x}\n"), "nested too deeply"));
  std::string bomb = "a0: &a0 [x, x]\n";
  for (int i = 1; i < 40; ++i)
    bomb += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " [*a" + std::to_string(i - 1) + ", *a" + std::to_string(i - 1) + "]\n";
  EXPECT_TRUE(has_error(load(bomb), "document too large"));
  EXPECT_TRUE(has_error(load(std::string(3000, '[')), "YAML"));
}

// ---- geometry ------------------------------------------------------------------------------------

TEST(CaseLoader, WallNeedsTwoPoints) {
  const LoadResult r = with({"geometry.walls=[{name: a, points: [[0, 0], [1, 0]]}, {name: b, points: [[0, 1]]}]"});
  EXPECT_TRUE(has_error(r, "geometry.walls.1.points: needs at least 2 points"));
}

TEST(CaseLoader, WallNamesUniqueAndPointsDistinct) {
  EXPECT_TRUE(has_error(with({"geometry.walls=[{name: a, points: [[0, 0], [1, 0]]}, {name: a, points: [[0, 1], [1, 1]]}]"}),
                        "geometry.walls.1.name: duplicate wall name 'a' (also geometry.walls.0)"));
  EXPECT_TRUE(has_error(with({"geometry.walls.0.points=[[0, 0], [1, 0], [1, 0], [1, 1]]"}),
                        "geometry.walls.0.points.2: point [1, 0] repeats the previous point"));
  EXPECT_TRUE(has_error(with({"geometry.walls.0.points.1=[0, 0, 1]"}), "geometry.walls.0.points.1: expected a point [x, y]"));
  EXPECT_TRUE(has_error(with({"geometry.walls.0.points.1.0=abc"}), "geometry.walls.0.points.1.0: expected a number, got 'abc'"));
  EXPECT_TRUE(has_error(with({"geometry.walls.0.name=''"}), "geometry.walls.0.name: must not be empty"));
}

TEST(CaseLoader, SelfIntersectingWall) {
  // a Z that crosses itself: segment 0 and segment 2 cross
  EXPECT_TRUE(has_error(with({"geometry.walls.0.points=[[0, 0], [1, 1], [1, 0], [0, 1]]"}),
                        "geometry.walls.0.points: the polyline intersects itself: segment 0"));
  // an end point touching an earlier segment counts
  EXPECT_TRUE(has_error(with({"geometry.walls.0.points=[[0, 0], [1, 0], [1, 1], [0.5, 0]]"}), "intersects itself"));
  // folding back along itself
  EXPECT_TRUE(has_error(with({"geometry.walls.0.points=[[0, 0], [1, 0], [0.5, 0]]"}), "fold back onto each other"));
  // a closed wall (first point == last point) is allowed
  EXPECT_TRUE(with({"geometry.walls.0.points=[[-1, -1], [2, -1], [2, 2], [-1, 2], [-1, -1]]"}).ok);
}

TEST(CaseLoader, FluidBoxErrors) {
  EXPECT_TRUE(has_error(with({"geometry.fluid.0.box=[[1, 0], [0, 0.3]]"}), "geometry.fluid.0.box: x1 must be > x0, got x0 = 1, x1 = 0"));
  EXPECT_TRUE(has_error(with({"geometry.fluid.0.box=[[0, 0.3], [1, 0.3]]"}), "geometry.fluid.0.box: y1 must be > y0"));
  EXPECT_TRUE(has_error(with({"geometry.fluid.0.box=[[0, 0]]"}), "geometry.fluid.0.box: expected a box [[x0, y0], [x1, y1]]"));
  EXPECT_TRUE(has_error(with({"geometry.fluid.0.polygon=[[0, 0], [1, 0], [0, 1]]"}), "give either 'box' or 'polygon', not both"));
  EXPECT_TRUE(has_error(with({"geometry.fluid.0={}"}), "geometry.fluid.0: missing 'box' or 'polygon'"));
}

TEST(CaseLoader, PolygonChecks) {
  const LoadResult ok = with({"geometry.fluid.0={polygon: [[0, 0], [1, 0], [1, 0.3], [0, 0.2]]}"});
  ASSERT_TRUE(ok.ok) << all(ok);
  EXPECT_EQ(ok.spec.geometry.fluid[0].shape, FluidRegionSpec::Shape::polygon);
  EXPECT_TRUE(has_error(with({"geometry.fluid.0={polygon: [[0, 0], [1, 0.3], [1, 0], [0, 0.3]]}"}),
                        "geometry.fluid.0.polygon: the polygon is self-intersecting: edge 0"));
  EXPECT_TRUE(has_error(with({"geometry.fluid.0={polygon: [[0, 0], [0.5, 0], [1, 0]]}"}), "geometry.fluid.0.polygon: "));
  EXPECT_TRUE(has_error(with({"geometry.fluid.0={polygon: [[0, 0], [1, 0]]}"}), "geometry.fluid.0.polygon: needs at least 3 points"));
  EXPECT_TRUE(has_error(with({"geometry.fluid.0={polygon: [[0, 0], [1, 0], [1, 1], [0, 0]]}"}), "the last point repeats the first"));
  EXPECT_TRUE(has_error(with({"geometry.fluid.0={polygon: [[0, 0], [1, 0], [1, 0.3]], wave: {amplitude: 0.1}}"}),
                        "geometry.fluid.0.wave: only allowed for a 'box' region"));
}

TEST(CaseLoader, ZeroAreaPolygon) {
  // collinear points that do not fold back: still zero area (reported as fold/zero area)
  const LoadResult r = with({"geometry.fluid.0={polygon: [[0, 0], [1, 0], [2, 0]]}"});
  ASSERT_FALSE(r.ok);
  EXPECT_TRUE(has_error(r, "geometry.fluid.0.polygon"));
}

TEST(CaseLoader, L0TooLarge) {
  const LoadResult r = with({"resolution.l0=0.15"});
  ASSERT_EQ(r.errors.size(), 1u) << all(r);
  EXPECT_EQ(r.errors[0], "-set resolution.l0=0.15: resolution.l0: l0 too large for the geometry: fluid region 0 is 1 x 0.3 m "
                         "(l0 must be < 0.15), got 0.15");
  EXPECT_TRUE(with({"resolution.l0=0.149"}).ok);
}

TEST(CaseLoader, DomainChecks) {
  const LoadResult ok = with({"geometry.domain=[[-1, -1], [2, 2]]"});
  ASSERT_TRUE(ok.ok) << all(ok);
  EXPECT_TRUE(ok.spec.geometry.domain_given);
  EXPECT_EQ(ok.spec.geometry.domain_lo, (Point{-1, -1}));
  EXPECT_EQ(ok.spec.geometry.domain_hi, (Point{2, 2}));
  EXPECT_TRUE(has_error(with({"geometry.domain=[[0, 0], [0.5, 1]]"}),
                        "-set geometry.domain=[[0, 0], [0.5, 1]]: geometry.fluid.0: fluid region 0"));
  EXPECT_TRUE(has_error(with({"geometry.domain=[[0, 0], [0.5, 1]]"}), "does not lie inside geometry.domain"));
  EXPECT_TRUE(has_error(with({"geometry.domain=[[1, 0], [0, 1]]"}), "geometry.domain: x1 must be > x0"));
  // the wave crest must fit too
  EXPECT_TRUE(has_error(with({"geometry.domain=[[0, 0], [1, 0.35]]", "geometry.fluid.0.wave.amplitude=0.1"}), "does not lie inside"));
}

// ---- time --------------------------------------------------------------------------------------------

TEST(CaseLoader, DtMustNotExceedEnd) {
  EXPECT_TRUE(has_error(with({"time.dt=0.2"}), "-set time.dt=0.2: time.dt: must be <= time.end (0.1), got 0.2"));
  // the default dt (5e-4) against a very short run
  const LoadResult r = load(replace(kBase, "time: {end: 0.1, dt: 0.002, mode: fixed}", "time: {end: 0.0001}"));
  EXPECT_TRUE(has_error(r, "cases/x.yaml: time.dt: must be <= time.end (0.0001), got 0.0005 (the default; set time.dt)"));
}

TEST(CaseLoader, DensityRatioBoundedBySupportRatio) {
  EXPECT_TRUE(has_error(with({"numerics.support_ratio=2.2", "numerics.density_ratio=2.5"}),
                        "numerics.density_ratio: must be in [1.5, support_ratio = 2.2], got 2.5"));
  EXPECT_TRUE(has_error(with({"numerics.support_ratio=2.0"}), "numerics.density_ratio: must be in [1.5, support_ratio = 2]"));
}

// ---- probes --------------------------------------------------------------------------------------

TEST(CaseLoader, ProbeRequiredKeys) {
  EXPECT_TRUE(has_error(with({"probes.0={name: p}"}), "probes.0.type: missing required key"));
  EXPECT_TRUE(has_error(with({"probes.0={type: volume}"}), "probes.0.name: missing required key"));
  EXPECT_TRUE(has_error(with({"probes.0={name: p, type: pressure}"}), "probes.0.point: missing required key"));
  EXPECT_TRUE(has_error(with({"probes.0={name: c, type: column_height}"}), "probes.0.x: missing required key"));
  EXPECT_TRUE(has_error(with({"probes.0=5"}), "probes.0: expected a mapping"));
}

TEST(CaseLoader, ProbeKeysMustBelongToType) {
  EXPECT_TRUE(has_error(with({"probes.0={name: f, type: front, x: 1}"}),
                        "probes.0.x: not used by probe type 'front' (allowed: name, type, direction, origin)"));
  EXPECT_TRUE(has_error(with({"probes.0={name: v, type: volume, point: [0, 0]}"}), "probes.0.point: not used by probe type 'volume'"));
  EXPECT_TRUE(has_error(with({"probes.0={name: c, type: column_height, x: 0.5, width: -1}"}), "probes.0.width: must be >= 0"));
  const LoadResult f = with({"probes.0={name: f, type: front}"});
  ASSERT_TRUE(f.ok) << all(f);
  EXPECT_EQ(f.spec.probes[0].direction, ProbeSpec::Direction::plus_x);
  EXPECT_EQ(f.spec.probes[0].origin, 0.0);
}

TEST(CaseLoader, ProbeNames) {
  const std::string t = replace(kBase, "point: [0.5, 0.0]}", "point: [0.5, 0.0]}\n  - {name: pbottom, type: volume}");
  EXPECT_TRUE(has_error(load(t), "cases/x.yaml: probes.1.name: duplicate probe name 'pbottom' (also probes.0)"));
  EXPECT_TRUE(has_error(with({"probes.0.name=p.1"}), "probes.0.name: invalid probe name 'p.1'"));
}

TEST(CaseLoader, ProbeOutsideDomain) {
  EXPECT_TRUE(has_error(with({"geometry.domain=[[-0.1, -0.1], [1.1, 0.6]]", "probes.0.point=[2, 0]"}),
                        "-set probes.0.point=[2, 0]: probes.0.point: probe 'pbottom' lies outside the domain"));
  EXPECT_TRUE(has_error(with({"geometry.domain=[[-0.1, -0.1], [1.1, 0.6]]", "probes.0={name: c, type: column_height, x: -3}"}),
                        "probes.0.x: probe 'c' lies outside the domain"));
  // without a domain nothing is checked
  EXPECT_TRUE(with({"probes.0.point=[2, 0]"}).ok);
}

// ---- overrides -------------------------------------------------------------------------------------

TEST(CaseLoader, OverrideScalar) {
  const LoadResult r = with({"time.end=2", "fluid.density=998.5", "case.description=hello world"});
  ASSERT_TRUE(r.ok) << all(r);
  EXPECT_EQ(r.spec.time.end, 2.0);
  EXPECT_EQ(r.spec.fluid.density, 998.5);
  EXPECT_EQ(r.spec.description, "hello world");
}

TEST(CaseLoader, OverrideCreatesNestedMappings) {
  const LoadResult r = with({"numerics.shifting.enabled=false", "petsc.ppe.ksp_type=cg"});
  ASSERT_TRUE(r.ok) << all(r);
  EXPECT_FALSE(r.spec.numerics.shifting.enabled);
  ASSERT_EQ(r.spec.petsc_options.size(), 1u);
  EXPECT_EQ(r.spec.petsc_options[0], (std::pair<std::string, std::string>{"-ppe_ksp_type", "cg"}));
}

TEST(CaseLoader, OverrideListIndexAndYamlValue) {
  const LoadResult r = with({"probes.0.point=[0.25, 0.1]", "geometry.walls.0.points.0=[0, 0.6]", "geometry.domain=[[0,0],[1,1]]"});
  ASSERT_TRUE(r.ok) << all(r);
  EXPECT_EQ(r.spec.probes[0].point, (Point{0.25, 0.1}));
  EXPECT_EQ(r.spec.geometry.walls[0].points[0], (Point{0.0, 0.6}));
  EXPECT_TRUE(r.spec.geometry.domain_given);
  EXPECT_EQ(r.spec.geometry.domain_hi, (Point{1.0, 1.0}));
}

TEST(CaseLoader, OverrideBadIndex) {
  const LoadResult r = with({"probes.3.x=1"});
  ASSERT_EQ(r.errors.size(), 1u) << all(r);
  EXPECT_EQ(r.errors[0], "-set probes.3.x=1: probes.3: index 3 out of range (probes has 1 element)");
  EXPECT_TRUE(has_error(with({"probes.first.x=1"}), "-set probes.first.x=1: probes.first: 'first' is not a list index"));
}

TEST(CaseLoader, OverrideBadSyntax) {
  EXPECT_TRUE(has_error(with({"time.end"}), "-set time.end: expected key.path=value (no '=' found)"));
  EXPECT_TRUE(has_error(with({"=1"}), "-set =1: empty key path"));
  EXPECT_TRUE(has_error(with({"time..end=1"}), "-set time..end=1: time..end: empty component in key path"));
  EXPECT_TRUE(has_error(with({"geometry.domain=[[0,0],[1,1]"}), "-set geometry.domain=[[0,0],[1,1]: geometry.domain: line 1, column"));
  EXPECT_TRUE(has_error(with({"fluid.density.x=1"}), "-set fluid.density.x=1: fluid.density: is a single value ('1000')"));
}

TEST(CaseLoader, OverrideUnknownKeyNamesTheOverride) {
  const LoadResult r = with({"time.ende=2"});
  ASSERT_EQ(r.errors.size(), 1u) << all(r);
  EXPECT_EQ(r.errors[0], "-set time.ende=2: time.ende: unknown key (allowed: end, mode, dt, cfl, cfl_max, on_cfl_breach)");
  EXPECT_TRUE(has_error(with({"numerix.weight=mps"}), "-set numerix.weight=mps: numerix: unknown key"));
}

TEST(CaseLoader, OverridesApplyInOrder) {
  const LoadResult r = with({"time.end=2", "time.end=3"});
  ASSERT_TRUE(r.ok) << all(r);
  EXPECT_EQ(r.spec.time.end, 3.0);
  // a value split at the first '=' keeps later '=' characters
  const LoadResult d = with({"case.description=a=b"});
  ASSERT_TRUE(d.ok) << all(d);
  EXPECT_EQ(d.spec.description, "a=b");
}

// ---- petsc -------------------------------------------------------------------------------------------

TEST(CaseLoader, PetscFlattening) {
  const LoadResult r = load(kBase + "petsc: {ppe: {ksp_type: gmres, pc_hypre_boomeramg_agg_nl: 1}, ppe_ksp_rtol: 1.0e-8, "
                                    "log_view: , flag: ~, mon: True, quiet: false, -ksp_view: \"::ascii_info\"}\n");
  ASSERT_TRUE(r.ok) << all(r);
  const std::vector<std::pair<std::string, std::string>> expect = {
      {"-ppe_ksp_type", "gmres"}, {"-ppe_pc_hypre_boomeramg_agg_nl", "1"}, {"-ppe_ksp_rtol", "1.0e-8"}, {"-log_view", ""},
      {"-flag", ""},              {"-mon", "true"},                        {"-quiet", "false"},          {"-ksp_view", "::ascii_info"}};
  EXPECT_EQ(r.spec.petsc_options, expect);
}

TEST(CaseLoader, PetscErrors) {
  EXPECT_TRUE(has_error(load(kBase + "petsc: {ppe: {ksp_type: [gmres, cg]}}\n"), "cases/x.yaml: petsc.ppe.ksp_type: a list is not allowed"));
  EXPECT_TRUE(has_error(load(kBase + "petsc: [a]\n"), "petsc: expected a mapping of PETSc options, got a list"));
  EXPECT_TRUE(has_error(load(kBase + "petsc: {ppe: {ksp_type: cg}, ppe_ksp_type: gmres}\n"),
                        "petsc.ppe_ksp_type: option -ppe_ksp_type is given twice (also as petsc.ppe.ksp_type)"));
  EXPECT_TRUE(has_error(load(kBase + "petsc: {\"bad name\": 1}\n"), "petsc.bad name: invalid PETSc option name"));
}

// ---- to_yaml -----------------------------------------------------------------------------------------

TEST(CaseLoader, RoundTripMinimal) {
  const LoadResult a = load(kBase);
  ASSERT_TRUE(a.ok) << all(a);
  EXPECT_EQ(a.resolved_yaml, to_yaml(a.spec));
  const LoadResult b = load_case_text(a.resolved_yaml, kFile, {});
  ASSERT_TRUE(b.ok) << all(b) << a.resolved_yaml;
  expect_same(a.spec, b.spec);
  EXPECT_EQ(b.resolved_yaml, a.resolved_yaml); // a fixed point
}

TEST(CaseLoader, RoundTripRich) {
  const LoadResult a = load(kRich, {"time.dt=0.1234567890123456789", "fluid.gravity=[1e-300, -3.3333333333333335]"});
  ASSERT_TRUE(a.ok) << all(a);
  const LoadResult b = load_case_text(a.resolved_yaml, kFile, {});
  ASSERT_TRUE(b.ok) << all(b) << a.resolved_yaml;
  expect_same(a.spec, b.spec);
  EXPECT_EQ(b.spec.source_file, kFile);
}

TEST(CaseLoader, ResolvedYamlListsEveryKey) {
  const LoadResult a = load(kBase);
  ASSERT_TRUE(a.ok);
  for (const char *key : {"description:", "cfl_max:", "on_cfl_breach:", "wet_sector_shrink_deg:", "surface_tangential:", "restitution:", "per_second:",
                          "on_penetration:", "timeseries_interval:", "monitor_every:", "fluid_side:", "wave:", "petsc:"})
    EXPECT_NE(a.resolved_yaml.find(key), std::string::npos) << key;
}

TEST(CaseLoader, RandomMutationsNeverCrashAndRoundTrip) {
  // a tiny in-process fuzzer: mutate the valid cases; whatever loads must round-trip exactly
  std::mt19937 rng(12345);
  const std::string alphabet = "{}[],:- \n#&*!|>'\"%@`0123456789.eE+abcxyz_~";
  int loaded = 0;
  for (int iter = 0; iter < 3000; ++iter) {
    std::string t = (iter % 2) ? kRich : kBase;
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits; ++e) {
      const std::size_t pos = rng() % t.size();
      switch (rng() % 3) {
      case 0: t[pos] = alphabet[rng() % alphabet.size()]; break;
      case 1: t.insert(pos, 1, alphabet[rng() % alphabet.size()]); break;
      default: t.erase(pos, 1 + rng() % 8); break;
      }
      if (t.empty()) t = "x";
    }
    const LoadResult a = load_case_text(t, kFile, {});
    EXPECT_EQ(a.ok, a.errors.empty());
    if (!a.ok) continue;
    ++loaded;
    const LoadResult b = load_case_text(a.resolved_yaml, kFile, {});
    ASSERT_TRUE(b.ok) << "input:\n" << t << "\nresolved:\n" << a.resolved_yaml << "\nerrors:\n" << all(b);
    expect_same(a.spec, b.spec);
  }
  EXPECT_GT(loaded, 10);
}

// ---- read_case_file ------------------------------------------------------------------------------

TEST(ReadCaseFile, ReadsValidFile) {
  TempFile f(kBase);
  std::string text, error;
  ASSERT_TRUE(read_case_file(f.path, &text, &error)) << error;
  EXPECT_EQ(text, kBase);
  EXPECT_TRUE(load_case_text(text, f.path, {}).ok);
}

TEST(ReadCaseFile, MissingFile) {
  std::string text, error;
  EXPECT_FALSE(read_case_file("/nonexistent/dir/case.yaml", &text, &error));
  EXPECT_EQ(error, "cannot read case file '/nonexistent/dir/case.yaml': No such file or directory");
  EXPECT_FALSE(read_case_file("/tmp", &text, &error));
  EXPECT_NE(error.find("Is a directory"), std::string::npos) << error;
}

TEST(ReadCaseFile, EmptyFile) {
  TempFile f("");
  std::string text, error;
  EXPECT_FALSE(read_case_file(f.path, &text, &error));
  EXPECT_EQ(error, "case file '" + f.path + "' is empty");
}

TEST(ReadCaseFile, InvalidUtf8) {
  TempFile f("case: {name: a}\n# caf\xc3\xa9 ok\n\xff\xfe bad\n");
  std::string text, error;
  EXPECT_FALSE(read_case_file(f.path, &text, &error));
  EXPECT_EQ(error, "case file '" + f.path + "' is not valid UTF-8 (byte offset 27)");
  TempFile overlong("a: \xc0\xaf\n");
  EXPECT_FALSE(read_case_file(overlong.path, &text, &error));
  EXPECT_NE(error.find("byte offset 3"), std::string::npos) << error;
}

TEST(ReadCaseFile, TooLarge) {
  TempFile f(std::string((4u << 20) + 1, '#'));
  std::string text, error;
  EXPECT_FALSE(read_case_file(f.path, &text, &error));
  EXPECT_NE(error.find("too large"), std::string::npos) << error;
}

TEST(CaseLoader, EveryShippedCaseLoads)
{
  // a case file in cases/ that a user runs must load as shipped, at its own defaults (the
  // run-up case once asked for a crest closer to the flume's start than its wave's half-length)
  std::size_t n = 0;
  for (const auto &e : std::filesystem::directory_iterator(CPM_CASES_DIR)) {
    if (e.path().extension() != ".yaml") continue;
    std::ifstream in(e.path());
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto r = load_case_text(text, e.path().string(), {});
    EXPECT_TRUE(r.ok) << (r.errors.empty() ? e.path().string() : r.errors[0]);
    ++n;
  }
  EXPECT_GE(n, 15u); // t1-t9, the direct starts, the tanks, the dam break, the run-up and the vertical wall
}
