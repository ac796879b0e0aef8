"""The velocity profile and the plant that flies it (pure, no ROS): breakpoint rules, the
airspeed against sim time, the model grid against linearizing at the exact speed, and the
plant's frozen-coefficient step on the profile."""

from __future__ import annotations

import numpy as np
import pytest

from fsw_plant.linear_model import linear_model
from fsw_plant.model import batch_matrices, coefficients
from fsw_plant.plant_params import profile_problem
from fsw_plant.sampled_plant import SampledPlant, discretize, model_grid
from fsw_plant.velocity_profile import VelocityProfile

DT = 0.001


@pytest.mark.parametrize(("values", "reason"), [
    ([0.0], "pairs"),
    ([0.0, 600.0, 0.0, 700.0], "increase"),
    ([-1.0, 600.0], "start at >= 0 s"),
    ([0.0, 600.0, 2.0, float("nan")], "finite"),
    ([0.0, 600.0, 1.0, -5.0], "> 0 ft/s"),
])
def test_bad_profiles_name_the_rule(values, reason):
    with pytest.raises(ValueError, match=reason):
        VelocityProfile.from_flat(values)
    assert reason in profile_problem(values)


def test_the_plant_refuses_airspeeds_outside_the_model():
    assert "100..3000 ft/s, got 600..3500" in profile_problem([0.0, 600.0, 10.0, 3500.0])
    assert profile_problem([]) == ""
    assert profile_problem([0.0, 600.0, 60.0, 2400.0]) == ""


def test_velocity_is_piecewise_linear_and_held_outside():
    profile = VelocityProfile.from_flat([1.0, 600.0, 3.0, 1000.0, 4.0, 1000.0, 5.0, 800.0])
    assert profile.flat() == [1.0, 600.0, 3.0, 1000.0, 4.0, 1000.0, 5.0, 800.0]
    assert profile.velocity(0.0) == 600.0
    assert profile.velocity(2.0) == pytest.approx(800.0, rel=1e-15)
    assert profile.velocity(3.5) == 1000.0
    assert profile.velocity(4.5) == pytest.approx(900.0, rel=1e-15)
    assert profile.velocity(99.0) == 800.0
    assert profile.bounds == (600.0, 1000.0)
    assert profile.duration == 5.0


def test_ramp_takes_the_time_its_acceleration_needs():
    ramp = VelocityProfile.ramp(600.0, 2400.0, 30.0, start=2.0)
    assert ramp.t == (2.0, 62.0) and ramp.v == (600.0, 2400.0)
    with pytest.raises(ValueError, match="acceleration must be > 0"):
        VelocityProfile.ramp(600.0, 2400.0, 0.0)


def test_grid_points_are_the_batch_models_and_midpoints_are_close():
    grid = model_grid(600.0, 2400.0, DT)
    assert grid.velocities[0] == 600.0 and grid.velocities[-1] >= 2400.0
    A, B, C, D = batch_matrices(coefficients(flexible=True), grid.velocities[[0, 700]])
    Ad, Bd = discretize(A, B, DT)
    for got, exact in zip(grid.at(1300.0), (Ad[1], Bd[1], C[1], D[1]), strict=True):
        np.testing.assert_array_equal(got, exact)
    # The interpolation error is (h^2 / 8) |d^2 M / dV^2| at 1 ft/s grid steps:
    # benchmarks/bench_profile.py measures at most 1.1e-5 of the largest entry over
    # 600-2400 ft/s; 2e-5 leaves room for the points sampled here, not for a wrong grid
    # (a 2 ft/s grid or an off-by-one interval gives 4e-5 or more).
    for v in (600.5, 1032.5, 1777.5, 2399.5):
        model = linear_model(v, flexible=True)
        Ad_v, Bd_v = discretize(model.A, model.B, DT)
        for got, exact in zip(grid.at(v), (Ad_v, Bd_v, model.C, model.D), strict=True):
            assert np.max(np.abs(got - exact)) <= 2e-5 * np.max(np.abs(exact)), v


def test_grid_clamps_outside_its_range():
    grid = model_grid(800.0, 900.0, DT)
    for below, edge in ((700.0, 0), (1000.0, -1)):
        for got, stack in zip(grid.at(below), (grid.Ad, grid.Bd, grid.C, grid.D), strict=True):
            np.testing.assert_allclose(got, stack[edge], rtol=0, atol=1e-15)


def test_the_plant_flies_the_model_of_each_steps_airspeed():
    profile = VelocityProfile.ramp(600.0, 2400.0, 3000.0)     # 0.6 s of ramp
    plant = SampledPlant(1000.0, DT, profile=profile)
    assert plant.velocity_ft_s == 600.0
    grid = model_grid(600.0, 2400.0, DT)
    speeds = []
    for _ in range(700):
        assert not plant.step(np.zeros(2), 0.0).departed
        speeds.append(plant.velocity_ft_s)
        assert plant.velocity_ft_s == pytest.approx(profile.velocity(plant.k * DT), abs=1e-9)
        if plant.k == 350:
            for got, expected in zip((plant.Ad, plant.Bd, plant.C, plant.D),
                                     grid.at(plant.velocity_ft_s), strict=True):
                np.testing.assert_array_equal(got, expected)
    assert speeds[-1] == 2400.0 and np.all(np.diff(speeds) >= 0.0)


def test_a_constant_profile_flies_like_the_fixed_plant():
    fixed = SampledPlant(1200.0, DT)
    flown = SampledPlant(1000.0, DT, profile=VelocityProfile((0.0,), (1200.0,)))
    rng = np.random.default_rng(3)
    for _ in range(500):
        surfaces, gust = rng.normal(0.0, 0.01, 2), float(rng.normal(0.0, 5.0))
        fixed.step(surfaces, gust)
        flown.step(surfaces, gust)
    # Same model from two code paths (batch and single linearization): rounding only.
    np.testing.assert_allclose(flown.x, fixed.x, rtol=1e-9, atol=1e-12)
