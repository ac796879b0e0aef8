"""What the protocol objects ask their nodes to do: one typed family of actions (no ROS).

Every protocol (the plant's ``fsw_plant.plant_protocol``, the SAS's ``fsw_sas.sas_protocol``,
the gust node's ``fsw_gust.gust_protocol``) takes events and returns a list of ``Action``. The
shared ones and the plant's are here; the SAS's surfaces and law changes and the gust node's
samples are ``Action`` subclasses beside their protocols. A node carries each action out in one
``match`` and ends it with ``case _: unknown_action(action)``: an action no node knows is a
programming error, raised, never dropped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, NoReturn

#: Log levels, lowest first.
LEVELS = ("debug", "info", "warning", "error")


@dataclass(frozen=True, slots=True)
class Action:
    """Base of every action."""


@dataclass(frozen=True, slots=True)
class Log(Action):
    """Log ``text`` at ``level`` (one of ``LEVELS``). A node throttles its WARNING lines (a
    flood of bad samples logs one a second; the diagnostics count every one)."""

    level: str
    text: str


@dataclass(frozen=True, slots=True)
class Report(Action):
    """Publish the diagnostics now (then the node calls the protocol's ``reported()``)."""


@dataclass(frozen=True, slots=True)
class Publish(Action):
    """Plant: publish sample ``k``: the clock, ``state`` (the plant's state names' values) and
    ``measurements`` (None: none at this step, a hardware flight's computer reads only at its
    frames) in the paper's units, the airspeed ``velocity_ft_s``. The sample travels with
    the action: one event may advance several steps (a hardware flight with no gust source
    between two frames). Equality compares ``k`` only."""

    k: int
    state: Any = field(default=None, compare=False, repr=False)
    measurements: Any = field(default=None, compare=False, repr=False)
    velocity_ft_s: float = field(default=math.nan, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class StartTicker(Action):
    """Plant: start the realtime step timer with this period (s, wall)."""

    period_s: float


@dataclass(frozen=True, slots=True)
class StopTimers(Action):
    """Plant: stop the step and watchdog timers (the loop has ended)."""


@dataclass(frozen=True, slots=True)
class Finished(Action):
    """Plant: the loop has ended; ``reason`` is 'duration' or the departure."""

    reason: str


def log(logger, action: Log) -> None:
    """Write ``action`` to a node's logger (an rclpy ``RcutilsLogger``): one call site per
    level, as rclpy ties a severity to its call site; WARNING lines at most one a second per
    node."""
    if action.level == "error":
        logger.error(action.text)
    elif action.level == "warning":
        logger.warning(action.text, throttle_duration_sec=1.0)
    elif action.level == "info":
        logger.info(action.text)
    elif action.level == "debug":
        logger.debug(action.text)
    else:
        raise ValueError(f"unknown log level {action.level!r} (one of {', '.join(LEVELS)})")


class UnknownActionError(TypeError):
    """A node was given an action it does not carry out."""


def unknown_action(action: object) -> NoReturn:
    """The ``case _`` of every node's dispatch: raise for an action it does not know."""
    raise UnknownActionError(f"no handler for the action {action!r}")
