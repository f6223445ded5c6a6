/// \file h5_util.hpp
/// \brief Private helpers of the io module: scoped HDF5 identifiers and agreement on failure.
#pragma once
#include <hdf5.h>
#include <mpi.h>
#include <algorithm>
#include <cstdint>
#include <string>
#include <sys/statvfs.h>
#include <vector>

namespace cpm::io::h5 {

/// An HDF5 identifier closed by its own close function when it goes out of scope, so that no
/// error path leaks it.
class Id {
public:
  Id(hid_t id, herr_t (*close)(hid_t)) : m_id(id), m_close(close) {}
  Id(const Id &) = delete;
  Id &operator=(const Id &) = delete;
  ~Id()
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
inline bool agree(MPI_Comm comm, bool ok)
{
  int mine = ok ? 1 : 0, all = 0;
  MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_LAND, comm);
  return all != 0;
}

/// Scalar attribute; in a parallel file every rank makes the same call with the same value.
inline bool write_attr(hid_t obj, const char *name, hid_t type, const void *value)
{
  Id space(H5Screate(H5S_SCALAR), H5Sclose);
  if (!space.ok()) return false;
  Id a(H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  return a.ok() && H5Awrite(a, type, value) >= 0;
}

/// Whether the file system of `dir` has room for `bytes` more (and a margin). Parallel HDF5 1.10
/// cannot recover collectively from a write that fails for lack of space: the ranks end up in
/// different collectives inside H5Fclose and hang. So every writer checks first, on rank 0.
inline bool room_for(const std::string &dir, double bytes, std::string *why)
{
  struct statvfs st;
  if (statvfs(dir.c_str(), &st) != 0) return true; // cannot tell: let the write report
  const double avail = (double)st.f_bavail * (double)st.f_frsize, need = 1.2 * bytes + (1 << 20);
  if (avail >= need) return true;
  *why = "not enough disk space in " + dir + ": " + std::to_string((long long)(need / 1024)) + " KiB needed, " + std::to_string((long long)(avail / 1024)) +
         " KiB free; the previous outputs are intact";
  return false;
}

/// Where this rank's rows start in a dataset of all ranks' rows (rank order), and the total.
inline int row_offset(MPI_Comm comm, long long n_local, long long *offset, long long *n_global)
{
  int rank, err;
  MPI_Comm_rank(comm, &rank);
  *offset = 0;
  if ((err = MPI_Exscan(&n_local, offset, 1, MPI_LONG_LONG, MPI_SUM, comm))) return err;
  if (rank == 0) *offset = 0; // MPI_Exscan leaves rank 0's result undefined
  return MPI_Allreduce(&n_local, n_global, 1, MPI_LONG_LONG, MPI_SUM, comm);
}

/// Variable-length UTF-8 string attribute (h5py reads it as str).
inline bool write_string_attr(hid_t obj, const char *name, const std::string &value)
{
  Id type(H5Tcopy(H5T_C_S1), H5Tclose);
  if (!type.ok() || H5Tset_size(type, H5T_VARIABLE) < 0 || H5Tset_cset(type, H5T_CSET_UTF8) < 0) return false;
  const char *ptr = value.c_str();
  return write_attr(obj, name, type, &ptr);
}

inline bool read_string_attr(hid_t obj, const char *name, std::string *value)
{
  if (H5Aexists(obj, name) <= 0) return false;
  Id a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  if (!a.ok()) return false;
  Id type(H5Aget_type(a), H5Tclose);
  if (!type.ok() || H5Tget_class(type) != H5T_STRING) return false;
  if (H5Tis_variable_str(type) > 0) {
    Id mem(H5Tcopy(H5T_C_S1), H5Tclose);
    char *ptr = nullptr;
    if (!mem.ok() || H5Tset_size(mem, H5T_VARIABLE) < 0 || H5Tset_cset(mem, H5Tget_cset(type)) < 0 || H5Aread(a, mem, &ptr) < 0) return false;
    *value = ptr ? ptr : "";
    Id space(H5Aget_space(a), H5Sclose);
    H5Dvlen_reclaim(mem, space, H5P_DEFAULT, &ptr);
    return true;
  }
  std::vector<char> buf(H5Tget_size(type) + 1, 0);
  if (H5Aread(a, type, buf.data()) < 0) return false;
  *value = std::string(buf.data());
  return true;
}

/// A dataset of n_global rows of ncomp values, each rank writing its rows from `offset`
/// (collective). With chunk_rows > 0 the dataset is chunked, and gzip-compressed at level
/// `deflate` (1..9) if deflate > 0: parallel HDF5 writes filtered datasets collectively.
template <class T>
bool write_rows(MPI_Comm comm, hid_t file, const char *name, hid_t type, const std::vector<T> &data, int ncomp, long long n_global, long long offset,
                long long chunk_rows = 0, int deflate = 0)
{
  hsize_t gdims[2] = {(hsize_t)n_global, (hsize_t)ncomp}, ldims[2] = {(hsize_t)(data.size() / ncomp), (hsize_t)ncomp};
  hsize_t start[2] = {(hsize_t)offset, 0};
  const int rank = ncomp > 1 ? 2 : 1;
  Id fspace(H5Screate_simple(rank, gdims, nullptr), H5Sclose), mspace(H5Screate_simple(rank, ldims, nullptr), H5Sclose);
  Id xfer(H5Pcreate(H5P_DATASET_XFER), H5Pclose), dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  bool ok = fspace.ok() && mspace.ok() && xfer.ok() && dcpl.ok() && H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, nullptr, ldims, nullptr) >= 0 &&
            H5Pset_dxpl_mpio(xfer, H5FD_MPIO_COLLECTIVE) >= 0;
  if (ok && chunk_rows > 0 && n_global > 0) {
    hsize_t cdims[2] = {(hsize_t)std::min<long long>(chunk_rows, n_global), (hsize_t)ncomp};
    ok = H5Pset_chunk(dcpl, rank, cdims) >= 0 && (deflate <= 0 || (H5Pset_shuffle(dcpl) >= 0 && H5Pset_deflate(dcpl, (unsigned)deflate) >= 0));
  }
  if (!agree(comm, ok)) return false;
  Id dset(H5Dcreate2(file, name, type, fspace, H5P_DEFAULT, dcpl, H5P_DEFAULT), H5Dclose);
  if (!agree(comm, dset.ok())) return false;
  if (n_global == 0) return true; // an empty dataset has nothing to transfer (MPI-IO refuses the empty write)
  return agree(comm, H5Dwrite(dset, type, mspace, fspace, xfer, data.empty() ? nullptr : data.data()) >= 0);
}

/// Rows [first, first + count) of a dataset of ncomp columns (independent read). False on any error.
template <class T> bool read_rows(hid_t file, const char *name, hid_t type, int ncomp, long long first, long long count, std::vector<T> *out)
{
  Id dset(H5Dopen2(file, name, H5P_DEFAULT), H5Dclose);
  if (!dset.ok()) return false;
  Id fspace(H5Dget_space(dset), H5Sclose);
  hsize_t dims[2] = {0, 1};
  const int nd = fspace.ok() ? H5Sget_simple_extent_dims(fspace, dims, nullptr) : -1;
  if (nd < 1 || (nd == 1 ? 1 : (int)dims[1]) != ncomp || (long long)dims[0] < first + count) return false;
  out->resize((std::size_t)(count * ncomp));
  if (count == 0) return true;
  hsize_t start[2] = {(hsize_t)first, 0}, cnt[2] = {(hsize_t)count, (hsize_t)ncomp};
  Id mspace(H5Screate_simple(nd, cnt, nullptr), H5Sclose);
  return mspace.ok() && H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, nullptr, cnt, nullptr) >= 0 &&
         H5Dread(dset, type, mspace, fspace, H5P_DEFAULT, out->data()) >= 0;
}

/// Length of a dataset's first dimension (-1 if it does not exist).
inline long long rows_of(hid_t file, const char *name)
{
  if (H5Lexists(file, name, H5P_DEFAULT) <= 0) return -1;
  Id dset(H5Dopen2(file, name, H5P_DEFAULT), H5Dclose);
  if (!dset.ok()) return -1;
  Id fspace(H5Dget_space(dset), H5Sclose);
  hsize_t dims[2] = {0, 0};
  return fspace.ok() && H5Sget_simple_extent_dims(fspace, dims, nullptr) >= 1 ? (long long)dims[0] : -1;
}

} // namespace cpm::io::h5
