# Sourced by the scripts: Open MPI as root, and more ranks than cores when a test asks for them.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_rmaps_base_oversubscribe=1
# yield instead of busy-polling, so that more ranks than cores do not starve each other
export OMPI_MCA_mpi_yield_when_idle=1
export OMP_NUM_THREADS=1
export PYTHONPATH="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/python${PYTHONPATH:+:$PYTHONPATH}"
