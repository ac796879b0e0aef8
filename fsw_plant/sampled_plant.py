"""The aircraft sampled at dt: the one stepping rule of the offline loop and the plant node.

Sampling convention (every part of the project shares it): at t_k = k dt the plant measures

    y_k = C x_k + D v_{k-1},

``v_{k-1}`` the inputs (surfaces, gust) still held from the previous step; the inputs received
for t_k are held over [t_k, t_k+1) and the state advances exactly (zero-order hold):

    x_{k+1} = Ad x_k + Bd v_k,   [[Ad, Bd], [0, I]] = expm([[A, B], [0, 0]] dt).

Before the step the surfaces pass the actuator limits (rate first, then position; optional),
and a next state beyond the departure bounds (or non-finite) stops the integration: it is
reported and never becomes the state. Units are the paper's (ft, s, rad; gust ft/s positive
up; surfaces rad, order ``SURFACES``).

With a velocity profile (``fsw_plant.velocity_profile``) the airspeed changes with sim time and
the model is frozen-coefficient: step k flies the model at V(t_k). The models are computed
once, on a grid of ``PROFILE_GRID_FT_S`` over the profile's range (all velocities in one
batch), and interpolated linearly in V between grid points (Ad, Bd, C, D): a few array
operations per step, where linearizing and discretizing at every step would cost several
times the rest of the step. The interpolation error is second order in the grid step
(measured by benchmarks/bench_profile.py: at most 1.1e-5 of the
largest entry between grid points of 1 ft/s, against linearizing at the exact speed).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fsw_plant.actuators import ActuatorLimits, apply_limits
from fsw_plant.aircraft import Aircraft
from fsw_plant.envelope import DepartureBounds, departure
from fsw_plant.linear_model import linear_model
from fsw_plant.model import INPUTS, SURFACES, batch_matrices, coefficients
from fsw_plant.parameters import ModelParameters
from fsw_plant.velocity_profile import VelocityProfile

GUST_COLUMN = INPUTS.index("gust")
#: Velocity step of the precomputed models of a velocity profile, ft/s.
PROFILE_GRID_FT_S = 1.0
SURFACE_COLUMNS = [INPUTS.index(name) for name in SURFACES]
#: The surfaces' columns of an input vector as a slice (``INPUTS`` starts with ``SURFACES``):
#: a view per step instead of a fancy-indexed copy.
_SURFACES = slice(0, len(SURFACES))


def discretize(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(Ad, Bd) of the zero-order-hold discretization with step ``dt`` s (any dt > 0); A and B
    may be stacked over leading dimensions (..., n, n) and (..., n, m)."""
    if not np.isfinite(dt) or dt <= 0.0:
        raise ValueError(f"dt must be positive and finite (s), got {dt!r}")
    import scipy.linalg  # on first use: the node processes that never discretize start faster

    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n, m = B.shape[-2:]
    aug = np.zeros((*A.shape[:-2], n + m, n + m))
    aug[..., :n, :n] = A
    aug[..., :n, n:] = B
    phi = scipy.linalg.expm(aug * dt)
    return np.ascontiguousarray(phi[..., :n, :n]), np.ascontiguousarray(phi[..., :n, n:])


class ModelGrid:
    """The sampled models on a uniform velocity grid, interpolated linearly in V.

    ``velocities`` (N >= 2,) ft/s; ``Ad``, ``Bd``, ``C``, ``D`` stacked (N, ...). The four
    matrices of a grid point are kept as one flat row, with the difference to the next row, so
    that ``at`` is one multiply-add and four views: a few microseconds per step.
    """

    def __init__(self, velocities: np.ndarray, Ad: np.ndarray, Bd: np.ndarray, C: np.ndarray,
                 D: np.ndarray) -> None:
        self.velocities = np.asarray(velocities, dtype=float)
        if len(self.velocities) < 2:
            raise ValueError("a model grid needs two or more velocities")
        self.Ad, self.Bd, self.C, self.D = Ad, Bd, C, D
        self._low = float(self.velocities[0])
        self._step = float(self.velocities[1] - self.velocities[0])
        self._last = len(self.velocities) - 2
        blocks = (Ad, Bd, C, D)
        self._rows = np.concatenate([b.reshape(len(b), -1) for b in blocks], axis=1)
        self._deltas = np.diff(self._rows, axis=0)
        edges = np.cumsum([0] + [b[0].size for b in blocks])
        self._views = [(int(a), int(b), blk.shape[1:]) for a, b, blk in
                       zip(edges[:-1], edges[1:], blocks, strict=True)]

    def at(self, velocity_ft_s: float) -> tuple[np.ndarray, ...]:
        """(Ad, Bd, C, D) at ``velocity_ft_s``, interpolated linearly (clamped to the grid)."""
        x = (velocity_ft_s - self._low) / self._step
        i = min(max(int(x), 0), self._last)
        w = min(max(x - i, 0.0), 1.0)
        row = self._rows[i] + w * self._deltas[i]
        return tuple(row[a:b].reshape(shape) for a, b, shape in self._views)


