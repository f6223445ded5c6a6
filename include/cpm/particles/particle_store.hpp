/// \file particle_store.hpp
/// \brief Structure-of-arrays particle storage: owned particles in [0, n_owned), ghosts after them.
///
/// Persistent fields (migrated, checkpointed): position, velocity, pressure, wall normal, kind,
/// gid, link (a dummy's wall particle gid), body (0: fixed, >0: moving solid body) and vol (the
/// particle's volume in units of l0^2 in the number density: 1, except for fluid whose volume
/// the packing fitted, geometry/fill_packing.hpp).
/// Per-step fields (free-surface and wet flags, PPE row) are recomputed every step and reach
/// ghosts through the halo. Not collective.
#pragma once
#include <cpm/core/types.hpp>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace cpm::particles {

/// One particle's persistent state, packed for migration and checkpoints.
struct ParticleRecord {
  Real x, y, u, v, p, nx, ny;
  GlobalId gid, link;
  std::int32_t body;
  std::int8_t kind;
  Real vol = 1.0; ///< last, so that brace initialisers without it mean a volume of l0^2
};

class ParticleStore {
public:
  // persistent
  std::vector<Real> x, y, u, v, p, nx, ny;
  std::vector<GlobalId> gid, link;
  std::vector<std::int32_t> body;
  std::vector<std::int8_t> kind;
  std::vector<Real> vol;
  // per step (not migrated)
  std::vector<std::uint8_t> free_surface; ///< 1: p = 0 Dirichlet particle (fluid) or dry (wall)
  std::vector<PetscInt> row;              ///< global PPE row, -1 if p is not an unknown

  std::size_t n_owned = 0, n_ghost = 0;
  std::size_t size() const { return n_owned + n_ghost; }

  /// Resize every field to n (owned + ghost); values beyond the old size are undefined.
  void resize(std::size_t n);
  ParticleRecord record(std::size_t i) const;
  void set_record(std::size_t i, const ParticleRecord &r);
  void push_back(const ParticleRecord &r); ///< append as owned (only while n_ghost == 0)
  /// Reorder the owned particles: new position k takes old particle perm[k]. Drops ghosts.
  void permute_owned(const std::vector<std::size_t> &perm);
  /// Keep owned particles with keep[i] != 0, in order. Drops ghosts.
  void compact_owned(const std::vector<std::uint8_t> &keep);
  void drop_ghosts() { resize(n_owned), n_ghost = 0; }
  /// Become a copy of other's owned particles (persistent fields and flags, no ghosts); reuses
  /// this store's capacity, so a copy every step allocates nothing after the first.
  void copy_owned_from(const ParticleStore &other);

private:
  std::vector<std::uint64_t> m_scratch; ///< permute_owned's, one field at a time
};

} // namespace cpm::particles
