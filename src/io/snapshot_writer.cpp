/// \file snapshot_writer.cpp
/// \brief Collective HDF5 snapshot files through MPI-IO, and the XDMF index.
#include "h5_util.hpp"
#include <cpm/core/error.hpp>
#include <cpm/core/events.hpp>
#include <cpm/io/snapshot_writer.hpp>
#include <hdf5.h>
#include <cstdio>
#include <algorithm>
#include <fstream>

namespace cpm::io {

using h5::agree;
using H5Id = h5::Id;

std::string SnapshotWriter::file_name(PetscInt step)
{
  char name[64];
  std::snprintf(name, sizeof name, "snapshots/snap_%06lld.h5", (long long)step);
  return name;
}

bool SnapshotWriter::wants(const char *field) const
{
  for (const auto &f : m_fields)
    if (f == field) return true;
  return false;
}

PetscErrorCode SnapshotWriter::write(MPI_Comm comm, const particles::ParticleStore &ps, const std::vector<Real> *density, PetscInt step, Real t)
{
  PetscMPIInt rank, size;
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(events::write, 0, 0, 0, 0));
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  PetscCallMPI(MPI_Comm_size(comm, &size));
  const std::size_t n = ps.n_owned;
  long long nl = (long long)n, offset = 0, ng = 0;
  PetscCallMPI(h5::row_offset(comm, nl, &offset, &ng));
  const std::string rel = file_name(step), path = m_dir + "/" + rel, tmp = path + ".tmp";
  {
    // the uncompressed size bounds what the file needs: 20 bytes of position and index and at most
    // 60 of the optional fields per particle, and the metadata
    std::string why;
    const bool room = rank != 0 || h5::room_for(m_dir + "/snapshots", (double)ng * 80.0 + 65536.0, &why);
    PetscCall(collective_check(comm, !room, "cannot write snapshot " + path + ": " + why, PETSC_ERR_FILE_WRITE));
  }
  // chunks of about a rank's share, so that each rank compresses its own rows
  const long long chunk = m_compression > 0 ? std::max<long long>(1024, ng / size + 1) : 0;
  // one field at a time through two buffers: the snapshot is written while the step's stencils
  // and matrices are alive, so its buffers add to the run's peak memory
  std::vector<double> dbuf;
  std::vector<int> ibuf;
  bool ok;
  {
    H5Id fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    ok = agree(comm, fapl.ok() && H5Pset_fapl_mpio(fapl, comm, MPI_INFO_NULL) >= 0);
    H5Id file(ok ? H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl) : -1, H5Fclose);
    ok = ok && agree(comm, file.ok());
    const int z = m_compression;
    const auto pairs = [&](const char *name, const std::vector<Real> &a, const std::vector<Real> &b) {
      dbuf.resize(2 * n);
      for (std::size_t i = 0; i < n; ++i) dbuf[2 * i] = a[i], dbuf[2 * i + 1] = b[i];
      return h5::write_rows(comm, file, name, H5T_NATIVE_DOUBLE, dbuf, 2, ng, offset, chunk, z);
    };
    const auto reals = [&](const char *name, const std::vector<Real> &a) {
      dbuf.assign(a.begin(), a.begin() + (std::ptrdiff_t)n);
      return h5::write_rows(comm, file, name, H5T_NATIVE_DOUBLE, dbuf, 1, ng, offset, chunk, z);
    };
    const auto ints = [&](const char *name, auto value_of) {
      ibuf.resize(n);
      for (std::size_t i = 0; i < n; ++i) ibuf[i] = value_of(i);
      return h5::write_rows(comm, file, name, H5T_NATIVE_INT, ibuf, 1, ng, offset, chunk, z);
    };
    ok = ok && pairs("position", ps.x, ps.y);
    // the XDMF Polyvertex connectivity (0 .. N-1): readers such as meshio need it explicitly
    ok = ok && ints("vertex_index", [&](std::size_t i) { return (int)(offset + (long long)i); });
    if (wants("velocity")) ok = ok && pairs("velocity", ps.u, ps.v);
    if (wants("pressure")) ok = ok && reals("pressure", ps.p);
    if (wants("density") && density) ok = ok && reals("density", *density);
    if (wants("volume")) ok = ok && reals("volume", ps.vol);
    if (wants("kind")) ok = ok && ints("kind", [&](std::size_t i) { return (int)ps.kind[i]; });
    if (wants("free_surface")) ok = ok && ints("free_surface", [&](std::size_t i) { return (int)ps.free_surface[i]; });
    if (wants("owner_rank")) ok = ok && ints("owner_rank", [&](std::size_t) { return (int)rank; });
    if (wants("gid")) {
      dbuf = {}, ibuf = {};
      std::vector<long long> gid(ps.gid.begin(), ps.gid.begin() + (std::ptrdiff_t)n);
      ok = ok && h5::write_rows(comm, file, "gid", H5T_NATIVE_LLONG, gid, 1, ng, offset, chunk, z);
    }
    double tv = t;
    long long sv = step;
    // attributes are collective metadata writes: every rank makes the same calls
    bool attrs = h5::write_attr(file, "time", H5T_NATIVE_DOUBLE, &tv) && h5::write_attr(file, "step", H5T_NATIVE_LLONG, &sv) &&
                 h5::write_attr(file, "n_global", H5T_NATIVE_LLONG, &ng);
    for (const auto &[k, v] : m_attrs) attrs = attrs && h5::write_string_attr(file, k.c_str(), v);
    ok = ok && agree(comm, attrs);
  } // the file is closed (collectively) here
  PetscCall(collective_check(comm, !ok, "cannot write snapshot " + path + " (HDF5 error; see the HDF5 messages above)", PETSC_ERR_FILE_WRITE));
  bool renamed = rank != 0 || std::rename(tmp.c_str(), path.c_str()) == 0;
  PetscCall(collective_check(comm, !renamed, "cannot rename " + tmp + " to " + path, PETSC_ERR_FILE_WRITE));
  while (!m_entries.empty() && m_entries.back().step >= step) m_entries.pop_back(); // rewritten after a restart
  m_entries.push_back({step, t, ng});
  m_last_step = step;
  PetscCall(write_xdmf(comm));
  PetscCall(PetscLogEventEnd(events::write, 0, 0, 0, 0));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode SnapshotWriter::write_xdmf(MPI_Comm comm)
{
  PetscMPIInt rank;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  const std::string path = m_dir + "/snapshots.xmf", tmp = path + ".tmp";
  bool ok = true;
  if (rank == 0) {
    std::ofstream f(tmp);
    f.precision(17);
    f << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n<Domain>\n<Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (const auto &e : m_entries) {
      const std::string file = file_name(e.step);
      f << "<Grid Name=\"step_" << e.step << "\" GridType=\"Uniform\">\n<Time Value=\"" << e.t << "\"/>\n";
      f << "<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << e.n << "\" NodesPerElement=\"1\"><DataItem Dimensions=\"" << e.n
        << "\" NumberType=\"Int\" Precision=\"4\" Format=\"HDF\">" << file << ":/vertex_index</DataItem></Topology>\n";
      f << "<Geometry GeometryType=\"XY\"><DataItem Dimensions=\"" << e.n << " 2\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << file
        << ":/position</DataItem></Geometry>\n";
      auto attr = [&](const char *name, const char *type, int ncomp, const char *nt, int prec) {
        if (!wants(name)) return;
        f << "<Attribute Name=\"" << name << "\" AttributeType=\"" << type << "\" Center=\"Node\"><DataItem Dimensions=\"" << e.n;
        if (ncomp > 1) f << " " << ncomp;
        f << "\" NumberType=\"" << nt << "\" Precision=\"" << prec << "\" Format=\"HDF\">" << file << ":/" << name << "</DataItem></Attribute>\n";
      };
      attr("velocity", "Vector", 2, "Float", 8);
      attr("pressure", "Scalar", 1, "Float", 8);
      attr("density", "Scalar", 1, "Float", 8);
      attr("volume", "Scalar", 1, "Float", 8);
      attr("kind", "Scalar", 1, "Int", 4);
      attr("free_surface", "Scalar", 1, "Int", 4);
      attr("owner_rank", "Scalar", 1, "Int", 4);
      attr("gid", "Scalar", 1, "Int", 8);
      f << "</Grid>\n";
    }
    f << "</Grid>\n</Domain>\n</Xdmf>\n";
    f.close();
    ok = f.good() && std::rename(tmp.c_str(), path.c_str()) == 0;
  }
  // rank 0 alone writes, but every rank must learn of a failure, or the others would go on alone
  PetscCall(collective_check(comm, !ok, "cannot write " + path, PETSC_ERR_FILE_WRITE));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace cpm::io
