/// \file wall_state.cpp
/// \brief Wet/dry propagation, stencil masks and dummy pressures.
#include <cpm/boundary/wall_state.hpp>
#include <algorithm>
#include <cmath>

namespace cpm::boundary {

void WallState::resolve_links(const particles::ParticleStore &ps)
{
  // (gid, local index) of the local wall particles, sorted once per step; the buffers keep their
  // capacity, so a step allocates nothing here once the counts have settled
  const std::size_t n = ps.size();
  m_wall_index.clear();
  for (std::size_t i = 0; i < n; ++i)
    if ((Kind)ps.kind[i] == Kind::wall) m_wall_index.emplace_back(ps.gid[i], (std::ptrdiff_t)i);
  std::sort(m_wall_index.begin(), m_wall_index.end());
  wall_of.assign(n, -1);
  for (std::size_t i = 0; i < n; ++i)
    if ((Kind)ps.kind[i] == Kind::dummy) {
      auto it = std::lower_bound(m_wall_index.begin(), m_wall_index.end(), std::make_pair(ps.link[i], std::ptrdiff_t(-1)));
      if (it != m_wall_index.end() && it->first == ps.link[i]) wall_of[i] = it->second;
    }
}

void WallState::dummy_flags(particles::ParticleStore &ps) const
{
  for (std::size_t i = 0; i < ps.size(); ++i)
    if ((Kind)ps.kind[i] == Kind::dummy) ps.free_surface[i] = wall_of[i] < 0 ? 1 : ps.free_surface[wall_of[i]];
}

std::size_t WallState::dry_wall_contact(particles::ParticleStore &ps, const neighbors::NeighborList &nl, Real radius) const
{
  std::size_t count = 0;
  const Real r2 = radius * radius;
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if ((Kind)ps.kind[i] != Kind::fluid || ps.free_surface[i]) continue;
    for (std::size_t k = nl.begin(i); k < nl.end(i); ++k) {
      const std::size_t j = nl[k];
      if ((Kind)ps.kind[j] != Kind::wall || !ps.free_surface[j]) continue;
      const Real dx = ps.x[j] - ps.x[i], dy = ps.y[j] - ps.y[i];
      if (dx * dx + dy * dy < r2) {
        ps.free_surface[i] = 1, ++count;
        break;
      }
    }
  }
  return count;
}

void WallState::stencil_mask(const particles::ParticleStore &ps, const neighbors::NeighborList &nl, std::vector<std::uint8_t> &active,
                             std::vector<std::uint8_t> &want) const
{
  active.assign(nl.size(), 0);
  want.assign(ps.n_owned, 0);
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    const auto ki = (Kind)ps.kind[i];
    if (ki == Kind::dummy || (ki == Kind::wall && ps.free_surface[i])) continue;
    want[i] = (ki == Kind::fluid && ps.free_surface[i] && m_first_order_surface) ? 2 : 1;
    for (std::size_t k = nl.begin(i); k < nl.end(i); ++k) {
      const std::size_t j = nl[k];
      const auto kj = (Kind)ps.kind[j];
      const bool dry = ps.free_surface[j];
      if (kj == Kind::fluid) active[k] = 1;
      else active[k] = !dry; // dry walls and their dummies are air, for fluid and wall rows alike
    }
  }
}

void WallState::dummy_pressure(particles::ParticleStore &ps, Real rho, Real gx, Real gy) const
{
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if ((Kind)ps.kind[i] != Kind::dummy) continue;
    ps.p[i] = dummy_value(ps, ps.p, i, rho, gx, gy);
  }
}

void WallState::set_body_acceleration(int body, Real ax, Real ay)
{
  if ((std::size_t)body >= m_accel.size()) m_accel.resize(body + 1, {0, 0});
  m_accel[body] = {ax, ay};
}

} // namespace cpm::boundary
