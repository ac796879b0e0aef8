"""The graph's loop with its actuator limits along a velocity profile (fsw_sas.saturated):
step for step the offline loop, and where it departs against the linear boundaries."""

from __future__ import annotations

import numpy as np
import pytest

from fsw_plant.actuators import DEFAULT_LIMITS
from fsw_plant.paper import DESIGN_VELOCITY
from fsw_plant.sampled_plant import SampledPlant
from fsw_plant.velocity_profile import VelocityProfile
from fsw_sas.cases import CASES
from fsw_sas.offline import fly
from fsw_sas.saturated import (
    TOLERANCE_FT_S,
    departure_velocity,
    fixed_law,
    profile_departure,
    sharp_gust_state,
)

CASE = CASES["rigid"]


def test_a_constant_profile_is_the_frozen_loop():
    rng = np.random.default_rng(1)
    gust, stick = rng.normal(size=800), 0.01 * rng.normal(size=800)
    r = profile_departure(CASE, DESIGN_VELOCITY, VelocityProfile((0.0,), (1500.0,)), steps=800,
                          gust_ft_s=gust, theta_c=stick)
    plant = SampledPlant(1500.0, 1e-3, flexible=True, limits=DEFAULT_LIMITS)
    plant.x = sharp_gust_state(plant, 1500.0)
    ref = fly(plant, fixed_law(CASE, DESIGN_VELOCITY), gust, stick)
    # The profile's model comes from the batch linearization, the fixed plant's from the single
    # one: the same model to rounding.
    np.testing.assert_allclose(r.run.x, ref.x, rtol=0.0, atol=1e-12 * np.abs(ref.x).max())
    assert r.run.limited_steps == ref.limited_steps


def test_the_profile_run_is_the_plant_nodes_profile_step_for_step():
    profile = VelocityProfile.ramp(1400.0, 1410.0, 50.0)
    steps = round(profile.duration / 1e-3)
    gust = np.sin(np.arange(steps) * 0.05)
    r = profile_departure(CASE, DESIGN_VELOCITY, profile, gust_ft_s=gust)
    plant = SampledPlant(1400.0, 1e-3, flexible=True, limits=DEFAULT_LIMITS, profile=profile)
    plant.x = sharp_gust_state(plant, 1400.0)
    ref = fly(plant, fixed_law(CASE, DESIGN_VELOCITY), gust, np.zeros(steps))
    np.testing.assert_array_equal(r.run.x, ref.x)
    np.testing.assert_array_equal(r.velocities, [profile.velocity(k * 1e-3)
                                                 for k in range(steps)])
    assert not r.departed


def test_without_limits_the_accelerating_loop_departs_just_past_the_linear_boundary():
    r = profile_departure(CASE, DESIGN_VELOCITY, VelocityProfile.ramp(1300.0, 1700.0, 30.0),
                          limits=None)
    boundary = r.linear_boundary
    assert boundary.mode == "feedthrough (Nyquist)"
    # Past the boundary the Nyquist mode needs a few hundred samples to grow from the gust's
    # level to the bounds: at 30 ft/s^2 that is a few percent of speed (1.6 % here), not more.
    assert boundary.velocity < r.velocity < 1.03 * boundary.velocity
    assert r.saturation_velocity is None and r.limited_fraction == 0.0


def test_with_the_rate_limit_it_departs_past_the_aircraft_mode_and_later_when_faster():
    runs = {a: profile_departure(CASE, DESIGN_VELOCITY,
                                 VelocityProfile.ramp(1600.0, 2000.0, a)) for a in (10.0, 30.0)}
    for r in runs.values():
        # Starting above the Nyquist boundary the loop is unstable from the first step, the
        # rate limit holds that mode all along, and the loop departs past the aircraft mode
        # (body-freedom flutter; continuous and sampled agree to 1 ft/s).
        assert r.linear_boundary.velocity == 1600.0
        assert r.saturation_velocity == 1600.0
        assert r.aircraft_boundary.mode == "body-freedom flutter"
        assert abs(r.aircraft_boundary.velocity - r.continuous_boundary.velocity) < 1.0
        assert r.velocity > r.aircraft_boundary.velocity
    assert runs[10.0].velocity < runs[30.0].velocity


def test_departure_from_a_guess_brackets_the_same_velocity_as_the_grid():
    kw = {"duration": 1.0}
    grid, _ = departure_velocity(CASE, DESIGN_VELOCITY, 1650.0, 2100.0, points=6, **kw)
    guessed, run = departure_velocity(CASE, DESIGN_VELOCITY, 1650.0, 2100.0, guess=1700.0, **kw)
    assert run.departed and abs(grid - guessed) <= 2.0 * TOLERANCE_FT_S


def test_bad_profiles_are_refused():
    flat = VelocityProfile((0.0,), (1000.0,))
    with pytest.raises(ValueError, match="at least one step"):
        profile_departure(CASE, DESIGN_VELOCITY, flat)
    with pytest.raises(ValueError, match="one value per step"):
        profile_departure(CASE, DESIGN_VELOCITY, flat, steps=10, gust_ft_s=np.zeros(9))
