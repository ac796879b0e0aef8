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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from fsw_plant.actuators import ActuatorLimits, apply_limits
from fsw_plant.aircraft import Aircraft
from fsw_plant.envelope import DepartureBounds, departure
from fsw_plant.linear_model import linear_model
from fsw_plant.model import INPUTS, SURFACES
from fsw_plant.parameters import ModelParameters

GUST_COLUMN = INPUTS.index("gust")
SURFACE_COLUMNS = [INPUTS.index(name) for name in SURFACES]


def discretize(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(Ad, Bd) of the zero-order-hold discretization with step ``dt`` s (any dt > 0)."""
    if not np.isfinite(dt) or dt <= 0.0:
        raise ValueError(f"dt must be positive and finite (s), got {dt!r}")
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n, m = B.shape
    aug = np.zeros((n + m, n + m))
    aug[:n, :n] = A
    aug[:n, n:] = B
    phi = scipy.linalg.expm(aug * dt)
    return phi[:n, :n], phi[:n, n:]


@dataclass(frozen=True)
class StepOutcome:
    """What one step did: ``departed`` (the reason, '' if none; the state was kept) and which
    actuator limits were active (any surface)."""

    departed: str = ""
    position_limited: bool = False
    rate_limited: bool = False


class SampledPlant:
    """The linear aircraft at one velocity, sampled at ``dt`` s, with its state.

    ``x`` (states in ``states`` order), ``v_held`` (the inputs of the last step, ``INPUTS``
    order) and the step counter ``k`` change only through ``step``. ``relinearize`` changes the
    velocity and keeps the state. ``limits`` None: surfaces pass unchanged.
    """

    def __init__(self, velocity_ft_s: float, dt: float, *, flexible: bool = True,
                 x0: np.ndarray | None = None, limits: ActuatorLimits | None = None,
                 bounds: DepartureBounds | None = None, aircraft: Aircraft | None = None,
                 parameters: ModelParameters | None = None) -> None:
        if not (np.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be positive and finite (s), got {dt!r}")
        self.dt = dt
        self.flexible = flexible
        self.aircraft, self.parameters = aircraft, parameters
        self.relinearize(velocity_ft_s)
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
        """The surfaces applied over the last step, rad (``SURFACES`` order)."""
        return self.v_held[SURFACE_COLUMNS]

    def step(self, surfaces: np.ndarray, gust_ft_s: float) -> StepOutcome:
        """Hold ``surfaces`` (rad, ``SURFACES`` order; through the limits) and ``gust_ft_s``
        over [t_k, t_k+1) and advance to k + 1, unless the next state departs."""
        v = np.empty(len(INPUTS))
        v[SURFACE_COLUMNS] = surfaces
        v[GUST_COLUMN] = gust_ft_s
        position_limited = rate_limited = False
        if self.limits is not None:
            result = apply_limits(v[SURFACE_COLUMNS], self.v_held[SURFACE_COLUMNS], self.dt,
                                  self.limits)
            v[SURFACE_COLUMNS] = result.applied
            position_limited = bool(result.position_limited.any())
            rate_limited = bool(result.rate_limited.any())
        x_next = self.Ad @ self.x + self.Bd @ v
        reason = departure(self.states, x_next, self.bounds)
        if reason is not None:
            return StepOutcome(reason, position_limited, rate_limited)
        self.x = x_next
        self.v_held = v
        self.k += 1
        return StepOutcome("", position_limited, rate_limited)
