"""The plant's lockstep stepper (``mode = lockstep``, the default; no ROS).

The plant publishes sample k and advances to k + 1 only when the surfaces stamped t_k have
arrived and, if a gust publisher exists, the gust stamped t_k; samples with other stamps are
refused (``past`` / ``future``); a second answer to a step goes to the ``SourceArbiter``.

- No surfaces within ``lockstep_timeout`` s of wall time: lockstep timeout (ERROR), the
  failsafe surfaces are held and sample k is published again every ``lockstep_timeout`` s until
  a SAS answers (the time reported is the time since sample k was first published). The
  timeout is declared by the second watchdog tick that finds the deadline passed, never the
  first: a process that stood still for longer than the timeout (a loaded machine) runs its
  overdue timer before the answers that arrived meanwhile (rclpy's executors serve ready
  timers first), and those answers are served before the next tick. A timeout therefore comes
  up to one watchdog period late, and an answer that did arrive in time is never timed out.
- While no answer to step 0 has come, step 0 is published again every ``START_REPUBLISH_S``
  (a peer that matched just after it went out gets it); after ``lockstep_timeout`` +
  ``STATUS_PERIOD_S`` without an answer it is a lockstep timeout like any other.
- A reader of the samples that matches while a step has stalled (``STALLED_S`` without its
  answers: a SAS or gust node restarted) gets that step again at once.
- Step 0 waits up to ``join_grace`` s for a gust publisher to appear (a gust node started with
  the plant flies from step 0).
- Surfaces in but no gust after ``gust_timeout`` s: while a gust publisher is still there the
  gust is late, not lost, and the plant keeps waiting (republishing sample k every
  ``lockstep_timeout`` s, which also serves a gust node that joined late); once the graph says
  no gust publisher is left (a killed node's endpoints vanish when its DDS participant's lease
  expires), the step is flown with no gust and the plant stops waiting for gusts until one
  arrives again (WARN). A gust node that joins (or comes back) after the start is waited for
  from the step after its first answer.

A late sample therefore never changes the flight; only a dead peer does.

With a hardware plant (``PlantCore.frame_now``) surfaces are due only at the frame instants;
every other step waits for its gust alone and, with no gust publisher, is flown at once (one
event then advances to the next frame, publishing every step). Surfaces stamped for a step
that is not a frame instant are refused (``past`` before the next frame, ``future`` for it:
its measurements are not out yet).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from fsw_plant.contract.actions import Action, Log, Report
from fsw_plant.contract.checks import Rejection, format_ns, lockstep_stamp
from fsw_plant.plant_arbiter import SourceArbiter
from fsw_plant.plant_core import STATUS_PERIOD_S, GustWatch, PlantCore

#: While no answer to step 0 has come, step 0 is published again this often, s (wall).
START_REPUBLISH_S = 0.25
#: A step still unanswered after this long (wall, s) has stalled (a peer is gone): a reader
#: that matches then gets it again at once, not at the next republish.
STALLED_S = 0.1


class LockstepStepper:
    """Pairs each step's surfaces and gust and advances; see the module docstring."""

    def __init__(self, core: PlantCore, gust: GustWatch, arbiter: SourceArbiter) -> None:
        self.core, self.gust, self.arbiter = core, gust, arbiter
        self.surfaces_topic, self.gust_topic = arbiter.topics
        self._surfaces: np.ndarray | None = None
        self._gust: float | None = None
        self._surface_answer: object = ()
        self._gust_answer: float | None = None
        self._start_said = core.created
        #: The step (k, when it was published) a tick first found past its deadline.
        self._overdue: tuple[int, float] | None = None

    def on_surfaces(self, t_ns: int | Rejection, names: Sequence[str],
                    values: Sequence[float]) -> list[Action]:
        core = self.core
        if core.finished or not core.started:
            return []
        if isinstance(t_ns, Rejection):
            return core.reject(self.surfaces_topic, t_ns)
        answer = (tuple(names), tuple(values))
        second = self.arbiter.second_answer(self.surfaces_topic, t_ns, answer)
        if second is not None:
            return second
        problem = lockstep_stamp(t_ns, core.t_ns) if core.frame_now() else _off_frame(
            t_ns, core.next_frame_ns)
        if problem is not None:
            return core.reject(self.surfaces_topic, problem)
        if self.arbiter.hold(self.surfaces_topic, answer):
            return []
        actions = core.recover() if core.failsafe_active else []
        self._surfaces = core.surface_vector(names, values)
        self._surface_answer = answer
        return actions + self._try_advance()

    def on_gust(self, t_ns: int | Rejection, gust_ft_s: float) -> list[Action]:
        core = self.core
        if core.finished:
            return []
        if not isinstance(t_ns, Rejection):
            joined = self.gust.joined(t_ns, core.t_ns, core.k)
            if joined is not None:
                return joined
            if core.started:
                second = self.arbiter.second_answer(self.gust_topic, t_ns, gust_ft_s)
                if second is not None:
                    return second
                problem = lockstep_stamp(t_ns, core.t_ns)
                t_ns = t_ns if problem is None else problem
        if isinstance(t_ns, Rejection):
            return core.reject(self.gust_topic, t_ns)
        if core.started:
            if self.arbiter.hold(self.gust_topic, gust_ft_s):
                return []
            self._gust_answer = gust_ft_s
        actions = self.gust.heard(core.k)
        if core.started:
            self._gust = gust_ft_s
            actions += self._try_advance()
        return actions

    def on_tick(self) -> list[Action]:
        """The watchdog tick (after the start)."""
        core, settings = self.core, self.core.settings
        now = core.clock()
        actions = core.status_line(now)
        waited = now - core.step_since
        if self.arbiter.ambiguous:
            return actions + self._settle(now)
        if self._surfaces is not None or not core.frame_now():
            if waited < settings.gust_timeout:
                return actions
            if not self.gust.source:
                return [*actions, *self._try_advance()]
            if now - core.last_publish < settings.lockstep_timeout:
                return actions
            # The gust is late, its publisher alive: ask again (a late joiner gets the state).
            return [*actions, Log("info", f"gust for t = {core.t_ns * 1e-9:.6f} s late by "
                                          f"{waited:.3f} s (its publisher is alive): step "
                                          f"{core.k} published again"), core.publish(again=True)]
        if core.k == 0 and not core.recoveries and not core.failsafe_active:
            # Starting: a SAS or gust node that matched after step 0 went out gets it again.
            if now - core.last_publish < START_REPUBLISH_S:
                return actions
            if now - self._start_said >= STATUS_PERIOD_S:
                self._start_said = now
                actions.append(Log("info", f"no answer to step 0 yet after {waited:.1f} s: "
                                           f"publishing it again every {START_REPUBLISH_S:g} s"))
            if waited < settings.lockstep_timeout + STATUS_PERIOD_S:
                return [*actions, core.publish(again=True)]
        if now - core.last_publish < settings.lockstep_timeout:
            return actions
        if self._overdue != (core.k, core.last_publish):
            self._overdue = (core.k, core.last_publish)   # what has arrived is served first
            return actions
        core.timeouts += 1
        core.timeout_reason = (f"lockstep timeout: no surfaces for t = "
                               f"{core.t_ns * 1e-9:.6f} s (step {core.k}) after {waited:.3f} s")
        return [*actions, Log("error", core.timeout_reason),
                *core.enter_failsafe(core.timeout_reason), Report(), core.publish(again=True)]

    def on_reader(self) -> list[Action]:
        """A new reader of the samples matched (see the module docstring)."""
        core = self.core
        if not core.started or core.finished or core.clock() - core.step_since < STALLED_S:
            return []
        return [Log("info", f"a reader joined while step {core.k} waits for its answers: "
                            "published again"), core.publish(again=True)]

    def _settle(self, now: float) -> list[Action]:
        """While two sources answer: every ``lockstep_timeout`` s, fly the step if one source
        is left, else publish the step again."""
        core = self.core
        if now - core.last_publish < core.settings.lockstep_timeout:
            return []
        agreed = self.arbiter.settle()
        if agreed is None:
            return [core.publish(again=True)]
        self._surface_answer, gust = agreed
        names, values = self._surface_answer
        self._surfaces = core.surface_vector(names, values)
        if gust is not None:
            self._gust = self._gust_answer = gust
        return [Log("info", f"one source answers again: lockstep goes on from step {core.k}"),
                *self._try_advance()]

    def _try_advance(self) -> list[Action]:
        core, gust = self.core, self.gust
        actions: list[Action] = []
        while not core.finished:
            if self._surfaces is None and core.frame_now():
                break
            if self._gust is None:
                if not gust.lost and gust.source:
                    gust.known = True
                    break
                if core.k == 0 and core.clock() - core.step_since < core.settings.join_grace:
                    break            # a gust node starting with the plant may appear yet
                if gust.known and not gust.lost:
                    gust.lost = True
                    gust.losses += 1
                    actions.append(Log("warning", f"no gust for t = {core.t_ns * 1e-9:.6f} s "
                                                  "and no gust publisher left: flying on "
                                                  "with no gust until one arrives"))
                self._gust = 0.0
            surfaces, gust_ft_s = self._surfaces, self._gust
            flown = None if surfaces is None else self._surface_answer
            self.arbiter.flew(core.t_ns, flown, self._gust_answer)
            self._surfaces = self._gust = self._gust_answer = None
            actions += core.advance(surfaces, gust_ft_s)
        return actions


def _off_frame(t_ns: int, frame_ns: int) -> Rejection:
    """Surfaces stamped ``t_ns`` at a step that is not a frame instant (the next: ``frame_ns``)."""
    if t_ns < frame_ns:
        return Rejection("past", f"stamp {format_ns(t_ns)} s is before the next frame instant "
                                 f"{format_ns(frame_ns)} s (surfaces are taken at the frames "
                                 "only)")
    return Rejection("future", f"stamp {format_ns(t_ns)} s is not before the next frame "
                               f"instant {format_ns(frame_ns)} s, whose measurements are not "
                               "published yet")
