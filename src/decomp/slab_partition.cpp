/// \file slab_partition.cpp
/// \brief Slab cuts by weighted quantiles of x.
#include <cpm/decomp/slab_partition.hpp>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace cpm::decomp {

namespace {
std::vector<Real> quantile_cuts(int n_ranks, const std::vector<Real> &xs, const std::vector<Real> &w)
{
  const Real inf = std::numeric_limits<Real>::infinity();
  std::vector<Real> cuts(n_ranks + 1);
  cuts.front() = -inf, cuts.back() = inf;
  std::vector<std::size_t> order(xs.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return xs[a] < xs[b]; });
  Real total = std::accumulate(w.begin(), w.end(), Real(0));
  Real acc = 0;
  int r = 1;
  for (std::size_t k = 0; k < order.size() && r < n_ranks; ++k) {
    acc += w[order[k]];
    while (r < n_ranks && acc >= total * r / n_ranks) {
      // cut half way to the next particle so no particle sits on a cut
      Real xa = xs[order[k]], xb = k + 1 < order.size() ? xs[order[k + 1]] : xa;
      cuts[r++] = 0.5 * (xa + xb);
    }
  }
  for (; r < n_ranks; ++r) cuts[r] = cuts[r - 1];
  return cuts;
}
} // namespace

void SlabPartition::set_balanced(int n_ranks, const std::vector<Real> &x, const std::vector<Real> &weight)
{
  m_cuts = quantile_cuts(n_ranks, x, weight);
}

PetscErrorCode SlabPartition::rebalance(MPI_Comm comm, const std::vector<Real> &x_owned, const std::vector<Real> &weight_owned, Real resolution)
{
  PetscMPIInt size;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_size(comm, &size));
  Real lo = std::numeric_limits<Real>::max(), hi = -lo;
  for (Real xv : x_owned) lo = std::min(lo, xv), hi = std::max(hi, xv);
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &lo, 1, MPIU_REAL, MPI_MIN, comm));
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &hi, 1, MPIU_REAL, MPI_MAX, comm));
  PetscCheck(hi >= lo, comm, PETSC_ERR_ARG_WRONGSTATE, "cannot rebalance slabs: no particles on any rank");
  const std::size_t nbins = std::max<std::size_t>(1, (std::size_t)std::ceil((hi - lo) / resolution) + 1);
  std::vector<Real> hist(nbins, 0.0), centres(nbins);
  for (std::size_t k = 0; k < x_owned.size(); ++k) hist[std::min(nbins - 1, (std::size_t)((x_owned[k] - lo) / resolution))] += weight_owned[k];
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, hist.data(), (int)nbins, MPIU_REAL, MPI_SUM, comm));
  for (std::size_t b = 0; b < nbins; ++b) centres[b] = lo + (b + 0.5) * resolution;
  m_cuts = quantile_cuts(size, centres, hist);
  PetscFunctionReturn(PETSC_SUCCESS);
}

int SlabPartition::owner(Real x) const
{
  auto it = std::upper_bound(m_cuts.begin() + 1, m_cuts.end() - 1, x);
  return (int)(it - m_cuts.begin()) - 1;
}

bool SlabPartition::fits(Real halo_width, Real x_min, Real x_max) const
{
  if (n_ranks() == 1) return true;
  for (int r = 0; r < n_ranks(); ++r)
    if (std::min(hi(r), x_max) - std::max(lo(r), x_min) < halo_width) return false;
  return true;
}

PetscErrorCode SlabPartition::check_width(MPI_Comm comm, Real halo_width, Real x_min, Real x_max) const
{
  PetscFunctionBeginUser;
  if (n_ranks() == 1) PetscFunctionReturn(PETSC_SUCCESS); // one slab needs no halo
  for (int r = 0; r < n_ranks(); ++r) {
    Real a = std::max(lo(r), x_min), b = std::min(hi(r), x_max);
    PetscCheck(b - a >= halo_width, comm, PETSC_ERR_ARG_OUTOFRANGE,
               "slab %d is %g m wide, narrower than the halo width %g m: use fewer ranks (at most about %d for this case) or a smaller l0",
               r, (double)(b - a), (double)halo_width, (int)std::max(1.0, std::floor((x_max - x_min) / halo_width)));
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace cpm::decomp
