"""The graph's sampled loop with the actuator limits, frozen at one velocity: does it depart?

The linear analyses (fsw_sas.margins, fsw_sas.flutter) find the fixed-gain sampled loop
unstable first at the Nyquist frequency (the feedthrough recursion u_k ~ K_y (D - D_m)
u_(k-1)). That mode alternates the surface command every sample, and the plant's rate limit
(fsw_plant.actuators, 60 deg/s: 0.06 deg per 1 ms step) caps it to a small limit cycle, so the
loop the graph flies does not depart there; it departs where an aircraft mode goes unstable.
``frozen_run`` flies the graph's recursion (fsw_sas.sampled_data) with the limits applied to
the commands, from the sharp gust's initial condition alpha(0) = SHARP_GUST_FT_S / V, and
reports the departure (fsw_plant.envelope) and how often a limit was active;
``departure_velocity`` bisects the lowest velocity above ``start`` at which it departs within
``duration`` s. Both are nonlinear results: they depend on the disturbance and the horizon.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fsw_plant.actuators import DEFAULT_LIMITS, ActuatorLimits, apply_limits
from fsw_plant.discrete import discretize
from fsw_plant.envelope import DepartureBounds, departure
from fsw_plant.model import SURFACES, linearize
from fsw_plant.paper import SHARP_GUST_FT_S
from fsw_sas.cases import DesignCase, law_arrays
from fsw_sas.sampled_data import discrete_law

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
    bounds = DepartureBounds() if bounds is None else bounds
    G_y, G_c, D_m = (x[0] for x in law_arrays(case, [design_velocity], design_velocity))
    law = discrete_law(G_y, G_c, D_m)
    plant = linearize(float(velocity), flexible=case.plant_flexible)
    Ad, Bd = discretize(plant.A, plant.B, dt)
    C, D = np.asarray(plant.C), np.asarray(plant.D)
    rows = [plant.output_labels.index(y) for y in case.outputs]
    cols = [plant.input_labels.index(s) for s in case.surfaces]
    states = tuple(plant.state_labels)
    x = np.zeros(len(states))
    x[states.index("alpha")] = SHARP_GUST_FT_S / velocity
    v = np.zeros(Bd.shape[1])
    steps = round(duration / dt)
    saturated = 0
    for k in range(steps):
        u = law.command((C @ x + D @ v)[rows], v[cols], 0.0)
        command = v[:len(SURFACES)].copy()
        command[cols] = u
        limited = apply_limits(command, v[:len(SURFACES)], dt, limits)
        saturated += limited.saturated
        v[:len(SURFACES)] = limited.applied
        x = Ad @ x + Bd @ v
        reason = departure(states, x, bounds)
        if reason is not None:
            return FrozenRun(velocity, True, (k + 1) * dt, reason, saturated / (k + 1))
    return FrozenRun(velocity, False, None, None, saturated / steps)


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
