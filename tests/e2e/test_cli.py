"""The executable's contract: outputs, overrides, help, bad input (no output written), exit codes."""
import json
import subprocess

import pytest
import yaml
from conftest import ENV, EXE, ROOT, run_case

from cpmflume import load_run


def test_outputs_and_overrides(tmp_path, exe):
    out = tmp_path / "run"
    run_case("hydrostatic", out, 2, {"resolution.l0": 0.05, "time.end": 0.05, "numerics.weight": "quartic"})
    resolved = yaml.safe_load((out / "resolved_case.yaml").read_text())
    assert resolved["resolution"]["l0"] == 0.05 and resolved["numerics"]["weight"] == "quartic"
    assert resolved["time"]["end"] == 0.05
    run = load_run(str(out))
    s = run.summary
    for key in ("case", "version", "git_sha", "ranks", "particles", "steps", "t_end", "wall_time_s", "particle_steps_per_s", "ppe",
                "phases_s", "removed_particles", "status", "results"):
        assert key in s, key
    assert s["ranks"] == 2 and s["status"] == "completed" and s["t_end"] == pytest.approx(0.05)
    assert {"t", "pbottom.p", "energy.ke", "level.h", "volume.volume"} <= set(run.series)
    assert "pbottom.p_max" in s["results"]
    # memory: the shared libraries' pages counted once per job (Pss) can only lower the RSS sum
    m, n = s["memory"], sum(s["particles"][k] for k in ("fluid", "wall", "dummy"))
    assert m["peak_rss_bytes"] == pytest.approx(s["memory_bytes_per_particle"] * n, rel=0.01)
    assert 0 < m["end_anonymous_bytes"] <= m["end_pss_bytes"] <= m["peak_proportional_bytes"] < m["peak_rss_bytes"]
    assert m["proportional_bytes_per_particle"] == pytest.approx(m["peak_proportional_bytes"] / n)
    assert (out / "snapshots.xmf").exists() and len(run.snapshot_files()) == 2
    snap = run.snapshot(-1)
    assert len(snap.gid) == sum(s["particles"][k] for k in ("fluid", "wall", "dummy"))
    assert sorted(snap.gid) == list(range(len(snap.gid))), "every particle exactly once"
    assert set(snap.owner_rank) == {0, 1}
    # the resolved case runs again as it is
    again = tmp_path / "again"
    proc = subprocess.run(["mpirun", "-n", "1", str(EXE), "-case", str(out / "resolved_case.yaml"), "-out", str(again), "-set", "output.monitor_every=0"],
                          env=ENV, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert json.loads((again / "summary.json").read_text())["steps"] == s["steps"]


def test_memory_lean_lowers_the_peak_and_changes_no_result(tmp_path, exe):
    """-cpm_memory_lean returns freed blocks to the kernel, which the executable's libraries
    (SuperLU_DIST through PETSc) turn off at load. Session 29 measured the peak on this dam break
    (54,862 particles) 157.2 against 150.0 MB. Since session 32 the default gives each step's
    buffers back as soon as the step has read them, so that the next phase reuses them, and here
    the peaks are the same (120.7 against 120.4 MiB; on T2 at l0 = 0.005 on 2 ranks the option
    still takes 40 bytes a particle off, docs/performance.md). What the option changes is where
    the freed blocks go: back to the kernel, so the end's anonymous memory is lower (measured 80.6
    against 73.3 MiB). The allocator moves no number."""
    sets = {"resolution.l0": 0.0063, "output.snapshot_interval": 0}
    runs = {}
    for name, extra in (("default", []), ("lean", ["-cpm_memory_lean"])):
        run_case("dam_break", tmp_path / name, 1, sets, extra=["-cpm_max_steps", "4"] + extra)
        runs[name] = load_run(str(tmp_path / name))
    default, lean = (runs[n].summary["memory"] for n in ("default", "lean"))
    returned = default["end_anonymous_bytes"] - lean["end_anonymous_bytes"]
    assert returned > 3 * 2 ** 20, f"the freed blocks that went back: {returned / 2 ** 20:.1f} MiB"
    assert lean["peak_rss_bytes"] < default["peak_rss_bytes"] + 2 ** 20, (lean, default)
    assert (tmp_path / "default" / "timeseries.csv").read_text() == (tmp_path / "lean" / "timeseries.csv").read_text()


def test_bad_override_is_refused_before_output(tmp_path, exe):
    out = tmp_path / "never"
    proc = run_case("hydrostatic", out, 1, {"time.ende": 2}, check=False)
    assert proc.returncode == 1
    assert "time.ende: unknown key" in proc.stderr
    assert not out.exists()


def test_help_lists_application_options(exe):
    proc = subprocess.run([str(EXE), "-help"], env=ENV, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0
    for opt in ("-case", "-out", "-set", "-cpm_max_steps"):
        assert opt in proc.stdout, opt
    # and the PPE solver's, its own and its KSP's and preconditioner's, under their prefix
    for opt in ("-ppe_operator", "-ppe_pc_drop_tol", "-ppe_ksp_type", "-ppe_ksp_rtol", "-ppe_pc_hypre_boomeramg_strong_threshold"):
        assert opt in proc.stdout, opt


def test_help_with_a_case_runs_nothing(tmp_path, exe):
    proc = subprocess.run([str(EXE), "-help", "-case", str(ROOT / "cases" / "t2.yaml"), "-out", str(tmp_path / "h")], env=ENV,
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0
    assert "-case" in proc.stdout and "results:" not in proc.stdout
    assert not (tmp_path / "h").exists()


def test_too_many_ranks_for_the_slabs(tmp_path, exe):
    """A slab narrower than the halo is refused collectively, with a message, on every rank."""
    out = tmp_path / "thin"
    proc = run_case("hydrostatic", out, 3, {"resolution.l0": 0.1, "time.end": 0.1}, check=False)
    assert proc.returncode != 0
    assert "narrower than the halo width" in proc.stdout + proc.stderr


def test_numerical_failure_is_reported(tmp_path, exe):
    """A PPE that cannot converge stops the run with status failed, the cause, and the last state."""
    out = tmp_path / "fail"
    proc = run_case("dam_break", out, 2, {"resolution.l0": 0.05, "time.end": 0.1}, extra=["-ppe_ksp_max_it", "1", "-ppe_ksp_rtol", "1e-14"], check=False)
    assert proc.returncode == 2
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed"
    assert "PPE solve failed" in s["failure"] or "not converged" in s["failure"], s["failure"]
    run = load_run(str(out))
    assert run.snapshot(-1).step == s["steps"], "the state at the failure is kept"


def test_petsc_option_precedence(tmp_path, exe):
    """Code default < the case's petsc: block < the command line."""
    def ksp_type(sets, extra):
        proc = run_case("hydrostatic", tmp_path / "prec", 1, dict({"resolution.l0": 0.05}, **sets),
                        extra=["-cpm_max_steps", "1", "-ppe_ksp_view"] + extra)
        line = next(l for l in proc.stdout.splitlines() if l.strip().startswith("KSP Object: (ppe_)"))
        return proc.stdout.split(line, 1)[1].splitlines()[1].strip()
    assert ksp_type({}, []) == "type: gmres"
    assert ksp_type({"petsc.ppe.ksp_type": "bcgs"}, []) == "type: bcgs"
    assert ksp_type({"petsc.ppe.ksp_type": "bcgs"}, ["-ppe_ksp_type", "fgmres"]) == "type: fgmres"


def test_fixed_dt_above_the_cfl_bound_is_reported_or_refused(tmp_path, exe):
    sets = {"resolution.l0": 0.05, "time.end": 0.3, "time.mode": "fixed", "time.dt": 0.01}
    proc = run_case("dam_break", tmp_path / "warn", 1, sets)
    s = json.loads((tmp_path / "warn" / "summary.json").read_text())
    assert "CFL bound breached" in proc.stdout and s["cfl_breaches"] > 0
    proc = run_case("dam_break", tmp_path / "stop", 1, dict(sets, **{"time.on_cfl_breach": "stop"}), check=False)
    assert proc.returncode == 2
    s = json.loads((tmp_path / "stop" / "summary.json").read_text())
    assert s["status"] == "failed" and "CFL bound breached" in s["failure"]


def test_unwritable_snapshot_fails_on_every_rank_without_hanging(tmp_path, exe):
    """An HDF5 failure inside the collective write stops all ranks with a message (no hang)."""
    out = tmp_path / "blocked"
    out.mkdir()
    (out / "snapshots").write_text("a file where the snapshot directory should be")
    proc = run_case("hydrostatic", out, 2, {"resolution.l0": 0.05, "time.end": 0.05}, check=False)
    assert proc.returncode != 0
    assert "cannot write snapshot" in proc.stdout + proc.stderr


def test_push_log_lists_every_wall_push(tmp_path, exe):
    """-cpm_push_log prints one PUSH line per push of keep_off_walls. The tank's floor is raised
    to 0.6 l0 below the first lattice row and the fluid jittered by +-0.3 l0, so that a third of
    the bottom row starts inside the l0/2 band: its first step pushes them out, the same ones on
    1 and 2 ranks, each logged with its depth in the band as the floor's geometry gives it."""
    l0, floor = 0.02, 0.008
    sets = {"geometry.walls": f"[{{name: tank, points: [[0, 0.8], [0, {floor}], [1, {floor}], [1, 0.8]], fluid_side: left}}]",
            "resolution.jitter": 0.3, "output.snapshot_interval": 0}
    logged = {}
    for ranks in (1, 2):
        out = tmp_path / f"np{ranks}"
        proc = run_case("hydrostatic", out, ranks, sets, ["-cpm_max_steps", "1", "-cpm_push_log"])
        pushes = [dict(zip(f[1::2], f[2::2])) for f in (line.split() for line in proc.stdout.splitlines() if line.startswith("PUSH "))]
        assert len(pushes) == load_run(str(out)).summary["wall_pushes"] >= 10  # measured: 15
        for p in pushes:
            depth = float(p["depth_l0"])
            assert 0 < depth < 0.5 and p["segment"] == f"0.0000,{floor:.4f}-1.0000,{floor:.4f}"
            assert (float(p["y"]) - floor) / l0 == pytest.approx(0.5 - depth, abs=1e-3)
        logged[ranks] = sorted((p["gid"], p["depth_l0"]) for p in pushes)
    assert logged[1] == logged[2]
