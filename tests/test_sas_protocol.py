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
    alone.see(commands=False)                     # (the node looks at the graph each tick)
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
    assert protocol.on_tick() == []               # not on a view older than the round ...
    world.see(commands=False)                     # ... but at the next look
    (answer,) = without_changes(protocol.on_tick())
    assert answer.nanosec == 700 * DT_NS and answer.u == law.command(
        np.array(y_of(700)), np.zeros(1), 0.0).tolist() and not protocol.command_lost
    late = World()
    late.see(commands=False)
    restarted = make(law, late, join_grace=1.0)
    late.now += DISCOVERY_ROUND_S                 # its first sample after the round
    late.see(commands=False)                      # and after a look at the graph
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


def test_a_sample_taken_before_the_first_look_at_the_graph_waits_for_it(law):
    """A restarted SAS takes the sample its reader held while the node started (the gains'
    synthesis outlasts the discovery round) before its first watchdog tick looked at the
    graph: the sample waits for that look, which may show the gust node (a bench restart
    with the gust node flew its first step with theta_c = 0 before this rule)."""
    world = World()
    protocol = SasProtocol(law, SasSettings(join_grace=1.0), "/fsw/measurements",
                           "/fsw/pitch_rate_command", world.clock, math.nan)
    world.now += DISCOVERY_ROUND_S + 0.2          # the node spins only now
    assert sample(protocol, 700) == [] and protocol.on_tick() == []
    assert protocol.on_graph(SasGraph(command_source=True)) == []
    assert protocol.on_tick() == []               # the gust node's command is waited for
    (answer,) = command(protocol, 700, 0.02)
    assert answer.u == law.command(np.array(y_of(700)), np.zeros(1), 0.02).tolist()
    alone = SasProtocol(law, SasSettings(join_grace=1.0), "/fsw/measurements",
                        "/fsw/pitch_rate_command", world.clock, math.nan)
    world.now += DISCOVERY_ROUND_S + 0.2
    assert sample(alone, 700) == []
    assert alone.on_graph(SasGraph(command_source=False)) == []
    (answer,) = without_changes(alone.on_tick())  # none there: theta_c = 0 at that look
    assert answer.u == law.command(np.array(y_of(700)), np.zeros(1), 0.0).tolist()


def test_commands_ahead_of_the_graph_event_are_waited_for(law):
    """The node looks at the graph every 20 ms; the first commands can come before it shows
    their publisher. A sample whose command is on its way then waits for it (a stress run
    flew step 2 with theta_c = 0 and refused its command as past)."""
    world = World()
    world.see(commands=False)
    protocol = make(law, world, join_grace=1.0)
    assert sample(protocol, 0) == []               # no publisher seen: the join grace
    assert len(command(protocol, 0, 0.01)) == 1   # its sample waited: answered at once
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


# -- a hardware profile: the flight computer's frame law (x29: 25-step frames) -------------
FRAME = 25
FLEX = ("u0", "n_z", "theta", "q", "Z_T", "Z_T_dot")


@pytest.fixture(scope="module")
def frame_law():
    from fsw_plant.hardware.profiles import X29
    from fsw_sas.frame_law import FrameLaw

    return FrameLaw.compensated(design_law(1000.0, flexible=True), X29, 0.001)


def frame_sample(protocol: SasProtocol, k: int) -> list:
    y = (1e-4 * k, 0.01 * np.sin(0.1 * k), 0.001, 0.02 * np.cos(0.2 * k), 1e-4, 0.0)
    return without_changes(protocol.on_sample(*divmod(k * DT_NS, 1_000_000_000), FLEX, y))


def test_a_frame_law_answers_the_frame_instants_and_keeps_its_state(frame_law):
    world = World()
    protocol = make(frame_law, world, hardware="x29")
    s = frame_law.initial_state
    for j in range(4):
        k = j * FRAME
        for i in range(1, FRAME):                   # the stick of the steps between frames
            command(protocol, k - FRAME + i, 0.5)
        (answer,) = command(protocol, k, 0.01 * j) + frame_sample(protocol, k)
        y = np.array((1e-4 * k, 0.01 * np.sin(0.1 * k), 0.001, 0.02 * np.cos(0.2 * k), 1e-4,
                      0.0))
        u = frame_law.command(y, s, 0.01 * j)
        s = frame_law.advance(s, u)
        assert answer.u == u.tolist() and answer.surfaces == ("canard",)
        np.testing.assert_array_equal(protocol.u_prev, s)
        assert protocol.commands_waiting == 0        # the steps' commands were dropped
    (again,) = frame_sample(protocol, 3 * FRAME)     # the frame published again
    assert again == answer and np.array_equal(protocol.u_prev, s)   # no second pass
    (log,) = frame_sample(protocol, 3 * FRAME + 1)
    assert "not a frame instant" in log.text and protocol.rejections.by_kind(
        "/fsw/measurements")["malformed"] == 1
    assert protocol.values()["hardware"] == "x29"


