/// \file checkpoint.cpp
/// \brief Collective checkpoint files (MPI-IO through parallel HDF5) and their reading.
#include "h5_util.hpp"
#include <cpm/core/error.hpp>
#include <cpm/core/events.hpp>
#include <cpm/io/checkpoint.hpp>
#include <csignal>
#include <cstdio>

namespace cpm::io {

namespace {
constexpr const char *kFormat = "cpm-petsc checkpoint 1";
const char *const kRealFields[] = {"x", "y", "u", "v", "p", "nx", "ny", "vol"};
constexpr int kReals = 8; // "vol" last: a checkpoint written before it existed reads as volume 1
const char *const kIntFields[] = {"gid", "link", "body", "kind"};

/// A small array written by rank 0 alone into a dataset every rank creates (collective metadata).
template <class T> bool write_small(MPI_Comm comm, hid_t group, const std::string &name, hid_t type, const std::vector<T> &v, int rank)
{
  const std::vector<T> empty;
  return h5::write_rows(comm, group, name.c_str(), type, rank == 0 ? v : empty, 1, (long long)v.size(), 0);
}

bool write_state(MPI_Comm comm, hid_t file, const RunState &st, int rank)
{
  h5::Id g(H5Gcreate2(file, "state", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  if (!h5::agree(comm, g.ok())) return false;
  bool ok = true;
  for (const auto &[k, v] : st.reals) ok = ok && h5::write_attr(g, k.c_str(), H5T_NATIVE_DOUBLE, &v);
  for (const auto &[k, v] : st.ints) ok = ok && h5::write_attr(g, k.c_str(), H5T_NATIVE_LLONG, &v);
  for (const auto &[k, v] : st.strings) ok = ok && h5::write_string_attr(g, k.c_str(), v);
  if (!h5::agree(comm, ok)) return false;
  for (const auto &[k, v] : st.real_arrays) ok = ok && write_small(comm, g, k, H5T_NATIVE_DOUBLE, v, rank);
  for (const auto &[k, v] : st.int_arrays) ok = ok && write_small(comm, g, k, H5T_NATIVE_LLONG, v, rank);
  return ok;
}

herr_t collect_attr(hid_t loc, const char *name, const H5A_info_t *, void *data)
{
  auto *st = static_cast<RunState *>(data);
  h5::Id a(H5Aopen(loc, name, H5P_DEFAULT), H5Aclose);
  if (!a.ok()) return -1;
  h5::Id type(H5Aget_type(a), H5Tclose);
  const H5T_class_t cls = H5Tget_class(type);
  if (cls == H5T_FLOAT) {
    double v;
    if (H5Aread(a, H5T_NATIVE_DOUBLE, &v) < 0) return -1;
    st->reals[name] = v;
  } else if (cls == H5T_INTEGER) {
    long long v;
    if (H5Aread(a, H5T_NATIVE_LLONG, &v) < 0) return -1;
    st->ints[name] = v;
  } else if (cls == H5T_STRING) {
    std::string s;
    if (!h5::read_string_attr(loc, name, &s)) return -1;
    st->strings[name] = s;
  }
  return 0;
}

herr_t collect_dataset(hid_t loc, const char *name, const H5L_info_t *, void *data)
{
  auto *st = static_cast<RunState *>(data);
  const long long n = h5::rows_of(loc, name);
  if (n < 0) return -1;
  h5::Id dset(H5Dopen2(loc, name, H5P_DEFAULT), H5Dclose);
  h5::Id type(H5Dget_type(dset), H5Tclose);
  if (H5Tget_class(type) == H5T_FLOAT) return h5::read_rows(loc, name, H5T_NATIVE_DOUBLE, 1, 0, n, &st->real_arrays[name]) ? 0 : -1;
  return h5::read_rows(loc, name, H5T_NATIVE_LLONG, 1, 0, n, &st->int_arrays[name]) ? 0 : -1;
}

/// Open for reading by every rank independently (the MPI-IO driver is not needed to read).
hid_t open_read(const std::string &path)
{
  H5E_auto2_t func;
  void *data;
  H5Eget_auto2(H5E_DEFAULT, &func, &data);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); // a missing file is reported by us, in one line
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  H5Eset_auto2(H5E_DEFAULT, func, data);
  return f;
}
} // namespace

PetscErrorCode write_checkpoint(MPI_Comm comm, const std::string &path, const particles::ParticleStore &ps, const RunState &state, const CheckpointOptions &opt)
{
  PetscMPIInt rank, size;
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(events::checkpoint, 0, 0, 0, 0));
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  PetscCallMPI(MPI_Comm_size(comm, &size));
  const std::size_t n = ps.n_owned;
  long long nl = (long long)n, offset = 0, ng = 0;
  PetscCallMPI(h5::row_offset(comm, nl, &offset, &ng));
  std::vector<long long> counts(size);
  PetscCallMPI(MPI_Allgather(&nl, 1, MPI_LONG_LONG, counts.data(), 1, MPI_LONG_LONG, comm));
  const std::string tmp = path + ".tmp";
  {
    std::string why, dir = path.substr(0, path.find_last_of('/') == std::string::npos ? 0 : path.find_last_of('/'));
    const bool room = rank != 0 || h5::room_for(dir.empty() ? "." : dir, (double)ng * 96.0 + 262144.0, &why);
    PetscCall(collective_check(comm, !room, "cannot write checkpoint " + path + ": " + why, PETSC_ERR_FILE_WRITE));
  }
  bool ok;
  {
    h5::Id fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    ok = h5::agree(comm, fapl.ok() && H5Pset_fapl_mpio(fapl, comm, MPI_INFO_NULL) >= 0);
    h5::Id file(ok ? H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl) : -1, H5Fclose);
    ok = ok && h5::agree(comm, file.ok());
    if (ok) ok = h5::agree(comm, h5::write_string_attr(file, "format", kFormat));
    h5::Id g(ok ? H5Gcreate2(file, "particles", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT) : -1, H5Gclose);
    ok = ok && h5::agree(comm, g.ok());
    const std::vector<Real> *reals[] = {&ps.x, &ps.y, &ps.u, &ps.v, &ps.p, &ps.nx, &ps.ny, &ps.vol};
    std::vector<double> buf(n);
    for (int f = 0; f < kReals && ok; ++f) {
      std::copy(reals[f]->begin(), reals[f]->begin() + n, buf.begin());
      ok = h5::write_rows(comm, g, kRealFields[f], H5T_NATIVE_DOUBLE, buf, 1, ng, offset);
    }
    std::vector<long long> ibuf(n);
    for (int f = 0; f < 4 && ok; ++f) {
      for (std::size_t i = 0; i < n; ++i) ibuf[i] = f == 0 ? ps.gid[i] : f == 1 ? ps.link[i] : f == 2 ? ps.body[i] : ps.kind[i];
      ok = h5::write_rows(comm, g, kIntFields[f], H5T_NATIVE_LLONG, ibuf, 1, ng, offset);
    }
    ok = ok && write_small(comm, g, "rank_count", H5T_NATIVE_LLONG, counts, rank);
    ok = ok && write_state(comm, file, state, rank);
    if (ok && opt.kill_before_rename) {
      H5Fflush(file, H5F_SCOPE_GLOBAL);
      MPI_Barrier(comm);
      std::raise(SIGKILL);
    }
  }
  PetscCall(collective_check(comm, !ok, "cannot write checkpoint " + tmp + " (HDF5 error; see the HDF5 messages above); the previous checkpoint is kept",
                             PETSC_ERR_FILE_WRITE));
  const bool renamed = rank != 0 || std::rename(tmp.c_str(), path.c_str()) == 0;
  PetscCall(collective_check(comm, !renamed, "cannot rename " + tmp + " to " + path, PETSC_ERR_FILE_WRITE));
  PetscCall(PetscLogEventEnd(events::checkpoint, 0, 0, 0, 0));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode read_checkpoint_state(MPI_Comm comm, const std::string &path, RunState *state, int *ranks_written)
{
  PetscFunctionBeginUser;
  *state = RunState{};
  std::string why;
  long long nranks = -1;
  {
    h5::Id file(open_read(path), H5Fclose);
    std::string format;
    if (!file.ok()) why = "cannot open it as an HDF5 file";
    else if (!h5::read_string_attr(file, "format", &format) || format != kFormat) why = "not a cpm-petsc checkpoint (attribute /format is not '" + std::string(kFormat) + "')";
    else if ((nranks = h5::rows_of(file, "particles/rank_count")) < 1 || H5Lexists(file, "state", H5P_DEFAULT) <= 0) why = "incomplete checkpoint";
    else {
      h5::Id g(H5Gopen2(file, "state", H5P_DEFAULT), H5Gclose);
      hsize_t idx = 0;
      if (!g.ok() || H5Aiterate2(g, H5_INDEX_NAME, H5_ITER_INC, &idx, collect_attr, state) < 0 ||
          H5Literate(g, H5_INDEX_NAME, H5_ITER_INC, nullptr, collect_dataset, state) < 0)
        why = "cannot read its /state group";
    }
  }
  PetscCall(collective_check(comm, !why.empty(), "-restart " + path + ": " + why, PETSC_ERR_FILE_READ));
  *ranks_written = (int)nranks;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode read_checkpoint_particles(MPI_Comm comm, const std::string &path, bool own_slice, std::vector<particles::ParticleRecord> *out)
{
  PetscMPIInt rank, size;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  PetscCallMPI(MPI_Comm_size(comm, &size));
  std::string why;
  out->clear();
  {
    h5::Id file(open_read(path), H5Fclose);
    std::vector<long long> counts;
    const long long nr = file.ok() ? h5::rows_of(file, "particles/rank_count") : -1;
    if (nr < 1 || !h5::read_rows(file, "particles/rank_count", H5T_NATIVE_LLONG, 1, 0, nr, &counts)) why = "cannot read /particles/rank_count";
    else if (own_slice && nr != size) why = "written by " + std::to_string(nr) + " ranks, not " + std::to_string(size);
    long long first = 0, count = 0;
    for (long long r = 0; why.empty() && r < nr; ++r) {
      if (!own_slice || r < rank) first += own_slice ? counts[r] : 0;
      if (!own_slice || r == rank) count += counts[r];
    }
    std::vector<double> re[kReals];
    std::vector<long long> in[4];
    const bool has_vol = why.empty() && h5::rows_of(file, "particles/vol") >= 0;
    for (int f = 0; f < (has_vol ? kReals : kReals - 1) && why.empty(); ++f)
      if (!h5::read_rows(file, (std::string("particles/") + kRealFields[f]).c_str(), H5T_NATIVE_DOUBLE, 1, first, count, &re[f])) why = std::string("cannot read /particles/") + kRealFields[f];
    for (int f = 0; f < 4 && why.empty(); ++f)
      if (!h5::read_rows(file, (std::string("particles/") + kIntFields[f]).c_str(), H5T_NATIVE_LLONG, 1, first, count, &in[f])) why = std::string("cannot read /particles/") + kIntFields[f];
    if (why.empty()) {
      out->resize((std::size_t)count);
      for (long long i = 0; i < count; ++i)
        (*out)[i] = particles::ParticleRecord{re[0][i], re[1][i], re[2][i], re[3][i], re[4][i], re[5][i], re[6][i], (GlobalId)in[0][i], (GlobalId)in[1][i],
                                              (std::int32_t)in[2][i], (std::int8_t)in[3][i], has_vol ? re[7][i] : 1.0};
    }
  }
  PetscCall(collective_check(comm, !why.empty(), "-restart " + path + ": " + why, PETSC_ERR_FILE_READ));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace cpm::io
