/// \file free_surface.cpp
/// \brief Arc coverage test on a circle, with sector restriction for wall particles.
#include <cpm/surface/free_surface.hpp>
#include <algorithm>
#include <cmath>

namespace cpm::surface {

namespace {
constexpr int max_arcs = 256;
constexpr Real two_pi = 6.283185307179586476925286766559;
} // namespace

bool arc_gap(Real *centre, Real *half, int n, Real lo, Real hi) noexcept
{
  // Map arcs into [0, L] measured from lo; an arc that wraps is split in two.
  Real s[2 * max_arcs], e[2 * max_arcs];
  int m = 0;
  const Real L = hi - lo;
  for (int k = 0; k < n && m < 2 * max_arcs - 2; ++k) {
    if (half[k] >= M_PI) return false;
    Real a = std::fmod(centre[k] - half[k] - lo, two_pi);
    if (a < 0) a += two_pi;
    const Real b = a + 2 * half[k];
    s[m] = a, e[m] = b, ++m;
    if (b > two_pi) s[m] = 0, e[m] = b - two_pi, ++m;
  }
  int idx[2 * max_arcs];
  for (int k = 0; k < m; ++k) idx[k] = k;
  std::sort(idx, idx + m, [&](int a, int b) { return s[a] < s[b]; });
  Real reach = 0;
  for (int q = 0; q < m; ++q) {
    const int k = idx[q];
    if (s[k] > reach) return true;
    reach = std::max(reach, e[k]);
    if (reach >= L) return false;
  }
  return reach < L;
}

void detect(const std::vector<Real> &x, const std::vector<Real> &y, const std::vector<std::int8_t> &kind,
            const std::vector<Real> &nx, const std::vector<Real> &ny, const neighbors::NeighborList &nl,
            const ArcParams &prm, std::vector<std::uint8_t> &flag) noexcept
{
  const std::size_t n = nl.offsets().size() - 1;
  const Real twoR = 2 * prm.radius;
  Real centre[max_arcs], half[max_arcs];
  for (std::size_t i = 0; i < n; ++i) {
    flag[i] = 0;
    const auto ki = (Kind)kind[i];
    if (ki == Kind::dummy) continue;
    int m = 0, fluid_near = 0;
    for (std::size_t k = nl.begin(i); k < nl.end(i) && m < max_arcs; ++k) {
      const std::size_t j = nl[k];
      const Real dx = x[j] - x[i], dy = y[j] - y[i], d = dist(dx, dy);
      if (d >= twoR || d <= 0) continue;
      // fluid in front of the wall (its inward half-space, with a quarter-l0 margin)
      fluid_near += (Kind)kind[j] == Kind::fluid && dx * nx[i] + dy * ny[i] > -0.25 * prm.radius;
      // A wall's circle is covered by fluid; solid neighbours count only when they are not the
      // adjacent particles of the same wall line: those would cover the contact-line particle
      // from above (method.md section 9, fix 2), while the diagonal ones close the sector next
      // to a corner that fluid alone can never cover.
      if (ki == Kind::wall && (Kind)kind[j] != Kind::fluid && d < prm.solid_cover_min) continue;
      centre[m] = std::atan2(dy, dx), half[m] = std::acos(d / twoR) + prm.tolerance, ++m;
    }
    if (ki == Kind::fluid) {
      flag[i] = arc_gap(centre, half, m, -M_PI, M_PI);
    } else {
      const Real a = std::atan2(ny[i], nx[i]);
      // a wall under a film thinner than about a particle has a one-sided, unreliable PPE row
      flag[i] = fluid_near < prm.wall_min_fluid || (prm.wall_arc_test && arc_gap(centre, half, m, a - 0.5 * M_PI + prm.sector_shrink, a + 0.5 * M_PI - prm.sector_shrink));
    }
  }
}

} // namespace cpm::surface
