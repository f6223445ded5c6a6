"""Parameter sweeps: a base case plus the values to vary, expanded into named runs of cpm_petsc,
run on this machine (``run``) or as a Slurm job array (``slurm``), resumed and aggregated.

A sweep file::

    sweep:
      name: paper_section4
      case: ../t2.yaml             # the base case, relative to the sweep file
      set: {resolution.l0: 0.02}   # overrides common to every run
      petsc: {ppe_ksp_rtol: 1e-8}  # PETSc options common to every run (without '-')
      product:                     # every combination of these axes, in this order
        case: [../t4.yaml, ../t2.yaml]        # axis "case": other base case files
        seawall.slope: [0.25, 0.5, vertical]  # any case key
        petsc.ppe_ksp_rtol: [1e-6, 1e-8]      # a PETSc option
      runs:                        # and/or an explicit list (each a mapping of the same keys)
        - {name: fine, resolution.l0: 0.01}

An axis value may also be a mapping ``{name: T4, set: {...}}`` that sets several keys at once.
Each run is named from its values (``t4_slope-0.25``), deterministically; its output goes to
``<sweep dir>/runs/<name>`` (the sweep dir defaults to ``out/sweeps/<sweep name>``).

A run is *done* when its directory holds ``summary.json`` with status ``completed``, a readable
``run.h5`` and a ``sweep_run.json`` whose spec equals the run's current spec (changing the sweep
definition re-runs the runs it changes). A run that stopped with a checkpoint (a signal, a time
limit) continues from it (``-restart``) instead of starting again. A run is *archived* when
``archive`` copied its outcomes (summary, resolved case, gzipped time series) into another
sweep directory: there it counts as finished without its HDF5 files.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import re
import shlex
import shutil
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from itertools import product as cartesian
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence, Tuple

REPO = Path(__file__).resolve().parents[2]
DEFAULT_EXE = REPO / "build" / "cpm_petsc"
MPI_ENV = {"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1", "OMPI_MCA_rmaps_base_oversubscribe": "1",
           "OMP_NUM_THREADS": "1"}
# Runs side by side on one machine: each mpirun binds its ranks from core 0 up, so two 1-rank runs
# would share core 0 and leave core 1 idle (measured: each at 50% of a core). Not for Slurm, whose
# tasks get cores of their own.
SIDE_BY_SIDE_ENV = {"OMPI_MCA_hwloc_base_binding_policy": "none"}


class SweepError(ValueError):
    """A sweep file that cannot be expanded: the message names the file and the key."""


@dataclass
class RunSpec:
    """One run of a sweep."""

    name: str
    case: str                                   # absolute path of the base case file
    sets: Dict[str, str] = field(default_factory=dict)
    petsc: Dict[str, str] = field(default_factory=dict)
    values: Dict[str, str] = field(default_factory=dict)   # the swept values, for tables

    def spec_hash(self) -> str:
        """What the run computes, independent of where the repository is checked out: the case
        file relative to the repository (absolute only outside it), the overrides, the options."""
        try:
            case = Path(self.case).resolve().relative_to(REPO).as_posix()
        except ValueError:
            case = self.case
        return self._hash(case)

    def legacy_spec_hash(self) -> str:
        """The hash of runs made before session 5, over the absolute case path: still accepted."""
        return self._hash(self.case)

    def _hash(self, case: str) -> str:
        text = json.dumps({"case": case, "set": self.sets, "petsc": self.petsc}, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def args(self, out: Path, restart: Optional[Path] = None) -> List[str]:
        """cpm_petsc arguments (without the executable and mpirun)."""
        a = ["-restart", str(restart)] if restart else ["-case", self.case]
        a += ["-out", str(out)]
        if not restart:
            for k, v in self.sets.items():
                a += ["-set", "%s=%s" % (k, v)]
        else:
            # a continuation keeps its case; only the end time may have been extended since
            if "time.end" in self.sets:
                a += ["-set", "time.end=%s" % self.sets["time.end"]]
        for k, v in self.petsc.items():
            a += ["-" + k] + ([v] if v != "" else [])
        return a


@dataclass
class Sweep:
    name: str
    path: Path
    runs: List[RunSpec]
    out: Path

    def run_dir(self, r: RunSpec) -> Path:
        return self.out / "runs" / r.name


def _text(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, (list, dict)):
        return json.dumps(v)
    return str(v)


def _label(key: str, value: str) -> str:
    short = key.split(".")[-1]
    if key == "case":
        return Path(value).stem
    v = re.sub(r"[^A-Za-z0-9.+-]+", "_", value).strip("_")
    return "%s-%s" % (re.sub(r"[^A-Za-z0-9]+", "_", short), v)


def _apply(key: str, value, run: Dict, where: str, base_dir: Path) -> None:
    """Put one axis value into a run being built: case, petsc.X, a named bundle, or a case key."""
    if isinstance(value, dict):
        if set(value) - {"name", "set", "petsc", "case"} or "name" not in value:
            raise SweepError("%s: a mapping value needs 'name' and may have 'set', 'petsc', 'case'" % where)
        run["labels"].append(re.sub(r"[^A-Za-z0-9.+-]+", "_", str(value["name"])))
        run["values"][key] = str(value["name"])
        if "case" in value:
            run["case"] = str((base_dir / str(value["case"])).resolve())
        for k, v in (value.get("set") or {}).items():
            run["set"][str(k)] = _text(v)
        for k, v in (value.get("petsc") or {}).items():
            run["petsc"][str(k).lstrip("-")] = _text(v)
        return
    text = _text(value)
    if key == "case":
        run["case"] = str((base_dir / text).resolve())
    elif key.startswith("petsc."):
        run["petsc"][key[len("petsc."):].lstrip("-")] = text
    else:
        run["set"][key] = text
    run["labels"].append(_label(key, text))
    run["values"][key] = Path(text).stem if key == "case" else text


def load_sweep(path: str, out: Optional[str] = None) -> Sweep:
    """Read and expand a sweep file (errors name the file and the key)."""
    import yaml

    p = Path(path).resolve()
    try:
        doc = yaml.safe_load(p.read_text())
    except (OSError, yaml.YAMLError) as e:
        raise SweepError("%s: cannot read the sweep: %s" % (path, e))
    if not isinstance(doc, dict) or not isinstance(doc.get("sweep"), dict):
        raise SweepError("%s: expected a top-level mapping 'sweep:'" % path)
    s = doc["sweep"]
    allowed = {"name", "case", "set", "petsc", "product", "runs", "out"}
    unknown = set(s) - allowed
    if unknown:
        raise SweepError("%s: sweep.%s: unknown key (allowed: %s)" % (path, sorted(unknown)[0], ", ".join(sorted(allowed))))
    name = str(s.get("name") or p.stem)
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
        raise SweepError("%s: sweep.name: '%s' may only contain letters, digits, '_', '.', '-'" % (path, name))
    if "case" not in s:
        raise SweepError("%s: sweep.case: missing (the base case file)" % path)
    base_case = (p.parent / str(s["case"])).resolve()
    common_set = {str(k): _text(v) for k, v in (s.get("set") or {}).items()}
    common_petsc = {str(k).lstrip("-"): _text(v) for k, v in (s.get("petsc") or {}).items()}
    combos: List[List[Tuple[str, object, str]]] = []
    prod = s.get("product") or {}
    if not isinstance(prod, dict):
        raise SweepError("%s: sweep.product: expected a mapping of key: [values]" % path)
    axes = []
    for key, values in prod.items():
        if not isinstance(values, list) or not values:
            raise SweepError("%s: sweep.product.%s: expected a non-empty list of values" % (path, key))
        axes.append([(str(key), v, "%s: sweep.product.%s[%d]" % (path, key, i)) for i, v in enumerate(values)])
    if axes:
        combos.extend([list(c) for c in cartesian(*axes)])
    explicit = s.get("runs") or []
    if not isinstance(explicit, list):
        raise SweepError("%s: sweep.runs: expected a list of mappings" % path)
    runs: List[RunSpec] = []

    def build(items: List[Tuple[str, object, str]], forced_name: Optional[str] = None) -> RunSpec:
        run = {"case": str(base_case), "set": dict(common_set), "petsc": dict(common_petsc), "labels": [], "values": {}}
        for key, value, where in items:
            _apply(key, value, run, where, p.parent)
        nm = forced_name or ("_".join(run["labels"]) or "base")
        return RunSpec(nm, run["case"], run["set"], run["petsc"], run["values"])

    for c in combos:
        runs.append(build(c))
    for i, entry in enumerate(explicit):
        if not isinstance(entry, dict):
            raise SweepError("%s: sweep.runs[%d]: expected a mapping" % (path, i))
        items = [(str(k), v, "%s: sweep.runs[%d].%s" % (path, i, k)) for k, v in entry.items() if k != "name"]
        runs.append(build(items, str(entry["name"]) if "name" in entry else None))
    if not runs:
        runs.append(build([]))
    seen: Dict[str, int] = {}
    for r in runs:
        if r.name in seen:
            raise SweepError("%s: two runs are both named '%s' (give explicit runs a 'name')" % (path, r.name))
        seen[r.name] = 1
        if not Path(r.case).exists():
            raise SweepError("%s: run %s: case file %s does not exist" % (path, r.name, r.case))
    out_dir = Path(out) if out else Path(s["out"]) if "out" in s else REPO / "out" / "sweeps" / name
    return Sweep(name, p, runs, out_dir.resolve())


# ------------------------------------------------------------------------------------------------
# state of a run on disk


def run_state(sweep: Sweep, r: RunSpec) -> str:
    """'done', 'archived' (outcomes kept by `archive`, no HDF5), 'resumable' (a checkpoint of
    this spec, not finished), 'failed' or 'todo'."""
    d = sweep.run_dir(r)
    try:
        marker = json.loads((d / "sweep_run.json").read_text())
    except (OSError, ValueError):
        marker = {}
    if not isinstance(marker, dict) or marker.get("spec") not in (r.spec_hash(), r.legacy_spec_hash()):
        return "todo"
    try:
        summary = json.loads((d / "summary.json").read_text())
    except (OSError, ValueError):
        summary = {}
    status = summary.get("status")
    if status == "completed" and _readable_h5(d / "run.h5"):
        return "done"
    if status == "completed" and marker.get("archived") and (d / "timeseries.csv.gz").exists():
        return "archived"
    if (d / "checkpoint.h5").exists() and status in (None, "interrupted") and _readable_h5(d / "checkpoint.h5"):
        return "resumable"
    return "failed" if status == "failed" else "todo"


# An archived run keeps its outcomes (summary, case, time series) but not its HDF5 output: the
# runner skips it and the tables and the accuracy study read it like a finished run.
FINISHED = ("done", "archived")
ARCHIVED_FILES = ("summary.json", "resolved_case.yaml")


def archive(sweep: Sweep, to: Path) -> List[str]:
    """Copy the small outcomes of every finished run into `to` (a sweep directory of its own, e.g.
    in the repository), so that a sweep can be carried on elsewhere and aggregated as a whole.
    Returns the names archived."""
    import gzip

    if Path(to).resolve() == sweep.out.resolve():
        raise SweepError("archive: --to %s is the sweep's own directory; name another" % to)
    names = []
    for r in sweep.runs:
        if run_state(sweep, r) != "done":
            continue
        src, dst = sweep.run_dir(r), Path(to) / "runs" / r.name
        part = dst.with_name(dst.name + ".part")  # a run appears whole or not at all
        shutil.rmtree(part, ignore_errors=True)
        part.mkdir(parents=True)
        for f in ARCHIVED_FILES:
            shutil.copyfile(src / f, part / f)
        with open(src / "timeseries.csv", "rb") as fin, gzip.GzipFile(part / "timeseries.csv.gz", "wb", mtime=0) as fout:
            shutil.copyfileobj(fin, fout)
        marker = json.loads((src / "sweep_run.json").read_text())
        marker.update(spec=r.spec_hash(), archived=True)
        (part / "sweep_run.json").write_text(json.dumps(marker, indent=1))
        shutil.rmtree(dst, ignore_errors=True)
        part.rename(dst)
        names.append(r.name)
    return names


def _readable_h5(path: Path) -> bool:
    import h5py

    try:
        with h5py.File(path, "r") as h:
            return "format" in h.attrs
    except (OSError, ValueError):
        return False


def command(sweep: Sweep, r: RunSpec, ranks: int, exe: Path = DEFAULT_EXE, launcher: Sequence[str] = ("mpirun",)) -> List[str]:
    """The command that runs (or continues) one run."""
    d = sweep.run_dir(r)
    restart = d / "checkpoint.h5" if run_state(sweep, r) == "resumable" else None
    launch = list(launcher)
    if launch and Path(launch[0]).name == "mpirun":
        launch += ["-n", str(ranks)]
    return launch + [str(exe)] + r.args(d, restart) + ["-cpm_monitor", "false"]


def execute(sweep: Sweep, r: RunSpec, ranks: int, exe: Path = DEFAULT_EXE, launcher: Sequence[str] = ("mpirun",),
            env_extra: Optional[Dict[str, str]] = None) -> Tuple[int, float]:
    """Run one run to its end (log in <run dir>.log); returns (exit code, wall seconds)."""
    d = sweep.run_dir(r)
    state = run_state(sweep, r)
    if state in FINISHED:
        return 0, 0.0
    cmd = command(sweep, r, ranks, exe, launcher)
    if state != "resumable" and d.exists():
        # a stale or foreign directory: the run starts clean
        for f in ("summary.json", "checkpoint.h5", "run.h5", "sweep_run.json"):
            (d / f).unlink(missing_ok=True)
    d.mkdir(parents=True, exist_ok=True)
    (d / "sweep_run.json").write_text(json.dumps({"sweep": sweep.name, "name": r.name, "spec": r.spec_hash(), "case": r.case,
                                                  "set": r.sets, "petsc": r.petsc, "values": r.values,
                                                  "command": " ".join(shlex.quote(c) for c in cmd)}, indent=1))
    env = dict(os.environ, **MPI_ENV, **(env_extra or {}))
    t0 = time.time()
    with open(str(d) + ".log", "a") as log:
        log.write("$ %s\n" % " ".join(shlex.quote(c) for c in cmd))
        log.flush()
        if _STOPPING:
            return -1, 0.0
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True)
        _RUNNING.add(proc)
        try:
            rc = proc.wait()
        finally:
            _RUNNING.discard(proc)
    return rc, time.time() - t0


_RUNNING: set = set()
_STOPPING = False


def _forward_stop(signum, frame) -> None:
    """The runner itself is stopped: pass the signal to every running run (each checkpoints and
    stops, so the next `sweep run` continues it) and start nothing new."""
    global _STOPPING
    _STOPPING = True
    for proc in list(_RUNNING):
        signal_session(proc.pid, signal.SIGTERM)


def signal_session(sid: int, sig: int) -> None:
    """Signal every process of a session: mpirun puts each rank in a process group of its own, so
    its group alone would miss the ranks (and mpirun's own forwarding can come too late)."""
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            if int(stat.read_text().rsplit(")", 1)[1].split()[3]) == sid:
                os.kill(int(stat.parent.name), sig)
        except (OSError, ValueError, IndexError):
            pass


def _fmt_time(s: float) -> str:
    s = max(0, int(round(s)))
    return "%02d:%02d:%02d" % (s // 3600, s // 60 % 60, s % 60)


def run_local(sweep: Sweep, ranks: int = 1, parallel: int = 1, exe: Path = DEFAULT_EXE,
              report: Callable[[str], None] = print, only: Optional[Sequence[str]] = None) -> Dict[str, str]:
    """Run every run not yet done, `parallel` at a time with `ranks` ranks each. A failed run is
    reported and the others go on. Returns {name: final state}."""
    runs = sweep.runs
    if only:
        # in the caller's order: --only is also how a user says which runs come first
        by_name = {r.name: r for r in sweep.runs}
        unknown = [n for n in only if n not in by_name]
        if unknown:
            raise SweepError("--only: no run named %s in sweep %s (runs: %s ... %s)"
                             % (", ".join(unknown), sweep.name, sweep.runs[0].name, sweep.runs[-1].name))
        runs = [by_name[n] for n in dict.fromkeys(only)]
    pending = [r for r in runs if run_state(sweep, r) not in FINISHED]
    n_done0 = len(runs) - len(pending)
    report("sweep %s: %d runs, %d already done, %d to run (%d at a time, %d rank(s) each) in %s"
           % (sweep.name, len(runs), n_done0, len(pending), parallel, ranks, sweep.out))
    results: Dict[str, str] = {r.name: run_state(sweep, r) for r in runs if r not in pending}
    global _STOPPING
    _STOPPING = False
    previous = {sig: signal.signal(sig, _forward_stop) for sig in (signal.SIGTERM, signal.SIGINT)}
    # a caller's own binding policy wins; otherwise runs side by side must not share core 0
    extra = {k: v for k, v in SIDE_BY_SIDE_ENV.items() if k not in os.environ} if parallel > 1 else {}
    walls: List[float] = []
    failed: List[str] = []
    stopped: List[str] = []
    try:
        _run_pool(sweep, pending, ranks, parallel, exe, extra, report, results, walls, failed, stopped, len(runs))
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    if failed:
        report("sweep %s: %d run(s) failed: %s" % (sweep.name, len(failed), ", ".join(failed)))
    if stopped:
        report("sweep %s: stopped with %d run(s) not done; the same command continues it" % (sweep.name, len(stopped)))
    return results


def _run_pool(sweep: Sweep, pending: List[RunSpec], ranks: int, parallel: int, exe: Path, extra: Dict[str, str],
              report: Callable[[str], None], results: Dict[str, str], walls: List[float], failed: List[str],
              stopped: List[str], n_runs: int) -> None:
    with ThreadPoolExecutor(max_workers=max(1, parallel)) as pool:
        futures = {pool.submit(execute, sweep, r, ranks, exe, env_extra=extra): r for r in pending}
        for k, fut in enumerate(as_completed(futures), 1):
            r = futures[fut]
            try:
                rc, wall = fut.result()
            except Exception as e:  # an OS error starting it: isolated like a failed run
                rc, wall = -1, 0.0
                report("  %s: could not run: %s" % (r.name, e))
            state = run_state(sweep, r)
            results[r.name] = state
            if _STOPPING and state in ("resumable", "todo"):
                # stopped, not failed: a started run checkpointed (or had not reached its first
                # checkpoint and starts again), the rest never began
                stopped.append(r.name)
                how = {"resumable": "stopped, continues from its checkpoint", "todo": "stopped before its first checkpoint: starts again"}
                report("  %s: %s" % (r.name, how[state] if wall > 0 else "not started"))
                continue
            walls.append(wall)
            if state != "done":
                failed.append(r.name)
            # the runs still to go at the mean wall time of the finished ones, `parallel` at a time
            # (elapsed / finished would count a batch of parallel runs as one)
            left = len(pending) - k
            eta = sum(walls) / len(walls) * math.ceil(left / max(1, parallel))
            n_done = sum(1 for v in results.values() if v in FINISHED)  # the ones finished before included
            report("[%d/%d done, %d failed] %s: %s (exit %d, %.1f s)  ETA %s"
                   % (n_done, n_runs, len(failed), r.name, "ok" if state == "done" else "FAILED, see " +
                      str(sweep.run_dir(r)) + ".log", rc, wall, _fmt_time(eta)))


# ------------------------------------------------------------------------------------------------
# Slurm


def slurm_script(sweep: Sweep, ranks: int, time_limit: str, partition: Optional[str], exe: Path = DEFAULT_EXE,
                 python: str = sys.executable, extra: Sequence[str] = ()) -> Tuple[Path, List[int]]:
    """Write <sweep dir>/slurm/array.sh for the runs not done; returns (script, array indices)."""
    todo = [i for i, r in enumerate(sweep.runs) if run_state(sweep, r) not in FINISHED]
    sdir = sweep.out / "slurm"
    sdir.mkdir(parents=True, exist_ok=True)
    lines = ["#!/bin/bash",
             "#SBATCH --job-name=%s" % sweep.name,
             "#SBATCH --ntasks=%d" % ranks,
             "#SBATCH --time=%s" % time_limit,
             "#SBATCH --output=%s/task_%%a.out" % sdir,
             # two minutes before the limit the run checkpoints; a resubmission continues it
             "#SBATCH --signal=TERM@120"]
    if partition:
        lines.append("#SBATCH --partition=%s" % partition)
    lines += ["#SBATCH %s" % e for e in extra]
    lines += ["export " + " ".join("%s=%s" % kv for kv in MPI_ENV.items()),
              "export PYTHONPATH=%s${PYTHONPATH:+:$PYTHONPATH}" % shlex.quote(str(REPO / "python")),
              "exec %s -m cpmflume sweep task %s --out %s --index $SLURM_ARRAY_TASK_ID --ranks %d --exe %s"
              % (shlex.quote(python), shlex.quote(str(sweep.path)), shlex.quote(str(sweep.out)), ranks, shlex.quote(str(exe)))]
    script = sdir / "array.sh"
    script.write_text("\n".join(lines) + "\n")
    script.chmod(0o755)
    return script, todo


def submit_slurm(script: Path, indices: Sequence[int], max_parallel: Optional[int] = None) -> str:
    """sbatch the array over `indices`; returns the job id."""
    spec = ",".join(str(i) for i in indices) + ("%%%d" % max_parallel if max_parallel else "")
    out = subprocess.run(["sbatch", "--parsable", "--array=" + spec, str(script)], capture_output=True, text=True)
    if out.returncode != 0:
        raise SweepError("sbatch failed: %s" % (out.stderr.strip() or out.stdout.strip()))
    return out.stdout.strip().split(";")[0]


# ------------------------------------------------------------------------------------------------
# aggregation


def collect(sweep: Sweep) -> List[Dict[str, object]]:
    """One row per run: its swept values, status, and the headline numbers of its summary."""
    from .run import wall_time

    rows = []
    for r in sweep.runs:
        d = sweep.run_dir(r)
        row: Dict[str, object] = {"run": r.name, **r.values, "state": run_state(sweep, r)}
        try:
            s = json.loads((d / "summary.json").read_text())
        except (OSError, ValueError):
            rows.append(row)
            continue
        res = s.get("results", {})
        wave = s.get("wave", {})
        row.update({"status": s.get("status"), "l0": s.get("l0"), "ranks": s.get("ranks"), "steps": s.get("steps"),
                    "wall_s": wall_time(s),
                    "particles": sum(s.get("particles", {}).get(k, 0) for k in ("fluid", "wall", "dummy")),
                    "H": wave.get("H"), "h": wave.get("h"), "bulge_volume": wave.get("bulge_volume"), "bulge_ke": wave.get("bulge_ke")})
        # the overtopping probe, whatever its name: the one whose outcomes include t_ke_max
        probe = next((k[: -len(".t_ke_max")] for k in res if k.endswith(".t_ke_max")), "overtopping")
        for q in ("volume", "ke", "ke_density", "volume_ratio", "ke_ratio"):
            row["overtopping." + q] = res.get(probe + "." + q)
        row["core_hours"] = (row["wall_s"] or 0) * (row["ranks"] or 0) / 3600.0
        rows.append(row)
    return rows


def write_tables(rows: List[Dict[str, object]], out_dir: Path) -> Tuple[Path, Path]:
    """rows -> table.csv and table.md in out_dir."""
    import csv

    out_dir.mkdir(parents=True, exist_ok=True)
    cols: List[str] = []
    for row in rows:
        cols += [k for k in row if k not in cols]
    csv_path, md_path = out_dir / "table.csv", out_dir / "table.md"
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        for row in rows:
            w.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in cols})

    def cell(v) -> str:
        if v is None:
            return ""
        if isinstance(v, float):
            return "%.4g" % v
        return str(v)

    md = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    md += ["| " + " | ".join(cell(row.get(k)) for k in cols) + " |" for row in rows]
    md_path.write_text("\n".join(md) + "\n")
    return csv_path, md_path


