"""Lockstep graph in one process against the offline sampled-data loop and continuous time."""

from __future__ import annotations

import time

import numpy as np
import pytest

pytest.importorskip("rclpy")

from fsw_bringup_scripts.graph import GraphConfig, run_lockstep
from fsw_bringup_scripts.injector import pulse
from fsw_plant.contract.runtime import make_executor
from fsw_plant.contract.units import gust_to_si
from fsw_plant.plant_node import PlantNode
from fsw_sas.designs import design_law
from fsw_sas.offline import continuous_impulse, continuous_initial, sampled_loop

DT = 0.001
DURATION = 1.5
GUST_FT_S = 8.73


@pytest.fixture(scope="module")
def flexible_gains():
    return design_law(1000.0, flexible=True)


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def _gust_config(gains, executor: str) -> GraphConfig:
    return GraphConfig(velocity_ft_s=1000.0, flexible=True, dt=DT, duration=DURATION,
                       law=gains, injection=pulse(GUST_FT_S), executor=executor)


@pytest.mark.parametrize("executor", ["events", "single"])
def test_gust_pulse_matches_offline_sampled_loop(ros_context, flexible_gains, executor,
                                                capfd):
    rec, nodes = run_lockstep(_gust_config(flexible_gains, executor),
                              ("plant", "sas", "injector"), context=ros_context)
    n = round(DURATION / DT)
    gust = np.zeros(n)
    gust[0] = GUST_FT_S
    ref = sampled_loop(1000.0, True, flexible_gains, DT, n, gust_ft_s=gust)
    assert len(rec.t) == n + 1
    np.testing.assert_allclose(rec.t, ref.t, rtol=0.0, atol=1e-12)
    with capfd.disabled():
        print(f"\none process ({executor}): graph vs offline sampled loop, max relative error "
              f"x {_relative(rec.x, ref.x):.1e}, u {_relative(rec.u[:n], ref.u):.1e}")
    assert _relative(rec.x, ref.x) < 1e-9
    assert _relative(rec.u[:n], ref.u) < 1e-9
    assert nodes["plant"].protocol.timeouts == 0


def test_gust_node_pulse_matches_offline_sampled_loop(ros_context, flexible_gains):
    """fsw_gust's node (sharp gust, pulse width dt) in place of the stand-in injector."""
    config = GraphConfig(velocity_ft_s=1000.0, flexible=True, dt=DT, duration=DURATION,
                         law=flexible_gains, gust_parameters={
                             "gust_type": "sharp", "gust_amplitude": gust_to_si(GUST_FT_S),
                             "pulse_width": DT, "dt": DT,
                             "stick_noise": False})
    rec, nodes = run_lockstep(config, ("plant", "sas", "gust"), context=ros_context)
    n = round(DURATION / DT)
    gust = np.zeros(n)
    gust[0] = GUST_FT_S
    ref = sampled_loop(1000.0, True, flexible_gains, DT, n, gust_ft_s=gust)
    assert _relative(rec.x, ref.x) < 1e-9
    assert nodes["plant"].protocol.timeouts == 0


def test_initial_condition_converges_to_continuous(ros_context, flexible_gains, capfd):
    x0 = [0.0, GUST_FT_S / 1000.0, 0.0, 0.0, 0.0, 0.0]
    config = GraphConfig(flexible=True, dt=DT, duration=DURATION, initial_state=x0,
                         law=flexible_gains)
    rec, _ = run_lockstep(config, context=ros_context)
    ref = continuous_initial(1000.0, True, flexible_gains, rec.t, np.array(x0))
    errors = {name: _relative(rec.x[:, i], ref.x[:, i]) for i, name in enumerate(rec.states)}
    with capfd.disabled():
        print("\ngraph at dt = 1 ms vs continuous time, max relative error per state: "
              + ", ".join(f"{name} {e:.2%}" for name, e in errors.items()))
    for i, name in enumerate(rec.states):
        assert _relative(rec.x[:, i], ref.x[:, i]) < 0.01, name


def test_gust_impulse_converges_to_continuous(ros_context, flexible_gains):
    """A one-sample gust pulse of area a tends to the impulse a. The surfaces answer the gust
    feedthrough (n_z) one sample late, an O(dt) error: from t = 2 dt on it is 10 % on theta at
    dt = 1 ms and 1.1 % at dt = 0.1 ms, so this comparison runs at 0.1 ms with 2 %. (The
    initial-condition test above holds 1 % at 1 ms: no feedthrough of a disturbance there.)"""
    dt = 1e-4
    config = GraphConfig(velocity_ft_s=1000.0, flexible=True, dt=dt, duration=0.5,
                         law=flexible_gains, injection=pulse(GUST_FT_S), executor="events")
    rec, _ = run_lockstep(config, ("plant", "sas", "injector"), context=ros_context)
    ref = continuous_impulse(1000.0, True, flexible_gains, rec.t, GUST_FT_S * dt)
    for name in rec.states:
        j = rec.states.index(name)
        error = np.max(np.abs(rec.x[2:, j] - ref.x[2:, j])) / np.max(np.abs(ref.x[:, j]))
        assert error < 0.02, name


def test_two_runs_are_bit_identical(ros_context, flexible_gains):
    first, _ = run_lockstep(_gust_config(flexible_gains, "events"), ("plant", "sas", "injector"),
                            context=ros_context)
    second, _ = run_lockstep(_gust_config(flexible_gains, "events"),
                             ("plant", "sas", "injector"), context=ros_context)
    assert first.x.tobytes() == second.x.tobytes()
    assert first.u.tobytes() == second.u.tobytes()


def test_lockstep_timeout_reported_without_sas(ros_context):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from rclpy.parameter import Parameter

    from fsw_sas.sas_node import SasNode

    seen: list[DiagnosticStatus] = []
    plant = PlantNode(ros_context, parameter_overrides=[
        Parameter("lockstep_timeout", value=0.3), Parameter("duration", value=1.0)])
    # A SAS that exists long enough to be discovered, then goes away: step 0 is published.
    sas = SasNode(ros_context)
    listener = plant.create_subscription(
        DiagnosticArray, "/diagnostics", lambda m: seen.extend(m.status), 10)
    executor = make_executor("single", ros_context)
    executor.add_node(plant)
    try:
        deadline = time.monotonic() + 5.0
        while not plant.protocol.started and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        assert plant.protocol.started
        # Step 0 is published again quietly for lockstep_timeout + 5 s before it times out.
        deadline = time.monotonic() + 10.0
        while plant.protocol.timeouts == 0 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        deadline = time.monotonic() + 1.0
        while not any(s.level == DiagnosticStatus.ERROR for s in seen) and (
                time.monotonic() < deadline):
            executor.spin_once(timeout_sec=0.05)
    finally:
        executor.shutdown(timeout_sec=2.0)
        plant.destroy_subscription(listener)
        plant.destroy_node()
        sas.destroy_node()
    assert plant.protocol.timeouts >= 1
    assert plant.protocol.k == 0
    errors = [s for s in seen if s.level == DiagnosticStatus.ERROR]
    assert errors and "lockstep timeout" in errors[0].message
