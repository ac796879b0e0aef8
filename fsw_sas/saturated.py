"""The graph's sampled loop with the actuator limits: where does the fixed-gain loop depart?

The linear analyses (fsw_sas.margins, fsw_sas.flutter) find the fixed-gain sampled loop
unstable first at the Nyquist frequency (the feedthrough recursion u_k ~ K_y (D - D_m)
u_(k-1)). That mode alternates the surface command every sample, and the plant's rate limit
(fsw_plant.actuators, 60 deg/s: 0.06 deg per 1 ms step) caps it to a small limit cycle, so the
loop the graph flies does not depart there; it departs where an aircraft mode goes unstable.

Every run here is the graph's own loop (fsw_sas.offline.fly: the plant node's SampledPlant, the
SAS node's ControlLaw) with the plant's actuator limits and departure bounds
(fsw_plant.envelope):

- ``frozen_run``: one velocity, from the sharp gust's initial condition alpha(0) =
  SHARP_GUST_FT_S / V; ``departure_velocity`` finds the lowest velocity at which it departs
  within a horizon.
- ``profile_departure``: along a velocity profile (fsw_plant.velocity_profile, flown by the
  plant node's own frozen-coefficient ``SampledPlant``), with given gust and stick sequences:
  the velocity at which the loop departs, beside the linear boundaries of the same sampled
  loop (fsw_sas.flutter) it is to be compared with.

Both are nonlinear results: they depend on the disturbance, the horizon or the acceleration.
Velocities ft/s, times s, surfaces rad, gust ft/s (positive up), theta_c rad/s.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from fsw_plant.actuators import DEFAULT_LIMITS, ActuatorLimits
from fsw_plant.envelope import DepartureBounds
from fsw_plant.paper import SHARP_GUST_FT_S
from fsw_plant.sampled_plant import SampledPlant
from fsw_plant.velocity_profile import VelocityProfile
from fsw_sas.cases import DesignCase, law_arrays
from fsw_sas.control_law import ControlLaw
from fsw_sas.flutter import Boundary, Roots, aircraft_roots, case_roots, stability_changes
from fsw_sas.offline import SampledResponse, fly

#: Bracket width at which ``departure_velocity`` stops, ft/s.
TOLERANCE_FT_S = 4.0
#: First step of the bracket search from a guess, as a fraction of the guess (doubling).
GUESS_STEP = 0.01
#: Speed change over which ``profile_departure`` tells whether a limit stayed active, ft/s.
SATURATION_WINDOW_FT_S = 1.0


def fixed_law(case: DesignCase, design_velocity: float) -> ControlLaw:
    """The law the SAS flies for ``case`` with gains fixed at ``design_velocity`` ft/s (equal
    to fsw_sas.designs.design_law for the paper's designs)."""
    G_y, G_c, D_m = (x[0] for x in law_arrays(case, [design_velocity], design_velocity))
    return ControlLaw(case.surfaces, case.outputs, G_y, G_c, D_m)


def sharp_gust_state(plant: SampledPlant, velocity: float) -> np.ndarray:
    """The plant's state right after the sharp gust: alpha = SHARP_GUST_FT_S / V, else 0."""
    x = np.zeros(len(plant.states))
    x[plant.states.index("alpha")] = SHARP_GUST_FT_S / velocity
    return x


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
               bounds: DepartureBounds | None = None, law: ControlLaw | None = None
               ) -> FrozenRun:
    """Fly ``case`` with gains fixed at ``design_velocity`` (``law``: that law, if already
    built) at ``velocity`` ft/s for ``duration`` s from the sharp gust's initial condition;
    ``bounds`` None: the plant's default bounds."""
    law = law or fixed_law(case, design_velocity)
    plant = SampledPlant(velocity, dt, flexible=case.plant_flexible, limits=limits,
                         bounds=bounds)
    plant.x = sharp_gust_state(plant, velocity)
    steps = round(duration / dt)
    run = fly(plant, law, np.zeros(steps), np.zeros(steps))
    flown = len(run.u)
    return FrozenRun(velocity, bool(run.departed), flown * dt if run.departed else None,
                     run.departed or None, run.limited_steps / flown)


