"""A flight's airspeed against sim time: piecewise linear between breakpoints (pure).

``VelocityProfile((t0, v0), (t1, v1), ...)``: times in s of sim time (strictly increasing,
the first >= 0), airspeeds in ft/s (the paper's unit); before the first breakpoint the
airspeed is v0, after the last it is the last. ``from_flat([t0, v0, t1, v1, ...])`` reads the
plant's ``velocity_profile`` parameter; ``ramp(v_start, v_end, acceleration)`` is the
accelerating flight of a scenario.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass


@dataclass(frozen=True)
class VelocityProfile:
    """Breakpoint times ``t`` (s, increasing) and airspeeds ``v`` (ft/s, > 0)."""

    t: tuple[float, ...]
    v: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.t) != len(self.v) or not self.t:
            raise ValueError("a velocity profile needs one or more (time, velocity) pairs")
        if not all(math.isfinite(x) for x in (*self.t, *self.v)):
            raise ValueError("velocity profile values must be finite")
        if self.t[0] < 0.0 or any(b <= a for a, b in zip(self.t, self.t[1:], strict=False)):
            raise ValueError("velocity profile times must start at >= 0 s and increase")
        if min(self.v) <= 0.0:
            raise ValueError("velocity profile airspeeds must be > 0 ft/s")

    @classmethod
    def from_flat(cls, values: Sequence[float]) -> VelocityProfile:
        """The profile of ``[t0, v0, t1, v1, ...]`` (s, ft/s)."""
        if len(values) % 2:
            raise ValueError("velocity_profile needs pairs: [t0, v0, t1, v1, ...] (s, ft/s)")
        return cls(tuple(float(x) for x in values[0::2]), tuple(float(x) for x in values[1::2]))

    @classmethod
    def ramp(cls, v_start: float, v_end: float, acceleration: float,
             start: float = 0.0) -> VelocityProfile:
        """``v_start`` until ``start`` s, then ``acceleration`` ft/s^2 (> 0) to ``v_end``."""
        if not acceleration > 0.0:
            raise ValueError(f"acceleration must be > 0 ft/s^2, got {acceleration}")
        return cls((start, start + abs(v_end - v_start) / acceleration), (v_start, v_end))

    def flat(self) -> list[float]:
        """``[t0, v0, t1, v1, ...]``: the plant's ``velocity_profile`` parameter."""
        return [x for pair in zip(self.t, self.v, strict=True) for x in pair]

    @property
    def duration(self) -> float:
        """Time of the last breakpoint, s."""
        return self.t[-1]

    @property
    def bounds(self) -> tuple[float, float]:
        """Lowest and highest airspeed of the flight, ft/s."""
        return min(self.v), max(self.v)

    def velocity(self, t: float) -> float:
        """Airspeed at sim time ``t`` s, ft/s (pure Python: called at every step)."""
        i = bisect.bisect_right(self.t, t)
        if i == 0:
            return self.v[0]
        if i == len(self.t):
            return self.v[-1]
        t0, t1, v0, v1 = self.t[i - 1], self.t[i], self.v[i - 1], self.v[i]
        return v0 + (v1 - v0) * (t - t0) / (t1 - t0)
