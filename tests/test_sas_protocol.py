"""The SAS's protocol as a plain object, case by case, with a fake clock (no ROS)."""

from __future__ import annotations

import numpy as np
import pytest

from fsw_plant.actuators import DEFAULT_LIMITS
from fsw_sas.control_law import ControlLaw
from fsw_sas.designs import design_law
from fsw_sas.sas_protocol import Answer, Log, SasProtocol, SasSettings

DT_NS = 1_000_000
NAMES = ("u0", "n_z", "theta", "q")


@pytest.fixture(scope="module")
def law() -> ControlLaw:
    return design_law(1000.0)


class World:
    def __init__(self) -> None:
        self.now = 50.0
        self.commands = True

    def clock(self) -> float:
        return self.now


def make(law: ControlLaw, world: World, **settings) -> SasProtocol:
    settings = {"join_grace": 0.0, **settings}
    return SasProtocol(law, SasSettings(**settings), "/fsw/measurements",
                       "/fsw/pitch_rate_command", world.clock, lambda: world.commands)


def y_of(k: int) -> tuple[float, ...]:
    return (1e-4 * k, 0.01 * np.sin(0.1 * k), 0.0, 0.02 * np.cos(0.2 * k))


def sample(protocol: SasProtocol, k: int) -> list:
    return protocol.on_sample(*divmod(k * DT_NS, 1_000_000_000), NAMES, y_of(k))


def command(protocol: SasProtocol, k: int, theta_c: float) -> list:
    return protocol.on_command(*divmod(k * DT_NS, 1_000_000_000), theta_c)


def test_each_sample_is_answered_with_the_command_of_its_stamp(law):
    world = World()
    protocol = make(law, world)
    u_prev = np.zeros(1)
    for k in range(20):
        theta_c = 0.01 * k
        if k % 2:
            assert sample(protocol, k) == []           # waits for its command
            (answer,) = command(protocol, k, theta_c)
        else:
            assert command(protocol, k, theta_c) == []
            (answer,) = sample(protocol, k)
        expected = law.command(np.array(y_of(k)), u_prev, theta_c)
        assert answer == Answer(0, k * DT_NS, ("canard",), expected.tolist())
        u_prev = expected
    assert protocol.answered == 20


def test_without_a_command_source_theta_c_is_zero(law):
    world = World()
    world.commands = False
    protocol = make(law, world)
    (answer,) = sample(protocol, 0)
    assert answer.u == law.command(np.array(y_of(0)), np.zeros(1), 0.0).tolist()


def test_a_missing_command_times_out_then_commands_come_back(law):
    world = World()
    protocol = make(law, world, command_timeout=0.5)
    assert sample(protocol, 0) == []
    world.now += 0.4
    assert protocol.on_tick() == []
    world.now += 0.2
    assert protocol.on_tick() == []             # late, its publisher alive: keep waiting
    assert sample(protocol, 0) == []            # the plant asks again: still waiting
    world.commands = False                      # the gust node's endpoints are gone
    log, answer = protocol.on_tick()
    assert isinstance(log, Log) and "no pitch-rate command for t = 0.000000 s" in log.text
    assert answer.u == law.command(np.array(y_of(0)), np.zeros(1), 0.0).tolist()
    assert protocol.command_lost and protocol.command_losses == 1
    (answer,) = sample(protocol, 1)                  # not waiting any more
    world.commands = True
    back = command(protocol, 2, 0.1)
    assert "commands are back" in back[0].text and not protocol.command_lost
    assert len(sample(protocol, 2)) == 1
    assert protocol.status() == ("ok", f"gains: {law.description}")


