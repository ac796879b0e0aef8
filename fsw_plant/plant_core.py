"""What both steppers of the plant's protocol share (no ROS): the settings, the sampled plant,
publishing sample k, advancing, the failsafe, the end of the run and the run's counters.

The core owns its plant: nothing else changes it after construction (each ``Publish`` carries
the sample it publishes). Settings reach it through ``update_settings``: a new airspeed
re-linearizes and re-discretizes the plant with its state kept (not while a velocity profile
sets the airspeed), and the actuator limits and departure bounds apply from the next step.
``mode`` is fixed at construction.

The plant is the paper's ``SampledPlant`` (hardware ``ideal``) or a hardware profile's
``fsw_plant.hardware.plant.HardwarePlant``. With a hardware plant the flight computer answers
every ``frame_steps`` (N) steps: only the frame instants k = j N publish measurements and take
surfaces (``frame_now``), which reach the servos after the computer's delay; every step is
integrated, with its gust. The servos' own rate and travel limits apply (``settings.limits``
is not used), and ``state`` is the augmented state (the aircraft's, then the servos' and the
sensor filters', ``plant.states``).

Failsafe ``hold`` keeps the surfaces last applied (commanded); ``neutral`` sets them (commands
them) to 0 rad. The integration stops at the duration (``duration_ns`` of sim time, 0 =
forever) or at a departure (``fsw_plant.sampled_plant``): the departing state is never
published.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from fsw_plant.actuators import ActuatorLimits
from fsw_plant.contract.actions import Action, Finished, Log, Publish, Report, StopTimers
from fsw_plant.contract.checks import Rejection, RejectionLog
from fsw_plant.envelope import DepartureBounds
from fsw_plant.hardware.plant import HardwarePlant
from fsw_plant.latency import LatencyHistogram
from fsw_plant.model import SURFACES
from fsw_plant.sampled_plant import SampledPlant

MODES = ("lockstep", "realtime")
FAILSAFES = ("hold", "neutral")
#: Wall time between the plant's INFO status lines (waiting for peers, then running), s.
STATUS_PERIOD_S = 5.0
#: Wall time from "no peer is missing" to step 0, s. A plant started after the rest of the
#: graph discovers the other processes' endpoints in no fixed order, and an observer's (a
#: recorder or probe started before the graph) can come after the SAS's and the gust node's:
#: up to 0.62 s later in 30 four-executable bring-ups beside a busy process
#: (benchmarks/stress_bringup.py), which lost 27-422 first states to the probe in 3 runs of 30
#: with 0.2 s and none with 1 s.
START_DELAY_S = 1.0
_SURFACE_INDEX = {name: i for i, name in enumerate(SURFACES)}
#: What the core flies: the paper's sampled plant or a hardware profile's.
Plant = SampledPlant | HardwarePlant


@dataclass(frozen=True)
class PlantSettings:
    """Protocol settings: ``mode`` (fixed), wall-time timeouts (s), ``join_grace`` (s wall:
    step 0 waits this long for a gust publisher to appear, so that a gust node started with the
    plant flies from step 0), ``watchdog_steps`` (ticks), ``failsafe``, ``start_delay`` (s
    wall), ``duration_ns`` (sim time, 0 = forever), and what the plant flies with:
    ``velocity_ft_s`` (ft/s; None: the plant's own), ``limits`` (None: off) and ``bounds``."""

    mode: str = "lockstep"
    lockstep_timeout: float = 1.0
    gust_timeout: float = 0.5
    join_grace: float = 1.0
    watchdog_steps: int = 3
    failsafe: str = "hold"
    start_delay: float = START_DELAY_S
    duration_ns: int = 0
    velocity_ft_s: float | None = None
    limits: ActuatorLimits | None = None
    bounds: DepartureBounds = field(default_factory=DepartureBounds)

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {', '.join(MODES)}, got {self.mode!r}")
        if self.failsafe not in FAILSAFES:
            raise ValueError(f"failsafe must be one of {', '.join(FAILSAFES)}, "
                             f"got {self.failsafe!r}")


@dataclass(frozen=True)
class PlantGraph:
    """What the node knows of the graph, as the protocol needs it (an event, ``on_graph``):
    ``missing`` (what step 0 still waits for, one phrase each), ``gust_source`` (a gust
    publisher exists: matched to the plant, or discovered before the match), ``peers`` (the
    nodes on the loop's topics, for the start line) and ``publishers`` (input topic -> the
    nodes publishing it, for the two-sources error)."""

    missing: tuple[str, ...] = ()
    gust_source: bool = False
    peers: str = ""
    publishers: dict[str, tuple[str, ...]] = field(default_factory=dict)


class GustWatch:
    """What the plant knows of its gust source: ``source`` (the graph's word: a publisher
    exists), ``known`` (one has answered or been seen since the start), ``lost`` (lockstep
    flies on without gust: no publisher was left when a gust was due) and ``losses``."""

    def __init__(self) -> None:
        self.source = self.known = self.lost = False
        self.losses = 0

    def joined(self, t_ns: int, current_ns: int, k: int) -> list[Action] | None:
        """A gust stamped ``t_ns`` for a step before the current one (``current_ns``, step
        ``k``) from a source that joined or came back after the plant flew without gust: not a
        bad sample; the next step waits for its gust. None for any other gust."""
        if t_ns < current_ns and (self.lost or not self.known):
            self.lost, self.known = False, True
            return [Log("info", f"a gust source joined at step {k}")]
        return None

    def heard(self, k: int) -> list[Action]:
        """A gust for the current step (``k``) came."""
        self.known = True
        if not self.lost:
            return []
        self.lost = False
        return [Log("info", f"gust back at step {k}")]


class PlantCore:
    """The sampled plant and the run around it; see the module docstring. ``topics`` are the
    names of the two input topics (surfaces, gust), for the rejection counts."""

    def __init__(self, plant: Plant, settings: PlantSettings,
                 clock: Callable[[], float], topics: tuple[str, str]) -> None:
        self.plant, self.clock = plant, clock
        self.settings = settings
        self.hardware = isinstance(plant, HardwarePlant)
        self.frame_steps = plant.frame_steps if self.hardware else 1
        self._take_limits(settings)
        self.dt_ns = round(plant.dt * 1e9)
        now = clock()
        self.started = self.finished = False
        self.created = self.started_at = self.finished_at = now
        self.last_publish = self.step_since = now
        self._published_at: dict[int, float] = {}
        self._status_at, self._status_k = now, 0
        self.latencies = LatencyHistogram()
        self.rejections = RejectionLog(topics)
        self.timeouts = self.missed = self.late = 0
        self.failsafe_active = False
        self.failsafe_since: float | None = None
        self.recoveries: list[float] = []
        self.departed = self.timeout_reason = ""
        self.position_limited_steps = self.rate_limited_steps = self.limited_since_report = 0

    @property
    def k(self) -> int:
        """The current sample (published, not yet advanced from)."""
        return self.plant.k

    @property
    def t_ns(self) -> int:
        """Sim time of the current sample, ns."""
        return self.plant.k * self.dt_ns

    def frame_now(self) -> bool:
        """Whether the current step is a frame instant (surfaces due; always, ideal)."""
        return self.plant.k % self.frame_steps == 0

    @property
    def next_frame_ns(self) -> int:
        """Sim time of the current or next frame instant, ns."""
        return -(-self.plant.k // self.frame_steps) * self.frame_steps * self.dt_ns

    @property
    def state_names(self) -> tuple[str, ...]:
        """The names of a published state (hardware: the augmented state)."""
        return self.plant.states

    @property
    def measurement_names(self) -> tuple[str, ...]:
        """The names of the published measurements."""
        return self.plant.measurements if self.hardware else self.plant.outputs

    @property
    def hardware_name(self) -> str:
        """The hardware profile flown (``ideal``: the paper's model)."""
        return self.plant.hardware.name if self.hardware else "ideal"

    @property
    def limits_active(self) -> bool:
        """Whether actuator limits apply (hardware: the servos' own, if any is finite)."""
        if self.hardware:
            return any(np.isfinite(sv.rate_limit_rad_s) or np.isfinite(sv.position_limit_rad)
                       for sv in self.plant.hardware.servos.values())
        return self.plant.limits is not None

    def held(self) -> np.ndarray | None:
        """What a step flies without an answer: the held surfaces (ideal), or no new command
        (None: hardware, the servos keep the last one)."""
        return None if self.hardware else self.plant.held_surfaces()

    def _take_limits(self, settings: PlantSettings) -> None:
        if not self.hardware:
            self.plant.limits = settings.limits
        self.plant.bounds = settings.bounds

    # -- settings --------------------------------------------------------------------------
    def settings_problem(self, settings: PlantSettings) -> str:
        """Why the protocol cannot take ``settings`` now ('' if it can)."""
        if settings.mode != self.settings.mode:
            return f"mode cannot change at run time (it is {self.settings.mode})"
        if (self.plant.profile is not None and settings.velocity_ft_s is not None
                and settings.velocity_ft_s != self.settings.velocity_ft_s):
            return "velocity_ft_s cannot change while velocity_profile sets the airspeed"
        return ""

    def update_settings(self, settings: PlantSettings) -> None:
        """Take new settings (ValueError for ones ``settings_problem`` refuses)."""
        problem = self.settings_problem(settings)
        if problem:
            raise ValueError(problem)
        if settings.velocity_ft_s is not None \
                and settings.velocity_ft_s != self.settings.velocity_ft_s:
            self.plant.relinearize(settings.velocity_ft_s)
        self._take_limits(settings)
        self.settings = settings

    # -- samples ---------------------------------------------------------------------------
    def reject(self, topic: str, rejection: Rejection) -> list[Action]:
        """Count a sample the node (or the protocol) refused; one log line."""
        return [Log("warning", f"rejected {self.rejections.add(topic, rejection)}")]

    def answered(self, t_ns: int | Rejection) -> None:
        """A surfaces sample stamped ``t_ns`` came: its latency from the publish of that step."""
        if not isinstance(t_ns, Rejection) and t_ns % self.dt_ns == 0:
            sent = self._published_at.get(t_ns // self.dt_ns)
            if sent is not None:
                self.latencies.add(self.clock() - sent)

    def surface_vector(self, names: Sequence[str], values: Sequence[float]) -> np.ndarray:
        """The surfaces to fly (SURFACES order, rad): ``values`` by ``names``, the held ones
        (hardware: the last commanded) for the surfaces not named."""
        u = self.plant.commanded() if self.hardware else self.plant.held_surfaces()
        for name, value in zip(names, values, strict=True):
            u[_SURFACE_INDEX[name]] = value
        return u

    # -- the run ---------------------------------------------------------------------------
    def start(self, now: float) -> None:
        """Step 0 goes out now (``now``, the clock's time)."""
        self.started = True
        self.started_at = self._status_at = now

    def status_line(self, now: float) -> list[Action]:
        """The running status line every STATUS_PERIOD_S of wall time."""
        if now - self._status_at < STATUS_PERIOD_S:
            return []
        rate = (self.k - self._status_k) / (now - self._status_at)
        self._status_at, self._status_k = now, self.k
        return [Log("info", f"step {self.k}, t = {self.t_ns * 1e-9:.3f} s, {rate:.0f} steps/s")]

    def publish(self, again: bool = False) -> Publish:
        """Publish the current sample (``again``: the same step once more)."""
        now = self.clock()
        self.last_publish = now
        if not again:
            self.step_since = now
            self._published_at[self.k] = now
        plant = self.plant
        if not self.hardware:
            return Publish(self.k, plant.x, plant.measure(), plant.velocity_ft_s)
        return Publish(self.k, plant.z, plant.measure() if self.frame_now() else None,
                       plant.velocity_ft_s)

    def advance(self, surfaces: np.ndarray | None, gust_ft_s: float) -> list[Action]:
        """Fly one step with ``surfaces`` (rad, SURFACES order; hardware: the command read
        at this frame, None for none) and the gust (ft/s, positive up), publish the next
        sample, and end the run at a departure or the duration."""
        if self.hardware:
            if surfaces is not None:
                self.plant.command(surfaces)
            outcome = self.plant.step(gust_ft_s)
        else:
            outcome = self.plant.step(surfaces, gust_ft_s)
        self.position_limited_steps += outcome.position_limited
        self.rate_limited_steps += outcome.rate_limited
        self.limited_since_report += outcome.position_limited or outcome.rate_limited
        if outcome.departed:
            self.departed = (f"departure at t = {(self.t_ns + self.dt_ns) * 1e-9:.6f} s "
                             f"(step {self.k + 1}): {outcome.departed}; integration stopped")
            return self._finish(self.departed, Log("error", self.departed))
        self._published_at.pop(self.k - 2, None)
        duration = self.settings.duration_ns
        actions: list[Action] = [self.publish()]
        if duration > 0 and self.t_ns >= duration:
            now = self.clock()
            wall = max(now - self.started_at, 1e-9)
            actions += self._finish("duration", Log(
                "info", f"duration reached at t = {self.t_ns * 1e-9:.6f} s, {self.k} steps in "
                        f"{wall:.3f} s wall ({self.k / wall:.0f} steps/s)"))
        return actions

    def _finish(self, reason: str, log: Log) -> list[Action]:
        self.finished = True
        self.finished_at = self.clock()
        return [log, StopTimers(), Report(), Finished(reason)]

    # -- failsafe --------------------------------------------------------------------------
    def enter_failsafe(self, reason: str) -> list[Action]:
        """The SAS is silent: hold the surfaces or set them neutral (once), say why."""
        self.timeout_reason = reason
        if self.failsafe_active:
            return []
        self.failsafe_active = True
        self.failsafe_since = self.clock()
        if self.settings.failsafe == "neutral":
            if self.hardware:
                self.plant.command(np.zeros(len(SURFACES)))
            else:
                self.plant.hold_surfaces(np.zeros(len(SURFACES)))
        return [Log("error", f"{reason}; failsafe {self.settings.failsafe}")]

    def recover(self) -> list[Action]:
        """Surfaces are back: leave the failsafe and say how long it lasted."""
        now = self.clock()
        took = now - (self.failsafe_since if self.failsafe_since is not None else now)
        self.recoveries.append(took)
        self.failsafe_active = False
        self.failsafe_since = None
        return [Log("info", f"surfaces back at step {self.k} after {took:.3f} s of failsafe")]
