"""The graph's loop with law changes, offline (pure, no ROS): with no change it is the fixed-gain
loop of fsw_sas.offline.fly; the scheduler's rule pushes past its threshold; a flight's own
changes replayed give the same flight, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from fsw_plant.sampled_plant import SampledPlant
from fsw_plant.velocity_profile import VelocityProfile
from fsw_sas.designs import design_law
from fsw_sas.offline import fly
from fsw_sas.schedule import synthesize_schedule
from fsw_sas.scheduled_flight import fly_changes, fly_schedule

DT = 0.001
STEPS = 1500


@pytest.fixture(scope="module")
def schedule():
    return synthesize_schedule([800.0, 1000.0, 1200.0, 1400.0], flexible=True)


def _disturbances(steps: int = STEPS) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(11)
    return rng.normal(0.0, 3.0, steps), rng.normal(0.0, 0.02, steps)


def test_without_changes_it_is_the_fixed_gain_loop():
    law = design_law(1000.0, flexible=True)
    gust, stick = _disturbances()
    flown = fly_changes(SampledPlant(1000.0, DT), law, 1000.0, [], gust, stick)
    reference = fly(SampledPlant(1000.0, DT), law, gust, stick)
    np.testing.assert_array_equal(flown.x, reference.x)
    assert not flown.departed and len(flown.changes) == 1 and flown.changes[0].t_ns == 0


def test_the_schedule_is_pushed_past_the_threshold_and_replays_exactly(schedule):
    profile = VelocityProfile.ramp(900.0, 1300.0, 300.0)       # 400 ft/s in 1.33 s
    gust, stick = _disturbances()
    predicted = fly_schedule(SampledPlant(900.0, DT, profile=profile), schedule.law, 20.0,
                             gust, stick)
    assert not predicted.departed
    speeds = [c.velocity_ft_s for c in predicted.changes]
    assert speeds[0] == 900.0 and len(speeds) > 15
    assert np.all(np.diff(speeds) > 20.0) and np.all(np.diff(speeds) < 20.0 + 300.0 * DT * 1.01)
    k = np.array([c.t_ns for c in predicted.changes]) // 1_000_000
    # Each push flies from the sample after the airspeed that moved past the threshold.
    heard = [profile.velocity((step - 1) * DT) for step in k[1:]]
    np.testing.assert_allclose(heard, speeds[1:], rtol=1e-12)
    law_speed = predicted.law_velocity()
    assert law_speed[k[3]] == speeds[3] and law_speed[k[3] - 1] == speeds[2]
    replayed = fly_changes(SampledPlant(900.0, DT, profile=profile), schedule.law(900.0),
                           900.0, predicted.changes, gust, stick)
    np.testing.assert_array_equal(replayed.x, predicted.x)
    np.testing.assert_array_equal(replayed.u, predicted.u)
    assert replayed.changes == predicted.changes


def test_a_change_off_the_sample_grid_is_refused():
    law = design_law(1000.0)
    flown = fly_changes(SampledPlant(1000.0, DT, flexible=False), law, 1000.0, [], *(
        np.zeros(3),) * 2)
    (first,) = flown.changes
    bad = type(first)(1_500_000 + 1, law, 1000.0, 0.0)
    with pytest.raises(ValueError, match="is not a sample of dt"):
        fly_changes(SampledPlant(1000.0, DT, flexible=False), law, 1000.0, [bad],
                    np.zeros(3), np.zeros(3))
