"""Exact zero-order-hold discretization and stepping of the linear plant.

With inputs held constant over a step of dt seconds, x[k+1] = Ad x[k] + Bd u[k] exactly,
where [[Ad, Bd], [0, I]] = expm([[A, B], [0, 0]] dt).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg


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


def step(Ad: np.ndarray, Bd: np.ndarray, x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """State after one step: Ad x + Bd u (u = inputs held over the step, plant's order)."""
    return Ad @ x + Bd @ u
