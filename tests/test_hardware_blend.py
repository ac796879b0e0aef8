"""The ``ideal`` profile's blend check is the loop the graph flies: the 1 ms sampled loop with
each blended law's own feedthrough compensation, not the continuous loop (which solves the
algebraic loop with the plant's D and so cannot see a law whose D_m leaves a one-sample loop
K_y (D - D_m) that diverges at the Nyquist frequency)."""

from __future__ import annotations

import numpy as np
import pytest

from fsw_plant.linear_model import linear_model
from fsw_plant.sampled_plant import SampledPlant
from fsw_sas.blend import MAX_DIVERGENCE_PER_S, BlendRefusedError, check_blend, require_stable_blend
from fsw_sas.control_law import ControlLaw
from fsw_sas.designs import design_law
from fsw_sas.offline import fly

VELOCITY = 1000.0
DT = 1e-3


@pytest.fixture(scope="module")
def laws() -> tuple[ControlLaw, ControlLaw]:
    """The default design point and the same gains without feedthrough compensation."""
    law = design_law(VELOCITY, flexible=True)
    return law, ControlLaw.naive(law.surfaces, law.measurements, law.G_y, law.G_thetac)


def test_the_continuous_check_misses_what_the_sampled_check_refuses(laws):
    old, new = laws
    plant = linear_model(VELOCITY)
    assert check_blend(plant, old, new).stable                # the blind spot
    sampled = check_blend(plant, old, new, dt=DT)
    assert not sampled.stable
    assert sampled.max_real[0] == pytest.approx(check_blend(plant, old, new).max_real[0],
                                                rel=1e-3)   # the same loop where D_m is right
    with pytest.raises(BlendRefusedError, match="fraction"):
        require_stable_blend(plant, old, new, DT)


def test_old_gains_already_diverging_on_the_new_plant_may_blend_towards_gains_that_fly():
    """The 1000 ft/s design on the 1400 ft/s plant keeps a diverging one-sample loop in the
    sampled loop (its D_m is 1000 ft/s's); the blend to the 1400 ft/s design only gets
    better, so it is flown, as the scheduler's reload in tests/test_node_blend.py needs."""
    old, new = design_law(VELOCITY, flexible=True), design_law(1400.0, flexible=True)
    plant = linear_model(1400.0)
    check = require_stable_blend(plant, old, new, DT)
    assert check.max_real[0] > MAX_DIVERGENCE_PER_S >= check.max_real[-1]
    assert np.all(check.max_real <= check.max_real[0])


def test_the_sampled_check_predicts_the_flown_loop(laws):
    """The first refused fraction's divergence rate is the one the offline loop (the graph's,
    bit for bit) shows when it flies that blended law."""
    old, new = laws
    check = check_blend(linear_model(VELOCITY), old, new, dt=DT)
    k = int(np.argmax(check.max_real > MAX_DIVERGENCE_PER_S))
    law = old.blend(new, check.fractions[k])
    x0 = np.zeros(6)
    x0[1] = 1e-6
    steps = 600
    run = fly(SampledPlant(VELOCITY, DT, flexible=True, x0=x0), law, np.zeros(steps),
              np.zeros(steps))
    assert len(run.x) == steps + 1                               # no departure yet
    size = np.linalg.norm(run.x, axis=1)
    flown = np.log(size[-1] / size[-101]) / (100 * DT)
    assert flown == pytest.approx(check.max_real[k], rel=0.02)


def test_the_sas_node_refuses_a_blend_only_the_sampled_loop_shows(ros_context, laws):
    pytest.importorskip("rclpy")
    from node_graph import PacedGraph
    from rclpy.parameter import Parameter

    graph = PacedGraph(ros_context)
    try:
        graph.start()
        for k in range(5):
            graph.step(k)
        sas = graph.sas
        before = list(sas.get_parameter("gains.feedthrough").value)
        zero = [0.0] * len(before)
        result = sas.set_parameters_atomically([Parameter("gains.feedthrough", value=zero)])
        assert not result.successful and "blend refused" in result.reason, result.reason
        assert list(sas.get_parameter("gains.feedthrough").value) == before
        assert sas.refused_blends == 1
        for k in range(5, 10):
            graph.step(k)
        ref = graph.reference(10)
        assert np.max(np.abs(graph.recorded(10) - ref.x)) / np.max(np.abs(ref.x)) < 1e-9
    finally:
        graph.close()
