/// \file packing.cpp
/// \brief Packing of the fill before t = 0 (numerics.packing) and the fit of the fluid volumes.
///
/// A square lattice cut by a sloping wall is not a rest state of the two regularisers: shifting
/// drives sum_j grad W_ij to zero, the density term drives sum_j W_ij to n0, and next to a slope
/// the lattice satisfies neither (T2's fill: n off by 2.8% rms, 22% at most), so still water
/// there moves at once (docs/seawall.md section 7). The packing runs shifting alone until it
/// stops moving particles, which makes the fill shifting's rest state; the volume fit then gives
/// each fluid particle the volume that makes its number density n0, which makes the same fill
/// the density term's rest state too. The volumes travel with the particles.
#include <cpm/core/error.hpp>
#include <cpm/core/events.hpp>
#include <cpm/time/integrator.hpp>
#include <algorithm>
#include <cmath>

namespace cpm::time {

using particles::ParticleStore;

namespace {
inline bool is_fluid(const ParticleStore &ps, std::size_t i) { return (Kind)ps.kind[i] == Kind::fluid; }
} // namespace

PetscErrorCode Integrator::density_error(Real err[2])
{
  // over the fluid whose kernel sum is not cut by the surface: the density term's domain
  const ParticleStore &ps = particles;
  Real sum[2] = {0, 0}, mx = 0;
  PetscFunctionBeginUser;
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (!is_fluid(ps, i) || ps.free_surface[i]) continue;
    bool truncated;
    const Real e = number_density(i, &truncated) / m_prm.n0 - 1.0;
    if (truncated) continue;
    sum[0] += e * e, sum[1] += 1, mx = std::max(mx, std::fabs(e));
  }
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, sum, 2, MPIU_REAL, MPI_SUM, m_comm));
  PetscCallMPI(MPI_Allreduce(&mx, &err[1], 1, MPIU_REAL, MPI_MAX, m_comm));
  err[0] = sum[1] > 0 ? std::sqrt(sum[0] / sum[1]) : 0;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Integrator::pack(PackingReport *rep)
{
  const casefile::PackingSpec &pk = m_prm.spec.packing;
  ParticleStore &ps = particles;
  const double t0 = MPI_Wtime();
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(events::packing, 0, 0, 0, 0));
  *rep = PackingReport{};
  for (std::size_t i = 0; i < ps.size(); ++i) ps.vol[i] = 1.0;
  PetscCall(refresh_geometry());
  PetscCall(density_error(rep->error_before));
  // per-step scaling whatever the run uses: still water has no speed to scale by
  const casefile::ShiftingSpec run_shifting = m_prm.spec.shifting;
  m_prm.spec.shifting.scaling = casefile::ShiftingSpec::Scaling::step;
  m_reg_scale = 1; // packing iterations have no step: the shifts as given, whatever regularisation_dt
  for (PetscInt k = 0; k < pk.iterations && !rep->converged; ++k) {
    PetscCall(decompose(nullptr));
    m_nl.build(ps.x, ps.y, ps.n_owned, ps.size(), m_prm.r_d, rowless_dummies());
    PetscInt dry, sparse;
    PetscCall(detect_surface(&dry, &sparse));
    PetscCall(shift_displacements(0.0));
    // judged below the surface region, where the density term acts: the largest shift stalls
    // at 1e-4 - 1e-3 l0 on a few particles that swing back and forth in the corners at the toe,
    // where the kernel sum is cut by the surface (and the density term leaves them alone); an
    // rms over all the fluid would be diluted by the undisturbed lattice (at l0 = 0.005 it met
    // 1e-5 after 844 iterations with the fill next to the slopes still 3.4% off n0)
    Real d2[3] = {0, 0, 0}, s2[2] = {0, 0};
    for (std::size_t i = 0; i < ps.n_owned; ++i) {
      if (!is_fluid(ps, i)) continue;
      ps.x[i] += m_dx[i], ps.y[i] += m_dy[i];
      const Real d = m_dx[i] * m_dx[i] + m_dy[i] * m_dy[i];
      d2[0] = std::max(d2[0], d), s2[0] += d, s2[1] += 1;
      if (!m_shift_region[i]) d2[1] = std::max(d2[1], d);
    }
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, d2, 2, MPIU_REAL, MPI_MAX, m_comm));
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, s2, 2, MPIU_REAL, MPI_SUM, m_comm));
    rep->iterations = k + 1, rep->last_shift = std::sqrt(d2[0]) / m_prm.l0, rep->last_shift_interior = std::sqrt(d2[1]) / m_prm.l0;
    rep->last_shift_rms = std::sqrt(s2[0] / std::max(s2[1], Real(1))) / m_prm.l0;
    rep->converged = rep->last_shift_interior < pk.tolerance;
  }
  m_prm.spec.shifting = run_shifting;
  PetscCall(refresh_geometry());
  PetscCall(density_error(rep->error_packed));
  std::copy(rep->error_packed, rep->error_packed + 2, rep->error_final);
  if (pk.volumes) {
    PetscCall(fit_volumes(rep));
    PetscCall(density_error(rep->error_final));
  }
  rep->wall_time = MPI_Wtime() - t0;
  PetscCall(PetscLogEventEnd(events::packing, 0, 0, 0, 0));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Integrator::fit_volumes(PackingReport *rep)
{
  // Unknowns: the volumes of the fluid particles whose kernel sum is not cut by the surface;
  // everything else keeps volume 1. Their equations, sum_j V_j W_ij + V_i W(0) = n0 + W(0), form
  // a principal block of the kernel matrix, which is SPD (the Wendland C2 function is positive
  // definite in 2D), so CG converges; the self term is what makes the block definite (without
  // it, a Jacobi fit of the same volumes diverged: docs/seawall.md section 7).
  ParticleStore &ps = particles;
  const std::size_t n = ps.size(), no = ps.n_owned;
  const Real W0 = m_kernel(0.0);
  PetscFunctionBeginUser;
  std::vector<Real> unk(n, 0.0), x(n, 1.0), r(no, 0.0), p(n, 0.0), Ap(no, 0.0);
  for (std::size_t i = 0; i < no; ++i) {
    if (!is_fluid(ps, i)) continue;
    bool truncated;
    number_density(i, &truncated);
    unk[i] = truncated ? 0.0 : 1.0;
  }
  PetscCall(m_halo.update({&unk}));
  // A v over the unknowns, with v's ghosts current
  auto apply = [&](const std::vector<Real> &v, std::vector<Real> &out) {
    for (std::size_t i = 0; i < no; ++i) {
      if (unk[i] == 0) continue;
      Real s = W0 * v[i];
      for (std::size_t k = m_nl.begin(i); k < m_nl.end(i); ++k) {
        const std::size_t j = m_nl[k];
        if (unk[j] != 0) s += v[j] * m_kernel(dist(ps.x[j] - ps.x[i], ps.y[j] - ps.y[i]));
      }
      out[i] = s;
    }
  };
  auto dot = [&](const std::vector<Real> &a, const std::vector<Real> &b, Real *out) -> PetscErrorCode {
    Real s = 0;
    PetscFunctionBeginUser;
    for (std::size_t i = 0; i < no; ++i)
      if (unk[i] != 0) s += a[i] * b[i];
    PetscCallMPI(MPI_Allreduce(&s, out, 1, MPIU_REAL, MPI_SUM, m_comm));
    PetscFunctionReturn(PETSC_SUCCESS);
  };
  // r = b - A 1, with b the target less what the fixed volumes contribute
  apply(x, Ap);
  for (std::size_t i = 0; i < no; ++i) {
    if (unk[i] == 0) continue;
    Real fixed = 0;
    for (std::size_t k = m_nl.begin(i); k < m_nl.end(i); ++k) {
      const std::size_t j = m_nl[k];
      if (unk[j] == 0) fixed += m_kernel(dist(ps.x[j] - ps.x[i], ps.y[j] - ps.y[i]));
    }
    r[i] = m_prm.n0 + W0 - fixed - Ap[i], p[i] = r[i];
  }
  Real rr, rr0, pAp;
  PetscInt fitted_local = 0, fitted = 0;
  for (std::size_t i = 0; i < no; ++i) fitted_local += unk[i] != 0;
  PetscCallMPI(MPI_Allreduce(&fitted_local, &fitted, 1, MPIU_INT, MPI_SUM, m_comm));
  PetscCall(dot(r, r, &rr));
  rr0 = std::max(rr, Real(1e-300));
  PetscInt it = 0;
  const Real target = 1e-24 * (m_prm.n0 + W0) * (m_prm.n0 + W0) * std::max<PetscInt>(fitted, 1);
  for (; it < 1000 && rr > target; ++it) {
    PetscCall(m_halo.update({&p}));
    apply(p, Ap);
    PetscCall(dot(p, Ap, &pAp));
    const Real alpha = rr / pAp;
    for (std::size_t i = 0; i < no; ++i)
      if (unk[i] != 0) x[i] += alpha * p[i], r[i] -= alpha * Ap[i];
    Real rr1;
    PetscCall(dot(r, r, &rr1));
    for (std::size_t i = 0; i < no; ++i)
      if (unk[i] != 0) p[i] = r[i] + rr1 / rr * p[i];
    rr = rr1;
  }
  Real lo = 1, hi = 1;
  struct {
    double dev;
    int rank;
  } worst{0.0, 0}, wg;
  std::size_t iw = 0;
  for (std::size_t i = 0; i < no; ++i)
    if (unk[i] != 0) {
      ps.vol[i] = x[i], lo = std::min(lo, x[i]), hi = std::max(hi, x[i]);
      if (std::fabs(x[i] - 1.0) > worst.dev) worst.dev = std::fabs(x[i] - 1.0), iw = i;
    }
  PetscCallMPI(MPI_Comm_rank(m_comm, &worst.rank));
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &lo, 1, MPIU_REAL, MPI_MIN, m_comm));
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &hi, 1, MPIU_REAL, MPI_MAX, m_comm));
  PetscCallMPI(MPI_Allreduce(&worst, &wg, 1, MPI_DOUBLE_INT, MPI_MAXLOC, m_comm));
  PetscCall(m_halo.update({&ps.vol}));
  rep->vol_min = lo, rep->vol_max = hi, rep->fitted = fitted, rep->cg_iterations = it;
  PetscCheck(rr <= target, m_comm, PETSC_ERR_NOT_CONVERGED, "numerics.packing: the volume fit did not converge in %" PetscInt_FMT " CG iterations (residual %g of %g)", it,
             (double)std::sqrt(rr), (double)std::sqrt(rr0));
  // a volume far from 1 marks a hole or a pile-up in the fill that shifting did not resolve (T2 at
  // l0 = 0.04, where the water over the toe is less than a particle deep, reaches 1.6)
  if (wg.dev > 0.25 && worst.rank == wg.rank)
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "numerics.packing: WARNING: fluid particle %lld at (%g, %g) has a fitted volume of %g l0^2 (volumes from %g to %g): the fill is "
                                           "uneven there\n",
                          (long long)ps.gid[iw], (double)ps.x[iw], (double)ps.y[iw], (double)ps.vol[iw], (double)lo, (double)hi));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace cpm::time