def departure_velocity(case: DesignCase, design_velocity: float, start: float, stop: float, *,
                       dt: float = 1e-3, duration: float = 5.0, points: int = 12,
                       guess: float | None = None) -> tuple[float | None, FrozenRun | None]:
    """Lowest velocity in [start, stop] ft/s at which ``frozen_run`` departs, to within
    TOLERANCE_FT_S (the departing end of the final bracket), and the run there; (None, None)
    if it departs nowhere it looked. It assumes the loop departs at every velocity above the
    first that does. The bracket is found on a grid of ``points`` velocities, or, given a
    ``guess`` (ft/s; e.g. the sampled loop's aircraft-mode boundary), by steps away from it
    that start at GUESS_STEP of it and double."""
    law = fixed_law(case, design_velocity)
    runs: dict[float, FrozenRun] = {}

    def run(v: float) -> FrozenRun:
        v = float(min(max(v, start), stop))
        if v not in runs:
            runs[v] = frozen_run(case, v, design_velocity, dt=dt, duration=duration, law=law)
        return runs[v]

    if guess is None:
        grid = np.linspace(start, stop, points)
        first = next((i for i, v in enumerate(grid) if run(float(v)).departed), None)
        if first is None:
            return None, None
        if first == 0:
            return float(grid[0]), run(float(grid[0]))
        lo, hi = float(grid[first - 1]), float(grid[first])
    else:
        step = GUESS_STEP * guess
        lo = hi = float(min(max(guess, start), stop))
        if run(lo).departed:
            while run(lo).departed:
                if lo <= start:
                    return start, run(start)
                hi, lo, step = lo, max(lo - step, start), 2.0 * step
        else:
            while not run(hi).departed:
                if hi >= stop:
                    return None, None
                lo, hi, step = hi, min(hi + step, stop), 2.0 * step
    while hi - lo > TOLERANCE_FT_S:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if not run(mid).departed else (lo, mid)
    return hi, run(hi)


@dataclass(frozen=True)
class ProfileDeparture:
    """What ``profile_departure`` found.

    ``velocity`` (ft/s) and ``time`` (s) of the step whose next state would have left the
    departure bounds, with ``reason`` (all None if the loop flew the whole profile);
    ``saturation_velocity``: the airspeed from which a surface limit is active in every
    SATURATION_WINDOW_FT_S of speed to the end of the run (the rate limit holding the Nyquist
    mode; None if the last window flew clear); ``limited_fraction``: of the steps flown.

    The linear boundaries of the same sampled loop with the same gains, in the profile's
    direction from the gains' design velocity if the profile passes it, else from its first
    airspeed (fsw_sas.flutter; the starting airspeed itself if the loop is unstable there):
    ``linear_boundary`` the first root of any kind to go unstable (for these designs the
    feedthrough (Nyquist) mode, which the rate limit holds), ``aircraft_boundary`` the first
    aircraft mode (the Nyquist roots left out), ``continuous_boundary`` that of the continuous
    loop (Eqs. 9/12). ``run``: the histories flown (fsw_sas.offline.SampledResponse),
    ``velocities``: the airspeed of each of its steps.
    """

    velocity: float | None
    time: float | None
    reason: str | None
    saturation_velocity: float | None
    limited_fraction: float
    linear_boundary: Boundary
    aircraft_boundary: Boundary
    continuous_boundary: Boundary
    run: SampledResponse
    velocities: np.ndarray

    @property
    def departed(self) -> bool:
        return self.velocity is not None


def _first_unstable(roots: Roots, states: tuple[str, ...], start: float, direction: str,
                    dt: float | None, search: tuple[float, float]) -> Boundary:
    """The first velocity from ``start`` towards ``direction`` where the loop is unstable:
    the first root to cross, or ``start`` itself (no mode named) if it is unstable there."""
    lam, _ = roots(np.array([start]), vectors=False)
    size = np.abs(lam[0]) - 1.0 if dt is not None else lam[0].real
    if np.any(size > 0.0):
        return Boundary(start, direction, start)
    for change in stability_changes(roots, states, start, direction, dt=dt, search=search):
        if change.becomes == "unstable":
            return change
    return Boundary(start, direction, None)


