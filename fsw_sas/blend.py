"""Bumpless gain changes: blend from the old law to the new one over a set time.

The gains in force at blend fraction s in [0, 1] are (1 - s) G_old + s G_new (output gains,
stick gains and feedthrough: ``ControlLaw.blend``), with s rising linearly over the blend time
in sample time. Before a blend starts, the frozen closed loop is checked at every fraction of
a fine grid, continuous or, as the SAS checks it, the graph's sampled loop at its plant step
with each blended law's own feedthrough compensation (fsw_sas.sampled_loop; the continuous
loop solves the algebraic loop with the plant's D, so it cannot see a law whose D_m leaves
a one-sample loop K_y (D - D_m) that diverges): a blend whose path passes through a frozen
loop that diverges faster
than ``MAX_DIVERGENCE_PER_S`` is refused. That bound is MIL-F-8785C's Level 3 phugoid limit
(time to double at least 55 s), the slowest divergence a pilot still flies: the scheduled
designs' phugoid turns slightly unstable near the top of the envelope (about +0.01 1/s at
2400 ft/s for the flaperon design), which must not stop the schedule, while a law that
destabilizes the short period or the bending mode (real parts of order 1 1/s) is refused.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fsw_plant.names import indices
from fsw_sas.control_law import ControlLaw
from fsw_sas.implementation import output_feedback_matrix
from fsw_sas.sampled_loop import sampled_closed_loop
from fsw_sas.zoh import Sampling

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


def _sampled_rates(plant, laws: list[ControlLaw], dt: float) -> np.ndarray:
    """ln(spectral radius) / dt (1/s) of the graph's sampled loop of each law on ``plant``."""
    cols = indices(plant.input_labels, laws[0].surfaces, "plant input")
    rows = indices(plant.output_labels, laws[0].measurements, "plant output")
    N = len(laws)

    def stacked(matrix: np.ndarray) -> np.ndarray:
        return np.broadcast_to(matrix, (N, *matrix.shape))
    B = np.asarray(plant.B)[:, cols]
    D = np.asarray(plant.D)[np.ix_(rows, cols)]
    F = sampled_closed_loop(stacked(np.asarray(plant.A)), stacked(B),
                            stacked(np.asarray(plant.C)[rows]), stacked(D),
                            np.stack([x.K_y for x in laws]), np.stack([x.K_u for x in laws]),
                            Sampling(dt))
    with np.errstate(divide="ignore"):
        return np.log(np.abs(np.linalg.eigvals(F)).max(axis=1)) / dt


def check_blend(plant: control.StateSpace, old: ControlLaw, new: ControlLaw,
                fractions: np.ndarray = CHECK_FRACTIONS, dt: float | None = None
                ) -> BlendCheck:
    """Largest real part of the frozen closed loop (1/s) along the blend path on ``plant``:
    the continuous loop, or with ``dt`` (s) the graph's sampled loop at that plant step (its
    divergence rate ln(spectral radius) / dt, the real part of its fastest root in s)."""
    laws = [old.blend(new, s) for s in fractions]
    if dt is not None:
        worst = _sampled_rates(plant, laws, dt)
    else:
        worst = np.array([np.max(np.linalg.eigvals(output_feedback_matrix(plant, x)).real)
                          for x in laws])
    return BlendCheck(np.asarray(fractions, dtype=float), worst)


def require_stable_blend(plant: control.StateSpace, old: ControlLaw,
                         new: ControlLaw, dt: float | None = None) -> BlendCheck:
    """``check_blend`` (continuous, or sampled at ``dt`` s), raising BlendRefusedError with
    the first fraction beyond MAX_DIVERGENCE_PER_S; sampled, beyond both it and the rate of
    ``old`` (the first fraction), as fsw_sas.sas_frame checks a frame law's blend: the old
    gains on the frozen plant of the new velocity may already keep a diverging one-sample
    loop K_y (D - D_m), and may always blend towards gains that fly."""
    check = check_blend(plant, old, new, dt=dt)
    limit = MAX_DIVERGENCE_PER_S if dt is None else max(MAX_DIVERGENCE_PER_S,
                                                         float(check.max_real[0]))
    refuse_beyond(check.fractions, check.max_real, limit, "frozen closed loop",
                  "largest real part")
    return check


def refuse_beyond(fractions: Sequence[float], rates: np.ndarray, limit: float, loop: str,
                  measure: str) -> None:
    """Raise BlendRefusedError at the first of ``fractions`` whose divergence rate (1/s, of
    ``loop``, reported as ``measure``) exceeds ``limit`` 1/s; nothing if none does."""
    beyond = np.asarray(rates) > limit
    if beyond.any():
        k = int(np.argmax(beyond))
        raise BlendRefusedError(
            f"blend refused: {loop} unstable at fraction {fractions[k]:.3f} "
            f"({measure} {rates[k]:+.3g} 1/s: it doubles in "
            f"{math.log(2.0) / rates[k]:.3g} s, under {MIN_TIME_TO_DOUBLE_S:g} s)")
