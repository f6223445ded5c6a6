/// \file events.cpp
/// \brief Registration of the PETSc log class, stages and events of cpm-petsc.
#include <cpm/core/events.hpp>

namespace cpm::events {
PetscClassId classid = 0;
PetscLogStage stage_setup = 0, stage_timeloop = 0, stage_output = 0;
PetscLogEvent migrate = 0, halo_build = 0, halo_update = 0, neigh_build = 0, free_surface = 0, wls_build = 0,
              predictor = 0, ppe_assemble = 0, ppe_solve = 0, corrector = 0, regularise = 0, probes = 0, write = 0, checkpoint = 0, packing = 0;

PetscErrorCode register_all()
{
  static bool done = false;
  PetscFunctionBeginUser;
  if (done) PetscFunctionReturn(PETSC_SUCCESS);
  done = true;
  PetscCall(PetscClassIdRegister("CPM", &classid));
  PetscCall(PetscLogStageRegister("CpmSetup", &stage_setup));
  PetscCall(PetscLogStageRegister("CpmTimeLoop", &stage_timeloop));
  PetscCall(PetscLogStageRegister("CpmOutput", &stage_output));
  PetscCall(PetscLogEventRegister("CpmMigrate", classid, &migrate));
  PetscCall(PetscLogEventRegister("CpmHaloBuild", classid, &halo_build));
  PetscCall(PetscLogEventRegister("CpmHaloUpdate", classid, &halo_update));
  PetscCall(PetscLogEventRegister("CpmNeighBuild", classid, &neigh_build));
  PetscCall(PetscLogEventRegister("CpmFreeSurf", classid, &free_surface));
  PetscCall(PetscLogEventRegister("CpmWlsBuild", classid, &wls_build));
  PetscCall(PetscLogEventRegister("CpmPredict", classid, &predictor));
  PetscCall(PetscLogEventRegister("CpmPpeAssemble", classid, &ppe_assemble));
  PetscCall(PetscLogEventRegister("CpmPpeSolve", classid, &ppe_solve));
  PetscCall(PetscLogEventRegister("CpmCorrect", classid, &corrector));
  PetscCall(PetscLogEventRegister("CpmRegularise", classid, &regularise));
  PetscCall(PetscLogEventRegister("CpmProbeSample", classid, &probes));
  PetscCall(PetscLogEventRegister("CpmWrite", classid, &write));
  PetscCall(PetscLogEventRegister("CpmCheckpoint", classid, &checkpoint));
  PetscCall(PetscLogEventRegister("CpmPacking", classid, &packing));
  PetscFunctionReturn(PETSC_SUCCESS);
}
} // namespace cpm::events
