/// \file snapshot_writer.cpp
/// \brief Collective HDF5 snapshot files through MPI-IO, and the XDMF index.
#include <cpm/core/error.hpp>
#include <cpm/core/events.hpp>
#include <cpm/io/snapshot_writer.hpp>
#include <hdf5.h>
#include <cstdio>
#include <fstream>

namespace cpm::io {

namespace {
/// An HDF5 identifier closed by its own close function when it goes out of scope, so that no
/// error path leaks it.
class H5Id {
public:
  H5Id(hid_t id, herr_t (*close)(hid_t)) : m_id(id), m_close(close) {}
  H5Id(const H5Id &) = delete;
  H5Id &operator=(const H5Id &) = delete;
  ~H5Id()
  {
    if (m_id >= 0) (void)m_close(m_id);
  }
  operator hid_t() const { return m_id; }
  bool ok() const { return m_id >= 0; }

private:
  hid_t m_id;
  herr_t (*m_close)(hid_t);
};

/// Every rank learns whether any rank failed, so that all stop before the next collective call
/// (a rank that left a collective HDF5 call alone would leave the others waiting in MPI-IO).
bool agree(MPI_Comm comm, bool ok)
{
  int mine = ok ? 1 : 0, all = 0;
  MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_LAND, comm);
  return all != 0;
}

template <class T>
bool write_dataset(MPI_Comm comm, hid_t file, const char *name, hid_t type, const std::vector<T> &data, int ncomp, long long n_global, long long offset)
{
  hsize_t gdims[2] = {(hsize_t)n_global, (hsize_t)ncomp}, ldims[2] = {(hsize_t)(data.size() / ncomp), (hsize_t)ncomp};
  hsize_t start[2] = {(hsize_t)offset, 0};
  const int rank = ncomp > 1 ? 2 : 1;
  H5Id fspace(H5Screate_simple(rank, gdims, nullptr), H5Sclose), mspace(H5Screate_simple(rank, ldims, nullptr), H5Sclose);
  H5Id xfer(H5Pcreate(H5P_DATASET_XFER), H5Pclose);
  bool ok = fspace.ok() && mspace.ok() && xfer.ok() && H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, nullptr, ldims, nullptr) >= 0 &&
            H5Pset_dxpl_mpio(xfer, H5FD_MPIO_COLLECTIVE) >= 0;
  if (!agree(comm, ok)) return false;
  H5Id dset(H5Dcreate2(file, name, type, fspace, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
  if (!agree(comm, dset.ok())) return false;
  return agree(comm, H5Dwrite(dset, type, mspace, fspace, xfer, data.empty() ? nullptr : data.data()) >= 0);
}

bool write_attr(hid_t obj, const char *name, hid_t type, const void *value)
{
  H5Id space(H5Screate(H5S_SCALAR), H5Sclose);
  if (!space.ok()) return false;
  H5Id a(H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  return a.ok() && H5Awrite(a, type, value) >= 0;
}
} // namespace

PetscErrorCode SnapshotWriter::write(MPI_Comm comm, const particles::ParticleStore &ps, PetscInt step, Real t)
{
  PetscMPIInt rank;
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(events::write, 0, 0, 0, 0));
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  const std::size_t n = ps.n_owned;
  long long nl = (long long)n, offset = 0, ng = 0;
  PetscCallMPI(MPI_Exscan(&nl, &offset, 1, MPI_LONG_LONG, MPI_SUM, comm));
  if (rank == 0) offset = 0;
  PetscCallMPI(MPI_Allreduce(&nl, &ng, 1, MPI_LONG_LONG, MPI_SUM, comm));
  char name[64];
  std::snprintf(name, sizeof name, "snap_%06lld.h5", (long long)step);
  const std::string rel = std::string("snapshots/") + name, path = m_dir + "/" + rel, tmp = path + ".tmp";
  std::vector<double> pos(2 * n), vel(2 * n), p(n);
  std::vector<int> kind(n), fs(n), owner(n, rank);
  std::vector<long long> gid(n);
  for (std::size_t i = 0; i < n; ++i) {
    pos[2 * i] = ps.x[i], pos[2 * i + 1] = ps.y[i], vel[2 * i] = ps.u[i], vel[2 * i + 1] = ps.v[i], p[i] = ps.p[i];
    kind[i] = ps.kind[i], fs[i] = ps.free_surface[i], gid[i] = ps.gid[i];
  }
  bool ok;
  {
    // written under a temporary name and renamed once complete, so a crash mid-write never
    // leaves a truncated snapshot under the real name
    H5Id fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    ok = agree(comm, fapl.ok() && H5Pset_fapl_mpio(fapl, comm, MPI_INFO_NULL) >= 0);
    H5Id file(ok ? H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl) : -1, H5Fclose);
    ok = ok && agree(comm, file.ok());
    ok = ok && write_dataset(comm, file, "position", H5T_NATIVE_DOUBLE, pos, 2, ng, offset);
    ok = ok && write_dataset(comm, file, "velocity", H5T_NATIVE_DOUBLE, vel, 2, ng, offset);
    ok = ok && write_dataset(comm, file, "pressure", H5T_NATIVE_DOUBLE, p, 1, ng, offset);
    ok = ok && write_dataset(comm, file, "kind", H5T_NATIVE_INT, kind, 1, ng, offset);
    ok = ok && write_dataset(comm, file, "free_surface", H5T_NATIVE_INT, fs, 1, ng, offset);
    ok = ok && write_dataset(comm, file, "owner_rank", H5T_NATIVE_INT, owner, 1, ng, offset);
    ok = ok && write_dataset(comm, file, "gid", H5T_NATIVE_LLONG, gid, 1, ng, offset);
    double tv = t;
    long long sv = step;
    // attributes are collective metadata writes: every rank makes the same calls
    ok = ok && agree(comm, write_attr(file, "time", H5T_NATIVE_DOUBLE, &tv) && write_attr(file, "step", H5T_NATIVE_LLONG, &sv) &&
                               write_attr(file, "n_global", H5T_NATIVE_LLONG, &ng));
  } // the file is closed (collectively) here
  PetscCall(collective_check(comm, !ok, "cannot write snapshot " + path + " (HDF5 error; see the HDF5 messages above)", PETSC_ERR_FILE_WRITE));
  bool renamed = rank != 0 || std::rename(tmp.c_str(), path.c_str()) == 0;
  PetscCall(collective_check(comm, !renamed, "cannot rename " + tmp + " to " + path, PETSC_ERR_FILE_WRITE));
  m_entries.push_back({rel, t, ng});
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
    f << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n<Domain>\n<Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (const auto &e : m_entries) {
      f << "<Grid Name=\"particles\" GridType=\"Uniform\">\n<Time Value=\"" << e.t << "\"/>\n";
      f << "<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << e.n << "\"/>\n";
      f << "<Geometry GeometryType=\"XY\"><DataItem Dimensions=\"" << e.n << " 2\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << e.file
        << ":/position</DataItem></Geometry>\n";
      auto attr = [&](const char *name, const char *type, int ncomp, const char *nt, int prec) {
        f << "<Attribute Name=\"" << name << "\" AttributeType=\"" << type << "\" Center=\"Node\"><DataItem Dimensions=\"" << e.n;
        if (ncomp > 1) f << " " << ncomp;
        f << "\" NumberType=\"" << nt << "\" Precision=\"" << prec << "\" Format=\"HDF\">" << e.file << ":/" << name << "</DataItem></Attribute>\n";
      };
      attr("velocity", "Vector", 2, "Float", 8);
      attr("pressure", "Scalar", 1, "Float", 8);
      attr("kind", "Scalar", 1, "Int", 4);
      attr("free_surface", "Scalar", 1, "Int", 4);
      attr("owner_rank", "Scalar", 1, "Int", 4);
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
