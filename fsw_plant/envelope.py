"""Departure bounds of the linear model (pure): beyond them the small-perturbation model means
nothing and the plant stops integrating rather than publish an unbounded or non-finite state.

States are in the paper's units: alpha rad, q rad/s, Z_T dimensionless (tip over semispan).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np


@dataclass(frozen=True)
class DepartureBounds:
    """|alpha| (rad), |q| (rad/s) and |Z_T| (-) beyond which the aircraft has departed."""

    alpha: float = math.radians(30.0)
    q: float = 5.0
    z_t: float = 0.5


#: The bounded states: name, ``DepartureBounds`` field, unit.
_BOUNDED = (("alpha", "alpha", "rad"), ("q", "q", "rad/s"), ("Z_T", "z_t", ""))


@lru_cache(maxsize=16)
def _bounded_in(states: tuple[str, ...]) -> tuple[tuple[int, str, str, str], ...]:
    """(index in ``states``, name, bound field, unit) of each bounded state ``states`` has."""
    return tuple((states.index(name), name, field, unit) for name, field, unit in _BOUNDED
                 if name in states)


def departure(states: Sequence[str], x: np.ndarray, bounds: DepartureBounds) -> str | None:
    """Why state ``x`` (named ``states``) is outside ``bounds``, or None inside them."""
    values = np.asarray(x, dtype=float).tolist()
    if not math.isfinite(sum(values)):  # a NaN or an infinity (or an overflowing sum)
        bad = [n for n, v in zip(states, values, strict=True) if not math.isfinite(v)]
        if bad:
            return f"non-finite state {', '.join(bad)}"
    for index, name, field, unit in _bounded_in(tuple(states)):
        limit = getattr(bounds, field)
        if abs(values[index]) > limit:
            return f"|{name}| = {abs(values[index]):.4g} {unit} exceeds {limit:.4g} {unit}".rstrip()
    return None
