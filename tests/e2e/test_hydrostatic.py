"""Hydrostatic tank at rest (validation.md section 2): 1 m x 0.5 m, run for 50 sqrt(H/g) = 11.3 s,
from a perfect lattice and from one jittered by +-0.1 l0, at 1 and 2 ranks."""
import math

import numpy as np
import pytest
from conftest import run_case

from cpmflume import load_run
from cpmflume.validation import SurfaceWaves, hydrostatic_error

H, G = 0.5, 9.81
T_END = 50 * math.sqrt(H / G)


@pytest.fixture(scope="module", params=[(0.0, 1), (0.0, 2), (0.1, 1), (0.1, 2)], ids=["lattice-np1", "lattice-np2", "jitter-np1", "jitter-np2"])
def tank(request, tmp_path_factory, exe):
    jitter, ranks = request.param
    out = tmp_path_factory.mktemp(f"hydro_{jitter}_{ranks}")
    run_case("hydrostatic", out, ranks, {"resolution.l0": 0.02, "resolution.jitter": jitter, "time.end": T_END,
                                         "output.snapshot_interval": 0.25, "output.timeseries_interval": 0.05})
    run = load_run(str(out))
    return jitter, run, hydrostatic_error(run.snapshot(-1)), hydrostatic_error(run.snapshot(0))