def model_grid(low: float, high: float, dt: float, *, flexible: bool = True,
               aircraft: Aircraft | None = None, parameters: ModelParameters | None = None,
               step: float = PROFILE_GRID_FT_S) -> ModelGrid:
    """The sampled models from ``low`` to ``high`` ft/s every ``step`` ft/s, in one batch."""
    count = max(2, int(np.ceil((high - low) / step)) + 1)
    velocities = low + step * np.arange(count)
    coef = coefficients(flexible=flexible, aircraft=aircraft, parameters=parameters)
    A, B, C, D = batch_matrices(coef, velocities)
    Ad, Bd = discretize(A, B, dt)
    return ModelGrid(velocities, Ad, Bd, C, D)


@dataclass(frozen=True)
class StepOutcome:
    """What one step did: ``departed`` (the reason, '' if none; the state was kept) and which
    actuator limits were active (any surface)."""

    departed: str = ""
    position_limited: bool = False
    rate_limited: bool = False


#: A step flown with no limit active and no departure (the usual one, shared).
_FLOWN = StepOutcome()


class SampledPlant:
    """The linear aircraft at one velocity, sampled at ``dt`` s, with its state.

    ``x`` (states in ``states`` order), ``v_held`` (the inputs of the last step, ``INPUTS``
    order) and the step counter ``k`` change only through ``step`` (and the held surfaces
    through ``hold_surfaces``). ``relinearize`` changes the
    velocity and keeps the state. ``limits`` None: surfaces pass unchanged. With ``profile``
    the airspeed follows it (``velocity_ft_s`` is then only its value before the flight) and
    ``velocity_ft_s`` always tells the airspeed of the current step.
    """

    def __init__(self, velocity_ft_s: float, dt: float, *, flexible: bool = True,
                 x0: np.ndarray | None = None, limits: ActuatorLimits | None = None,
                 bounds: DepartureBounds | None = None, aircraft: Aircraft | None = None,
                 parameters: ModelParameters | None = None,
                 profile: VelocityProfile | None = None) -> None:
        if not (np.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be positive and finite (s), got {dt!r}")
        self.dt = dt
        self.flexible = flexible
        self.aircraft, self.parameters = aircraft, parameters
        self.profile = profile
        self.relinearize(velocity_ft_s if profile is None else profile.velocity(0.0))
        self._grid = None if profile is None else model_grid(
            *profile.bounds, dt, flexible=flexible, aircraft=aircraft, parameters=parameters)
        if self._grid is not None:
            self.Ad, self.Bd, self.C, self.D = self._grid.at(self.velocity_ft_s)
        n = len(self.states)
        x = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float)
        if x.shape != (n,) or not np.all(np.isfinite(x)):
            raise ValueError(f"initial_state needs {n} finite values ({', '.join(self.states)})")
        self.x = x.copy()
        self.v_held = np.zeros(len(INPUTS))
        self.k = 0
        self.limits = limits
        self.bounds = bounds or DepartureBounds()

    def relinearize(self, velocity_ft_s: float) -> None:
        """Linearize and discretize again at ``velocity_ft_s`` (ft/s); the state is kept."""
        model = linear_model(velocity_ft_s, flexible=self.flexible, aircraft=self.aircraft,
                             parameters=self.parameters)
        self.velocity_ft_s = float(velocity_ft_s)
        self.states = tuple(model.state_labels)
        self.outputs = tuple(model.output_labels)
        self.C, self.D = np.asarray(model.C), np.asarray(model.D)
        self.Ad, self.Bd = discretize(model.A, model.B, self.dt)

    def measure(self) -> np.ndarray:
        """y_k = C x_k + D v_{k-1}: every output (``outputs`` order), the paper's units."""
        return self.C @ self.x + self.D @ self.v_held

    def held_surfaces(self) -> np.ndarray:
        """The surfaces applied over the last step, rad (``SURFACES`` order; a copy)."""
        return self.v_held[_SURFACES].copy()

    def hold_surfaces(self, surfaces: np.ndarray) -> None:
        """Replace the held surfaces (rad, ``SURFACES`` order), e.g. a failsafe's neutral: the
        measurement's D v_{k-1} and the next step's rate limit start from them."""
        self.v_held[_SURFACES] = surfaces

    def step(self, surfaces: np.ndarray, gust_ft_s: float) -> StepOutcome:
        """Hold ``surfaces`` (rad, ``SURFACES`` order; through the limits) and ``gust_ft_s``
        over [t_k, t_k+1) and advance to k + 1, unless the next state departs."""
        v = np.empty(len(INPUTS))
        v[_SURFACES] = surfaces
        v[GUST_COLUMN] = gust_ft_s
        position_limited = rate_limited = False
        if self.limits is not None:
            result = apply_limits(v[_SURFACES], self.v_held[_SURFACES], self.dt, self.limits)
            v[_SURFACES] = result.applied
            position_limited = bool(result.position_limited.any())
            rate_limited = bool(result.rate_limited.any())
        x_next = self.Ad @ self.x + self.Bd @ v
        reason = departure(self.states, x_next, self.bounds)
        if reason is not None:
            return StepOutcome(reason, position_limited, rate_limited)
        self.x = x_next
        self.v_held = v
        self.k += 1
        if self._grid is not None:
            self._follow_profile()
        if position_limited or rate_limited:
            return StepOutcome("", position_limited, rate_limited)
        return _FLOWN

    def _follow_profile(self) -> None:
        """The frozen-coefficient model of the current step, V(t_k)."""
        velocity = self.profile.velocity(self.k * self.dt)
        if velocity != self.velocity_ft_s:
            self.velocity_ft_s = velocity
            self.Ad, self.Bd, self.C, self.D = self._grid.at(velocity)
