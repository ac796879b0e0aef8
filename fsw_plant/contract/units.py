"""The one place where the paper's units meet the SI units of the ROS topics (REP 103).

The model, the gains and the reports use the paper's units (ft, s, rad, g). On the topics:

- ``u0`` = u/U, dimensionless, unchanged;
- ``alpha``, ``theta`` (rad), ``q`` (rad/s), surfaces (rad): unchanged;
- ``n_z``: load factor at the pilot station, a dimensionless ratio to g (positive up), unchanged;
- ``Z_T`` (tip displacement over the semispan, positive tip-down, dimensionless) and
  ``Z_T_dot`` (1/s): unchanged;
- gust velocity: ft/s in the model, m/s on ``/fsw/gust`` (vertical component, positive up);
- airspeed: ft/s in parameters named ``*_ft_s``, m/s wherever a topic carries it.

Sim-time stamps are integer nanoseconds, sample k at ``k * dt_ns``.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

import numpy as np

#: Metres per foot (exact).
M_PER_FT = 0.3048

#: Scale from the paper's unit to SI, per signal name; names not listed have scale 1.
_TO_SI: dict[str, float] = {"gust": M_PER_FT, "airspeed": M_PER_FT}


@lru_cache(maxsize=64)
def _scales(names: tuple[str, ...]) -> np.ndarray | None:
    """Per-name scale to SI, or None when every scale is 1 (nothing to convert)."""
    scales = np.array([_TO_SI.get(n, 1.0) for n in names])
    return None if np.all(scales == 1.0) else scales


def to_si(names: Sequence[str], values: np.ndarray) -> np.ndarray:
    """Values in the paper's units -> SI topic units, element-wise by signal name."""
    scales = _scales(tuple(names))
    values = np.asarray(values, dtype=float)
    return values if scales is None else values * scales


def from_si(names: Sequence[str], values: Sequence[float]) -> np.ndarray:
    """SI topic values -> the paper's units, element-wise by signal name."""
    scales = _scales(tuple(names))
    values = np.asarray(values, dtype=float)
    return values if scales is None else values / scales


def to_si_values(names: Sequence[str], values: Sequence[float]) -> Sequence[float]:
    """``to_si`` for a sample about to be encoded (``fsw_plant.contract.wire``): ``values``
    themselves (an array as a list) when no name needs a scale, else the SI values as a list
    of floats; the numbers are ``to_si``'s."""
    scales = _scales(tuple(names))
    if scales is None:
        return values.tolist() if isinstance(values, np.ndarray) else values
    return (np.asarray(values, dtype=float) * scales).tolist()


def from_si_values(names: Sequence[str], values: Sequence[float]) -> Sequence[float]:
    """``from_si`` for a sample just decoded: ``values`` themselves when no name needs a
    scale (no array is made), else the paper's values as a tuple of floats; the numbers are
    ``from_si``'s."""
    scales = _scales(tuple(names))
    if scales is None:
        return values
    return tuple((np.asarray(values, dtype=float) / scales).tolist())


def gust_from_si(w_m_s: float) -> float:
    """Vertical gust velocity m/s (topic) -> ft/s (model), positive up."""
    return w_m_s / M_PER_FT


def gust_to_si(w_ft_s: float) -> float:
    """Vertical gust velocity ft/s (model) -> m/s (topic), positive up."""
    return w_ft_s * M_PER_FT


def airspeed_to_si(v_ft_s: float) -> float:
    """Airspeed ft/s (parameters, model) -> m/s (topic)."""
    return v_ft_s * M_PER_FT


def airspeed_from_si(v_m_s: float) -> float:
    """Airspeed m/s (topic) -> ft/s (parameters, model)."""
    return v_m_s / M_PER_FT


def stamp_ns(sec: int, nanosec: int) -> int:
    """A builtin_interfaces/Time as integer nanoseconds."""
    return sec * 1_000_000_000 + nanosec


def split_ns(t_ns: int) -> tuple[int, int]:
    """Integer nanoseconds -> (sec, nanosec) for a builtin_interfaces/Time."""
    return divmod(t_ns, 1_000_000_000)
