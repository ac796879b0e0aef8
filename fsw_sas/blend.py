"""Bumpless gain changes: blend from the old law to the new one over a set time.

The gains in force at blend fraction s in [0, 1] are (1 - s) G_old + s G_new (output gains,
stick gains and feedthrough: ``ControlLaw.blend``), with s rising linearly over the blend time
in sample time. Before a blend starts, the frozen continuous closed loop is checked at every
fraction of a fine grid: a blend whose path passes through an unstable frozen loop is refused.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fsw_sas.control_law import ControlLaw
from fsw_sas.implementation import output_feedback_matrix

if TYPE_CHECKING:
    import control

#: Fractions at which the frozen loop of a blend path is checked.
CHECK_FRACTIONS = np.linspace(0.0, 1.0, 41)


class BlendRefusedError(ValueError):
    """The blend path passes through an unstable frozen closed loop."""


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
        return bool(np.all(self.max_real < 0.0))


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
        k = int(np.argmax(check.max_real >= 0.0))
        raise BlendRefusedError(
            f"blend refused: frozen closed loop unstable at fraction {check.fractions[k]:.3f} "
            f"(largest real part {check.max_real[k]:+.3g} 1/s)")
    return check
