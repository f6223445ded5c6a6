"""Load a cpm-petsc output directory: summary.json, the time series (run.h5, or timeseries.csv),
the resolved case, provenance and the particle snapshots."""
from __future__ import annotations

import csv
import glob
import json
import os
from dataclasses import dataclass, field
from typing import Dict, List, Optional

import numpy as np


@dataclass
class Snapshot:
    """One particle snapshot (owned particles of every rank, in rank order).

    Fields the run did not write (``output.fields``) are None; ``position`` is always there.
    """

    time: float
    step: int
    position: np.ndarray
    velocity: Optional[np.ndarray] = None
    pressure: Optional[np.ndarray] = None
    kind: Optional[np.ndarray] = None
    gid: Optional[np.ndarray] = None
    free_surface: Optional[np.ndarray] = None
    owner_rank: Optional[np.ndarray] = None
    density: Optional[np.ndarray] = None
    volume: Optional[np.ndarray] = None
    attrs: Dict[str, object] = field(default_factory=dict)

    @property
    def fluid(self) -> np.ndarray:
        if self.kind is None:
            raise ValueError("this snapshot has no 'kind' field (output.fields)")
        return self.kind == 0

    def field(self, name: str) -> np.ndarray:
        """A per-particle field by name: a dataset, or 'speed', 'u', 'v', 'x', 'y'."""
        derived = {"x": lambda: self.position[:, 0], "y": lambda: self.position[:, 1]}
        if self.velocity is not None:
            derived.update(u=lambda: self.velocity[:, 0], v=lambda: self.velocity[:, 1],
                           speed=lambda: np.hypot(self.velocity[:, 0], self.velocity[:, 1]))
        if name in derived:
            return derived[name]()
        value = getattr(self, name, None) if name in SNAPSHOT_DATASETS else None
        if value is None:
            raise ValueError("field '%s' is not in this snapshot (has: %s)" % (name, ", ".join(self.available())))
        return value

    def available(self) -> List[str]:
        names = [n for n in SNAPSHOT_DATASETS if getattr(self, n) is not None]
        return names + (["speed", "u", "v"] if self.velocity is not None else []) + ["x", "y"]


SNAPSHOT_DATASETS = ("position", "velocity", "pressure", "density", "volume", "kind", "gid", "free_surface", "owner_rank")


@dataclass
class Run:
    """A run directory. ``series`` maps time series column names to arrays (full precision from
    run.h5 when it is there, else timeseries.csv); ``provenance`` is what produced the run."""

    path: str
    summary: Dict
    series: Dict[str, np.ndarray]
    case: Dict = field(default_factory=dict)
    provenance: Dict = field(default_factory=dict)

    def snapshot_files(self) -> List[str]:
        return sorted(glob.glob(os.path.join(self.path, "snapshots", "snap_*.h5")))

    def snapshot(self, index: int = -1) -> Snapshot:
        return read_snapshot(self.snapshot_files()[index])


def read_snapshot(path: str) -> Snapshot:
    import h5py

    with h5py.File(path, "r") as h:
        data = {n: h[n][:] for n in SNAPSHOT_DATASETS if n in h}
        attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in h.attrs.items()}
        return Snapshot(time=float(h.attrs["time"]), step=int(h.attrs["step"]), attrs=attrs, **data)


def read_run_h5(path: str) -> Dict[str, np.ndarray]:
    """The /timeseries group of run.h5, in timeseries.csv's column order when the CSV is there."""
    import h5py

    with h5py.File(path, "r") as h:
        series = {k: h["timeseries"][k][:] for k in h["timeseries"].keys()}
    csv_path = os.path.join(os.path.dirname(path), "timeseries.csv")
    if os.path.exists(csv_path):
        with open(csv_path, newline="") as f:
            header = next(csv.reader(f), [])
        series = {k: series[k] for k in header if k in series} | {k: v for k, v in series.items() if k not in header}
    return series


def read_series(path: str) -> Dict[str, np.ndarray]:
    """timeseries.csv, or the timeseries.csv.gz of an archived run (`sweep archive`)."""
    if not os.path.exists(path) and os.path.exists(path + ".gz"):
        import gzip

        with gzip.open(path + ".gz", "rt", newline="") as f:
            rows = list(csv.reader(f))
    else:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float) if len(rows) > 1 else np.zeros((0, len(rows[0])))
    return {name: data[:, k] for k, name in enumerate(header)}


def wall_time(summary: Dict, default: Optional[float] = None) -> Optional[float]:
    """A run's wall time over all its segments: a restarted run's summary times its last segment
    alone in wall_time_s, and all of them in wall_time_total_s (absent before restarts existed)."""
    return summary.get("wall_time_total_s", summary.get("wall_time_s", default))


def load_run(path: str) -> Run:
    """Load a run directory written by cpm_petsc."""
    with open(os.path.join(path, "summary.json")) as f:
        summary = json.load(f)
    h5 = os.path.join(path, "run.h5")
    series = read_run_h5(h5) if os.path.exists(h5) else read_series(os.path.join(path, "timeseries.csv"))
    case = {}
    resolved = os.path.join(path, "resolved_case.yaml")
    if os.path.exists(resolved):
        import yaml

        with open(resolved) as f:
            case = yaml.safe_load(f)
    return Run(path=path, summary=summary, series=series, case=case, provenance=summary.get("provenance", {}))
