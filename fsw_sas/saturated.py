"""The graph's sampled loop with the actuator limits, frozen at one velocity: does it depart?

The linear analyses (fsw_sas.margins, fsw_sas.flutter) find the fixed-gain sampled loop
unstable first at the Nyquist frequency (the feedthrough recursion u_k ~ K_y (D - D_m)
u_(k-1)). That mode alternates the surface command every sample, and the plant's rate limit
(fsw_plant.actuators, 60 deg/s: 0.06 deg per 1 ms step) caps it to a small limit cycle, so the
loop the graph flies does not depart there; it departs where an aircraft mode goes unstable.
``frozen_run`` flies the graph's loop (fsw_sas.offline.fly: the plant node's SampledPlant,
the SAS node's ControlLaw) with the plant's actuator limits, from the sharp gust's initial
condition alpha(0) = SHARP_GUST_FT_S / V, and reports the departure (fsw_plant.envelope) and
how often a limit was active; ``departure_velocity`` bisects the lowest velocity above
``start`` at which it departs within ``duration`` s. Both are nonlinear results: they depend
on the disturbance and the horizon.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fsw_plant.actuators import DEFAULT_LIMITS, ActuatorLimits
from fsw_plant.envelope import DepartureBounds
from fsw_plant.paper import SHARP_GUST_FT_S
from fsw_plant.sampled_plant import SampledPlant
from fsw_sas.cases import DesignCase, law_arrays
from fsw_sas.control_law import ControlLaw
from fsw_sas.offline import fly

#: Bisection stops when the bracket is narrower than this, ft/s.
TOLERANCE_FT_S = 1.0


@dataclass(frozen=True)
class FrozenRun:
    """Outcome of one frozen-velocity run: ``departed`` (with ``reason`` and ``time`` s) and
    the fraction of steps on which a surface limit was active."""

    velocity: float
    departed: bool
    time: float | None
    reason: str | None
    saturated_fraction: float


def frozen_run(case: DesignCase, velocity: float, design_velocity: float, *, dt: float = 1e-3,
               duration: float = 5.0, limits: ActuatorLimits = DEFAULT_LIMITS,
               bounds: DepartureBounds | None = None) -> FrozenRun:
    """Fly ``case`` with gains fixed at ``design_velocity`` at ``velocity`` ft/s for
    ``duration`` s (see the module doc); ``bounds`` None: the plant's default bounds."""
    G_y, G_c, D_m = (x[0] for x in law_arrays(case, [design_velocity], design_velocity))
    law = ControlLaw(case.surfaces, case.outputs, G_y, G_c, D_m)
    plant = SampledPlant(velocity, dt, flexible=case.plant_flexible, limits=limits,
                         bounds=bounds)
    plant.x[plant.states.index("alpha")] = SHARP_GUST_FT_S / velocity
    steps = round(duration / dt)
    run = fly(plant, law, np.zeros(steps), np.zeros(steps))
    flown = len(run.u)
    return FrozenRun(velocity, bool(run.departed), flown * dt if run.departed else None,
                     run.departed or None, run.limited_steps / flown)


def departure_velocity(case: DesignCase, design_velocity: float, start: float, stop: float, *,
                       dt: float = 1e-3, duration: float = 5.0, points: int = 12
                       ) -> tuple[float | None, FrozenRun | None]:
    """Lowest velocity in [start, stop] ft/s at which ``frozen_run`` departs (None if none on
    a grid of ``points`` and its bisection), and the run just beyond it."""
    def run(v: float) -> FrozenRun:
        return frozen_run(case, v, design_velocity, dt=dt, duration=duration)

    grid = np.linspace(start, stop, points)
    first = next((i for i, v in enumerate(grid) if run(float(v)).departed), None)
    if first is None:
        return None, None
    if first == 0:
        return float(grid[0]), run(float(grid[0]))
    lo, hi = float(grid[first - 1]), float(grid[first])
    while hi - lo > TOLERANCE_FT_S:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if not run(mid).departed else (lo, mid)
    return hi, run(hi)
