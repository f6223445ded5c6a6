"""Dynamic slab rebalancing (issue 6): as the dam-break surge carries the water downstream, the
slabs are re-cut to keep the ranks' work even, the physics does not notice, and a restart makes
the same re-cuts (so it stays bitwise)."""
from __future__ import annotations

import json

import h5py
import numpy as np
import pytest

from conftest import ENV, EXE, run_case
from cpmflume import load_run
from test_restart import by_gid, final_snapshot, restart

T_END = 2.0 / np.sqrt(2 * 9.81)  # T = 2: the surge has crossed most of the tank
BASE = {"resolution.l0": 0.04, "time.end": T_END, "output.snapshot_interval": 0, "balance.interval": 20}


def summary(out):
    return json.loads((out / "summary.json").read_text())


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("balance")
    # threshold 1e9: measured at every check, never re-cut; the 3-rank run, oversubscribed on
    # 2 cores (the slowest run of the suite at full length), to half the time: 6 checks
    for name, ranks, th, end in (("fixed", 2, 1e9, T_END), ("balanced", 2, 1.03, T_END), ("balanced3", 3, 1.03, T_END / 2)):
        run_case("dam_break", base / name, ranks=ranks, sets=BASE | {"balance.threshold": th, "time.end": end})
    return base


def test_rebalancing_keeps_the_slab_weights_even(runs):
    fixed, bal, bal3 = (summary(runs / n)["balance"] for n in ("fixed", "balanced", "balanced3"))
    assert fixed["rebalances"] == 0 and bal["rebalances"] > 0 and bal3["rebalances"] > 0
    # without re-cuts the surge leaves one slab much heavier; with them every check starts near even
    assert fixed["imbalance_max"] > 1.2, fixed
    assert bal["imbalance_max"] < 1.1 < fixed["imbalance_max"], (bal, fixed)
    assert bal["imbalance_mean"] < fixed["imbalance_mean"] - 0.05, (bal, fixed)
    assert bal3["imbalance_max"] < 1.15, bal3
    series = load_run(str(runs / "balanced")).series["imbalance"]
    assert series.max() == pytest.approx(bal["imbalance_max"], abs=1e-4)


def test_the_physics_does_not_depend_on_the_cut(runs):
    # A re-cut changes only the order of the sums, as another rank count does, and the surge
    # amplifies that by T = 2 (session 32, this code: front 6.8e-10 / 7.7e-10 on 2 / 3 ranks with
    # the stencils in double, 1.1e-9 / 0.9e-9 in single precision; sessions before measured up to
    # 4.1e-6). The bounds are 1000x below the resolution error (3% from l0 = 0.04 to 0.03). The
    # sample times follow the CFL step, and so the fastest particle: they differ by 5.5e-10 /
    # 9.2e-10 relative in double and 1.3e-9 / 1.7e-9 in single precision (a coefficient whose fit
    # sits at a float's rounding boundary moves by one float, 6e-8 of it). Asked to agree to
    # 1e-8, some 1e5 times finer than a step.
    fixed = load_run(str(runs / "fixed")).series
    for name in ("balanced", "balanced3"):
        other = load_run(str(runs / name)).series
        # the shorter run's last row is its end state, off the sampling grid: leave it out
        n = min(len(fixed["t"]), len(other["t"]))
        n -= len(fixed["t"]) != len(other["t"])
        assert np.allclose(fixed["t"][:n], other["t"][:n], rtol=1e-8, atol=0), name
        for col, tol in (("front.x", 1e-5), ("column.h", 1e-5)):
            scale = np.abs(fixed[col]).max()
            assert np.abs(fixed[col][:n] - other[col][:n]).max() < tol * scale, (name, col)
    for name in ("fixed", "balanced", "balanced3"):
        s = summary(runs / name)
        assert s["status"] == "completed" and s["particles"]["fluid_final"] == s["particles"]["fluid"] and s["removed_particles"] == 0


def test_a_restart_repeats_the_same_recuts_bitwise(runs, tmp_path):
    # the first segment stops at step 110 (between two balance checks) with its final
    # checkpoint; the second continues from it
    sets = BASE | {"balance.threshold": 1.03}
    run_case("dam_break", tmp_path / "first", ranks=2, sets=sets, extra=["-cpm_max_steps", "110"])
    restart(tmp_path / "first" / "checkpoint.h5", tmp_path / "second", ranks=2)
    assert summary(tmp_path / "second")["balance"]["rebalances"] == summary(runs / "balanced")["balance"]["rebalances"]
    a, b = by_gid(final_snapshot(runs / "balanced")), by_gid(final_snapshot(tmp_path / "second"))
    for k in ("position", "velocity", "pressure"):
        assert np.array_equal(a[k], b[k]), k
    assert (runs / "balanced" / "timeseries.csv").read_text() == (tmp_path / "second" / "timeseries.csv").read_text()
