/// \file particle_generation.cpp
/// \brief Wall, dummy and fluid particle generation from polylines and regions.
#include <cpm/geometry/particle_generation.hpp>
#include <cpm/wave/solitary.hpp>
#include <algorithm>
#include <cmath>
#include <random>
#include <unordered_map>

namespace cpm::geometry {

using casefile::Point;

std::vector<Segment> wall_segments(const casefile::GeometrySpec &g)
{
  std::vector<Segment> s;
  for (const auto &w : g.walls)
    for (std::size_t k = 0; k + 1 < w.points.size(); ++k) {
      const Real dx = w.points[k + 1][0] - w.points[k][0], dy = w.points[k + 1][1] - w.points[k][1], L = std::hypot(dx, dy);
      const Real sign = w.fluid_side == casefile::WallSpec::Side::left ? 1.0 : -1.0;
      s.push_back({w.points[k][0], w.points[k][1], w.points[k + 1][0], w.points[k + 1][1], w.body, -sign * dy / L, sign * dx / L});
    }
  return s;
}

Real distance_to_segment(const Segment &s, Real x, Real y) noexcept
{
  const Real dx = s.bx - s.ax, dy = s.by - s.ay, L2 = dx * dx + dy * dy;
  Real t = L2 > 0 ? ((x - s.ax) * dx + (y - s.ay) * dy) / L2 : 0;
  t = std::clamp(t, Real(0), Real(1));
  return std::hypot(x - (s.ax + t * dx), y - (s.ay + t * dy));
}

bool crosses(const Segment &s, Real x0, Real y0, Real x1, Real y1) noexcept
{
  auto orient = [](Real ax, Real ay, Real bx, Real by, Real cx, Real cy) { return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax); };
  const Real d1 = orient(s.ax, s.ay, s.bx, s.by, x0, y0), d2 = orient(s.ax, s.ay, s.bx, s.by, x1, y1);
  const Real d3 = orient(x0, y0, x1, y1, s.ax, s.ay), d4 = orient(x0, y0, x1, y1, s.bx, s.by);
  return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
}

bool inside_polygon(const std::vector<Point> &poly, Real x, Real y) noexcept
{
  bool in = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Real xi = poly[i][0], yi = poly[i][1], xj = poly[j][0], yj = poly[j][1];
    if ((yi > y) != (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi) in = !in;
  }
  return in;
}

Real lattice_number_density(Real l0, Real radius)
{
  Real n0 = 0;
  const int m = (int)std::ceil(radius / l0);
  for (int i = -m; i <= m; ++i)
    for (int j = -m; j <= m; ++j) {
      const Real r = std::hypot(i, j) * l0;
      if ((i || j) && r < radius) n0 += radius / r - 1.0;
    }
  return n0;
}

Real lattice_wendland_density(Real l0, Real h)
{
  Real n0 = 0;
  const int m = (int)std::ceil(2 * h / l0);
  for (int i = -m; i <= m; ++i)
    for (int j = -m; j <= m; ++j)
      if (i || j) n0 += wendland(std::hypot(i, j) * l0, h);
  return n0;
}

