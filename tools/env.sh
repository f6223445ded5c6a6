# Sourced by the scripts: Open MPI as root, and more ranks than cores when a test asks for them.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_rmaps_base_oversubscribe=1
# yield instead of busy-polling, so that more ranks than cores do not starve each other
export OMPI_MCA_mpi_yield_when_idle=1
# no core binding: every mpirun binds from core 0 up, so two runs side by side (ctest -j2, sweeps with
# --parallel 2) would share core 0 and leave core 1 idle
export OMPI_MCA_hwloc_base_binding_policy=none
export OMP_NUM_THREADS=1
export PYTHONPATH="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/python${PYTHONPATH:+:$PYTHONPATH}"
