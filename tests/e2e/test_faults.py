"""Reliability (issue 7): numerical faults stop every rank with the cause and keep restartable
states; a run killed at any moment leaves only complete files and continues from its last
checkpoint to the same end state."""
from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import numpy as np
import pytest

from conftest import ENV, EXE, ROOT, run_case
from cpmflume.sweep import signal_session

CASES = ROOT / "tests" / "e2e" / "cases"
SPILL = {"time.end": float(os.environ.get("CPM_KILL_END", "0.45")), "output.snapshot_interval": 0.05, "output.checkpoint_interval": 0.05, "output.timeseries_interval": 0}


def restart(checkpoint: Path, out: Path, ranks: int, extra=None) -> subprocess.CompletedProcess:
    cmd = ["mpirun", "-n", str(ranks), "--oversubscribe", str(EXE), "-restart", str(checkpoint), "-out", str(out),
           "-set", "output.monitor_every=0"] + (extra or [])
    return subprocess.run(cmd, env=ENV, capture_output=True, text=True, timeout=600)


def final(run: Path) -> dict:
    f = sorted((run / "snapshots").glob("snap_*.h5"))[-1]
    with h5py.File(f, "r") as h:
        return {k: h[k][:] for k in ("position", "velocity", "pressure", "gid")} | {"step": int(h.attrs["step"])}


def ckpt_step(path: Path) -> int:
    with h5py.File(path, "r") as h:
        return int(h["state"].attrs["step"])


@pytest.fixture(scope="module")
def spill_reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("faults") / "reference"
    run_case(str(CASES / "spill.yaml"), out, ranks=2, sets=SPILL)
    return out


def test_nan_stops_every_rank_and_keeps_restartable_states(spill_reference, tmp_path):
    out = tmp_path / "nan"
    proc = run_case(str(CASES / "spill.yaml"), out, ranks=2, sets=SPILL, extra=["-cpm_test_nan_at_step", "205"], check=False)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed" and s["steps"] == 205
    # the step, the time, the particle and its position
    for part in ("non-finite pressure at particle", "at step 205", "t = ", "x = ", "y = "):
        assert part in s["failure"], s["failure"]
    assert final(out)["step"] == 205, "the crash snapshot is written"
    # the last periodic checkpoint is kept, and the failed step's start is saved beside it
    assert ckpt_step(out / "checkpoint.h5") < 205
    assert ckpt_step(out / "checkpoint_before_failure.h5") == 205
    # both continue (without the fault) to the reference's end state, bitwise (same rank count)
    for ck in ("checkpoint.h5", "checkpoint_before_failure.h5"):
        cont = tmp_path / ("from_" + ck.split(".")[0])
        p = restart(out / ck, cont, 2)
        assert p.returncode == 0, p.stdout + p.stderr
        a, b = final(spill_reference), final(cont)
        assert a["step"] == b["step"]
        for k in ("position", "velocity", "pressure", "gid"):
            assert np.array_equal(a[k], b[k]), (ck, k)


def test_a_particle_through_a_wall_stops_the_run(tmp_path):
    out = tmp_path / "leak"
    sets = {"resolution.l0": 0.05, "time.end": 1.0, "time.mode": "fixed", "time.dt": 0.02, "numerics.on_penetration": "stop"}
    proc = run_case("dam_break", out, ranks=2, sets=sets, check=False)
    assert proc.returncode == 2
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed" and "went through a wall at step" in s["failure"]
    assert "particle " in s["failure"] and "from (" in s["failure"] and ") to (" in s["failure"]
    assert (out / "checkpoint_before_failure.h5").exists()


def check_outputs_complete(out: Path) -> list:
    """Every file under out is complete and readable, or a leftover .tmp; returns the problems."""
    problems = []
    for f in sorted(out.rglob("*")):
        if f.is_dir() or f.suffix == ".tmp":
            continue
        try:
            if f.suffix == ".h5":
                with h5py.File(f, "r") as h:
                    if f.name.startswith("snap_"):
                        n = int(h.attrs["n_global"])
                        assert h["position"].shape == (n, 2) and h["pressure"].shape == (n,)
                        h["pressure"][:]
                    elif f.name.startswith("checkpoint"):
                        assert h.attrs["format"] == "cpm-petsc checkpoint 1"
                        h["particles/x"][:]
                    else:
                        assert h.attrs["format"] == "cpm-petsc run 1"
            elif f.suffix == ".json":
                json.loads(f.read_text())
            elif f.suffix == ".xmf":
                root = ET.parse(f).getroot()
                for item in root.iter("DataItem"):
                    assert (out / item.text.split(":")[0]).exists(), item.text
            elif f.suffix == ".csv":
                lines = f.read_text().splitlines()
                assert all(len(l.split(",")) == len(lines[0].split(",")) for l in lines), "a partial row"
        except Exception as e:  # noqa: BLE001 - any failure to read is the finding
            problems.append("%s: %r" % (f.relative_to(out), e))
    return problems