namespace {

/// Points along a polyline at spacing close to l0, each vertex once; normals averaged at vertices.
void sample_polyline(const std::vector<Point> &pts, Real l0, Real sign, std::vector<GeneratedParticle> &out, Kind kind)
{
  const std::size_t ns = pts.size() - 1;
  auto seg_normal = [&](std::size_t k, Real *nx, Real *ny) {
    const Real dx = pts[k + 1][0] - pts[k][0], dy = pts[k + 1][1] - pts[k][1], L = std::hypot(dx, dy);
    *nx = -sign * dy / L, *ny = sign * dx / L;
  };
  for (std::size_t k = 0; k < ns; ++k) {
    const Real dx = pts[k + 1][0] - pts[k][0], dy = pts[k + 1][1] - pts[k][1], L = std::hypot(dx, dy);
    const long n = std::max(1L, std::lround(L / l0));
    Real nx, ny;
    seg_normal(k, &nx, &ny);
    for (long m = 0; m < n; ++m) {
      Real px = nx, py = ny;
      if (m == 0 && k > 0) {
        Real qx, qy;
        seg_normal(k - 1, &qx, &qy);
        const Real a = std::hypot(px + qx, py + qy);
        if (a > 1e-12) px = (px + qx) / a, py = (py + qy) / a;
      }
      out.push_back({pts[k][0] + dx * m / n, pts[k][1] + dy * m / n, px, py, kind, -1, 0, 0, 0});
    }
  }
  Real nx, ny;
  seg_normal(ns - 1, &nx, &ny);
  out.push_back({pts[ns][0], pts[ns][1], nx, ny, kind, -1, 0, 0, 0});
}

/// The polyline offset by `dist` towards -normal (into the solid), mitred; segments that an offset
/// turns inside out (a narrow crest) are dropped.
std::vector<Point> offset_polyline(const std::vector<Point> &pts, Real dist, Real sign)
{
  const std::size_t ns = pts.size() - 1;
  std::vector<Point> a(ns), b(ns);
  std::vector<Real> dxs(ns), dys(ns);
  for (std::size_t k = 0; k < ns; ++k) {
    const Real dx = pts[k + 1][0] - pts[k][0], dy = pts[k + 1][1] - pts[k][1], L = std::hypot(dx, dy);
    const Real ox = sign * dy / L * dist, oy = -sign * dx / L * dist; // -normal * dist
    a[k] = {pts[k][0] + ox, pts[k][1] + oy}, b[k] = {pts[k + 1][0] + ox, pts[k + 1][1] + oy};
    dxs[k] = dx, dys[k] = dy;
  }
  std::vector<Point> out{a[0]};
  for (std::size_t k = 0; k + 1 < ns; ++k) {
    // intersect line k with line k+1
    const Real d1x = dxs[k], d1y = dys[k], d2x = dxs[k + 1], d2y = dys[k + 1];
    const Real den = d1x * d2y - d1y * d2x;
    if (std::fabs(den) < 1e-12 * std::hypot(d1x, d1y) * std::hypot(d2x, d2y)) {
      out.push_back(b[k]);
      continue;
    }
    const Real t = ((a[k + 1][0] - a[k][0]) * d2y - (a[k + 1][1] - a[k][1]) * d2x) / den;
    Point p{a[k][0] + t * d1x, a[k][1] + t * d1y};
    // a very sharp convex corner would send the mitre far out: cap it at 2 dist from the corner
    const Real mx = p[0] - pts[k + 1][0], my = p[1] - pts[k + 1][1], ml = std::hypot(mx, my);
    if (ml > 2.0 * dist) p = {pts[k + 1][0] + mx / ml * 2.0 * dist, pts[k + 1][1] + my / ml * 2.0 * dist};
    out.push_back(p);
  }
  out.push_back(b[ns - 1]);
  // drop segments reversed by the offset
  std::vector<Point> clean{out[0]};
  for (std::size_t k = 1; k < out.size(); ++k) {
    const Real ex = out[k][0] - clean.back()[0], ey = out[k][1] - clean.back()[1];
    const std::size_t s = std::min(k - 1, ns - 1);
    if (ex * dxs[s] + ey * dys[s] > 1e-12) clean.push_back(out[k]);
  }
  return clean;
}

struct PointGrid {
  Real cell;
  std::unordered_map<long long, std::vector<std::size_t>> cells;
  long long key(Real x, Real y) const { return ((long long)std::floor(x / cell) << 32) ^ (long long)(std::floor(y / cell) + 1e9); }
};

bool near_existing(const PointGrid &g, const std::vector<GeneratedParticle> &ps, Real x, Real y, Real r)
{
  const long cx = (long)std::floor(x / g.cell), cy = (long)std::floor(y / g.cell);
  for (long ax = cx - 1; ax <= cx + 1; ++ax)
    for (long ay = cy - 1; ay <= cy + 1; ++ay) {
      auto it = g.cells.find(((long long)ax << 32) ^ (long long)(ay + 1e9));
      if (it == g.cells.end()) continue;
      for (std::size_t j : it->second)
        if (std::hypot(ps[j].x - x, ps[j].y - y) < r) return true;
    }
  return false;
}

} // namespace

