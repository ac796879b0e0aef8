"""Robustness margins at the actuator inputs, continuous and sampled-data, batched.

The loop is broken at the plant input (the surface deflections, rad). With the paper's law
u = G_y y (u = +G y, positive feedback) and the plant y = P(s) v from the applied surfaces v,
the loop transfer in the negative-feedback convention of python-control is L = -K P, and the
input sensitivity S = (I + L)^-1 maps a disturbance d added at the input (v = u + d) to v.

**Continuous law** (Eqs. 9/12): K = G_y, P(s) = C (sI - A)^-1 B + D. Its return difference is

    I + L = I - G_y D - G_y C (sI - A)^-1 B = (I - G_y D) (I - K_x (sI - A)^-1 B),

K_x = (I - G_y D)^-1 G_y C. At the design point K_x = G_x (Eq. 8), so the output-feedback return
difference is the LQR's times the constant matrix I - G_y D: S_of = S_lqr (I - G_y D)^-1. The
LQR guarantees (Kalman's inequality: -6 dB..inf, +-60 deg loop at a time; balanced disk margin
>= 2/3) belong to S_lqr, not to S_of, which also never rolls off: L(inf) = -G_y D.

**Sampled law** of the graph (fsw_sas.control_law): y_k = C x_k + D v_{k-1},
u_k = K_y y_k + K_u u_{k-1}, K_y = (I - G_y D_m)^-1 G_y, K_u = -K_y D_m. With
P_d(z) = C (zI - Ad)^-1 Bd + D z^-1 and K(z) = (I - K_u z^-1)^-1 K_y, L = -K(z) P_d(z), and
for D_m = D

    I + L = (I + K_y D z^-1)^-1 (I - K_x (zI - Ad)^-1 Bd):

the feedthrough factor is no longer constant. It equals I - G_y D at z = 1 and
(I - K_y D)^-1 at the Nyquist frequency (z = -1), so the sampled loop keeps a margin limit of
its own at any dt: the compensation subtracts D times the *commanded* surface while the plant
measures D times the *applied* one.

**Margins.** Loop at a time (one input broken, the others closed; the loop seen there is
L_i = 1/S_ii - 1) and multiloop (all inputs perturbed at once). Disk margins use the
balanced skew (sigma = 0, python-control's ``disk_margins`` default): alpha = 1/max_w |S_ii -
1/2| loop at a time and 1/max_w mu(S - I/2) multiloop (complex diagonal uncertainty; for two
inputs the D-scaled upper bound has a closed form and is exact, since two full blocks satisfy
2S + F <= 3). A disk margin alpha guarantees simultaneous gain (2 - alpha)/(2 + alpha) ..
(2 + alpha)/(2 - alpha) and phase +-2 atan(alpha/2). Classical margins of each L_i: the
nearest critical gains above and below 1 (real-axis crossings, including w = 0 and w = inf or
the Nyquist frequency) and the phase margin at the unit-circle crossings; the continuous
delay margin is min over crossovers of (phase to -180 deg) / w_c, and 0 when |L_i(inf)| >= 1
(a neutral loop: any delay makes it unstable). Every margin of an unstable nominal loop is 0.

Frequency responses of stacked systems (..., N) are evaluated through the eigen-decomposition
of each A (one stacked np.linalg.eig), falling back to dense solves where the eigenvector
matrix is ill-conditioned; the peaks of |S - 1/2| are refined on local grids around the coarse
maximum. Frequencies in rad/s, gains in dB, phases in degrees, times in s.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.linalg

#: MIL-F-9490D: the usual 6 dB gain and 45 deg phase margin of a flight-control loop.
REQUIRED_GAIN_MARGIN_DB = 6.0
REQUIRED_PHASE_MARGIN_DEG = 45.0
#: Eigenvector matrices worse conditioned than this are solved densely instead.
MAX_MODAL_CONDITION = 1e8
#: Continuous grid (rad/s): 0, then log-spaced over these decades, then infinity.
CONTINUOUS_DECADES = (-3.0, 4.0)
#: Sampled grid: 0, then log-spaced from this (rad/s) to the Nyquist frequency pi/dt.
SAMPLED_LOWEST = 1e-3
DEFAULT_POINTS = 500
#: Local grid points per refinement pass around the coarse peak, and passes.
REFINE_POINTS = 17
REFINE_PASSES = 3


def disk_alpha_for(gain_db: float, phase_deg: float) -> float:
    """Smallest balanced disk margin whose disk-based gain and phase margins reach both."""
    k = 10.0 ** (gain_db / 20.0)
    return max(2.0 * (k - 1.0) / (k + 1.0), 2.0 * math.tan(math.radians(phase_deg) / 2.0))


#: The balanced disk margin that meets both MIL-F-9490D figures (the phase binds: 0.828).
REQUIRED_DISK_MARGIN = disk_alpha_for(REQUIRED_GAIN_MARGIN_DB, REQUIRED_PHASE_MARGIN_DEG)


def disk_gain_phase(alpha) -> tuple[np.ndarray, np.ndarray]:
    """(gain margin dB, phase margin deg) of balanced disk margins ``alpha`` (any shape).

    Gain (2 + alpha)/(2 - alpha) as dB (inf for alpha >= 2), phase 2 atan(alpha/2); the same
    formulas as python-control's ``disk_margins`` with skew 0 (which caps the phase at 90 deg
    once alpha >= 2).
    """
    a = np.asarray(alpha, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        gain = np.where(a < 2.0, 20.0 * np.log10((2.0 + a) / (2.0 - a)), np.inf)
    return gain, np.degrees(2.0 * np.arctan(a / 2.0))


def frequency_grid(dt: float | None = None, points: int = DEFAULT_POINTS) -> np.ndarray:
    """The analysis grid (rad/s): continuous [0, log-spaced, inf]; sampled [0, .., pi/dt]."""
    if dt is None:
        lo, hi = CONTINUOUS_DECADES
        return np.concatenate([[0.0], np.logspace(lo, hi, points - 2), [np.inf]])
    _check_dt(dt)
    nyquist = math.pi / dt
    inner = np.logspace(math.log10(SAMPLED_LOWEST), math.log10(nyquist), points - 1)
    inner[-1] = nyquist
    return np.concatenate([[0.0], inner])


def _check_dt(dt: float) -> None:
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt must be positive and finite (s), got {dt!r}")


def _phi(lam: np.ndarray, h: float) -> np.ndarray:
    """(exp(lam h) - 1) / lam, with the limit h at lam = 0."""
    small = np.abs(lam) * h < 1e-8
    safe = np.where(small, 1.0, lam)
    return np.where(small, h * (1.0 + 0.5 * lam * h), np.expm1(lam * h) / safe)


@dataclass(frozen=True)
class Sampling:
    """Sample time ``dt`` (s) and the pure delay ``delay`` (s, >= 0) at the plant input."""

    dt: float | None = None
    delay: float = 0.0

    def __post_init__(self) -> None:
        if self.dt is not None:
            _check_dt(self.dt)
        if not (math.isfinite(self.delay) and self.delay >= 0.0):
            raise ValueError(f"delay must be finite and >= 0 (s), got {self.delay!r}")

    @property
    def steps(self) -> tuple[int, float]:
        """(d, eps): delay = d dt + eps with 0 <= eps < dt (sampled only)."""
        d = math.floor(self.delay / self.dt + 1e-9)
        return d, max(self.delay - d * self.dt, 0.0)


def frequency_response(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray,
                       omega: np.ndarray, sampling: Sampling = Sampling(),
                       left: np.ndarray | None = None) -> np.ndarray:
    """``left`` @ P at every frequency of every stacked system: shape (N, W, r, m).

    A (N, n, n), B (N, n, m), C (N, p, n), D (N, p, m), ``left`` (N, r, p) (None: identity),
    omega (W,) or (N, W) rad/s. Continuous: P = (C (sI - A)^-1 B + D) exp(-s delay), s = j w
    (w = inf gives D; only without delay). Sampled at dt with the graph's convention and the
    input delay delay = d dt + eps: x_{k+1} = Ad x_k + B0 v_{k-d} + B1 v_{k-d-1},
    y_k = C x_k + D v_{k-d-1}, so P = C (zI - Ad)^-1 (B0 z^-d + B1 z^-d-1) + D z^-d-1 with
    z = exp(j w dt), B0 = int_0^(dt-eps) e^(A s) ds B, B1 = e^(A (dt-eps)) int_0^eps e^(A s) ds B.
    """
    A, B, C, D = (np.asarray(x, dtype=float) for x in (A, B, C, D))
    N = A.shape[0]
    left = np.broadcast_to(np.eye(C.shape[1]), (N, C.shape[1], C.shape[1])) if left is None \
        else np.asarray(left, dtype=float)
    omega = np.broadcast_to(np.asarray(omega, dtype=float), (N, np.shape(omega)[-1]))
    if sampling.dt is None and sampling.delay > 0.0 and np.isinf(omega).any():
        raise ValueError("a delayed continuous loop has no response at w = inf")
    lam, V = np.linalg.eig(A)
    Vinv = np.linalg.inv(V)
    cond = np.linalg.norm(V, axis=(1, 2)) * np.linalg.norm(Vinv, axis=(1, 2))
    poor = ~(cond <= MAX_MODAL_CONDITION)
    LC = left @ C
    LCV = LC @ V
    VinvB = Vinv @ B
    LD = left @ D
    out = np.empty((N, omega.shape[1], left.shape[1], B.shape[2]), dtype=complex)
    for start in range(0, N, 128):
        sl = slice(start, min(start + 128, N))
        weights, feed = _modal_weights(lam[sl], omega[sl], sampling)
        out[sl] = (LCV[sl][:, None] * weights[:, :, None, :]) @ VinvB[sl][:, None] \
            + feed[:, :, None, None] * LD[sl][:, None]
    for i in np.flatnonzero(poor):
        out[i] = _dense_response(A[i], B[i], LC[i], LD[i], omega[i], sampling)
    return out


def _modal_weights(lam: np.ndarray, omega: np.ndarray,
                   sampling: Sampling) -> tuple[np.ndarray, np.ndarray]:
    """Per-mode resolvent weights (N, W, n) and the feedthrough factor (N, W)."""
    if sampling.dt is None:
        s = 1j * np.where(np.isinf(omega), 0.0, omega)
        delay = np.exp(-s * sampling.delay)
        with np.errstate(divide="ignore", invalid="ignore"):
            weights = delay[..., None] / (s[..., None] - lam[:, None, :])
        weights = np.where(np.isinf(omega)[..., None], 0.0, weights)
        return weights, delay
    dt = sampling.dt
    d, eps = sampling.steps
    z = np.exp(1j * omega * dt)
    zl = lam[:, None, :]
    b0 = _phi(zl, dt - eps)
    b1 = np.exp(zl * (dt - eps)) * _phi(zl, eps) if eps > 0.0 else 0.0
    zd = (z ** -d)[..., None]
    weights = (b0 * zd + b1 * zd / z[..., None]) / (z[..., None] - np.exp(zl * dt))
    return weights, z ** (-d - 1)


def _dense_response(A, B, LC, LD, omega, sampling: Sampling) -> np.ndarray:
    """One system's response by dense solves (the ill-conditioned fallback)."""
    n = A.shape[0]
    if sampling.dt is None:
        finite = np.isfinite(omega)
        s = 1j * np.where(finite, omega, 0.0)
        res = np.linalg.solve(s[:, None, None] * np.eye(n) - A, B)
        delay = np.exp(-s * sampling.delay)
        out = delay[:, None, None] * (LC @ res + LD)
        out[~finite] = LD
        return out
    dt = sampling.dt
    d, eps = sampling.steps
    m = B.shape[1]

    def zoh(h: float) -> tuple[np.ndarray, np.ndarray]:
        aug = np.zeros((n + m, n + m))
        aug[:n, :n], aug[:n, n:] = A, B
        phi = scipy.linalg.expm(aug * h)
        return phi[:n, :n], phi[:n, n:]

    Ad, _ = zoh(dt)
    Ah, B0 = zoh(dt - eps)
    B1 = Ah @ zoh(eps)[1] if eps > 0.0 else np.zeros_like(B)
    z = np.exp(1j * omega * dt)
    rhs = B0 * (z ** -d)[:, None, None] + B1 * (z ** (-d - 1))[:, None, None]
    res = np.linalg.solve(z[:, None, None] * np.eye(n) - Ad, rhs)
    return LC @ res + LD * (z ** (-d - 1))[:, None, None]


