"""Preconditioner reuse across steps (-ppe_pc_reuse_max, issue 6): an earlier step's AMG
hierarchy serves while the unknowns keep their number; the answers stay those of the converged
solve (same rtol), and a worn-out hierarchy is replaced within the step, never a failure."""
import json

import numpy as np

from conftest import run_case
from cpmflume import load_run

SETS = {"resolution.l0": 0.02, "time.dt": 2e-3, "time.end": 0.6, "output.snapshot_interval": 0}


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
    for col in a:
        if col.endswith((".p", ".pdyn")):
            scale = max(np.abs(a[col]).max(), 1.0)
            assert np.abs(a[col] - b[col]).max() < 1e-5 * scale, col
    for col in ("paddle.x", "g1.eta", "volume.volume"):
        if col in a:
            assert np.abs(a[col] - b[col]).max() < 1e-6, col


def test_reuse_is_refused_for_preconditioners_that_keep_the_old_matrix(tmp_path):
    proc = run_case("t2", tmp_path / "gamg", ranks=1, sets=SETS, extra=["-ppe_pc_reuse_max", "5", "-ppe_pc_type", "gamg"], check=False)
    assert proc.returncode != 0
    assert "-ppe_pc_reuse_max needs -ppe_pc_type hypre (got gamg)" in proc.stdout + proc.stderr


def test_other_preconditioners_run_through_changes_of_size(tmp_path):
    # the free surface changes the number of unknowns; GAMG's inner solvers used to keep the
    # old sizes across that ("Cannot change local size of Amat after use") until the KSP was rebuilt
    run_case("t2", tmp_path / "gamg", ranks=2, sets=SETS, extra=["-ppe_pc_type", "gamg"])
    s = json.loads((tmp_path / "gamg" / "summary.json").read_text())
    assert s["status"] == "completed" and s["ppe"]["resized_steps"] >= 3, s["ppe"]
    assert s["provenance"]["ppe_pc_type"] == "gamg"
