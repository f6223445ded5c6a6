"""The numerical wave flume (issue 3): paddle, still water on the seawall, probes and accounting.

Each test runs the real executable on a shipped case at a coarse setting."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from conftest import ROOT, run_case
from cpmflume.run import load_run

G = 9.81
CASES = ROOT / "tests" / "e2e" / "cases"


def goring_position(t: np.ndarray, H: float, h: float) -> np.ndarray:
    """Goring's paddle from its ODE d xi/dt = c eta/(h + eta), integrated independently (RK4)."""
    k = math.sqrt(3 * H / (4 * h ** 3))
    c = math.sqrt(G * (h + H))
    T = 2 / (k * c) * (3.8 + H / h)
    S = math.sqrt(16 * H * h / 3)

    def rate(tt: float, xi: float) -> float:
        eta = H / math.cosh(k * (xi - 0.5 * S - c * (tt - 0.5 * T))) ** 2
        return c * eta / (h + eta)

    # xi(0) = 0 up to the 0.05% residual of the tanh profile, which the solver spreads over the stroke
    n = 20000
    ts = np.linspace(0, T, n + 1)
    xs = np.zeros(n + 1)
    dt = T / n
    for i in range(n):
        a = ts[i]
        x = xs[i]
        k1 = rate(a, x)
        k2 = rate(a + dt / 2, x + dt / 2 * k1)
        k3 = rate(a + dt / 2, x + dt / 2 * k2)
        k4 = rate(a + dt, x + dt * k3)
        xs[i + 1] = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    xs *= S / xs[-1]
    return np.interp(np.clip(t, 0, T), ts, xs)


@pytest.fixture(scope="module")
def t2_coarse(tmp_path_factory, exe):
    """T2 at l0 = 0.02 until the crest has passed g1 (x = 5.9, t = 4.61 s)."""
    out = tmp_path_factory.mktemp("t2_coarse")
    run_case("t2", out, ranks=2, sets={"resolution.l0": 0.02, "time.dt": 2e-3, "time.end": 5.6, "output.snapshot_interval": 0})
    return load_run(str(out))


def test_paddle_moves_on_goring_trajectory(t2_coarse):
    s = t2_coarse.series
    H, h = 0.0638, 0.22
    ref = goring_position(s["t"], H, h)
    # The tanh profile leaves a residual of S/2 (1 - tanh(3.8 + H/h)) at each end of the stroke;
    # the solver spreads it linearly, the reference scales the ODE solution: they may differ by
    # that much and no more.
    S = math.sqrt(16 * H * h / 3)
    bound = 0.5 * S * (1 - math.tanh(3.8 + H / h))
    assert np.max(np.abs(s["paddle.x"] - ref)) < bound, "paddle off the closed form"
    assert abs(s["paddle.x"][-1] - math.sqrt(16 * 0.0638 * 0.22 / 3)) < 1e-9  # the full stroke


def test_paddle_wave_reaches_g1_with_the_target_height(t2_coarse):
    s = t2_coarse.series
    summ = t2_coarse.summary
    eta = s["g1.eta"]
    i = int(np.argmax(eta))
    t_theory = summ["wave"]["time_origin"]
    # at l0 = 0.02 there are only 3 particles across H: the measured crest is resolution-limited
    # (docs/seawall.md gives the height at finer l0); arrival is a property of the celerity
    assert 0.85 * 0.0638 < eta[i] < 1.08 * 0.0638, f"crest at g1 {eta[i]:.4f} m, target 0.0638"
    assert abs(s["t"][i] - t_theory) < 0.15, f"crest at g1 at t = {s['t'][i]:.3f} s, theory {t_theory:.3f} s"
    assert abs(s["t_lab"][i]) < 0.15


def test_flume_conserves_particles_and_walls_hold(t2_coarse):
    summ = t2_coarse.summary
    assert summ["status"] == "completed"
    assert summ["penetrations"] == 0
    assert summ["removed_particles"] == 0
    assert summ["particles"]["fluid_final"] == summ["particles"]["fluid"]
    v = t2_coarse.series["volume.volume"]
    assert np.all(v == v[0])
    # the bulge of the target wave, method.md section 8
    assert summ["wave"]["bulge_volume"] == pytest.approx(4 * math.sqrt(0.0638 * 0.22 ** 3 / 3), rel=1e-9)