def mu_upper(M: np.ndarray) -> np.ndarray:
    """Upper bound of mu of M (..., m, m) for complex diagonal (1x1) blocks, m in (1, 2).

    For m = 2, min over d of sigma_max(D M D^-1), D = diag(d, 1), in closed form: with
    F = |a|^2 + |e|^2 + 2 |b c|, sigma^2 = (F + sqrt(F^2 - 4 |det M|^2)) / 2 (exact mu for
    two blocks).
    """
    M = np.asarray(M)
    m = M.shape[-1]
    if m == 1:
        return np.abs(M[..., 0, 0])
    if m != 2:
        raise ValueError(f"mu_upper handles 1 or 2 inputs, got {m}")
    a, b, c, e = M[..., 0, 0], M[..., 0, 1], M[..., 1, 0], M[..., 1, 1]
    F = np.abs(a) ** 2 + np.abs(e) ** 2 + 2.0 * np.abs(b * c)
    det2 = np.abs(a * e - b * c) ** 2
    return np.sqrt(0.5 * (F + np.sqrt(np.maximum(F * F - 4.0 * det2, 0.0))))


def _inverse(M: np.ndarray) -> np.ndarray:
    """Inverse of stacked (..., m, m), m in (1, 2), in closed form (inf where singular)."""
    m = M.shape[-1]
    with np.errstate(divide="ignore", invalid="ignore"):
        if m == 1:
            return 1.0 / M
        if m == 2:
            inv_det = 1.0 / (M[..., 0, 0] * M[..., 1, 1] - M[..., 0, 1] * M[..., 1, 0])
            out = np.empty_like(M)
            out[..., 0, 0] = M[..., 1, 1] * inv_det
            out[..., 0, 1] = -M[..., 0, 1] * inv_det
            out[..., 1, 0] = -M[..., 1, 0] * inv_det
            out[..., 1, 1] = M[..., 0, 0] * inv_det
            return out
    return np.linalg.inv(M)


