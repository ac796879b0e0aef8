"""Bumpless gain changes: blend from the old law to the new one over a set time.

The gains in force at blend fraction s in [0, 1] are (1 - s) G_old + s G_new (output gains,
stick gains and feedthrough: ``ControlLaw.blend``), with s rising linearly over the blend time
in sample time. Before a blend starts, the frozen continuous closed loop is checked at every
fraction of a fine grid: a blend whose path passes through a frozen loop that diverges faster
than ``MAX_DIVERGENCE_PER_S`` is refused. That bound is MIL-F-8785C's Level 3 phugoid limit
(time to double at least 55 s), the slowest divergence a pilot still flies: the scheduled
designs' phugoid turns slightly unstable near the top of the envelope (about +0.01 1/s at
2400 ft/s for the flaperon design), which must not stop the schedule, while a law that
destabilizes the short period or the bending mode (real parts of order 1 1/s) is refused.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fsw_sas.control_law import ControlLaw
from fsw_sas.implementation import output_feedback_matrix

if TYPE_CHECKING:
    import control

#: Fractions at which the frozen loop of a blend path is checked.
CHECK_FRACTIONS = np.linspace(0.0, 1.0, 41)
#: Shortest time to double a frozen loop may have along a blend path, s (MIL-F-8785C,
#: 3.2.1.2: Level 3 phugoid, T2 >= 55 s).
MIN_TIME_TO_DOUBLE_S = 55.0
#: The largest real part a frozen loop may have along a blend path, 1/s.
MAX_DIVERGENCE_PER_S = math.log(2.0) / MIN_TIME_TO_DOUBLE_S


class BlendRefusedError(ValueError):
    """The blend path passes through a frozen closed loop diverging too fast."""


def blend_fraction(elapsed: float, duration: float) -> float:
    """Linear blend fraction after ``elapsed`` s of a ``duration`` s blend (0 -> immediate)."""
    if duration <= 0.0:
        return 1.0
    return float(np.clip(elapsed / duration, 0.0, 1.0))


@dataclass(frozen=True)
class BlendCheck:
    """Largest real part of the frozen closed loop (1/s) at each checked fraction."""

    fractions: np.ndarray
    max_real: np.ndarray

    @property
    def stable(self) -> bool:
        """No frozen loop on the path diverges faster than MAX_DIVERGENCE_PER_S."""
        return bool(np.all(self.max_real <= MAX_DIVERGENCE_PER_S))


def check_blend(plant: control.StateSpace, old: ControlLaw, new: ControlLaw,
                fractions: np.ndarray = CHECK_FRACTIONS) -> BlendCheck:
    """Largest real part of the frozen closed loop (1/s) along the blend path on ``plant``."""
    worst = np.array([np.max(np.linalg.eigvals(
        output_feedback_matrix(plant, old.blend(new, s))).real) for s in fractions])
    return BlendCheck(np.asarray(fractions, dtype=float), worst)


def require_stable_blend(plant: control.StateSpace, old: ControlLaw,
                         new: ControlLaw) -> BlendCheck:
    """``check_blend``, raising BlendRefusedError with the first unstable fraction."""
    check = check_blend(plant, old, new)
    if not check.stable:
        k = int(np.argmax(check.max_real > MAX_DIVERGENCE_PER_S))
        raise BlendRefusedError(
            f"blend refused: frozen closed loop unstable at fraction {check.fractions[k]:.3f} "
            f"(largest real part {check.max_real[k]:+.3g} 1/s: it doubles in "
            f"{math.log(2.0) / check.max_real[k]:.3g} s, under {MIN_TIME_TO_DOUBLE_S:g} s)")
    return check