@pytest.fixture(scope="module")
def still_seawall(tmp_path_factory, exe):
    """No wave: still water seaward of the S1 seawall at l0 = 0.02 for 7.5 s, 50 sqrt(h/g)
    (validation.md section 2; T2's wave reaches the toe at about 7 s), snapshots every 2.5 s."""
    out = tmp_path_factory.mktemp("still_seawall")
    run_case("t2", out, ranks=2, sets={"wave.type": "none", "resolution.l0": 0.02, "time.dt": 2e-3, "time.end": 7.5, "output.snapshot_interval": 2.5})
    return load_run(str(out))


def test_still_water_on_the_seawall_stays_put(still_seawall):
    """The still water seaward of the seawall must not leave its place: no overtopping, the lee
    side dry, the surface at the still level, the wall pressures at their initial values."""
    r = still_seawall
    s = r.series
    late = s["t"] > 1.0
    for g in ("g1", "g3", "g22", "g28"):
        assert np.max(np.abs(s[f"{g}.eta"] - s[f"{g}.eta"][0])) < 0.5 * 0.02, g  # within half a spacing
    assert np.all(s["overtopping.volume"] == 0)
    assert np.all(s["g40.depth"] == 0)  # the lee side stays dry
    for p in ("p1", "p3", "p6", "p7"):
        assert np.max(np.abs(s[f"{p}.pdyn"][late])) < 0.1 * 1000 * G * 0.0638, p  # small against rho g H
    assert np.max(np.abs(s["seaward.FH"][late])) < 0.1 * 1000 * G * 0.0638 * 0.31  # the same, over the 0.31 m face
    assert r.summary["penetrations"] == 0
    assert np.all(s["volume.volume"] == s["volume.volume"][0])


def fluid_speeds(snap):
    return np.hypot(snap.velocity[snap.fluid, 0], snap.velocity[snap.fluid, 1])


def test_still_water_on_the_seawall_meets_the_speed_criterion(still_seawall):
    """validation.md section 2: max |v| < 1e-3 sqrt(g h) = 1.5 mm/s over 50 sqrt(h/g), on the
    packed fill with t2.yaml's hyperviscosity 1e-3 (measured, 2 ranks: 0.3 / 1.3 / 1.4 mm/s at
    2.5 / 5 / 7.5 s, the last at the surface by the paddle; docs/seawall.md section 7)."""
    files = still_seawall.snapshot_files()
    assert len(files) == 4  # 0, 2.5, 5, 7.5 s
    for k in range(1, len(files)):
        snap = still_seawall.snapshot(k)
        assert np.max(fluid_speeds(snap)) < 1e-3 * math.sqrt(G * 0.22), snap.time


def test_still_water_without_the_hyperviscosity_grows_over_the_toe(tmp_path, exe):
    """What the hyperviscosity answers: without it the packed still water is at rest for 3 s,
    then particles 1-2 spacings above the beach just seaward of the toe (x = 10.38-10.53 m) sink
    and rise, alternately, at a speed that grows by about 0.6% a step (1 rank: 0.7 mm/s at 3 s, 6 mm/s at
    4 s; 0.16 m/s at 7.5 s at l0 = 0.01). If this stops failing the criterion, the flume cases'
    hyperviscosity may be needless (docs/seawall.md section 7)."""
    run_case("t2", tmp_path, ranks=1, sets={"wave.type": "none", "resolution.l0": 0.02, "time.dt": 2e-3, "time.end": 4.0,
                                             "output.snapshot_interval": 0, "numerics.hyperviscosity": 0})
    snap = load_run(str(tmp_path)).snapshot(-1)
    speed = fluid_speeds(snap)
    at = snap.position[snap.fluid][np.argmax(speed)]
    assert speed.max() > 3e-3, speed.max()
    assert 10.3 < at[0] < 10.6 and at[1] > 0.17, at


def test_the_packing_makes_the_fill_a_rest_state(still_seawall):
    """The fill as generated is off n0 by about 22% next to the slopes; after the packing and the
    volume fit the number density is n0 to round-off wherever the density term acts, the volumes
    stay near l0^2, and shifting no longer pushes fluid into the walls' half cell."""
    pk = still_seawall.summary["packing"]
    assert pk["density_error_max"][0] > 0.1           # the lattice cut by the slopes
    assert pk["density_error_max"][1] < 0.05          # shifting alone
    assert pk["density_error_max"][2] < 1e-9          # with the fitted volumes
    assert pk["fitted_volumes"] > 1000
    assert 0.9 < pk["volume_min"] < 1.0 < pk["volume_max"] < 1.1
    assert pk["iterations"] == 4000 and pk["last_shift_rms_l0"] < 1e-4
    assert still_seawall.summary["wall_pushes"] == 0
    # the volumes travel with the particles into the snapshots; solids keep l0^2
    snap = still_seawall.snapshot(-1)
    assert np.all(snap.volume[~snap.fluid] == 1.0)
    assert np.sum(snap.volume[snap.fluid] != 1.0) == pk["fitted_volumes"]
    assert snap.volume.min() == pytest.approx(pk["volume_min"], rel=1e-9)  # summary.json has 10 digits


