/// \file velocity_jumps.cpp
/// \brief The velocity-jump monitor: per stage, the step's largest implausible change and its particle.
#include <cpm/time/velocity_jumps.hpp>
#include <algorithm>
#include <cstdio>

namespace cpm::time {

const char *stage_name(Stage s)
{
  static const char *names[n_stages] = {"viscous predictor", "pressure correction", "collision", "shifting", "wall push"};
  return names[(int)s];
}

void VelocityJumps::begin_step(Real v_max, Real floor)
{
  m_vmax = v_max, m_floor = floor;
  m_limit = std::max(m_ratio * v_max, floor);
  m_worst.fill(Worst{});
}

void VelocityJumps::mark(const particles::ParticleStore &ps)
{
  if (!enabled()) return;
  m_u.assign(ps.u.begin(), ps.u.begin() + ps.n_owned);
  m_v.assign(ps.v.begin(), ps.v.begin() + ps.n_owned);
}

void VelocityJumps::check_since_mark(Stage s, const particles::ParticleStore &ps)
{
  if (enabled()) check(s, ps, m_u, m_v, ps.u, ps.v);
}

void VelocityJumps::check(Stage s, const particles::ParticleStore &ps, const std::vector<Real> &u0, const std::vector<Real> &v0, const std::vector<Real> &u1,
                          const std::vector<Real> &v1)
{
  if (!enabled()) return;
  Worst &w = m_worst[(int)s];
  const Real lim2 = m_limit * m_limit;
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if ((Kind)ps.kind[i] != Kind::fluid) continue;
    const Real du = u1[i] - u0[i], dv = v1[i] - v0[i], d2 = du * du + dv * dv;
    if (d2 <= lim2) continue;
    ++w.n;
    if (d2 > w.dv * w.dv) w.dv = std::sqrt(d2), w.i = i;
  }
}

PetscErrorCode VelocityJumps::report(MPI_Comm comm, PetscInt step, Real t, const std::function<std::string(std::size_t)> &describe, PetscInt *count)
{
  PetscFunctionBeginUser;
  *count = 0;
  if (!enabled()) PetscFunctionReturn(PETSC_SUCCESS);
  PetscInt n[n_stages];
  for (int s = 0; s < n_stages; ++s) n[s] = m_worst[s].n;
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, n, n_stages, MPIU_INT, MPI_SUM, comm));
  for (int s = 0; s < n_stages; ++s) *count += n[s];
  if (*count == 0) PetscFunctionReturn(PETSC_SUCCESS);
  PetscMPIInt rank;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  for (int s = 0; s < n_stages; ++s) {
    if (n[s] == 0) continue;
    struct {
      double dv;
      int rank;
    } mine{m_worst[s].n ? (double)m_worst[s].dv : -1.0, (int)rank}, top{};
    PetscCallMPI(MPI_Allreduce(&mine, &top, 1, MPI_DOUBLE_INT, MPI_MAXLOC, comm));
    if (top.rank == rank) {
      char why[96], head[320];
      if (m_limit > m_floor) std::snprintf(why, sizeof why, "%.3g x the fastest fluid speed at the step's start, %.3g m/s", (double)m_ratio, (double)m_vmax);
      else std::snprintf(why, sizeof why, "the floor 10 g dt");
      std::snprintf(head, sizeof head, "VELOCITY JUMP at step %lld, t = %.6g: %lld fluid particle(s) changed by more than %.3g m/s (%s) in the %s; the largest, %.3g m/s: ",
                    (long long)step, (double)t, (long long)n[s], (double)m_limit, why, stage_name((Stage)s), (double)m_worst[s].dv);
      PetscCall(PetscSynchronizedPrintf(comm, "%s%s\n", head, describe(m_worst[s].i).c_str()));
    }
    PetscCall(PetscSynchronizedFlush(comm, PETSC_STDOUT));
  }
  m_worst.fill(Worst{}); // reported once: a second call for the same step prints nothing
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace cpm::time
