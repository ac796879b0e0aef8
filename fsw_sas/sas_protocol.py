"""The SAS's protocol as a plain object: events in, actions out (no ROS).

The SAS node maps messages and timers to the events below and carries out the actions; tests
drive the same object with a fake clock.

Events (each returns a list of ``fsw_plant.contract.actions.Action``): ``on_sample(sec,
nanosec, names, values)`` (a well-formed measurement or state sample, the paper's units),
``on_command(sec, nanosec, theta_c)`` (a well-formed pitch-rate command, rad/s), ``on_tick()``
(the command watchdog), ``on_graph(SasGraph)`` (whether a pitch-rate command publisher
exists, as the node sees the graph when it looks: every watchdog tick), ``change_law(law)``
(new gains, already validated), ``update_settings(SasSettings)`` and ``reject(topic,
rejection)``. The wall clock (s) is a
callable given at construction.

Actions: ``Answer(sec, nanosec, surfaces, u)`` (publish the surfaces u, rad, stamped like the
sample), ``LawChange`` (publish the law now taking effect, stamped with the first sample it
flies) and ``Log(level, text)``. ``status()`` and ``values()`` only read; ``reported()``
starts a new report interval.

Pairing: each sample is answered once with the command of the same stamp. If the command has
not arrived but a command publisher exists (the graph shows one, or a command came less than
``command_timeout`` ago and none for a later stamp is waiting: the graph event can lag the first
commands), the sample waits for it. After ``command_timeout``
s (wall) with no command publisher left (a killed node's endpoints vanish when its DDS
participant's lease expires) it is answered with theta_c = 0 and the SAS stops waiting for
commands until one arrives again (WARN); while a publisher is still matched the command is
late, not lost, and the sample keeps waiting (the plant publishes the step again). A late
command therefore never changes the flight; only a dead gust node does. Without a command
publisher theta_c = 0; the first sample waits for one to appear, unless a newer sample comes
first (a realtime plant does not wait): a first sample stamped t = 0 (the loop starts with it)
up to ``join_grace`` s, so that a gust node started with the SAS commands from the first step;
a later one (a SAS that joins a running loop, e.g. a restarted one) only until the SAS has been
up for ``DISCOVERY_ROUND_S`` (``fsw_plant.contract.discovery``; at most ``join_grace``): a gust
node flying in that loop was running before this SAS and has been discovered by then, so none
seen means none there. Either wait ends only at a look at the graph (``on_graph``) taken after
it: a sample taken before the node first looked (a restarted SAS whose first sample waited in
its reader while it started) waits for that look, and is not flown with theta_c = 0 on a view
older than the wait.

Stamps (``fsw_plant.contract.checks.StampTracker``): the first sample may carry any stamp
>= 0 (a SAS may join a running plant); later samples and commands are refused more than
``future_horizon`` after the last accepted sample or before it; a repeat of the last answered
stamp (the plant published the step again) gets the same answer again, without a second pass
through the law (whose u_{k-1} is the previous answer). At most ``MAX_COMMANDS`` commands
wait for their samples; beyond that the earliest is dropped, and commands for samples older
than the one answered are dropped when it is.

Gains: a new law with the same names as the one in force is blended linearly over
``blend_time`` s of sample time, unless no sample has been answered yet; otherwise the switch
is immediate. A blend starts at the next answered sample, from the law that flew the sample
answered before it (mid-blend: that sample's blend), whenever between the two the new law
arrived: so a flight is fixed by the samples and by which sample each change first flies
(``LawChange``), not by wall-clock timing, and a recording of the changes replays it exactly.
A law that arrives while another still waits for its first sample replaces it.

Limits: the commands pass the actuator limits: beyond them they are counted as saturated and,
with ``clip``, clipped exactly as the plant clips them, so that the held u_{k-1} is what the
plant applied. With ``warn_saturation`` a saturated command makes the next report WARN;
without (the node's limits off) the count is a statistic of the values.

Hardware: on a profile (``hardware``, ``fsw_sas.sas_frame``) the law is the flight computer's
frame law, whose state is its own model (``u_prev`` holds the law's state: u_{k-1} or s_j);
samples off the frame instants are refused, and the servos' limits are the plant's (the
settings carry none).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from fsw_plant.actuators import ActuatorLimits, apply_limits
from fsw_plant.contract.actions import Action, Log
from fsw_plant.contract.checks import (
    NS_PER_S,
    Rejection,
    RejectionLog,
    StampPolicy,
    StampTracker,
    stamp_to_ns,
)
from fsw_plant.contract.discovery import DISCOVERY_ROUND_S
from fsw_plant.hardware.profiles import profile
from fsw_plant.model import SURFACES
from fsw_plant.names import indices
from fsw_sas.blend import blend_fraction
from fsw_sas.frame_law import FrameLaw
from fsw_sas.sas_frame import Law, blendable, carried_state, initial_state, off_frame

#: Most commands kept for samples not yet received.
MAX_COMMANDS = 1000
#: A switch of gains is said at INFO at most this often (s, ``clock``'s time); the switches
#: between say DEBUG and the next INFO counts them (a scheduler may switch every frame; each
#: change is on /fsw/gain_changes and the gains in force in /diagnostics).
GAINS_INFO_PERIOD_S = 5.0


@dataclass(frozen=True, slots=True)
class Answer(Action):
    """Publish the surfaces ``u`` (rad) named ``surfaces``, stamped (sec, nanosec)."""

    sec: int
    nanosec: int
    surfaces: tuple[str, ...]
    u: list[float]


@dataclass(frozen=True, slots=True)
class LawChange(Action):
    """``law`` (the target of a blend, or the law switched to) for gains at ``velocity_ft_s``
    takes effect at the sample stamped (sec, nanosec): blended in over ``blend_time`` s of
    sample time from there, or (0) in force from there. (Blends are logged at DEBUG: a
    following scheduler pushes several a second, and ``/fsw/gain_changes`` and the
    diagnostics, ``law_changes``, already tell each one.)"""

    sec: int
    nanosec: int
    law: Law
    velocity_ft_s: float
    blend_time: float


@dataclass(frozen=True)
class SasSettings:
    """``command_timeout`` (s wall), ``join_grace`` (s wall: a first sample stamped t = 0 waits
    this long for a command publisher to appear; one joining a running loop less),
    ``blend_time`` (s of sample time), ``dt`` (the plant's, s, for the rate limits and the
    computer's frame), ``limits`` and ``clip`` (apply them), ``warn_saturation`` (a saturated
    command makes the report WARN), ``future_horizon`` (s), ``hardware`` (the profile whose
    frame the samples come at; fsw_plant.hardware.profiles)."""

    command_timeout: float = 0.5
    join_grace: float = 1.0
    blend_time: float = 0.5
    dt: float = 0.001
    limits: ActuatorLimits | None = None
    clip: bool = False
    future_horizon: float = 1.0
    warn_saturation: bool = True
    hardware: str = "ideal"

    @property
    def frame_ns(self) -> int:
        """The flight computer's frame, ns (ideal: the plant's step)."""
        return profile(self.hardware).computer.frame_steps(self.dt) * round(self.dt * 1e9)


@dataclass(frozen=True)
class SasGraph:
    """What the node knows of the graph: whether a pitch-rate command publisher exists
    (matched to the SAS, or discovered before the match)."""

    command_source: bool = False


class SasProtocol:
    """The SAS's pairing, blending and limiting around a ``ControlLaw`` (or, on a hardware
    profile, a ``FrameLaw``)."""

    def __init__(self, law: Law, settings: SasSettings, samples_topic: str,
                 command_topic: str, clock: Callable[[], float],
                 velocity_ft_s: float = math.nan, started: float | None = None) -> None:
        self.samples_topic, self.command_topic = samples_topic, command_topic
        self.clock = clock
        #: When the node started discovering the graph (``clock``'s time; default: now).
        self.started = clock() if started is None else started
        self.command_source = False
        self.rejections = RejectionLog((samples_topic, command_topic))
        self.stamps = StampTracker(settings.future_horizon)
        self.settings = settings
        self._frame_ns = settings.frame_ns
        self.law = law
        self.velocity_ft_s = velocity_ft_s
        self.u_prev = initial_state(law)
        self._target: Law | None = None
        self._blend_start_ns: int | None = None
        self._incoming: tuple[Law, float] | None = None
        self._announce: tuple[Law, float, float] | None = (law, velocity_ft_s, 0.0)
        self._answered_ns: int | None = None
        self.law_changes = 0
        self._commands: dict[int, float] = {}
        self._pending: tuple[int, int, int, np.ndarray] | None = None
        self._pending_since = 0.0
        self._last_answer: tuple[int, Answer] | None = None
        self._index: tuple[tuple[str, ...], list[int]] | None = None
        self._limits: tuple[tuple[str, ...], ActuatorLimits | None, ActuatorLimits | None] = (
            (), None, None)
        self.answered = self.saturated = self.saturated_since_report = 0
        self.blends = 0
        self._gains_said_at, self._gains_unsaid = -math.inf, 0
        self.command_lost = False
        self.command_losses = 0
        self._command_known = False
        self._command_at = -math.inf
        self._joining = True
        self._graph_at = -math.inf

    @property
    def commands_waiting(self) -> int:
        """Commands kept for samples not yet received (at most ``MAX_COMMANDS``)."""
        return len(self._commands)

    # -- gains -----------------------------------------------------------------------------
    @property
    def blending(self) -> bool:
        return self._target is not None or self._incoming is not None

    @property
    def description(self) -> str:
        """What the gains are (the target's while blending)."""
        if self._incoming is not None:
            return self._incoming[0].description
        return (self._target or self.law).description

    def would_blend(self, law: Law) -> bool:
        """Whether ``change_law(law)`` blends (else it switches at once)."""
        return (self.settings.blend_time > 0.0 and self.answered > 0
                and law.surfaces == self.law.surfaces
                and law.measurements == self.law.measurements and blendable(self.law, law))

    def law_in_force(self) -> Law:
        """The gains that flew the last answered sample (mid-blend: the blend there); a blend
        starts from them."""
        if self._target is None:
            return self.law
        return self.law.blend(self._target, self._fraction(self._answered_ns or 0))

    def change_law(self, law: Law, velocity_ft_s: float = math.nan) -> list[Action]:
        """Take new gains (for ``velocity_ft_s`` ft/s): blend them in from the next answered
        sample, or switch at once (see the module docstring)."""
        if self.would_blend(law):
            self._incoming = (law, velocity_ft_s)
            return [Log("debug", f"blending over {self.settings.blend_time:g} s to: "
                                f"{law.description}")]
        self._target = self._incoming = None
        self._install(law)
        self.velocity_ft_s = velocity_ft_s
        self._announce = (law, velocity_ft_s, 0.0)
        return [self._gains_now(law.description)]

    def _gains_now(self, description: str) -> Log:
        """The switch's log line: INFO, or DEBUG within GAINS_INFO_PERIOD_S of the last INFO
        (the next INFO counts those)."""
        now = self.clock()
        if now - self._gains_said_at < GAINS_INFO_PERIOD_S:
            self._gains_unsaid += 1
            return Log("debug", f"gains now: {description}")
        since = (f" ({self._gains_unsaid} more changes in the last "
                 f"{now - self._gains_said_at:.1f} s)" if self._gains_unsaid else "")
        self._gains_said_at, self._gains_unsaid = now, 0
        return Log("info", f"gains now: {description}{since}")

    def _install(self, law: Law) -> None:
        self.u_prev = carried_state(self.law, law, self.u_prev)
        self.law = law
        self._index = None

    def _fraction(self, t_ns: int) -> float:
        if self._blend_start_ns is None:
            return 0.0
        return blend_fraction((t_ns - self._blend_start_ns) / NS_PER_S,
                              self.settings.blend_time)

    def _law_at(self, t_ns: int) -> tuple[Law, list[Action]]:
        if self._incoming is not None:
            (law, velocity), self._incoming = self._incoming, None
            self.law = self.law_in_force()
            self._target, self._blend_start_ns = law, t_ns
            self.velocity_ft_s = velocity
            self.blends += 1
            self._announce = (law, velocity, self.settings.blend_time)
        if self._target is None:
            return self.law, []
        s = self._fraction(t_ns)
        if s >= 1.0:
            target, self._target = self._target, None
            self._install(target)
            return self.law, [Log("debug", f"gains now: {target.description}")]
        return self.law.blend(self._target, s), []

    # -- settings and graph ----------------------------------------------------------------
    def update_settings(self, settings: SasSettings) -> list[Action]:
        """New settings from the next event on (the stamp horizon too)."""
        self.settings = settings
        self._frame_ns = settings.frame_ns
        self.stamps.policy = StampPolicy.from_seconds(0.0, settings.future_horizon)
        return []

    def on_graph(self, graph: SasGraph) -> list[Action]:
        """What the node sees of the graph now (it looks every watchdog tick)."""
        self.command_source = graph.command_source
        self._graph_at = self.clock()
        return []

    # -- samples ---------------------------------------------------------------------------
    def reject(self, topic: str, rejection: Rejection) -> list[Action]:
        """Count a sample the node (or this protocol) refused; one log line."""
        return [Log("warning", f"rejected {self.rejections.add(topic, rejection)}")]

    def _selected(self, names: tuple[str, ...], values: Sequence[float]) -> np.ndarray:
        if self._index is None or self._index[0] != names:
            self._index = (names, indices(names, self.law.measurements, "measurement"))
        index = self._index[1]
        return np.array([values[i] for i in index])

    def on_sample(self, sec: int, nanosec: int, names: tuple[str, ...],
                  values: Sequence[float]) -> list[Action]:
        """A well-formed sample holding (at least) the law's measurements."""
        if isinstance(self.law, FrameLaw):
            t_ns = stamp_to_ns(sec, nanosec)
            wrong = None if isinstance(t_ns, Rejection) else off_frame(t_ns, self._frame_ns)
            if wrong is not None:
                return self.reject(self.samples_topic, wrong)
        verdict = self.stamps.accept(sec, nanosec)
        if isinstance(verdict, Rejection):
            return self.reject(self.samples_topic, verdict)
        t_ns = verdict
        if self._last_answer is not None and self._last_answer[0] == t_ns:
            # The plant published the step again (its answer was lost or late): the same
            # answer, and u_prev stays u_{k-1}'s successor, not a second pass through the law.
            self.answered += 1
            return [self._last_answer[1]]
        for old in [s for s in self._commands if s < t_ns]:
            del self._commands[old]
        y = self._selected(names, values)
        if self._pending is not None and self._pending[0] < t_ns:
            # The plant moved on without the answer (realtime): no joining wait any more.
            self._joining = False
        theta_c = self._commands.pop(t_ns, None)
        if theta_c is None:
            self._command_known |= self.command_source
            now = self.clock()
            if self._pending is None or self._pending[0] != t_ns:
                self._pending_since = now
            source = self.command_source or (
                now - self._command_at < self.settings.command_timeout
                and not any(stamp > t_ns for stamp in self._commands))
            joining = self._joining and not self._command_known and self.answered == 0 \
                and self._joins(t_ns, now)
            if not self.command_lost and (source or joining):
                self._pending = (t_ns, sec, nanosec, y)
                return []
            theta_c = 0.0
        self._pending = None
        return self._answer(t_ns, sec, nanosec, y, theta_c)

    def on_command(self, sec: int, nanosec: int, theta_c: float) -> list[Action]:
        """A well-formed pitch-rate command (rad/s, positive nose-up)."""
        verdict = self.stamps.check(sec, nanosec)
        if isinstance(verdict, Rejection):
            return self.reject(self.command_topic, verdict)
        actions: list[Action] = []
        self._command_known = True
        self._command_at = self.clock()
        if self.command_lost:
            self.command_lost = False
            actions.append(Log("info", "pitch-rate commands are back"))
        if len(self._commands) >= MAX_COMMANDS:
            self._commands.pop(min(self._commands))
        self._commands[verdict] = theta_c
        pending = self._pending
        if pending is not None and pending[0] == verdict:
            self._pending = None
            actions += self._answer(*pending, self._commands.pop(verdict))
        return actions

    def on_tick(self) -> list[Action]:
        """The command watchdog: answer a sample that waited ``command_timeout`` s."""
        if self._pending is None:
            return []
        waited = self.clock() - self._pending_since
        if self.command_source:
            self._command_known = True
            return []                 # late, its publisher alive: keep waiting
        if not self._command_known:   # none yet: one starting with the SAS may appear
            if self._joins(self._pending[0], self.clock()):
                return []
            pending, self._pending = self._pending, None
            return self._answer(*pending, 0.0)
        if waited < self.settings.command_timeout:
            return []
        pending, self._pending = self._pending, None
        self.command_lost = True
        self.command_losses += 1
        return [Log("warning", f"no pitch-rate command for t = {pending[0] * 1e-9:.6f} s after "
                               f"{waited:.3f} s and no command publisher left: theta_c = 0 "
                               "until commands arrive"),
                *self._answer(*pending, 0.0)]

    def _joins(self, t_ns: int, now: float) -> bool:
        """Whether the first sample, stamped ``t_ns``, still waits at ``now`` for a command
        publisher to appear: before its deadline, or until the graph is looked at after it."""
        deadline = self._join_deadline(t_ns)
        return now < deadline or self._graph_at < deadline

    def _join_deadline(self, t_ns: int) -> float:
        """Until when (``clock``'s time) the first sample, stamped ``t_ns``, waits for a
        command publisher to appear (see the module docstring)."""
        grace = self.settings.join_grace
        if t_ns == 0:
            return self._pending_since + grace
        return self.started + min(grace, DISCOVERY_ROUND_S)

    def _answer(self, t_ns: int, sec: int, nanosec: int, y: np.ndarray,
                theta_c: float) -> list[Action]:
        law, actions = self._law_at(t_ns)
        u = law.command(y, self.u_prev, theta_c)
        limits = None if isinstance(law, FrameLaw) else self._limits_of(law.surfaces)
        if limits is not None:
            result = apply_limits(u, self.u_prev, self.settings.dt, limits)
            if result.saturated:
                self.saturated += 1
                self.saturated_since_report += 1
            if self.settings.clip:
                u = result.applied
        self.u_prev = law.advance(self.u_prev, u) if isinstance(law, FrameLaw) else u
        self.answered += 1
        self._answered_ns = t_ns
        if self._announce is not None:
            target, velocity, blend_time = self._announce
            self._announce = None
            self.law_changes += 1
            actions.append(LawChange(sec, nanosec, target, velocity, blend_time))
        answer = Answer(sec, nanosec, law.surfaces, u.tolist())
        self._last_answer = (t_ns, answer)
        return [*actions, answer]

    def _limits_of(self, surfaces: tuple[str, ...]) -> ActuatorLimits | None:
        """The settings' actuator limits of ``surfaces`` (cached per surfaces and settings)."""
        names, source, limits = self._limits
        if names != surfaces or source is not self.settings.limits:
            source = self.settings.limits
            limits = None
            if source is not None:
                cols = indices(SURFACES, surfaces, "surface")
                limits = ActuatorLimits(position=source.position[cols], rate=source.rate[cols])
            self._limits = (surfaces, source, limits)
        return limits

    # -- health ----------------------------------------------------------------------------
    def status(self) -> tuple[str, str]:
        """(level, message) for the diagnostics (reads only)."""
        if self.rejections.since_report:
            return "warn", self.rejections.summary()
        if self.saturated_since_report and self.settings.warn_saturation:
            return "warn", f"surface saturation on {self.saturated_since_report} commands"
        if self.command_lost:
            return "warn", "no pitch-rate commands: theta_c = 0"
        return "ok", f"gains: {self.description}"

    def reported(self) -> None:
        """The node published a report: a new interval for the counts that say WARN once."""
        self.rejections.reported()
        self.saturated_since_report = 0

    def values(self) -> dict[str, object]:
        """Diagnostic key/values of the protocol."""
        return {"active_gain_set": self.description, "answered": self.answered,
                "blending": self.blending, "blends": self.blends,
                "law_changes": self.law_changes, "saturated_commands": self.saturated,
                "saturated_share": f"{self.saturated / max(self.answered, 1):.4g}",
                "limits_enabled": self.settings.clip, "hardware": self.settings.hardware,
                "command_lost": self.command_lost, "command_losses": self.command_losses,
                **self.rejections.values()}
