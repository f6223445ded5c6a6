/// \file slab_partition.hpp
/// \brief The flume cut into x-slabs, one per rank: rank r owns particles with cuts[r] <= x < cuts[r+1].
///
/// The outer cuts are -inf and +inf, so every x has an owner. Cuts are computed from weighted
/// particle counts (set_balanced), which is also the hook for rebalancing during a run.
#pragma once
#include <cpm/core/types.hpp>
#include <vector>

namespace cpm::decomp {

/// Relative work of a particle for the slab cut: a fluid row carries the stencil, the PPE row and
/// the regularisation; a wall particle a stencil and a row; a dummy only its neighbour entries.
/// Integers (1 : 0.6 : 0.2 scaled by 5) on purpose: their sums are exact in any order, so every
/// rank's MPI_Allreduce of them, and the cuts and re-cut decisions made from it, agree bitwise.
inline Real cost_weight(Kind k) { return k == Kind::fluid ? 5.0 : k == Kind::wall ? 3.0 : 1.0; }

class SlabPartition {
public:
  /// \brief Equal-weight cuts from all particles' x and weights (the same arrays on every rank).
  /// Not collective; every rank must pass the same data.
  void set_balanced(int n_ranks, const std::vector<Real> &x, const std::vector<Real> &weight);
  /// \brief Equal-weight cuts from each rank's own particles (gathers a histogram). Collective on comm.
  PetscErrorCode rebalance(MPI_Comm comm, const std::vector<Real> &x_owned, const std::vector<Real> &weight_owned, Real resolution);
  void set_cuts(std::vector<Real> cuts) { m_cuts = std::move(cuts); }
  int owner(Real x) const;
  Real lo(int r) const { return m_cuts[r]; }
  Real hi(int r) const { return m_cuts[r + 1]; }
  int n_ranks() const { return (int)m_cuts.size() - 1; }
  const std::vector<Real> &cuts() const { return m_cuts; }
  /// \brief Whether every inner slab is at least halo_width wide (within [x_min, x_max]).
  bool fits(Real halo_width, Real x_min, Real x_max) const;
  /// \brief Fail collectively if an inner slab is narrower than the halo width. Collective on comm.
  PetscErrorCode check_width(MPI_Comm comm, Real halo_width, Real x_min, Real x_max) const;

private:
  std::vector<Real> m_cuts;
};

} // namespace cpm::decomp
