/// \file main.cpp
/// \brief cpm_petsc: mpirun -n N cpm_petsc -case FILE.yaml [-out DIR] [-set key.path=value ...] [PETSc options]
#include <cpm/app/simulation.hpp>

static const char help[] = "cpm-petsc: Consistent Particle Method solver for free-surface flows (2D, MPI).\n"
                           "Usage: mpirun -n N cpm_petsc -case FILE.yaml [-out DIR] [-set key.path=value ...] [PETSc options]\n";

int main(int argc, char **argv)
{
  int status = 0;
  PetscCall(PetscInitialize(&argc, &argv, nullptr, help));
  PetscCall(PetscLogDefaultBegin());
  {
    // the scope ends before PetscFinalize, so every PETSc object is destroyed first
    cpm::app::Simulation sim;
    bool input_ok = false;
    PetscCall(sim.setup(argc, argv, &input_ok));
    if (input_ok) {
      PetscCall(sim.run());
      status = sim.exit_status();
    } else {
      PetscBool help_only;
      PetscCall(PetscOptionsHasHelp(nullptr, &help_only));
      status = help_only ? 0 : 1;
    }
  }
  PetscCall(PetscFinalize());
  return status;
}
