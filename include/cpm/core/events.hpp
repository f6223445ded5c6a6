/// \file events.hpp
/// \brief The single registry of PETSc log stages and events, so `-log_view` splits a step by phase.
#pragma once
#include <cpm/core/types.hpp>
#include <petscsys.h>

namespace cpm::events {
extern PetscClassId classid;
extern PetscLogStage stage_setup, stage_timeloop, stage_output;
extern PetscLogEvent migrate, halo_build, halo_update, neigh_build, free_surface, wls_build, predictor,
    ppe_assemble, ppe_solve, corrector, regularise, probes, write, checkpoint, packing;

/// \brief Register the class, stages and events once. Logically collective on PETSC_COMM_WORLD.
PetscErrorCode register_all();
} // namespace cpm::events