def test_frame_laws_blend_with_the_same_computer_model_and_switch_otherwise(frame_law):
    from fsw_plant.hardware.profiles import X29
    from fsw_sas.frame_law import FrameLaw

    world = World()
    world.see(commands=False)
    protocol = make(frame_law, world, hardware="x29", blend_time=0.5)
    frame_sample(protocol, 0)
    faster = FrameLaw.compensated(design_law(1400.0, flexible=True), X29, 0.001)
    assert protocol.would_blend(faster)
    protocol.change_law(faster, 1400.0)
    frame_sample(protocol, FRAME)                     # the blend starts here
    log, half = frame_sample(protocol, 26 * FRAME)   # 0.625 s later: blended in
    assert "gains now" in log.text and isinstance(half, Answer)
    assert not protocol.blending and protocol.law is faster
    literal = FrameLaw.literal(design_law(1000.0, flexible=True))
    assert not protocol.would_blend(literal)          # another model: switched at once
    state = protocol.u_prev.copy()
    protocol.change_law(literal)
    assert protocol.law is literal and len(protocol.u_prev) == 0 and len(state) > 0
    assert half.surfaces == ("canard",)


def test_saturation_without_limits_enabled_is_a_statistic_not_a_warning(law):
    world = World()
    world.see(commands=False)
    big = ControlLaw(law.surfaces, law.measurements, 1e3 * law.G_y, law.G_thetac,
                     law.feedthrough)
    quiet = make(big, world, limits=DEFAULT_LIMITS, clip=False, warn_saturation=False)
    sample(quiet, 5)
    assert quiet.saturated == 1 and quiet.status()[0] == "ok"
    assert quiet.values()["saturated_commands"] == 1
    assert quiet.values()["saturated_share"] == "1"


def test_the_parameters_make_the_law_of_the_profile(frame_law):
    from fsw_plant.hardware.profiles import IDEAL, X29
    from fsw_sas.control_law import LawError
    from fsw_sas.frame_law import FrameLaw
    from fsw_sas.sas_frame import law_from_parameters

    paper = design_law(1000.0, flexible=True)
    from fsw_sas.sas_frame import FRAME_LAW_PARAMETERS

    values = {**paper.parameters(), **{name: [] for name in FRAME_LAW_PARAMETERS}}
    ideal = law_from_parameters(values, IDEAL, 0.001)
    assert isinstance(ideal, ControlLaw) and np.array_equal(ideal.G_y, paper.G_y)
    compensated = law_from_parameters(values, X29, 0.001)
    np.testing.assert_array_equal(compensated.K_s, frame_law.K_s)
    framed = {**values, **frame_law.parameters()}
    again = law_from_parameters(framed, X29, 0.001)
    assert isinstance(again, FrameLaw) and np.array_equal(again.A_s, frame_law.A_s)
    with pytest.raises(LawError, match="needs a hardware profile"):
        law_from_parameters(framed, IDEAL, 0.001)
    with pytest.raises(LawError, match=r"frame_law\.K_s needs"):
        law_from_parameters({**framed, "frame_law.K_s": [1.0]}, X29, 0.001)
    with pytest.raises(LawError, match="unknown names: elevator"):
        law_from_parameters({**framed, "gains.surfaces": ["elevator"]}, X29, 0.001)


def test_a_frame_law_change_round_trips_through_its_record(frame_law):
    from fsw_sas.law_record import law_values, read_change

    change = read_change(7_000_000, frame_law.description, law_values(frame_law, 1000.0, 0.5))
    assert change.velocity_ft_s == 1000.0 and change.blend_time == 0.5
    for name in ("K_y", "K_s", "K_c", "A_s", "B_s"):
        np.testing.assert_array_equal(getattr(change.law, name), getattr(frame_law, name))
    assert change.law.state_labels == frame_law.state_labels


def test_a_frame_blend_through_an_unstable_frozen_loop_is_refused(frame_law):
    from dataclasses import replace

    from fsw_plant.hardware.profiles import X29
    from fsw_sas.blend import BlendRefusedError
    from fsw_sas.sas_frame import require_stable_frame_blend

    near = replace(frame_law, K_y=1.05 * frame_law.K_y)
    assert np.all(require_stable_frame_blend(X29, 1000.0, frame_law, near, 0.001) < 0.02)
    wild = replace(frame_law, K_y=-3.0 * frame_law.K_y)
    with pytest.raises(BlendRefusedError, match="frozen frame loop on x29 unstable"):
        require_stable_frame_blend(X29, 1000.0, frame_law, wild, 0.001)


def test_a_frame_blend_away_from_a_loop_the_airspeed_has_left_is_taken():
    """On x29 the design made at 1000 ft/s diverges at 1500 ft/s: a blend towards the design
    made there is the remedy, never refused; a path worse than the law flying now still is."""
    from dataclasses import replace

    from fsw_plant.hardware.profiles import X29
    from fsw_sas.blend import MAX_DIVERGENCE_PER_S, BlendRefusedError
    from fsw_sas.hardware_design import design_on_hardware
    from fsw_sas.hardware_study import recommended_weights
    from fsw_sas.sas_frame import require_stable_frame_blend

    here, there = (design_on_hardware(X29, v, 0.001, **recommended_weights()).law
                   for v in (1000.0, 1500.0))
    rate = require_stable_frame_blend(X29, 1500.0, here, there, 0.001)
    assert rate[0] > MAX_DIVERGENCE_PER_S > rate[-1]
    worse = replace(there, K_y=-3.0 * there.K_y)
    with pytest.raises(BlendRefusedError):
        require_stable_frame_blend(X29, 1500.0, here, worse, 0.001)
