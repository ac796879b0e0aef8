"""Departure bounds of the linear model (pure): beyond them the small-perturbation model means
nothing and the plant stops integrating rather than publish an unbounded or non-finite state.

States are in the paper's units: alpha rad, q rad/s, Z_T dimensionless (tip over semispan).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DepartureBounds:
    """|alpha| (rad), |q| (rad/s) and |Z_T| (-) beyond which the aircraft has departed."""

    alpha: float = math.radians(30.0)
    q: float = 5.0
    z_t: float = 0.5


def departure(states: Sequence[str], x: np.ndarray, bounds: DepartureBounds) -> str | None:
    """Why state ``x`` (named ``states``) is outside ``bounds``, or None inside them."""
    values = np.asarray(x, dtype=float).tolist()
    if not all(map(math.isfinite, values)):
        bad = [n for n, v in zip(states, values, strict=True) if not math.isfinite(v)]
        return f"non-finite state {', '.join(bad)}"
    for name, limit, unit in (("alpha", bounds.alpha, "rad"), ("q", bounds.q, "rad/s"),
                              ("Z_T", bounds.z_t, "")):
        if name in states:
            value = values[list(states).index(name)]
            if abs(value) > limit:
                return f"|{name}| = {abs(value):.4g} {unit} exceeds {limit:.4g} {unit}".rstrip()
    return None
