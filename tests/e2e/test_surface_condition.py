"""The free-surface pressure condition (docs/validation.md sections 2 and 4):
numerics.surface_distance_ratio D gives every free-surface fluid particle the PPE row
p + d n . grad p = 0 (the pressure zero at d = D l0 beyond it along its outward normal) instead of
the paper's p = 0 at its centre (D = 0, the default)."""
import math

import numpy as np
import pytest
from conftest import run_case

from cpmflume import load_run

H, G, RHO = 0.5, 9.81, 1000.0


@pytest.mark.parametrize("ranks", [1, 2, 3])
def test_extrapolated_surface_is_hydrostatic_on_a_lattice(tmp_path, exe, ranks):
    """On a still lattice the row is exact where the normal is vertical (the gradient of a linear
    field is): the surface particles hold rho g d and the water below rho g (y_top + d - y), the
    method's field shifted by the constant rho g d (a gauge: the tank stays still). The two corner
    particles' normals lean 0.5 degrees (the wall's particles and dummies are not the fluid's
    mirror), so they hold rho g d cos(0.0096) (measured 0.009 Pa low at l0 = 0.04). A normal of the
    wrong sign gives -rho g d, which the clamp makes 0, and a depth not carried into the row 0:
    errors of 196 Pa."""
    l0, D = 0.04, 0.5
    run_case("hydrostatic", tmp_path, ranks, {"resolution.l0": l0, "time.end": 0.2, "output.snapshot_interval": 0.2,
                                              "numerics.surface_distance_ratio": D})
    run = load_run(str(tmp_path))
    assert run.summary["status"] == "completed"
    # every top-row particle has a normal and inward data: no row fell back to p = 0
    assert run.summary["stencil_fallbacks"]["surface_row"] == 0
    snap = run.snapshot(-1)
    fluid = snap.kind == 0
    surface = fluid & (snap.free_surface > 0)
    y = snap.position[:, 1]
    top = y[surface].mean()
    scale = RHO * G * H
    assert surface.sum() == round(1.0 / l0) - 1  # the top row, nothing else
    assert np.abs(snap.pressure[surface] - RHO * G * D * l0).max() < 1e-4 * RHO * G * D * l0
    exact = RHO * G * (top + D * l0 - y)
    assert np.abs(snap.pressure[fluid] - exact[fluid]).max() < 1e-5 * scale
    # the method's own lattice moves at 8.6e-6 m/s at this time and size, this row's at 9.6e-6; a
    # depth taken from the neighbours' surface line instead had the corners at 6.6e-3 m/s by this
    # time at l0 = 0.02 (docs/data/accuracy/surface_s31/results.txt)
    assert np.abs(snap.velocity[fluid]).max() < 1e-4 * math.sqrt(G * H)


# The jittered tank against the paper's row: test_hydrostatic.py's
# test_surface_distance_ratio_slows_the_jittered_tanks_energy_feed (it shares that module's run).
