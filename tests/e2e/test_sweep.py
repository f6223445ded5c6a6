"""Sweeps (issue 5): the local runner (parallel runs, resume, failure isolation, continuing an
interrupted run from its checkpoint), aggregation, and the Slurm job array on a real single-node
Slurm cluster started for the test."""
from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import time
from pathlib import Path

import pytest

from conftest import ENV, ROOT

CASES = ROOT / "tests" / "e2e" / "cases"
PY = "/usr/bin/python3"
PYENV = dict(ENV, PYTHONPATH=str(ROOT / "python"))


def sweep_cli(*args: str, timeout: int = 900) -> subprocess.CompletedProcess:
    return subprocess.run([PY, "-m", "cpmflume", "sweep", *args], env=PYENV, capture_output=True, text=True, timeout=timeout)


def summary(run_dir: Path) -> dict:
    return json.loads((run_dir / "summary.json").read_text())


def spill_sweep(tmp_path: Path, name: str, sets: str, runs: str = "") -> Path:
    """A sweep over the small spill case: `sets` is the YAML flow mapping's body, `runs` the lines
    of an explicit run list."""
    spec = tmp_path / "s.yaml"
    body = "sweep:\n  name: %s\n  case: %s\n  set: {%s}\n" % (name, CASES / "spill.yaml", sets)
    spec.write_text(body + ("  runs:\n" + runs if runs else ""))
    return spec


