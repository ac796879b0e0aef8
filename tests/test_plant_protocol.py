"""The plant's stepping protocol as a plain object, case by case, with a fake clock (no ROS)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from fsw_plant.actuators import DEFAULT_LIMITS
from fsw_plant.contract.actions import (
    Finished,
    Log,
    Publish,
    Report,
    StartTicker,
    StopTimers,
)
from fsw_plant.contract.checks import Rejection
from fsw_plant.contract.discovery import DISCOVERY_ROUND_S, GRAPH_QUIET_S
from fsw_plant.hardware.plant import HardwarePlant
from fsw_plant.hardware.profiles import X29
from fsw_plant.model import SURFACES
from fsw_plant.plant_lockstep import STALLED_S
from fsw_plant.plant_protocol import PlantGraph, PlantProtocol, PlantSettings
from fsw_plant.sampled_plant import SampledPlant
from fsw_plant.velocity_profile import VelocityProfile
from fsw_sas.designs import design_law
from fsw_sas.frame_law import FrameLaw
from fsw_sas.hardware_offline import fly_hardware

DT = 0.001
DT_NS = 1_000_000
TOPICS = ("/fsw/surfaces", "/fsw/gust")
X0 = np.array([0.0, 0.01, 0.0, 0.0, 0.0, 0.0])


class World:
    """A fake wall clock and what the node would see of the graph: the peers the plant is
    still missing, whether a gust source exists, the publishers per topic. ``see`` changes
    the view and tells the protocol (the node's graph event)."""

    def __init__(self) -> None:
        self.now = 100.0
        self.view = PlantGraph(missing=("a /fsw/surfaces publisher",))
        self.protocol: PlantProtocol | None = None

    def clock(self) -> float:
        return self.now

    def see(self, **changes) -> None:
        self.view = replace(self.view, **changes)
        assert self.protocol.on_graph(self.view) == []


def make(world: World, plant=None, **settings) -> PlantProtocol:
    """A plant (the ideal one unless given) that has been up for a discovery round (it has seen
    every peer already running) and sees ``world.view``."""
    plant = SampledPlant(1000.0, DT, x0=X0) if plant is None else plant
    values = {"lockstep_timeout": 1.0, "gust_timeout": 0.5, "join_grace": 0.0, **settings}
    world.protocol = PlantProtocol(plant, PlantSettings(**values), world.clock, TOPICS)
    world.now += DISCOVERY_ROUND_S
    world.see()
    return world.protocol


def started(world: World, plant=None, **settings) -> PlantProtocol:
    protocol = make(world, plant, **settings)
    world.see(missing=())
    assert protocol.on_tick() == []
    world.now += 0.2
    actions = protocol.on_tick()
    assert quiet(actions) == [Publish(0)] and protocol.started
    return protocol


def surfaces(protocol: PlantProtocol, k: int, canard: float = 0.001) -> list:
    return protocol.on_surfaces(*divmod(k * DT_NS, 1_000_000_000), ("canard",), (canard,))


def gust(protocol: PlantProtocol, k: int, ft_s: float = 0.0) -> list:
    return protocol.on_gust(*divmod(k * DT_NS, 1_000_000_000), ft_s)


def kinds(actions: list) -> list[type]:
    return [type(a) for a in actions]


def quiet(actions: list) -> list:
    """The actions without the INFO log lines."""
    return [a for a in actions if not (isinstance(a, Log) and a.level == "info")]


def past_the_deadline(protocol: PlantProtocol) -> list:
    """The watchdog ticks once the lockstep deadline has passed: the first only notes it (the
    answers that arrived meanwhile are served before the next tick), the second acts."""
    assert quiet(protocol.on_tick()) == []
    return protocol.on_tick()


def test_step_zero_waits_for_the_peers_and_a_quiet_graph():
    world = World()
    protocol = make(world)
    for _ in range(5):
        world.now += 0.1
        assert quiet(protocol.on_tick()) == []
    world.see(missing=())
    assert protocol.on_tick() == []          # complete once the graph has been quiet
    world.now += GRAPH_QUIET_S / 2
    assert protocol.on_tick() == []
    world.see(missing=("a /fsw/measurements subscriber",))  # a peer goes: it waits again
    world.now += GRAPH_QUIET_S
    assert quiet(protocol.on_tick()) == []
    world.see(missing=())
    world.now += GRAPH_QUIET_S / 2
    assert protocol.on_tick() == []
    world.see(peers="/fsw/state: recorder")  # an observer discovered: the quiet starts again
    world.now += GRAPH_QUIET_S / 2
    assert protocol.on_tick() == []
    world.now += GRAPH_QUIET_S / 2 + 1e-9
    actions = protocol.on_tick()
    assert quiet(actions) == [Publish(0)]
    assert "lockstep loop started after 1.1 s: 1000 ft/s, flexible, dt 0.001 s; peers: " \
        "/fsw/state: recorder" in actions[0].text
    assert protocol.started and protocol.k == 0


def test_step_zero_waits_a_discovery_round_then_the_start_delay():
    """A plant started last finds its peers at once, but a participant that was already
    running (an observer) shows itself only at its next announcement: the plant waits until
    every one has announced itself since it started, then ``start_delay``."""
    world = World()
    plant = SampledPlant(1000.0, DT, x0=X0)
    protocol = PlantProtocol(plant, PlantSettings(start_delay=0.2), world.clock, TOPICS)
    assert protocol.on_graph(PlantGraph()) == []    # nothing missing from the start
    world.now += DISCOVERY_ROUND_S - 0.01
    assert protocol.on_tick() == []
    world.now += 0.01
    assert protocol.on_tick() == []                 # complete: the start delay begins
    world.now += 0.19
    assert protocol.on_tick() == []
    world.now += 0.01
    assert quiet(protocol.on_tick()) == [Publish(0)]


def test_a_reader_that_joins_a_stalled_loop_gets_the_step_at_once():
    world = World()
    protocol = started(world)
    world.see(readers=2)                            # the SAS and the gust node
    assert surfaces(protocol, 0) == [Publish(1)]
    world.now += STALLED_S / 2
    assert protocol.on_graph(replace(world.view, readers=3)) == []   # flowing: not again
    world.view = replace(world.view, readers=1)     # the SAS is killed; step 1 waits
    assert protocol.on_graph(world.view) == []
    world.now += STALLED_S
    actions = protocol.on_graph(replace(world.view, readers=2))      # a new SAS matched
    assert quiet(actions) == [Publish(1)] and "a reader joined" in actions[0].text
    assert surfaces(protocol, 1) == [Publish(2)]


def test_surfaces_before_the_start_are_ignored_in_lockstep():
    world = World()
    protocol = make(world)
    assert surfaces(protocol, 0) == [] and protocol.k == 0


def test_waiting_for_peers_is_quiet_and_tells_the_real_time_waited():
    world = World()
    protocol = make(world)
    (first,) = protocol.on_tick()           # up for a discovery round already
    assert first.level == "info" and "waits for a /fsw/surfaces publisher (0.3 s" in first.text
    lines = []
    for _ in range(120):                    # 12 s of wall time, ticks every 0.1 s
        world.now += 0.1
        lines += protocol.on_tick()
    assert all(a.level == "info" for a in lines) and len(lines) == 2   # every 5 s
    waited = [float(line.text.split("(")[1].split(" s")[0]) for line in lines]
    assert waited == [pytest.approx(5.3, abs=0.15), pytest.approx(10.4, abs=0.15)]
    world.see(missing=("a /fsw/measurements subscriber",))  # what it waits for changed
    (changed,) = protocol.on_tick()
    assert "waits for a /fsw/measurements subscriber (12.3 s so far)" in changed.text
    assert protocol.timeouts == 0 and protocol.status() == ("ok", "running")


def test_lockstep_advances_on_the_surfaces_of_the_current_step_exactly():
    world = World()
    protocol = started(world)
    reference = SampledPlant(1000.0, DT, x0=protocol.plant.x.copy())
    for k in range(50):
        canard = 0.001 * np.sin(0.1 * k)
        assert surfaces(protocol, k, canard) == [Publish(k + 1)]
        reference.step(np.array([0.0, canard]), 0.0)
    np.testing.assert_array_equal(protocol.plant.x, reference.x)
    assert protocol.k == 50 and protocol.timeouts == 0


def test_stamps_other_than_the_current_step_are_rejected():
    world = World()
    protocol = started(world)
    surfaces(protocol, 0)
    surfaces(protocol, 1)
    for k, kind in ((0, "past"), (5, "future")):
        actions = surfaces(protocol, k)
        assert kinds(actions) == [Log] and kind in actions[0].text and protocol.k == 2
    assert protocol.rejections.by_kind("/fsw/surfaces") == {
        "malformed": 0, "non_finite": 0, "negative_time": 0, "past": 1, "future": 1}
    bad = protocol.on_surfaces(0, 2_000_000_000, ("canard",), (0.0,))
    assert kinds(bad) == [Log] and protocol.rejections.by_kind("/fsw/surfaces")[
        "malformed"] == 1
    protocol.reject("/fsw/gust", Rejection("non_finite", "vector[2] is nan"))
    assert protocol.rejections.total == 4


def test_with_a_gust_source_the_step_waits_for_the_gust():
    world = World()
    protocol = started(world)
    world.see(gust_source=True)
    assert surfaces(protocol, 0) == []          # surfaces in, gust missing: wait
    assert gust(protocol, 0, 8.73) == [Publish(1)]
    assert protocol.plant.v_held[2] == 8.73
    assert gust(protocol, 1, 1.0) == [] and surfaces(protocol, 1) == [Publish(2)]


def test_a_late_gust_is_waited_for_while_its_publisher_is_alive():
    world = World()
    protocol = started(world)
    world.see(gust_source=True)
    surfaces(protocol, 0)
    world.now += 0.6                            # past gust_timeout 0.5 s: late, not lost
    assert protocol.on_tick() == [] and not protocol.gust_lost
    world.now += 0.5                            # lockstep_timeout: step 0 once more
    actions = protocol.on_tick()
    assert kinds(actions) == [Log, Publish] and actions[1] == Publish(0)
    assert actions[0].level == "info" and "late by 1.100 s" in actions[0].text
    assert protocol.timeouts == 0 and not protocol.failsafe_active
    assert gust(protocol, 0, 8.73) == [Publish(1)]       # the late gust flies its own step
    assert protocol.plant.v_held[2] == 8.73


def test_gust_loss_flies_on_without_gust_and_the_gust_comes_back():
    world = World()
    protocol = started(world)
    world.see(gust_source=True)
    surfaces(protocol, 0)
    world.now += 0.4
    assert protocol.on_tick() == []
    world.now += 0.2                            # 0.6 s > gust_timeout 0.5 s, and the
    world.see(gust_source=False)                # the gust node's endpoints are gone
    actions = protocol.on_tick()
    assert kinds(actions) == [Log, Publish] and protocol.gust_lost and protocol.k == 1
    assert protocol.plant.v_held[2] == 0.0
    assert surfaces(protocol, 1) == [Publish(2)]   # no longer waits for a gust
    world.see(gust_source=True)
    back = gust(protocol, 2, 2.0)
    assert kinds(back) == [Log] and "gust back" in back[0].text and not protocol.gust_lost
    assert surfaces(protocol, 2) == [Publish(3)]
    assert protocol.gust_losses == 1


@pytest.mark.parametrize("failsafe", ["hold", "neutral"])
def test_lockstep_timeout_engages_the_failsafe_and_the_sas_resumes(failsafe):
    world = World()
    protocol = started(world, failsafe=failsafe)
    surfaces(protocol, 0, canard=0.002)
    world.now += 1.0
    actions = past_the_deadline(protocol)
    assert kinds(actions) == [Log, Log, Report, Publish]
    assert actions[-1] == Publish(1)            # the same step again, not advanced
    assert protocol.failsafe_active and protocol.timeouts == 1 and protocol.k == 1
    held = 0.002 if failsafe == "hold" else 0.0
    assert protocol.plant.held_surfaces()[1] == held
    assert protocol.status()[0] == "error"
    world.now += 0.3
    actions = surfaces(protocol, 1)
    assert kinds(actions) == [Log, Publish] and "after 0.300 s of failsafe" in actions[0].text
    assert not protocol.failsafe_active and protocol.recoveries == [pytest.approx(0.3)]


def test_an_answer_served_after_the_first_overdue_tick_is_no_timeout():
    """A plant that stood still past the deadline (a loaded machine) runs its overdue watchdog
    before the answer that came meanwhile: that answer flies the step, no timeout."""
    world = World()
    protocol = started(world)
    surfaces(protocol, 0)
    world.now += 1.5                               # stood still 1.5 s, the answer waiting
    assert quiet(protocol.on_tick()) == []         # the overdue timer runs first
    assert surfaces(protocol, 1) == [Publish(2)]   # then the answer: the step flies
    world.now += 0.05
    assert quiet(protocol.on_tick()) == []
    assert protocol.timeouts == 0 and not protocol.failsafe_active and protocol.k == 2


def test_departure_stops_the_integration_and_keeps_the_last_state():
    world = World()
    protocol = started(world)
    before = protocol.plant.x.copy()
    actions = surfaces(protocol, 0, canard=1e6)
    assert kinds(actions) == [Log, StopTimers, Report, Finished]
    assert "departure at t = 0.001000 s (step 1)" in protocol.departed
    assert protocol.finished and protocol.k == 0
    np.testing.assert_array_equal(protocol.plant.x, before)
    assert surfaces(protocol, 0) == [] and protocol.on_tick() == []
    assert protocol.status() == ("error", protocol.departed)


def test_the_duration_ends_the_run_after_publishing_the_last_sample():
    world = World()
    protocol = started(world, duration_ns=3 * DT_NS)
    surfaces(protocol, 0)
    surfaces(protocol, 1)
    actions = surfaces(protocol, 2)
    assert kinds(actions) == [Publish, Log, StopTimers, Report, Finished]
    assert actions[-1] == Finished("duration") and protocol.k == 3


def test_actuator_limits_are_counted():
    world = World()
    protocol = started(world)
    protocol.update_settings(replace(protocol.settings, limits=DEFAULT_LIMITS))
    surfaces(protocol, 0, canard=0.1)           # 0.1 rad in 1 ms is far above 60 deg/s
    assert protocol.plant.held_surfaces()[1] == pytest.approx(np.radians(60.0) * DT)
    assert protocol.rate_limited_steps == 1 and protocol.position_limited_steps == 0
    assert protocol.status() == ("warn", "actuator limits active on 1 steps")
    assert protocol.status() == ("warn", "actuator limits active on 1 steps")  # reads only
    protocol.reported()                         # the report went out: a new interval
    assert protocol.status()[0] == "ok"


def test_realtime_ticks_fly_the_last_surfaces_count_missed_and_late():
    world = World()
    protocol = make(world, mode="realtime", watchdog_steps=3)
    world.see(missing=())
    protocol.on_tick()
    world.now += 0.2
    actions = protocol.on_tick()
    assert quiet(actions) == [StartTicker(DT), Publish(0)]
    assert surfaces(protocol, 0, 0.003) == []   # stored for the next tick
    assert protocol.on_tick() == [Publish(1)] and protocol.plant.held_surfaces()[1] == 0.003
    assert protocol.on_tick() == [Publish(2)]   # no surfaces for step 1: missed, held
    assert protocol.missed == 1 and protocol.plant.held_surfaces()[1] == 0.003
    assert surfaces(protocol, 1) == [] and protocol.late == 1
    protocol.on_tick()
    actions = protocol.on_tick()                # third tick in a row without surfaces
    assert "SAS silent: 3 ticks" in actions[0].text and protocol.failsafe_active
    assert surfaces(protocol, 4) == []
    actions = protocol.on_tick()
    assert kinds(actions) == [Log, Publish] and not protocol.failsafe_active


def test_latency_is_measured_from_publish_to_surfaces():
    world = World()
    protocol = started(world)
    world.now += 0.00025
    surfaces(protocol, 0)
    assert protocol.latencies.count == 1
    assert protocol.latencies.max == pytest.approx(0.00025)


def test_a_running_plant_says_how_it_flies_every_few_seconds():
    world = World()
    protocol = started(world)
    lines = []
    for k in range(600):
        world.now += 0.01                        # 100 steps/s of wall time
        lines += [a for a in surfaces(protocol, k) if isinstance(a, Log)]
        lines += protocol.on_tick()
    assert [line.level for line in lines] == ["info"]
    assert lines[0].text.startswith("step 5") and "100 steps/s" in lines[0].text


def test_a_restarted_gust_node_answering_a_flown_step_brings_the_gust_back():
    world = World()
    protocol = started(world)
    world.see(gust_source=True)
    surfaces(protocol, 0)
    gust(protocol, 0, 1.0)
    surfaces(protocol, 1)
    world.see(gust_source=False)                 # the gust node dies
    world.now += 0.6
    protocol.on_tick()
    assert protocol.gust_lost and protocol.k == 2
    surfaces(protocol, 2)                        # flown at once, no gust
    world.see(gust_source=True)                  # a new gust node answers state 2, too late
    actions = gust(protocol, 2, 3.0)
    assert kinds(actions) == [Log] and "gust source joined" in actions[0].text
    assert not protocol.gust_lost and protocol.rejections.total == 0
    assert surfaces(protocol, 3) == []           # waits for the gust of step 3 again
    assert gust(protocol, 3, 4.0) == [Publish(4)]


def test_step_zero_waits_the_join_grace_for_a_gust_node_starting_with_the_plant():
    world = World()
    protocol = started(world, join_grace=1.0)
    assert surfaces(protocol, 0) == []           # no gust source yet: wait
    world.now += 0.5
    assert protocol.on_tick() == []
    world.see(gust_source=True)                  # the gust node appears within the grace
    assert protocol.on_tick() == []
    assert gust(protocol, 0, 2.0) == [Publish(1)]
    assert protocol.plant.v_held[2] == 2.0


def test_without_a_gust_node_step_zero_flies_after_the_join_grace():
    world = World()
    protocol = started(world, join_grace=1.0)
    surfaces(protocol, 0)
    world.now += 0.9
    assert protocol.on_tick() == []
    world.now += 0.2
    assert protocol.on_tick() == [Publish(1)] and not protocol.gust_lost
    assert surfaces(protocol, 1) == [Publish(2)]     # later steps do not wait
    world.see(gust_source=True)                      # a gust node joins late: not an error
    joined = gust(protocol, 1, 1.0)
    assert [a.level for a in joined] == ["info"] and protocol.rejections.total == 0
    assert surfaces(protocol, 2) == []               # and is waited for from now on


def test_an_unanswered_step_zero_is_published_again_quietly_then_times_out():
    world = World()
    protocol = started(world)                       # lockstep_timeout 1 s
    republished, logs = 0, []
    for _ in range(int(6.0 / 0.05)):                # 6 s of 50 ms watchdog ticks
        world.now += 0.05
        for action in protocol.on_tick():
            republished += action == Publish(0)
            if isinstance(action, Log):
                logs.append(action)
    assert republished >= 20 and protocol.timeouts == 0 and not protocol.failsafe_active
    assert {a.level for a in logs} == {"info"}
    assert any("no answer to step 0 yet" in a.text for a in logs)
    actions = []
    for _ in range(30):                             # past lockstep_timeout + 5 s: a timeout
        world.now += 0.05
        actions += protocol.on_tick()
    assert protocol.timeouts == 1 and protocol.failsafe_active
    assert any(isinstance(a, Log) and a.level == "error" for a in actions)


def test_the_same_answer_again_to_a_step_published_twice_is_dropped_quietly():
    world = World()
    protocol = started(world)
    surfaces(protocol, 0, canard=0.002)
    assert surfaces(protocol, 0, canard=0.002) == [] and protocol.rejections.total == 0
    assert not protocol.ambiguous


def test_two_sources_hold_the_loop_until_one_is_left():
    world = World()
    protocol = make(world)
    world.see(missing=(), publishers={"/fsw/surfaces": ("fsw_sas", "fsw_sas_2")})
    protocol.on_tick()
    world.now += 0.2
    protocol.on_tick()
    assert surfaces(protocol, 0, canard=0.001) == [Publish(1)]
    stray = surfaces(protocol, 0, canard=0.005)         # a second answer to step 0: refused
    assert kinds(stray) == [Log] and "second source?" in stray[0].text
    assert not protocol.ambiguous and protocol.rejections.by_kind("/fsw/surfaces")["past"] == 1
    assert surfaces(protocol, 1, canard=0.001) == [Publish(2)]
    actions = surfaces(protocol, 1, canard=0.005)       # step 1 too: a second SAS answers
    assert kinds(actions) == [Log, Report] and actions[0].level == "error"
    assert "publishers fsw_sas, fsw_sas_2" in protocol.ambiguous
    assert protocol.status() == ("error", protocol.ambiguous)
    for canard in (0.001, 0.004):                       # both answer step 2: it is held
        assert surfaces(protocol, 2, canard=canard) == []
    world.now += 1.0
    assert protocol.on_tick() == [Publish(2)] and protocol.k == 2
    assert surfaces(protocol, 2, canard=0.001) == []    # one source is left
    world.now += 1.0
    actions = protocol.on_tick()
    assert kinds(actions) == [Log, Publish] and actions[-1] == Publish(3)
    assert not protocol.ambiguous and protocol.plant.held_surfaces()[1] == 0.001


# -- cases added with the protocol's split -------------------------------------------------

def realtime_started(world: World, **settings) -> PlantProtocol:
    protocol = make(world, mode="realtime", **settings)
    world.see(missing=())
    protocol.on_tick()
    world.now += 0.2
    assert quiet(protocol.on_tick()) == [StartTicker(DT), Publish(0)]
    return protocol


def test_realtime_flies_the_last_gust_whatever_its_stamp():
    world = World()
    protocol = make(world, mode="realtime", watchdog_steps=100)   # the SAS may stay silent
    assert gust(protocol, 0, 1.5) == []          # before the start: kept for the first tick
    world.see(missing=())
    protocol.on_tick()
    world.now += 0.2
    protocol.on_tick()
    assert protocol.on_tick() == [Publish(1)] and protocol.plant.v_held[2] == 1.5
    assert gust(protocol, 0, 2.5) == []          # an old stamp: realtime holds the last gust
    assert protocol.on_tick() == [Publish(2)] and protocol.plant.v_held[2] == 2.5
    assert protocol.on_tick() == [Publish(3)] and protocol.plant.v_held[2] == 2.5   # held
    assert protocol.rejections.total == 0 and protocol.late == 0


def test_realtime_a_first_gust_for_a_past_step_only_says_a_source_joined():
    world = World()
    protocol = realtime_started(world, watchdog_steps=100)
    protocol.on_tick()
    protocol.on_tick()                            # step 2; no gust source was known
    joined = gust(protocol, 0, 4.0)
    assert [a.text for a in joined] == ["a gust source joined at step 2"]
    assert protocol.on_tick() == [Publish(3)] and protocol.plant.v_held[2] == 0.0
    assert gust(protocol, 2, 4.0) == []           # known now: held and flown
    assert protocol.on_tick() == [Publish(4)] and protocol.plant.v_held[2] == 4.0
    bad = protocol.on_gust(0, 2_000_000_000, 1.0)
    assert kinds(bad) == [Log] and protocol.rejections.by_kind("/fsw/gust")["malformed"] == 1


def test_lockstep_a_gust_before_the_start_is_no_sample_to_fly():
    world = World()
    protocol = make(world)
    world.see(gust_source=True)
    assert gust(protocol, 0, 8.73) == []          # the gust node answered an older plant
    assert protocol.rejections.total == 0 and not protocol.started
    world.see(missing=())
    protocol.on_tick()
    world.now += 0.2
    assert quiet(protocol.on_tick()) == [Publish(0)]
    assert surfaces(protocol, 0) == []            # step 0 waits for its own gust
    assert gust(protocol, 0, 1.0) == [Publish(1)] and protocol.plant.v_held[2] == 1.0


def test_two_gust_sources_hold_the_loop_until_one_is_left():
    world = World()
    protocol = started(world)
    world.see(gust_source=True, publishers={"/fsw/gust": ("fsw_gust", "fsw_gust_2")})
    surfaces(protocol, 0)
    assert gust(protocol, 0, 1.0) == [Publish(1)]
    assert gust(protocol, 0, 1.0) == []           # the same answer again: dropped quietly
    stray = gust(protocol, 0, 2.0)                 # a different one: refused
    assert kinds(stray) == [Log] and protocol.rejections.by_kind("/fsw/gust")["past"] == 1
    surfaces(protocol, 1)
    assert gust(protocol, 1, 1.0) == [Publish(2)]
    actions = gust(protocol, 1, 2.0)               # step 1 too: a second gust node answers
    assert kinds(actions) == [Log, Report] and actions[0].level == "error"
    assert "two sources answer on /fsw/gust" in protocol.ambiguous
    assert "publishers fsw_gust, fsw_gust_2" in protocol.ambiguous
    surfaces(protocol, 2)
    for ft_s in (1.0, 2.0):                        # both answer step 2: it is held
        assert gust(protocol, 2, ft_s) == []
    world.now += 1.0
    assert protocol.on_tick() == [Publish(2)] and protocol.k == 2
    world.see(publishers={"/fsw/gust": ("fsw_gust",)})
    assert "fsw_gust, fsw_gust_2" in protocol.ambiguous  # names kept for the hold's report
    surfaces(protocol, 2)
    gust(protocol, 2, 1.0)                         # one source is left
    world.now += 1.0
    actions = protocol.on_tick()
    assert kinds(actions) == [Log, Publish] and actions[-1] == Publish(3)
    assert not protocol.ambiguous and protocol.plant.v_held[2] == 1.0


def test_settings_changed_mid_run():
    world = World()
    protocol = started(world)
    reference = SampledPlant(1000.0, DT, x0=X0)
    for k in range(3):
        surfaces(protocol, k)
        reference.step(np.array([0.0, 0.001]), 0.0)
    protocol.update_settings(replace(protocol.settings, velocity_ft_s=1400.0, failsafe="neutral",
                                     duration_ns=6 * DT_NS))
    reference.relinearize(1400.0)
    np.testing.assert_array_equal(protocol.plant.Ad, reference.Ad)   # re-linearized, state kept
    np.testing.assert_array_equal(protocol.plant.x, reference.x)
    world.now += 1.0                               # the new failsafe: neutral
    past_the_deadline(protocol)
    assert protocol.failsafe_active and protocol.plant.held_surfaces()[1] == 0.0
    surfaces(protocol, 3)
    reference.hold_surfaces(np.zeros(2))
    reference.step(np.array([0.0, 0.001]), 0.0)
    np.testing.assert_array_equal(protocol.plant.x, reference.x)
    surfaces(protocol, 4)
    assert kinds(surfaces(protocol, 5))[-1] is Finished and protocol.k == 6   # new duration
    assert "mode cannot change" in protocol.settings_problem(replace(protocol.settings,
                                                                     mode="realtime"))
    with pytest.raises(ValueError, match="mode cannot change"):
        protocol.update_settings(replace(protocol.settings, mode="realtime"))


def test_a_plant_on_a_profile_refuses_a_new_velocity():
    world = World()
    plant = SampledPlant(1000.0, DT, profile=VelocityProfile.from_flat([0.0, 600.0, 1.0, 900.0]))
    world.protocol = PlantProtocol(plant, PlantSettings(velocity_ft_s=1000.0), world.clock,
                                   TOPICS)
    changed = replace(world.protocol.settings, velocity_ft_s=1200.0)
    assert "velocity_profile" in world.protocol.settings_problem(changed)
    with pytest.raises(ValueError, match="velocity_profile"):
        world.protocol.update_settings(changed)
    assert plant.velocity_ft_s == 600.0


def test_the_graph_must_be_seen_before_step_zero():
    world = World()
    plant = SampledPlant(1000.0, DT, x0=X0)
    protocol = PlantProtocol(plant, PlantSettings(start_delay=0.0), world.clock, TOPICS)
    for _ in range(5):
        world.now += 1.0
        assert protocol.on_tick() == []           # no graph event yet: nothing known, quiet
    assert protocol.on_graph(PlantGraph()) == []
    assert protocol.on_tick() == []               # seen just now: complete once quiet
    world.now += GRAPH_QUIET_S + 1e-9
    assert quiet(protocol.on_tick()) == [Publish(0)]


# -- a hardware profile's plant (x29: a 25-step frame, a 10-step delay) -----------------------
N = 25


def hardware_plant(seed: int = 3) -> HardwarePlant:
    return HardwarePlant(1000.0, DT, X29, x0=X0, seed=seed)


def test_hardware_lockstep_waits_for_surfaces_only_at_the_frames_and_for_the_gust_always():
    world = World()
    protocol = started(world, hardware_plant())
    world.see(gust_source=True)
    assert protocol.on_tick() == [] and protocol.k == 0
    assert surfaces(protocol, 0) == []             # the frame's surfaces, the gust missing
    (step,) = gust(protocol, 0, 1.0)
    assert step == Publish(1) and step.measurements is None   # no reading between frames
    assert len(step.state) == len(protocol.plant.states) > 6  # the augmented state
    for k in range(1, N):
        assert gust(protocol, k, 1.0) == [Publish(k + 1)]
    assert protocol.k == N and gust(protocol, N, 1.0) == []    # the next frame waits again
    (frame,) = surfaces(protocol, N)
    assert frame == Publish(N + 1) and protocol.timeouts == 0


def test_hardware_measurements_are_published_at_the_frames_only():
    world = World()
    protocol = make(world, hardware_plant())
    world.see(missing=())
    protocol.on_tick()
    world.now += 0.2
    (zero,) = quiet(protocol.on_tick())
    np.testing.assert_array_equal(zero.measurements, protocol.plant.measure())
    actions = surfaces(protocol, 0)
    assert [a.k for a in actions] == list(range(1, N + 1))
    assert [a.measurements is not None for a in actions] == [False] * (N - 1) + [True]
    assert len({a.state.tobytes() for a in actions}) == N         # each step its own state


def test_hardware_surfaces_off_the_frames_are_refused():
    world = World()
    protocol = started(world, hardware_plant())
    world.see(gust_source=True)
    surfaces(protocol, 0)
    gust(protocol, 0)
    assert surfaces(protocol, 0) == []             # the answer flown, again: dropped
    for k, kind in ((1, "past"), (0, "past"), (N, "future"), (N + 1, "future")):
        actions = surfaces(protocol, k, canard=0.005)
        assert kinds(actions) == [Log] and kind in actions[0].text and protocol.k == 1
    assert "frame" in protocol.rejections.last


def test_hardware_lockstep_without_gust_source_flies_to_the_next_frame_at_once():
    """The protocol flown with the SAS's frame law answering each frame equals the offline
    hardware loop bit for bit (noise, delay, servos)."""
    world = World()
    protocol = started(world, hardware_plant())
    law = FrameLaw.compensated(design_law(1000.0, flexible=True), X29, DT)
    cols = [SURFACES.index(s) for s in law.surfaces]
    s = law.initial_state
    frames = 12
    published = []
    for j in range(frames):
        y = protocol.plant.measure()
        u = law.command(y, s, 0.0)
        s = law.advance(s, u)
        actions = protocol.on_surfaces(*divmod(j * N * DT_NS, 1_000_000_000), law.surfaces,
                                       tuple(u))
        published += [a.state for a in actions]
        assert [a.k for a in actions] == list(range(j * N + 1, (j + 1) * N + 1))
    reference = hardware_plant()
    run = fly_hardware(reference, law, np.zeros(frames * N), np.zeros(frames * N))
    np.testing.assert_array_equal(np.array(published), run.z[1:])
    assert not protocol.gust_lost and cols == [1]


def test_hardware_neutral_failsafe_commands_zero_and_limits_are_the_servos():
    world = World()
    protocol = started(world, hardware_plant(), failsafe="neutral", limits=DEFAULT_LIMITS)
    assert protocol.plant.commanded().tolist() == [0.0, 0.0]
    surfaces(protocol, 0, canard=0.003)            # flies to the next frame
    assert protocol.plant.commanded()[1] == 0.003
    world.now += 1.0
    actions = past_the_deadline(protocol)
    assert Report() in actions and protocol.failsafe_active
    assert protocol.plant.commanded().tolist() == [0.0, 0.0]
    values = protocol.values()
    assert values["hardware"] == "x29" and values["limits_enabled"] is True
    assert not hasattr(protocol.plant, "limits")   # the plant's limits are the servos'


def test_hardware_realtime_counts_missed_samples_at_the_frames_only():
    world = World()
    protocol = make(world, hardware_plant(), mode="realtime")
    world.see(missing=())
    protocol.on_tick()
    world.now += 0.2
    assert quiet(protocol.on_tick()) == [StartTicker(DT), Publish(0)]
    for _ in range(2 * N):
        protocol.on_tick()
    assert protocol.k == 2 * N and protocol.missed == 2
    protocol.on_surfaces(*divmod(2 * N * DT_NS, 1_000_000_000), ("canard",), (0.002,))
    protocol.on_tick()
    assert protocol.missed == 2 and protocol.plant.commanded()[1] == 0.002


def test_hardware_velocity_change_keeps_the_state_and_the_commands_on_their_way():
    world = World()
    protocol = started(world, hardware_plant())
    surfaces(protocol, 0, canard=0.002)
    z = protocol.plant.z.copy()
    protocol.update_settings(replace(protocol.settings, velocity_ft_s=1400.0))
    assert protocol.plant.velocity_ft_s == 1400.0
    np.testing.assert_array_equal(protocol.plant.z, z)
    reference = HardwarePlant(1400.0, DT, X29)
    np.testing.assert_array_equal(protocol.plant.Ad, reference.Ad)
    assert protocol.plant.commanded()[1] == 0.002
