"""Dam break against Martin & Moyce (validation.md section 3), at a = 1 m (PySPH's geometry):
the surge front, the residual column, conservation, and decomposition independence."""
import numpy as np
import pytest
from conftest import run_case

from cpmflume import load_run
from cpmflume.validation import column_height, dam_break_front, front_at

A = 1.0
T_END = 2.6 / np.sqrt(2 * 9.81 / A)  # T = 2.6


@pytest.fixture(scope="module", params=[1, 2], ids=["np1", "np2"])
def dam(request, tmp_path_factory, exe):
    out = tmp_path_factory.mktemp(f"dam_{request.param}")
    run_case("dam_break", out, request.param, {"resolution.l0": 0.04, "time.end": T_END, "output.snapshot_interval": 0})
    return load_run(str(out))


def test_front_runs_ahead_within_the_particle_code_band(dam):
    """Particle codes run ahead of this experiment (its gate and floor hold the front back):
    Koshizuka & Oka's MPS by 7-22%, PySPH's schemes measured here by 12-16%. Measured for ours
    (docs/validation.md): +12% to +16.5% at l0 = 0.04 and 0.02."""
    lead = dam_break_front(dam, A)
    assert set(lead) == {"lead_T1.0", "lead_T1.5", "lead_T2.0", "lead_T2.5"}
    for k, v in lead.items():
        assert 0.05 < v < 0.18, (k, lead)


@pytest.mark.xfail(strict=True, reason="known (docs/validation.md): the lead is 16% at T = 1-1.5, 1 point beyond the 15% target; "
                                      "T = 2 and 2.5 are within it")
def test_front_within_15_percent_of_martin_moyce(dam):
    lead = dam_break_front(dam, A)
    assert all(v < 0.15 for v in lead.values()), lead


def test_column_height_follows_martin_moyce(dam):
    err = column_height(dam, A, at=(1.0, 1.5, 2.0))
    for k, v in err.items():
        assert abs(v) < 0.10, (k, err)


def test_volume_and_walls(dam):
    s = dam.summary
    assert s["status"] == "completed"
    assert s["penetrations"] == 0 and s["removed_particles"] == 0
    assert s["particles"]["fluid_final"] == s["particles"]["fluid"]
    assert np.ptp(dam.series["volume.volume"]) == 0


def test_energy_is_released_not_created(dam):
    """Kinetic energy stays below the potential energy the column has lost (rho g a (2a)^2 / 2 at most)."""
    ke = dam.series["energy.ke"]
    assert ke.max() < 1000 * 9.81 * A * (2 * A) ** 2 / 2
    assert ke[-1] > 0.1 * ke.max()


def test_front_converges(tmp_path, dam, exe):
    """Two resolutions a factor 2 apart agree within 3% (l0 = 0.04 against 0.02) along
    1 <= T <= 2.5. (The front is the single most advanced particle, so it is noisy: 0.04 against
    0.03 differed by up to 3.4% near T = 2.2; docs/validation.md.)"""
    if dam.summary["ranks"] != 1:
        pytest.skip("once is enough")
    out = tmp_path / "fine"
    run_case("dam_break", out, 2, {"resolution.l0": 0.02, "time.end": T_END, "output.snapshot_interval": 0})
    fine = load_run(str(out))
    T = np.linspace(1.0, 2.5, 16)
    coarse_z, fine_z = front_at(dam, A, T), front_at(fine, A, T)
    assert np.max(np.abs(coarse_z - fine_z) / fine_z) < 0.03


def test_one_and_three_ranks_agree(tmp_path, exe):
    """The same dam break on 1 and 3 ranks agrees to solver tolerance (rtol 1e-8) along the run."""
    series = []
    for ranks in (1, 3):
        out = tmp_path / f"np{ranks}"
        run_case("dam_break", out, ranks, {"resolution.l0": 0.04, "time.end": 0.15, "output.snapshot_interval": 0})
        series.append(load_run(str(out)).series)
    a, b = series
    assert np.array_equal(a["step"], b["step"])
    for col in ("front.x", "column.h", "energy.ke"):
        scale = np.abs(a[col]).max()
        assert np.abs(a[col] - b[col]).max() < 1e-6 * scale, col
    # the negative-pressure report sums over the ranks (measured: 7 fluid and 138 wall
    # particle-steps by t = 0.15 s on both, the most negative -1,167 Pa at 0.142 s); a count can
    # differ only where a value within round-off of 0 changes sign, as a wall particle at the
    # waterline may (10% allowed), and the value as the series do (1e-6 of rho g 2a)
    na, nb = (load_run(str(tmp_path / f"np{r}")).summary["negative_pressure"] for r in (1, 3))
    assert na["fluid_particle_steps"] > 0 and na["wall_particle_steps"] > 0, na
    for key in ("fluid_particle_steps", "wall_particle_steps"):
        assert abs(na[key] - nb[key]) <= 2 + 0.1 * na[key], (na, nb)
    assert nb["most_negative_pa"] == pytest.approx(na["most_negative_pa"], abs=1e-6 * 1000 * 9.81 * 2 * A)
    assert nb["most_negative_t"] == pytest.approx(na["most_negative_t"], abs=1e-9)


def test_negative_pressure_is_reported_with_the_clamp_on_and_off(tmp_path, exe):
    """The surge's PPE solution goes negative next to the floor (docs/validation.md section 3);
    summary.json counts it whether numerics.clamp_negative_pressure removes it or lets it act.
    Clamped, no pressure of the last snapshot is negative; unclamped, some fluid pressures are,
    and no more of them than the particle-steps the report counts."""
    runs = {}
    for clamp in ("true", "false"):
        out = tmp_path / f"clamp_{clamp}"
        run_case("dam_break", out, 1, {"resolution.l0": 0.04, "time.end": 0.35, "output.snapshot_interval": 0.35,
                                       "numerics.clamp_negative_pressure": clamp})
        runs[clamp] = load_run(str(out))
    for clamp, run in runs.items():
        rep = run.summary["negative_pressure"]
        assert rep["clamped"] == (clamp == "true"), rep
        assert rep["fluid_particle_steps"] > 0 and rep["most_negative_pa"] < 0, rep
        assert 0 < rep["most_negative_t"] <= 0.35 + 1e-9, rep
        snap = run.snapshot(-1)
        assert float(snap.time) == pytest.approx(0.35)
        rows = snap.kind != 2  # the dummies take their wall's pressure plus a hydrostatic part, counted in neither
        negative = int(np.sum((snap.kind == 0) & (snap.pressure < 0)))
        if clamp == "true":
            assert snap.pressure[rows].min() >= 0, snap.pressure[rows].min()
        else:
            # measured: 5 negative fluid pressures at 0.35 s, 363 fluid particle-steps over the run
            assert 0 < negative <= rep["fluid_particle_steps"], (negative, rep)
            assert snap.pressure[rows].min() >= rep["most_negative_pa"], (snap.pressure[rows].min(), rep)
