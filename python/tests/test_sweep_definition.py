"""Sweep definitions: expansion, deterministic names, commands and clear errors (no runs here)."""
from __future__ import annotations

from pathlib import Path

import pytest

from cpmflume import sweep as sw

ROOT = Path(__file__).resolve().parents[2]


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "s.yaml"
    p.write_text(text)
    return p


def test_paper_section4_is_the_papers_40_cases():
    s = sw.load_sweep(str(ROOT / "cases" / "sweeps" / "paper_section4.yaml"))
    assert len(s.runs) == 40
    names = [r.name for r in s.runs]
    assert names[:5] == ["t4_S1", "t4_S2", "t4_S3", "t4_S4", "t4_S5"] and names[-1] == "t9_S5"
    assert len(set(names)) == 40
    waves = {Path(r.case).stem for r in s.runs}
    assert waves == {"t2", "t3", "t4", "t5", "t6", "t7", "t8", "t9"}
    t2s5 = next(r for r in s.runs if r.name == "t2_S5")
    assert t2s5.sets["seawall.slope"] == "vertical" and t2s5.sets["resolution.l0"] == "0.02"
    assert t2s5.values == {"case": "t2", "seawall.slope": "S5"}
    # the same file expands the same way every time: names and specs are deterministic
    again = sw.load_sweep(str(ROOT / "cases" / "sweeps" / "paper_section4.yaml"))
    assert [(r.name, r.spec_hash()) for r in again.runs] == [(r.name, r.spec_hash()) for r in s.runs]


def test_product_explicit_runs_and_petsc_options(tmp_path):
    case = ROOT / "cases" / "t2.yaml"
    p = write(tmp_path, f"""
sweep:
  name: demo
  case: {case}
  set: {{resolution.l0: 0.02}}
  petsc: {{ppe_ksp_type: gmres}}
  product:
    wave.height: [0.05, 0.06]
    petsc.ppe_ksp_rtol: [1e-6, 1e-8]
  runs:
    - {{name: fine, resolution.l0: 0.01}}
""")
    s = sw.load_sweep(str(p), out=str(tmp_path / "o"))
    # names follow the values as written in the file
    assert [r.name for r in s.runs] == ["height-0.05_ppe_ksp_rtol-1e-6", "height-0.05_ppe_ksp_rtol-1e-8",
                                        "height-0.06_ppe_ksp_rtol-1e-6", "height-0.06_ppe_ksp_rtol-1e-8", "fine"]
    r = s.runs[1]
    cmd = sw.command(s, r, ranks=2)
    assert cmd[:3] == ["mpirun", "-n", "2"] and "-case" in cmd and str(case) in cmd
    assert "wave.height=0.05" in cmd and "-ppe_ksp_rtol" in cmd and cmd[cmd.index("-ppe_ksp_rtol") + 1] == "1e-8"
    assert cmd[cmd.index("-ppe_ksp_type") + 1] == "gmres"
    assert str(tmp_path / "o" / "runs" / r.name) in cmd
    assert s.runs[-1].sets["resolution.l0"] == "0.01"
    assert all(sw.run_state(s, x) == "todo" for x in s.runs)


@pytest.mark.parametrize("body, message", [
    ("sweep: {case: t2.yaml, colour: red}", "sweep.colour: unknown key"),
    ("sweep: {name: 'a b', case: t2.yaml}", "sweep.name"),
    ("sweep: {name: x}", "sweep.case: missing"),
    ("sweep: {case: t2.yaml, product: {wave.height: []}}", "sweep.product.wave.height"),
    ("sweep: {case: nothere.yaml}", "does not exist"),
    ("sweep: {case: t2.yaml, runs: [{name: a}, {name: a}]}", "both named 'a'"),
    ("sweep: {case: t2.yaml, product: {seawall.slope: [{set: {seawall.slope: 1}}]}}", "needs 'name'"),
    ("[1, 2]", "top-level mapping 'sweep:'"),
])
def test_bad_sweeps_name_file_and_key(tmp_path, body, message):
    (tmp_path / "t2.yaml").write_text((ROOT / "cases" / "t2.yaml").read_text())
    p = write(tmp_path, body)
    with pytest.raises(sw.SweepError) as e:
        sw.load_sweep(str(p))
    assert str(p) in str(e.value) and message in str(e.value)


def test_only_runs_the_named_runs_in_the_given_order(tmp_path, monkeypatch):
    s = sw.load_sweep(str(ROOT / "cases" / "sweeps" / "paper_section4.yaml"), out=str(tmp_path / "o"))
    started = []
    monkeypatch.setattr(sw, "execute", lambda sweep, r, ranks, exe, **kw: (started.append(r.name), (0, 1.0))[1])
    res = sw.run_local(s, parallel=1, only=["t3_S5", "t2_S1", "t3_S5", "t9_S2"], report=lambda m: None)
    assert started == ["t3_S5", "t2_S1", "t9_S2"]
    assert set(res) == {"t3_S5", "t2_S1", "t9_S2"}
    with pytest.raises(sw.SweepError, match="no run named t2_S7"):
        sw.run_local(s, only=["t2_S1", "t2_S7"], report=lambda m: None)


def test_study_tables_pivot_waves_by_sections_with_group_means(tmp_path):
    def row(case, slope, h, vr, kr, status="completed"):
        return {"run": "%s_%s" % (case, slope), "case": case, "seawall.slope": slope, "status": status, "h": h, "H": 0.05,
                "overtopping.volume": vr * 0.1, "overtopping.volume_ratio": vr, "overtopping.ke_ratio": kr}

    rows = [row("t4", "0.253333333333", 0.22, 0.20, 0.10), row("t4", "vertical", 0.22, 0.10, 0.04),
            row("t7", "0.253333333333", 0.256, 0.50, 0.30), row("t7", "vertical", 0.256, 0.9, 0.9, status="failed")]
    text = sw.write_study_tables(rows, tmp_path).read_text()
    assert "| wave | h [m] | H [m] | S1 | S5 |" in text
    assert "| T4 | 0.22 | 0.05 | 0.200 | 0.100 |" in text          # the volume-ratio block
    assert "| T7 | 0.256 | 0.05 | 0.500 |  |" in text             # the failed run is an empty cell
    assert "| 0.22 | 2 | 0.150 (0.100 - 0.200) | 0.070 (0.040 - 0.100) |" in text
    assert "| 0.256 | 1 | 0.500 (0.500 - 0.500) | 0.300 (0.300 - 0.300) |" in text


def test_a_run_spec_does_not_depend_on_where_the_repository_is(monkeypatch):
    # the same run in two checkouts: an archive made in one is recognised in the other
    r = dict(sets={"resolution.l0": "0.02"}, petsc={"ppe_ksp_rtol": "1e-8"})
    monkeypatch.setattr(sw, "REPO", Path("/work/main"))
    here = sw.RunSpec("t2_S1", "/work/main/cases/t2.yaml", **r).spec_hash()
    monkeypatch.setattr(sw, "REPO", Path("/tmp/clone"))
    there = sw.RunSpec("t2_S1", "/tmp/clone/cases/t2.yaml", **r).spec_hash()
    assert here == there
    # and it still tells runs apart
    assert sw.RunSpec("t2_S1", "/tmp/clone/cases/t3.yaml", **r).spec_hash() != there
    assert sw.RunSpec("t2_S1", "/tmp/clone/cases/t2.yaml", sets={"resolution.l0": "0.01"}, petsc=r["petsc"]).spec_hash() != there
