/// \file error.hpp
/// \brief Error conventions: PETSc calls are wrapped in PetscCall, HDF5 calls in CPM_CALL_HDF5, and
/// conditions that may differ between ranks go through collective_check() so every rank fails together.
#pragma once
#include <cpm/core/types.hpp>
#include <petscsys.h>
#include <string>

/// HDF5 returns negative values on failure; PETSc's own checker is private, so we keep ours.
#define CPM_CALL_HDF5(...)                                                                          \
  do {                                                                                              \
    if ((__VA_ARGS__) < 0) SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "HDF5 call failed: %s", #__VA_ARGS__); \
  } while (0)

namespace cpm {
/// \brief Fail on every rank if `bad` holds on any rank; the message of the lowest failing rank is used.
/// Collective on comm.
PetscErrorCode collective_check(MPI_Comm comm, bool bad, const std::string &message, PetscErrorCode code = PETSC_ERR_LIB);
} // namespace cpm
