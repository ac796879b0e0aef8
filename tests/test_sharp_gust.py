"""The sharp-edged gust: initial-condition equivalent vs a step through the gust input."""

from __future__ import annotations

import numpy as np
import pytest

from fsw_plant import linearize
from fsw_plant.sampled_plant import discretize
from fsw_sas.implementation import output_feedback_law, output_feedback_loop
from fsw_sas.responses import sharp_gust_response
from fsw_sas.synthesis import synthesize

GUST = 8.73


def step_gust_states(loop, dt: float, steps: int) -> np.ndarray:
    """States after a step gust of GUST ft/s at t = 0 (exact ZOH, kinematic alpha)."""
    iw = list(loop.input_labels).index("gust")
    Ad, Bd = discretize(loop.A, loop.B[:, [iw]], dt)
    x = np.zeros(loop.nstates)
    out = [x]
    for _ in range(steps):
        x = Ad @ x + Bd[:, 0] * GUST
        out.append(x)
    return np.array(out)


@pytest.mark.parametrize("velocity", [1000.0, 1400.0])
def test_step_gust_equals_the_initial_condition_equivalent(velocity):
    plant = linearize(1000.0)
    design = synthesize(plant)
    law = output_feedback_law(design, plant, outputs=tuple(plant.output_labels))
    loop = output_feedback_loop(linearize(velocity), law)
    ic = sharp_gust_response(loop, velocity, dt=0.001, t_final=2.0)
    x = step_gust_states(loop, 0.001, len(ic.time) - 1)
    q_err = np.max(np.abs(x[:, 3] - ic.q)) / np.max(np.abs(ic.q))
    alpha_air = x[:, 1] + GUST / velocity
    a_err = np.max(np.abs(alpha_air - ic.alpha)) / np.max(np.abs(ic.alpha))
    assert q_err < 0.005
    assert a_err < 0.005
    assert ic.alpha[0] == pytest.approx(GUST / velocity)


def test_sharp_gust_rejects_bad_velocity():
    plant = linearize(1000.0)
    loop = output_feedback_loop(plant, output_feedback_law(
        synthesize(plant), plant, outputs=tuple(plant.output_labels)))
    with pytest.raises(ValueError, match="velocity"):
        sharp_gust_response(loop, 0.0)
