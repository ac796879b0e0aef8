"""The plant's stepping protocol as a plain object: events in, actions out (no ROS).

The plant node maps messages, timers and what it learns of the graph to the events below and
carries out the actions it gets back; tests drive the same object with a fake clock.

Events (each returns a list of ``fsw_plant.contract.actions.Action``):

- ``on_graph(PlantGraph)``: what the graph knows changed (the peers step 0 still waits for,
  whether a gust publisher exists, the nodes on the loop's topics);
- ``on_tick()``: the node's watchdog timer (lockstep, and realtime before its start) or its
  ``dt`` wall timer (realtime after ``StartTicker``);
- ``on_surfaces(sec, nanosec, names, values)``: a well-formed surfaces sample (rad);
- ``on_gust(sec, nanosec, gust_ft_s)``: a well-formed gust sample (ft/s, positive up);
- ``reject(topic, rejection)``: a sample the node found malformed;
- ``update_settings(PlantSettings)``: parameters changed (``settings_problem`` says first
  whether they can be taken).

Actions: ``Publish(k, state, measurements, velocity_ft_s)`` (publish clock, measurements and
state of sample k, which the action carries; a hardware plant has measurements only at its
frame instants), ``StartTicker(period_s)``, ``StopTimers()``,
``Log(level, text)``, ``Report()`` (publish diagnostics now) and ``Finished(reason)``.

Queries: ``status()`` and ``values()`` (the diagnostics) only read; ``reported()`` starts a new
report interval.

The rules live in one module per job, over one ``PlantCore`` (the sampled plant it owns,
publishing, advancing, failsafe, end of the run): ``plant_start`` (the start gate),
``plant_lockstep`` and ``plant_realtime`` (the two steppers), ``plant_arbiter`` (one answer
per step, two sources on one topic) and ``plant_health`` (diagnostics).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from fsw_plant.contract.actions import Action
from fsw_plant.contract.checks import Rejection, stamp_to_ns
from fsw_plant.plant_arbiter import SourceArbiter
from fsw_plant.plant_core import (
    FAILSAFES,
    MODES,
    START_DELAY_S,
    STATUS_PERIOD_S,
    GustWatch,
    Plant,
    PlantCore,
    PlantGraph,
    PlantSettings,
)
from fsw_plant.plant_health import PlantHealth
from fsw_plant.plant_lockstep import START_REPUBLISH_S, LockstepStepper
from fsw_plant.plant_realtime import RealtimeStepper
from fsw_plant.plant_start import StartGate

__all__ = ["FAILSAFES", "MODES", "START_DELAY_S", "START_REPUBLISH_S", "STATUS_PERIOD_S",
           "Plant", "PlantGraph", "PlantProtocol", "PlantSettings"]


def _of_core(name: str, doc: str) -> property:
    return property(lambda self: getattr(self.core, name), doc=doc)


class PlantProtocol:
    """The lockstep / realtime rules around a ``SampledPlant`` or a hardware profile's
    ``HardwarePlant`` (``fsw_plant.plant_core``), which it owns; see the module docstring.
    ``clock`` is the wall clock (s); ``topics`` the names of the surfaces and gust topics (the
    node's, from ``fsw_plant.contract.topics``)."""

    def __init__(self, plant: Plant, settings: PlantSettings,
                 clock: Callable[[], float], topics: tuple[str, str]) -> None:
        self.core = PlantCore(plant, settings, clock, topics)
        self.gust = GustWatch()
        self.arbiter = SourceArbiter(self.core, topics)
        self.gate = StartGate(self.core)
        self.health = PlantHealth(self.core, self.gust, self.arbiter)
        if settings.mode == "lockstep":
            self.stepper: LockstepStepper | RealtimeStepper = LockstepStepper(
                self.core, self.gust, self.arbiter)
        else:
            self.stepper = RealtimeStepper(self.core, self.gust, topics)

    plant = _of_core("plant", "The sampled plant (read it; the protocol changes it).")
    settings = _of_core("settings", "The settings in force.")
    started = _of_core("started", "Whether step 0 has gone out.")
    finished = _of_core("finished", "Whether the run has ended (duration or departure).")
    k = _of_core("k", "The current sample (published, not yet advanced from).")
    t_ns = _of_core("t_ns", "Sim time of the current sample, ns.")
    departed = _of_core("departed", "Why the aircraft departed ('' if it has not).")
    timeouts = _of_core("timeouts", "Lockstep timeouts so far.")
    missed = _of_core("missed", "Realtime ticks without the current step's surfaces.")
    late = _of_core("late", "Realtime surfaces for another step than the current one.")
    failsafe_active = _of_core("failsafe_active", "Whether the failsafe surfaces fly.")
    recoveries = _of_core("recoveries", "How long each failsafe lasted, s (wall).")
    latencies = _of_core("latencies", "Publish-to-surfaces latencies (a histogram, s).")
    rejections = _of_core("rejections", "The rejected samples, by topic and kind.")
    position_limited_steps = _of_core("position_limited_steps", "Steps position-limited.")
    rate_limited_steps = _of_core("rate_limited_steps", "Steps rate-limited.")

    @property
    def gust_lost(self) -> bool:
        """Whether lockstep flies on without gust (no gust publisher left)."""
        return self.gust.lost

    @property
    def gust_losses(self) -> int:
        """How often the gust was lost."""
        return self.gust.losses

    @property
    def ambiguous(self) -> str:
        """Why lockstep holds: two sources answer on one topic ('' if not)."""
        return self.arbiter.ambiguous

    @property
    def waiting_for(self) -> str:
        """What step 0 still waits for ('' once started or ready)."""
        return self.gate.waiting_for

    @property
    def steps_per_second(self) -> float:
        """Steps per wall-clock second from step 0 to the end (NaN before the end)."""
        core = self.core
        if not core.finished or core.finished_at <= core.started_at:
            return float("nan")
        return core.k / (core.finished_at - core.started_at)

    # -- events ----------------------------------------------------------------------------
    def on_graph(self, graph: PlantGraph) -> list[Action]:
        """What the node knows of the graph changed."""
        self.gate.graph = graph
        self.gust.source = graph.gust_source
        self.arbiter.on_publishers(graph.publishers)
        return []

    def on_tick(self) -> list[Action]:
        """The watchdog tick (lockstep, and realtime before its start) or a realtime step."""
        if self.core.finished:
            return []
        if not self.core.started:
            return self.gate.on_tick()
        return self.stepper.on_tick()

    def on_surfaces(self, sec: int, nanosec: int, names: Sequence[str],
                    values: Sequence[float]) -> list[Action]:
        """A well-formed surfaces sample (``names`` from SURFACES, ``values`` rad)."""
        t_ns = stamp_to_ns(sec, nanosec)
        self.core.answered(t_ns)
        return self.stepper.on_surfaces(t_ns, names, values)

    def on_gust(self, sec: int, nanosec: int, gust_ft_s: float) -> list[Action]:
        """A well-formed gust sample (vertical gust, ft/s, positive up)."""
        return self.stepper.on_gust(stamp_to_ns(sec, nanosec), gust_ft_s)

    def reject(self, topic: str, rejection: Rejection) -> list[Action]:
        """Count a sample the node refused; one log line."""
        return self.core.reject(topic, rejection)

    def settings_problem(self, settings: PlantSettings) -> str:
        """Why ``update_settings(settings)`` would be refused ('' if it would not)."""
        return self.core.settings_problem(settings)

    def update_settings(self, settings: PlantSettings) -> list[Action]:
        """New settings from here on (ValueError for ones ``settings_problem`` refuses)."""
        self.core.update_settings(settings)
        return []

    # -- health ----------------------------------------------------------------------------
    def status(self) -> tuple[str, str]:
        """(level 'ok' | 'warn' | 'error', message) for the diagnostics (reads only)."""
        return self.health.status()

    def reported(self) -> None:
        """The node published a report: a new interval for the counts that say WARN once."""
        self.health.reported()

    def values(self) -> dict[str, object]:
        """Diagnostic key/values of the protocol."""
        return self.health.values()
