/// \file error.hpp
/// \brief Error conventions: PETSc calls are wrapped in PetscCall, and conditions that may differ
/// between ranks go through collective_check() so every rank fails together (HDF5 failures are
/// agreed on by the writer itself, io/snapshot_writer.cpp, before the next collective call).
#pragma once
#include <cpm/core/types.hpp>
#include <petscsys.h>
#include <string>

namespace cpm {
/// \brief Fail on every rank if `bad` holds on any rank; the message of the lowest failing rank is used.
/// Collective on comm.
PetscErrorCode collective_check(MPI_Comm comm, bool bad, const std::string &message, PetscErrorCode code = PETSC_ERR_LIB);
} // namespace cpm
