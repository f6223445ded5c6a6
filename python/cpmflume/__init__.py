"""Post-processing of cpm-petsc runs: loading, validation against references, plots."""
from .run import Run, load_run  # noqa: F401