@dataclass(frozen=True)
class Margins:
    """Margins at the actuator inputs of N loops with inputs ``surfaces``.

    Loop at a time, shape (N, m): ``disk_margin`` (balanced alpha) at ``disk_frequency``;
    classical ``gain_margin_up_db`` (gain increase to the nearest instability, dB, inf if
    none), ``gain_margin_down_db`` (gain decrease, dB, inf if none), ``phase_margin_deg``
    (inf if |L_i| never crosses 1) at ``crossover_frequency``, ``delay_margin_s`` (continuous
    only; NaN for a sampled loop). Multiloop, shape (N,): ``multiloop_disk_margin`` at
    ``multiloop_frequency``. ``stable`` (N,): the nominal closed loop is stable (otherwise
    every margin is 0).
    """

    surfaces: tuple[str, ...]
    stable: np.ndarray
    disk_margin: np.ndarray
    disk_frequency: np.ndarray
    multiloop_disk_margin: np.ndarray
    multiloop_frequency: np.ndarray
    gain_margin_up_db: np.ndarray
    gain_margin_down_db: np.ndarray
    phase_margin_deg: np.ndarray
    crossover_frequency: np.ndarray
    delay_margin_s: np.ndarray

    @property
    def disk_gain_margin_db(self) -> np.ndarray:
        return disk_gain_phase(self.disk_margin)[0]

    @property
    def disk_phase_margin_deg(self) -> np.ndarray:
        return disk_gain_phase(self.disk_margin)[1]

    @property
    def multiloop_gain_margin_db(self) -> np.ndarray:
        return disk_gain_phase(self.multiloop_disk_margin)[0]

    @property
    def multiloop_phase_margin_deg(self) -> np.ndarray:
        return disk_gain_phase(self.multiloop_disk_margin)[1]

    @property
    def meets_classical(self) -> np.ndarray:
        """(N,) every loop keeps 6 dB both ways and 45 deg (classical, loop at a time)."""
        ok = ((self.gain_margin_up_db >= REQUIRED_GAIN_MARGIN_DB)
              & (self.gain_margin_down_db >= REQUIRED_GAIN_MARGIN_DB)
              & (self.phase_margin_deg >= REQUIRED_PHASE_MARGIN_DEG))
        return self.stable & ok.all(axis=-1)

    @property
    def meets_disk(self) -> np.ndarray:
        """(N,) the multiloop disk keeps 6 dB and 45 deg for all inputs at once."""
        return self.stable & (self.multiloop_disk_margin >= REQUIRED_DISK_MARGIN)

    def row(self, i: int) -> dict:
        """Loop ``i``'s margins as plain numbers (per surface, then multiloop)."""
        loops = {}
        for j, s in enumerate(self.surfaces):
            loops[s] = {
                "disk_margin": float(self.disk_margin[i, j]),
                "gain_margin_db": float(self.disk_gain_margin_db[i, j]),
                "phase_margin_deg": float(self.disk_phase_margin_deg[i, j]),
                "disk_frequency_rad_s": float(self.disk_frequency[i, j]),
                "classical": {
                    "gain_margin_up_db": float(self.gain_margin_up_db[i, j]),
                    "gain_margin_down_db": float(self.gain_margin_down_db[i, j]),
                    "phase_margin_deg": float(self.phase_margin_deg[i, j]),
                    "crossover_frequency_rad_s": float(self.crossover_frequency[i, j]),
                    "delay_margin_s": float(self.delay_margin_s[i, j]),
                },
            }
        return {
            "stable": bool(self.stable[i]),
            "loops": loops,
            "multiloop": {
                "disk_margin": float(self.multiloop_disk_margin[i]),
                "gain_margin_db": float(self.multiloop_gain_margin_db[i]),
                "phase_margin_deg": float(self.multiloop_phase_margin_deg[i]),
                "frequency_rad_s": float(self.multiloop_frequency[i]),
            },
            "meets_mil_f_9490d": {"classical": bool(self.meets_classical[i]),
                                  "disk": bool(self.meets_disk[i])},
        }


