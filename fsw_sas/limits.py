"""How slow and how late the design-point loop may be and still keep 6 dB / 45 deg.

``sample_time_limit``: the largest sample time dt (s) of the graph's sampled law (no extra
delay) up to which every smaller dt keeps the requirement. ``delay_limit``: the largest pure
delay (s) at the actuator input of the sampled loop at a given dt up to which the requirement
holds. Both scan a grid from the small end and bisect the first failure to ``REL_TOLERANCE``.
The requirement is either ``classical`` (MIL-F-9490D's loop-at-a-time 6 dB both ways and
45 deg) or ``disk`` (the multiloop balanced disk margin REQUIRED_DISK_MARGIN, 6 dB and 45 deg
for all inputs at once). A result of 0 means the smallest value tried already fails; None that
the largest value tried still passes.

For the continuous loop a pure delay tau > 0 turns the high-frequency loop -G_y D into a
circle of radius |L_i(inf)| swept without end, so no tau > 0 keeps 6 dB once |L_i(inf)| > 1/2
(``continuous_delay_bound`` returns those radii).
"""

from __future__ import annotations

import numpy as np

from fsw_sas.cases import LoopArrays, arrays_margins
from fsw_sas.margins import Margins

REL_TOLERANCE = 1e-3
KINDS = ("classical", "disk")


def meets(margins: Margins, kind: str) -> bool:
    """The first loop of ``margins`` meets the requirement ``kind`` (see the module doc)."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    return bool((margins.meets_classical if kind == "classical" else margins.meets_disk)[0])


#: Default grids: sample times (s) and delays (s, at the graph's dt).
SAMPLE_TIMES = np.geomspace(1e-4, 0.1, 31)
DELAYS = np.linspace(0.0, 0.1, 101)


def _limit(passes, grid: np.ndarray) -> float | None:
    first = next((i for i, x in enumerate(grid) if not passes(float(x))), None)
    if first is None:
        return None
    if first == 0:
        return 0.0
    lo, hi = float(grid[first - 1]), float(grid[first])
    while hi - lo > REL_TOLERANCE * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if passes(mid) else (lo, mid)
    return lo


def sample_time_limit(arrays: LoopArrays, kind: str = "classical",
                      grid: np.ndarray = SAMPLE_TIMES) -> float | None:
    """Largest dt (s) keeping the requirement for the first loop of ``arrays``."""
    return _limit(lambda dt: meets(arrays_margins(arrays, dt=dt), kind), np.asarray(grid))


def delay_limit(arrays: LoopArrays, dt: float, kind: str = "classical",
                grid: np.ndarray = DELAYS) -> float | None:
    """Largest input delay (s) of the sampled loop at ``dt`` keeping the requirement."""
    return _limit(lambda tau: meets(arrays_margins(arrays, dt=dt, delay=tau), kind),
                  np.asarray(grid))


def continuous_delay_bound(arrays: LoopArrays) -> np.ndarray:
    """|L_i(inf)| (N, m) of the continuous loops: any delay leaves at most
    -20 log10 |L_i(inf)| dB of gain margin (none at all when it is >= 1)."""
    eye = np.eye(arrays.B.shape[-1])
    S_inf = np.linalg.inv(eye - arrays.G_y @ arrays.D)
    return np.abs(1.0 / np.diagonal(S_inf, axis1=-2, axis2=-1) - 1.0)
