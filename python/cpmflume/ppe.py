"""Solver experiments on a pressure Poisson system dumped by cpm_petsc, through petsc4py.

Dump one step's matrix and right-hand side with PETSc's own viewers, for example the step a
checkpoint continues from::

    mpirun -n 2 build/cpm_petsc -restart OUT/checkpoint.h5 -out /tmp/dump -cpm_max_steps N+1 \\
        -ppe_ksp_view_mat binary:A.bin -ppe_ksp_view_rhs binary:b.bin

then try other Krylov methods and preconditioners on it, serially or under mpirun::

    mpirun -n 2 python3 -m cpmflume ppe A.bin b.bin --solver gmres:hypre --solver bcgs:gamg \\
        --option pc_hypre_boomeramg_strong_threshold=0.5

Each solver starts from x = 0 with the same relative tolerance; the table gives iterations,
setup and solve times, the converged reason and the true relative residual ||b - A x|| / ||b||.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence, Tuple

DEFAULT_SOLVERS = ("gmres:hypre", "bcgs:hypre", "fgmres:hypre", "gmres:gamg", "gmres:asm")


@dataclass
class SolverResult:
    """One KSP/PC choice on the system."""

    ksp: str
    pc: str
    iterations: int
    reason: str
    setup_s: float
    solve_s: float
    residual: float

    @property
    def converged(self) -> bool:
        return not self.reason.startswith("DIVERGED") and self.reason != "ITERATING"


def load_system(mat_path: str, rhs_path: str, comm=None):
    """Read a PETSc binary matrix and vector (as written by ``-ppe_ksp_view_mat binary:...``)."""
    from petsc4py import PETSc

    comm = comm or PETSc.COMM_WORLD
    A = PETSc.Mat().create(comm=comm)
    A.setType(PETSc.Mat.Type.AIJ)
    A.load(PETSc.Viewer().createBinary(mat_path, "r", comm=comm))
    b = A.createVecLeft()
    b.load(PETSc.Viewer().createBinary(rhs_path, "r", comm=comm))
    return A, b


def _reason_name(code: int) -> str:
    from petsc4py import PETSc

    for name in dir(PETSc.KSP.ConvergedReason):
        if not name.startswith("_") and getattr(PETSc.KSP.ConvergedReason, name) == code:
            return name
    return str(code)


def solve_with(A, b, ksp_type: str, pc_type: str, rtol: float = 1e-8, max_it: int = 1000,
               options: Optional[Dict[str, str]] = None, prefix: str = "exp_") -> SolverResult:
    """Solve A x = b from x = 0 with one KSP/PC choice; ``options`` go in under ``prefix``."""
    from petsc4py import PETSc

    opts = PETSc.Options()
    for k, v in (options or {}).items():
        opts[prefix + k] = v
    ksp = PETSc.KSP().create(comm=A.getComm())
    ksp.setOptionsPrefix(prefix)
    ksp.setOperators(A)
    ksp.setType(ksp_type)
    ksp.getPC().setType(pc_type)
    if pc_type == "hypre":
        ksp.getPC().setHYPREType("boomeramg")
    ksp.setTolerances(rtol=rtol, atol=0.0, max_it=max_it)
    ksp.setFromOptions()
    x = b.duplicate()
    x.set(0.0)
    t0 = time.perf_counter()
    ksp.setUp()
    t1 = time.perf_counter()
    ksp.solve(b, x)
    t2 = time.perf_counter()
    r = b.duplicate()
    A.mult(x, r)
    r.aypx(-1.0, b)
    bn = b.norm()
    res = r.norm() / bn if bn > 0 else r.norm()
    out = SolverResult(ksp_type, pc_type, ksp.getIterationNumber(), _reason_name(ksp.getConvergedReason()),
                       t1 - t0, t2 - t1, float(res))
    for k in (options or {}):
        opts.delValue(prefix + k)
    ksp.destroy()
    return out


def parse_solver(text: str) -> Tuple[str, str]:
    """``"gmres:hypre"`` -> ("gmres", "hypre")."""
    parts = text.split(":")
    if len(parts) != 2 or not all(parts):
        raise ValueError("solver %r: expected KSP:PC, e.g. gmres:hypre" % text)
    return parts[0], parts[1]


def compare_solvers(mat_path: str, rhs_path: str, solvers: Sequence[str] = DEFAULT_SOLVERS, rtol: float = 1e-8,
                    options: Optional[Dict[str, str]] = None, max_it: int = 1000) -> Tuple[int, int, List[SolverResult]]:
    """Load the system and run each solver; returns (rows, nonzeros, results)."""
    A, b = load_system(mat_path, rhs_path)
    info = A.getInfo()
    results = [solve_with(A, b, *parse_solver(s), rtol=rtol, max_it=max_it, options=options) for s in solvers]
    return A.getSize()[0], int(info["nz_used"]), results
