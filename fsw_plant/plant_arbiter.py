"""Lockstep's one answer per step on each input topic, and two sources on one topic (no ROS).

The plant remembers what the last step flew on, by topic. The same answer again, to a step
that was published again, is dropped quietly. A different answer to the step just flown is
refused as ``past`` (a stray sample); when the next step (the next frame for surfaces, on a
hardware plant) gets a different second answer too, a second source answers on that topic
(two SAS nodes, two gust nodes): the plant logs an ERROR naming the publishers (the most the
graph has shown while the hold lasts), reports, and holds the current step. While it holds,
it collects the distinct answers to that step; every ``lockstep_timeout`` s it flies the step
if the answers since the last publish agree (one source left), else it publishes the step
again.
"""

from __future__ import annotations

from fsw_plant.contract.actions import Action, Log, Report
from fsw_plant.contract.checks import Rejection, lockstep_stamp
from fsw_plant.plant_core import PlantCore


class SourceArbiter:
    """The answers flown and held per input topic (``topics``: surfaces, gust); see the
    module docstring. ``publishers`` (topic -> node names) come from the graph's events."""

    def __init__(self, core: PlantCore, topics: tuple[str, str]) -> None:
        self.core, self.topics = core, topics
        self.publishers: dict[str, tuple[str, ...]] = {}
        self.ambiguous = ""
        self._held: tuple[str, int, tuple[str, ...]] = ("", 0, ())
        self._flown: dict[str, tuple[int, object]] = {}
        self._answers: dict[str, set] = {topic: set() for topic in topics}
        self._conflict: dict[str, int] = {}

    def second_answer(self, topic: str, t_ns: int, answer: object) -> list[Action] | None:
        """None, or what to do with an answer on ``topic`` for the step just flown (see the
        module docstring)."""
        flown = self._flown.get(topic)
        if flown is None or flown[0] != t_ns:
            return None
        if flown[1] == answer or self.ambiguous:
            return []
        core = self.core
        step = t_ns // core.dt_ns
        between = core.frame_steps if topic == self.topics[0] else 1
        repeated = self._conflict.get(topic) == step - between
        self._conflict[topic] = step
        if not repeated:
            problem = lockstep_stamp(t_ns, core.t_ns)
            return core.reject(topic, Rejection("past", f"{problem.reason if problem else ''}; "
                                                "it differs from the answer flown (a second "
                                                "source?)"))
        self._held = (topic, core.k, ())
        self._name_publishers()
        self._answers = {name: set() for name in self.topics}
        return [Log("error", self.ambiguous), Report()]

    def on_publishers(self, publishers: dict[str, tuple[str, ...]]) -> None:
        """The graph's publishers per topic changed (the message of a hold names the most seen
        while it lasts: a second source is often discovered just after its first answers)."""
        self.publishers = publishers
        if self.ambiguous:
            self._name_publishers()

    def _name_publishers(self) -> None:
        topic, k, named = self._held
        names = self.publishers.get(topic, ())
        if len(names) < len(named) or (named and names == named):
            return
        self._held = (topic, k, names)
        self.ambiguous = (f"two sources answer on {topic}: step {k - 1} got two different "
                          f"answers; publishers {', '.join(names) or 'unknown'}; lockstep holds "
                          f"step {k} until one source is left")

    def hold(self, topic: str, answer: object) -> bool:
        """While two sources answer: keep ``answer`` to the current step and say so (True)."""
        if not self.ambiguous:
            return False
        self._answers[topic].add(answer)
        return True

    def flew(self, t_ns: int, surfaces: object | None, gust: object | None) -> None:
        """The step stamped ``t_ns`` flew on these answers (``gust`` None: no gust sample;
        ``surfaces`` None: a hardware step between frames, the frame's answer stays the one
        flown)."""
        surfaces_topic, gust_topic = self.topics
        kept = self._flown.get(surfaces_topic) if surfaces is None else (t_ns, surfaces)
        self._flown = {} if kept is None else {surfaces_topic: kept}
        if gust is not None:
            self._flown[gust_topic] = (t_ns, gust)

    def settle(self) -> tuple[object, object | None] | None:
        """At the end of a hold period: the (surfaces, gust or None) answers if one source is
        left on each topic (the hold ends), else None; the collected answers start afresh."""
        surfaces_topic, gust_topic = self.topics
        surfaces, gusts = self._answers[surfaces_topic], self._answers[gust_topic]
        self._answers = {name: set() for name in self.topics}
        if len(surfaces) != 1 or len(gusts) > 1:
            return None
        self.ambiguous = ""
        return next(iter(surfaces)), (next(iter(gusts)) if gusts else None)
