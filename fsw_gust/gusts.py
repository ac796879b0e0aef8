"""Vertical gust models as functions of simulation time (no ROS).

Every function works in any consistent units (the model uses ft and ft/s, the gust node SI) and
returns the vertical gust velocity, positive up (an updraft raises the angle of attack), at the
given simulation times ``t`` (s, scalar or array).

Sharp gust. The paper excites the aircraft with an "impulsive 8.73 ft/s gust" (Figs. 4, 5, 12,
13); at 1000 ft/s that is 8.73/1000 rad = 0.5 deg of angle of attack. A true impulse has no
amplitude in ft/s, so this module offers a short rectangular pulse of given amplitude and width
(``rectangular_pulse``, ``sharp_gust``) and its impulse area amplitude * width (ft,
``pulse_area``); ``pulse_amplitude_for_area`` goes the other way. A pulse much shorter than
the short-period and bending time constants acts on the aircraft as an impulse of that area.
The equivalent initial condition (alpha(0) = amplitude / U) belongs to the plant's model and is
not a time signal, so it is not produced here.

Edges of pulses are compared with a 1 ns tolerance (the resolution of ROS time), so that
sampled times ``k * dt`` computed in floating point hit the intended samples: the pulse is on
for ``start <= t < start + width``.

1-cosine gust (MIL-HDBK-1797 discrete gust; FAR/CS 25.341 form): over the gust length L the
velocity rises and falls as ``w = (amplitude / 2) (1 - cos(2 pi x / L))`` with ``x`` the
distance flown into the gust, ``x = U (t - start)``; peak ``amplitude`` at ``x = L / 2``
(L / 2 is FAR 25's gust gradient H), duration ``L / U``.

Dryden turbulence (MIL-HDBK-1797, vertical component): spectrum in temporal frequency
``omega`` (rad/s) for airspeed U, scale length L_w and intensity sigma_w,

    Phi_w(omega) = sigma_w^2 (T / pi) (1 + 3 (T omega)^2) / (1 + (T omega)^2)^2,  T = L_w / U,

(one-sided, integrates to sigma_w^2 over omega in [0, inf)), autocorrelation
``R(tau) = sigma_w^2 (1 - tau / (2 T)) exp(-tau / T)``. It is the output of the shaping filter
``H(s) = sigma_w sqrt(T) (1 + sqrt(3) T s) / (1 + T s)^2`` driven by unit-intensity white
noise, sampled exactly (``fsw_gust.noise``).
"""

from __future__ import annotations

import math

import numpy as np

from fsw_gust.noise import LinearGaussianSequence

#: Tolerance on pulse edges, s (the resolution of ROS time).
EDGE_TOLERANCE_S = 1e-9
#: Dryden vertical scale length at medium/high altitude (MIL-HDBK-1797), ft.
DRYDEN_HIGH_ALTITUDE_LENGTH_FT = 1750.0


def rectangular_pulse(t, amplitude: float, start: float, width: float) -> np.ndarray:
    """``amplitude`` for ``start <= t < start + width`` (1 ns edge tolerance), else 0.

    Args:
        t: simulation time(s), s.
        amplitude: pulse height (gust velocity, positive up).
        start: pulse start time, s.
        width: pulse width, s (> 0).
    """
    if width <= 0.0:
        raise ValueError(f"pulse width must be positive, got {width}")
    t = np.asarray(t, dtype=float)
    on = (t >= start - EDGE_TOLERANCE_S) & (t < start + width - EDGE_TOLERANCE_S)
    return np.where(on, float(amplitude), 0.0)


def sharp_gust(t, amplitude: float, start: float = 0.0, width: float = 0.01) -> np.ndarray:
    """The paper's sharp ("impulsive") gust as a short rectangular pulse of ``amplitude``
    (any velocity unit; the paper's is 8.73 ft/s, ``fsw_plant.paper.SHARP_GUST_FT_S``).

    Defaults: from t = 0 for 0.01 s, impulse area ``amplitude * 0.01``.
    """
    return rectangular_pulse(t, amplitude, start, width)


def pulse_area(amplitude: float, width: float) -> float:
    """Impulse area of a rectangular pulse: amplitude * width (e.g. ft/s * s = ft)."""
    return float(amplitude) * float(width)


def pulse_amplitude_for_area(area: float, width: float) -> float:
    """Amplitude of the rectangular pulse of the given width that has the given impulse area."""
    if width <= 0.0:
        raise ValueError(f"pulse width must be positive, got {width}")
    return float(area) / float(width)


