"""The elastic weights of the cost (Z_T_dot, Z_T): zero is today's design bit for bit, a
positive weight damps the bending mode, batched equals one-at-a-time, files carry it."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fsw_plant import linearize
from fsw_sas.eigen import group_shares
from fsw_sas.schedule import GainSchedule, synthesize_schedule, synthesize_schedule_scipy
from fsw_sas.synthesis import SynthesisError, riccati_residual, synthesize

GRID = np.linspace(500.0, 2000.0, 7)
CASES = [(0.0, 1.0), (1.0, 0.0), (1.0, 1.0)]


@pytest.fixture(scope="module")
def flex():
    return linearize(1000.0)


@pytest.mark.parametrize("weights", CASES)
def test_zero_elastic_weight_is_todays_design_bit_for_bit(flex, weights):
    gamma, beta = weights
    today = synthesize(flex, gamma=gamma, beta=beta)
    zero = synthesize(flex, gamma=gamma, beta=beta, z_t_dot_weight=0.0, z_t_weight=0.0)
    for name in ("G_x", "G_thetac", "riccati", "closed_loop_eigenvalues"):
        assert np.array_equal(getattr(today, name), getattr(zero, name)), name
    s_today = synthesize_schedule(GRID, gamma=gamma, beta=beta, flexible=True)
    s_zero = synthesize_schedule(GRID, gamma=gamma, beta=beta, flexible=True,
                                 z_t_dot_weight=0.0, z_t_weight=0.0)
    assert np.array_equal(s_today.G_y, s_zero.G_y)
    assert np.array_equal(s_today.G_thetac, s_zero.G_thetac)


def _bending_damping(design) -> float:
    """Damping ratio of the most bending-dominated closed-loop root (1 if it is real)."""
    plant = linearize(1000.0)
    cols = [plant.input_labels.index(s) for s in design.surfaces]
    lam, vec = np.linalg.eig(plant.A + plant.B[:, cols] @ design.G_x)
    i = int(np.argmax(group_shares(vec, design.states)["bending"]))
    return float(-lam[i].real / abs(lam[i]))


def test_a_rate_weight_damps_the_bending_mode_and_stays_optimal(flex):
    base = synthesize(flex, gamma=0.0, beta=1.0)
    weighted = synthesize(flex, gamma=0.0, beta=1.0, z_t_dot_weight=5.0)
    # The canard design's bending root goes from zeta 0.165 to 0.437 at weight 5 (the model
    # with the twisting wing, whose flaperon is a weak bending actuator: 0.20 at weight 5);
    # the assertion only asks for a clear increase.
    assert _bending_damping(weighted) > _bending_damping(base) + 0.2
    assert riccati_residual(weighted, flex) < 1e-11
    both = synthesize(flex, gamma=1.0, beta=1.0, z_t_dot_weight=0.3, z_t_weight=2.0)
    assert riccati_residual(both, flex) < 1e-11
    assert (both.z_t_dot_weight, both.z_t_weight) == (0.3, 2.0)


def test_elastic_weight_errors(flex):
    with pytest.raises(SynthesisError, match="z_t_dot_weight > 0 needs"):
        synthesize(linearize(1000.0, flexible=False), z_t_dot_weight=1.0)
    with pytest.raises(SynthesisError, match="z_t_weight must be finite and >= 0"):
        synthesize(flex, z_t_weight=-1.0)
    with pytest.raises(SynthesisError, match="z_t_dot_weight must be finite"):
        synthesize_schedule(GRID, flexible=True, z_t_dot_weight=float("nan"))


@pytest.mark.parametrize("weights", CASES)
def test_weighted_schedule_equals_the_scipy_reference(weights):
    gamma, beta = weights
    kw = {"gamma": gamma, "beta": beta, "flexible": True, "z_t_dot_weight": 0.5}
    fast, ref = synthesize_schedule(GRID, **kw), synthesize_schedule_scipy(GRID, **kw)
    for a, b in ((fast.G_y, ref.G_y), (fast.G_thetac, ref.G_thetac)):
        scale = np.abs(b).reshape(len(GRID), -1).max(axis=1)
        assert np.all(np.abs(a - b).reshape(len(GRID), -1).max(axis=1) < 1e-9 * scale)
    assert fast.z_t_dot_weight == 0.5


def test_schedule_file_carries_the_weights(tmp_path):
    schedule = synthesize_schedule(GRID, gamma=1.0, beta=0.0, flexible=True,
                                   z_t_dot_weight=0.5, z_t_weight=0.25)
    path = tmp_path / "s.json"
    schedule.save(path)
    loaded = GainSchedule.load(path)
    assert (loaded.z_t_dot_weight, loaded.z_t_weight) == (0.5, 0.25)
    doc = json.loads(path.read_text())
    del doc["z_t_dot_weight"], doc["z_t_weight"]
    path.write_text(json.dumps(doc))
    assert GainSchedule.load(path).z_t_dot_weight == 0.0
