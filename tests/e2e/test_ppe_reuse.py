"""The PPE's preconditioner options (issue 6). Reuse across steps (-ppe_pc_reuse_max): an
earlier step's AMG hierarchy serves while the unknowns keep their number. The sparsified
preconditioning matrix (-ppe_pc_drop_tol, on by default): the AMG is set up on the PPE matrix
less its weak couplings. Either way the answers stay those of the converged solve (same rtol),
and a preconditioner that fails is replaced within the step, never a failure of the run."""
import json

import numpy as np

from conftest import run_case
from cpmflume import load_run

# the fill as generated: these tests are about the PPE's preconditioners, and the packing (8 s a
# run on 2 ranks) would only lengthen the suite
SETS = {"resolution.l0": 0.02, "time.dt": 2e-3, "time.end": 0.6, "output.snapshot_interval": 0, "numerics.packing.iterations": 0}


def test_reused_preconditioner_gives_the_same_flow(tmp_path):
    run_case("t2", tmp_path / "fresh", ranks=2, sets=SETS)
    # growth 1.2: a reused hierarchy gets at most 1.2x the iterations of a fresh one, so the
    # fall-back path (a fresh set-up inside the same step) is exercised too
    run_case("t2", tmp_path / "reused", ranks=2, sets=SETS, extra=["-ppe_pc_reuse_max", "10", "-ppe_pc_reuse_growth", "1.2"])
    fresh, reused = (json.loads((tmp_path / n / "summary.json").read_text()) for n in ("fresh", "reused"))
    assert fresh["ppe"]["reused_steps"] == 0 and reused["ppe"]["reused_steps"] > 50, reused["ppe"]
    assert reused["ppe"]["reuse_fallbacks"] > 0, reused["ppe"]
    assert reused["status"] == "completed" and reused["steps"] == fresh["steps"]
    a, b = (load_run(str(tmp_path / n)).series for n in ("fresh", "reused"))
    # both solves stop at rtol 1e-8: the pressures, and what they move, agree far below the
    # bounds here (measured 2e-9 relative on the pressure sensors)
    _agree(a, b, 1e-5, per_column=True)


def test_reuse_is_refused_for_preconditioners_that_keep_the_old_matrix(tmp_path):
    proc = run_case("t2", tmp_path / "gamg", ranks=1, sets=SETS, extra=["-ppe_pc_reuse_max", "5", "-ppe_pc_type", "gamg"], check=False)
    assert proc.returncode != 0
    assert "-ppe_pc_reuse_max needs -ppe_pc_type hypre (got gamg)" in proc.stdout + proc.stderr


def test_other_preconditioners_run_through_changes_of_size(tmp_path):
    # the free surface changes the number of unknowns; GAMG's inner solvers used to keep the
    # old sizes across that ("Cannot change local size of Amat after use") until the KSP was rebuilt
    run_case("t2", tmp_path / "gamg", ranks=2, sets=SETS, extra=["-ppe_pc_type", "gamg"])
    s = json.loads((tmp_path / "gamg" / "summary.json").read_text())
    # at least one change of size is what the test needs (the packed fill of t2.yaml changes the
    # surface rows less often: 2 changes in these 0.6 s against 3+ from the fill as generated)
    assert s["status"] == "completed" and s["ppe"]["resized_steps"] >= 1, s["ppe"]
    assert s["provenance"]["ppe_pc_type"] == "gamg"


def _agree(a, b, rel_p, per_column=False):
    """The sensors' absolute pressures agree to rel_p of the largest of them; with per_column,
    each absolute and dynamic pressure column to rel_p of its own largest value (at least 1 Pa).
    The surface and the volume agree to 1e-6."""
    cols = [c for c in a if c.endswith((".p", ".pdyn") if per_column else ".p")]
    largest = max(np.abs(a[c]).max() for c in cols)
    for col in cols:
        scale = max(np.abs(a[col]).max(), 1.0) if per_column else largest
        assert np.abs(a[col] - b[col]).max() < rel_p * scale, col
    for col in ("paddle.x", "g1.eta", "volume.volume"):
        if col in a:
            assert np.abs(a[col] - b[col]).max() < 1e-6, col


def test_sparsified_preconditioner_gives_the_same_flow_and_falls_back(tmp_path):
    run_case("t2", tmp_path / "whole", ranks=2, sets=SETS, extra=["-ppe_pc_drop_tol", "0"])
    run_case("t2", tmp_path / "sparse", ranks=2, sets=SETS)  # the default, 0.3
    # nearly everything dropped and too few iterations allowed for it: most steps' first solve
    # fails and is redone with the whole matrix, which converges within the same limit; with no
    # rest after a failure every step tries the sparsified matrix again
    bad = ["-ppe_pc_drop_tol", "0.99", "-ppe_ksp_max_it", "16"]
    run_case("t2", tmp_path / "fallback", ranks=2, sets=SETS, extra=bad + ["-ppe_pc_drop_rest", "0"])
    run_case("t2", tmp_path / "rested", ranks=2, sets=SETS, extra=bad + ["-ppe_pc_drop_rest", "10"])
    whole, sparse, fallback, rested = (json.loads((tmp_path / n / "summary.json").read_text()) for n in ("whole", "sparse", "fallback", "rested"))
    for s in (whole, sparse, fallback, rested):
        assert s["status"] == "completed" and s["steps"] == whole["steps"], s["status"]
    assert whole["ppe"]["pmat_fallbacks"] == 0 and sparse["ppe"]["pmat_fallbacks"] == 0
    assert fallback["ppe"]["pmat_fallbacks"] > 0.5 * fallback["steps"], fallback["ppe"]
    # a failure buys 10 steps on the whole matrix: at most one failure in 11 steps (the upper
    # bound follows from the code), and the sparsified matrix is tried again after each rest; the
    # lower bound assumes, as the fall-back run shows for most steps, that it fails again there
    n_rested = rested["ppe"]["pmat_fallbacks"]
    assert 0.5 * rested["steps"] / 11 < n_rested <= rested["steps"] / 11 + 1, rested["ppe"]
    assert rested["ppe"]["mean_iterations"] < fallback["ppe"]["mean_iterations"], (rested["ppe"], fallback["ppe"])
    # the operator is the stencils' product while the preconditioner is set up on the sparsified
    # matrix, and assembled while it is set up on the whole one: never with -ppe_pc_drop_tol 0,
    # every step otherwise (a fall-back assembles it within its step), but not the rest's 10 steps
    # after each failure (the last rest may be cut short by the end of the run)
    steps = whole["steps"]
    assert whole["ppe"]["stencil_operator_steps"] == 0, whole["ppe"]
    assert sparse["ppe"]["stencil_operator_steps"] == steps and fallback["ppe"]["stencil_operator_steps"] == steps, (sparse["ppe"], fallback["ppe"])
    assert steps - 10 * n_rested <= rested["ppe"]["stencil_operator_steps"] <= steps - 10 * (n_rested - 1), rested["ppe"]
    a, b, c, d = (load_run(str(tmp_path / n)).series for n in ("whole", "sparse", "fallback", "rested"))
    # all stop at rtol 1e-8 of their own preconditioned residual (measured: 1e-9 of the largest
    # sensor pressure between whole and sparse). In the fall-back run the steps whose first
    # attempt did converge were preconditioned by little more than the diagonal, and rtol on that
    # preconditioned residual bounds the error only up to the condition number of the PPE (about
    # 1e4 here): 5e-6 measured, so 1e-4 still tells a converged answer from a wrong one
    _agree(a, b, 1e-6)
    _agree(a, c, 1e-4)
    _agree(a, d, 1e-4)
