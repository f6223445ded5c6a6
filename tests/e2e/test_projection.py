"""The approximate projection as the per-step mechanism (docs/validation.md section 5): the suite's
jittered tank (l0 = 0.02, +-0.1 l0, 50 sqrt(H/g), 1 rank) with the study instruments
-cpm_study_projections, -cpm_study_divergence_per_second and -cpm_study_exact_projection."""
import math

import pytest
from conftest import run_case

from cpmflume import load_run
from cpmflume.validation import hydrostatic_error

H, G, L0 = 0.5, 9.81, 0.02
SETS = {"resolution.l0": L0, "resolution.jitter": 0.1, "time.end": 50 * math.sqrt(H / G), "output.snapshot_interval": 0.25,
        "output.timeseries_interval": 0.05}
DT = 4e-3  # the case's step


def tank(tmp_path_factory, name, sets, extra):
    out = tmp_path_factory.mktemp(name)
    run_case("hydrostatic", out, 1, SETS | sets, extra)
    run = load_run(str(out))
    errors = [hydrostatic_error(run.snapshot(i)) for i in range(len(run.snapshot_files()))]
    late = sorted(e["error_interior"] for e in errors[len(errors) // 2:])
    s = run.summary
    assert s["penetrations"] == 0 and s["removed_particles"] == 0 and s["particles"]["fluid_final"] == s["particles"]["fluid"]
    return run, late[len(late) // 2], abs(errors[-1]["surface_level"] - errors[0]["surface_level"]) / L0


@pytest.fixture(scope="module")
def once_and_twice(tmp_path_factory, exe):
    return [tank(tmp_path_factory, f"proj{p}", {"time.dt": DT}, ["-cpm_study_projections", str(p)]) for p in (1, 2)]


def test_a_second_projection_per_step_does_what_half_the_step_does(once_and_twice):
    """I - G L^-1 D is not a projection (the CPM Laplacian is not the product of the CPM divergence
    and gradient): applied once more within the step it moves the velocity again, by about 2% of
    the rms speed (measured 2.2%), and the tank's median pressure error over the second half goes
    from 0.56% to 1.00% (1.06% with the same sums in another order), where halving the step gives
    1.09%. So the error grows with the projections per second, not with the steps."""
    (once, err1, _), (twice, err2, _) = once_and_twice
    assert "study_reprojection_change" not in once.summary
    change = twice.summary["study_reprojection_change"]
    assert 0.005 < change < 0.1, change
    assert err1 < 0.008, err1
    assert err2 > 1.5 * err1, (err1, err2)


def test_divergence_per_second_keeps_the_pressure_error_at_half_the_step(tmp_path_factory, exe):
    """Projecting the divergence u^n carries in at the rate 1 / regularisation_dt (the case's step)
    instead of fully every step: at half the step the median pressure error is 0.72% (1.23%
    without it, 0.56% at the case's step; 0.57-0.74% against 1.00-1.28% over jitter seeds 1-4),
    within the suite's 1%. The surface level drifts more (0.09 l0 here, 0.28 l0 at a quarter of
    the step, 0.25 l0 on 2 ranks), within the suite's 0.2 l0 here (docs/validation.md section 5)."""
    _, err, drift = tank(tmp_path_factory, "div_per_second", {"time.dt": DT / 2, "numerics.regularisation_dt": DT}, ["-cpm_study_divergence_per_second", "everywhere"])
    assert err < 0.01, err
    assert drift < 0.2, drift


@pytest.mark.parametrize("ranks", [1, 2, 3])
def test_exact_projection_leaves_no_divergence_behind(tmp_path, exe, ranks):
    """-cpm_study_exact_projection 1 makes the fluid rows D G (PETSc's MatMatMult of the CPM
    divergence and the corrector's gradient, two stencils wide, across the slabs): the corrected
    velocity then meets the source's divergence to round-off, so projecting it once more within
    the step moves nothing (measured 3e-13 and 7e-13 of the rms speed at 1 and 3 ranks), where
    the method's projection moves it by 16% in these first three steps from rest. D G is
    near-singular (BoomerAMG-preconditioned GMRES stalls on it), hence the direct solve; the
    clamp is off because it is not linear."""
    exact = ["-cpm_study_exact_projection", "1", "-cpm_study_exact_projection_pc_operator", "-ppe_pc_type", "lu", "-ppe_pc_factor_mat_solver_type", "mumps",
             "-ppe_pc_drop_tol", "0"]
    sets = SETS | {"time.dt": DT, "output.snapshot_interval": 0, "numerics.clamp_negative_pressure": "false"}
    change = {}
    for name, extra in (("method", []), ("exact", exact)):
        out = tmp_path / name
        run_case("hydrostatic", out, ranks, sets, ["-cpm_study_projections", "2", "-cpm_max_steps", "3"] + extra)
        change[name] = load_run(str(out)).summary["study_reprojection_change"]
    assert change["method"] > 0.01, change
    assert change["exact"] < 1e-9, change


def test_matrix_free_blend_is_the_assembled_one(tmp_path, exe):
    """The blend (1 - c) L + c D G applied matrix-free (preconditioned from L) and assembled by
    MatMatMult (solved directly) are the same operator: at c = -1 over 25 steps on 2 ranks the
    time series agree to the solver's tolerance (rtol 1e-8), while the method's (c = 0) differs
    by percents."""
    sets = SETS | {"time.dt": DT, "time.end": 0.1, "output.snapshot_interval": 0, "output.timeseries_interval": 0.02}
    variants = {"method": [], "free": ["-cpm_study_exact_projection", "-1"],
                "assembled": ["-cpm_study_exact_projection", "-1", "-cpm_study_exact_projection_pc_operator", "-ppe_pc_type", "lu",
                              "-ppe_pc_factor_mat_solver_type", "mumps", "-ppe_pc_drop_tol", "0"]}
    ke = {}
    for name, extra in variants.items():
        run_case("hydrostatic", tmp_path / name, 2, sets, extra)
        ke[name] = load_run(str(tmp_path / name)).series["energy.ke"][1:]
    # measured: 4.8e-8 between the two forms, 1.3% from the method
    assert max(abs(a / b - 1) for a, b in zip(ke["free"], ke["assembled"])) < 1e-6, ke
    assert max(abs(a / b - 1) for a, b in zip(ke["free"], ke["method"])) > 0.005, ke
