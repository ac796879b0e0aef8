"""A law change as key/values (pure): what the SAS publishes on ``/fsw/gain_changes`` and what a
replay reads back.

Each change is one ``DiagnosticStatus`` (in a ``DiagnosticArray`` stamped with the sim time of
the first sample flown under it) whose message is the law's description and whose values are
``velocity_ft_s`` (ft/s, the velocity of the gains; ``nan`` if not given), ``blend_time`` (s of
sample time; 0: in force from that sample), ``surfaces`` and ``measurements`` (JSON lists of
names) and ``G_y``, ``G_thetac``, ``feedthrough`` (JSON lists, row-major, the paper's units and
sign as in ``fsw_sas.control_law``). Floats are written with ``repr``, which reads back to the
same double, so a replay flies the very gains the SAS flew.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from fsw_sas.control_law import ControlLaw, LawError

KEYS = ("velocity_ft_s", "blend_time", "surfaces", "measurements", "G_y", "G_thetac",
        "feedthrough")


@dataclass(frozen=True)
class RecordedChange:
    """A law change read back: from sample stamp ``t_ns`` (ns of sim time) ``law`` for
    ``velocity_ft_s`` ft/s, blended in over ``blend_time`` s (0: switched)."""

    t_ns: int
    law: ControlLaw
    velocity_ft_s: float
    blend_time: float


def _floats(values: np.ndarray) -> str:
    return json.dumps([float(v) for v in np.ravel(values)])


def law_values(law: ControlLaw, velocity_ft_s: float, blend_time: float) -> dict[str, str]:
    """The key/values of one change (see the module docstring)."""
    return {"velocity_ft_s": repr(float(velocity_ft_s)), "blend_time": repr(float(blend_time)),
            "surfaces": json.dumps(list(law.surfaces)),
            "measurements": json.dumps(list(law.measurements)),
            "G_y": _floats(law.G_y), "G_thetac": _floats(law.G_thetac),
            "feedthrough": _floats(law.feedthrough)}


def read_change(t_ns: int, description: str, values: Mapping[str, str]) -> RecordedChange:
    """The change of one status (its message ``description`` and key/values); ValueError naming
    the key when one is missing or does not make a law."""
    missing = [k for k in KEYS if k not in values]
    if missing:
        raise ValueError(f"gain change at t = {t_ns * 1e-9:.6f} s lacks {', '.join(missing)}")
    try:
        law = ControlLaw(tuple(json.loads(values["surfaces"])),
                         tuple(json.loads(values["measurements"])),
                         json.loads(values["G_y"]), json.loads(values["G_thetac"]),
                         json.loads(values["feedthrough"]), description)
        velocity, blend = float(values["velocity_ft_s"]), float(values["blend_time"])
    except (json.JSONDecodeError, LawError, TypeError) as err:
        raise ValueError(f"gain change at t = {t_ns * 1e-9:.6f} s: {err}") from None
    if not (math.isfinite(blend) and blend >= 0.0):
        raise ValueError(f"gain change at t = {t_ns * 1e-9:.6f} s: blend_time {blend!r}")
    return RecordedChange(t_ns, law, velocity, blend)