def kill_session(sid: int) -> None:
    """SIGKILL every process of a session: mpirun puts each rank in its own process group, so
    killing mpirun's group alone would leave the ranks running as orphans."""
    signal_session(sid, signal.SIGKILL)


def last_step_written(csv_path: Path) -> int:
    """The step of the last complete row of a running run's time series (-1 before the first)."""
    try:
        with open(csv_path, "rb") as f:
            header = f.readline().decode().strip().split(",")
            f.seek(0, os.SEEK_END)
            f.seek(max(0, f.tell() - 4096))
            lines = f.read().decode(errors="replace").split("\n")[:-1]  # the last piece may be partial
    except (FileNotFoundError, ValueError):
        return -1
    if "step" not in header:
        return -1
    col = header.index("step")
    for line in reversed(lines):
        fields = line.split(",")
        if len(fields) == len(header) and fields[col].isdigit():
            return int(fields[col])
    return -1


def kill_at_step(proc: subprocess.Popen, csv_path: Path, target: int, rng: random.Random, timeout: float = 300.0) -> None:
    """Wait until the run has written step `target` (or has ended), then a random fraction of a
    step's time more, so that the kill lands anywhere in a step, its writes included. Progress, not
    wall time, places the kill: a reference timed on a busier machine once sent every kill after
    the run had ended."""
    t0 = time.monotonic()
    while proc.poll() is None and last_step_written(csv_path) < target and time.monotonic() - t0 < timeout:
        time.sleep(0.01)
    time.sleep(rng.uniform(0.0, 0.05))


