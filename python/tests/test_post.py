"""Tests of cpmflume post-processing (run loading, plots, CLI, oracles) on synthetic run directories."""
from __future__ import annotations

import csv
import json
import os
import re
import stat
import subprocess
import sys
from typing import Dict, List, Optional

import h5py
import numpy as np
import pytest
import yaml

from cpmflume import cli, plots, validation
from cpmflume.run import load_run

RHO, G = 1000.0, 9.81
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


# ----------------------------------------------------------------------------------------------
# synthetic run directories


def tank_snapshot(h: float = 0.5, l0: float = 0.05, time: float = 0.0, step: int = 0,
                  ranks: int = 2) -> Dict[str, np.ndarray]:
    """Fluid at rest in a 1 m tank, depth h, with exact hydrostatic pressure on fluid and walls."""
    xs = np.arange(l0 / 2, 1.0, l0)
    ys = np.arange(l0 / 2, h + 1e-9, l0)
    ys = ys + (h - ys[-1])  # top row exactly at y = h
    fx, fy = np.meshgrid(xs, ys)
    fluid = np.column_stack([fx.ravel(), fy.ravel()])
    wy = np.arange(0.0, h + 0.3, l0)
    wall = np.concatenate([np.column_stack([np.zeros_like(wy[::-1]), wy[::-1]]),
                           np.column_stack([np.arange(l0, 1.0, l0), np.zeros(len(np.arange(l0, 1.0, l0)))]),
                           np.column_stack([np.ones_like(wy), wy])])
    dummy = np.concatenate([wall[wall[:, 1] < 1e-9] - [0, l0], wall[wall[:, 0] < 1e-9] - [l0, 0]])
    pos = np.concatenate([fluid, wall, dummy])
    kind = np.concatenate([np.zeros(len(fluid)), np.ones(len(wall)), np.full(len(dummy), 2)]).astype(np.int32)
    fs = np.zeros(len(pos), dtype=np.int32)
    fs[: len(fluid)] = np.isclose(fluid[:, 1], h)
    fs[len(fluid): len(fluid) + len(wall)] = wall[:, 1] > h  # dry walls
    p = RHO * G * (h - pos[:, 1])
    p[(kind == 1) & (fs == 1)] = 0.0
    p[kind == 2] = 0.0
    return {
        "position": pos, "velocity": np.zeros_like(pos), "pressure": p, "kind": kind,
        "gid": np.arange(len(pos), dtype=np.int64), "free_surface": fs,
        "owner_rank": (pos[:, 0] > 0.5).astype(np.int32) % ranks,
        "density": np.full(len(pos), RHO) * (1.0 - 0.05 * fs),
        "time": time, "step": step,
    }


def write_snapshot(path: str, snap: Dict) -> None:
    with h5py.File(path, "w") as f:
        for k in ("position", "velocity", "pressure", "kind", "gid", "free_surface", "owner_rank", "density"):
            f.create_dataset(k, data=snap[k])
        f.attrs["time"] = snap["time"]
        f.attrs["step"] = snap["step"]
        f.attrs["n_global"] = len(snap["position"])


