"""The plant's start gate (both modes; no ROS).

Step 0 goes out as soon as the graph is known to be complete (``fsw_plant.contract.discovery``):

- no peer is missing (``PlantGraph.missing``, from the node's graph events): the SAS's
  ``/fsw/measurements`` subscriber and ``/fsw/surfaces`` publisher matched, the gust node's
  ``/fsw/gust`` publisher with ``expect_gust``, ``min_state_subscribers`` observers, and every
  endpoint discovered on the loop's topics matched with the plant's (an incompatible QoS never
  matches);
- the plant has been up for ``DISCOVERY_ROUND_S``: every participant that was running when it
  started (an observer started before the graph, the peers of a plant started last) has
  announced itself to it since, so its endpoints are among the discovered ones;
- the graph has not changed for ``GRAPH_QUIET_S``: the endpoints of a participant discovered a
  moment ago have arrived too.

Then ``start_delay`` s more (0 by default: an extra wait a user may ask for), and one INFO line
(mode, velocity, dt, peers); in realtime the node is asked to start its ``dt`` ticker. An
observer that starts after step 0 has gone out misses the samples before it matched (the
topics are volatile): count it in ``min_state_subscribers`` and the plant waits for it.

While peers are missing the plant waits quietly: INFO when the missing set changes and every
``STATUS_PERIOD_S`` of wall time, with the time waited so far. A peer that goes away before
step 0 makes it wait again. Until the node's first graph event the plant knows nothing of its
peers and waits without a word.
"""

from __future__ import annotations

from fsw_plant.contract.actions import Action, Log, StartTicker
from fsw_plant.contract.discovery import DISCOVERY_ROUND_S, GRAPH_QUIET_S
from fsw_plant.plant_core import STATUS_PERIOD_S, PlantCore, PlantGraph


class StartGate:
    """Decides when step 0 goes out; see the module docstring."""

    def __init__(self, core: PlantCore) -> None:
        self.core = core
        self.graph: PlantGraph | None = None
        self._changed_at = core.created
        self._waiting_for: tuple[str, ...] = ()
        self._said_at = core.created
        self._complete_since: float | None = None

    @property
    def waiting_for(self) -> str:
        """What step 0 still waits for ('' once started or ready)."""
        return " and ".join(self._waiting_for)

    def on_graph(self, graph: PlantGraph) -> None:
        """What the node sees of the graph (remembered with the time it last changed)."""
        if graph != self.graph:
            self._changed_at = self.core.clock()
        self.graph = graph

    def complete(self, now: float) -> bool:
        """Whether the graph is known to be complete at ``now`` (see the module docstring)."""
        core = self.core
        return (self.graph is not None and not self.graph.missing
                and now - core.created >= DISCOVERY_ROUND_S
                and now - self._changed_at >= GRAPH_QUIET_S)

    def on_tick(self) -> list[Action]:
        """A watchdog tick before the start."""
        if self.graph is None:
            return []
        core = self.core
        now = core.clock()
        missing = self.graph.missing
        actions: list[Action] = []
        if missing and (missing != self._waiting_for or now - self._said_at >= STATUS_PERIOD_S):
            self._said_at = now
            actions.append(Log("info", f"step 0 waits for {' and '.join(missing)} "
                                       f"({now - core.created:.1f} s so far)"))
        self._waiting_for = missing
        if not self.complete(now):
            self._complete_since = None
            return actions
        if self._complete_since is None:
            self._complete_since = now
        if now - self._complete_since < core.settings.start_delay:
            return actions
        core.start(now)
        plant, mode = core.plant, core.settings.mode
        actions.append(Log("info", f"{mode} loop started after {now - core.created:.1f} s: "
                                   f"{plant.velocity_ft_s:g} ft/s, "
                                   f"{'flexible' if plant.flexible else 'rigid'}, dt "
                                   f"{plant.dt:g} s; peers: {self.graph.peers or 'none'}"))
        if mode == "realtime":
            actions.append(StartTicker(plant.dt))
        return [*actions, core.publish()]
