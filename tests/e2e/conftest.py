"""End-to-end fixtures: run the real cpm_petsc executable on the shipped cases at small sizes."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))
EXE = Path(os.environ.get("CPM_PETSC", ROOT / "build" / "cpm_petsc"))
# CPM_EXTRA_ARGS: arguments added after every run's own, to check a numerics variant against the
# whole suite (e.g. CPM_EXTRA_ARGS="-set numerics.shifting.scaling=velocity"); they override a
# test's own -set of the same key, so tests that compare two settings of that key compare nothing
EXTRA_ARGS = os.environ.get("CPM_EXTRA_ARGS", "").split()
ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1", OMPI_MCA_rmaps_base_oversubscribe="1", OMPI_MCA_mpi_yield_when_idle="1", OMPI_MCA_hwloc_base_binding_policy="none", OMP_NUM_THREADS="1")


def run_case(case: str, out: Path, ranks: int = 1, sets: dict | None = None, extra: list | None = None, check: bool = True) -> subprocess.CompletedProcess:
    """Run cases/<case>.yaml (or the case file at path `case`) on `ranks` ranks into `out` with -set overrides."""
    path = Path(case) if case.endswith(".yaml") else ROOT / "cases" / f"{case}.yaml"
    cmd = ["mpirun", "-n", str(ranks), "--oversubscribe", str(EXE), "-case", str(path), "-out", str(out),
           "-set", "output.monitor_every=0", "-ppe_ksp_error_if_not_converged"]
    for k, v in (sets or {}).items():
        cmd += ["-set", f"{k}={v}"]
    cmd += (extra or []) + EXTRA_ARGS
    proc = subprocess.run(cmd, env=ENV, capture_output=True, text=True, timeout=1200)
    if check and proc.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} exited {proc.returncode}\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return proc


@pytest.fixture(scope="session")
def exe() -> Path:
    if not EXE.exists():
        pytest.fail(f"{EXE} not built: run tools/setup.sh first")
    return EXE
