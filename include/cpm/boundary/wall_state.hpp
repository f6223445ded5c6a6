/// \file wall_state.hpp
/// \brief Wet/dry state of walls and dummies, stencil membership, and the hydrostatic dummy pressure.
///
/// The rules (method.md sections 5 and 9): a dummy takes the state of its wall particle; dry walls
/// and their dummies are air, so every stencil leaves them out (keeping them as p = 0 neighbours
/// in wall rows, as the prototype did, pulled the whole bottom pressure towards zero whenever a
/// corner particle was flagged dry); fluid that touches a dry wall particle may count
/// as free surface; a dummy's pressure is p_w + rho g . (r_d - r_w), the Neumann condition
/// dp/dn = rho g . n in discrete form. Called after the free-surface flags, before the stencils.
/// Not collective (the caller refreshes ghosts through the halo).
#pragma once
#include <cpm/core/types.hpp>
#include <cpm/neighbors/neighbor_list.hpp>
#include <cpm/particles/particle_store.hpp>
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

namespace cpm::boundary {

class WallState {
public:
  /// Local index of each dummy's wall particle (owned or ghost), -1 if not present locally.
  std::vector<std::ptrdiff_t> wall_of;

  /// \brief Resolve dummy links for all local particles (owned + ghost).
  void resolve_links(const particles::ParticleStore &ps);
  /// \brief Dummies take their wall's dry flag (a dummy whose wall is not local is dry).
  void dummy_flags(particles::ParticleStore &ps) const;
  /// \brief Owned fluid within `radius` of a dry wall particle becomes free surface. Returns how many.
  std::size_t dry_wall_contact(particles::ParticleStore &ps, const neighbors::NeighborList &nl, Real radius) const;
  /// Free-surface fluid gets a first-order gradient stencil (its 2nd-order fit is a one-sided extrapolation).
  void set_first_order_surface(bool on) { m_first_order_surface = on; }
  /// \brief Which CSR entries enter the stencils, and which owned particles need one (2: first order).
  void stencil_mask(const particles::ParticleStore &ps, const neighbors::NeighborList &nl, std::vector<std::uint8_t> &active,
                    std::vector<std::uint8_t> &want) const;
  /// \brief p of every local dummy from its wall particle (dry: 0 and unused).
  void dummy_pressure(particles::ParticleStore &ps, Real rho, Real gx, Real gy) const;
  /// The pressure dummy i takes from the field p: its wall's plus rho (g - a) . (r_i - r_w), 0 if
  /// its wall is dry or missing (rho = 0: the wall's value alone).
  Real dummy_value(const particles::ParticleStore &ps, const std::vector<Real> &p, std::size_t i, Real rho, Real gx, Real gy) const
  {
    const std::ptrdiff_t w = wall_of[i];
    if (w < 0 || ps.free_surface[w]) return 0.0;
    return p[w] + dummy_offset(ps, i, w, rho, gx, gy);
  }
  /// rho (g - a) . (r_i - r_w): what dummy i adds to its wall particle w's pressure.
  Real dummy_offset(const particles::ParticleStore &ps, std::size_t i, std::ptrdiff_t w, Real rho, Real gx, Real gy) const
  {
    Real ex, ey;
    effective_gravity(ps.body[i], gx, gy, &ex, &ey);
    return rho * (ex * (ps.x[i] - ps.x[w]) + ey * (ps.y[i] - ps.y[w]));
  }
  /// Acceleration of a moving body (the paddle); its walls see g - a in the Neumann condition.
  void set_body_acceleration(int body, Real ax, Real ay);
  /// g - a_body: the body force a solid of this body imposes through dp/dn = rho (g - a) . n.
  void effective_gravity(int body, Real gx, Real gy, Real *ex, Real *ey) const
  {
    const bool moving = body > 0 && (std::size_t)body < m_accel.size();
    *ex = gx - (moving ? m_accel[body][0] : 0), *ey = gy - (moving ? m_accel[body][1] : 0);
  }

private:
  std::vector<std::pair<GlobalId, std::ptrdiff_t>> m_wall_index; ///< sorted by gid
  bool m_first_order_surface = false;
  std::vector<std::array<Real, 2>> m_accel; ///< per body id
};

} // namespace cpm::boundary
