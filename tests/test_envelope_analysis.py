"""Stability boundaries, the batched trade figures and the dt / delay limits, against the
one-at-a-time library functions and closed-loop eigenvalues."""

from __future__ import annotations

import numpy as np
import pytest

from fsw_plant import linearize
from fsw_plant.paper import DESIGN_VELOCITY
from fsw_sas.cases import CASES, case_margins, law_arrays, loop_arrays
from fsw_sas.flutter import case_boundaries, case_roots, open_loop_changes
from fsw_sas.implementation import output_feedback_law, output_feedback_loop
from fsw_sas.limits import continuous_delay_bound, delay_limit, meets, sample_time_limit
from fsw_sas.responses import sharp_gust_response
from fsw_sas.rms import rms_activity
from fsw_sas.structural import gust_peaks, stacked, stick_rms
from fsw_sas.synthesis import synthesize


@pytest.mark.parametrize(("name", "dt"), [("rigid", None), ("rigid", 1e-3), ("canard", 1e-3)])
def test_boundary_separates_stable_from_unstable(name, dt):
    up, _ = case_boundaries(CASES[name], DESIGN_VELOCITY, dt=dt)
    assert up.velocity is not None
    roots = case_roots(CASES[name], DESIGN_VELOCITY, dt)
    lam, _ = roots(np.array([up.velocity - 0.1, up.velocity + 0.1]))
    size = np.abs(lam) if dt else lam.real
    limit = 1.0 if dt else 0.0
    assert np.all(size[0] < limit) and np.any(size[1] > limit)
    expected = "feedthrough (Nyquist)" if dt else "body-freedom flutter"
    assert up.mode == expected


def test_sampled_boundary_follows_the_feedthrough_recursion():
    # Off design the sampled law leaves u_k ~ K_y (D(V) - D_m) u_{k-1}: its boundary is where
    # that factor reaches -1 at the Nyquist frequency (plant dynamics move it by < 1 %).
    case = CASES["rigid/rigid"]
    up, _ = case_boundaries(case, DESIGN_VELOCITY, dt=1e-4)
    v = np.linspace(1000.0, 2500.0, 3001)
    a = loop_arrays(case, v)
    K_y, _ = a.sampled_gains
    factor = (K_y @ (a.D - a.D_m))[:, 0, 0]
    predicted = v[np.argmax(np.abs(factor) >= 1.0)]
    assert up.velocity == pytest.approx(predicted, rel=0.01)


def test_open_loop_keeps_its_pitch_divergence_as_baseline():
    changes = open_loop_changes(True)
    A = linearize(float(changes[0].velocity) - 1.0).A if changes else linearize(2000.0).A
    assert np.sum(np.linalg.eigvals(A).real > 0) == 1


@pytest.mark.parametrize("name", ["canard", "both"])
def test_batched_stick_rms_and_gust_peaks_equal_the_library(name):
    case = CASES[name].weighted(0.3)
    arrays = stacked([loop_arrays(case, [v], v) for v in (800.0, 1000.0)])
    rms = stick_rms(arrays)
    q_peak, z_peak = gust_peaks(arrays, step=1e-3)
    for k, v in enumerate((800.0, 1000.0)):
        plant = linearize(v)
        design = synthesize(plant, velocity=v, **case.synthesis_weights())
        loop = output_feedback_loop(plant, output_feedback_law(design, plant, case.outputs))
        ref = rms_activity(loop)
        np.testing.assert_allclose(rms[k], [ref[s] for s in case.surfaces], rtol=1e-8)
        r = sharp_gust_response(loop, v, t_final=3.0, dt=1e-3)
        assert q_peak[k] == pytest.approx(np.abs(r.q).max(), rel=1e-9)
        assert z_peak[k] == pytest.approx(np.abs(r.Z_T).max(), rel=1e-9)


def test_scheduled_gains_are_the_design_at_each_velocity_and_interpolation_hits_the_grid():
    case = CASES["both"]
    v = np.array([700.0, 1000.0, 1300.0])
    G_y, _, D_m = law_arrays(case, v, None)
    plant = linearize(1300.0)
    law = output_feedback_law(synthesize(plant, gamma=1.0, beta=1.0), plant, case.outputs)
    np.testing.assert_allclose(G_y[2], law.G_y, rtol=1e-9)
    np.testing.assert_allclose(D_m[2], plant.D[:, :2], rtol=1e-12)
    grid = np.array([600.0, 1000.0, 1400.0])
    G_i, _, _ = law_arrays(case, v, None, schedule_grid=grid)
    np.testing.assert_allclose(G_i[1], G_y[1], rtol=1e-9)
    with pytest.raises(ValueError, match="outside the schedule grid"):
        law_arrays(case, [2000.0], None, schedule_grid=grid)


def test_limits_bracket_the_requirement():
    a = loop_arrays(CASES["flaperon"], [DESIGN_VELOCITY])
    dt = sample_time_limit(a)
    assert dt is not None and dt > 1e-3
    # Just inside the limit the requirement holds; a little beyond, it fails.
    assert meets(case_margins(CASES["flaperon"], [DESIGN_VELOCITY], dt=0.99 * dt), "classical")
    assert not meets(case_margins(CASES["flaperon"], [DESIGN_VELOCITY], dt=1.02 * dt),
                     "classical")
    tau = delay_limit(a, 1e-3)
    assert tau is not None and 0.0 < tau < dt
    # The delay limit brackets the requirement the same way (its grid step sets the bracket).
    assert meets(case_margins(CASES["flaperon"], [DESIGN_VELOCITY], dt=1e-3, delay=tau),
                 "classical")
    canard = loop_arrays(CASES["canard"], [DESIGN_VELOCITY])
    assert sample_time_limit(canard) == 0.0
    assert continuous_delay_bound(canard)[0, 0] > 0.5


def test_rate_limits_hold_the_nyquist_mode_and_the_loop_departs_at_the_aircraft_boundary():
    from fsw_plant.actuators import ActuatorLimits
    from fsw_sas.saturated import departure_velocity, frozen_run

    case = CASES["rigid"]
    nyquist, _ = case_boundaries(case, DESIGN_VELOCITY, dt=1e-3)
    flutter, _ = case_boundaries(case, DESIGN_VELOCITY)
    v = nyquist.velocity + 20.0
    free = ActuatorLimits(position=np.array([1e9, 1e9]), rate=np.array([1e12, 1e12]))
    assert frozen_run(case, v, DESIGN_VELOCITY, duration=2.0, limits=free).departed
    held = frozen_run(case, v, DESIGN_VELOCITY, duration=2.0)
    assert not held.departed and held.saturated_fraction > 0.5
    departs, run = departure_velocity(case, DESIGN_VELOCITY, 1600.0, 1900.0, points=4)
    assert run.departed and departs == pytest.approx(flutter.velocity, rel=0.02)