def make_run(root, name: str, series: Dict[str, np.ndarray], snapshots: Optional[List[Dict]] = None,
             case: str = "synthetic", results: Optional[Dict[str, float]] = None, **summary) -> str:
    """Write summary.json, timeseries.csv, resolved_case.yaml and snapshots; return the directory."""
    d = os.path.join(str(root), name)
    os.makedirs(os.path.join(d, "snapshots"), exist_ok=True)
    cols = ["t", "step", "dt", "ppe_iterations"] + [c for c in series if c not in ("t", "step", "dt", "ppe_iterations")]
    t = np.asarray(series["t"], dtype=float)
    full = {"step": np.arange(len(t)), "dt": np.r_[np.diff(t), np.diff(t)[-1:]] if len(t) > 1 else np.zeros(len(t)),
            "ppe_iterations": np.full(len(t), 3)}
    full.update(series)
    with open(os.path.join(d, "timeseries.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for k in range(len(t)):
            w.writerow([repr(float(full[c][k])) for c in cols])
    if results is None:
        results = {}
        for c in cols[4:]:
            v = np.asarray(full[c], dtype=float)
            results.update({c + "_max": float(v.max()), c + "_min": float(v.min()), c + "_final": float(v[-1])})
    s = {
        "case": case, "case_file": "cases/%s.yaml" % case, "version": "0.1.0", "git_sha": "unknown", "ranks": 2,
        "particles": {"fluid": 200, "wall": 50, "dummy": 40, "fluid_final": 200}, "l0": 0.05,
        "steps": int(len(t)), "t_end": float(t[-1]), "wall_time_s": 1.5, "particle_steps_per_s": 1.0e5,
        "particle_steps_per_s_per_core": 5.0e4, "memory_bytes_per_particle": 3000.0,
        "ppe": {"mean_iterations": 2.5, "max_iterations": 5, "solve_time_s": 0.1, "mean_rows": 210.0},
        "phases_s": {"neighbors": 0.2, "ppe_ksp_solve": 0.1}, "removed_particles": 0, "penetrations": 0,
        "cfl_breaches": 0, "stencil_fallbacks": {"first_order": 0, "none": 0}, "status": "completed",
        "results": results,
    }
    s.update(summary)
    with open(os.path.join(d, "summary.json"), "w") as f:
        json.dump(s, f, indent=2)
    with open(os.path.join(d, "resolved_case.yaml"), "w") as f:
        f.write("# Resolved case (synthetic)\n")
        yaml.safe_dump({"case": {"name": case}, "fluid": {"density": RHO, "viscosity": 1e-6, "gravity": [0, -G]},
                        "resolution": {"l0": 0.05},
                        "geometry": {"walls": [{"name": "tank", "points": [[0, 0.8], [0, 0], [1, 0], [1, 0.8]]}]}}, f)
    for snap in snapshots or []:
        write_snapshot(os.path.join(d, "snapshots", "snap_%06d.h5" % snap["step"]), snap)
    return d


def basic_series(n: int = 101, t_end: float = 1.0, scale: float = 1.0) -> Dict[str, np.ndarray]:
    t = np.linspace(0.0, t_end, n)
    return {"t": t, "front.x": scale * (1.0 + 0.5 * t ** 2), "column.h": scale * (2.0 - 0.3 * t),
            "pwall.p": scale * 1000 * np.sin(3 * t) ** 2, "energy.ke": scale * 0.1 * t}


@pytest.fixture
def run_dir(tmp_path) -> str:
    return make_run(tmp_path, "run_a", basic_series(),
                    snapshots=[tank_snapshot(time=0.0, step=0), tank_snapshot(time=1.0, step=100)])


def is_png(path: str) -> bool:
    with open(path, "rb") as f:
        head = f.read(8)
    return head == PNG_MAGIC and os.path.getsize(path) > 2000


# ----------------------------------------------------------------------------------------------
# data layer


def test_load_run_round_trip(run_dir):
    run = load_run(run_dir)
    with open(os.path.join(run_dir, "summary.json")) as f:
        assert run.summary == json.load(f)
    ref = basic_series()
    assert list(run.series)[:4] == ["t", "step", "dt", "ppe_iterations"]
    for k, v in ref.items():
        np.testing.assert_array_equal(run.series[k], v)  # repr() round-trips doubles exactly
    assert run.case["fluid"]["density"] == RHO
    assert run.case["geometry"]["walls"][0]["points"][1] == [0, 0]
    files = run.snapshot_files()
    assert [os.path.basename(f) for f in files] == ["snap_000000.h5", "snap_000100.h5"]
    snap, exp = run.snapshot(-1), tank_snapshot(time=1.0, step=100)
    assert (snap.time, snap.step) == (1.0, 100)
    for k in ("position", "velocity", "pressure", "kind", "gid", "free_surface", "owner_rank"):
        np.testing.assert_array_equal(getattr(snap, k), exp[k])
    assert snap.fluid.sum() == np.sum(exp["kind"] == 0)


# ----------------------------------------------------------------------------------------------
# plots


def test_plot_series_png(run_dir, tmp_path):
    b = make_run(tmp_path, "run_b", basic_series(scale=1.1))
    runs = [load_run(run_dir), load_run(b)]
    out = plots.plot_series(runs, ["front.x", "energy.ke", "pwall.p"], str(tmp_path / "s.png"), labels=["A", "B"])
    assert out == str(tmp_path / "s.png") and is_png(out)
    with pytest.raises(ValueError, match="nope.x"):
        plots.plot_series(runs, ["nope.x"], str(tmp_path / "bad.png"))
    assert not (tmp_path / "bad.png").exists()


def test_plot_dam_break_png(tmp_path):
    out = plots.plot_dam_break([load_run(mm_dam_break_run(tmp_path, a=0.5))], 0.5, str(tmp_path / "d.png"))
    assert is_png(out)


@pytest.mark.parametrize("field", sorted(plots.SNAPSHOT_FIELDS))
def test_plot_snapshot_png(run_dir, tmp_path, field):
    snap = load_run(run_dir).snapshot(0)
    out = plots.plot_snapshot(snap, str(tmp_path / ("snap_%s.png" % field)), field=field, xlim=(-0.1, 1.1))
    assert is_png(out)


def test_plot_snapshot_bad_field(run_dir, tmp_path):
    with pytest.raises(ValueError, match="unknown field"):
        plots.plot_snapshot(load_run(run_dir).snapshot(0), str(tmp_path / "x.png"), field="vorticity")


def test_plot_hydrostatic_png(run_dir, tmp_path):
    assert is_png(plots.plot_hydrostatic(load_run(run_dir).snapshot(-1), str(tmp_path / "h.png")))


def test_render_movie_without_ffmpeg(run_dir, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(plots.shutil, "which", lambda name: None)
    assert plots.render_movie(load_run(run_dir), str(tmp_path / "m.mp4")) is None
    assert "ffmpeg not found" in capsys.readouterr().err
    assert not (tmp_path / "m.mp4").exists()
    # with frames_dir the frames are still rendered
    frames = tmp_path / "frames"
    assert plots.render_movie(load_run(run_dir), str(tmp_path / "m.mp4"), frames_dir=str(frames)) is None
    assert sorted(os.listdir(frames)) == ["frame_00000.png", "frame_00001.png"]
    assert all(is_png(str(frames / f)) for f in os.listdir(frames))


def test_render_movie_with_fake_ffmpeg(run_dir, tmp_path, monkeypatch):
    bindir = tmp_path / "bin"
    bindir.mkdir()
    fake = bindir / "ffmpeg"
    # records its arguments, checks the frames exist, writes the last argument (the movie)
    fake.write_text('#!/bin/sh\necho "$@" > "%s"\nfor a; do last="$a"; done\n'
                    'ls "$(dirname "$0")/../frames/frame_00001.png" >/dev/null || exit 3\n'
                    'echo movie > "$last"\n' % (tmp_path / "args.txt"))
    fake.chmod(fake.stat().st_mode | stat.S_IEXEC)
    monkeypatch.setenv("PATH", str(bindir) + os.pathsep + os.environ.get("PATH", ""))
    out = plots.render_movie(load_run(run_dir), str(tmp_path / "m.mp4"), fps=7, frames_dir=str(tmp_path / "frames"))
    assert out == str(tmp_path / "m.mp4") and os.path.getsize(out) > 0
    args = (tmp_path / "args.txt").read_text()
    assert "-framerate 7" in args and "frame_%05d.png" in args


# ----------------------------------------------------------------------------------------------
# compare


def test_compare_identical_pass(run_dir, tmp_path, capsys):
    b = make_run(tmp_path, "run_copy", basic_series())
    assert cli.main(["compare", run_dir, b]) == 0
    out = capsys.readouterr().out
    assert out.strip().splitlines()[-1] == "compare: PASS"
    assert "front.x" in out and "energy.ke" in out


def test_compare_perturbed_fail(run_dir, tmp_path, capsys):
    s = basic_series()
    s["pwall.p"] = s["pwall.p"] * 1.01
    b = make_run(tmp_path, "run_pert", s)
    assert cli.main(["compare", run_dir, b, "--rtol", "1e-3"]) == 1
    out = capsys.readouterr().out
    assert out.strip().splitlines()[-1] == "compare: FAIL"
    assert re.search(r"pwall\.p\s+\S+\s+1\.000e-02\s+FAIL", out)
    assert re.search(r"front\.x\s+0\.000e\+00\s+0\.000e\+00\s+ok", out)
    # the same perturbation passes with a looser tolerance, or when the column is not compared
    assert cli.main(["compare", run_dir, b, "--rtol", "0.02"]) == 0
    assert cli.main(["compare", run_dir, b, "--columns", "front.x,column.h"]) == 0


def test_compare_interpolates_and_checks_time_range(tmp_path):
    a = make_run(tmp_path, "coarse", basic_series(n=51))
    b = make_run(tmp_path, "fine", basic_series(n=1001))
    ok, rows, _ = cli.compare_series(load_run(a), load_run(b), rtol=1e-4)
    assert ok and max(r["rel_l2"] for r in rows) < 1e-5
    # tiny perturbation below rtol passes; the relative L2 is the one of the perturbation
    s = basic_series(n=1001)
    s["energy.ke"] = s["energy.ke"] * (1 + 2e-4)
    ok, rows, _ = cli.compare_series(load_run(a), load_run(make_run(tmp_path, "fine2", s)), rtol=1e-3)
    assert ok
    assert {r["column"]: r["rel_l2"] for r in rows}["energy.ke"] == pytest.approx(2e-4, rel=1e-6)
    short = make_run(tmp_path, "short", basic_series(n=51, t_end=0.8))
    assert cli.main(["compare", a, short]) == 1
    assert cli.main(["compare", a, a, "--columns", "front.x,missing.q"]) == 1


def test_compare_nan_fails(run_dir, tmp_path):
    s = basic_series()
    s["front.x"][50] = np.nan
    assert cli.main(["compare", run_dir, make_run(tmp_path, "nan", s)]) == 1


# ----------------------------------------------------------------------------------------------
# oracles through the CLI


def test_hydrostatic_exact_and_perturbed(tmp_path, capsys):
    exact = tank_snapshot()
    d = make_run(tmp_path, "hydro", basic_series(), snapshots=[exact])
    snap = load_run(d).snapshot(-1)
    err = validation.hydrostatic_error(snap)
    assert err["surface_level"] == pytest.approx(0.5, abs=1e-14)
    assert err["error_interior"] < 1e-12 and err["error_with_walls"] < 1e-12
    assert err["interior_flagged_surface"] == 0

    # perturbed: +2% on interior fluid, +50 Pa on wet walls
    pert = tank_snapshot(step=1)
    ref = RHO * G * (0.5 - pert["position"][:, 1])
    inner = (pert["kind"] == 0) & (pert["free_surface"] == 0)
    wet = (pert["kind"] == 1) & (pert["free_surface"] == 0)
    pert["pressure"][inner] *= 1.02
    pert["pressure"][wet] += 50.0
    d2 = make_run(tmp_path, "hydro_pert", basic_series(), snapshots=[exact, pert])
    err = validation.hydrostatic_error(load_run(d2).snapshot(-1))
    assert err["error_interior"] == pytest.approx(0.02, rel=1e-9)
    m = inner | wet
    expect = np.sqrt(np.sum((pert["pressure"][m] - ref[m]) ** 2) / np.sum(ref[m] ** 2))
    assert err["error_with_walls"] == pytest.approx(expect, rel=1e-9)
    assert abs(err["error_with_walls"] - err["error_interior"]) > 1e-3  # the walls do count

    png = str(tmp_path / "hydro.png")
    assert cli.main(["hydrostatic", d2, "--out", png]) == 0
    out = capsys.readouterr().out
    assert re.search(r"error_interior\s+0\.02\b", out)
    assert is_png(png)
    assert cli.main(["hydrostatic", d2, "--index", "0"]) == 0
    assert re.search(r"error_interior\s+0\n", capsys.readouterr().out)


def _parse(key: str, text: str) -> float:
    m = re.search(r"%s\s+([-+0-9.eE]+|nan)" % re.escape(key), text)
    assert m, "no %r in output:\n%s" % (key, text)
    return float(m.group(1))


def test_sloshing_recovers_period(tmp_path, capsys):
    L, depth = 1.0, 0.5
    T = validation.sloshing_theory(L, depth)
    t = np.arange(0.0, 6 * T, 0.01)
    delta = 0.05  # amplitude decay rate [1/s]
    eta = 0.02 * np.exp(-delta * t) * np.cos(2 * np.pi * t / T)
    d = make_run(tmp_path, "slosh", {"t": t, "left.h": depth + eta, "right.h": depth - eta})
    assert cli.main(["sloshing", d, "--probe", "left.h", "--level", "0.5", "--length", "1", "--depth", "0.5"]) == 0
    out = capsys.readouterr().out
    measured, theory = _parse("period measured", out), _parse("period theory", out)
    assert theory == pytest.approx(T, rel=1e-8)
    assert abs(measured - T) / T < 0.005
    assert abs(_parse("relative error", out)) < 0.5  # percent
    assert _parse("decay per period", out) == pytest.approx(1 - np.exp(-delta * T), abs=0.01)

    # a series with a 5% longer period is reported as such
    t2 = np.arange(0.0, 6 * T, 0.01)
    d2 = make_run(tmp_path, "slosh_slow", {"t": t2, "left.h": depth + 0.02 * np.cos(2 * np.pi * t2 / (1.05 * T))})
    assert cli.main(["sloshing", d2, "--length", "1", "--depth", "0.5"]) == 0
    assert _parse("relative error", capsys.readouterr().out) == pytest.approx(5.0, abs=0.3)

    # no oscillation: no period, exit 1
    d3 = make_run(tmp_path, "still", {"t": t2, "left.h": np.full(len(t2), 0.51)})
    assert cli.main(["sloshing", d3, "--length", "1", "--depth", "0.5"]) == 1


def mm_dam_break_run(root, a: float, front_scale: float = 1.0, name: str = "mm") -> str:
    """Front and column height that follow the Martin & Moyce data (their knots are sample times)."""
    t_front = validation.MM_FRONT_T / np.sqrt(2 * G / a)
    t_col = validation.MM_COLUMN_TAU / np.sqrt(G / a)
    t = np.unique(np.concatenate([np.linspace(0, t_front[-1], 200), t_front, t_col[t_col <= t_front[-1]]]))
    front = a * np.interp(t * np.sqrt(2 * G / a), validation.MM_FRONT_T, validation.MM_FRONT_Z) * front_scale
    col = 2 * a * np.interp(t * np.sqrt(G / a), validation.MM_COLUMN_TAU, validation.MM_COLUMN_H)
    return make_run(root, name, {"t": t, "front.x": front, "column.h": col}, case="dam_break")


def test_dam_break_lead_zero_on_mm_data(tmp_path, capsys):
    a = 0.5715  # 2.25 in
    d = mm_dam_break_run(tmp_path, a)
    lead = validation.dam_break_front(load_run(d), a)
    assert sorted(lead) == ["lead_T1.0", "lead_T1.5", "lead_T2.0", "lead_T2.5"]
    assert max(abs(v) for v in lead.values()) < 1e-9
    col = validation.column_height(load_run(d), a)
    assert col and max(abs(v) for v in col.values()) < 1e-9

    fast = mm_dam_break_run(tmp_path, a, front_scale=1.1, name="fast")
    for v in validation.dam_break_front(load_run(fast), a).values():
        assert v == pytest.approx(0.1, rel=1e-9)

    png = str(tmp_path / "db.png")
    assert cli.main(["dambreak", d, fast, "--a", str(a), "--out", png]) == 0
    out = capsys.readouterr().out
    front_table = out.split("column height error")[0]
    rows = {li.split()[0]: li.split()[1:] for li in front_table.splitlines() if li.startswith(("mm ", "fast "))}
    assert all(x in ("+0.00%", "-0.00%") for x in rows["mm"]) and len(rows["mm"]) == 4
    assert rows["fast"] == ["+10.00%"] * 4
    col_table = out.split("column height error")[1]
    assert re.search(r"^mm\s+[-+]0\.00%\s+[-+]0\.00%\s+[-+]0\.00%$", col_table, re.M)
    assert is_png(png)


# ----------------------------------------------------------------------------------------------
# the rest of the CLI


def test_summary_table(run_dir, tmp_path, capsys):
    failed = make_run(tmp_path, "run_failed", basic_series(n=11, t_end=0.1), status="failed",
                      failure="PPE diverged at step 10", results={"front.x_max": 1.25, "extra.q_final": 7.0})
    assert cli.main(["summary", run_dir, failed]) == 0
    out = capsys.readouterr().out
    for word in ("run_a", "run_failed", "synthetic", "completed", "failed", "PPE diverged at step 10",
                 "particle-steps/s/core", "50000", "PPE mean iterations", "2.5", "200/50/40 -> 200",
                 "front.x_max", "pwall.p_final", "extra.q_final"):
        assert word in out, word
    line = next(li for li in out.splitlines() if li.startswith("front.x_max"))
    assert line.split()[1:] == ["1.5", "1.25"]
    line = next(li for li in out.splitlines() if li.startswith("extra.q_final"))
    assert line.split()[1:] == ["-", "7"]


def test_cli_plot_and_snapshot(run_dir, tmp_path, capsys):
    png = str(tmp_path / "ts.png")
    assert cli.main(["plot", run_dir, run_dir, "--columns", "front.x,column.h", "--out", png]) == 0 and is_png(png)
    assert cli.main(["plot", run_dir, "--columns", "nope.q", "--out", png]) == 2
    png2 = str(tmp_path / "snap.png")
    assert cli.main(["snapshot", run_dir, "--index", "0", "--field", "speed", "--out", png2]) == 0 and is_png(png2)
    assert cli.main(["snapshot", run_dir, "--index", "5", "--out", png2]) == 2
    assert "out of range" in capsys.readouterr().err


def test_cli_movie_without_ffmpeg(run_dir, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(plots.shutil, "which", lambda name: None)
    assert cli.main(["movie", run_dir, "--out", str(tmp_path / "m.mp4")]) == 0
    assert "ffmpeg not found" in capsys.readouterr().err


def test_cli_missing_or_invalid_run(tmp_path, capsys):
    missing = str(tmp_path / "does_not_exist")
    for argv in (["summary", missing], ["compare", missing, missing], ["hydrostatic", missing],
                 ["sloshing", missing, "--length", "1", "--depth", "0.5"], ["snapshot", missing, "--out", "x.png"]):
        assert cli.main(argv) == 2, argv
        assert "error: run directory %s: not found" % missing in capsys.readouterr().err
    empty = tmp_path / "empty"
    empty.mkdir()
    assert cli.main(["summary", str(empty)]) == 2
    assert "no summary.json" in capsys.readouterr().err
    bad = make_run(tmp_path, "bad_json", basic_series())
    with open(os.path.join(bad, "summary.json"), "w") as f:
        f.write("{not json")
    assert cli.main(["summary", bad]) == 2
    assert "not valid JSON" in capsys.readouterr().err
    nosnap = make_run(tmp_path, "nosnap", basic_series())
    assert cli.main(["hydrostatic", nosnap]) == 2
    assert "no snapshots" in capsys.readouterr().err
    assert cli.main([]) == 2  # no subcommand


def test_python_dash_m(run_dir):
    env = dict(os.environ, PYTHONPATH=os.path.dirname(os.path.dirname(os.path.abspath(cli.__file__))),
               MPLBACKEND="Agg")
    ok = subprocess.run([sys.executable, "-m", "cpmflume", "summary", run_dir], capture_output=True, text=True, env=env)
    assert ok.returncode == 0 and "synthetic" in ok.stdout
    bad = subprocess.run([sys.executable, "-m", "cpmflume", "summary", run_dir + "_nope"], capture_output=True,
                         text=True, env=env)
    assert bad.returncode == 2 and "not found" in bad.stderr


def test_output_into_a_closed_pipe_stops_quietly(tmp_path):
    # `cpmflume ... | head -1`: the reader is gone before the output comes. The read end is closed
    # before the child starts, so every write meets EPIPE, whatever the timing; a short output
    # (one sweep run: one line) meets it when it leaves the buffer, a long one (40 runs) on the way
    env = dict(os.environ, PYTHONPATH=os.path.dirname(os.path.dirname(os.path.abspath(cli.__file__))))
    sweeps = os.path.join(os.path.dirname(__file__), "..", "..", "cases", "sweeps")
    short = tmp_path / "one.yaml"
    short.write_text("sweep:\n  name: one\n  case: %s\n  runs:\n    - {name: only}\n" % os.path.abspath(os.path.join(sweeps, "..", "t2.yaml")))
    for sweep in (os.path.join(sweeps, "paper_section4.yaml"), str(short)):
        for buffered in (True, False):
            env.pop("PYTHONUNBUFFERED", None)
            if not buffered:
                env["PYTHONUNBUFFERED"] = "1"
            r, w = os.pipe()
            os.close(r)
            p = subprocess.run([sys.executable, "-m", "cpmflume", "sweep", "list", sweep], stdout=w, stderr=subprocess.PIPE, env=env)
            os.close(w)
            err = p.stderr.decode()
            assert p.returncode == 128 + 13 and "Traceback" not in err and "Exception ignored" not in err, (sweep, buffered, p.returncode, err)


# ----------------------------------------------------------------------------------------------
# seawall


def seawall_series(n: int = 401) -> Dict[str, np.ndarray]:
    """A synthetic seawall run: a force peak at t = 6 s and an overtopping burst around 7 s."""
    t = np.linspace(0, 10, n)
    s = {"t": t, "t_lab": t - 4.61}
    for g in ("g1", "g22"):
        s[g + ".eta"] = 0.06 * np.exp(-((t - 4.6) / 0.4) ** 2)
    for p in ("p1", "p7", "p11"):
        s[p + ".pdyn"] = 800 * np.exp(-((t - 6.0) / 0.1) ** 2)
    s["seaward.FH"] = 40 * np.exp(-((t - 6.0) / 0.1) ** 2)
    s["seaward.FV"] = -30 * np.exp(-((t - 6.0) / 0.1) ** 2)
    q = np.exp(-((t - 7.0) / 0.3) ** 2)
    s["overtopping.discharge"] = q
    s["overtopping.volume"] = np.cumsum(q) * (t[1] - t[0])
    s["overtopping.ke"] = 5 * q
    return s


def test_seawall_headline_and_moments(tmp_path):
    from cpmflume import seawall

    d = make_run(tmp_path, "sw", seawall_series(4001))
    run = load_run(d)
    with open(os.path.join(d, "summary.json")) as f:
        summ = json.load(f)
    summ["results"].update({"overtopping.volume": 0.0124, "overtopping.volume_ratio": 0.206, "overtopping.ke": 5.0})
    with open(os.path.join(d, "summary.json"), "w") as f:
        json.dump(summ, f)
    run = load_run(d)
    h = seawall.headline(run)
    assert h["overtopping.volume"] == 0.0124 and h["overtopping.volume_ratio"] == 0.206
    assert h["p7.pdyn_max"] == pytest.approx(800, rel=1e-3)
    assert h["seaward.FV_min"] == pytest.approx(-30, rel=1e-3)
    # a 0.1 s Gaussian averaged over 50 ms: sqrt(pi) 0.1 erf(0.25) / 0.05 = 0.97955 of its peak
    assert h["p7.pdyn_max_50ms"] == pytest.approx(800 * 0.97955, rel=1e-3)
    assert h["seaward.FV_min_50ms"] == pytest.approx(-30 * 0.97955, rel=1e-3)
    m = seawall.moments(run)
    assert m["impact"] == pytest.approx(6.0, abs=0.03)
    assert m["breaker"] == pytest.approx(5.75, abs=0.03)
    assert m["lee_jet"] == pytest.approx(7.0, abs=0.03)
    np.testing.assert_allclose(seawall.lab_time(run), run.series["t"] - 4.61)


def test_windowed_peak_separates_a_spike_from_the_quasi_static_load():
    """An impact: a 2 ms spike of 3000 Pa on a 0.3 s plateau of 600 Pa, sampled unevenly (the
    solver's adaptive dt). The plain peak is the spike; a 50 ms average keeps the plateau plus
    the spike's area spread over the window."""
    from cpmflume import seawall

    rng = np.random.default_rng(3)
    t = np.sort(np.concatenate(([0.0, 2.0], rng.uniform(0.0, 2.0, 3000), np.linspace(0.999, 1.003, 41))))
    plateau = np.where((t >= 0.8) & (t <= 1.1), 600.0, 0.0)
    spike = 3000.0 * np.clip(1.0 - np.abs(t - 1.001) / 0.001, 0.0, None)  # triangle, 2 ms base
    x = plateau + spike
    assert seawall.windowed_peak(t, x, 0.0) == pytest.approx(3000.0 + 600.0, rel=1e-9)
    # the triangle's area is 3000 * 0.001 = 3 Pa s; over 50 ms that adds 60 Pa to the plateau
    # (the plateau's edges are resolved only to the sample spacing, about 0.7 ms)
    assert seawall.windowed_peak(t, x, 0.05) == pytest.approx(600.0 + 3.0 / 0.05, rel=2e-3)
    # exact between samples: a triangle sampled only at its corners, averaged over [0.25, 0.75]
    assert seawall.windowed_peak([0.0, 0.5, 1.0], [0.0, 1.0, 0.0], 0.5) == pytest.approx(0.75, rel=1e-12)
    # a ramp's window mean is its value at the window's centre, also where the window is cut
    # short at the record's end (mean over [0.9, 1.0] = 0.95 of x = t)
    ramp = np.linspace(0.0, 1.0, 11)
    assert seawall.windowed_peak(ramp, ramp, 0.2) == pytest.approx(0.95, rel=1e-12)
    # a window longer than the record: the record's mean
    assert seawall.windowed_peak(ramp, ramp, 5.0) == pytest.approx(0.5, rel=1e-12)


def test_cli_seawall_table_and_plots(tmp_path, capsys):
    d = make_run(tmp_path, "sw", seawall_series())
    out = tmp_path / "plots"
    assert cli.main(["seawall", d, d, "--labels", "a,b", "--out", str(out), "--no-snapshots"]) == 0
    text = capsys.readouterr().out
    assert "seaward.FH_max" in text and "p7.pdyn_max" in text and "p7.pdyn_max_50ms" in text
    for name in ("gauges", "pressures", "forces", "overtopping"):
        assert is_png(str(out / f"{name}.png")), name


def test_sloshing_from_a_surface_mode_probe(tmp_path, capsys):
    """The CLI reads a surface_mode amplitude by default (mean 0), and the decay comes from every
    crest: 1.5% a period is recovered to 0.1 point through sampling-scale noise."""
    T = validation.sloshing_theory(1.0, 0.5)
    t = np.arange(0.0, 6 * T, 0.005)
    decay = 0.015
    rate = -np.log(1 - decay) / T
    rng = np.random.default_rng(3)
    a = 0.032 * np.exp(-rate * t) * np.cos(2 * np.pi * t / T) + 2e-5 * rng.standard_normal(len(t))
    d = make_run(tmp_path, "mode", {"t": t, "left.h": 0.5 + 0.9 * a, "mode1.amplitude": a, "mode1.level": np.full(len(t), 0.495)})
    assert cli.main(["sloshing", d, "--length", "1", "--depth", "0.5"]) == 0
    out = capsys.readouterr().out
    assert "probe mode1.amplitude, mean level 0 m" in out
    assert _parse("decay per period", out) == pytest.approx(decay, abs=0.001)
    assert abs(_parse("relative error", out)) < 0.1  # percent
    # no decay at all reads as none, and a growing wave as a negative decay
    for want in (0.0, -0.01):
        r = -np.log(1 - want) / T
        d2 = make_run(tmp_path, "mode%g" % want, {"t": t, "m.amplitude": 0.03 * np.exp(-r * t) * np.cos(2 * np.pi * t / T)})
        got = validation.sloshing_period(load_run(d2), "m.amplitude", 0.0)
        assert got["decay_per_period"] == pytest.approx(want, abs=2e-4), got


def test_sloshing_period_survives_a_split_minimum(tmp_path):
    # KE of a standing wave of period 1.18 s peaks twice per period; a particle-scale wiggle at the
    # third minimum splits it into two local minima 8 ms apart (seen in a 2-rank sloshing run)
    period, dt = 1.18, 0.004
    t = np.arange(0, 3.6, dt)
    ke = 2.5 * np.sin(2 * np.pi * t / period) ** 2 + 0.05
    k3 = int(round(1.5 * period / dt))
    ke[k3 + 1] -= 0.004  # local minimum, then a bump, then another just below the original
    ke[k3 + 2] += 0.006
    ke[k3 + 3] -= 0.001
    run = load_run(make_run(tmp_path, "slosh", {"t": t, "energy.ke": ke}))
    got = validation.period_from_energy(run)
    assert got["minima"] == 6
    assert abs(got["period"] - period) / period < 0.005, got


# ----------------------------------------------------------------------------------------------
# seawall figures


def test_visible_counts_only_the_particles_in_the_window():
    pos = np.array([[0.0, 0.0], [0.5, 0.5], [1.0, 1.0], [2.0, 0.5]])
    assert plots._visible(pos, None, None) == 4
    assert plots._visible(pos, (0.2, 1.5), None) == 2
    assert plots._visible(pos, (0.2, 1.5), (0.6, 2.0)) == 1


def _seawall_run(tmp_path, snap_times):
    """A synthetic run whose peak landward force is at t = 0.5 and peak discharge at t = 0.7."""
    t = np.linspace(0.0, 1.2, 121)
    series = {"t": t, "t_lab": t - 0.2, "seaward.FH": np.exp(-((t - 0.5) / 0.05) ** 2),
              "overtopping.discharge": np.exp(-((t - 0.7) / 0.05) ** 2)}
    snaps = [tank_snapshot(time=float(ts), step=k) for k, ts in enumerate(snap_times)]
    return load_run(make_run(tmp_path, "sea", series, snapshots=snaps))


def test_plot_sequence_takes_distinct_snapshots_in_the_interval(tmp_path):
    from cpmflume import seawall

    run = _seawall_run(tmp_path, np.arange(0.0, 1.21, 0.05))
    m = seawall.moments(run)
    assert m["breaker"] == pytest.approx(0.25) and m["impact"] == pytest.approx(0.5) and m["lee_jet"] == pytest.approx(0.7)
    assert seawall.run_t0(run) == pytest.approx(0.2)
    out = seawall.plot_sequence(run, 0.0, 0.95, str(tmp_path / "seq.png"), xlim=(-0.1, 1.1), ylim=(-0.1, 0.6))
    assert out and is_png(out)


def test_plot_sequence_declines_with_too_few_snapshots(tmp_path):
    from cpmflume import seawall

    run = _seawall_run(tmp_path, [0.0, 0.5, 1.2])  # one snapshot inside [0.3, 0.8]
    assert seawall.plot_sequence(run, 0.3, 0.8, str(tmp_path / "seq.png")) is None
    assert not os.path.exists(tmp_path / "seq.png")


def test_plot_seawall_adds_the_sequence_from_breaker_to_jet(tmp_path):
    from cpmflume import seawall

    run = _seawall_run(tmp_path, np.arange(0.0, 1.21, 0.05))
    written = seawall.plot_seawall([run], str(tmp_path / "plots"))
    names = sorted(os.path.basename(p) for p in written)
    assert {"snapshot_breaker.png", "snapshot_impact.png", "snapshot_lee_jet.png", "snapshot_sequence.png"} <= set(names)
    assert all(is_png(p) for p in written if p.endswith("snapshot_sequence.png"))


def _flat_snapshot(xs, ys):
    """A Snapshot-like record of fluid particles only (what SurfaceWaves reads)."""
    class S:
        pass
    s = S()
    s.kind = np.zeros(len(xs), dtype=int)
    s.position = np.column_stack([xs, ys])
    return s


def test_surface_waves_one_mode_is_a_standing_wave():
    """One mode of amplitude a on the top row of a lattice: its energy is rho g a^2 L / 4, the
    potential energy of the surface; the kinetic energy is that times sin^2(w t) with
    w^2 = g k tanh(k h), and the largest surface speed a w coth(k h) a quarter period in."""
    from cpmflume.validation import SurfaceWaves
    l0, L, h, a, n = 0.02, 1.0, 0.5, 1e-3, 3
    x = (np.arange(50) + 0.5) * l0
    rows = [(xi, yi) for yi in np.arange(5) * l0 for xi in x]
    top = [(xi, 4 * l0 + a * np.cos(n * np.pi * xi / L)) for xi in x]
    xs, ys = np.array([p[0] for p in rows[:-50] + top]), np.array([p[1] for p in rows[:-50] + top])
    waves = SurfaceWaves(_flat_snapshot(xs, ys), l0, L, h, nu=0.0)
    k = n * np.pi / L
    w = np.sqrt(9.81 * k * np.tanh(k * h))
    E = 0.25 * 1000 * 9.81 * a ** 2 * L
    assert waves.potential_energy == pytest.approx(E, rel=1e-9)
    assert waves.kinetic_energy(0.0) == pytest.approx(0.0, abs=1e-15)
    quarter = 0.5 * np.pi / w
    assert waves.kinetic_energy(quarter) == pytest.approx(E, rel=1e-9)
    assert waves.mean_kinetic_energy(0.0, 10 * np.pi / w, samples=4001) == pytest.approx(E / 2, rel=1e-3)
    assert waves.surface_speeds(quarter).max() == pytest.approx(a * w / np.tanh(k * h), rel=1e-3)
    # over a layer much thinner than 1 / k the speed is the surface's; over the whole depth u
    # averages to a w / (k h) (the integral of cosh(k (y + h)) is sinh(k h) / k), above v's
    assert waves.surface_speeds(quarter, layer=1e-6).max() == pytest.approx(a * w / np.tanh(k * h), rel=1e-4)
    assert waves.surface_speeds(quarter, layer=h).max() == pytest.approx(a * w / (k * h), rel=1e-3)
    # viscosity takes the energy at 4 nu k^2
    damped = SurfaceWaves(_flat_snapshot(xs, ys), l0, L, h, nu=1e-3)
    assert damped.kinetic_energy(quarter) == pytest.approx(E * np.exp(-4e-3 * k ** 2 * quarter), rel=1e-9)
