"""Pilot stick commands as functions of simulation time (no ROS).

The stick deflection is taken as the commanded pitch rate theta_c (rad/s, positive nose-up),
as in the paper's Eq. (3) with the sign corrected to the stable form (the paper prints +1/tau_n):

    d(delta_s)/dt = -delta_s / tau_n + v,

``v`` zero-mean Gaussian white noise. ``variance`` V is the stationary variance of delta_s
(the paper's Table 6: V = 0.061 (rad/s)^2), so the intensity of v is ``2 V / tau_n``. Both V
and tau_n are arguments (the tau_n the SAS is designed for is the fitted
``stick_time_constant`` of fsw_plant's model parameters). Sampled every dt the process is
exactly ``delta_s[k+1] = a_d delta_s[k] + e[k]``, ``a_d = exp(-dt / tau_n)``,
``e[k] ~ N(0, V (1 - a_d^2))``, started from N(0, V) so it is stationary from k = 0. Samples
are indexed by k (time k dt) and drawn from a seeded ``numpy.random.Generator``.

Deterministic commands: a step and a doublet (rad/s), functions of simulation time.
"""

from __future__ import annotations

import math

import numpy as np

from fsw_gust.gusts import EDGE_TOLERANCE_S
from fsw_gust.noise import LinearGaussianSequence


def gauss_markov_coefficients(dt: float, variance: float, tau: float) -> tuple[float, float]:
    """``(a_d, noise variance)`` of the exact discrete first-order Gauss-Markov process.

    Args:
        dt: sample interval, s (> 0).
        variance: stationary variance V.
        tau: correlation time tau_n, s (> 0).

    Returns:
        ``a_d = exp(-dt / tau)`` and ``V (1 - a_d^2)``.
    """
    if dt <= 0.0 or tau <= 0.0 or variance < 0.0:
        raise ValueError(f"need dt > 0, tau > 0, variance >= 0; got {dt}, {tau}, {variance}")
    a_d = math.exp(-dt / tau)
    return a_d, variance * (1.0 - a_d * a_d)


def stick_noise_sequence(
    dt: float, *, variance: float, tau: float, seed: int = 0
) -> LinearGaussianSequence:
    """Seeded Gauss-Markov stick samples (rad/s) indexed by k (time k dt)."""
    a_d, q = gauss_markov_coefficients(dt, variance, tau)
    return LinearGaussianSequence(
        phi=np.array([[a_d]]),
        noise_factor=np.array([[math.sqrt(q)]]),
        initial_factor=np.array([[math.sqrt(variance)]]),
        c=np.array([1.0]),
        seed=int(seed),
    )


def stick_noise(
    count: int,
    dt: float,
    *,
    variance: float,
    tau: float,
    seed: int = 0,
) -> np.ndarray:
    """Samples k = 0 .. count-1 of the stationary Gauss-Markov stick command, rad/s."""
    return stick_noise_sequence(dt, variance=variance, tau=tau, seed=seed).samples(count)


def step_command(t, amplitude: float, start: float) -> np.ndarray:
    """``amplitude`` (rad/s) from ``start`` on (1 ns edge tolerance), 0 before."""
    t = np.asarray(t, dtype=float)
    return np.where(t >= start - EDGE_TOLERANCE_S, float(amplitude), 0.0)


def doublet_command(t, amplitude: float, start: float, width: float) -> np.ndarray:
    """``+amplitude`` on [start, start + width), ``-amplitude`` on [start + width, start + 2 width).

    Zero elsewhere; ``width`` (s, > 0) is the duration of each half.
    """
    if width <= 0.0:
        raise ValueError(f"doublet half-width must be positive, got {width}")
    t = np.asarray(t, dtype=float)
    first = (t >= start - EDGE_TOLERANCE_S) & (t < start + width - EDGE_TOLERANCE_S)
    second = (t >= start + width - EDGE_TOLERANCE_S) & (t < start + 2 * width - EDGE_TOLERANCE_S)
    return np.where(first, float(amplitude), 0.0) - np.where(second, float(amplitude), 0.0)