std::vector<GeneratedParticle> generate(const casefile::CaseSpec &spec)
{
  const Real l0 = spec.resolution.l0;
  std::vector<GeneratedParticle> out;
  PointGrid grid{l0, {}};
  auto add_unique = [&](const GeneratedParticle &p) {
    if (near_existing(grid, out, p.x, p.y, 0.5 * l0)) return;
    grid.cells[grid.key(p.x, p.y)].push_back(out.size());
    out.push_back(p);
  };
  // all wall layers first, so walls win over dummies where polylines meet
  std::vector<GeneratedParticle> tmp;
  for (const auto &w : spec.geometry.walls) {
    const Real sign = w.fluid_side == casefile::WallSpec::Side::left ? 1.0 : -1.0;
    tmp.clear();
    sample_polyline(w.points, l0, sign, tmp, Kind::wall);
    for (auto &p : tmp) p.body = w.body, add_unique(p);
  }
  const std::size_t n_wall = out.size();
  for (const auto &w : spec.geometry.walls) {
    const Real sign = w.fluid_side == casefile::WallSpec::Side::left ? 1.0 : -1.0;
    for (int layer = 1; layer <= 2; ++layer) {
      const auto off = offset_polyline(w.points, layer * l0, sign);
      if (off.size() < 2) continue;
      tmp.clear();
      sample_polyline(off, l0, sign, tmp, Kind::dummy);
      for (auto &p : tmp) p.body = w.body, add_unique(p);
    }
  }
  for (std::size_t d = n_wall; d < out.size(); ++d) {
    Real best = 1e300;
    for (std::size_t w = 0; w < n_wall; ++w) {
      if (out[w].body != out[d].body) continue; // a paddle dummy must move with its wall particle
      const Real r = std::hypot(out[w].x - out[d].x, out[w].y - out[d].y);
      if (r < best - 1e-12) best = r, out[d].link = (long)w;
    }
  }
  const auto segs = wall_segments(spec.geometry);
  for (const auto &region : spec.geometry.fluid) {
    Real xlo, ylo, xhi, yhi;
    if (region.shape == casefile::FluidRegionSpec::Shape::box) {
      xlo = region.lo[0], ylo = region.lo[1], xhi = region.hi[0], yhi = region.hi[1] + std::fabs(region.wave_amplitude);
    } else {
      xlo = ylo = 1e300, xhi = yhi = -1e300;
      for (const auto &p : region.polygon) xlo = std::min(xlo, p[0]), xhi = std::max(xhi, p[0]), ylo = std::min(ylo, p[1]), yhi = std::max(yhi, p[1]);
    }
    const Real eps = 1e-9 * l0, ox = region.lattice_origin[0], oy = region.lattice_origin[1];
    for (long i = (long)std::ceil((xlo - ox) / l0 - 1e-9); ox + i * l0 <= xhi + eps; ++i)
      for (long j = (long)std::ceil((ylo - oy) / l0 - 1e-9); oy + j * l0 <= yhi + eps; ++j) {
        const Real px = ox + i * l0, py = oy + j * l0;
        bool in;
        if (region.shape == casefile::FluidRegionSpec::Shape::box) {
          Real top = region.hi[1];
          if (region.wave_amplitude != 0)
            top += region.wave_amplitude * std::cos(M_PI * region.wave_mode * (px - region.lo[0]) / (region.hi[0] - region.lo[0]));
          in = px >= region.lo[0] - eps && px <= region.hi[0] + eps && py >= region.lo[1] - eps && py <= top + eps;
        } else {
          in = inside_polygon(region.polygon, px, py);
        }
        if (!in) continue;
        // A wall particle owns the half cell up to l0/2 from its line, so water starts there:
        // the lattice points beyond it sample that area without bias at any wall angle. (A 0.75 l0
        // clearance left the first layer 0.75-1.75 l0 from a sloping wall, a mean gap of l0/4
        // that the density term kept trying to close: a 9 cm/s current in still water over the
        // beach; docs/seawall.md section 7.) A wall along the lattice keeps its first row wherever
        // the lattice puts it beyond l0/2 (at l0 when the lattice is aligned with the wall).
        bool clear = true;
        for (const auto &s : segs)
          if (distance_to_segment(s, px, py) <= (0.5 + 1e-9) * l0) clear = false;
        if (clear && !near_existing(grid, out, px, py, 0.5 * l0)) {
          grid.cells[grid.key(px, py)].push_back(out.size());
          out.push_back({px, py, 0, 0, Kind::fluid, -1, 0, 0, 0});
        }
      }
  }
  if (spec.resolution.jitter > 0) {
    // a perturbation that depends only on (seed, particle index): the same on any rank count
    const Real amp = spec.resolution.jitter * l0;
    for (std::size_t k = 0; k < out.size(); ++k) {
      if (out[k].kind != Kind::fluid) continue;
      std::mt19937_64 rng((std::uint64_t)spec.resolution.seed * 0x9E3779B97F4A7C15ULL + k);
      std::uniform_real_distribution<Real> U(-amp, amp);
      out[k].x += U(rng), out[k].y += U(rng);
    }
  }
  if (spec.wave.type == casefile::WaveSpec::Type::solitary) {
    // first-order Boussinesq kinematics of the placed wave (method.md section 8), at the final positions
    const Real z0 = spec.flume.profile.empty() ? 0.0 : spec.flume.profile.front()[1];
    const wave::SolitaryWave sol(spec.wave.height, spec.flume.depth - z0, std::fabs(spec.fluid.gravity[1]));
    for (auto &p : out)
      if (p.kind == Kind::fluid) sol.velocity(p.x, p.y - z0, spec.wave.crest_x, &p.u, &p.v);
  }
  return out;
}

} // namespace cpm::geometry