def test_still_water_without_the_packing_moves(tmp_path, exe):
    """The criterion above can fail: the same still water from the fill as generated moves at
    about 20 mm/s next to the slopes within 2 s (the density term answering the fill), and the
    hyperviscosity does not quiet it (22 mm/s without it, 20 with 3e-3)."""
    run_case("t2", tmp_path, ranks=1, sets={"wave.type": "none", "resolution.l0": 0.02, "time.dt": 2e-3, "time.end": 2.0,
                                             "output.snapshot_interval": 0, "numerics.packing.iterations": 0})
    run = load_run(str(tmp_path))
    assert "packing" not in run.summary
    assert np.max(fluid_speeds(run.snapshot(-1))) > 5e-3


def test_packing_is_independent_of_the_rank_count(tmp_path, exe):
    """The packed fill and its volumes on 1, 2 and 3 ranks agree to round-off (1000 iterations, one step)."""
    blocks = []
    for ranks in (1, 2, 3):
        out = tmp_path / f"np{ranks}"
        run_case("t2", out, ranks=ranks, sets={"wave.type": "none", "resolution.l0": 0.02, "time.dt": 2e-3, "time.end": 2e-3,
                                                "output.snapshot_interval": 0, "numerics.packing.iterations": 1000})
        blocks.append(load_run(str(out)).summary["packing"])
    for b in blocks[1:]:
        assert b["iterations"] == blocks[0]["iterations"] and b["fitted_volumes"] == blocks[0]["fitted_volumes"]
        for key in ("volume_min", "volume_max"):
            assert b[key] == pytest.approx(blocks[0][key], rel=1e-9), key
        for key in ("density_error_rms", "density_error_max"):
            assert b[key][1] == pytest.approx(blocks[0][key][1], rel=1e-6), key


def crest_time(t: np.ndarray, eta: np.ndarray) -> float:
    """The passage time of a crest: the centroid of the record above half its peak. The peak
    sample itself is a poor clock: a gauge reads the top particle of a column, so a crest a few
    particles high is a plateau of 2% ripples 0.04 s wide, which moves an argmax by 2% of the
    travel time between two gauges."""
    w = np.where(eta > 0.5 * eta.max(), eta, 0.0)
    return float(np.sum(w * t) / np.sum(w))


def test_solitary_wave_keeps_its_height_and_celerity(tmp_path, exe):
    """validation.md section 4 on cases/solitary_flat.yaml (h = 0.1 m, H/h = 0.2, placed directly) at
    l0 = 0.005, 4 particles across H: from the gauge at 5 h to the one at 15 h the crest travels at
    sqrt(g (h + H)) within 2%, and at 10 h and 15 h its height has lost less than 3% of H (and gained
    less than 5%), after an overshoot
    at 5 h of less than 8% while the first-order start adjusts (measured, 2 ranks, the case as
    shipped: 1.058 / 1.012 / 1.026 H at 5 / 10 / 15 h, c = 1.089 against 1.085 m/s, as on 1 rank;
    the fill that kept only the lattice rows below the surface held 69% of the bulge, and its
    wave travelled at 0.907 -> 0.918 H, docs/seawall.md section 5)."""
    run_case("solitary_flat", tmp_path, ranks=2, sets={"resolution.l0": 0.005, "time.end": 1.65, "output.snapshot_interval": 0})
    s = load_run(str(tmp_path)).series
    H, h = 0.02, 0.1
    t = s["t"]
    i1, i3 = int(np.argmax(s["g1.eta"])), int(np.argmax(s["g3.eta"]))
    # the run ends once g3's record holds its crest above half height (0.21 s each side)
    assert 0 < i1 < i3 and t[-1] - t[i3] > 0.22, "the crest must pass both gauges within the run"
    c = (2.4 - 1.4) / (crest_time(t, s["g3.eta"]) - crest_time(t, s["g1.eta"]))
    assert c == pytest.approx(math.sqrt(G * (h + H)), rel=0.02)
    # validation.md: a height loss below 3-5%; and no drift upward either
    for g in ("g2", "g3"):
        assert 0.97 * H < s[g + ".eta"].max() < 1.05 * H, g
    assert s["g1.eta"].max() < 1.08 * H


