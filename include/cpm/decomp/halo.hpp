/// \file halo.hpp
/// \brief Migration of owned particles between slabs, and the ghost halo.
///
/// Vocabulary: a rank *owns* the particles in its slab and *knows* ghosts, read-only copies of
/// particles owned by the neighbouring slabs that lie within the halo width of its edges. The
/// *export* list of a rank names its owned particles that are ghosts elsewhere; *build* sends
/// whole records and appends them after the owned range; *update* refreshes chosen fields of the
/// ghosts from their owners (forward direction), and may be called many times per step without
/// rebuilding the plan. The plan is valid until the owned particles move or are reordered.
/// Slabs must be at least the halo width wide, so ghosts come only from ranks r-1 and r+1.
#pragma once
#include <cpm/decomp/slab_partition.hpp>
#include <cpm/particles/particle_store.hpp>
#include <cstdint>
#include <vector>

namespace cpm::decomp {

/// \brief Send every owned particle to the owner of its x. Drops ghosts. Returns the global number
/// of particles that moved. Collective on comm.
PetscErrorCode migrate(MPI_Comm comm, const SlabPartition &slabs, particles::ParticleStore &ps, PetscInt *n_moved_global);

class Halo {
public:
  /// \brief Build the export lists and append ghosts to ps. Collective on comm.
  PetscErrorCode build(MPI_Comm comm, const SlabPartition &slabs, Real width, particles::ParticleStore &ps);
  /// \brief Refresh ghost values of the given fields from their owners. Collective on comm.
  PetscErrorCode update(std::initializer_list<std::vector<Real> *> fields);
  PetscErrorCode update(std::vector<PetscInt> &field);
  PetscErrorCode update(std::vector<std::uint8_t> &field);
  std::size_t n_export() const { return m_export[0].size() + m_export[1].size(); }

private:
  template <class T> PetscErrorCode exchange(std::vector<T> *const *fields, int n_fields, MPI_Datatype type);
  MPI_Comm m_comm = MPI_COMM_NULL;
  int m_nbr[2] = {-1, -1};               ///< left, right neighbour rank (-1: none)
  std::vector<std::size_t> m_export[2];  ///< owned indices sent to left, right
  std::size_t m_import_begin[2] = {0, 0}, m_import_count[2] = {0, 0};
  std::vector<char> m_send, m_recv;
};

} // namespace cpm::decomp
