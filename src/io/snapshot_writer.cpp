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
template <class T>
PetscErrorCode write_dataset(hid_t file, const char *name, hid_t type, const std::vector<T> &data, int ncomp, long long n_global, long long offset)
{
  PetscFunctionBeginUser;
  hsize_t gdims[2] = {(hsize_t)n_global, (hsize_t)ncomp}, ldims[2] = {(hsize_t)(data.size() / ncomp), (hsize_t)ncomp};
  hsize_t start[2] = {(hsize_t)offset, 0};
  const int rank = ncomp > 1 ? 2 : 1;
  hid_t fspace = H5Screate_simple(rank, gdims, nullptr);
  hid_t dset = H5Dcreate2(file, name, type, fspace, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  CPM_CALL_HDF5(dset);
  hid_t mspace = H5Screate_simple(rank, ldims, nullptr);
  CPM_CALL_HDF5(H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, nullptr, ldims, nullptr));
  hid_t xfer = H5Pcreate(H5P_DATASET_XFER);
  CPM_CALL_HDF5(H5Pset_dxpl_mpio(xfer, H5FD_MPIO_COLLECTIVE));
  CPM_CALL_HDF5(H5Dwrite(dset, type, mspace, fspace, xfer, data.empty() ? nullptr : data.data()));
  H5Pclose(xfer), H5Sclose(mspace), H5Dclose(dset), H5Sclose(fspace);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode write_attr(hid_t obj, const char *name, hid_t type, const void *value)
{
  PetscFunctionBeginUser;
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  CPM_CALL_HDF5(a);
  CPM_CALL_HDF5(H5Awrite(a, type, value));
  H5Aclose(a), H5Sclose(space);
  PetscFunctionReturn(PETSC_SUCCESS);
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
  const std::string rel = std::string("snapshots/") + name, path = m_dir + "/" + rel;
  hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  CPM_CALL_HDF5(H5Pset_fapl_mpio(fapl, comm, MPI_INFO_NULL));
  hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
  PetscCheck(file >= 0, comm, PETSC_ERR_FILE_OPEN, "cannot create snapshot file %s", path.c_str());
  H5Pclose(fapl);
  std::vector<double> pos(2 * n), vel(2 * n), p(n);
  std::vector<int> kind(n), fs(n), owner(n, rank);
  std::vector<long long> gid(n);
  for (std::size_t i = 0; i < n; ++i) {
    pos[2 * i] = ps.x[i], pos[2 * i + 1] = ps.y[i], vel[2 * i] = ps.u[i], vel[2 * i + 1] = ps.v[i], p[i] = ps.p[i];
    kind[i] = ps.kind[i], fs[i] = ps.free_surface[i], gid[i] = ps.gid[i];
  }
  PetscCall(write_dataset(file, "position", H5T_NATIVE_DOUBLE, pos, 2, ng, offset));
  PetscCall(write_dataset(file, "velocity", H5T_NATIVE_DOUBLE, vel, 2, ng, offset));
  PetscCall(write_dataset(file, "pressure", H5T_NATIVE_DOUBLE, p, 1, ng, offset));
  PetscCall(write_dataset(file, "kind", H5T_NATIVE_INT, kind, 1, ng, offset));
  PetscCall(write_dataset(file, "free_surface", H5T_NATIVE_INT, fs, 1, ng, offset));
  PetscCall(write_dataset(file, "owner_rank", H5T_NATIVE_INT, owner, 1, ng, offset));
  PetscCall(write_dataset(file, "gid", H5T_NATIVE_LLONG, gid, 1, ng, offset));
  double tv = t;
  long long sv = step;
  PetscCall(write_attr(file, "time", H5T_NATIVE_DOUBLE, &tv));
  PetscCall(write_attr(file, "step", H5T_NATIVE_LLONG, &sv));
  PetscCall(write_attr(file, "n_global", H5T_NATIVE_LLONG, &ng));
  CPM_CALL_HDF5(H5Fclose(file));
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