def test_overtopping_and_removal_are_counted_exactly(tmp_path, exe):
    """Water crosses a weir and falls off an open end: every particle is accounted for, every step."""
    run_case(str(CASES / "spill.yaml"), tmp_path, ranks=2)
    r = load_run(str(tmp_path))
    s = r.series
    cell = 0.02 ** 2
    n0 = r.summary["particles"]["fluid"]
    assert np.all(s["fluid"] + s["removed"] == n0), "particles lost or created"
    assert s["removed"][-1] > 50, "the case should spill particles out of the domain"
    assert r.summary["removed_particles"] == s["removed"][-1]
    # crossing-based volume == volume now landward + volume removed landward, at every sample
    np.testing.assert_allclose(s["weir.volume"], s["weir.landward"] + s["weir.removed"], rtol=0, atol=1e-12)
    assert s["weir.volume"][-1] > 100 * cell
    # and against the final particle state written to HDF5
    snap = r.snapshot(-1)
    landward = int(np.sum(snap.fluid & (snap.position[:, 0] > 1.3)))
    assert s["weir.landward"][-1] == pytest.approx(landward * cell, abs=1e-12)
    # the discharge integrates to the volume
    t = s["t"]
    assert np.trapz(s["weir.discharge"], t) == pytest.approx(s["weir.volume"][-1], rel=0.02)


def test_runup_probe_reads_the_still_shoreline(tmp_path, exe):
    run_case(str(CASES / "beach_still.yaml"), tmp_path, ranks=1)
    s = load_run(str(tmp_path)).series
    l0 = 0.01
    # the still shoreline is at z = h0: the probe reads the bed under the last wet particle
    # touching the bed, which is within 1.5 l0 (vertically) of it
    assert np.all(np.abs(s["runup.z"]) < 1.5 * l0)
    # the still shoreline is at x = 1.6; 1.5 l0 above a 1:10 bed reaches 15 l0 seaward of it
    assert np.all(s["runup.x"] > 1.6 - 1.5 * l0 / 0.1) and np.all(s["runup.x"] <= 1.6)
    assert np.max(np.abs(s["g.eta"])) < 0.5 * l0


def test_force_on_a_hydrostatic_wall(tmp_path, exe):
    """The force probe on the tank's right wall against rho g h^2 / 2."""
    probes = "[{name: right, type: force, points: [[1, 0.8], [1, 0]]}, {name: level, type: column_height, x: 0.5, width: 0.1}]"
    run_case("hydrostatic", tmp_path, ranks=2, sets={"time.end": 1.0, "probes": probes, "output.snapshot_interval": 0})
    s = load_run(str(tmp_path)).series
    h = 0.5  # the top lattice row is at y = 0.5 and the floor wall at y = 0
    exact = 0.5 * 1000 * G * h * h
    late = s["t"] > 0.5
    # the right wall is pushed towards +x by the water at its left
    assert np.median(s["right.FH_total"][late]) == pytest.approx(exact, rel=0.02)
    assert np.max(np.abs(s["right.FV_total"][late])) < 0.01 * exact


def test_paddle_calibration_hits_the_target_crest(tmp_path, exe):
    """Calibration mode: trial runs scale the paddle's input height until the crest at the gauge
    is within 1% of the target, and the production run records the correction."""
    # 1 rank: the trials are whole runs of a 2,400-particle flume, too small to gain from a second
    # rank (a trial and the run: 16 s on 1 rank, 26 s on 2, measured side by side on a loaded
    # machine); the calibration itself is rank-blind
    run_case(str(CASES / "paddle_calibration.yaml"), tmp_path, ranks=1)
    summ = json.loads((tmp_path / "summary.json").read_text())
    cal = summ["wave"]["calibration"]
    assert cal["converged"] is True
    last = cal["trials"][-1]
    assert abs(last["crest"] / 0.03 - 1) <= 0.01
    # summary.json prints 10 significant digits
    assert summ["wave"]["input_height"] == pytest.approx(cal["input_height"], rel=1e-8)
    assert cal["correction"] == pytest.approx(cal["input_height"] / 0.03, rel=1e-8)
    # each trial kept its own output, and the first trial drove the paddle with the target H
    assert cal["trials"][0]["input_height"] == pytest.approx(0.03)
    assert (tmp_path / "calibration_0" / "summary.json").exists()
