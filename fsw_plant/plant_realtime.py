"""The plant's realtime stepper (``mode = realtime``; no ROS).

After the same start as lockstep, every tick of the node's ``dt`` wall timer advances with the
surfaces and gust last received for the current step. A tick without the current step's
surfaces is a missed sample (the held surfaces fly again); ``watchdog_steps`` missed in a row
engage the failsafe; surfaces for another step are late (counted, not flown). The gust is the
last one received, whatever its stamp (none yet: 0); a first gust stamped before the current
step only says that a gust source joined. The measurement-to-surface latency of every answer
is kept in a histogram (``PlantCore.answered``). With a hardware plant surfaces are due only at
the frame instants: a tick between two frames flies the step with its gust and counts nothing
missed.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from fsw_plant.contract.actions import Action
from fsw_plant.contract.checks import Rejection
from fsw_plant.plant_core import GustWatch, PlantCore


class RealtimeStepper:
    """Flies one step per tick; see the module docstring."""

    def __init__(self, core: PlantCore, gust: GustWatch, topics: tuple[str, str]) -> None:
        self.core, self.gust = core, gust
        self.surfaces_topic, self.gust_topic = topics
        self._surfaces: np.ndarray | None = None
        self._gust: float | None = None
        self._missed_in_row = 0

    def on_surfaces(self, t_ns: int | Rejection, names: Sequence[str],
                    values: Sequence[float]) -> list[Action]:
        core = self.core
        if core.finished:
            return []
        if isinstance(t_ns, Rejection):
            return core.reject(self.surfaces_topic, t_ns)
        if t_ns != core.t_ns:
            core.late += 1
            return []
        self._surfaces = core.surface_vector(names, values)
        return []

    def on_gust(self, t_ns: int | Rejection, gust_ft_s: float) -> list[Action]:
        core = self.core
        if core.finished:
            return []
        if isinstance(t_ns, Rejection):
            return core.reject(self.gust_topic, t_ns)
        joined = self.gust.joined(t_ns, core.t_ns, core.k)
        if joined is not None:
            return joined
        actions = self.gust.heard(core.k)
        self._gust = gust_ft_s
        return actions

    def on_tick(self) -> list[Action]:
        """A realtime step (after the start)."""
        core = self.core
        actions = core.status_line(core.clock())
        gust = self._gust if self._gust is not None else 0.0
        if not core.frame_now():
            self._surfaces = None
            return actions + core.advance(None, gust)
        if self._surfaces is None:
            core.missed += 1
            self._missed_in_row += 1
            if self._missed_in_row >= core.settings.watchdog_steps:
                actions += core.enter_failsafe(
                    f"SAS silent: {self._missed_in_row} ticks without surfaces")
            surfaces = core.held()
        else:
            if core.failsafe_active:
                actions += core.recover()
            self._missed_in_row = 0
            surfaces = self._surfaces
        self._surfaces = None
        return actions + core.advance(surfaces, gust)
