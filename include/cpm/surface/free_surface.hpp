/// \file free_surface.hpp
/// \brief Free-surface detection by the arc method (Dilts 2000; method.md section 4) and the wet test of wall particles.
///
/// Every particle carries a circle of radius R. Neighbour j at distance d < 2R covers the arc
/// atan2(dy, dx) +- acos(d / 2R) of particle i's circle. A fluid particle is on the free surface
/// when some arc of its circle stays uncovered by all its neighbours (fluid, wall, dummy). A wall
/// particle is wet only when the inward half of its circle, shrunk by a few degrees at each edge,
/// is covered by fluid particles and by solid particles that are not its immediate neighbours on
/// the wall line (method.md section 9, fix 2 and the tangency edge case).
/// Called after the halo is built, before the stencils. Pure numerics, not collective.
#pragma once
#include <cpm/core/types.hpp>
#include <cpm/neighbors/neighbor_list.hpp>
#include <cstdint>
#include <vector>

namespace cpm::surface {

/// \brief Pseudo-angle of (x, y) != 0: increases with the polar angle, 0, 1, 2, 3 at 0, 90, 180 and
/// 270 degrees, in [0, 4] (4 only by rounding, just below the +x axis); one division, no
/// trigonometry.
Real pseudo_angle(Real x, Real y) noexcept;

/// \brief True if part of [0, L] is left uncovered by the intervals [s[k], e[k]] (pseudo-angles
/// within [0, 4]; an arc over the origin given as two). The arrays are scratch and are reordered.
bool interval_gap(Real *s, Real *e, int n, Real L) noexcept;

struct ArcParams {
  Real radius;          ///< R
  Real sector_shrink;   ///< radians removed at each edge of a wall particle's inward half circle
  Real solid_cover_min; ///< solid neighbours closer than this do not cover a wall particle's circle
  int wall_min_fluid = 0; ///< a wall particle with fewer fluid neighbours within 2R in front of it is dry
  bool wall_arc_test = true; ///< false: wet by proximity alone (wall_min_fluid)
  Real tolerance = 0.02; ///< radians added to each arc, so arcs that meet exactly on a lattice overlap (< pi/2)
};

/// \brief Flag owned particles: fluid -> 1 if on the free surface; wall -> 1 if dry; dummy -> 0.
void detect(const std::vector<Real> &x, const std::vector<Real> &y, const std::vector<std::int8_t> &kind,
            const std::vector<Real> &nx, const std::vector<Real> &ny, const neighbors::NeighborList &nl,
            const ArcParams &params, std::vector<std::uint8_t> &flag) noexcept;

} // namespace cpm::surface
