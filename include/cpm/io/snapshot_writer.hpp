/// \file snapshot_writer.hpp
/// \brief Particle snapshots: one parallel HDF5 file per output time, `snapshots/snap_NNNNNN.h5`,
/// written collectively (each rank its slice at an offset from an exclusive scan of owned counts),
/// plus `snapshots.xmf`, an XDMF temporal collection that ParaView opens.
///
/// Datasets (global particle order = rank order): position (N x 2), velocity (N x 2), pressure,
/// kind (0 fluid, 1 wall, 2 dummy), gid, free_surface, owner_rank. Attributes: time, step, n_global.
/// Collective on the communicator.
#pragma once
#include <cpm/particles/particle_store.hpp>
#include <string>
#include <vector>

namespace cpm::io {

class SnapshotWriter {
public:
  void setup(const std::string &dir) { m_dir = dir; }
  /// \brief Write owned particles. Collective on comm.
  PetscErrorCode write(MPI_Comm comm, const particles::ParticleStore &ps, PetscInt step, Real t);
  std::size_t count() const { return m_entries.size(); }
  PetscInt last_step() const { return m_last_step; }

private:
  PetscErrorCode write_xdmf(MPI_Comm comm);
  struct Entry {
    std::string file;
    Real t;
    long long n;
  };
  std::string m_dir;
  std::vector<Entry> m_entries;
  PetscInt m_last_step = -1;
};

} // namespace cpm::io
