/// \file free_surface.cpp
/// \brief Arc coverage test on a circle, with sector restriction for wall particles.
///
/// Angles are never formed: an arc's ends are its centre direction rotated by +-(acos(d / 2R) +
/// tolerance), by the cosine and sine of that sum from one square root, and the ends are ordered
/// by a pseudo-angle (one division). atan2, acos and fmod per neighbour cost more than the rest
/// of the detection together (perf of an overtopping step: 6.3% of the whole step, of the arc
/// test's 11.4%; docs/performance.md). An interior fluid particle stops at the arc that completes
/// its circle (64 bins of it, each covered whole), the nearest neighbours first; only the rest
/// sort and sweep their arcs.
#include <cpm/surface/free_surface.hpp>
#include <algorithm>
#include <cmath>

namespace cpm::surface {

namespace {
constexpr int max_intervals = 512; ///< an arc takes one or two (a few dozen in practice)
constexpr Real full_turn = 4; ///< pseudo-angle of a whole turn
constexpr std::uint64_t all_bins = ~std::uint64_t(0);

/// Arc ends of one neighbour, still as vectors.
struct Ends {
  Real sx, sy, ex, ey;
};

/// The arc of particle i's circle covered by a neighbour at (dx, dy), d = |(dx, dy)| < 2R:
/// centre direction +- (acos(d / 2R) + tolerance).
inline Ends arc_ends(Real dx, Real dy, Real d, Real inv_twoR, Real cos_tol, Real sin_tol) noexcept
{
  const Real c = d * inv_twoR, s = std::sqrt(std::max(Real(0), 1 - c * c));
  const Real ca = c * cos_tol - s * sin_tol, sa = s * cos_tol + c * sin_tol;
  return {dx * ca + dy * sa, dy * ca - dx * sa, dx * ca - dy * sa, dy * ca + dx * sa};
}

/// The bins of [0, 4) that lie wholly inside [a, b] (0 <= a <= b <= 4): bit k stands for the
/// pseudo-angles [k/16, (k+1)/16). Every bin set means the arcs cover the whole circle, which the
/// exact sweep would find too (a point of [0, 4] in no arc lies in a bin no arc fills).
inline std::uint64_t bins_within(Real a, Real b) noexcept
{
  const Real fa = a * 16;
  const int lo = (int)fa + ((Real)(int)fa < fa), hi = (int)(b * 16); // bins lo .. hi-1
  if (hi <= lo) return 0;
  const std::uint64_t below_hi = hi >= 64 ? ~std::uint64_t(0) : (std::uint64_t(1) << hi) - 1;
  return below_hi & ~((std::uint64_t(1) << lo) - 1);
}

/// Append the arc from start to end (counter-clockwise), both already as pseudo-angles from the
/// sector's start; an arc over the origin is split in two.
inline std::uint64_t add_interval(Real a, Real b, Real *s, Real *e, int &m) noexcept
{
  if (b >= a) {
    s[m] = a, e[m] = b, ++m;
    return bins_within(a, b);
  }
  s[m] = a, e[m] = full_turn, ++m;
  s[m] = 0, e[m] = b, ++m;
  return bins_within(a, full_turn) | bins_within(0, b);
}
} // namespace

Real pseudo_angle(Real x, Real y) noexcept
{
  // r in [0, 1] goes from the x axis to the y axis within the quadrant; the quadrant picks base
  // and direction by selects, not branches (the quadrants of a particle's neighbours alternate)
  const Real ax = std::fabs(x), ay = std::fabs(y), r = ay / (ax + ay);
  const bool left = x < 0, below = y < 0;
  const Real base = left ? 2 : (below ? 4 : 0);
  return left == below ? base + r : base - r;
}

bool interval_gap(Real *s, Real *e, int n, Real L) noexcept
{
  // insertion sort by start: n is a dozen or two, and the pairs move together
  for (int k = 1; k < n; ++k) {
    const Real sk = s[k], ek = e[k];
    int q = k - 1;
    for (; q >= 0 && s[q] > sk; --q) s[q + 1] = s[q], e[q + 1] = e[q];
    s[q + 1] = sk, e[q + 1] = ek;
  }
  Real reach = 0;
  for (int q = 0; q < n; ++q) {
    if (s[q] > reach) return true;
    reach = std::max(reach, e[q]);
    if (reach >= L) return false;
  }
  return reach < L;
}

void detect(const std::vector<Real> &x, const std::vector<Real> &y, const std::vector<std::int8_t> &kind,
            const std::vector<Real> &nx, const std::vector<Real> &ny, const neighbors::NeighborList &nl,
            const ArcParams &prm, std::vector<std::uint8_t> &flag) noexcept
{
  const std::size_t n = nl.offsets().size() - 1;
  const Real twoR = 2 * prm.radius, twoR2 = twoR * twoR, inv_twoR = 1 / twoR, near2 = 0.65 * 0.65 * twoR2;
  const Real cos_tol = std::cos(prm.tolerance), sin_tol = std::sin(prm.tolerance);
  // a wall's sector: its inward half circle less sector_shrink at each end, from the normal
  // rotated back by sigma = pi/2 - shrink to 2 sigma past it
  const Real cos_sig = std::sin(prm.sector_shrink), sin_sig = std::cos(prm.sector_shrink);
  const Real L_wall = pseudo_angle(cos_sig * cos_sig - sin_sig * sin_sig, 2 * sin_sig * cos_sig);
  Real s[max_intervals], e[max_intervals], cdx[max_intervals], cdy[max_intervals], cd2[max_intervals];
  bool cfluid[max_intervals];
  for (std::size_t i = 0; i < n; ++i) {
    flag[i] = 0;
    const auto ki = (Kind)kind[i];
    if (ki == Kind::dummy) continue;
    // fluid: the whole circle from the +x direction; wall: the sector from its start direction
    // (wall normals are unit vectors, made so by the particle generation)
    Real rc = 1, rs = 0, L = full_turn;
    if (ki == Kind::wall) rc = nx[i] * cos_sig + ny[i] * sin_sig, rs = ny[i] * cos_sig - nx[i] * sin_sig, L = L_wall;
    // the neighbours within 2R first, kept without a branch: about 40% of a row are, in no
    // order a branch predictor could learn. The nearest (closer than 0.65 2R: a lattice's
    // axis neighbours) go to the front and the rest to the back: their arcs are the widest, so
    // an interior particle's circle is covered after fewer arcs. The coverage is a union and
    // the fluid count a sum, so the order changes no flag.
    int lo = 0, hi = max_intervals; // near ones in [0, lo), the others in [hi, max_intervals)
    for (std::size_t k = nl.begin(i); k < nl.end(i) && lo < hi; ++k) {
      const std::size_t j = nl[k];
      const Real dx = x[j] - x[i], dy = y[j] - y[i], d2 = dx * dx + dy * dy;
      const bool fl = (Kind)kind[j] == Kind::fluid, within = (d2 < twoR2) & (d2 > 0), near = d2 < near2;
      cdx[lo] = dx, cdy[lo] = dy, cd2[lo] = d2, cfluid[lo] = fl;
      cdx[hi - 1] = dx, cdy[hi - 1] = dy, cd2[hi - 1] = d2, cfluid[hi - 1] = fl;
      lo += within & near, hi -= within & !near;
    }
    const int c = lo + (max_intervals - hi);
    int m = 0, fluid_near = 0;
    std::uint64_t bins = 0;
    for (int t = 0; t < c && m < max_intervals - 1; ++t) {
      const int q = t < lo ? t : hi + (t - lo);
      const Real dx = cdx[q], dy = cdy[q], d2 = cd2[q];
      const bool fluid = cfluid[q];
      // fluid in front of the wall (its inward half-space, with a quarter-l0 margin)
      fluid_near += fluid && dx * nx[i] + dy * ny[i] > -0.25 * prm.radius;
      const Real d = std::sqrt(d2);
      // A wall's circle is covered by fluid; solid neighbours count only when they are not the
      // adjacent particles of the same wall line: those would cover the contact-line particle
      // from above (method.md section 9, fix 2), while the diagonal ones close the sector next
      // to a corner that fluid alone can never cover.
      if (ki == Kind::wall && !fluid && d < prm.solid_cover_min) continue;
      const Ends a = arc_ends(dx, dy, d, inv_twoR, cos_tol, sin_tol);
      // rotate by minus the sector's start direction (rc, rs), so the sector starts at 0
      bins |= add_interval(pseudo_angle(a.sx * rc + a.sy * rs, a.sy * rc - a.sx * rs), pseudo_angle(a.ex * rc + a.ey * rs, a.ey * rc - a.ex * rs), s, e, m);
      // an interior fluid particle is settled once every bin is filled, mostly well before its
      // last neighbour; a wall particle still counts its fluid neighbours, so it goes on
      if (ki == Kind::fluid && bins == all_bins) break;
    }
    if (ki == Kind::fluid) {
      flag[i] = bins != all_bins && interval_gap(s, e, m, full_turn);
    } else {
      // a wall under a film thinner than about a particle has a one-sided, unreliable PPE row
      flag[i] = fluid_near < prm.wall_min_fluid || (prm.wall_arc_test && interval_gap(s, e, m, L));
    }
  }
}

} // namespace cpm::surface
