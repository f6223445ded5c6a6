"""Stability at the extremes, short versions (issue 7; the full set is cases/sweeps/stability.yaml
and docs/stability.md): each run must complete without penetration or loss, with its kinetic
energy below the energy available to it."""
from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest

from conftest import ENV, EXE, ROOT, run_case
from cpmflume import load_run
from cpmflume.seawall import windowed_peak
from cpmflume.stability import verdict

CASES = ROOT / "tests" / "e2e" / "cases"


def test_a_few_particles_on_a_dry_slope(tmp_path):
    run_case(str(CASES / "splash.yaml"), tmp_path, ranks=1)
    v = verdict(str(tmp_path))
    assert v["stable"], v
    assert v["removed"] > 0, "the film should run off the open end (and be counted)"


def test_the_velocity_jump_monitor_names_stage_and_particle_and_changes_nothing(tmp_path):
    # at half the fastest speed the splash's landings on the slope count as jumps (collisions and
    # wall pushes take up to the whole normal speed in one step); the run must stay bitwise the
    # same, and a continuation must count on with the first segment's ratio (2 ranks)
    splash = str(CASES / "splash.yaml")
    off = run_case(splash, tmp_path / "off", ranks=2, extra=["-cpm_jump_ratio", "0"])
    on = run_case(splash, tmp_path / "on", ranks=2, extra=["-cpm_jump_ratio", "0.5"])
    lines = [l for l in on.stdout.splitlines() if l.startswith("VELOCITY JUMP")]
    assert lines and "VELOCITY JUMP" not in off.stdout
    stages = ("viscous predictor", "pressure correction", "collision", "shifting", "wall push")
    assert all(any(f"in the {s};" in l for s in stages) and " particle " in l for l in lines), lines[:3]
    # one line per stage and step, each standing for its count of that stage
    per_line = [int(l.split(": ")[1].split(" fluid particle")[0]) for l in lines]
    summary = {k: json.loads((tmp_path / k / "summary.json").read_text()) for k in ("off", "on")}
    assert summary["off"]["velocity_jumps"] == {"ratio": 0, "count": 0}
    assert summary["on"]["velocity_jumps"] == {"ratio": 0.5, "count": sum(per_line)}
    a, b = load_run(str(tmp_path / "off")), load_run(str(tmp_path / "on"))
    assert set(a.series) == set(b.series) and all(np.array_equal(a.series[k], b.series[k]) for k in a.series)
    sa, sb = a.snapshot(-1), b.snapshot(-1)
    assert np.array_equal(sa.position, sb.position) and np.array_equal(sa.velocity, sb.velocity) and np.array_equal(sa.pressure, sb.pressure)
    half = summary["on"]["steps"] // 2
    run_case(splash, tmp_path / "first", ranks=2, extra=["-cpm_jump_ratio", "0.5", "-cpm_max_steps", str(half)])
    first = json.loads((tmp_path / "first" / "summary.json").read_text())["velocity_jumps"]["count"]
    assert 0 < first < sum(per_line), "the split should fall between jumps"
    cmd = ["mpirun", "-n", "2", "--oversubscribe", str(EXE), "-restart", str(tmp_path / "first" / "checkpoint.h5"), "-out", str(tmp_path / "cont")]
    subprocess.run(cmd, env=ENV, capture_output=True, text=True, timeout=600, check=True)
    cont = json.loads((tmp_path / "cont" / "summary.json").read_text())["velocity_jumps"]
    assert cont == summary["on"]["velocity_jumps"]


def test_a_wave_past_the_breaking_limit(tmp_path):
    # H/h = 0.6 on a flat bed (the solitary limit is about 0.78; it steepens and breaks)
    run_case("solitary_flat", tmp_path, ranks=2, sets={"resolution.l0": 0.01, "wave.height": 0.06, "time.end": 0.8,
                                                        "output.snapshot_interval": 0.4})
    v = verdict(str(tmp_path))
    assert v["stable"], v


def test_a_violent_impact_on_a_vertical_wall(tmp_path):
    run_case("t2_direct", tmp_path, ranks=2, sets={"resolution.l0": 0.02, "time.dt": 2e-3, "seawall.slope": "vertical", "time.end": 4.0,
                                                    "output.snapshot_interval": 1.0})
    v = verdict(str(tmp_path))
    assert v["stable"], v
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["results"]["overtopping.volume"] > 0, "the wave should hit and overtop the wall in 4 s"


def test_fixed_dt_above_the_cfl_bound_is_never_silent(tmp_path):
    # the fill as generated (no packing): the breach is about the step, not the start
    proc = run_case("t2_direct", tmp_path, ranks=2, sets={"resolution.l0": 0.02, "time.mode": "fixed", "time.dt": 5e-3, "time.end": 4.0,
                                                           "output.snapshot_interval": 1.0, "numerics.packing.iterations": 0}, check=False)
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["cfl_breaches"] > 0 and "CFL bound breached" in proc.stdout
    # either it holds (and the breaches are counted) or it stops with its reason
    v = verdict(str(tmp_path))
    assert v["stable"] or (s["status"] == "failed" and s["failure"]), v