def test_pressure_matches_hydrostatics(tank):
    """The criterion is about the state at rest, so it is taken over the second half of the run
    (t >= 25 sqrt(H/g), a snapshot every 0.25 s): the median error < 1% (< 2% with the walls) and
    the 90th percentile < 2%. From the jitter, a particle-scale surface wave now and then slaps
    down and sends a pressure pulse of a few hundred Pa over a few l0 below it, so a single
    instant can reach 2-3.4% (six jitter seeds with each of two WLS inverse forms: docs/validation.md); every
    instant is held to 5%, which a drifting or blowing-up tank exceeds at once."""
    jitter, run, err, _ = tank
    assert run.summary["status"] == "completed"
    assert run.summary["t_end"] == pytest.approx(T_END, rel=1e-9)
    late = [hydrostatic_error(run.snapshot(i)) for i in range(len(run.snapshot_files()))]
    late = [e for e, f in zip(late, run.snapshot_files()) if run_time(f) >= T_END / 2]
    assert len(late) >= 20
    fluid = sorted(e["error_interior"] for e in late)
    walls = sorted(e["error_with_walls"] for e in late)
    n = len(late)
    assert fluid[n // 2] < 0.01, fluid
    assert walls[n // 2] < 0.02, walls
    assert fluid[int(0.9 * n)] < 0.02 and walls[int(0.9 * n)] < 0.02, (fluid, walls)
    assert max(fluid) < 0.05 and max(walls) < 0.05, (fluid, walls)


def run_time(path):
    import h5py

    with h5py.File(path, "r") as h:
        return float(h.attrs["time"])


def test_nothing_lost_or_through_walls(tank):
    _, run, err, _ = tank
    s = run.summary
    assert s["penetrations"] == 0 and s["removed_particles"] == 0
    assert s["particles"]["fluid_final"] == s["particles"]["fluid"]
    assert err["interior_flagged_surface"] == 0
    vol = run.series["volume.volume"]
    assert vol.min() == vol.max()


def test_perfect_lattice_stays_still(tank):
    jitter, run, err, first = tank
    if jitter:
        pytest.skip("the jittered tank is covered by test_jittered_tank_motion")
    assert err["max_speed"] < 1e-3 * math.sqrt(G * H), err
    assert abs(err["surface_level"] - first["surface_level"]) < 0.1 * 0.02
    # still water never asks the fluid for tension (a wall particle at the waterline may read a
    # round-off negative: -4e-6 Pa measured)
    assert run.summary["negative_pressure"]["fluid_particle_steps"] == 0, run.summary["negative_pressure"]


def test_jittered_tank_motion(tank):
    """The particle-scale surface waves that the jitter seeds stay bounded (their energy does not
    keep growing), and the surface level stays within 0.2 l0 (docs/validation.md)."""
    jitter, run, err, first = tank
    if not jitter:
        pytest.skip("lattice case")
    assert abs(err["surface_level"] - first["surface_level"]) < 0.2 * 0.02, (err, first)
    ke = run.series["energy.ke"]
    n = len(ke)
    assert ke[n // 2:].max() < 3 * max(ke[: n // 2].max(), 1e-12), "kinetic energy keeps growing"


def test_kinetic_energy_decays(tank, request):
    """validation.md asks the kinetic energy to be bounded and decaying: the last quarter of the
    run holds less, on average, than the first. From the lattice the round-off motion dies away
    (measured 4.6e-10 -> 2.9e-10 J/m); from the jitter it does not (strict xfail)."""
    jitter, run, _, _ = tank
    if jitter:
        request.applymarker(pytest.mark.xfail(strict=True, reason="known (docs/validation.md): from a +-0.1 l0 jitter the kinetic energy "
                                                                  "grows about 25x from the first quarter of the run to the last "
                                                                  "(0.010 -> 0.27 J/m on 2 ranks) and then holds"))
    ke = run.series["energy.ke"]
    n = len(ke)
    first, last = ke[: n // 4].mean(), ke[-(n // 4):].mean()
    assert last < first, (first, last)


def test_jittered_start_has_the_surface_waves_energy(tank):
    """The jitter perturbs the free surface (1.1 mm rms at l0 = 0.02): a real potential energy
    (6.4e-3 J/m) that the water turns into standing waves. For the run's own initial surface,
    linear wave theory (cpmflume.validation.SurfaceWaves) gives a kinetic energy of 3.1e-3 J/m
    over 0.2-1 s; the run holds 0.90-0.93x that on 1 rank and 0.92x on 2. Later the method feeds it
    (docs/validation.md section 2); in the first second the level must be the physics', neither
    damped away nor blown up, and so must the surface particles' speeds (0.2-1 s: their rms
    0.96x the theory's over the top row on 1 rank, 1.06x on 2; 0.013-0.015 m/s)."""
    jitter, run, _, _ = tank
    if not jitter:
        pytest.skip("lattice case")
    waves = SurfaceWaves(run.snapshot(0), 0.02, 1.0, H)
    t, ke = run.series["t"], run.series["energy.ke"]
    window = (t >= 0.2) & (t <= 1.0)
    ratio = ke[window].mean() / waves.mean_kinetic_energy(0.2, 1.0)
    assert 0.7 < ratio < 1.3, ratio
    # and where it is: the free-surface particles move as the theory's top l0 of water (rms over
    # the snapshots of 0.25-1 s; single instants scatter by +-30% with the modes' phases)
    speeds = []
    for i in range(1, len(run.snapshot_files())):
        snap = run.snapshot(i)
        if 0.2 <= float(snap.time) <= 1.05:
            surf = (snap.kind == 0) & (snap.free_surface > 0)
            mine = np.sqrt(np.mean(np.sum(snap.velocity[surf] ** 2, axis=1)))
            speeds.append(mine / np.sqrt(np.mean(waves.surface_speeds(float(snap.time), layer=0.02) ** 2)))
    assert len(speeds) >= 3 and 0.7 < np.mean(speeds) < 1.3, speeds


def test_surface_distance_ratio_slows_the_jittered_tanks_energy_feed(tank, tmp_path):
    """numerics.surface_distance_ratio 0.5 (the pressure zero half a spacing beyond each surface
    particle, not at its centre; tests/e2e/test_surface_condition.py) against this module's run of
    the paper's row, seed 1 on 1 rank: the energy the method feeds into the surface over the first
    quarter of the run (measured 0.0039 against 0.0113 J/m; the ratio 0.34-0.79 over seeds 1-5).
    Up to about 3 s a run is the same under round-off (the two PPE operators of session 33 give
    these means within 3%); later the runs decorrelate, and the last quarter's energy is a
    realisation: over eight seeds 0.163 J/m (0.155-0.212) with the condition against 0.277
    (0.151-0.386, five seeds) for the method, lower in the median but not in every seed, so one
    pair cannot test it (docs/validation.md section 2)."""
    jitter, run, _, _ = tank
    if not jitter or run.summary["ranks"] != 1:
        pytest.skip("one comparison: the jittered tank on 1 rank")
    run_case("hydrostatic", tmp_path, 1, {"resolution.l0": 0.02, "resolution.jitter": jitter, "time.end": T_END, "output.snapshot_interval": T_END,
                                          "output.timeseries_interval": 0.05, "numerics.surface_distance_ratio": 0.5})
    row = load_run(str(tmp_path))
    s = row.summary
    assert s["status"] == "completed" and s["penetrations"] == 0 and s["removed_particles"] == 0

    def first_quarter(r):
        ke = r.series["energy.ke"]
        return ke[: len(ke) // 4].mean()

    m1, e1 = first_quarter(run), first_quarter(row)
    assert e1 < 0.6 * m1, (m1, e1)


@pytest.mark.xfail(strict=True, reason="beyond the physics (docs/validation.md section 2): from a +-0.1 l0 jitter the surface carries "
                                      "standing waves; linear theory for the run's own initial surface moves the top row at up to 0.030 m/s "
                                      "over the run's last 0.5 s, 14x validation.md's max|v| < 1e-3 sqrt(gH), which the exact solution meets "
                                      "only from l0 of about 2 mm (the run's particles reach 0.2-0.4 m/s: the method's feed)")
def test_jittered_tank_meets_velocity_criterion(tank):
    jitter, run, err, _ = tank
    if not jitter:
        raise AssertionError("only meaningful for the jittered tank")
    assert err["max_speed"] < 1e-3 * math.sqrt(G * H)
