"""Exact sampling of linear systems driven by continuous white noise (no ROS).

A continuous linear system ``dx/dt = A x + B n(t)``, ``y = C x``, driven by zero-mean Gaussian
white noise ``n`` of unit intensity (``E[n(t) n(t+tau)^T] = I delta(tau)``), sampled every
``dt`` seconds, is *exactly* the discrete system

    x[k+1] = Phi x[k] + w[k],   Phi = expm(A dt),   w[k] ~ N(0, Qd),
    Qd = integral_0^dt expm(A s) B B^T expm(A^T s) ds,

with independent ``w[k]`` (Van Loan's method computes Phi and Qd together). Started from the
stationary covariance ``P`` (``A P + P A^T + B B^T = 0``), the samples ``y[k] = C x[k]`` have
exactly the variance and autocorrelation of the continuous stationary process at the sample
times; no Euler or bandwidth approximation is involved.

``LinearGaussianSequence`` draws these samples from a seeded ``numpy.random.Generator`` and
indexes them by the sample number ``k`` (time ``k dt``), so a run is reproducible from its seed
and a node can ask for sample ``k`` in any order.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


def discretize_stochastic(
    a: np.ndarray, b: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order discretization of ``dx/dt = A x + B n`` with unit-intensity white noise.

    Args:
        a: (n, n) state matrix, 1/s.
        b: (n, m) noise input matrix.
        dt: sample interval, s (> 0).

    Returns:
        ``(Phi, Qd)``: the (n, n) transition matrix ``expm(A dt)`` and the (n, n) covariance of
        the discrete noise added over one interval (Van Loan 1978).
    """
    a = np.atleast_2d(np.asarray(a, dtype=float))
    b = np.asarray(b, dtype=float).reshape(a.shape[0], -1)
    if dt <= 0.0:
        raise ValueError(f"dt must be positive, got {dt}")
    n = a.shape[0]
    m = np.zeros((2 * n, 2 * n))
    m[:n, :n] = -a
    m[:n, n:] = b @ b.T
    m[n:, n:] = a.T
    import scipy.linalg  # on first use: the stick needs numpy only and imports in < 0.3 s

    e = scipy.linalg.expm(m * dt)
    phi = e[n:, n:].T
    qd = phi @ e[:n, n:]
    return phi, 0.5 * (qd + qd.T)


def stationary_covariance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Stationary covariance P of ``dx/dt = A x + B n`` (A stable): A P + P A^T + B B^T = 0."""
    a = np.atleast_2d(np.asarray(a, dtype=float))
    b = np.asarray(b, dtype=float).reshape(a.shape[0], -1)
    import scipy.linalg  # on first use (see discretize_stochastic)

    p = scipy.linalg.solve_continuous_lyapunov(a, -b @ b.T)
    return 0.5 * (p + p.T)


def _factor(cov: np.ndarray) -> np.ndarray:
    """A matrix L with L L^T = cov for a symmetric positive semi-definite cov."""
    w, v = np.linalg.eigh(cov)
    return v * np.sqrt(np.clip(w, 0.0, None))


@dataclass
class LinearGaussianSequence:
    """Samples ``y[k] = C x[k]`` of an exactly discretized white-noise-driven linear system.

    Sample ``k`` belongs to time ``k * dt``. The state starts from the stationary distribution,
    then ``x[k+1] = Phi x[k] + w[k]``; the initial state and then one ``w[k]`` per step are drawn,
    in that order, from ``numpy.random.default_rng(seed)``, so ``sample(k)`` and ``samples(n)``
    give the same numbers for the same seed however they are called.

    Attributes:
        phi: (n, n) transition matrix over one sample interval.
        noise_factor: (n, n) factor L of the per-step noise covariance (Qd = L L^T).
        initial_factor: (n, n) factor of the initial (stationary) covariance.
        c: (n,) output row.
        seed: seed of the generator.
    """

    phi: np.ndarray
    noise_factor: np.ndarray
    initial_factor: np.ndarray
    c: np.ndarray
    seed: int
    _rng: np.random.Generator = field(init=False, repr=False)
    _x: np.ndarray = field(init=False, repr=False)
    _k: int = field(init=False, repr=False)

    @classmethod
    def from_continuous(
        cls, a: np.ndarray, b: np.ndarray, c: np.ndarray, dt: float, seed: int
    ) -> LinearGaussianSequence:
        """Build from the continuous system (A, B, C) driven by unit-intensity white noise."""
        phi, qd = discretize_stochastic(a, b, dt)
        p = stationary_covariance(a, b)
        return cls(phi, _factor(qd), _factor(p), np.asarray(c, dtype=float).ravel(), int(seed))

    def __post_init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        """Restart the sequence at sample 0 (the same numbers come out again)."""
        self._rng = np.random.default_rng(self.seed)
        self._x = self.initial_factor @ self._rng.standard_normal(self.phi.shape[0])
        self._k = 0

    def sample(self, k: int) -> float:
        """Sample ``k`` (time ``k dt``); going back in k replays the sequence from its seed."""
        if k < 0:
            raise ValueError(f"sample index must be >= 0, got {k}")
        if k < self._k:
            self.reset()
        n = self.phi.shape[0]
        while self._k < k:
            self._x = self.phi @ self._x + self.noise_factor @ self._rng.standard_normal(n)
            self._k += 1
        return float(self.c @ self._x)

    def samples(self, count: int) -> np.ndarray:
        """Samples 0 .. count-1 as an array (restarts the sequence)."""
        self.reset()
        out = np.empty(count)
        for k in range(count):
            out[k] = self.sample(k)
        return out
