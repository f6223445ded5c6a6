/// \file probe_set.cpp
/// \brief Probe evaluation with one reduction per reduction kind (max, sum).
#include <cpm/core/events.hpp>
#include <cpm/probes/probe_set.hpp>
#include <algorithm>
#include <cmath>
#include <limits>

namespace cpm::probes {

using casefile::ProbeSpec;

void ProbeSet::setup(const casefile::CaseSpec &spec)
{
  m_probes = spec.probes;
  m_l0 = spec.resolution.l0;
  m_rho = spec.fluid.density;
  m_names.clear();
  for (const auto &p : m_probes) {
    switch (p.type) {
    case ProbeSpec::Type::front: m_names.push_back(p.name + ".x"); break;
    case ProbeSpec::Type::column_height: m_names.push_back(p.name + ".h"); break;
    case ProbeSpec::Type::pressure: m_names.push_back(p.name + ".p"); break;
    case ProbeSpec::Type::kinetic_energy: m_names.push_back(p.name + ".ke"); break;
    case ProbeSpec::Type::volume: m_names.push_back(p.name + ".volume"); break;
    }
  }
  m_values.assign(m_names.size(), 0.0);
}

PetscErrorCode ProbeSet::sample(time::Integrator &integ, Real t)
{
  const auto &ps = integ.particles;
  const Real lowest = -std::numeric_limits<Real>::max();
  const std::size_t np = m_probes.size();
  std::vector<Real> mx(np, lowest), sums(2 * np, 0.0);
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(events::probes, 0, 0, 0, 0));
  for (std::size_t q = 0; q < np; ++q) {
    const ProbeSpec &p = m_probes[q];
    for (std::size_t i = 0; i < ps.n_owned; ++i) {
      const auto kind = (Kind)ps.kind[i];
      switch (p.type) {
      case ProbeSpec::Type::front:
        if (kind == Kind::fluid) mx[q] = std::max(mx[q], p.direction == ProbeSpec::Direction::plus_x ? ps.x[i] - p.origin : p.origin - ps.x[i]);
        break;
      case ProbeSpec::Type::column_height: {
        const Real w = p.width > 0 ? p.width : 2 * m_l0;
        if (kind == Kind::fluid && std::fabs(ps.x[i] - p.x) <= 0.5 * w) mx[q] = std::max(mx[q], ps.y[i]);
        break;
      }
      case ProbeSpec::Type::pressure: {
        // Shepard average over fluid and wet wall particles within 2 l0 (MPS weight)
        if (kind == Kind::dummy || (kind == Kind::wall && ps.free_surface[i])) break; // dry walls are air
        const Real r = std::hypot(ps.x[i] - p.point[0], ps.y[i] - p.point[1]), re = 2 * m_l0;
        if (r >= re) break;
        const Real w = re / std::max(r, 0.05 * m_l0) - 1.0;
        sums[2 * q] += w * ps.p[i], sums[2 * q + 1] += w;
        break;
      }
      case ProbeSpec::Type::kinetic_energy:
        if (kind == Kind::fluid) sums[2 * q] += 0.5 * m_rho * m_l0 * m_l0 * (ps.u[i] * ps.u[i] + ps.v[i] * ps.v[i]);
        break;
      case ProbeSpec::Type::volume:
        if (kind == Kind::fluid) sums[2 * q] += m_l0 * m_l0;
        break;
      }
    }
  }
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, mx.data(), (int)np, MPIU_REAL, MPI_MAX, integ.comm()));
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, sums.data(), (int)(2 * np), MPIU_REAL, MPI_SUM, integ.comm()));
  for (std::size_t q = 0; q < np; ++q) {
    switch (m_probes[q].type) {
    case ProbeSpec::Type::front:
    case ProbeSpec::Type::column_height: m_values[q] = mx[q] == lowest ? 0.0 : mx[q]; break;
    case ProbeSpec::Type::pressure: m_values[q] = sums[2 * q + 1] > 0 ? sums[2 * q] / sums[2 * q + 1] : 0.0; break;
    default: m_values[q] = sums[2 * q];
    }
  }
  if (!m_sampled) m_max = m_min = m_first = m_values, m_sampled = true;
  for (std::size_t q = 0; q < np; ++q) m_max[q] = std::max(m_max[q], m_values[q]), m_min[q] = std::min(m_min[q], m_values[q]);
  (void)t;
  PetscCall(PetscLogEventEnd(events::probes, 0, 0, 0, 0));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace cpm::probes
