"""A law change as key/values (pure): what the SAS publishes on ``/fsw/gain_changes`` and what a
replay reads back.

Each change is one ``DiagnosticStatus`` (in a ``DiagnosticArray`` stamped with the sim time of
the first sample flown under it) whose message is the law's description and whose values are
``velocity_ft_s`` (ft/s, the velocity of the gains; ``nan`` if not given), ``blend_time`` (s of
sample time; 0: in force from that sample), ``surfaces`` and ``measurements`` (JSON lists of
names) and ``G_y``, ``G_thetac``, ``feedthrough`` (JSON lists, row-major, the paper's units and
sign as in ``fsw_sas.control_law``). A flight computer's frame law (a hardware profile,
``fsw_sas.frame_law``) has ``K_y``, ``K_c``, ``K_s``, ``A_s``, ``B_s`` (JSON lists, row-major)
and ``states`` (the names of its own state) in place of ``G_y``, ``G_thetac`` and
``feedthrough``. Floats are written with ``repr``, which reads back to the same double, so a
replay flies the very gains the SAS flew.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from fsw_sas.control_law import ControlLaw, LawError
from fsw_sas.frame_law import FrameLaw

KEYS = ("velocity_ft_s", "blend_time", "surfaces", "measurements", "G_y", "G_thetac",
        "feedthrough")
#: The keys of a frame law's change.
FRAME_KEYS = ("velocity_ft_s", "blend_time", "surfaces", "measurements", "K_y", "K_c",
              "states", "K_s", "A_s", "B_s")


@dataclass(frozen=True)
class RecordedChange:
    """A law change read back: from sample stamp ``t_ns`` (ns of sim time) ``law`` for
    ``velocity_ft_s`` ft/s, blended in over ``blend_time`` s (0: switched)."""

    t_ns: int
    law: ControlLaw | FrameLaw
    velocity_ft_s: float
    blend_time: float


def _floats(values: np.ndarray) -> str:
    return json.dumps([float(v) for v in np.ravel(values)])


def law_values(law: ControlLaw | FrameLaw, velocity_ft_s: float, blend_time: float
               ) -> dict[str, str]:
    """The key/values of one change (see the module docstring)."""
    values = {"velocity_ft_s": repr(float(velocity_ft_s)), "blend_time": repr(float(blend_time)),
              "surfaces": json.dumps(list(law.surfaces)),
              "measurements": json.dumps(list(law.measurements))}
    if isinstance(law, FrameLaw):
        return {**values, "K_y": _floats(law.K_y), "K_c": _floats(law.K_c),
                "states": json.dumps(list(law.state_labels)), "K_s": _floats(law.K_s),
                "A_s": _floats(law.A_s), "B_s": _floats(law.B_s)}
    return {**values, "G_y": _floats(law.G_y), "G_thetac": _floats(law.G_thetac),
            "feedthrough": _floats(law.feedthrough)}


def read_change(t_ns: int, description: str, values: Mapping[str, str]) -> RecordedChange:
    """The change of one status (its message ``description`` and key/values); ValueError naming
    the key when one is missing or does not make a law."""
    framed = "K_y" in values
    missing = [k for k in (FRAME_KEYS if framed else KEYS) if k not in values]
    if missing:
        raise ValueError(f"gain change at t = {t_ns * 1e-9:.6f} s lacks {', '.join(missing)}")
    try:
        law = (_frame_law if framed else _control_law)(values, description)
        velocity, blend = float(values["velocity_ft_s"]), float(values["blend_time"])
    except (json.JSONDecodeError, LawError, TypeError, ValueError) as err:
        raise ValueError(f"gain change at t = {t_ns * 1e-9:.6f} s: {err}") from None
    if not (math.isfinite(blend) and blend >= 0.0):
        raise ValueError(f"gain change at t = {t_ns * 1e-9:.6f} s: blend_time {blend!r}")
    return RecordedChange(t_ns, law, velocity, blend)


def _control_law(values: Mapping[str, str], description: str) -> ControlLaw:
    return ControlLaw(tuple(json.loads(values["surfaces"])),
                      tuple(json.loads(values["measurements"])),
                      json.loads(values["G_y"]), json.loads(values["G_thetac"]),
                      json.loads(values["feedthrough"]), description)


def _frame_law(values: Mapping[str, str], description: str) -> FrameLaw:
    return FrameLaw.from_parameters({
        "gains.surfaces": json.loads(values["surfaces"]),
        "gains.measurements": json.loads(values["measurements"]),
        "gains.description": description, "frame_law.states": json.loads(values["states"]),
        **{f"frame_law.{k}": json.loads(values[k]) for k in ("K_y", "K_c", "K_s", "A_s",
                                                              "B_s")}})