def test_local_runner_runs_resumes_and_aggregates(tmp_path):
    out = tmp_path / "tiny"
    p = sweep_cli("run", str(CASES / "sweep_tiny.yaml"), "--out", str(out), "--parallel", "2")
    assert p.returncode == 0, p.stdout + p.stderr
    runs = sorted((out / "runs").iterdir())
    names = sorted(d.name for d in runs if d.is_dir())
    assert names == ["l0-0.03_ppe_ksp_rtol-1e-06", "l0-0.03_ppe_ksp_rtol-1e-08", "l0-0.04_ppe_ksp_rtol-1e-06", "l0-0.04_ppe_ksp_rtol-1e-08"]
    for n in names:
        s = summary(out / "runs" / n)
        assert s["status"] == "completed" and s["t_end"] == pytest.approx(0.2)
        assert s["l0"] == float(n.split("_")[0].split("-")[1])
        rtol = n.split("rtol-")[1]
        assert f"-ppe_ksp_rtol {rtol}" in s["provenance"]["petsc_options"]
    assert "[4/4 done, 0 failed]" in p.stdout and "ETA" in p.stdout
    # resume: nothing to do the second time
    p = sweep_cli("run", str(CASES / "sweep_tiny.yaml"), "--out", str(out), "--parallel", "2")
    assert p.returncode == 0 and "4 already done, 0 to run" in p.stdout
    # aggregation: one row per run, numbers from the summaries
    p = sweep_cli("table", str(CASES / "sweep_tiny.yaml"), "--out", str(out))
    assert p.returncode == 0, p.stderr
    import csv

    rows = list(csv.DictReader(open(out / "table.csv")))
    assert len(rows) == 4 and {r["state"] for r in rows} == {"done"}
    for r in rows:
        assert int(r["particles"]) == sum(summary(out / "runs" / r["run"])["particles"][k] for k in ("fluid", "wall", "dummy"))
    assert (out / "table.md").read_text().count("\n") == 6
    # the study's figures, with the two axes of this sweep standing for waves and sections
    p = sweep_cli("table", str(CASES / "sweep_tiny.yaml"), "--out", str(out), "--plots", "--case-key", "resolution.l0",
                  "--section-key", "petsc.ppe_ksp_rtol")
    assert p.returncode == 0, p.stderr
    for fig in ("fig10_volume", "fig11_volume_vs_S1", "fig12_volume_ratio", "fig13_ke", "fig14_ke_ratio", "fig15_ke_density"):
        assert (out / (fig + ".png")).stat().st_size > 5000, fig
    # accuracy against the finest, tightest run: the reference has zero error, the others do not
    ref = "l0-0.03_ppe_ksp_rtol-1e-08"
    p = sweep_cli("accuracy", str(CASES / "sweep_tiny.yaml"), "--out", str(out), "--reference", ref, "--columns", "volume.volume,weir.volume")
    assert p.returncode == 0, p.stdout + p.stderr
    acc = {r["run"]: r for r in csv.DictReader(open(out / "table.csv"))}
    assert float(acc[ref]["volume.volume.rel_l2"]) == 0.0
    assert float(acc["l0-0.04_ppe_ksp_rtol-1e-08"]["volume.volume.rel_l2"]) > 0
    # the cost in particle-steps, and the error of the 50 ms windowed peak, from the runs' own series
    from cpmflume.run import load_run
    from cpmflume.seawall import windowed_peak

    other = "l0-0.04_ppe_ksp_rtol-1e-08"
    s_other = summary(out / "runs" / other)
    assert int(acc[other]["particle_steps"]) == int(acc[other]["particles"]) * s_other["steps"] > 0
    assert float(acc[ref]["volume.volume.peak50ms_err"]) == 0.0
    a, b = load_run(str(out / "runs" / ref)).series, load_run(str(out / "runs" / other)).series
    wa, wb = windowed_peak(a["t"], a["volume.volume"], 0.05), windowed_peak(b["t"], b["volume.volume"], 0.05)
    assert float(acc[other]["volume.volume.peak50ms_err"]) == pytest.approx((wb - wa) / abs(wa), rel=1e-6)
    assert (out / "pareto.png").stat().st_size > 10000
    assert int(acc[other]["ppe_iterations"]) == round(s_other["ppe"]["mean_iterations"] * s_other["steps"]) > 0
    p = sweep_cli("accuracy", str(CASES / "sweep_tiny.yaml"), "--out", str(out), "--reference", ref, "--columns", "volume.volume",
                  "--cost", "ppe_iterations")
    assert p.returncode == 0 and (out / "pareto.png").stat().st_size > 10000, p.stdout + p.stderr
    # the archive keeps the outcomes without the HDF5: the runner skips its runs, and the table and
    # the accuracy study read it as they read the sweep
    arch = tmp_path / "archive"
    p = sweep_cli("archive", str(CASES / "sweep_tiny.yaml"), "--out", str(out), "--to", str(arch))
    assert p.returncode == 0 and "archived 4 finished run(s) of 4" in p.stdout, p.stdout + p.stderr
    assert not list(arch.glob("runs/*/*.h5")) and len(list(arch.glob("runs/*/timeseries.csv.gz"))) == 4
    p = sweep_cli("run", str(CASES / "sweep_tiny.yaml"), "--out", str(arch))
    assert p.returncode == 0 and "4 already done, 0 to run" in p.stdout, p.stdout
    p = sweep_cli("accuracy", str(CASES / "sweep_tiny.yaml"), "--out", str(arch), "--reference", ref, "--columns", "volume.volume,weir.volume")
    assert p.returncode == 0, p.stdout + p.stderr
    arch_acc = {r["run"]: r for r in csv.DictReader(open(arch / "table.csv"))}
    for name, r in acc.items():
        assert arch_acc[name]["state"] == "archived"
        assert float(arch_acc[name]["volume.volume.rel_l2"]) == pytest.approx(float(r["volume.volume.rel_l2"]), rel=1e-6, abs=1e-12)
    # the reference may be a run directory outside the sweep (here the archived copy of the same run)
    p = sweep_cli("accuracy", str(CASES / "sweep_tiny.yaml"), "--out", str(out), "--reference", str(arch / "runs" / ref),
                  "--columns", "volume.volume,weir.volume")
    assert p.returncode == 0, p.stdout + p.stderr
    by_dir = {r["run"]: r for r in csv.DictReader(open(out / "table.csv"))}
    for name, r in acc.items():
        assert float(by_dir[name]["volume.volume.rel_l2"]) == pytest.approx(float(r["volume.volume.rel_l2"]), rel=1e-6, abs=1e-12)
    p = sweep_cli("accuracy", str(CASES / "sweep_tiny.yaml"), "--out", str(out), "--reference", str(tmp_path / "nowhere"), "--columns", "volume.volume")
    assert p.returncode != 0 and "neither a run of the sweep" in p.stdout + p.stderr