def _sensitivity_measures(S: np.ndarray) -> np.ndarray:
    """|S_ii - 1/2| for each loop, then mu(S - I/2): shape (..., m + 1)."""
    half = S - 0.5 * np.eye(S.shape[-1])
    loops = np.abs(np.diagonal(half, axis1=-2, axis2=-1))
    values = np.concatenate([loops, mu_upper(half)[..., None]], axis=-1)
    return np.where(np.isfinite(values), values, np.inf)


def _local_grids(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """REFINE_POINTS frequencies from lo to hi (any shape), as a new last axis."""
    return lo[..., None] + (hi - lo)[..., None] * np.linspace(0.0, 1.0, REFINE_POINTS)


def _peaks(evaluate: Callable[[np.ndarray], np.ndarray], omega: np.ndarray,
           S: np.ndarray, upper: float) -> tuple[np.ndarray, np.ndarray]:
    """Peak values (N, k) and their frequencies of the k = m + 1 sensitivity measures,
    refined on local grids around each coarse maximum (frequencies within [0, upper])."""
    values = _sensitivity_measures(S)
    N, _, k = values.shape
    idx = np.argmax(values, axis=1)
    best = np.take_along_axis(values, idx[:, None, :], axis=1)[:, 0]
    where = omega[idx]
    finite = omega[np.isfinite(omega)]
    pos = np.searchsorted(finite, np.minimum(where, finite[-1]))
    lo = finite[np.clip(pos - 1, 0, None)]
    hi = finite[np.clip(pos + 1, None, len(finite) - 1)]
    for _ in range(REFINE_PASSES):
        local = np.clip(_local_grids(lo, hi), 0.0, upper)                 # (N, k, P)
        vals = _sensitivity_measures(evaluate(local.reshape(N, -1)))
        vals = np.diagonal(vals.reshape(N, k, REFINE_POINTS, k), axis1=1, axis2=3)
        j = np.argmax(vals, axis=1)                                        # (N, k)
        cand = np.take_along_axis(vals, j[:, None, :], axis=1)[:, 0]
        w_cand = np.take_along_axis(np.swapaxes(local, 1, 2), j[:, None, :], axis=1)[:, 0]
        better = cand > best
        best = np.where(better, cand, best)
        where = np.where(better, w_cand, where)
        step = (hi - lo) / (REFINE_POINTS - 1)
        centre = np.where(np.isfinite(where), where, 0.5 * (lo + hi))
        lo, hi = np.maximum(centre - step, 0.0), np.minimum(centre + step, upper)
    return best, where


#: The four classical measures, in the order of ``_classical``'s results.
CLASSICAL_KINDS = ("gain_up", "gain_down", "phase", "delay")


def _classical(L: np.ndarray, omega: np.ndarray, real_ends: bool, continuous: bool
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Critical values of loop-at-a-time loops L (N, W, m) on grids omega (N, W, m).

    Returns (values (N, m, 4), interval index (N, m, 4) of the crossing that sets each value,
    -1 for an end point or none; crossover frequency (N, m) of the phase margin; and the
    crossing frequency (N, m, 4)). Values: the nearest critical gains above and below 1
    (as factors; inf / 0 if none), the phase margin (deg; inf if none) and the delay margin
    (s; continuous only). With ``real_ends`` the first and last points are real in exact
    arithmetic (w = 0, and w = inf or Nyquist) and count as real-axis points themselves.
    """
    N, W, m = L.shape
    if real_ends:
        L = L.copy()
        L[:, 0] = L[:, 0].real
        L[:, -1] = L[:, -1].real
    interval = np.broadcast_to(np.arange(W - 1)[None, :, None], (N, W - 1, m))

    def crossing(x):
        change = (x[:, 1:] > 0.0) != (x[:, :-1] > 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(change, x[:, :-1] / (x[:, :-1] - x[:, 1:]), 0.0)
        return change, t

    finite_w = np.where(np.isfinite(omega), omega, np.nan)
    change, t = crossing(L.imag)
    re = L.real[:, :-1] + t * (L.real[:, 1:] - L.real[:, :-1])
    w_re = finite_w[:, :-1] + t * (finite_w[:, 1:] - finite_w[:, :-1])
    real_pts = np.where(change, re, np.nan)
    where_pts = interval
    w_pts = w_re
    if real_ends:
        real_pts = np.concatenate([real_pts, L.real[:, [0, -1]]], axis=1)
        where_pts = np.concatenate([interval, np.full((N, 2, m), -1)], axis=1)
        w_pts = np.concatenate([w_re, omega[:, [0, -1]]], axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.where(real_pts < 0.0, -1.0 / real_pts, np.nan)
    up_all = np.where(k > 1.0, k, np.inf)
    down_all = np.where(k < 1.0, k, 0.0)
    i_up, i_down = np.argmin(up_all, axis=1), np.argmax(down_all, axis=1)

    change, t = crossing(np.abs(L) - 1.0)
    Lc = L[:, :-1] + t * (L[:, 1:] - L[:, :-1])
    wc = finite_w[:, :-1] + t * (finite_w[:, 1:] - finite_w[:, :-1])
    phase = np.angle(Lc)
    pm_all = np.where(change, 180.0 - np.degrees(np.abs(phase)), np.inf)
    i_pm = np.argmin(pm_all, axis=1)
    if continuous:
        with np.errstate(divide="ignore", invalid="ignore"):
            lag = np.mod(phase + np.pi, 2.0 * np.pi) / wc
        delay_all = np.where(change & (wc > 0.0), lag, np.inf)
    else:
        delay_all = np.full(pm_all.shape, np.nan)
    i_delay = np.argmin(np.where(np.isnan(delay_all), np.inf, delay_all), axis=1)

    def pick(a, i):
        return np.take_along_axis(a, i[:, None], axis=1)[:, 0]

    values = np.stack([pick(up_all, i_up), pick(down_all, i_down), pick(pm_all, i_pm),
                       pick(delay_all, i_delay)], axis=-1)
    index = np.stack([pick(where_pts, i_up), pick(where_pts, i_down),
                      np.where(np.isfinite(pick(pm_all, i_pm)), i_pm, -1),
                      np.where(np.isfinite(pick(delay_all, i_delay)), i_delay, -1)], axis=-1)
    index[..., 0] = np.where(np.isfinite(values[..., 0]), index[..., 0], -1)
    index[..., 1] = np.where(values[..., 1] > 0.0, index[..., 1], -1)
    freq = np.stack([pick(w_pts, i_up), pick(w_pts, i_down), pick(wc, i_pm),
                     pick(wc, i_delay)], axis=-1)
    return values, index, freq


def classical_margins(evaluate_loops: Callable[[np.ndarray], np.ndarray], omega: np.ndarray,
                      L: np.ndarray, continuous: bool) -> tuple[np.ndarray, ...]:
    """Loop-at-a-time classical margins (see the module doc), each (N, m): gain up (dB),
    gain down (dB), phase (deg), crossover frequency (rad/s), delay (s; NaN when sampled).

    L (N, W, m) are the loops L_i on the grid ``omega`` (W,); each crossing that sets a margin
    is refined on a local grid through ``evaluate_loops`` (frequencies (N, K) -> (N, K, m)).
    """
    N, W, m = L.shape
    grid = np.broadcast_to(np.asarray(omega, dtype=float)[None, :, None], (N, W, m))
    values, index, freq = _classical(L, grid, True, continuous)
    kinds = len(CLASSICAL_KINDS)
    i = np.clip(index, 0, W - 2)
    w_row = np.asarray(omega, dtype=float)
    lo, hi = w_row[i], w_row[i + 1]
    hi = np.where(np.isfinite(hi), hi, lo)
    local = _local_grids(lo, hi)                                        # (N, m, 4, P)
    loops = evaluate_loops(local.reshape(N, -1)).reshape(N, m, kinds, REFINE_POINTS, m)
    loops = np.moveaxis(np.diagonal(loops, axis1=1, axis2=4), -1, 1)   # (N, m, 4, P)
    for j in range(kinds):
        fine, _, fine_freq = _classical(np.swapaxes(loops[:, :, j], 1, 2),
                                        np.swapaxes(local[:, :, j], 1, 2), False, continuous)
        use = index[..., j] >= 0
        found = np.isfinite(fine[..., j]) & (fine[..., j] > 0.0)
        values[..., j] = np.where(use & found, fine[..., j], values[..., j])
        freq[..., j] = np.where(use & found, fine_freq[..., j], freq[..., j])
    with np.errstate(divide="ignore"):
        gm_up = 20.0 * np.log10(values[..., 0])
        gm_down = -20.0 * np.log10(values[..., 1])
    delay = values[..., 3]
    if continuous:
        delay = np.where(np.abs(L[:, -1]) >= 1.0, 0.0, delay)
    crossover = np.where(np.isfinite(values[..., 2]), freq[..., 2], np.nan)
    return gm_up, gm_down, values[..., 2], crossover, delay


def _loops(S: np.ndarray) -> np.ndarray:
    """Loop-at-a-time loops L_i = 1/S_ii - 1 (..., m) from input sensitivities S (..., m, m)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return 1.0 / np.diagonal(S, axis1=-2, axis2=-1) - 1.0


def loop_margins(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray,
                 G_y: np.ndarray, *, surfaces: tuple[str, ...],
                 feedthrough: np.ndarray | None = None, sampling: Sampling = Sampling(),
                 omega: np.ndarray | None = None) -> Margins:
    """Margins at the inputs of the output-feedback loops u = G_y y on stacked plants.

    A (N, n, n), B (N, n, m) the surfaces' columns, C (N, p, n) and D (N, p, m) the measured
    rows of the plant flown, G_y (N, m, p) (paper's sign). Continuous unless
    ``sampling.dt``; then ``feedthrough`` D_m (N, p, m) is the design model's surface
    feedthrough the sampled law compensates (fsw_sas.control_law), and a delay at the input
    may be given. State feedback is C = I, D = 0, G_y = G_x.
    """
    A, B, C, D = (np.asarray(x, dtype=float) for x in (A, B, C, D))
    N, _, m = B.shape
    G_y = np.broadcast_to(np.asarray(G_y, dtype=float), (N, m, C.shape[1]))
    dt = sampling.dt
    if omega is None:
        omega = frequency_grid(dt)
    omega = np.broadcast_to(np.asarray(omega, dtype=float), (N, len(omega)))
    eye = np.eye(m)
    if dt is None:
        loop = eye - G_y @ D
        K_x = np.linalg.solve(loop, G_y @ C)
        poles = np.linalg.eigvals(A + B @ K_x)
        stable = np.all(poles.real < 0.0, axis=1)

        def evaluate(w):
            return _inverse(eye + frequency_response(A, B, C, D, w, sampling, left=-G_y))
        upper = np.inf
    else:
        D_m = np.broadcast_to(np.asarray(feedthrough, dtype=float), (N, C.shape[1], m))
        K_y = np.linalg.solve(eye - G_y @ D_m, G_y)
        K_u = -K_y @ D_m
        stable = sampled_spectral_radius(A, B, C, D, K_y, K_u, sampling) < 1.0

        def evaluate(w):
            P = frequency_response(A, B, C, D, w, sampling, left=K_y)
            zinv = np.exp(-1j * w * dt)[..., None, None]
            return _inverse(eye - _inverse(eye - K_u[:, None] * zinv) @ P)
        upper = math.pi / dt
    S = evaluate(omega)
    peaks, where = _peaks(evaluate, omega[0], S, upper)
    with np.errstate(divide="ignore"):
        alpha = np.where(stable[:, None], 1.0 / peaks, 0.0)
    gm_up, gm_down, pm, wc, delay = classical_margins(
        lambda w: _loops(evaluate(w)), omega[0], _loops(S), dt is None)
    zero = ~stable[:, None]
    return Margins(
        surfaces=tuple(surfaces), stable=stable,
        disk_margin=alpha[:, :m], disk_frequency=where[:, :m],
        multiloop_disk_margin=alpha[:, m], multiloop_frequency=where[:, m],
        gain_margin_up_db=np.where(zero, 0.0, gm_up),
        gain_margin_down_db=np.where(zero, 0.0, gm_down),
        phase_margin_deg=np.where(zero, 0.0, pm),
        crossover_frequency=wc, delay_margin_s=np.where(zero, 0.0, delay))


def sampled_closed_loop(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray,
                        K_y: np.ndarray, K_u: np.ndarray, sampling: Sampling) -> np.ndarray:
    """Transition matrices F (N, n + m (d + 1), ...) of the sampled loops (graph convention).

    State (x_k, u_{k-1}, ..., u_{k-d-1}); the plant applies u_{k-d} over [t_k + eps, t_k+1)
    and u_{k-d-1} before; y_k = C x_k + D u_{k-d-1}; u_k = K_y y_k + K_u u_{k-1}.
    """
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    N, n, m = B.shape
    dt = sampling.dt
    d, eps = sampling.steps
    zoh = _zoh(A, B)
    Ad, _ = zoh(dt)
    Ah, B0 = zoh(dt - eps)
    B1 = Ah @ zoh(eps)[1] if eps > 0.0 else np.zeros_like(B)
    size = n + m * (d + 1)
    F = np.zeros((N, size, size))
    # u_k = K_y C x_k + K_y D u_{k-d-1} + K_u u_{k-1}, as a row over the state.
    H = np.zeros((N, m, size))
    H[:, :, :n] = K_y @ C
    H[:, :, n:n + m] += K_u
    H[:, :, n + m * d:] += K_y @ D
    # x_{k+1} = Ad x_k + B0 u_{k-d} + B1 u_{k-d-1}; u_{k-d} is u_k itself when d = 0.
    F[:, :n, :n] = Ad
    if d == 0:
        F[:, :n] += B0 @ H
    else:
        F[:, :n, n + m * (d - 1):n + m * d] += B0
    F[:, :n, n + m * d:] += B1
    F[:, n:n + m] = H
    for j in range(1, d + 1):
        F[:, n + m * j:n + m * (j + 1), n + m * (j - 1):n + m * j] = np.eye(m)
    return F


def _zoh(A: np.ndarray, B: np.ndarray) -> Callable[[float], tuple[np.ndarray, np.ndarray]]:
    """h -> (e^(A h), int_0^h e^(A s) ds B) for stacked A (N, n, n), B (N, n, m): through the
    eigen-decomposition, with scipy's expm where the eigenvectors are ill-conditioned."""
    lam, V = np.linalg.eig(A)
    Vinv = np.linalg.inv(V)
    cond = np.linalg.norm(V, axis=(1, 2)) * np.linalg.norm(Vinv, axis=(1, 2))
    poor = np.flatnonzero(~(cond <= MAX_MODAL_CONDITION))
    VinvB = Vinv @ B
    n, m = B.shape[1:]

    def zoh(h: float) -> tuple[np.ndarray, np.ndarray]:
        e = np.exp(lam * h)
        Ad = ((V * e[:, None, :]) @ Vinv).real
        Bd = ((V * _phi(lam, h)[:, None, :]) @ VinvB).real
        for i in poor:
            aug = np.zeros((n + m, n + m))
            aug[:n, :n], aug[:n, n:] = A[i], B[i]
            phi = scipy.linalg.expm(aug * h)
            Ad[i], Bd[i] = phi[:n, :n], phi[:n, n:]
        return Ad, Bd
    return zoh


def sampled_spectral_radius(A, B, C, D, K_y, K_u, sampling: Sampling) -> np.ndarray:
    """Spectral radius (N,) of the sampled loops (< 1: stable); see ``sampled_closed_loop``."""
    F = sampled_closed_loop(A, B, C, D, K_y, K_u, sampling)
    return np.abs(np.linalg.eigvals(F)).max(axis=1)
