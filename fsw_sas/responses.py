"""Closed-loop responses to the paper's sharp vertical gust (Figs. 4, 5, 12, 13).

``sharp_gust_response`` is the paper's case: a sharp-edged gust, the aircraft entering air
that rises at 8.73 ft/s. Relative to that air only the angle of attack changes, so the
response is the free response from alpha(0) = 8.73/U (alpha relative to the air). Through the
model's gust input it is a step of 8.73 ft/s; for any output-feedback loop on the inertial
measurements (u0, n_z, theta, q, Z_T, Z_T_dot) the step gives the same q within 0.5 % (the
only difference is the lift-tilt term g/U alpha of the u0 row; tested).

``gust_response`` is an impulse of gust velocity of area ``amplitude * duration`` (ft):
for x_dot = A x + b_w w an impulse at t = 0 is exactly the initial condition x(0+) = b_w area
followed by the free response. (A one-sample impulse through control.forced_response would be
interpolated linearly and give half the response.) The Dirac part of any direct feedthrough of
the gust into the outputs is not represented; the returned signals are states.

Both use the exact transition matrix expm(A dt) on a uniform time grid.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg

from fsw_plant.paper import SHARP_GUST_FT_S


@dataclass(frozen=True)
class GustResponse:
    """State histories after the gust: ``time`` (N,) s, ``states`` (N, n) named ``names``.

    ``q`` (rad/s), ``alpha`` (rad) and ``Z_T`` (1, positive tip-down; None on a rigid
    model) are views of the corresponding state columns.
    """

    time: np.ndarray
    states: np.ndarray
    names: tuple[str, ...]

    def state(self, name: str) -> np.ndarray:
        return self.states[:, self.names.index(name)]

    @property
    def q(self) -> np.ndarray:
        return self.state("q")

    @property
    def alpha(self) -> np.ndarray:
        return self.state("alpha")

    @property
    def Z_T(self) -> np.ndarray | None:  # noqa: N802 (the paper's symbol)
        return self.state("Z_T") if "Z_T" in self.names else None


def free_response(A: np.ndarray, x0: np.ndarray, dt: float, steps: int) -> np.ndarray:
    """x(k dt) = expm(A k dt) x0 for k = 0..steps, shape (steps + 1, n)."""
    if not np.isfinite(dt) or dt <= 0.0:
        raise ValueError(f"dt must be positive and finite (s), got {dt!r}")
    phi = scipy.linalg.expm(np.asarray(A, dtype=float) * dt)
    x = np.empty((steps + 1, len(x0)))
    x[0] = x0
    for k in range(steps):
        x[k + 1] = phi @ x[k]
    return x


def sharp_gust_response(loop: control.StateSpace, velocity: float, *,
                        amplitude: float = SHARP_GUST_FT_S, t_final: float = 3.0,
                        dt: float = 0.001) -> GustResponse:
    """Response of ``loop`` to the paper's sharp-edged gust of ``amplitude`` ft/s (up) at
    ``velocity`` ft/s, relative to the rising air: the free response from
    alpha(0) = amplitude / velocity rad, every other state 0.

    A step gust w through the gust input gives the same q, theta, n_z and elastic states, and
    a kinematic alpha smaller by w / U (the air-relative alpha is the one returned here).
    """
    if not np.isfinite(velocity) or velocity <= 0.0:
        raise ValueError(f"velocity must be positive and finite (ft/s), got {velocity!r}")
    states = tuple(loop.state_labels)
    x0 = np.zeros(len(states))
    x0[states.index("alpha")] = amplitude / velocity
    steps = round(t_final / dt)
    return GustResponse(time=dt * np.arange(steps + 1),
                        states=free_response(loop.A, x0, dt, steps), names=states)


def gust_response(loop: control.StateSpace, *, amplitude: float = SHARP_GUST_FT_S,
                  duration: float = 1.0, t_final: float = 3.0,
                  dt: float = 0.001) -> GustResponse:
    """Response of ``loop`` (inputs include 'gust', ft/s) to the impulsive gust of area
    ``amplitude`` (ft/s) * ``duration`` (s), over 0..``t_final`` s every ``dt`` s.
    """
    if "gust" not in loop.input_labels:
        raise ValueError("the loop has no input named 'gust'")
    steps = round(t_final / dt)
    x0 = loop.B[:, loop.input_labels.index("gust")] * (amplitude * duration)
    x = free_response(loop.A, x0, dt, steps)
    return GustResponse(time=dt * np.arange(steps + 1), states=x,
                        names=tuple(loop.state_labels))
