"""Surface position and rate limits, enforced on the commands the plant receives.

Defaults are typical of a fighter's all-moving canard and trailing-edge flaperon
(the paper gives none): canard +-25 deg at 60 deg/s, flaperon +-20 deg at 60 deg/s.
Angles are rad and rates rad/s, in the model's surface order (flaperon, canard).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np


@dataclass(frozen=True)
class ActuatorLimits:
    """Symmetric position limits (rad) and rate limits (rad/s) per surface."""

    position: np.ndarray
    rate: np.ndarray

    @cached_property
    def as_floats(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """(position, rate) as tuples of floats, for the per-step check of ``apply_limits``."""
        return tuple(self.position.tolist()), tuple(self.rate.tolist())

    def __post_init__(self) -> None:
        for name in ("position", "rate"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.ndim != 1 or np.any(~np.isfinite(value)) or np.any(value <= 0.0):
                raise ValueError(f"actuator {name} limits must be positive and finite, "
                                 f"got {value!r}")
            object.__setattr__(self, name, value)
        if self.position.shape != self.rate.shape:
            raise ValueError("position and rate limits need one entry per surface each")


DEFAULT_LIMITS = ActuatorLimits(
    position=np.radians([20.0, 25.0]),
    rate=np.radians([60.0, 60.0]),
)


@dataclass(frozen=True)
class LimitedCommand:
    """The applied surfaces and which limit was active on each surface."""

    applied: np.ndarray
    position_limited: np.ndarray
    rate_limited: np.ndarray
    #: Whether any limit was active on any surface.
    saturated: bool


def apply_limits(command: np.ndarray, previous: np.ndarray, dt: float,
                 limits: ActuatorLimits = DEFAULT_LIMITS) -> LimitedCommand:
    """Clip ``command`` (rad) to the rate limit from ``previous`` over ``dt`` s, then to the
    position limit. A command within both limits passes unchanged (bit for bit)."""
    if not math.isfinite(dt) or dt <= 0.0:
        raise ValueError(f"dt must be positive and finite (s), got {dt!r}")
    command = np.asarray(command, dtype=float)
    previous = np.asarray(previous, dtype=float)
    positions, rates = limits.as_floats
    if all(p - r * dt <= c <= p + r * dt and abs(c) <= m for c, p, r, m in zip(
            command.tolist(), previous.tolist(), rates, positions, strict=True)):
        none = np.zeros(command.shape, dtype=bool)
        return LimitedCommand(command, none, none, saturated=False)
    step = limits.rate * dt
    low, high = previous - step, previous + step
    rate_limited = (command < low) | (command > high)
    rated = np.where(rate_limited, np.clip(command, low, high), command)
    position_limited = np.abs(rated) > limits.position
    applied = np.where(position_limited, np.clip(rated, -limits.position, limits.position),
                       rated)
    return LimitedCommand(applied, position_limited, rate_limited,
                          saturated=bool(rate_limited.any() or position_limited.any()))


def limit_values_problem(name: str, value: object, surfaces: int = 2) -> str:
    """Why ``value`` is not a list of ``surfaces`` finite limits > 0 (parameter ``name``;
    rad or rad/s), or '' if it is."""
    try:
        values = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        values = np.array([math.nan])
    if values.shape != (surfaces,) or not np.all(np.isfinite(values)) or np.any(values <= 0.0):
        return (f"{name} needs {surfaces} finite values > 0 (flaperon, canard), "
                f"got {value!r}")
    return ""