def kill_and_resume(reference: Path, work: Path, seed: int, kills: int) -> list:
    """Kill a spill run at random moments (SIGKILL to mpirun and the ranks), check the files after
    each kill, continue from the last checkpoint; at the end compare with the reference."""
    rng = random.Random(seed)
    out = work / "killed"
    report = []
    steps = json.loads((reference / "summary.json").read_text())["steps"]
    for k in range(kills):
        ck = out / "checkpoint.h5"
        if ck.exists():
            cmd = ["mpirun", "-n", "2", "--oversubscribe", str(EXE), "-restart", str(ck), "-out", str(out)]
        else:
            cmd = ["mpirun", "-n", "2", "--oversubscribe", str(EXE), "-case", str(CASES / "spill.yaml"), "-out", str(out)] + \
                  sum((["-set", "%s=%s" % kv] for kv in SPILL.items()), [])
        log = open(work / ("attempt_%02d.log" % k), "w")
        proc = subprocess.Popen(cmd + ["-set", "output.monitor_every=0"], env=ENV, stdout=log, stderr=subprocess.STDOUT,
                                start_new_session=True)
        # the kills are spread over the run, one in each k-th part of its steps; a target of step
        # 0 kills during the start (mpirun, the set-up and the first writes)
        kill_at_step(proc, out / "timeseries.csv", rng.randint(k * steps // kills, (k + 1) * steps // kills - 1), rng)
        alive = proc.poll() is None
        kill_session(proc.pid)
        proc.wait()
        problems = check_outputs_complete(out) if out.exists() else []
        log.close()
        ended = "(the run had ended before the kill, exit %s: %s)" % (proc.returncode, (work / ("attempt_%02d.log" % k)).read_text()[-300:].strip())
        report.append((k, ckpt_step(ck) if ck.exists() else None, problems + ([] if alive else [ended])))
        if not alive:
            break
    ck = out / "checkpoint.h5"
    p = restart(ck, out, 2) if ck.exists() else run_case(str(CASES / "spill.yaml"), out, ranks=2, sets=SPILL, check=False)
    assert p.returncode == 0, p.stdout + p.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "completed"
    a, b = final(reference), final(out)
    same = a["step"] == b["step"] and all(np.array_equal(a[k], b[k]) for k in ("position", "velocity", "pressure", "gid"))
    assert (out / "timeseries.csv").read_text() == (reference / "timeseries.csv").read_text()
    report.append(("final", s["steps"], [] if same else ["end state differs from the uninterrupted run"]))
    return report


def test_killed_at_random_moments_nothing_is_corrupt_and_the_run_completes(spill_reference, tmp_path):
    # 4 kills in the suite; tools/reliability/kill_test.sh runs 20 (docs/reliability.md)
    kills = int(os.environ.get("CPM_KILLS", "4"))
    report = kill_and_resume(spill_reference, tmp_path, seed=int(os.environ.get("CPM_KILL_SEED", "7")), kills=kills)
    for k, step, problems in report:
        print("kill %s: last checkpoint at step %s, %s" % (k, step, "; ".join(problems) if problems else "every file complete"))
    bad = [r for r in report if [p for p in r[2] if not p.startswith("(the run had ended")]]
    assert not bad, bad
    hits = sum(1 for r in report[:-1] if not r[2])
    assert hits >= max(1, (kills * 3) // 4), "too few kills hit a running run: %s" % report


def test_stencils_beyond_the_fallbacks_stop_the_run(tmp_path):
    # rcond_min = 0.5 rejects the 2nd-order fit of about half the interior particles
    sets = {"time.end": 0.02, "numerics.rcond_min": 0.5}
    proc = run_case("hydrostatic", tmp_path / "bad", ranks=2, sets=sets, check=False)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    s = json.loads((tmp_path / "bad" / "summary.json").read_text())
    assert s["status"] == "failed" and s["steps"] == 0
    for part in ("have no usable 2nd-order stencil", "at step 0", "the first is particle ", "active neighbours", "numerics.rcond_min = 0.5"):
        assert part in s["failure"], s["failure"]
    assert (tmp_path / "bad" / "checkpoint_before_failure.h5").exists()
    # the limit is the user's: allowing every row to fall back runs on, and counts them
    proc = run_case("hydrostatic", tmp_path / "allowed", ranks=2, sets=sets | {"numerics.stencil_fallback_limit": 1}, check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    s = json.loads((tmp_path / "allowed" / "summary.json").read_text())
    assert s["status"] == "completed" and s["stencil_fallbacks"]["interior_to_surface"] > 100 * s["steps"]


def test_a_particle_outside_the_domain_stops_the_run_when_asked(tmp_path):
    out = tmp_path / "escape"
    proc = run_case(str(CASES / "spill.yaml"), out, ranks=2, sets={"numerics.on_escape": "stop"}, check=False)
    assert proc.returncode == 2
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed" and "left the domain at step" in s["failure"] and "outside [[" in s["failure"]
    assert s["removed_particles"] == 0, "nothing is removed silently when escapes are faults"


def test_out_of_disk_stops_cleanly_and_keeps_the_earlier_outputs(tmp_path):
    """A 3 MB file system fills up with snapshots: a clear error on every rank, no hang, exit 2,
    and every file written before it complete."""
    mnt = tmp_path / "small_fs"
    mnt.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=3M", "tmpfs", str(mnt)], capture_output=True).returncode != 0:
        pytest.skip("cannot mount a small tmpfs here (needs root): the out-of-disk test did NOT run")
    try:
        out = mnt / "run"
        proc = run_case("hydrostatic", out, ranks=2, sets={"time.end": 2.0, "output.snapshot_interval": 0.01}, check=False)
        assert proc.returncode == 2, proc.stdout[-2000:] + proc.stderr[-2000:]
        s = json.loads((out / "summary.json").read_text())
        assert s["status"] == "failed" and "not enough disk space" in s["failure"] and "previous outputs are intact" in s["failure"]
        assert len(list((out / "snapshots").glob("snap_*.h5"))) > 3
        assert not check_outputs_complete(out)
    finally:
        subprocess.run(["umount", str(mnt)], capture_output=True)


def test_a_second_run_into_a_busy_directory_is_refused(tmp_path):
    out = tmp_path / "busy"
    first = subprocess.Popen(["mpirun", "-n", "2", "--oversubscribe", str(EXE), "-case", str(ROOT / "cases" / "hydrostatic.yaml"), "-out", str(out),
                              "-set", "time.end=30", "-set", "output.monitor_every=0"], env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                             start_new_session=True)
    try:
        deadline = time.time() + 60
        while time.time() < deadline and not (out / "timeseries.csv").exists():
            time.sleep(0.1)
        second = run_case("hydrostatic", out, ranks=1, sets={"time.end": 0.1}, check=False)
        assert second.returncode == 1 and "is in use by another run (pid" in second.stderr, second.stderr
        assert first.poll() is None, "the first run goes on"
    finally:
        kill_session(first.pid)
        first.wait()
    # once it is gone (however it ended), the directory is free again
    again = run_case("hydrostatic", out, ranks=1, sets={"time.end": 0.02})
    assert again.returncode == 0
