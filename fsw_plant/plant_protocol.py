"""The plant's stepping protocol as a plain object: events in, actions out (no ROS).

The plant node maps messages and timers to the events below and carries out the actions it
gets back; tests drive the same object with a fake clock.

Events: ``on_tick()`` (the node's watchdog timer in lockstep, its dt wall timer in realtime),
``on_surfaces(sec, nanosec, names, values)`` (a well-formed /fsw/surfaces sample, rad),
``on_gust(sec, nanosec, gust_ft_s)`` (a well-formed /fsw/gust sample, ft/s positive up) and
``reject(topic, rejection)`` for samples the node found malformed. The clock (wall time, s),
the peers still missing before step 0 and whether a gust publisher exists are callables
given at construction.

Actions: ``Publish(k)`` (publish clock, measurements and state of sample k: ``plant.x`` and
``plant.measure()`` are that sample), ``StartTicker(period_s)``, ``StopTimers()``,
``Log(level, text)``, ``Report()`` (publish diagnostics now) and ``Finished(reason)``.

Start: while peers are missing the plant waits quietly (INFO when the missing set changes and
every ``STATUS_PERIOD_S`` of wall time, with the time waited so far); step 0 is published
``start_delay`` s after no peer is missing, with one INFO line (mode, velocity, dt, peers).
While running, one INFO status line every ``STATUS_PERIOD_S`` (step, sim time, steps/s).

Lockstep (``mode = lockstep``): the plant publishes sample k and advances to k + 1 only when
the surfaces stamped t_k have arrived and, if a gust publisher exists, the gust stamped t_k;
samples with other stamps are rejected (``past`` / ``future``). No surfaces within
``lockstep_timeout`` s of wall time: lockstep timeout (ERROR), the failsafe surfaces are held
and sample k is published again every ``lockstep_timeout`` s until a SAS answers (the time
reported is the time since sample k was first published). Step 0 waits up to ``join_grace`` s
for a gust publisher to appear (a gust node started with the plant flies from step 0).
Surfaces in but no gust after ``gust_timeout`` s: while a gust publisher is still matched the
gust is late, not lost, and the plant keeps waiting (republishing sample k every
``lockstep_timeout`` s, which also serves a gust node that joined late); once no gust
publisher is left (a killed node's endpoints vanish when its DDS participant's lease expires),
the step is flown with no gust and the plant stops waiting for gusts until one arrives again
(WARN). A gust node that joins (or comes back) after the start is waited for from the step
after its first answer. A late sample therefore never changes the
flight; only a dead peer does.

Realtime (``mode = realtime``): after the same start, every tick advances with the surfaces
and gust last received for the current step. A tick without the current step's surfaces is a
missed sample (the held surfaces fly again); ``watchdog_steps`` missed in a row engage the
failsafe; surfaces for an older step are late. The measurement-to-surface latency of every
answer is kept in a histogram.

Failsafe ``hold`` keeps the surfaces last applied; ``neutral`` sets them to 0 rad. The
integration stops at the duration (``duration_ns`` of sim time, 0 = forever) or at a departure
(``fsw_plant.sampled_plant``): the departing state is never published.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from fsw_plant.contract.checks import Rejection, RejectionLog, lockstep_stamp, stamp_to_ns
from fsw_plant.latency import LatencyHistogram
from fsw_plant.model import SURFACES
from fsw_plant.sampled_plant import SURFACE_COLUMNS, SampledPlant

MODES = ("lockstep", "realtime")
#: Wall time between the plant's INFO status lines (waiting for peers, then running), s.
STATUS_PERIOD_S = 5.0
#: While no answer to step 0 has come, step 0 is published again this often (a peer that
#: matched just after it went out gets it), s; after ``lockstep_timeout`` + STATUS_PERIOD_S
#: without an answer it is a lockstep timeout like any other.
START_REPUBLISH_S = 0.25
FAILSAFES = ("hold", "neutral")
#: Wall time from "no peer is missing" to step 0, s. A plant started after the rest of the
#: graph discovers the other processes' endpoints in no fixed order, and an observer's (a
#: recorder or probe started before the graph) can come after the SAS's and the gust node's:
#: up to 0.62 s later in 30 four-executable bring-ups beside a busy process
#: (benchmarks/stress_bringup.py), which lost 27-422 first states to the probe in 3 runs of 30
#: with 0.2 s and none with 1 s.
START_DELAY_S = 1.0
SURFACES_TOPIC = "/fsw/surfaces"
GUST_TOPIC = "/fsw/gust"
_SURFACE_INDEX = {name: i for i, name in enumerate(SURFACES)}


@dataclass(frozen=True)
class PlantSettings:
    """Protocol settings: ``mode``, wall-time timeouts (s), ``join_grace`` (s wall: step 0
    waits this long for a gust publisher to appear, so that a gust node started with the plant
    flies from step 0), ``watchdog_steps`` (ticks), ``failsafe``, ``start_delay`` (s wall) and
    ``duration_ns`` (sim time, 0 = forever)."""

    mode: str = "lockstep"
    lockstep_timeout: float = 1.0
    gust_timeout: float = 0.5
    join_grace: float = 1.0
    watchdog_steps: int = 3
    failsafe: str = "hold"
    start_delay: float = START_DELAY_S
    duration_ns: int = 0

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {', '.join(MODES)}, got {self.mode!r}")
        if self.failsafe not in FAILSAFES:
            raise ValueError(f"failsafe must be one of {', '.join(FAILSAFES)}, "
                             f"got {self.failsafe!r}")


@dataclass(frozen=True)
class Publish:
    """Publish sample ``k`` (the plant's current state and measurement)."""

    k: int


@dataclass(frozen=True)
class StartTicker:
    """Start the realtime step timer with this period (s, wall)."""

    period_s: float


@dataclass(frozen=True)
class StopTimers:
    """Stop the node's step and watchdog timers (the loop has ended)."""


@dataclass(frozen=True)
class Log:
    """Log ``text`` at ``level`` ('info', 'warning' or 'error')."""

    level: str
    text: str


@dataclass(frozen=True)
class Report:
    """Publish the diagnostics now."""


@dataclass(frozen=True)
class Finished:
    """The loop has ended: ``reason`` is 'duration' or the departure."""

    reason: str


Action = Publish | StartTicker | StopTimers | Log | Report | Finished


class PlantProtocol:
    """The lockstep / realtime rules around a ``SampledPlant``; see the module docstring."""

    def __init__(self, plant: SampledPlant, settings: PlantSettings,
                 clock: Callable[[], float], missing_peers: Callable[[], list[str]],
                 gust_source: Callable[[], bool],
                 peers: Callable[[], str] = lambda: "",
                 publishers: Callable[[str], list[str]] = lambda topic: []) -> None:
        self.plant, self.settings = plant, settings
        self.clock, self.missing_peers, self.gust_source = clock, missing_peers, gust_source
        self.peers, self.publishers = peers, publishers
        # One answer per step: what the last step flew on, by topic, and while two sources
        # answer, the distinct answers to the current step.
        self._flown: dict[str, tuple[int, tuple]] = {}
        self.ambiguous = ""
        self._answers: dict[str, set[tuple]] = {SURFACES_TOPIC: set(), GUST_TOPIC: set()}
        self._conflict: dict[str, int] = {}
        self.dt_ns = round(plant.dt * 1e9)
        now = clock()
        self.started = self.finished = False
        self.started_at = self.finished_at = now
        self._created = now
        self._waiting_for: tuple[str, ...] = ()
        self._status_at = self._start_said = now
        self._status_k = 0
        self._ready_since: float | None = None
        self._last_publish = self._step_since = now
        self._published_at: dict[int, float] = {}
        self._surfaces: np.ndarray | None = None
        self._gust: float | None = None
        self._surface_answer: tuple = ()
        self._gust_answer: float | None = None
        self.timeouts = self.missed = self.late = self._missed_in_row = 0
        self.latencies = LatencyHistogram()
        self.rejections = RejectionLog((SURFACES_TOPIC, GUST_TOPIC))
        self.failsafe_active = False
        self.failsafe_since: float | None = None
        self.recoveries: list[float] = []
        self.gust_lost = False
        self.gust_losses = 0
        self._gust_known = False
        self.departed = ""
        self.timeout_reason = ""
        self.position_limited_steps = self.rate_limited_steps = self.limited_since_report = 0

    # -- derived ---------------------------------------------------------------------------
    @property
    def k(self) -> int:
        """The current sample (published, not yet advanced from)."""
        return self.plant.k

    @property
    def t_ns(self) -> int:
        """Sim time of the current sample, ns."""
        return self.plant.k * self.dt_ns

    @property
    def steps_per_second(self) -> float:
        """Steps per wall-clock second from step 0 to the end (NaN before the end)."""
        if not self.finished or self.finished_at <= self.started_at:
            return float("nan")
        return self.plant.k / (self.finished_at - self.started_at)

    # -- events ----------------------------------------------------------------------------
    def reject(self, topic: str, rejection: Rejection) -> list[Action]:
        """Count a sample the node (or this protocol) refused; one log line."""
        return [Log("warning", f"rejected {self.rejections.add(topic, rejection)}")]

    def on_surfaces(self, sec: int, nanosec: int, names: Sequence[str],
                    values: Sequence[float]) -> list[Action]:
        """A well-formed surfaces sample (``names`` from SURFACES, ``values`` rad)."""
        t_ns = stamp_to_ns(sec, nanosec)
        if not isinstance(t_ns, Rejection) and t_ns % self.dt_ns == 0:
            sent = self._published_at.get(t_ns // self.dt_ns)
            if sent is not None:
                self.latencies.add(self.clock() - sent)
        if self.finished or (not self.started and self.settings.mode == "lockstep"):
            return []
        if isinstance(t_ns, Rejection):
            return self.reject(SURFACES_TOPIC, t_ns)
        if self.settings.mode == "realtime":
            if t_ns != self.t_ns:
                self.late += 1
                return []
            self._surfaces = self._surface_vector(names, values)
            return []
        answer = (tuple(names), tuple(values))
        second = self._second_answer(SURFACES_TOPIC, t_ns, answer)
        if second is not None:
            return second
        problem = lockstep_stamp(t_ns, self.t_ns)
        if problem is not None:
            return self.reject(SURFACES_TOPIC, problem)
        if self.ambiguous:
            self._answers[SURFACES_TOPIC].add(answer)
            return []
        actions = self._recover() if self.failsafe_active else []
        self._surfaces = self._surface_vector(names, values)
        self._surface_answer = answer
        return actions + self._try_advance()

    def _second_answer(self, topic: str, t_ns: int, answer: tuple) -> list[Action] | None:
        """None, or what to do with an answer for the step just flown: the same answer again
        (to a step published again) is dropped quietly; a different one is refused as past
        (a stray sample), and when the next step gets a different second answer too, a second
        source answers on ``topic``: lockstep stops advancing until one is left."""
        flown = self._flown.get(topic)
        if flown is None or flown[0] != t_ns:
            return None
        if flown[1] == answer:
            return []
        if self.ambiguous:
            return []
        step = t_ns // self.dt_ns
        repeated = self._conflict.get(topic) == step - 1
        self._conflict[topic] = step
        if not repeated:
            problem = lockstep_stamp(t_ns, self.t_ns)
            return self.reject(topic, Rejection("past", f"{problem.reason if problem else ''}; "
                                                "it differs from the answer flown (a second "
                                                "source?)"))
        names = self.publishers(topic)
        self.ambiguous = (f"two sources answer on {topic}: step {self.k - 1} got two different "
                          f"answers; publishers {', '.join(names) or 'unknown'}; lockstep holds "
                          f"step {self.k} until one source is left")
        self._answers = {SURFACES_TOPIC: set(), GUST_TOPIC: set()}
        return [Log("error", self.ambiguous), Report()]

    def on_gust(self, sec: int, nanosec: int, gust_ft_s: float) -> list[Action]:
        """A well-formed gust sample (vertical gust, ft/s, positive up)."""
        if self.finished:
            return []
        t_ns = stamp_to_ns(sec, nanosec)
        actions: list[Action] = []
        if not isinstance(t_ns, Rejection) and t_ns < self.t_ns and (
                self.gust_lost or not self._gust_known):
            # A gust node that joined (or came back) answers a step the plant already flew
            # without gust: not a bad sample; the next step waits for its gust.
            self.gust_lost, self._gust_known = False, True
            return [Log("info", f"a gust source joined at step {self.k}")]
        if not isinstance(t_ns, Rejection) and self.settings.mode == "lockstep" \
                and self.started:
            second = self._second_answer(GUST_TOPIC, t_ns, gust_ft_s)
            if second is not None:
                return second
            problem = lockstep_stamp(t_ns, self.t_ns)
            t_ns = t_ns if problem is None else problem
        if isinstance(t_ns, Rejection):
            return self.reject(GUST_TOPIC, t_ns)
        if self.settings.mode == "lockstep" and self.started:
            if self.ambiguous:
                self._answers[GUST_TOPIC].add(gust_ft_s)
                return []
            self._gust_answer = gust_ft_s
        self._gust_known = True
        if self.gust_lost:
            self.gust_lost = False
            actions.append(Log("info", f"gust back at step {self.k}"))
        if self.settings.mode == "realtime":
            self._gust = gust_ft_s
        elif self.started:
            self._gust = gust_ft_s
            actions += self._try_advance()
        return actions

    def on_tick(self) -> list[Action]:
        """The watchdog tick (lockstep, and realtime before its start) or a realtime step."""
        if self.finished:
            return []
        if not self.started:
            return self._wait_for_start()
        if self.settings.mode == "realtime":
            return self._realtime_step()
        return self._watchdog()

    # -- start -----------------------------------------------------------------------------
    @property
    def waiting_for(self) -> str:
        """What step 0 still waits for ('' once started or ready)."""
        return " and ".join(self._waiting_for)

    def _wait_for_start(self) -> list[Action]:
        now = self.clock()
        missing = tuple(self.missing_peers())
        actions: list[Action] = []
        if missing and (missing != self._waiting_for or now - self._status_at
                        >= STATUS_PERIOD_S):
            self._status_at = now
            actions.append(Log("info", f"step 0 waits for {' and '.join(missing)} "
                                       f"({now - self._created:.1f} s so far)"))
        self._waiting_for = missing
        if missing:
            self._ready_since = None
            return actions
        if self._ready_since is None:
            self._ready_since = now
        if now - self._ready_since < self.settings.start_delay:
            return actions
        self.started = True
        self.started_at = self._status_at = now
        plant = self.plant
        actions.append(Log("info", f"{self.settings.mode} loop started after "
                                   f"{now - self._created:.1f} s: {plant.velocity_ft_s:g} ft/s, "
                                   f"{'flexible' if plant.flexible else 'rigid'}, dt "
                                   f"{plant.dt:g} s; peers: {self.peers() or 'none'}"))
        if self.settings.mode == "realtime":
            actions.append(StartTicker(self.plant.dt))
        return [*actions, self._publish()]

    def _status(self, now: float) -> list[Action]:
        """The running status line every STATUS_PERIOD_S of wall time."""
        if now - self._status_at < STATUS_PERIOD_S:
            return []
        rate = (self.k - self._status_k) / (now - self._status_at)
        self._status_at, self._status_k = now, self.k
        return [Log("info", f"step {self.k}, t = {self.t_ns * 1e-9:.3f} s, {rate:.0f} steps/s")]

    # -- lockstep --------------------------------------------------------------------------
    def _watchdog(self) -> list[Action]:
        now = self.clock()
        actions = self._status(now)
        waited = now - self._step_since
        if self.ambiguous:
            return actions + self._resolve(now)
        if self._surfaces is not None:
            if waited < self.settings.gust_timeout:
                return actions
            if not self.gust_source():
                return [*actions, *self._try_advance()]
            if now - self._last_publish < self.settings.lockstep_timeout:
                return actions
            # The gust is late, its publisher alive: ask again (a late joiner gets the state).
            return [*actions, Log("info", f"gust for t = {self.t_ns * 1e-9:.6f} s late by "
                                          f"{waited:.3f} s (its publisher is alive): step "
                                          f"{self.k} published again"), self._publish(again=True)]
        if self.k == 0 and not self.recoveries and not self.failsafe_active:
            # Starting: a SAS or gust node that matched after step 0 went out gets it again.
            if now - self._last_publish < START_REPUBLISH_S:
                return actions
            if now - self._start_said >= STATUS_PERIOD_S:
                self._start_said = now
                actions.append(Log("info", f"no answer to step 0 yet after {waited:.1f} s: "
                                           f"publishing it again every {START_REPUBLISH_S:g} s"))
            if waited < self.settings.lockstep_timeout + STATUS_PERIOD_S:
                return [*actions, self._publish(again=True)]
        if now - self._last_publish < self.settings.lockstep_timeout:
            return actions
        self.timeouts += 1
        self.timeout_reason = (f"lockstep timeout: no surfaces for t = "
                               f"{self.t_ns * 1e-9:.6f} s (step {self.k}) after {waited:.3f} s")
        return [*actions, Log("error", self.timeout_reason),
                *self._enter_failsafe(self.timeout_reason), Report(), self._publish(again=True)]

    def _resolve(self, now: float) -> list[Action]:
        """While two sources answer: every ``lockstep_timeout`` s, fly the step if the answers
        since the last publish agree (one source left), else publish the step again."""
        if now - self._last_publish < self.settings.lockstep_timeout:
            return []
        surfaces, gusts = self._answers[SURFACES_TOPIC], self._answers[GUST_TOPIC]
        self._answers = {SURFACES_TOPIC: set(), GUST_TOPIC: set()}
        if len(surfaces) != 1 or len(gusts) > 1:
            return [self._publish(again=True)]
        self.ambiguous = ""
        names, values = next(iter(surfaces))
        self._surfaces = self._surface_vector(names, values)
        self._surface_answer = (names, values)
        if gusts:
            self._gust = self._gust_answer = next(iter(gusts))
        return [Log("info", f"one source answers again: lockstep goes on from step {self.k}"),
                *self._try_advance()]

    def _try_advance(self) -> list[Action]:
        if self._surfaces is None:
            return []
        actions: list[Action] = []
        if self._gust is None:
            if not self.gust_lost and self.gust_source():
                self._gust_known = True
                return []
            if self.k == 0 and self.clock() - self._step_since < self.settings.join_grace:
                return []            # a gust node starting with the plant may appear yet
            if self._gust_known and not self.gust_lost:
                self.gust_lost = True
                self.gust_losses += 1
                actions.append(Log("warning", f"no gust for t = {self.t_ns * 1e-9:.6f} s and no "
                                              "gust publisher left: flying on with no gust "
                                              "until one arrives"))
            self._gust = 0.0
        surfaces, gust = self._surfaces, self._gust
        self._flown = {SURFACES_TOPIC: (self.t_ns, self._surface_answer)}
        if self._gust_answer is not None:
            self._flown[GUST_TOPIC] = (self.t_ns, self._gust_answer)
        self._surfaces = self._gust = self._gust_answer = None
        return actions + self._advance(surfaces, gust)

    # -- realtime --------------------------------------------------------------------------
    def _realtime_step(self) -> list[Action]:
        actions = self._status(self.clock())
        if self._surfaces is None:
            self.missed += 1
            self._missed_in_row += 1
            if self._missed_in_row >= self.settings.watchdog_steps:
                actions += self._enter_failsafe(
                    f"SAS silent: {self._missed_in_row} ticks without surfaces")
            surfaces = self.plant.held_surfaces()
        else:
            if self.failsafe_active:
                actions += self._recover()
            self._missed_in_row = 0
            surfaces = self._surfaces
        gust = self._gust if self._gust is not None else 0.0
        self._surfaces = None
        return actions + self._advance(surfaces, gust)

    # -- shared ----------------------------------------------------------------------------
    def _surface_vector(self, names: Sequence[str], values: Sequence[float]) -> np.ndarray:
        u = self.plant.held_surfaces()
        for name, value in zip(names, values, strict=True):
            u[_SURFACE_INDEX[name]] = value
        return u

    def _publish(self, again: bool = False) -> Publish:
        """Publish the current sample (``again``: the same step once more)."""
        now = self.clock()
        self._last_publish = now
        if not again:
            self._step_since = now
            self._published_at[self.k] = now
        return Publish(self.k)

    def _advance(self, surfaces: np.ndarray, gust_ft_s: float) -> list[Action]:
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
        actions: list[Action] = [self._publish()]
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

    def _enter_failsafe(self, reason: str) -> list[Action]:
        self.timeout_reason = reason
        if self.failsafe_active:
            return []
        self.failsafe_active = True
        self.failsafe_since = self.clock()
        if self.settings.failsafe == "neutral":
            self.plant.v_held[SURFACE_COLUMNS] = 0.0
        return [Log("error", f"{reason}; failsafe {self.settings.failsafe}")]

    def _recover(self) -> list[Action]:
        now = self.clock()
        took = now - (self.failsafe_since if self.failsafe_since is not None else now)
        self.recoveries.append(took)
        self.failsafe_active = False
        self.failsafe_since = None
        self._missed_in_row = 0
        return [Log("info", f"surfaces back at step {self.k} after {took:.3f} s of failsafe")]

    # -- health ----------------------------------------------------------------------------
    def status(self) -> tuple[str, str]:
        """(level 'ok' | 'warn' | 'error', message) for the diagnostics; starts a new report
        interval for the counts that say WARN once."""
        if self.departed:
            level, message = "error", self.departed
        elif self.ambiguous:
            level, message = "error", self.ambiguous
        elif self.failsafe_active:
            level, message = "error", f"failsafe {self.settings.failsafe}: {self.timeout_reason}"
        elif self.timeouts and not self.recoveries:
            level, message = "error", self.timeout_reason
        elif self.rejections.since_report:
            level, message = "warn", self.rejections.summary()
        elif self.limited_since_report:
            level = "warn"
            message = f"actuator limits active on {self.limited_since_report} steps"
        elif self.gust_lost:
            level, message = "warn", "no gust source: flying with no gust"
        elif self.missed:
            level, message = "warn", f"{self.missed} missed samples"
        else:
            level, message = "ok", "finished" if self.finished else "running"
        self.rejections.reported()
        self.limited_since_report = 0
        return level, message

    def values(self) -> dict[str, object]:
        """Diagnostic key/values of the protocol."""
        lat = self.latencies
        return {
            "mode": self.settings.mode, "step": self.k, "sim_time_s": f"{self.t_ns * 1e-9:.9f}",
            "velocity_ft_s": self.plant.velocity_ft_s, "flexible": self.plant.flexible,
            "lockstep_timeouts": self.timeouts, "missed_samples": self.missed,
            "late_samples": self.late, "latency_median_s": f"{lat.percentile(50):.6g}",
            "latency_p99_s": f"{lat.percentile(99):.6g}", "latency_max_s": f"{lat.max:.6g}",
            "latency_count": lat.count,
            "finished": self.finished, "failsafe_active": self.failsafe_active,
            "failsafe_recoveries": len(self.recoveries), "gust_lost": self.gust_lost,
            "gust_losses": self.gust_losses, "departed": self.departed or "no",
            "ambiguous_sources": self.ambiguous or "no",
            "limits_enabled": self.plant.limits is not None,
            "position_limited_steps": self.position_limited_steps,
            "rate_limited_steps": self.rate_limited_steps,
            **self.rejections.values(),
        }
