"""The one control-law type: validation, the gains.* parameters, blending, the sampled form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fsw_plant.model import linearize
from fsw_sas.control_law import ControlLaw, LawError
from fsw_sas.designs import design_law


@pytest.fixture(scope="module")
def law() -> ControlLaw:
    return design_law(1000.0, flexible=True, gamma=1.0)


def test_parameters_round_trip_exactly(law):
    again = ControlLaw.from_parameters(law.parameters())
    for name in ("G_y", "G_thetac", "feedthrough", "K_y", "K_u", "K_c"):
        np.testing.assert_array_equal(getattr(again, name), getattr(law, name))
    assert (again.surfaces, again.measurements, again.description) == (
        law.surfaces, law.measurements, law.description)


@pytest.mark.parametrize(("change", "reason"), [
    ({"gains.surfaces": []}, "must not be empty"),
    ({"gains.surfaces": ["elevator", "canard"]}, "unknown names: elevator"),
    ({"gains.measurements": ["q", "q", "u0", "n_z", "theta", "Z_T"]}, "duplicate names"),
    ({"gains.G_y": [1.0]}, "gains.G_y needs 12 values"),
    ({"gains.G_thetac": [math.nan, 0.0]}, "gains.G_thetac has non-finite values"),
    ({"gains.feedthrough": ["x"] * 12}, "gains.feedthrough must be numbers"),
])
def test_invalid_gains_make_no_law(law, change, reason):
    with pytest.raises(LawError, match=reason):
        ControlLaw.from_parameters({**law.parameters(), **change})


def test_an_unsolvable_algebraic_loop_is_refused():
    # G_y D_m = 1 for one surface and one measurement: I - G_y D_m is singular.
    with pytest.raises(LawError, match="singular"):
        ControlLaw(("canard",), ("n_z",), [[2.0]], [0.0], [[0.5]])


def test_an_empty_feedthrough_means_none(law):
    naive = ControlLaw.from_parameters({**law.parameters(), "gains.feedthrough": []})
    np.testing.assert_array_equal(naive.K_y, law.G_y)
    np.testing.assert_array_equal(naive.K_u, np.zeros((2, 2)))


def test_the_sampled_law_is_the_continuous_law_at_the_instants(law):
    """With D_m the plant's feedthrough, u_k = K_y y_k + K_u u_{k-1} + K_c theta_c solves
    u = G_y (C x + D u) + G_thetac theta_c whatever u_{k-1} was."""
    plant = linearize(1000.0)
    C = np.asarray(plant.C)
    x = np.array([1e-3, 0.01, 0.002, -0.03, 1e-4, 0.02])
    u_prev = np.array([0.004, -0.002])
    theta_c = 0.05
    y = C @ x + law.feedthrough @ u_prev             # measured with the held surfaces
    u = law.command(y, u_prev, theta_c)
    np.testing.assert_allclose(u, law.G_y @ (C @ x + law.feedthrough @ u) + law.G_thetac * theta_c,
                               rtol=1e-12, atol=1e-15)


def test_blend_mixes_gains_and_feedthrough_and_checks_names(law):
    other = design_law(1400.0, flexible=True, gamma=1.0)
    mid = law.blend(other, 0.25)
    np.testing.assert_allclose(mid.G_y, 0.75 * law.G_y + 0.25 * other.G_y, rtol=1e-15)
    np.testing.assert_allclose(mid.feedthrough, 0.75 * law.feedthrough + 0.25 * other.feedthrough,
                               rtol=1e-15)
    assert mid.description == other.description
    np.testing.assert_array_equal(law.blend(other, 2.0).G_y, other.G_y)  # clipped to 1
    with pytest.raises(LawError, match="different surfaces"):
        law.blend(design_law(1000.0), 0.5)
