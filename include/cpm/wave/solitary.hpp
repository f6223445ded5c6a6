/// \file solitary.hpp
/// \brief First-order solitary wave theory and the Goring (1978) piston wave maker (method.md section 8).
///
/// Pure functions of (H, h, g): no PETSc objects, no MPI. Coordinates: x along the flume, z up
/// from the flat floor, still water at z = h. Used by the particle generator (direct
/// initialisation), the time integrator (paddle motion) and the probes (bulge volume and KE).
#pragma once
#include <cpm/core/types.hpp>

namespace cpm::wave {

/// eta = H sech^2(k (x - x0 - c t)), k = sqrt(3H / (4 h^3)), c = sqrt(g (h + H)).
struct SolitaryWave {
  Real H = 0, h = 1, g = 9.81;
  SolitaryWave() = default;
  SolitaryWave(Real height, Real depth, Real gravity) : H(height), h(depth), g(gravity) {}
  Real k() const;
  Real c() const;
  /// Surface elevation above still water at x when the crest is at xc.
  Real eta(Real x, Real xc) const;
  /// Depth-averaged Boussinesq velocity u = c eta / (h + eta), and w from continuity (method.md
  /// section 8), at height z above the floor, crest at xc.
  void velocity(Real x, Real z, Real xc, Real *u, Real *w) const;
  /// Bulge volume per unit width V = 2H/k = 4 sqrt(H h^3 / 3).
  Real bulge_volume() const;
  /// Bulge kinetic energy as the CPM paper defines it: 0.5 rho V c^2.
  Real bulge_kinetic_energy(Real rho) const;
  /// Distance from the crest beyond which eta < fraction H.
  Real half_length(Real fraction) const;
};

/// Goring's piston: d xi / dt = c eta(xi, t) / (h + eta(xi, t)); stroke S = sqrt(16 H h / 3),
/// duration T = 2 (3.8 + H/h) / (k c). Positions are shifted so the paddle starts at x_rest and
/// ends at x_rest + S; before t = 0 and after T it stands still.
class GoringPaddle {
public:
  GoringPaddle() = default;
  GoringPaddle(const SolitaryWave &w, Real x_rest) : m_w(w), m_x0(x_rest) {}
  Real stroke() const;
  Real duration() const;
  /// Paddle face position at time t, by Newton on the implicit form xi = (H/kh) tanh(k (c t' - xi)).
  Real position(Real t) const;
  Real velocity(Real t) const;
  Real acceleration(Real t) const;
  /// Time at which the generated crest passes x (the wave's crest moves at c from the mid-stroke
  /// point at t = T/2).
  Real crest_time(Real x) const;
  const SolitaryWave &wave() const { return m_w; }

private:
  Real xi_centered(Real t) const; ///< position relative to mid stroke, t' = t - T/2
  SolitaryWave m_w;
  Real m_x0 = 0;
};

} // namespace cpm::wave
