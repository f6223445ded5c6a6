/// \file flume_geometry.cpp
/// \brief Seawall section construction and flume expansion into walls, fluid and faces.
#include <cpm/case/flume_geometry.hpp>
#include <cpm/wave/solitary.hpp>
#include <algorithm>
#include <cmath>
#include <sstream>

namespace cpm::casefile {

namespace {
std::string f2s(double v)
{
  std::ostringstream o;
  o.precision(6);
  o << v;
  return o.str();
}

/// First intersection, scanning the bed from x_start in direction dir (+1/-1), of the bed with the
/// line z = z0 + m (x - x0). Returns false if none.
bool hit_bed(const std::vector<Point> &bed, double x0, double z0, double m, double x_start, int dir, Point *hit)
{
  auto gap = [&](double x) { return profile_height(bed, x) - (z0 + m * (x - x0)); };
  std::vector<double> xs;
  for (const auto &p : bed) xs.push_back(p[0]);
  xs.push_back(x_start);
  std::sort(xs.begin(), xs.end());
  xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
  // walk the breakpoints from x_start in the given direction; the gap is linear between them
  std::vector<double> walk;
  for (double x : xs)
    if ((dir > 0 && x >= x_start) || (dir < 0 && x <= x_start)) walk.push_back(x);
  if (dir < 0) std::reverse(walk.begin(), walk.end());
  for (std::size_t i = 0; i + 1 < walk.size(); ++i) {
    const double a = walk[i], b = walk[i + 1], ga = gap(a), gb = gap(b);
    if (ga == 0) {
      *hit = {a, profile_height(bed, a)};
      return true;
    }
    if ((ga < 0) != (gb < 0) || gb == 0) {
      const double x = a + (b - a) * ga / (ga - gb);
      *hit = {x, z0 + m * (x - x0)};
      return true;
    }
  }
  return false;
}
} // namespace

double profile_height(const std::vector<Point> &p, double x)
{
  if (p.empty()) return 0.0;
  if (x <= p.front()[0]) return p.front()[1];
  if (x >= p.back()[0]) return p.back()[1];
  double z = p.front()[1];
  for (std::size_t i = 0; i + 1 < p.size(); ++i) {
    const double a = p[i][0], b = p[i + 1][0];
    if (x < a || x > b) continue;
    if (b == a) {
      z = std::max(p[i][1], p[i + 1][1]);
      continue; // a vertical step: keep its top, and a later segment may start here too
    }
    const double zi = p[i][1] + (p[i + 1][1] - p[i][1]) * (x - a) / (b - a);
    z = (x == a && i > 0) ? std::max(z, zi) : zi;
    if (x < b) return z;
  }
  return z;
}

bool seawall_profile(const FlumeSpec &f, std::vector<Point> *profile, std::vector<FaceSpec> *faces, std::string *why)
{
  const auto &sw = f.seawall;
  profile->clear();
  faces->clear();
  if (sw.type == SeawallSpec::Type::none) {
    *profile = f.bed;
    return true;
  }
  std::vector<Point> wall; // toe ... heel
  std::size_t i_crest0 = 0, i_crest1 = 0;
  if (sw.type == SeawallSpec::Type::section) {
    const Point p3 = sw.crest, p4{sw.crest[0] + sw.crest_width, sw.crest[1]};
    if (!(p3[1] > profile_height(f.bed, p3[0]))) {
      *why = "seawall.crest " + f2s(p3[1]) + " m is not above the bed (" + f2s(profile_height(f.bed, p3[0])) + " m at x = " + f2s(p3[0]) + ")";
      return false;
    }
    Point p5;
    if (!hit_bed(f.bed, p4[0], p4[1], -1.0 / sw.lee_run, p4[0], +1, &p5)) {
      *why = "the lee face 1:" + f2s(sw.lee_run) + " from the crest (" + f2s(p4[0]) + ", " + f2s(p4[1]) + ") never meets the bed before the end wall";
      return false;
    }
    Point p2;
    std::vector<Point> toe;
    if (sw.vertical) {
      p2 = {p3[0], profile_height(f.bed, p3[0])};
      toe = {p2};
    } else if (sw.toe == SeawallSpec::Toe::bed) {
      if (!hit_bed(f.bed, p3[0], p3[1], sw.slope, p3[0], -1, &p2)) {
        *why = "the seaward face of slope " + f2s(sw.slope) + " from the crest never meets the bed";
        return false;
      }
      toe = {p2};
    } else {
      // the toe at z = toe_level: where the bed is higher there, the seawall stands on a
      // platform cut down to toe_level from where the bed crosses it; where lower, on a step
      p2 = {p3[0] - (p3[1] - sw.toe_level) / sw.slope, sw.toe_level};
      const double zb = profile_height(f.bed, p2[0]);
      Point cut;
      if (zb > p2[1] + 1e-9) {
        if (!hit_bed(f.bed, p2[0], sw.toe_level, 0.0, p2[0], -1, &cut)) {
          *why = "seawall.toe_level " + f2s(sw.toe_level) + " is below the whole bed seaward of the toe";
          return false;
        }
        toe = {cut, p2};
      } else {
        toe = {{p2[0], zb}};
        if (p2[1] - zb > 1e-9) toe.push_back(p2);
      }
    }
    wall = toe;
    i_crest0 = wall.size();
    wall.push_back(p3);
    wall.push_back(p4);
    i_crest1 = wall.size() - 1;
    wall.push_back(p5);
  } else {
    wall = sw.points;
    const double top = std::max_element(wall.begin(), wall.end(), [](const Point &a, const Point &b) { return a[1] < b[1]; })->operator[](1);
    i_crest0 = wall.size(), i_crest1 = 0;
    for (std::size_t i = 0; i < wall.size(); ++i)
      if (wall[i][1] >= top - 1e-12) i_crest0 = std::min(i_crest0, i), i_crest1 = i;
    for (const Point *p : {&wall.front(), &wall.back()})
      if (std::fabs(profile_height(f.bed, (*p)[0]) - (*p)[1]) > 1e-6) {
        *why = "seawall.points: the polyline must start and end on the bed; (" + f2s((*p)[0]) + ", " + f2s((*p)[1]) + ") is " +
               f2s((*p)[1] - profile_height(f.bed, (*p)[0])) + " m off it";
        return false;
      }
    for (std::size_t i = 1; i < wall.size(); ++i)
      if (wall[i][0] < wall[i - 1][0]) {
        *why = "seawall.points: x must not decrease along the polyline (point " + std::to_string(i) + ")";
        return false;
      }
  }
  const double x_toe = wall.front()[0], x_heel = wall.back()[0];
  if (!(x_toe > f.bed.front()[0]) || !(x_heel < f.bed.back()[0])) {
    *why = "the seawall (x from " + f2s(x_toe) + " to " + f2s(x_heel) + ") must lie strictly inside the flume (x from " + f2s(f.bed.front()[0]) + " to " +
           f2s(f.bed.back()[0]) + ")";
    return false;
  }
  for (const auto &p : f.bed)
    if (p[0] < x_toe) profile->push_back(p);
  for (const auto &p : wall) profile->push_back(p);
  for (const auto &p : f.bed)
    if (p[0] > x_heel) profile->push_back(p);
  faces->push_back({"seaward", std::vector<Point>(wall.begin(), wall.begin() + i_crest0 + 1)});
  faces->push_back({"crest", std::vector<Point>(wall.begin() + i_crest0, wall.begin() + i_crest1 + 1)});
  faces->push_back({"lee", std::vector<Point>(wall.begin() + i_crest1, wall.end())});
  // a vertical toe step shows as a leading vertical segment; the seaward face starts at the bed
  return true;
}

double shoreline_x(const std::vector<Point> &p, double level, double x_from)
{
  for (std::size_t i = 0; i + 1 < p.size(); ++i) {
    const double a = p[i][0], b = p[i + 1][0];
    if (b < x_from) continue;
    if (p[i][1] >= level && a >= x_from) return a;
    if (p[i + 1][1] >= level) {
      if (b == a) return a;
      const double x = a + (b - a) * (level - p[i][1]) / (p[i + 1][1] - p[i][1]);
      return std::max(x, x_from);
    }
  }
  return p.back()[0];
}

double direct_fill_cut(double eta, double l0) { return eta + 0.5 * l0; }

// the 1e-9 keeps a row exactly at the cut, as the fill's point-in-polygon test does
double direct_fill_rise(double eta, double l0) { return l0 * std::floor(direct_fill_cut(eta, l0) / l0 + 1e-9); }

bool expand_flume(CaseSpec &s, std::string *why)
{
  FlumeSpec &f = s.flume;
  GeometrySpec &g = s.geometry;
  const double l0 = s.resolution.l0, h0 = f.depth;
  if (!seawall_profile(f, &f.profile, &g.faces, why)) return false;
  const auto &prof = f.profile;
  const double x0 = prof.front()[0], z0 = prof.front()[1], x_end = prof.back()[0];
  {
    // before anything is sampled at l0/4 along the flume: at a tiny l0 that alone took minutes
    // and gigabytes (found by the fuzzer); the bound is the loader's particle limit
    double zlo = z0;
    for (const auto &p : prof) zlo = std::min(zlo, p[1]);
    const double n = (x_end - x0) * (h0 - zlo) / (l0 * l0);
    if (!(n <= kMaxFluidParticles)) {
      *why = "about " + f2s(n) + " fluid particles at resolution.l0 = " + f2s(l0) + " (the water's bounding box): more than the 2^31 - 1 rows PETSc's 32-bit indices allow";
      return false;
    }
  }
  if (!(h0 > z0 + 2 * l0)) {
    *why = "water.depth " + f2s(h0) + " leaves less than 2 l0 of water at the paddle (bed at z = " + f2s(z0) + ")";
    return false;
  }
  if (!(f.wall_height > h0 + 2 * l0)) {
    *why = "flume.wall_height " + f2s(f.wall_height) + " must be above water.depth + 2 l0 = " + f2s(h0 + 2 * l0);
    return false;
  }
  if (profile_height(prof, x_end) >= f.wall_height) {
    *why = "flume.wall_height " + f2s(f.wall_height) + " must be above the bed at the end wall (" + f2s(profile_height(prof, x_end)) + ")";
    return false;
  }
  g.walls.clear();
  g.fluid.clear();
  // The paddle is its own wall (body 1) ending 0.55 l0 above the bed, so it slides over the bed
  // particles without ever meeting one; the bed runs 3 l0 behind it to close the corner under
  // its dummies. Without a paddle the start wall is part of the bed polyline.
  WallSpec bed{"bed", {}, WallSpec::Side::left, 0};
  if (s.wave.type == WaveSpec::Type::paddle) {
    bed.points.push_back({x0 - 3 * l0, z0});
  } else {
    bed.points.push_back({x0, f.wall_height});
  }
  for (const auto &p : prof)
    if (bed.points.empty() || p != bed.points.back()) bed.points.push_back(p);
  bed.points.push_back({x_end, f.wall_height});
  g.walls.push_back(bed);
  if (s.wave.type == WaveSpec::Type::paddle) g.walls.push_back({"paddle", {{x0, f.wall_height}, {x0, z0 + 0.55 * l0}}, WallSpec::Side::left, 1});

  // still water from the start to the shoreline, with a lattice row exactly at the still level;
  // a direct solitary wave raises the top to the row nearest h0 + eta (direct_fill_cut): the water
  // missing from a fill cut at h0 + eta was drawn from behind the crest as the wave formed
  FluidRegionSpec r;
  r.shape = FluidRegionSpec::Shape::polygon;
  r.from_flume = true;
  r.lattice_origin = {x0, h0 - std::floor((h0 - z0) / l0) * l0};
  const bool direct = s.wave.type == WaveSpec::Type::solitary;
  const wave::SolitaryWave sol(s.wave.height, h0 - z0, std::fabs(s.fluid.gravity[1]));
  auto surface = [&](double x) { return h0 + (direct ? direct_fill_cut(sol.eta(x, s.wave.crest_x), l0) : 0.0) + 1e-9 * l0; };
  // the shoreline of the still level, for the wave too: the wave stands far seaward of it, and
  // with zero freeboard its tail's 1e-8 m over the crest once let the water run over the crest
  // and flood the lee side
  const double xs = shoreline_x(prof, h0, x0), dx = 0.25 * l0;
  if (!(xs > x0 + 2 * l0)) {
    *why = "water.depth " + f2s(h0) + " leaves no water in the flume";
    return false;
  }
  // A vertical face at the shoreline (a vertical seawall) rises through the surface: its foot is
  // under water and the water ends at the surface against it. Taking the face's top as the
  // shoreline's corner drew the bed to the crest in one straight line, which left the water over
  // the beach out and put a wedge above the still level at the face.
  double zs = profile_height(prof, xs);
  for (const auto &p : prof)
    if (p[0] == xs && p[1] < surface(xs)) zs = std::min(zs, surface(xs));
  for (const auto &p : prof)
    if (p[0] < xs || (p[0] == xs && p[1] < zs)) r.polygon.push_back(p);
  r.polygon.push_back({xs, zs});
  for (double x = xs - dx; x > x0; x -= dx) r.polygon.push_back({x, std::max(surface(x), profile_height(prof, x))});
  r.polygon.push_back({x0, surface(x0)});
  g.fluid.push_back(r);

  const double top = f.wall_height + (direct ? s.wave.height : 0.0);
  g.domain_lo = {x0 - 4 * l0 - (s.wave.type == WaveSpec::Type::paddle ? 3 * l0 : 0.0), std::min(z0, 0.0) - 4 * l0};
  for (const auto &p : prof) g.domain_lo[1] = std::min(g.domain_lo[1], p[1] - 4 * l0);
  g.domain_hi = {x_end + 4 * l0, top + 4 * l0};
  g.domain_given = true;
  if (direct) {
    const double half = sol.half_length(0.01);
    if (s.wave.crest_x - half < x0) {
      *why = "wave.crest_x " + f2s(s.wave.crest_x) + " is closer to the start of the flume than the wave's half-length " + f2s(half) +
             " m (eta > 1% H there); move the crest or start the flume further seaward";
      return false;
    }
    // the fill ends at the still shoreline, so a tail still standing there would be cut off
    if (s.wave.crest_x + half > xs) {
      *why = "wave.crest_x " + f2s(s.wave.crest_x) + " is closer to the still shoreline (x = " + f2s(xs) + ") than the wave's half-length " +
             f2s(half) + " m (eta > 1% H there); move the crest seaward";
      return false;
    }
  }
  return true;
}

} // namespace cpm::casefile
