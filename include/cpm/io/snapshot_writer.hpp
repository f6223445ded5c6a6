/// \file snapshot_writer.hpp
/// \brief Particle snapshots: one parallel HDF5 file per output time, `snapshots/snap_NNNNNN.h5`
/// (NNNNNN the step), written collectively (each rank its slice at an offset from an exclusive
/// scan of owned counts) under a temporary name and renamed when complete, plus `snapshots.xmf`,
/// an XDMF temporal collection that ParaView opens.
///
/// Datasets (global particle order = rank order): position (N x 2) and vertex_index (0 .. N-1,
/// the XDMF Polyvertex connectivity) always; by output.fields:
/// velocity (N x 2), pressure, density (rho n/n0 from the number density of the last PPE, at the
/// predicted positions; rho for solids), kind (0 fluid, 1 wall, 2 dummy), gid, free_surface,
/// owner_rank. Chunked and gzip-compressed at output.compression > 0. Attributes: time, step,
/// n_global, and the provenance strings given to setup() (case, version, git_sha, ranks).
/// Collective on the communicator.
#pragma once
#include <cpm/particles/particle_store.hpp>
#include <map>
#include <string>
#include <vector>

namespace cpm::io {

class SnapshotWriter {
public:
  struct Entry {
    PetscInt step;
    Real t;
    long long n;
  };
  void setup(const std::string &dir, const std::vector<std::string> &fields, int compression, const std::map<std::string, std::string> &attrs)
  {
    m_dir = dir, m_fields = fields, m_compression = compression, m_attrs = attrs;
  }
  /// \brief Write owned particles; density may be null (then not written). Collective on comm.
  PetscErrorCode write(MPI_Comm comm, const particles::ParticleStore &ps, const std::vector<Real> *density, PetscInt step, Real t);
  std::size_t count() const { return m_entries.size(); }
  PetscInt last_step() const { return m_last_step; }
  /// The snapshots written so far (XDMF index); a restart puts back those of the run it continues.
  const std::vector<Entry> &history() const { return m_entries; }
  void set_history(std::vector<Entry> h)
  {
    m_entries = std::move(h);
    m_last_step = m_entries.empty() ? -1 : m_entries.back().step;
  }
  static std::string file_name(PetscInt step);

private:
  PetscErrorCode write_xdmf(MPI_Comm comm);
  bool wants(const char *field) const;
  std::string m_dir;
  std::vector<std::string> m_fields;
  int m_compression = 0;
  std::map<std::string, std::string> m_attrs;
  std::vector<Entry> m_entries;
  PetscInt m_last_step = -1;
};

} // namespace cpm::io
