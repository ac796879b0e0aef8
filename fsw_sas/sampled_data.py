"""The sampled-data SAS: the output-feedback law flown at discrete instants t_k = k dt.

Sampling convention of the graph (the plant node and the offline recursion below share it):
at t_k the plant measures ``y_k = C x_k + D v_{k-1}``, where ``v_{k-1}`` = (surfaces, gust)
still held from the previous step; the SAS answers ``u_k`` from ``y_k``; the plant then holds
``v_k = (u_k, w_k)`` over [t_k, t_k+1): ``x_{k+1} = Ad x_k + Bd v_k`` (exact ZOH).

The continuous law ``u = G_y y + G_c theta_c`` with ``y = C x + D_s u + ...`` is an algebraic
loop. Sampled naively (``u_k = G_y y_k``) the feedthrough acts one sample late and gives the
recursion ``u_k = G_y D_s u_{k-1} + ...``, which diverges at the Nyquist frequency whenever
the spectral radius of ``G_y D_s`` exceeds 1: it is about 4 for the paper's rigid design
(n_z sees the canard directly) and about 3 for the flexible design, at any dt. The SAS
therefore removes the held-surface feedthrough with its design model ``D_m`` and solves the
loop for the new command, ``u_k = G_y (y_k - D_m u_{k-1} + D_m u_k) + G_c theta_c``:

    u_k = K_y y_k + K_u u_{k-1} + K_c theta_c,
    K_y = (I - G_y D_m)^-1 G_y,  K_u = -K_y D_m,  K_c = (I - G_y D_m)^-1 G_c.

With ``D_m`` equal to the plant's surface feedthrough this is the continuous law exactly at the
sampling instants (the gust feedthrough still acts one sample late); ``D_m = 0`` is the naive law.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DiscreteLaw:
    """u_k = K_y y_k + K_u u_{k-1} + K_c theta_c (rad of surface; y in the paper's units)."""

    K_y: np.ndarray
    K_u: np.ndarray
    K_c: np.ndarray

    def command(self, y: np.ndarray, u_prev: np.ndarray, theta_c: float) -> np.ndarray:
        """Surface command u_k (rad) from y_k, the held u_{k-1} (rad) and theta_c (rad/s)."""
        return self.K_y @ y + self.K_u @ u_prev + self.K_c * theta_c


def discrete_law(G_y: np.ndarray, G_thetac: np.ndarray, feedthrough: np.ndarray) -> DiscreteLaw:
    """The sampled law of ``G_y`` (surfaces x measurements), ``G_thetac`` (surfaces) and the
    design model's surface feedthrough ``feedthrough`` (measurements x surfaces; zeros = naive).

    Raises ValueError when I - G_y D_m is singular.
    """
    G_y = np.atleast_2d(np.asarray(G_y, dtype=float))
    D_m = np.asarray(feedthrough, dtype=float).reshape(G_y.shape[1], G_y.shape[0])
    loop = np.eye(G_y.shape[0]) - G_y @ D_m
    if np.linalg.cond(loop) > 1e12:
        raise ValueError("I - G_y D is singular: the sampled algebraic loop has no solution")
    K_y = np.linalg.solve(loop, G_y)
    K_c = np.linalg.solve(loop, np.asarray(G_thetac, dtype=float))
    return DiscreteLaw(K_y=K_y, K_u=-K_y @ D_m, K_c=K_c)


@dataclass(frozen=True)
class SampledResponse:
    """Histories at t_k = k dt, k = 0..N: states x_k, measurements y_k, commands u_k."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    u: np.ndarray


def plant_step(Ad: np.ndarray, Bd: np.ndarray, x: np.ndarray, v: np.ndarray) -> np.ndarray:
    """x_{k+1} = Ad x_k + Bd v_k with v_k = (inputs in the plant's order) held over the step."""
    return Ad @ x + Bd @ v


def measure(C: np.ndarray, D: np.ndarray, x: np.ndarray, v_held: np.ndarray) -> np.ndarray:
    """y_k = C x_k + D v_{k-1}: all plant outputs with the inputs still held from step k-1."""
    return C @ x + D @ v_held


def simulate(Ad: np.ndarray, Bd: np.ndarray, C: np.ndarray, D: np.ndarray, law: DiscreteLaw,
             measurement_rows: list[int], surface_columns: list[int], x0: np.ndarray,
             disturbance: np.ndarray, theta_c: np.ndarray, dt: float) -> SampledResponse:
    """Offline closed loop with the graph's sampling convention over N = len(theta_c) steps.

    ``disturbance`` (N, n_inputs) holds the non-surface inputs per step in the plant's input
    order (surface columns are overwritten by the law); ``theta_c`` (N,) rad/s.
    """
    n_steps = len(theta_c)
    x = np.asarray(x0, dtype=float).copy()
    v = np.zeros(Bd.shape[1])
    xs, ys, us = [x], [], []
    for k in range(n_steps):
        y = measure(C, D, x, v)
        u = law.command(y[measurement_rows], v[surface_columns], float(theta_c[k]))
        v = np.asarray(disturbance[k], dtype=float).copy()
        v[surface_columns] = u
        x = plant_step(Ad, Bd, x, v)
        xs.append(x)
        ys.append(y)
        us.append(u)
    return SampledResponse(t=dt * np.arange(n_steps + 1), x=np.array(xs), y=np.array(ys),
                           u=np.array(us))
