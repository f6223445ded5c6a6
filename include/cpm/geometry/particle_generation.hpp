/// \file particle_generation.hpp
/// \brief Initial particle sets from the case geometry: the fluid lattice, wall particles on each
/// wall polyline, and two dummy layers offset into the solid.
///
/// Wall particles sit on the polyline at spacing close to l0 (each segment divided evenly, every
/// vertex once). Dummy layer k is the polyline offset by k l0 away from the fluid with mitred
/// joins, so convex and concave corners are closed without gaps; points closer than 0.5 l0 to an
/// earlier wall or dummy point are dropped, so corners and meeting walls carry no double
/// particles. Each dummy is linked to its nearest wall particle (its hydrostatic pressure source).
/// Fluid fills the lattice (i l0, j l0) inside each region, keeping l0 from the wall particles
/// (points closer than 0.75 l0 to a wall segment are dropped). Pure, deterministic: every rank
/// generates the same set. Not collective.
#pragma once
#include <cpm/case/case_spec.hpp>
#include <cpm/core/types.hpp>
#include <vector>

namespace cpm::geometry {

struct GeneratedParticle {
  Real x, y, nx, ny; ///< normal: unit, pointing into the fluid (walls and dummies)
  Kind kind;
  long link;         ///< dummy: index (in the generated list) of its wall particle; else -1
  int body = 0;      ///< solids: 0 fixed, 1 paddle
  Real u = 0, v = 0; ///< initial velocity (the direct solitary wave)
};

struct Segment {
  Real ax, ay, bx, by;
  int body = 0; ///< 0: fixed; 1: moves with the paddle (given at its rest position)
  Real nx = 0, ny = 0; ///< unit normal towards the fluid side
};

/// All wall segments of the case, for penetration checks and probes.
std::vector<Segment> wall_segments(const casefile::GeometrySpec &g);
/// Distance from (x, y) to the segment.
Real distance_to_segment(const Segment &s, Real x, Real y) noexcept;
/// True if the path (x0,y0)->(x1,y1) crosses the segment (proper or touching intersection).
bool crosses(const Segment &s, Real x0, Real y0, Real x1, Real y1) noexcept;
/// Walls and dummies of every polyline, then the fluid lattice; walls first.
std::vector<GeneratedParticle> generate(const casefile::CaseSpec &spec);
/// Number-density reference n0: the weight sum of a fully interior particle of the square lattice.
Real lattice_number_density(Real l0, Real radius);
/// Wendland C2 kernel W(r) with support 2h (2D normalisation), for smoothing length h, its
/// constants formed once: it runs in the number-density loops over every neighbour, where r / h
/// would cost a division each.
struct Wendland {
  Real inv_h = 0, a = 0, grad_c = 0;
  Wendland() = default;
  explicit Wendland(Real h) noexcept : inv_h(1.0 / h), a(7.0 / (4.0 * M_PI * h * h)), grad_c(-5.0 * a * inv_h * inv_h) {}
  Real operator()(Real r) const noexcept
  {
    const Real q = r * inv_h;
    if (q >= 2.0) return 0.0;
    const Real t = 1.0 - 0.5 * q;
    return a * t * t * t * t * (2.0 * q + 1.0);
  }
  /// dW/dr / r = -5 a t^3 / h^2 (t = 1 - q / 2): the gradient of W is this times the offset,
  /// with no division by r.
  Real grad_over_r(Real r) const noexcept
  {
    const Real t = 1.0 - 0.5 * r * inv_h;
    return t > 0 ? grad_c * t * t * t : 0.0;
  }
};
/// W(r) for a single r.
inline Real wendland(Real r, Real h) noexcept { return Wendland(h)(r); }
/// The lattice sum of W over (i, j) != 0: the number-density reference n0 for the Wendland kernel.
Real lattice_wendland_density(Real l0, Real h);
/// True if (x, y) is inside the polygon (even-odd rule).
bool inside_polygon(const std::vector<casefile::Point> &poly, Real x, Real y) noexcept;

} // namespace cpm::geometry