def test_stamps_first_any_then_no_past_no_far_future(law):
    world = World()
    world.commands = False
    protocol = make(law, world, future_horizon=1.0)
    assert len(protocol.on_sample(40, 0, NAMES, y_of(0))) == 1    # joins a running plant
    assert len(protocol.on_sample(40, 0, NAMES, y_of(0))) == 1    # a repeat is answered
    past = protocol.on_sample(39, 999_000_000, NAMES, y_of(0))
    future = protocol.on_sample(41, 1, NAMES, y_of(0))
    assert [type(a) for a in past + future] == [Log, Log]
    assert protocol.rejections.by_kind("/fsw/measurements")["past"] == 1
    assert protocol.rejections.by_kind("/fsw/measurements")["future"] == 1
    assert protocol.stamps.repeats == 1 and protocol.answered == 2


def test_new_gains_blend_linearly_over_the_blend_time(law):
    world = World()
    world.commands = False
    new = design_law(1400.0)
    protocol = make(law, world, blend_time=0.01)       # 10 samples of 1 ms
    sample(protocol, 0)
    (log,) = protocol.change_law(new)
    assert "blending over 0.01 s" in log.text and protocol.blending
    u_prev = np.array(protocol.u_prev)
    for k in range(1, 12):
        actions = sample(protocol, k)
        s = min((k - 1) / 10, 1.0)
        expected = law.blend(new, s).command(np.array(y_of(k)), u_prev, 0.0)
        assert actions[-1].u == pytest.approx(expected.tolist(), rel=1e-12, abs=0.0), k
        u_prev = expected
        if k == 11:
            assert "gains now" in actions[0].text
    assert not protocol.blending and protocol.law is new and protocol.blends == 1


def test_gains_switch_at_once_before_the_first_sample_or_for_other_names(law):
    world = World()
    protocol = make(law, world, blend_time=0.5)
    flexible = design_law(1000.0, flexible=True)
    assert not protocol.would_blend(design_law(1400.0))  # nothing answered yet
    (log,) = protocol.change_law(flexible)
    assert "gains now" in log.text and protocol.law is flexible and not protocol.blending


def test_commands_beyond_the_limits_are_counted_and_clipped_with_clip(law):
    world = World()
    world.commands = False
    big = ControlLaw(law.surfaces, law.measurements, 1e3 * law.G_y, law.G_thetac,
                     law.feedthrough)
    counting = make(big, world, limits=DEFAULT_LIMITS, clip=False)
    clipping = make(big, world, limits=DEFAULT_LIMITS, clip=True)
    for protocol in (counting, clipping):
        assert len(sample(protocol, 5)) == 1
        assert protocol.saturated == 1
    assert abs(counting.u_prev[0]) > np.radians(60.0) * 0.001
    assert abs(clipping.u_prev[0]) == pytest.approx(np.radians(60.0) * 0.001)
    assert counting.status() == ("warn", "surface saturation on 1 commands")


def test_the_first_sample_waits_the_join_grace_for_a_command_publisher(law):
    world = World()
    world.commands = False
    protocol = make(law, world, join_grace=1.0)
    assert sample(protocol, 0) == []
    world.now += 0.5
    assert protocol.on_tick() == []
    world.commands = True                         # the gust node appears within the grace
    (answer,) = command(protocol, 0, 0.02)
    assert answer.u == law.command(np.array(y_of(0)), np.zeros(1), 0.02).tolist()
    lone = make(law, World(), join_grace=1.0)
    lone.command_source = lambda: False
    assert sample(lone, 0) == []
    lone.clock = lambda: 100.0                    # past the grace: flown with theta_c = 0
    assert len(lone.on_tick()) == 1 and not lone.command_lost
    assert len(sample(lone, 1)) == 1              # later samples do not wait


def test_a_realtime_plant_ends_the_join_grace_with_its_next_sample(law):
    world = World()
    world.commands = False
    protocol = make(law, world, join_grace=1.0)
    assert sample(protocol, 0) == []              # waits for a command publisher ...
    world.now += 0.005
    (answer,) = sample(protocol, 1)               # ... until the plant moves on by itself
    assert answer.nanosec == DT_NS and protocol.answered == 1
    assert len(sample(protocol, 2)) == 1