def one_minus_cosine(
    t, amplitude: float, length: float, velocity: float, start: float = 0.0
) -> np.ndarray:
    """1-cosine gust ``(amplitude / 2)(1 - cos(2 pi U (t - start) / L))`` over its length L.

    Args:
        t: simulation time(s), s.
        amplitude: peak gust velocity (positive up), reached a distance L / 2 into the gust.
        length: total gust length L (twice FAR 25's gradient H), same length unit as velocity.
        velocity: airspeed U (> 0).
        start: time the aircraft enters the gust, s.

    Returns:
        Gust velocity, zero before ``start`` and after ``start + L / U``.
    """
    if length <= 0.0 or velocity <= 0.0:
        raise ValueError(f"length and velocity must be positive, got {length}, {velocity}")
    x = velocity * (np.asarray(t, dtype=float) - start)
    inside = (x >= 0.0) & (x <= length)
    return np.where(inside, 0.5 * amplitude * (1.0 - np.cos(2.0 * math.pi * x / length)), 0.0)


def one_minus_cosine_duration(length: float, velocity: float) -> float:
    """Time spent in a 1-cosine gust of total length L at airspeed U: L / U, s."""
    return float(length) / float(velocity)


def dryden_low_altitude_scales(altitude_ft: float, wind_20ft_ft_s: float) -> tuple[float, float]:
    """MIL-HDBK-1797 low-altitude vertical turbulence: ``(sigma_w, L_w)`` in ft/s and ft.

    ``sigma_w = 0.1 W20`` and ``L_w = h``, for altitudes 10 ft < h < 1000 ft; ``W20`` is the
    wind speed 20 ft above ground (light 15 kt, moderate 30 kt, severe 45 kt).
    """
    if not 10.0 < altitude_ft < 1000.0:
        raise ValueError(f"low-altitude model holds for 10 ft < h < 1000 ft, got {altitude_ft}")
    return 0.1 * float(wind_20ft_ft_s), float(altitude_ft)


def dryden_vertical_filter(
    sigma: float, length: float, velocity: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """State-space (A, B, C) of the Dryden vertical shaping filter, unit-intensity white noise in.

    ``H(s) = sigma sqrt(T) (1 + sqrt(3) T s) / (1 + T s)^2`` with ``T = length / velocity`` (s);
    the output is the gust velocity in the unit of ``sigma``.
    """
    if sigma < 0.0 or length <= 0.0 or velocity <= 0.0:
        raise ValueError(
            f"need sigma >= 0, length > 0, velocity > 0; got {sigma}, {length}, {velocity}"
        )
    tc = length / velocity
    a = np.array([[0.0, 1.0], [-1.0 / tc**2, -2.0 / tc]])
    b = np.array([[0.0], [1.0]])
    gain = sigma * math.sqrt(tc) / tc**2
    c = gain * np.array([1.0, math.sqrt(3.0) * tc])
    return a, b, c


def dryden_vertical_autocorrelation(tau, sigma: float, length: float, velocity: float):
    """Theoretical autocorrelation ``sigma^2 (1 - |tau| / (2T)) exp(-|tau| / T)``, T = L / U."""
    tc = length / velocity
    tau = np.abs(np.asarray(tau, dtype=float))
    return sigma**2 * (1.0 - tau / (2.0 * tc)) * np.exp(-tau / tc)


def dryden_vertical_psd(omega, sigma: float, length: float, velocity: float):
    """One-sided Dryden PSD at temporal frequency omega (rad/s), (unit of sigma)^2 s/rad."""
    tc = length / velocity
    x2 = (tc * np.asarray(omega, dtype=float)) ** 2
    return sigma**2 * tc / math.pi * (1.0 + 3.0 * x2) / (1.0 + x2) ** 2


def dryden_vertical_sequence(
    sigma: float, length: float, velocity: float, dt: float, seed: int
) -> LinearGaussianSequence:
    """Seeded Dryden vertical gust samples indexed by k (time k dt), exactly discretized."""
    a, b, c = dryden_vertical_filter(sigma, length, velocity)
    return LinearGaussianSequence.from_continuous(a, b, c, dt, seed)


def dryden_vertical(
    count: int, dt: float, sigma: float, length: float, velocity: float, seed: int
) -> np.ndarray:
    """Samples k = 0 .. count-1 (times k dt) of stationary Dryden vertical turbulence.

    Args:
        count: number of samples.
        dt: sample interval, s.
        sigma: RMS gust velocity (positive up), any velocity unit.
        length: scale length L_w, length unit of ``velocity``.
        velocity: airspeed U.
        seed: seed of the numpy Generator; the same seed gives the same samples.
    """
    return dryden_vertical_sequence(sigma, length, velocity, dt, seed).samples(count)
