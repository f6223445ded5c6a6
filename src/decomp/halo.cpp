/// \file halo.cpp
/// \brief Particle migration (all-to-all of packed records) and the two-neighbour ghost halo.
#include <cpm/core/events.hpp>
#include <cpm/decomp/halo.hpp>
#include <cstring>

namespace cpm::decomp {

using particles::ParticleRecord;
using particles::ParticleStore;

namespace {
/// The packed particle record as an MPI type, created once (it lives until MPI_Finalize).
PetscErrorCode record_type(MPI_Datatype *type)
{
  static MPI_Datatype t = MPI_DATATYPE_NULL;
  PetscFunctionBeginUser;
  if (t == MPI_DATATYPE_NULL) {
    PetscCallMPI(MPI_Type_contiguous((int)sizeof(ParticleRecord), MPI_BYTE, &t));
    PetscCallMPI(MPI_Type_commit(&t));
  }
  *type = t;
  PetscFunctionReturn(PETSC_SUCCESS);
}
} // namespace

PetscErrorCode migrate(MPI_Comm comm, const SlabPartition &slabs, ParticleStore &ps, PetscInt *n_moved_global)
{
  PetscMPIInt rank, size;
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(events::migrate, 0, 0, 0, 0));
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  PetscCallMPI(MPI_Comm_size(comm, &size));
  ps.drop_ghosts();
  std::vector<int> dest(ps.n_owned), send_count(size, 0), recv_count(size, 0);
  PetscInt moving = 0;
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    dest[i] = slabs.owner(ps.x[i]);
    if (dest[i] != rank) ++send_count[dest[i]], ++moving;
  }
  PetscCallMPI(MPI_Allreduce(&moving, n_moved_global, 1, MPIU_INT, MPI_SUM, comm));
  if (*n_moved_global == 0) {
    PetscCall(PetscLogEventEnd(events::migrate, 0, 0, 0, 0));
    PetscFunctionReturn(PETSC_SUCCESS);
  }
  PetscCallMPI(MPI_Alltoall(send_count.data(), 1, MPI_INT, recv_count.data(), 1, MPI_INT, comm));
  std::vector<int> sdispl(size, 0), rdispl(size, 0);
  for (int r = 1; r < size; ++r) sdispl[r] = sdispl[r - 1] + send_count[r - 1], rdispl[r] = rdispl[r - 1] + recv_count[r - 1];
  std::vector<ParticleRecord> sendbuf(moving), recvbuf(rdispl[size - 1] + recv_count[size - 1]);
  std::vector<int> fill(sdispl);
  std::vector<std::uint8_t> keep(ps.n_owned, 1);
  for (std::size_t i = 0; i < ps.n_owned; ++i)
    if (dest[i] != rank) sendbuf[fill[dest[i]]++] = ps.record(i), keep[i] = 0;
  MPI_Datatype rec;
  PetscCall(record_type(&rec));
  PetscCallMPI(MPI_Alltoallv(sendbuf.data(), send_count.data(), sdispl.data(), rec, recvbuf.data(), recv_count.data(), rdispl.data(), rec, comm));
  ps.compact_owned(keep);
  for (const auto &r : recvbuf) ps.push_back(r);
  PetscCall(PetscLogEventEnd(events::migrate, 0, 0, 0, 0));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Halo::build(MPI_Comm comm, const SlabPartition &slabs, Real width, ParticleStore &ps)
{
  PetscMPIInt rank, size;
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(events::halo_build, 0, 0, 0, 0));
  m_comm = comm;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  PetscCallMPI(MPI_Comm_size(comm, &size));
  m_nbr[0] = rank > 0 ? rank - 1 : -1;
  m_nbr[1] = rank + 1 < size ? rank + 1 : -1;
  ps.drop_ghosts();
  m_export[0].clear(), m_export[1].clear();
  const Real lo = slabs.lo(rank) + width, hi = slabs.hi(rank) - width;
  for (std::size_t i = 0; i < ps.n_owned; ++i) {
    if (m_nbr[0] >= 0 && ps.x[i] < lo) m_export[0].push_back(i);
    if (m_nbr[1] >= 0 && ps.x[i] >= hi) m_export[1].push_back(i);
  }
  int nsend[2] = {(int)m_export[0].size(), (int)m_export[1].size()}, nrecv[2] = {0, 0};
  MPI_Request req[8];
  int nreq = 0;
  for (int s = 0; s < 2; ++s)
    if (m_nbr[s] >= 0) {
      PetscCallMPI(MPI_Irecv(&nrecv[s], 1, MPI_INT, m_nbr[s], 11, comm, &req[nreq++]));
      PetscCallMPI(MPI_Isend(&nsend[s], 1, MPI_INT, m_nbr[s], 11, comm, &req[nreq++]));
    }
  PetscCallMPI(MPI_Waitall(nreq, req, MPI_STATUSES_IGNORE));
  std::vector<ParticleRecord> out[2], in[2];
  MPI_Datatype rec;
  PetscCall(record_type(&rec));
  nreq = 0;
  for (int s = 0; s < 2; ++s) {
    if (m_nbr[s] < 0) continue;
    out[s].resize(nsend[s]);
    in[s].resize(nrecv[s]);
    for (int k = 0; k < nsend[s]; ++k) out[s][k] = ps.record(m_export[s][k]);
    PetscCallMPI(MPI_Irecv(in[s].data(), nrecv[s], rec, m_nbr[s], 12, comm, &req[nreq++]));
    PetscCallMPI(MPI_Isend(out[s].data(), nsend[s], rec, m_nbr[s], 12, comm, &req[nreq++]));
  }
  PetscCallMPI(MPI_Waitall(nreq, req, MPI_STATUSES_IGNORE));
  const std::size_t n_owned = ps.n_owned;
  ps.resize(n_owned + nrecv[0] + nrecv[1]);
  std::size_t at = n_owned;
  for (int s = 0; s < 2; ++s) {
    m_import_begin[s] = at;
    m_import_count[s] = nrecv[s];
    for (int k = 0; k < nrecv[s]; ++k) ps.set_record(at++, in[s][k]);
  }
  ps.n_ghost = at - n_owned;
  PetscCall(PetscLogEventEnd(events::halo_build, 0, 0, 0, 0));
  PetscFunctionReturn(PETSC_SUCCESS);
}

