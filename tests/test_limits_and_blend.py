"""Actuator limits and bumpless gain blending (pure functions)."""

from __future__ import annotations

import numpy as np
import pytest

from fsw_plant import linearize
from fsw_plant.actuators import DEFAULT_LIMITS, ActuatorLimits, apply_limits
from fsw_sas.blend import (
    BlendRefusedError,
    blend_fraction,
    check_blend,
    require_stable_blend,
)
from fsw_sas.control_law import ControlLaw
from fsw_sas.implementation import output_feedback_law
from fsw_sas.synthesis import synthesize


def test_command_inside_limits_passes_unchanged():
    cmd = np.array([0.01, -0.02])
    out = apply_limits(cmd, np.array([0.005, -0.015]), 0.01)
    assert np.array_equal(out.applied, cmd)
    assert not out.saturated


def test_rate_then_position_limits():
    dt = 0.01
    out = apply_limits(np.array([0.0, 1.0]), np.array([0.0, 0.0]), dt)
    assert out.applied[1] == pytest.approx(DEFAULT_LIMITS.rate[1] * dt)
    assert out.rate_limited.tolist() == [False, True]
    near_stop = DEFAULT_LIMITS.position[1] - 1e-4
    out = apply_limits(np.array([0.0, 1.0]), np.array([0.0, near_stop]), dt)
    assert out.applied[1] == pytest.approx(DEFAULT_LIMITS.position[1])
    assert out.position_limited.tolist() == [False, True]


def test_bad_limits_rejected():
    with pytest.raises(ValueError, match="positive"):
        ActuatorLimits(position=np.array([0.1, -0.1]), rate=np.array([1.0, 1.0]))
    with pytest.raises(ValueError, match="dt"):
        apply_limits(np.zeros(2), np.zeros(2), 0.0)


@pytest.fixture(scope="module")
def laws():
    def law_at(velocity):
        rigid = linearize(velocity, flexible=False)
        return output_feedback_law(synthesize(rigid), rigid)
    return law_at(1000.0), law_at(1400.0)


def test_blend_goes_from_old_to_new(laws):
    old, new = laws
    assert np.array_equal(old.blend(new, 0.0).G_y, old.G_y)
    assert np.array_equal(old.blend(new, 1.0).G_y, new.G_y)
    mid = old.blend(new, 0.5)
    np.testing.assert_allclose(mid.G_y, 0.5 * (old.G_y + new.G_y))
    assert blend_fraction(0.25, 1.0) == 0.25
    assert blend_fraction(2.0, 1.0) == 1.0
    assert blend_fraction(0.0, 0.0) == 1.0


def test_stable_blend_is_accepted(laws):
    old, new = laws
    check = require_stable_blend(linearize(1400.0), old, new)
    assert check.stable


def test_blend_through_an_unstable_frozen_loop_is_refused(laws):
    old, _ = laws
    # A law with the pitch-rate and alpha gains reversed destabilizes the frozen loop.
    bad = ControlLaw(old.surfaces, old.measurements, -old.G_y, old.G_thetac, old.feedthrough)
    plant = linearize(1000.0)
    assert not check_blend(plant, old, bad).stable
    with pytest.raises(BlendRefusedError, match="fraction"):
        require_stable_blend(plant, old, bad)


def test_a_slowly_diverging_phugoid_does_not_stop_the_schedule():
    """The flaperon schedule near 1950 ft/s: its phugoid is slightly unstable (doubling in
    about an hour), well inside MIL-F-8785C's Level 3 phugoid; a blend between neighbouring
    gains there is flown (refused, the following scheduler would keep the old gains to the
    top of the envelope)."""
    from fsw_sas.blend import MAX_DIVERGENCE_PER_S
    from fsw_sas.schedule import synthesize_schedule

    schedule = synthesize_schedule([1900.0, 2000.0], flexible=True, gamma=1.0, beta=0.0)
    plant = linearize(1950.0, flexible=True)
    check = require_stable_blend(plant, schedule.law(1940.0), schedule.law(1950.0))
    assert 0.0 < check.max_real.max() <= MAX_DIVERGENCE_PER_S
