"""The spectrum of D G L^-1 on the suite's jittered tank (l0 = 0.02, +-0.1 l0) at its first step:
the share of a divergence mode that one projection removes is lambda, so the modes with small
lambda keep their divergence, and every projection adds velocity G L^-1 d for them. Dumps the PPE
matrices of the first step with -ppe_ksp_view_mat (c = 0: L; c = 1: D G in the fluid rows, the
wall rows alike), then prints, on the fluid rows, the eigenvalues' range and distribution, the
entries a row, and the condition numbers.
Usage: source tools/env.sh; /usr/bin/python3 docs/data/accuracy/exact_projection_s26/spectrum.py OUT"""
import os
import subprocess
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))))
OUT = sys.argv[1]
os.makedirs(OUT, exist_ok=True)
for c in ("0", "1"):
    path = os.path.join(OUT, f"A_c{c}.bin")
    study = ["-cpm_study_exact_projection", c, "-cpm_study_exact_projection_pc_operator"] if c != "0" else []
    subprocess.run(["mpirun", "-n", "1", os.path.join(ROOT, "build", "cpm_petsc"), "-case", os.path.join(ROOT, "cases", "hydrostatic.yaml"),
                    "-out", os.path.join(OUT, f"run_c{c}"), "-set", "resolution.l0=0.02", "-set", "resolution.jitter=0.1", "-set", "time.dt=4e-3",
                    "-set", "output.snapshot_interval=0", "-set", "output.monitor_every=0", "-cpm_max_steps", "1", "-ppe_pc_type", "lu",
                    "-ppe_pc_drop_tol", "0", "-ppe_ksp_view_mat", f"binary:{path}", *study], check=True, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL)
# imported only now: petsc4py initialises MPI, and an mpirun started from an MPI process fails
from petsc4py import PETSc  # noqa: E402

A = {c: PETSc.Mat().load(PETSc.Viewer().createBinary(os.path.join(OUT, f"A_c{c}.bin"), "r")).convert("dense").getDenseArray().copy() for c in ("0", "1")}
L, DG = A["0"], A["1"]
# the wall rows are the same in both (the blend leaves them), so D G L^-1 is block triangular
# with unit wall rows: its fluid block holds the eigenvalues that say what a projection does
fluid = np.array([not np.array_equal(L[i], DG[i]) for i in range(L.shape[0])])
M = (DG @ np.linalg.inv(L))[np.ix_(fluid, fluid)]
lam = np.linalg.eigvals(M)
print(f"rows {L.shape[0]}: {fluid.sum()} fluid, {(~fluid).sum()} wall; entries a fluid row: L {np.count_nonzero(L[fluid]) / fluid.sum():.1f}, "
      f"D G {np.count_nonzero(DG[fluid]) / fluid.sum():.1f}")
print(f"eigenvalues of D G L^-1 on the fluid rows: real part {lam.real.min():.2e} .. {lam.real.max():.4f}, median {np.median(lam.real):.3f}, "
      f"largest |imaginary part| {abs(lam.imag).max():.1e}")
print("fluid modes with lambda below " + ", ".join(f"{t:g}: {(lam.real < t).sum()}" for t in (0.01, 0.05, 0.1, 0.3, 0.5, 0.9, 0.99)))
print(f"largest |1 - lambda| (divergence kept per projection) {abs(1 - lam).max():.5f}")
for name, m in (("L", L), ("D G", DG)):
    sv = np.linalg.svd(m, compute_uv=False)
    print(f"condition number of {name}: {sv[0] / sv[-1]:.3g}")