template <class T> PetscErrorCode Halo::exchange(std::vector<T> *const *fields, int n_fields, MPI_Datatype type)
{
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(events::halo_update, 0, 0, 0, 0));
  std::size_t send_total = (m_export[0].size() + m_export[1].size()) * n_fields;
  std::size_t recv_total = (m_import_count[0] + m_import_count[1]) * n_fields;
  m_send.resize(send_total * sizeof(T));
  m_recv.resize(recv_total * sizeof(T));
  T *send = reinterpret_cast<T *>(m_send.data()), *recv = reinterpret_cast<T *>(m_recv.data());
  MPI_Request req[4];
  int nreq = 0;
  std::size_t soff = 0, roff = 0;
  for (int s = 0; s < 2; ++s) {
    if (m_nbr[s] < 0) continue;
    const std::size_t ns = m_export[s].size() * n_fields, nr = m_import_count[s] * n_fields;
    for (int f = 0; f < n_fields; ++f)
      for (std::size_t k = 0; k < m_export[s].size(); ++k) send[soff + f * m_export[s].size() + k] = (*fields[f])[m_export[s][k]];
    PetscCallMPI(MPI_Irecv(recv + roff, (int)nr, type, m_nbr[s], 13, m_comm, &req[nreq++]));
    PetscCallMPI(MPI_Isend(send + soff, (int)ns, type, m_nbr[s], 13, m_comm, &req[nreq++]));
    soff += ns, roff += nr;
  }
  PetscCallMPI(MPI_Waitall(nreq, req, MPI_STATUSES_IGNORE));
  roff = 0;
  for (int s = 0; s < 2; ++s) {
    if (m_nbr[s] < 0) continue;
    for (int f = 0; f < n_fields; ++f)
      for (std::size_t k = 0; k < m_import_count[s]; ++k) (*fields[f])[m_import_begin[s] + k] = recv[roff + f * m_import_count[s] + k];
    roff += m_import_count[s] * n_fields;
  }
  PetscCall(PetscLogEventEnd(events::halo_update, 0, 0, 0, 0));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Halo::update(std::initializer_list<std::vector<Real> *> fields)
{
  PetscFunctionBeginUser;
  PetscCall(exchange<Real>(fields.begin(), (int)fields.size(), MPIU_REAL));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Halo::update(std::vector<PetscInt> &field)
{
  std::vector<PetscInt> *f[1] = {&field};
  PetscFunctionBeginUser;
  PetscCall(exchange<PetscInt>(f, 1, MPIU_INT));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Halo::update(std::vector<std::uint8_t> &field)
{
  std::vector<std::uint8_t> *f[1] = {&field};
  PetscFunctionBeginUser;
  PetscCall(exchange<std::uint8_t>(f, 1, MPI_UINT8_T));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace cpm::decomp
