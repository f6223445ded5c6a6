"""The output layer (issue 4): parallel HDF5 snapshots read back by h5py and by an independent
XDMF reader (meshio), run.h5, provenance, the case's output options, and the Python CLI on a
small real run (its MPI parts at 2 ranks)."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from conftest import ENV, EXE, ROOT, run_case

# the fill as generated: the writer's tests compare the initial state bitwise across rank counts,
# and the packed fill agrees across them to round-off only (test_flume.py)
T2 = {"resolution.l0": 0.04, "time.end": 3.0, "output.snapshot_interval": 0.005, "output.timeseries_interval": 0, "numerics.packing.iterations": 0}
PY = "/usr/bin/python3"
PYENV = dict(ENV, PYTHONPATH=str(ROOT / "python"))


def snapshots(run: Path) -> list:
    return sorted((run / "snapshots").glob("snap_*.h5"))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """T2 at l0 = 0.04, 20 steps, on 1, 2 and 3 ranks."""
    base = tmp_path_factory.mktemp("output")
    for n in (1, 2, 3):
        run_case("t2", base / f"np{n}", ranks=n, sets=T2, extra=["-cpm_max_steps", "20"])
    return base


@pytest.mark.parametrize("ranks", [1, 2, 3])
def test_snapshot_round_trip(runs, ranks):
    run = runs / f"np{ranks}"
    summary = json.loads((run / "summary.json").read_text())
    counts = summary["particles"]
    n = counts["fluid"] + counts["wall"] + counts["dummy"]
    files = snapshots(run)
    assert len(files) == 3  # t = 0, 0.005 and 0.01 (every 10 steps of 5e-4 s; the last is the end)
    for f in files:
        with h5py.File(f, "r") as h:
            gid, kind, owner = h["gid"][:], h["kind"][:], h["owner_rank"][:]
            assert h.attrs["n_global"] == n == len(gid)
            # every particle once: the ids are a permutation of 0 .. N-1
            assert np.array_equal(np.sort(gid), np.arange(n))
            assert [int(np.sum(kind == k)) for k in range(3)] == [counts["fluid"], counts["wall"], counts["dummy"]]
            # written in rank order, every rank its slab
            assert np.all(np.diff(owner) >= 0) and set(np.unique(owner)) == set(range(ranks))
            assert np.array_equal(h["vertex_index"][:], np.arange(n))
            assert h["position"].shape == (n, 2) and h["velocity"].shape == (n, 2)
            assert np.all(np.isfinite(h["pressure"][:])) and np.all(h["density"][:] > 0)
    # the initial state is the same particles at the same places whatever the rank count
    with h5py.File(files[0], "r") as h, h5py.File(snapshots(runs / "np1")[0], "r") as h1:
        a, b = np.argsort(h["gid"][:]), np.argsort(h1["gid"][:])
        assert np.array_equal(h["position"][:][a], h1["position"][:][b])
        assert np.array_equal(h["kind"][:][a], h1["kind"][:][b])


@pytest.mark.parametrize("ranks", [1, 3])
def test_xdmf_read_by_meshio(runs, ranks):
    meshio = pytest.importorskip("meshio")
    run = runs / f"np{ranks}"
    files = snapshots(run)
    with meshio.xdmf.TimeSeriesReader(str(run / "snapshots.xmf")) as reader:
        points, cells = reader.read_points_cells()
        assert reader.num_steps == len(files)
        with h5py.File(files[0], "r") as h:
            np.testing.assert_array_equal(points[:, :2], h["position"][:])
        assert cells[0].type == "vertex" and len(cells[0].data) == len(points)
        for k, f in enumerate(files):
            t, point_data, _ = reader.read_data(k)
            with h5py.File(f, "r") as h:
                assert t == pytest.approx(float(h.attrs["time"]), abs=1e-12)
                for name in ("pressure", "velocity", "density", "volume", "kind", "gid", "free_surface", "owner_rank"):
                    np.testing.assert_array_equal(np.asarray(point_data[name]).reshape(h[name].shape), h[name][:])


def test_run_h5_holds_the_time_series_and_metadata(runs):
    run = runs / "np2"
    csv = np.loadtxt(run / "timeseries.csv", delimiter=",", skiprows=1)
    header = (run / "timeseries.csv").read_text().splitlines()[0].split(",")
    with h5py.File(run / "run.h5", "r") as h:
        assert h.attrs["format"] == "cpm-petsc run 1" and h.attrs["status"] == "completed"
        assert sorted(h["timeseries"].keys()) == sorted(header)
        for k, name in enumerate(header):
            col = h["timeseries"][name][:]
            assert len(col) == len(csv) == 21
            np.testing.assert_allclose(col, csv[:, k], rtol=1e-8, atol=1e-12)  # the CSV keeps 9 digits
        assert json.loads(h.attrs["summary"]) == json.loads((run / "summary.json").read_text())
        assert h.attrs["resolved_case"] == (run / "resolved_case.yaml").read_text()


def test_provenance(runs):
    from petsc4py import PETSc

    run = runs / "np3"
    prov = json.loads((run / "summary.json").read_text())["provenance"]
    sha = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    if sha:
        assert prov["git_sha"] in (sha, sha + "-dirty")
    assert prov["ranks"] == 3 and prov["status"] == "completed"
    assert "%d.%d.%d" % PETSc.Sys.getVersion() in prov["petsc"]
    assert prov["hdf5"] == h5py.version.hdf5_version
    assert prov["hypre"] and prov["mpi"].startswith("Open MPI")
    assert prov["started"] <= prov["ended"] and prov["started"].endswith("Z")
    assert prov["ppe_ksp_type"] == "gmres" and prov["ppe_pc_type"] == "hypre"
    assert prov["ppe_operator"] == "stencils"
    # the stencils' storage follows the build's configuration (CMake option CPM_DOUBLE_STENCILS)
    cache = EXE.parent / "CMakeCache.txt"
    if cache.exists():
        double = any(line.strip() in ("CPM_DOUBLE_STENCILS:BOOL=ON", "CPM_DOUBLE_STENCILS:BOOL=TRUE") for line in cache.read_text().splitlines())
        assert prov["stencil_precision"] == ("double" if double else "single")
    else:
        assert prov["stencil_precision"] in ("single", "double")
    # the options actually used: the case's petsc block and the command line's
    assert "-ppe_pc_hypre_boomeramg_strong_threshold 0.5" in prov["petsc_options"]
    assert "-ppe_ksp_error_if_not_converged" in prov["petsc_options"]
    assert "-cpm_max_steps 20" in prov["command_line"]
    with h5py.File(snapshots(run)[-1], "r") as h:
        assert h.attrs["git_sha"] == prov["git_sha"] and h.attrs["ranks"] == "3" and h.attrs["case"] == "t2"
    with h5py.File(run / "run.h5", "r") as h:
        assert json.loads(h.attrs["provenance"]) == prov
    with h5py.File(run / "checkpoint.h5", "r") as h:
        assert h["state"].attrs["case_yaml"] == (run / "resolved_case.yaml").read_text()
        assert h["state"].attrs["git_sha"] == prov["git_sha"]


def test_fields_and_compression_from_the_case(runs, tmp_path):
    run_case("t2", tmp_path, ranks=2, sets=T2 | {"output.fields": "[pressure, gid]", "output.compression": 6},
             extra=["-cpm_max_steps", "20"])
    plain = snapshots(runs / "np2")
    small = snapshots(tmp_path)
    assert len(small) == len(plain)
    for f, g in zip(small, plain):
        with h5py.File(f, "r") as h, h5py.File(g, "r") as h0:
            assert sorted(h.keys()) == ["gid", "position", "pressure", "vertex_index"]
            assert h["pressure"].compression == "gzip" and h["pressure"].compression_opts == 6
            for k in h.keys():  # compression is lossless and the run the same
                assert np.array_equal(h[k][:], h0[k][:]), k
    xmf = (tmp_path / "snapshots.xmf").read_text()
    assert "pressure" in xmf and "velocity" not in xmf


def test_bad_output_options_are_refused(tmp_path):
    proc = run_case("t2", tmp_path / "x", ranks=1, sets={"output.fields": "[pressure, vorticity]"}, check=False)
    assert proc.returncode == 1 and "output.fields[1]" in proc.stderr and "vorticity" in proc.stderr
    proc = run_case("t2", tmp_path / "y", ranks=1, sets={"output.compression": 12}, check=False)
    assert proc.returncode == 1 and "output.compression" in proc.stderr
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()


def cli(*args: str, ranks: int = 0) -> subprocess.CompletedProcess:
    cmd = [PY, "-m", "cpmflume", *args]
    if ranks:
        cmd = ["mpirun", "-n", str(ranks), "--oversubscribe"] + cmd
    return subprocess.run(cmd, env=PYENV, capture_output=True, text=True, timeout=600)


def test_cli_on_a_small_run(runs, tmp_path):
    run = str(runs / "np2")
    p = cli("summary", run, str(runs / "np3"))
    assert p.returncode == 0 and "t2" in p.stdout, p.stderr
    p = cli("plot", run, str(runs / "np3"), "--columns", "g1.eta,seaward.FH", "--out", str(tmp_path / "series.png"))
    assert p.returncode == 0 and (tmp_path / "series.png").stat().st_size > 10000, p.stderr
    for field in ("pressure", "speed", "density", "owner_rank"):
        out = tmp_path / f"snap_{field}.png"
        p = cli("snapshot", run, "--field", field, "--out", str(out))
        assert p.returncode == 0 and out.stat().st_size > 10000, p.stderr
    # two rank counts of the same run agree to solver tolerance (the FAIL side: python/tests)
    p = cli("compare", run, str(runs / "np3"), "--rtol", "1e-6", "--atol", "1e-9")
    assert p.returncode == 0 and "compare: PASS" in p.stdout, p.stdout
    p = cli("compare", run, run, "--rtol", "0")
    assert p.returncode == 0 and "compare: PASS" in p.stdout
    p = cli("movie", run, "--out", str(tmp_path / "m.mp4"), "--frames-dir", str(tmp_path / "frames"))
    assert p.returncode == 0
    assert len(list((tmp_path / "frames").glob("*.png"))) == len(snapshots(runs / "np2"))
    if shutil.which("ffmpeg"):
        assert (tmp_path / "m.mp4").stat().st_size > 0
    else:
        assert "ffmpeg" in p.stdout + p.stderr
    p = cli("snapshot", str(tmp_path / "nope"), "--out", str(tmp_path / "x.png"))
    assert p.returncode == 2 and "nope" in p.stderr


def test_ppe_solver_experiments_on_a_dumped_system(tmp_path):
    """Dump one PPE system with PETSc's viewers and solve it from petsc4py at 2 ranks."""
    A, b = tmp_path / "A.bin", tmp_path / "b.bin"
    run_case("t2", tmp_path / "dump", ranks=2, sets={"resolution.l0": 0.04},
             extra=["-cpm_max_steps", "1", "-ppe_ksp_view_mat", f"binary:{A}", "-ppe_ksp_view_rhs", f"binary:{b}"])
    p = cli("ppe", str(A), str(b), "--solver", "gmres:hypre", "--solver", "bcgs:gamg", "--solver", "gmres:jacobi",
            "--option", "pc_hypre_boomeramg_strong_threshold=0.5", "--rtol", "1e-9", ranks=2)
    assert p.returncode == 0, p.stdout + p.stderr
    lines = [l.split() for l in p.stdout.splitlines() if l.startswith(("gmres", "bcgs"))]
    assert len(lines) == 3
    for row in lines:
        assert row[3] == "CONVERGED_RTOL" and float(row[-1]) < 1e-6
    its = {row[0] + ":" + row[1]: int(row[2]) for row in lines}
    # AMG is the right preconditioner for this Poisson-like system: far fewer iterations than Jacobi
    assert its["gmres:hypre"] * 5 < its["gmres:jacobi"]


def test_pip_install_from_the_repo(tmp_path):
    venv = tmp_path / "venv"
    subprocess.run([PY, "-m", "venv", "--system-site-packages", str(venv)], check=True, capture_output=True)
    pip = subprocess.run([str(venv / "bin" / "pip"), "install", "--no-deps", "--no-build-isolation", "--no-index", str(ROOT / "python")],
                         capture_output=True, text=True)
    assert pip.returncode == 0, pip.stdout + pip.stderr
    env = {k: v for k, v in ENV.items() if k != "PYTHONPATH"}
    p = subprocess.run([str(venv / "bin" / "cpm-post"), "--help"], capture_output=True, text=True, env=env, cwd=tmp_path)
    assert p.returncode == 0 and "snapshot" in p.stdout and "ppe" in p.stdout
    p = subprocess.run([str(venv / "bin" / "python"), "-c", "import cpmflume, cpmflume.run; print(cpmflume.run.__file__)"],
                       capture_output=True, text=True, env=env, cwd=tmp_path)
    assert p.returncode == 0 and str(venv) in p.stdout
