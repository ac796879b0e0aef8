"""Vectorized gain schedule: equality with the scipy loop, save/load and file errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fsw_sas.schedule import (
    FLEXIBLE_OUTPUTS,
    GainSchedule,
    ScheduleFileError,
    synthesize_schedule,
    synthesize_schedule_scipy,
)

GRID = np.linspace(500.0, 2000.0, 12)


@pytest.mark.parametrize("flexible", [False, True])
@pytest.mark.parametrize("weights", [(0.0, 1.0), (1.0, 1.0)])
def test_schedule_equals_the_one_at_a_time_scipy_schedule(flexible, weights):
    gamma, beta = weights
    fast = synthesize_schedule(GRID, gamma=gamma, beta=beta, flexible=flexible)
    ref = synthesize_schedule_scipy(GRID, gamma=gamma, beta=beta, flexible=flexible)
    assert fast.surfaces == ref.surfaces and fast.outputs == ref.outputs
    for a, b in ((fast.G_y, ref.G_y), (fast.G_thetac, ref.G_thetac)):
        scale = np.abs(b).reshape(len(GRID), -1).max(axis=1)
        diff = np.abs(a - b).reshape(len(GRID), -1).max(axis=1)
        assert np.all(diff < 1e-9 * scale)


def test_flexible_schedule_feeds_back_all_six_outputs():
    s = synthesize_schedule(GRID, flexible=True)
    assert s.outputs == FLEXIBLE_OUTPUTS and s.G_y.shape == (12, 1, 6) and s.flexible


@pytest.fixture
def saved(tmp_path):
    schedule = synthesize_schedule(GRID, gamma=1.0, beta=1.0)
    path = tmp_path / "schedule.json"
    schedule.save(path)
    return schedule, path


def test_save_load_round_trip(saved):
    schedule, path = saved
    loaded = GainSchedule.load(path)
    np.testing.assert_array_equal(loaded.G_y, schedule.G_y)
    np.testing.assert_array_equal(loaded.G_thetac, schedule.G_thetac)
    np.testing.assert_array_equal(loaded.velocities, schedule.velocities)
    assert (loaded.surfaces, loaded.outputs, loaded.rho, loaded.gamma, loaded.beta,
            loaded.tau_n, loaded.flexible) == (schedule.surfaces, schedule.outputs,
                                               schedule.rho, schedule.gamma, schedule.beta,
                                               schedule.tau_n, schedule.flexible)
    np.testing.assert_array_equal(loaded.law(1234.5).G_y, schedule.law(1234.5).G_y)


def _edit(path, **changes):
    doc = json.loads(path.read_text())
    for key, value in changes.items():
        if value is None:
            del doc[key]
        else:
            doc[key] = value
    path.write_text(json.dumps(doc))


@pytest.mark.parametrize("changes, field", [
    ({"rho": "25"}, "rho"),
    ({"rho": True}, "rho"),
    ({"rho": 0.0}, "rho"),
    ({"beta": -1.0}, "beta"),
    ({"tau_n": None}, "tau_n"),
    ({"G_y": [[[1.0]]]}, "G_y"),
    ({"G_thetac": [[1.0, "x"]]}, "G_thetac"),
    ({"velocities_ft_s": [1000.0, 900.0]}, "velocities_ft_s"),
    ({"surfaces": ["elevator"]}, "surfaces"),
    ({"outputs": "q"}, "outputs"),
    ({"flexible": "yes"}, "flexible"),
])
def test_bad_fields_are_named(saved, changes, field):
    _, path = saved
    _edit(path, **changes)
    with pytest.raises(ScheduleFileError) as err:
        GainSchedule.load(path)
    assert str(path) in str(err.value) and repr(field) in str(err.value)


def test_truncated_and_missing_files_are_named(saved, tmp_path):
    _, path = saved
    text = path.read_text()
    path.write_text(text[: len(text) // 2])
    with pytest.raises(ScheduleFileError, match="not valid JSON") as err:
        GainSchedule.load(path)
    assert str(path) in str(err.value)
    missing = tmp_path / "nope.json"
    with pytest.raises(ScheduleFileError, match="cannot read") as err:
        GainSchedule.load(missing)
    assert str(missing) in str(err.value)
    path.write_text("[1, 2]")
    with pytest.raises(ScheduleFileError, match="JSON object"):
        GainSchedule.load(path)