STILL = {"resolution.l0": 0.05, "time.dt": 5e-3, "time.end": 10, "output.snapshot_interval": 0, "output.timeseries_interval": 0.5}


def test_velocity_scaled_shifting_leaves_still_water_still(tmp_path):
    """The long still-water instability (docs/stability.md) is fed by per-step shifting, which moves
    particles of still water; shifting scaled by each particle's speed does not, so the lattice keeps
    round-off level motion where the per-step default already stirs 1e-8 J/m within 10 s.
    Round-off level is the stencils' storage: with the coefficients in single precision (the
    default build) the lattice's symmetry holds to 2^-24 of each term, and the tank moves at
    1e-8 m/s (3.7e-13 J/m by 10 s; 1.1e-16 with them in double). Both seed the same slow growth
    (2.3e-11 and 8.1e-14 J/m by 100 s, docs/performance.md session 32), far below the default's."""
    run_case("hydrostatic", tmp_path / "step", ranks=1, sets=STILL)
    run_case("hydrostatic", tmp_path / "velocity", ranks=1, sets=STILL | {"numerics.shifting.scaling": "velocity", "numerics.shifting.coefficient": 2})
    step, vel = (load_run(str(tmp_path / n)).series for n in ("step", "velocity"))
    precision = load_run(str(tmp_path / "velocity")).provenance["stencil_precision"]
    assert step["energy.ke"][1:].min() > 1e-9
    assert vel["energy.ke"].max() < (1e-13 if precision == "double" else 1e-11)
    assert np.abs(vel["level.h"] - 0.5).max() < 1e-7


def test_regularisation_per_second_makes_still_water_independent_of_dt(tmp_path):
    """The still-water instability is the per-step regularisations' (docs/stability.md): at half
    the step they act twice as much per second, and the lattice is stirred sooner (55x the kinetic
    energy at 20 s here). With numerics.regularisation_dt they act per second instead, and half
    the step repeats the full step's kinetic energy history (measured: within 8% from 5 s)."""
    base = {"resolution.l0": 0.05, "time.mode": "fixed", "time.end": 20, "output.snapshot_interval": 0, "output.timeseries_interval": 0.5}
    run_case("hydrostatic", tmp_path / "full", ranks=1, sets=base | {"time.dt": 5e-3})
    run_case("hydrostatic", tmp_path / "half", ranks=1, sets=base | {"time.dt": 2.5e-3})
    run_case("hydrostatic", tmp_path / "half_per_second", ranks=1, sets=base | {"time.dt": 2.5e-3, "numerics.regularisation_dt": 5e-3})
    full, half, scaled = (load_run(str(tmp_path / n)).series for n in ("full", "half", "half_per_second"))
    late = full["t"] >= 5
    assert len(full["t"]) == len(half["t"]) == len(scaled["t"]) == 41
    assert np.allclose(full["t"], scaled["t"], atol=1e-9) and np.allclose(full["t"], half["t"], atol=1e-9)
    assert half["energy.ke"][-1] > 10 * full["energy.ke"][-1], (half["energy.ke"][-1], full["energy.ke"][-1])
    ratio = scaled["energy.ke"][late] / full["energy.ke"][late]
    assert np.all(np.abs(np.log(ratio)) < np.log(1.5)), ratio


def test_collisions_per_second_make_the_generated_wave_independent_of_dt(tmp_path):
    """The same fluid pairs collide every step whatever the step (about 40 a step here), so a
    per-step collision impulse dissipates twice as much per second at half the step, and the
    paddle's wave comes out lower (docs/accuracy-vs-cost.md 2.2; measured 1.6% at 1 m from 2e-3
    to 1e-3). With numerics.regularisation_dt the impulse is scaled by dt / regularisation_dt, and
    half the step repeats the full step's crest (measured 0.3%)."""
    case = str(CASES / "paddle_short.yaml")
    runs = {"full": {"time.dt": 2e-3}, "half": {"time.dt": 1e-3}, "half_per_second": {"time.dt": 1e-3, "numerics.regularisation_dt": 2e-3}}
    crest = {}
    for name, sets in runs.items():
        run_case(case, tmp_path / name, ranks=1, sets=sets)
        run = load_run(str(tmp_path / name))
        s = run.summary
        assert s["status"] == "completed" and s["penetrations"] == 0 and s["removed_particles"] == 0, s
        assert s["collisions"]["fluid_pairs"] > 30 * s["steps"], s["collisions"]  # the mechanism is at work
        crest[name] = windowed_peak(run.series["t"], run.series["x1.eta"], 0.1)
    assert 0.055 < crest["full"] < 0.0638, crest  # below the paddle's H0, by the generation's loss
    per_step = crest["half"] / crest["full"] - 1
    per_second = crest["half_per_second"] / crest["full"] - 1
    assert per_step < -0.01, crest
    assert abs(per_second) < 0.005, crest