def profile_departure(case: DesignCase, design_velocity: float, profile: VelocityProfile,
                      dt: float = 1e-3, *, steps: int | None = None,
                      limits: ActuatorLimits | None = DEFAULT_LIMITS,
                      bounds: DepartureBounds | None = None, gust_ft_s: np.ndarray | None = None,
                      theta_c: np.ndarray | None = None, x0: np.ndarray | None = None,
                      law: ControlLaw | None = None) -> ProfileDeparture:
    """Fly ``case`` with gains fixed at ``design_velocity`` ft/s along ``profile`` and say
    where it departs, beside the linear boundaries (see ProfileDeparture).

    ``steps``: how many (default: the profile's duration over ``dt``). ``gust_ft_s`` and
    ``theta_c``: gust (ft/s) and stick (rad/s) per step (None: zero); ``x0``: initial state
    (None: the sharp gust's, alpha = SHARP_GUST_FT_S / V_0). ``limits``: the plant's actuator
    limits (None: none), ``bounds`` its departure bounds (None: defaults). ``law``: another law
    to fly instead of the case's fixed one (same surfaces and outputs). The plant is the plant
    node's ``SampledPlant`` with the profile and the steps fsw_sas.offline.fly's, so the loop
    is the graph's step for step.
    """
    N = round(profile.duration / dt) if steps is None else steps
    if N < 1:
        raise ValueError(f"a profile run needs at least one step, got {N}")
    gust = np.zeros(N) if gust_ft_s is None else np.asarray(gust_ft_s, dtype=float)
    stick = np.zeros(N) if theta_c is None else np.asarray(theta_c, dtype=float)
    if gust.shape != (N,) or stick.shape != (N,):
        raise ValueError(f"gust_ft_s and theta_c need one value per step ({N})")
    law = law or fixed_law(case, design_velocity)
    v = np.array([profile.velocity(k * dt) for k in range(N)])
    plant = SampledPlant(float(v[0]), dt, flexible=case.plant_flexible, limits=limits,
                         bounds=bounds, profile=profile)
    plant.x = sharp_gust_state(plant, float(v[0])) if x0 is None \
        else np.asarray(x0, dtype=float).copy()
    # Windows of SATURATION_WINDOW_FT_S of speed, flown one after the other.
    starts = [0]
    anchor = v[0]
    for k in range(1, N):
        if abs(v[k] - anchor) >= SATURATION_WINDOW_FT_S:
            starts.append(k)
            anchor = v[k]
    starts.append(N)
    xs, ys, us, limited, saturation = [plant.x], [], [], 0, None
    departed = ""
    for a, b in itertools.pairwise(starts):
        seg = fly(plant, law, gust[a:b], stick[a:b])
        xs.extend(seg.x[1:])
        ys.extend(seg.y)
        us.extend(seg.u)
        if not seg.limited_steps:
            saturation = None
        elif saturation is None:
            saturation = float(v[a])
        limited += seg.limited_steps
        if seg.departed:
            departed = seg.departed
            break
    flown = len(us)
    run = SampledResponse(t=dt * np.arange(len(xs)), x=np.array(xs), y=np.array(ys),
                          u=np.array(us), departed=departed, limited_steps=limited)
    direction = "up" if v[-1] >= v[0] else "down"
    search = (float(v.min()), float(v.max()))
    states = case.plant_states
    gains = (law.G_y[None], law.G_thetac[None], law.feedthrough[None])
    sampled = case_roots(case, design_velocity, dt, gains)
    # From the fixed gains' velocity when the profile flies through it (below it the loop may
    # be unstable already, e.g. a slow phugoid), else from the profile's first airspeed.
    start = design_velocity if search[0] <= design_velocity <= search[1] else float(v[0])
    boundaries = [_first_unstable(roots, states, start, direction, step, search)
                  for roots, step in ((sampled, dt), (aircraft_roots(sampled), dt),
                                      (case_roots(case, design_velocity, None, gains), None))]
    at = flown - 1
    return ProfileDeparture(
        velocity=float(v[at]) if departed else None, time=at * dt if departed else None,
        reason=departed or None, saturation_velocity=saturation,
        limited_fraction=limited / max(flown, 1), linear_boundary=boundaries[0],
        aircraft_boundary=boundaries[1], continuous_boundary=boundaries[2], run=run,
        velocities=v[:flown])
