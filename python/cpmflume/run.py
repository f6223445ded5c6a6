"""Load a cpm-petsc output directory: summary.json, timeseries.csv, resolved case and snapshots."""
from __future__ import annotations

import csv
import glob
import json
import os
from dataclasses import dataclass, field
from typing import Dict, List

import numpy as np


@dataclass
class Snapshot:
    """One particle snapshot (owned particles of every rank, in rank order)."""

    time: float
    step: int
    position: np.ndarray
    velocity: np.ndarray
    pressure: np.ndarray
    kind: np.ndarray
    gid: np.ndarray
    free_surface: np.ndarray
    owner_rank: np.ndarray

    @property
    def fluid(self) -> np.ndarray:
        return self.kind == 0


@dataclass
class Run:
    """A run directory. `series` maps column names of timeseries.csv to arrays."""

    path: str
    summary: Dict
    series: Dict[str, np.ndarray]
    case: Dict = field(default_factory=dict)

    def snapshot_files(self) -> List[str]:
        return sorted(glob.glob(os.path.join(self.path, "snapshots", "snap_*.h5")))

    def snapshot(self, index: int = -1) -> Snapshot:
        return read_snapshot(self.snapshot_files()[index])


def read_snapshot(path: str) -> Snapshot:
    import h5py

    with h5py.File(path, "r") as h:
        return Snapshot(
            time=float(h.attrs["time"]),
            step=int(h.attrs["step"]),
            position=h["position"][:],
            velocity=h["velocity"][:],
            pressure=h["pressure"][:],
            kind=h["kind"][:],
            gid=h["gid"][:],
            free_surface=h["free_surface"][:],
            owner_rank=h["owner_rank"][:],
        )


def read_series(path: str) -> Dict[str, np.ndarray]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float) if len(rows) > 1 else np.zeros((0, len(rows[0])))
    return {name: data[:, k] for k, name in enumerate(header)}


def load_run(path: str) -> Run:
    """Load a run directory written by cpm_petsc."""
    with open(os.path.join(path, "summary.json")) as f:
        summary = json.load(f)
    series = read_series(os.path.join(path, "timeseries.csv"))
    case = {}
    resolved = os.path.join(path, "resolved_case.yaml")
    if os.path.exists(resolved):
        import yaml

        with open(resolved) as f:
            case = yaml.safe_load(f)
    return Run(path=path, summary=summary, series=series, case=case)
