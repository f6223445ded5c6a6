/// \file error.cpp
/// \brief Collective failure: agree on a failing rank, share its message, raise the same error everywhere.
#include <cpm/core/error.hpp>
#include <vector>

namespace cpm {
PetscErrorCode collective_check(MPI_Comm comm, bool bad, const std::string &message, PetscErrorCode code)
{
  PetscMPIInt rank, first;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  PetscMPIInt mine = bad ? rank : PETSC_MPI_INT_MAX;
  PetscCallMPI(MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, comm));
  if (first == PETSC_MPI_INT_MAX) PetscFunctionReturn(PETSC_SUCCESS);
  int len = rank == first ? (int)message.size() : 0;
  PetscCallMPI(MPI_Bcast(&len, 1, MPI_INT, first, comm));
  std::vector<char> buf(len + 1, 0);
  if (rank == first) std::copy(message.begin(), message.end(), buf.begin());
  PetscCallMPI(MPI_Bcast(buf.data(), len, MPI_CHAR, first, comm));
  SETERRQ(comm, code, "%s", buf.data());
}
} // namespace cpm
