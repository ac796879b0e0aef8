"""The SAS's protocol as a plain object, case by case, with a fake clock (no ROS)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fsw_plant.actuators import DEFAULT_LIMITS
from fsw_plant.contract.actions import Log
from fsw_plant.contract.discovery import DISCOVERY_ROUND_S
from fsw_sas.control_law import ControlLaw
from fsw_sas.designs import design_law
from fsw_sas.sas_protocol import (
    MAX_COMMANDS,
    Answer,
    LawChange,
    SasGraph,
    SasProtocol,
    SasSettings,
)

DT_NS = 1_000_000
NAMES = ("u0", "n_z", "theta", "q")


@pytest.fixture(scope="module")
def law() -> ControlLaw:
    return design_law(1000.0)


class World:
    """A fake wall clock and whether a command publisher exists (the graph as the node sees
    it): ``see`` tells every protocol made in this world (the node's graph event)."""

    def __init__(self) -> None:
        self.now = 50.0
        self.commands = True
        self.protocols: list[SasProtocol] = []

    def clock(self) -> float:
        return self.now

    def see(self, commands: bool) -> None:
        self.commands = commands
        for protocol in self.protocols:
            assert protocol.on_graph(SasGraph(command_source=commands)) == []


def make(law: ControlLaw, world: World, velocity_ft_s: float = math.nan,
         **settings) -> SasProtocol:
    settings = {"join_grace": 0.0, **settings}
    protocol = SasProtocol(law, SasSettings(**settings), "/fsw/measurements",
                           "/fsw/pitch_rate_command", world.clock, velocity_ft_s)
    world.protocols.append(protocol)
    assert protocol.on_graph(SasGraph(command_source=world.commands)) == []
    return protocol


def y_of(k: int) -> tuple[float, ...]:
    return (1e-4 * k, 0.01 * np.sin(0.1 * k), 0.0, 0.02 * np.cos(0.2 * k))


def without_changes(actions: list) -> list:
    """The actions but the LawChange announcements (tested on their own below)."""
    return [a for a in actions if not isinstance(a, LawChange)]


def sample(protocol: SasProtocol, k: int) -> list:
    return without_changes(protocol.on_sample(*divmod(k * DT_NS, 1_000_000_000), NAMES,
                                              y_of(k)))


def command(protocol: SasProtocol, k: int, theta_c: float) -> list:
    return without_changes(protocol.on_command(*divmod(k * DT_NS, 1_000_000_000), theta_c))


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
    world.see(commands=False)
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
    world.see(commands=False)                   # the gust node's endpoints are gone
    log, answer = without_changes(protocol.on_tick())
    assert isinstance(log, Log) and "no pitch-rate command for t = 0.000000 s" in log.text
    assert answer.u == law.command(np.array(y_of(0)), np.zeros(1), 0.0).tolist()
    assert protocol.command_lost and protocol.command_losses == 1
    (answer,) = sample(protocol, 1)                  # not waiting any more
    world.see(commands=True)
    back = command(protocol, 2, 0.1)
    assert "commands are back" in back[0].text and not protocol.command_lost
    assert len(sample(protocol, 2)) == 1
    assert protocol.status() == ("ok", f"gains: {law.description}")


def test_stamps_first_any_then_no_past_no_far_future(law):
    world = World()
    world.see(commands=False)
    protocol = make(law, world, future_horizon=1.0)
    joined = without_changes(protocol.on_sample(40, 0, NAMES, y_of(0)))  # a running plant
    assert len(joined) == 1
    assert len(without_changes(protocol.on_sample(40, 0, NAMES, y_of(0)))) == 1  # a repeat
    past = protocol.on_sample(39, 999_000_000, NAMES, y_of(0))
    future = protocol.on_sample(41, 1, NAMES, y_of(0))
    assert [type(a) for a in past + future] == [Log, Log]
    assert protocol.rejections.by_kind("/fsw/measurements")["past"] == 1
    assert protocol.rejections.by_kind("/fsw/measurements")["future"] == 1
    assert protocol.stamps.repeats == 1 and protocol.answered == 2


def test_new_gains_blend_linearly_over_the_blend_time(law):
    world = World()
    world.see(commands=False)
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
    world.see(commands=False)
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
    world.see(commands=False)
    protocol = make(law, world, join_grace=1.0)
    assert sample(protocol, 0) == []
    world.now += 0.5
    assert protocol.on_tick() == []
    world.see(commands=True)                      # the gust node appears within the grace
    (answer,) = command(protocol, 0, 0.02)
    assert answer.u == law.command(np.array(y_of(0)), np.zeros(1), 0.02).tolist()
    alone = World()
    alone.see(commands=False)
    lone = make(law, alone, join_grace=1.0)
    assert sample(lone, 0) == []
    alone.now = 100.0                             # past the grace: flown with theta_c = 0
    assert len(without_changes(lone.on_tick())) == 1 and not lone.command_lost
    assert len(sample(lone, 1)) == 1              # later samples do not wait


def test_a_sas_joining_a_running_loop_waits_one_discovery_round(law):
    """A first sample stamped after t = 0 (a restarted SAS, say): a gust node in that loop ran
    before this SAS and is seen within a discovery round of its start; without one the sample
    is flown then, not after the whole join grace."""
    world = World()
    world.see(commands=False)
    protocol = make(law, world, join_grace=1.0)   # started at 50.0
    world.now += 0.1                              # discovered the plant, got its step 700
    assert sample(protocol, 700) == []
    world.now += DISCOVERY_ROUND_S - 0.1 - 0.01
    assert protocol.on_tick() == []
    world.now += 0.02
    (answer,) = without_changes(protocol.on_tick())
    assert answer.nanosec == 700 * DT_NS and answer.u == law.command(
        np.array(y_of(700)), np.zeros(1), 0.0).tolist() and not protocol.command_lost
    late = World()
    late.see(commands=False)
    restarted = make(law, late, join_grace=1.0)
    late.now += DISCOVERY_ROUND_S                 # its first sample after the round
    assert len(sample(restarted, 700)) == 1       # at once
    paired = World()
    paired.see(commands=False)
    with_gust = make(law, paired, join_grace=1.0)
    assert sample(with_gust, 700) == []
    paired.now += 0.1
    paired.see(commands=True)                     # the gust node seen within the round
    paired.now += 1.0
    assert with_gust.on_tick() == []              # its command is waited for, as always
    (answer,) = command(with_gust, 700, 0.02)
    assert answer.u == law.command(np.array(y_of(700)), np.zeros(1), 0.02).tolist()


def test_commands_ahead_of_the_graph_event_are_waited_for(law):
    """The node looks at the graph every 20 ms; the first commands can come before it shows
    their publisher. A sample whose command is on its way then waits for it (a stress run
    flew step 2 with theta_c = 0 and refused its command as past)."""
    world = World()
    world.see(commands=False)
    protocol = make(law, world, join_grace=1.0)
    assert sample(protocol, 0) == []               # no publisher seen: the join grace
    (first,) = command(protocol, 0, 0.01)
    assert command(protocol, 1, 0.02) == []         # ahead of its sample
    (second,) = sample(protocol, 1)
    assert sample(protocol, 2) == []                # its command was not in yet: it waits
    (third,) = command(protocol, 2, 0.03)
    assert third.u == law.command(np.array(y_of(2)), np.array(second.u), 0.03).tolist()
    world.now += 1.0                                # no command for over command_timeout
    (fourth,) = sample(protocol, 3)                 # and none in the graph: theta_c = 0
    assert fourth.u == law.command(np.array(y_of(3)), np.array(third.u), 0.0).tolist()


def test_a_realtime_plant_ends_the_join_grace_with_its_next_sample(law):
    world = World()
    world.see(commands=False)
    protocol = make(law, world, join_grace=1.0)
    assert sample(protocol, 0) == []              # waits for a command publisher ...
    world.now += 0.005
    (answer,) = sample(protocol, 1)               # ... until the plant moves on by itself
    assert answer.nanosec == DT_NS and protocol.answered == 1
    assert len(sample(protocol, 2)) == 1


def _answers(actions: list) -> list[float]:
    return [u for a in actions if isinstance(a, Answer) for u in a.u]


def test_each_law_is_announced_at_the_first_sample_it_flies(law):
    world = World()
    protocol = make(law, world, velocity_ft_s=1000.0, blend_time=0.01)
    world.see(commands=False)
    (first, _) = protocol.on_sample(0, 0, NAMES, y_of(0))
    assert first == LawChange(0, 0, law, 1000.0, 0.0)
    assert sample(protocol, 1) and not [a for a in protocol.on_sample(
        0, 2 * DT_NS, NAMES, y_of(2)) if isinstance(a, LawChange)]
    replaced, new = design_law(1200.0), design_law(1400.0)
    protocol.change_law(replaced, 1200.0)
    protocol.change_law(new, 1400.0)              # before any sample flew `replaced`
    changes = [a for a in protocol.on_sample(0, 3 * DT_NS, NAMES, y_of(3))
               if isinstance(a, LawChange)]
    assert changes == [LawChange(0, 3 * DT_NS, new, 1400.0, 0.01)]
    assert protocol.blends == 1 and protocol.law_changes == 2
    assert protocol.velocity_ft_s == 1400.0


def test_a_change_flies_the_same_whenever_it_arrives_between_two_samples(law):
    """The gains are fixed by the sample a change first flies, not by when it arrived: before
    the next sample, or while that sample waits for its command."""
    new = design_law(1400.0)
    flights = []
    for arrives_while_waiting in (False, True):
        world = World()
        protocol = make(law, world, blend_time=0.005)
        flown = []
        changes = {4: (new, 1400.0), 7: (law, 1000.0)}   # the second one mid-blend
        for k in range(12):
            if k in changes and not arrives_while_waiting:
                protocol.change_law(*changes[k])
            assert sample(protocol, k) == []        # waits for its command
            if k in changes and arrives_while_waiting:
                protocol.change_law(*changes[k])
            flown += _answers(command(protocol, k, 0.01 * k))
        flights.append(flown)
    assert flights[0] == flights[1]
    assert len(flights[0]) == 12


def test_a_switch_is_announced_with_no_blend_time(law):
    world = World()
    world.see(commands=False)
    protocol = make(law, world, blend_time=0.0)
    sample(protocol, 0)
    flexible = design_law(1000.0, flexible=True)
    protocol.change_law(flexible, 1000.0)
    changes = [a for a in protocol.on_sample(0, DT_NS, flexible.measurements,
                                             (0.0,) * len(flexible.measurements))
               if isinstance(a, LawChange)]
    assert changes == [LawChange(0, DT_NS, flexible, 1000.0, 0.0)]


# -- cases added with the protocol's events ------------------------------------------------

def test_commands_with_bad_stamps_are_rejected_and_counted(law):
    world = World()
    protocol = make(law, world, future_horizon=0.01)
    command(protocol, 5, 0.1)
    (fifth,) = sample(protocol, 5)
    for sec, nanosec, kind in ((0, 4 * DT_NS, "past"), (0, 16 * DT_NS, "future"),
                               (0, 1_000_000_000, "malformed"), (-1, 0, "negative_time")):
        (line,) = protocol.on_command(sec, nanosec, 0.2)
        assert isinstance(line, Log) and f"/fsw/pitch_rate_command {kind}" in line.text
    assert protocol.rejections.by_kind("/fsw/pitch_rate_command") == {
        "malformed": 1, "non_finite": 0, "negative_time": 1, "past": 1, "future": 1}
    assert protocol.status()[0] == "warn" and protocol.status()[0] == "warn"   # reads only
    protocol.reported()
    assert protocol.status() == ("ok", f"gains: {law.description}")
    assert command(protocol, 6, 0.2) == []          # a good command still pairs
    (answer,) = sample(protocol, 6)
    assert answer.u == law.command(np.array(y_of(6)), np.array(fifth.u), 0.2).tolist()


def test_at_most_max_commands_wait_for_their_samples(law):
    world = World()
    world.see(commands=False)
    protocol = make(law, world, future_horizon=10.0)
    sample(protocol, 0)
    u_prev = np.array(protocol.u_prev)
    for k in range(1, MAX_COMMANDS + 6):           # 1005 commands ahead of their samples
        assert command(protocol, k, 0.001 * k) == []
    assert protocol.commands_waiting == MAX_COMMANDS
    (dropped,) = sample(protocol, 5)               # steps 1..5 were dropped: theta_c = 0
    assert dropped.u == law.command(np.array(y_of(5)), u_prev, 0.0).tolist()
    (kept,) = sample(protocol, 6)
    assert kept.u == law.command(np.array(y_of(6)), np.array(dropped.u), 0.006).tolist()
    assert protocol.commands_waiting == MAX_COMMANDS - 1   # older ones go with each answer


def test_a_future_horizon_change_applies_to_the_next_sample(law):
    world = World()
    world.see(commands=False)
    protocol = make(law, world)
    sample(protocol, 0)
    protocol.update_settings(SasSettings(join_grace=0.0, future_horizon=0.002))
    far = protocol.on_sample(0, 3 * DT_NS, NAMES, y_of(3))
    assert isinstance(far[0], Log) and "future" in far[0].text
    assert len(sample(protocol, 2)) == 1           # within 2 ms: answered
    protocol.update_settings(SasSettings(join_grace=0.0, future_horizon=1.0))
    assert len(sample(protocol, 900)) == 1


def test_settings_changed_mid_run(law):
    world = World()
    world.see(commands=False)
    big = ControlLaw(law.surfaces, law.measurements, 1e3 * law.G_y, law.G_thetac,
                     law.feedthrough)
    protocol = make(big, world, limits=DEFAULT_LIMITS, clip=False)
    sample(protocol, 1)
    assert abs(protocol.u_prev[0]) > np.radians(60.0) * 0.001   # counted, not clipped
    protocol.update_settings(SasSettings(join_grace=0.0, limits=DEFAULT_LIMITS, clip=True))
    before = protocol.u_prev[0]
    sample(protocol, 2)
    assert abs(protocol.u_prev[0] - before) == pytest.approx(np.radians(60.0) * 0.001)
    assert protocol.values()["limits_enabled"] is True and protocol.saturated == 2
    protocol.update_settings(SasSettings(join_grace=0.0, blend_time=0.0))
    assert not protocol.would_blend(design_law(1400.0))       # blends are off now


def test_a_command_source_seen_mid_run_makes_samples_wait_again(law):
    world = World()
    world.see(commands=False)
    protocol = make(law, world)
    assert len(sample(protocol, 0)) == 1            # no source: theta_c = 0 at once
    world.see(commands=True)                        # a gust node appears in the graph
    assert sample(protocol, 1) == []                # waits for its command
    (answer,) = command(protocol, 1, 0.05)
    assert answer.nanosec == DT_NS and protocol.answered == 2


def test_help_synthesizes_nothing_and_a_node_declares_the_design_point():
    from fsw_plant.contract.param_spec import help_text, markdown_table
    from fsw_sas import sas_params

    before = sas_params.design_point.cache_info()
    text = help_text(sas_params.NODE_NAME, "sas_node", sas_params.SPECS)
    assert sas_params.design_point.cache_info() == before       # nothing computed for --help
    assert "gains.G_y           float[] default the design point's" in text
    gains = {spec.name: spec.default_value() for spec in sas_params.SPECS
             if spec.name.startswith("gains.")}
    assert gains == design_law(1000.0).parameters()
    assert f"{gains['gains.G_y'][0]:g}" in markdown_table(sas_params.SPECS)   # docs: values
