"""Checkpoint and restart (issue 4): a continued run equals the uninterrupted one.

Same rank count: bitwise (particles, pressures, every time series column, the overtopping and
removal counters). Another rank count: the slabs are cut anew, so the PPE sums run in another
order and the continuation differs only at solver tolerance. A checkpoint killed mid-write leaves
the previous one readable, and SIGTERM checkpoints and stops the run with status "interrupted".
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from conftest import ENV, EXE, ROOT, run_case

CASES = ROOT / "tests" / "e2e" / "cases"
# 200 packing iterations rather than t2.yaml's 4000: the fill is still packed and its fitted volumes
# go through the checkpoint, at a twentieth of the packing's cost
T2 = {"resolution.l0": 0.02, "output.snapshot_interval": 0, "time.end": 3.0, "numerics.packing.iterations": 200}


def restart(checkpoint: Path, out: Path, ranks: int, extra: list | None = None, check: bool = True) -> subprocess.CompletedProcess:
    cmd = ["mpirun", "-n", str(ranks), "--oversubscribe", str(EXE), "-restart", str(checkpoint), "-out", str(out),
           "-set", "output.monitor_every=0", "-ppe_ksp_error_if_not_converged"] + (extra or [])
    proc = subprocess.run(cmd, env=ENV, capture_output=True, text=True, timeout=1200)
    if check and proc.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} exited {proc.returncode}\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return proc


def final_snapshot(run: Path) -> dict:
    snaps = sorted((run / "snapshots").glob("snap_*.h5"))
    with h5py.File(snaps[-1], "r") as h:
        return {k: h[k][:] for k in h.keys()} | {"step": int(h.attrs["step"])}


def by_gid(s: dict) -> dict:
    order = np.argsort(s["gid"])
    return {k: (v[order] if isinstance(v, np.ndarray) else v) for k, v in s.items()}


def checkpoint_step(path: Path) -> int:
    with h5py.File(path, "r") as h:
        return int(h["state"].attrs["step"])


@pytest.fixture(scope="module")
def t2_runs(tmp_path_factory):
    """T2 at l0 = 0.02: 60 steps straight, and 30 steps then checkpointed (2 ranks)."""
    base = tmp_path_factory.mktemp("t2restart")
    run_case("t2", base / "full", ranks=2, sets=T2, extra=["-cpm_max_steps", "60"])
    run_case("t2", base / "first", ranks=2, sets=T2, extra=["-cpm_max_steps", "30"])
    return base


def test_same_rank_count_is_bitwise(t2_runs):
    restart(t2_runs / "first" / "checkpoint.h5", t2_runs / "cont2", 2, ["-cpm_max_steps", "60"])
    a, c = final_snapshot(t2_runs / "full"), final_snapshot(t2_runs / "cont2")
    assert a["step"] == c["step"] == 60
    for k in ("position", "velocity", "pressure", "gid", "kind", "free_surface", "owner_rank", "density"):
        assert np.array_equal(a[k], c[k]), f"{k} differs after a same-rank-count restart"
    # the time series of the continuation: the rows up to the checkpoint kept, the rest equal
    assert (t2_runs / "full" / "timeseries.csv").read_text() == (t2_runs / "cont2" / "timeseries.csv").read_text()
    sa = json.loads((t2_runs / "full" / "summary.json").read_text())
    sc = json.loads((t2_runs / "cont2" / "summary.json").read_text())
    assert sa["results"] == sc["results"] and sa["collisions"] == sc["collisions"]
    assert sa["negative_pressure"] == sc["negative_pressure"]
    assert sc["provenance"]["segment"] == 1 and sc["provenance"]["restarted_from"].endswith("first/checkpoint.h5")
    assert sc["steps"] == 60 and sc["particles"] == sa["particles"]


def test_a_restart_inside_a_preconditioner_rest_is_bitwise(tmp_path):
    # a sparsified preconditioner made to fail: every failure is followed by 10 steps on the whole
    # matrix (-ppe_pc_drop_rest); the checkpoint at step 25 falls inside such a rest, which the
    # continuation must keep
    bad = ["-ppe_pc_drop_tol", "0.99", "-ppe_ksp_max_it", "16", "-ppe_pc_drop_rest", "10"]
    run_case("t2", tmp_path / "full", ranks=2, sets=T2, extra=bad + ["-cpm_max_steps", "40"])
    run_case("t2", tmp_path / "first", ranks=2, sets=T2, extra=bad + ["-cpm_max_steps", "25"])
    with h5py.File(tmp_path / "first" / "checkpoint.h5", "r") as h:
        assert 0 < int(h["state"].attrs["ppe_rest_left"]) <= 10, "the checkpoint is not inside a rest"
    restart(tmp_path / "first" / "checkpoint.h5", tmp_path / "cont", 2, bad + ["-cpm_max_steps", "40"])
    a, c = final_snapshot(tmp_path / "full"), final_snapshot(tmp_path / "cont")
    for k in ("position", "velocity", "pressure"):
        assert np.array_equal(a[k], c[k]), f"{k} differs after a restart inside a rest"
    sa, sc = (json.loads((tmp_path / n / "summary.json").read_text()) for n in ("full", "cont"))
    assert sa["ppe"]["pmat_fallbacks"] == sc["ppe"]["pmat_fallbacks"] > 0
    assert sa["ppe"]["mean_iterations"] == sc["ppe"]["mean_iterations"]


def test_a_restart_keeps_the_extrapolated_surface_rows(tmp_path):
    # numerics.surface_distance_ratio travels in the checkpoint's resolved case, its fall-back
    # counter in the checkpoint's state: the continuation solves the same rows and keeps counting
    sets = dict(T2, **{"numerics.surface_distance_ratio": 0.5})
    run_case("t2", tmp_path / "full", ranks=2, sets=sets, extra=["-cpm_max_steps", "40"])
    run_case("t2", tmp_path / "first", ranks=2, sets=sets, extra=["-cpm_max_steps", "20"])
    restart(tmp_path / "first" / "checkpoint.h5", tmp_path / "cont", 2, ["-cpm_max_steps", "40"])
    a, c = final_snapshot(tmp_path / "full"), final_snapshot(tmp_path / "cont")
    assert a["step"] == c["step"] == 40
    for k in ("position", "velocity", "pressure", "free_surface"):
        assert np.array_equal(a[k], c[k]), f"{k} differs after a restart with the surface rows"
    # the rows were on after the restart: the paper's surface particles hold exactly 0
    surface = (c["kind"] == 0) & (c["free_surface"] > 0)
    assert surface.any() and np.count_nonzero(c["pressure"][surface] > 0) > 0.5 * surface.sum()
    sa, sc = (json.loads((tmp_path / n / "summary.json").read_text()) for n in ("full", "cont"))
    assert sa["stencil_fallbacks"] == sc["stencil_fallbacks"]
    assert (tmp_path / "full" / "timeseries.csv").read_text() == (tmp_path / "cont" / "timeseries.csv").read_text()


@pytest.mark.parametrize("ranks", [1, 3])
def test_other_rank_count_differs_at_solver_tolerance(t2_runs, ranks):
    out = t2_runs / f"cont{ranks}"
    restart(t2_runs / "first" / "checkpoint.h5", out, ranks, ["-cpm_max_steps", "60"])
    a, c = by_gid(final_snapshot(t2_runs / "full")), by_gid(final_snapshot(out))
    assert np.array_equal(a["gid"], c["gid"]) and np.array_equal(a["kind"], c["kind"])
    assert set(np.unique(c["owner_rank"])) == set(range(ranks))
    # 30 steps of 5e-4 s: velocities change by ~1.5e-2 m/s and positions by ~2e-4 m per step;
    # the continuation agrees to far below that (measured 1e-9 m, 1e-6 m/s, 2e-3 Pa of 3.3 kPa)
    assert np.abs(a["position"] - c["position"]).max() < 1e-6
    assert np.abs(a["velocity"] - c["velocity"]).max() < 1e-4
    assert np.abs(a["pressure"] - c["pressure"]).max() < 1e-4 * np.abs(a["pressure"]).max()
    head = (t2_runs / "full" / "timeseries.csv").read_text().splitlines()[0]
    assert (out / "timeseries.csv").read_text().splitlines()[0] == head
    ta = np.loadtxt(t2_runs / "full" / "timeseries.csv", delimiter=",", skiprows=1)
    tc = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    assert ta.shape == tc.shape
    cols = head.split(",")
    for k, name in enumerate(cols):
        if name in ("ppe_iterations", "imbalance"):
            continue
        scale = max(np.abs(ta[:, k]).max(), 1.0 if name.endswith((".p", ".pdyn")) else 1e-3)
        assert np.abs(ta[:, k] - tc[:, k]).max() <= 1e-5 * scale, name


def test_counters_continue_exactly_through_a_spill(tmp_path):
    """Overtopping crossings and removals, carried across the restart (2 ranks, bitwise)."""
    sets = {"time.end": 1.4}
    run_case(str(CASES / "spill.yaml"), tmp_path / "full", ranks=2, sets=sets)
    run_case(str(CASES / "spill.yaml"), tmp_path / "first", ranks=2, sets=sets, extra=["-cpm_max_steps", "650"])
    s_first = json.loads((tmp_path / "first" / "summary.json").read_text())
    assert s_first["removed_particles"] > 0 and s_first["results"]["weir.volume_final"] > 0, "restart mid-spill"
    restart(tmp_path / "first" / "checkpoint.h5", tmp_path / "cont", 2)
    assert (tmp_path / "full" / "timeseries.csv").read_text() == (tmp_path / "cont" / "timeseries.csv").read_text()
    sa = json.loads((tmp_path / "full" / "summary.json").read_text())
    sc = json.loads((tmp_path / "cont" / "summary.json").read_text())
    assert sa["results"] == sc["results"] and sa["removed_particles"] == sc["removed_particles"] > s_first["removed_particles"]
    # the collision counts (numerics.collision) carry over too, and the spill keeps colliding after the restart
    assert sa["collisions"] == sc["collisions"]
    assert sc["collisions"]["fluid_pairs"] > s_first["collisions"]["fluid_pairs"] > 0
    # so do the negative-pressure counts (the spill's film goes negative before and after)
    assert sa["negative_pressure"] == sc["negative_pressure"]
    assert sc["negative_pressure"]["fluid_particle_steps"] > s_first["negative_pressure"]["fluid_particle_steps"] > 0
    # the continued run's cost is both segments': a report that quoted the last one alone (as the
    # seawall report did for session 15-17's three-segment T2) would understate it
    # (the checkpoint takes the first segment's clock just before its summary does)
    assert sc["wall_time_total_s"] - sc["wall_time_s"] == pytest.approx(s_first["wall_time_s"], rel=0.05, abs=0.5)
    from cpmflume import load_run
    from cpmflume.seawall import headline
    assert headline(load_run(str(tmp_path / "cont")))["wall_time_s"] == sc["wall_time_total_s"]


def test_a_restart_takes_a_changed_output_interval_at_once(tmp_path):
    """-set output.snapshot_interval on a restart starts the new cadence at the restart time, not
    after the schedule the checkpoint carried (here the next snapshot would have been at t = 1)."""
    sets = {"resolution.l0": 0.05, "time.end": 0.2, "output.snapshot_interval": 1.0, "output.timeseries_interval": 0.1}
    run_case("hydrostatic", tmp_path / "first", ranks=1, sets=sets)
    restart(tmp_path / "first" / "checkpoint.h5", tmp_path / "again", 1,
            extra=["-set", "time.end=0.3", "-set", "output.snapshot_interval=0.02", "-set", "output.timeseries_interval=0.01"])
    times = []
    for snap in sorted((tmp_path / "again" / "snapshots").glob("snap_*.h5")):
        with h5py.File(snap, "r") as h:
            times.append(float(h.attrs["time"]))
    # every 0.02 from 0.22 (to within a step of 4 ms), and the final state
    assert len(times) >= 5
    assert times[0] == pytest.approx(0.22, abs=0.0041)
    assert np.all(np.diff(times[:-1]) == pytest.approx(0.02, abs=0.0041))
    t = np.loadtxt(tmp_path / "again" / "timeseries.csv", delimiter=",", skiprows=1)[:, 0]
    after = t[t > 0.2 + 1e-9]
    assert len(after) >= 9 and np.all(np.diff(after) < 0.0141)
    # and a change to every step (interval 0) samples every step from the restart on
    restart(tmp_path / "first" / "checkpoint.h5", tmp_path / "every", 1, extra=["-set", "time.end=0.22", "-set", "output.timeseries_interval=0"])
    rows = np.loadtxt(tmp_path / "every" / "timeseries.csv", delimiter=",", skiprows=1)
    header = (tmp_path / "every" / "timeseries.csv").read_text().splitlines()[0].split(",")
    steps = rows[rows[:, 0] > 0.2 + 1e-9, header.index("step")]
    assert len(steps) >= 4 and np.all(np.diff(steps) == 1)


def test_kill_while_writing_keeps_the_previous_checkpoint(t2_runs, tmp_path):
    # checkpoints every 10 steps; the process is killed inside the second write
    out = tmp_path / "killed"
    proc = run_case("t2", out, ranks=2, sets=T2 | {"output.checkpoint_interval": 0.005, "time.dt": 5e-4},
                    extra=["-cpm_max_steps", "60", "-cpm_test_kill_in_checkpoint", "2"], check=False)
    assert proc.returncode != 0
    assert (out / "checkpoint.h5.tmp").exists(), "the kill should hit the write"
    assert checkpoint_step(out / "checkpoint.h5") == 10
    # the surviving checkpoint continues to the same state as the uninterrupted run
    restart(out / "checkpoint.h5", tmp_path / "resumed", 2, ["-cpm_max_steps", "60"])
    a, c = final_snapshot(t2_runs / "full"), final_snapshot(tmp_path / "resumed")
    assert np.array_equal(a["position"], c["position"]) and np.array_equal(a["pressure"], c["pressure"])


def test_sigterm_checkpoints_and_stops(tmp_path):
    out = tmp_path / "term"
    cmd = ["mpirun", "-n", "2", "--oversubscribe", str(EXE), "-case", str(ROOT / "cases" / "t2.yaml"), "-out", str(out),
           "-set", "resolution.l0=0.02", "-set", "output.snapshot_interval=0", "-set", "output.monitor_every=0",
           "-set", "output.timeseries_interval=0", "-set", "numerics.packing.iterations=200"]
    proc = subprocess.Popen(cmd, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    csv = out / "timeseries.csv"
    deadline = time.time() + 120
    while time.time() < deadline and (not csv.exists() or len(csv.read_text().splitlines()) < 30):
        time.sleep(0.2)
    proc.send_signal(signal.SIGTERM)
    log, _ = proc.communicate(timeout=120)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted", log
    assert "checkpoint written at step" in log
    step = checkpoint_step(out / "checkpoint.h5")
    assert step == summary["steps"] >= 29
    # the interrupted run continues in place to a short end
    restart(out / "checkpoint.h5", out, 2, ["-cpm_max_steps", str(step + 10)])
    s2 = json.loads((out / "summary.json").read_text())
    assert s2["status"] == "completed" and s2["steps"] == step + 10
    rows = np.loadtxt(csv, delimiter=",", skiprows=1)
    col = csv.read_text().splitlines()[0].split(",").index("step")
    assert np.array_equal(rows[:, col], np.arange(0, step + 11)), "one row per step, none lost or repeated"


def test_restart_rejects_a_file_that_is_not_a_checkpoint(tmp_path):
    bad = tmp_path / "not_a_checkpoint.h5"
    with h5py.File(bad, "w") as h:
        h["x"] = np.zeros(3)
    proc = restart(bad, tmp_path / "o", 1, check=False)
    assert proc.returncode != 0
    assert "not a cpm-petsc checkpoint" in proc.stderr + proc.stdout
    missing = restart(tmp_path / "missing.h5", tmp_path / "o2", 1, check=False)
    assert missing.returncode != 0 and "missing.h5" in missing.stderr + missing.stdout


def test_a_signal_during_setup_stops_at_once(tmp_path):
    """Before the time loop there is nothing to checkpoint: SIGTERM ends the process right away
    (generating a large case took minutes and ignored it)."""
    proc = subprocess.Popen([str(EXE), "-case", str(ROOT / "cases" / "t2.yaml"), "-out", str(tmp_path / "o"), "-set", "resolution.l0=0.0015"],
                            env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(1.0)
    t0 = time.time()
    proc.send_signal(signal.SIGTERM)
    rc = proc.wait(timeout=30)
    assert rc == -signal.SIGTERM and time.time() - t0 < 5
    assert not (tmp_path / "o" / "checkpoint.h5").exists()