def test_a_failed_run_is_isolated_and_a_changed_run_reruns(tmp_path):
    spec = spill_sweep(tmp_path, "mixed", "time.end: 0.1, output.snapshot_interval: 0, resolution.l0: 0.04",
                       "    - {name: good}\n    - {name: broken, numerics.support_ratio: -1}\n    - {name: also_good, resolution.l0: 0.05}\n")
    out = tmp_path / "o"
    p = sweep_cli("run", str(spec), "--out", str(out))
    assert p.returncode == 1
    assert "broken: FAILED" in p.stdout and "1 run(s) failed: broken" in p.stdout
    assert summary(out / "runs" / "good")["status"] == "completed"
    assert summary(out / "runs" / "also_good")["status"] == "completed"
    assert "numerics.support_ratio" in (out / "runs" / "broken.log").read_text()
    # fix the broken run and change another: only those two run again
    spec.write_text(spec.read_text().replace("numerics.support_ratio: -1", "numerics.support_ratio: 3.1").replace("resolution.l0: 0.05", "resolution.l0: 0.06"))
    p = sweep_cli("run", str(spec), "--out", str(out))
    assert p.returncode == 0 and "1 already done, 2 to run" in p.stdout, p.stdout


def test_an_interrupted_run_continues_from_its_checkpoint(tmp_path):
    spec = spill_sweep(tmp_path, "resume", "time.end: 4.0, output.snapshot_interval: 0, output.timeseries_interval: 0, resolution.l0: 0.03")
    out = tmp_path / "o"
    proc = subprocess.Popen([PY, "-m", "cpmflume", "sweep", "run", str(spec), "--out", str(out)], env=PYENV,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    csv = out / "runs" / "base" / "timeseries.csv"
    deadline = time.time() + 120
    while time.time() < deadline and (not csv.exists() or len(csv.read_text().splitlines()) < 40):
        time.sleep(0.2)
    # the runner itself is stopped (Ctrl-C, a time limit): it passes SIGTERM on to the run
    proc.send_signal(signal.SIGTERM)
    log, _ = proc.communicate(timeout=300)
    assert proc.returncode == 1 and "FAILED" not in log, log
    assert "base: stopped, continues from its checkpoint" in log and "stopped with 1 run(s) not done" in log, log
    s = summary(out / "runs" / "base")
    assert s["status"] == "interrupted"
    p = sweep_cli("run", str(spec), "--out", str(out))
    assert p.returncode == 0, p.stdout
    assert "-restart" in (out / "runs" / "base.log").read_text()
    s2 = summary(out / "runs" / "base")
    assert s2["status"] == "completed" and s2["provenance"]["segment"] == 1 and s2["t_end"] == pytest.approx(4.0)


def _allowed_cpus(pid: int) -> set:
    for line in Path("/proc/%d/status" % pid).read_text().splitlines():
        if line.startswith("Cpus_allowed_list:"):
            cpus = set()
            for part in line.split(":")[1].strip().split(","):
                lo, _, hi = part.partition("-")
                cpus.update(range(int(lo), int(hi or lo) + 1))
            return cpus
    return set()


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="needs two cores to tell bound from unbound runs")
def test_parallel_runs_are_not_pinned_to_one_core(tmp_path):
    """Each mpirun binds its rank 0 to core 0, so two runs side by side shared one core (found in
    session 5: each at 50%). The runner must switch binding off itself, whatever the caller's env."""
    spec = spill_sweep(tmp_path, "pin", "time.end: 6.0, output.snapshot_interval: 0, resolution.l0: 0.03",
                       "    - {name: a, numerics.shifting.coefficient: 0.01}\n    - {name: b, numerics.shifting.coefficient: 0.02}\n")
    out = tmp_path / "o"
    env = {k: v for k, v in PYENV.items() if k != "OMPI_MCA_hwloc_base_binding_policy"}
    proc = subprocess.Popen([PY, "-m", "cpmflume", "sweep", "run", str(spec), "--out", str(out), "--parallel", "2"],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    # every reading of each run's allowed cpus, with its time since the run was first seen. At
    # start-up MPI_Init's hardware discovery (hwloc's x86 backend binds the process to each cpu
    # in turn to read its CPUID, then restores the set) pins it for a moment: [0] from 0.05 to
    # 0.21 s in session 23, which made this test fail now and then. The runs are judged from
    # 0.5 s on.
    seen = {}
    deadline = time.time() + 120
    both = None
    while proc.poll() is None and time.time() < deadline and (both is None or time.time() < both + 1.5):
        for cmd in Path("/proc").glob("[0-9]*/cmdline"):
            try:
                argv = cmd.read_bytes().split(b"\0")
                if argv and argv[0].endswith(b"cpm_petsc") and str(out).encode() in b" ".join(argv):
                    pid = int(cmd.parent.name)
                    first = seen.setdefault(pid, [time.time(), []])[0]
                    seen[pid][1].append((round(time.time() - first, 2), sorted(_allowed_cpus(pid))))
            except (OSError, ValueError):
                pass
        if both is None and len(seen) == 2:
            both = time.time()
        time.sleep(0.05)
    log, _ = proc.communicate(timeout=300)
    assert proc.returncode == 0, log
    assert len(seen) == 2, "did not catch both runs running: %s" % seen
    for pid, (_, readings) in seen.items():
        settled = [cpus for t, cpus in readings if t >= 0.5]
        assert len(settled) >= 3, "run %d: too few readings 0.5 s after it started: %s" % (pid, readings)
        assert all(len(cpus) > 1 for cpus in settled), "run %d is pinned: %s" % (pid, readings)


# ------------------------------------------------------------------------------------------------
# Slurm


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def slurm_cluster(tmp_path_factory):
    """A single-node Slurm (munge, slurmctld, slurmd) on this machine, torn down afterwards."""
    missing = [t for t in ("munged", "slurmctld", "slurmd", "sbatch", "squeue") if not shutil.which(t) and not os.path.exists("/usr/sbin/" + t)]
    if missing:
        pytest.skip("Slurm is not installed (%s missing): the Slurm test did NOT run; tools/setup.sh installs slurm-wlm and munge" % ", ".join(missing))
    if os.geteuid() != 0:
        pytest.skip("the single-node Slurm needs root to start slurmd: the Slurm test did NOT run")
    d = tmp_path_factory.mktemp("slurm")
    for sub in ("state", "spool", "log"):
        (d / sub).mkdir()
    host = socket.gethostname().split(".")[0]
    ncpu = os.cpu_count() or 1
    conf = d / "slurm.conf"
    conf.write_text(f"""ClusterName=cpmtest
SlurmctldHost={host}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation={d}/state
SlurmdSpoolDir={d}/spool
SlurmctldPidFile={d}/slurmctld.pid
SlurmdPidFile={d}/slurmd.pid
SlurmctldLogFile={d}/log/slurmctld.log
SlurmdLogFile={d}/log/slurmd.log
SlurmctldPort={_free_port()}
SlurmdPort={_free_port()}
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName={host} CPUs={ncpu} State=UNKNOWN
PartitionName=debug Nodes={host} Default=YES MaxTime=INFINITE State=UP
""")
    env = dict(PYENV, SLURM_CONF=str(conf))
    started_munge = False
    if subprocess.run(["munge", "-n"], capture_output=True).returncode != 0:
        Path("/run/munge").mkdir(exist_ok=True)
        shutil.chown("/run/munge", "munge", "munge")
        subprocess.run(["su", "-s", "/bin/sh", "munge", "-c", "/usr/sbin/munged"], capture_output=True)
        started_munge = True
        time.sleep(1)
    if subprocess.run("munge -n | unmunge", shell=True, capture_output=True).returncode != 0:
        pytest.skip("munge does not start here: the Slurm test did NOT run")
    subprocess.run(["/usr/sbin/slurmctld", "-i"], env=env, capture_output=True)
    subprocess.run(["/usr/sbin/slurmd"], env=env, capture_output=True)
    deadline = time.time() + 60
    ready = False
    while time.time() < deadline and not ready:
        p = subprocess.run(["sinfo", "-h", "-o", "%T"], env=env, capture_output=True, text=True)
        ready = p.returncode == 0 and p.stdout.strip() in ("idle", "mixed")
        time.sleep(0.5)
    if not ready:
        logs = "".join((d / "log" / f).read_text()[-1500:] for f in ("slurmctld.log", "slurmd.log") if (d / "log" / f).exists())
        for pidf in ("slurmd.pid", "slurmctld.pid"):
            if (d / pidf).exists():
                os.kill(int((d / pidf).read_text()), signal.SIGTERM)
        pytest.skip("the single-node Slurm cluster did not come up: the Slurm test did NOT run\n" + logs)
    yield env
    subprocess.run(["scancel", "--user=root"], env=env, capture_output=True)
    for pidf in ("slurmd.pid", "slurmctld.pid"):
        try:
            os.kill(int((d / pidf).read_text()), signal.SIGTERM)
        except (OSError, ValueError):
            pass
    if started_munge:
        subprocess.run(["pkill", "-x", "munged"], capture_output=True)


def test_slurm_job_array_runs_the_sweep(slurm_cluster, tmp_path):
    env = slurm_cluster
    out = tmp_path / "tiny"
    p = subprocess.run([PY, "-m", "cpmflume", "sweep", "slurm", str(CASES / "sweep_tiny.yaml"), "--out", str(out), "--ranks", "1",
                        "--time", "00:10:00", "--partition", "debug", "--submit"], env=env, capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "4 of 4 runs to do" in p.stdout and "submitted job" in p.stdout
    job = p.stdout.split("submitted job ")[1].split()[0]
    script = (out / "slurm" / "array.sh").read_text()
    assert "#SBATCH --ntasks=1" in script and "#SBATCH --time=00:10:00" in script and "#SBATCH --partition=debug" in script
    deadline = time.time() + 600
    while time.time() < deadline:
        q = subprocess.run(["squeue", "-h", "-j", job], env=env, capture_output=True, text=True)
        if q.returncode == 0 and not q.stdout.strip():
            break
        time.sleep(1)
    else:
        pytest.fail("the Slurm array did not finish in 10 min")
    for d in (out / "runs").iterdir():
        if d.is_dir():
            assert summary(d)["status"] == "completed", (out / "slurm").glob("task_*.out")
    assert len([d for d in (out / "runs").iterdir() if d.is_dir()]) == 4
    task_logs = "".join(f.read_text() for f in (out / "slurm").glob("task_*.out"))
    assert task_logs.count(": done (exit 0") == 4
    # the same validity rules: nothing left to submit
    p = subprocess.run([PY, "-m", "cpmflume", "sweep", "slurm", str(CASES / "sweep_tiny.yaml"), "--out", str(out), "--ranks", "1", "--submit"],
                       env=env, capture_output=True, text=True)
    assert p.returncode == 0 and "0 of 4 runs to do" in p.stdout and "submitted" not in p.stdout