def write_study_tables(rows: List[Dict[str, object]], out_dir: Path, case_key: str = "case", section_key: str = "seawall.slope") -> Path:
    """The paper's Table 2 layout (waves as rows, sections as columns) for the overtopping volume
    and the two ratios to the bulge, with the mean ratio of each wave group (waves of the same
    depth h) over the sections: study.md in out_dir. A run not completed is an empty cell."""
    ok = [r for r in rows if r.get("status") == "completed" and r.get("overtopping.volume") is not None]
    cases = list(dict.fromkeys(str(r.get(case_key)) for r in rows))
    sections = sorted(dict.fromkeys(_section(r.get(section_key)) for r in rows))
    cell = {(str(r.get(case_key)), _section(r.get(section_key))): r for r in ok}
    lines = []
    for key, title, fmt in (("overtopping.volume", "Overtopping volume [m^3/m]", "%.4f"),
                            ("overtopping.volume_ratio", "Overtopping volume / bulge volume", "%.3f"),
                            ("overtopping.ke_ratio", "Overtopping KE / bulge KE", "%.3f")):
        lines += ["### " + title, "", "| wave | h [m] | H [m] | " + " | ".join(sections) + " |", "|---|---|---|" + "---|" * len(sections)]
        for c in cases:
            any_row = next((r for r in ok if str(r.get(case_key)) == c), {})
            vals = [fmt % float(cell[(c, sec)][key]) if (c, sec) in cell and cell[(c, sec)].get(key) is not None else "" for sec in sections]
            lines.append("| %s | %s | %s | %s |" % (c.upper(), any_row.get("h", ""), any_row.get("H", ""), " | ".join(vals)))
        lines.append("")
    lines += ["### Group means over the sections", "", "| depth h [m] | runs | V / V_bulge mean (min - max) | KE / KE_bulge mean (min - max) |", "|---|---|---|---|"]
    for h in sorted({r.get("h") for r in ok if r.get("h") is not None}):
        grp = [r for r in ok if r.get("h") == h]
        parts = []
        for key in ("overtopping.volume_ratio", "overtopping.ke_ratio"):
            v = [float(r[key]) for r in grp if r.get(key) is not None]
            parts.append("%.3f (%.3f - %.3f)" % (sum(v) / len(v), min(v), max(v)) if v else "")
        lines.append("| %s | %d | %s | %s |" % (h, len(grp), parts[0], parts[1]))
    path = out_dir / "study.md"
    out_dir.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    return path


SECTION_NAMES = {"0.25": "S1", "0.253333333333": "S1", "0.5": "S2", "1": "S3", "1.0": "S3", "2": "S4", "2.0": "S4", "vertical": "S5"}


def _section(v: object) -> str:
    return SECTION_NAMES.get(str(v), str(v))


def plot_study(rows: List[Dict[str, object]], out_dir: Path, case_key: str = "case", section_key: str = "seawall.slope") -> List[Path]:
    """The CPM paper's section 4 figures from a waves x sections sweep: overtopping volume per case
    and section (Fig. 10), volume normalised by S1 against the section (Fig. 11), volume / bulge
    volume (Fig. 12), overtopping KE (Fig. 13), KE / bulge KE (Fig. 14) and KE density (Fig. 15).
    Runs that did not complete are left out (and listed in the table)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    ok = [r for r in rows if r.get("status") == "completed" and r.get("overtopping.volume") is not None]
    if not ok:
        return []
    cases = list(dict.fromkeys(str(r.get(case_key)) for r in ok))
    sections = sorted(dict.fromkeys(_section(r.get(section_key)) for r in ok))
    out_dir.mkdir(parents=True, exist_ok=True)

    def value(case: str, sec: str, key: str) -> float:
        for r in ok:
            if str(r.get(case_key)) == case and _section(r.get(section_key)) == sec and r.get(key) is not None:
                return float(r[key])
        return float("nan")

    written = []

    def bars(key: str, ylabel: str, fname: str, title: str, scale: float = 1.0) -> None:
        fig, ax = plt.subplots(figsize=(9, 4.5))
        w = 0.8 / max(1, len(sections))
        x = np.arange(len(cases))
        for k, sec in enumerate(sections):
            ax.bar(x + (k - (len(sections) - 1) / 2) * w, [scale * value(c, sec, key) for c in cases], w, label=sec)
        ax.set_xticks(x)
        ax.set_xticklabels([c.upper() for c in cases])
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        ax.legend(title="section", fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0))  # outside: bars reach the top
        ax.grid(axis="y", alpha=0.3)
        fig.tight_layout()
        fig.savefig(out_dir / fname, dpi=120)
        plt.close(fig)
        written.append(out_dir / fname)

    bars("overtopping.volume", "overtopping volume [m^3/m]", "fig10_volume.png", "Overtopping volume per wave and section (CPM paper Fig. 10)")
    bars("overtopping.volume_ratio", "V / V_bulge", "fig12_volume_ratio.png", "Overtopping volume over the incident bulge volume (Fig. 12)")
    bars("overtopping.ke", "overtopping KE [J/m]", "fig13_ke.png", "Overtopping kinetic energy (Fig. 13)")
    bars("overtopping.ke_ratio", "KE / KE_bulge", "fig14_ke_ratio.png", "Overtopping KE over the incident bulge KE (Fig. 14)")
    bars("overtopping.ke_density", "KE density [J/m^3]", "fig15_ke_density.png", "Mean KE density of the overtopped water (Fig. 15)")
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for c in cases:
        v1 = value(c, "S1", "overtopping.volume")
        ax.plot(sections, [value(c, s, "overtopping.volume") / v1 if v1 > 0 else np.nan for s in sections], "o-", label=c.upper())
    ax.set_xlabel("seaward section (S1 = 0.25 ... S5 = vertical)")
    ax.set_ylabel("V / V(S1)")
    ax.set_title("Overtopping volume normalised by S1 (Fig. 11)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    fig.tight_layout()
    fig.savefig(out_dir / "fig11_volume_vs_S1.png", dpi=120)
    plt.close(fig)
    written.append(out_dir / "fig11_volume_vs_S1.png")
    return written


def accuracy_vs_cost(sweep: Sweep, reference: str, columns: Sequence[str], time_column: str = "t",
                     window: Optional[float] = None) -> List[Dict[str, object]]:
    """Each completed run against the reference run: per column the relative L2 difference of the
    time series (the run interpolated onto the reference's times, over their common span), the
    relative difference of the peak and, for window > 0, of the peak of the `window`-second moving
    average (an impact spike is run-to-run noise, its windowed peak is not: docs/accuracy-vs-cost.md);
    with the run's cost: particle-steps (independent of the machine's load), wall time and
    core-hours. The reference is a run of the sweep, or the directory of a finished run elsewhere
    (another sweep's run with the same case and settings but for the one choice studied)."""
    import numpy as np

    from .run import load_run, wall_time
    from .seawall import PEAK_WINDOW, windowed_peak

    window = PEAK_WINDOW if window is None else window

    names = [r.name for r in sweep.runs]
    if reference in names:
        ref = load_run(str(sweep.run_dir(sweep.runs[names.index(reference)])))
    elif (Path(reference) / "summary.json").is_file():
        ref = load_run(reference)
    else:
        raise SweepError("%s: the reference '%s' is neither a run of the sweep (runs: %s) nor a run directory with a summary.json"
                         % (sweep.path, reference, ", ".join(names)))
    missing = [c for c in list(columns) + [time_column] if c not in ref.series]
    if missing:
        raise SweepError("reference run %s has no column %s" % (reference, ", ".join(missing)))
    tr = ref.series[time_column]
    rows = []
    for r in sweep.runs:
        state = run_state(sweep, r)
        if state not in FINISHED:
            rows.append({"run": r.name, **r.values, "state": state})
            continue
        run = load_run(str(sweep.run_dir(r)))
        s = run.summary
        wall = wall_time(s, 0.0)
        particles = sum(s["particles"].get(k, 0) for k in ("fluid", "wall", "dummy"))
        row: Dict[str, object] = {"run": r.name, **r.values, "state": state, "l0": s.get("l0"), "steps": s.get("steps"),
                                  "particles": particles, "particle_steps": particles * int(s.get("steps") or 0),
                                  "ppe_iterations": int(round(s.get("ppe", {}).get("mean_iterations", 0) * int(s.get("steps") or 0))),
                                  "wall_s": wall, "core_hours": wall * s.get("ranks", 1) / 3600.0}
        t = run.series.get(time_column)
        wkey = ".peak%sms_err" % ("%g" % (1000.0 * window)).replace(".", "p")  # 12.5 ms: peak12p5ms, as seawall's keys
        for c in columns:
            if t is None or c not in run.series:
                row[c + ".rel_l2"] = row[c + ".peak_err"] = None
                if window > 0:
                    row[c + wkey] = None
                continue
            inside = (tr >= t[0]) & (tr <= t[-1])
            a = ref.series[c][inside]
            b = np.interp(tr[inside], t, run.series[c])
            na = float(np.linalg.norm(a))
            row[c + ".rel_l2"] = float(np.linalg.norm(a - b)) / na if na > 0 else float("nan")
            pa = float(np.max(ref.series[c]))
            row[c + ".peak_err"] = (float(np.max(run.series[c])) - pa) / abs(pa) if pa != 0 else float("nan")
            if window > 0:
                wa = windowed_peak(tr, ref.series[c], window)
                row[c + wkey] = (windowed_peak(t, run.series[c], window) - wa) / abs(wa) if wa != 0 else float("nan")
        rows.append(row)
    return rows


#: the cost axes of plot_pareto: wall-clock core-hours, or counts that the machine's load does not change
COSTS = {"core_hours": "core-hours", "particle_steps": "particle-steps", "ppe_iterations": "PPE iterations (all steps)"}


def plot_pareto(rows: List[Dict[str, object]], columns: Sequence[str], out: Path, reference: str, cost: str = "core_hours") -> Path:
    """Error (relative L2 against the reference) against a cost (COSTS), one panel per column."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    done = [r for r in rows if r.get("state") in FINISHED and r["run"] != reference]
    fig, axes = plt.subplots(1, len(columns), figsize=(5.5 * len(columns), 4.5), squeeze=False)
    for ax, c in zip(axes[0], columns):
        import math

        vals = [(float(r[cost]), float(r[c + ".rel_l2"]), r["run"]) for r in done if r.get(c + ".rel_l2") is not None]
        # a log axis cannot show an exact match (0) or an undefined error (NaN): listed instead
        pts = [v for v in vals if math.isfinite(v[1]) and v[1] > 0 and v[0] > 0]
        off = [v[2] for v in vals if v not in pts]
        if off:
            ax.set_title("not shown (error 0 or undefined): " + ", ".join(off), fontsize=7)
        for x, y, name in pts:
            ax.plot(x, y, "o", color="C0")
            ax.annotate(name, (x, y), fontsize=7, xytext=(3, 3), textcoords="offset points")
        front, best = [], float("inf")
        for x, y, _ in sorted(pts):
            if y < best:
                front.append((x, y))
                best = y
        if front:
            ax.plot(*zip(*front), "-", color="C1", label="Pareto front")
            ax.legend(fontsize=8)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(COSTS[cost])
        ax.set_ylabel("relative L2 error of %s vs %s" % (c, reference))
        ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out
