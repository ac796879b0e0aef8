"""Gust and stick models: exactness of the discretization and sample statistics vs theory."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fsw_gust.gusts import (
    dryden_low_altitude_scales,
    dryden_vertical,
    dryden_vertical_autocorrelation,
    dryden_vertical_filter,
    dryden_vertical_psd,
    dryden_vertical_sequence,
    one_minus_cosine,
    one_minus_cosine_duration,
    pulse_amplitude_for_area,
    pulse_area,
    rectangular_pulse,
    sharp_gust,
)
from fsw_gust.noise import discretize_stochastic, stationary_covariance
from fsw_gust.stick import (
    doublet_command,
    gauss_markov_coefficients,
    step_command,
    stick_noise,
    stick_noise_sequence,
)
from fsw_plant.paper import SHARP_GUST_FT_S, STICK_VARIANCE
from fsw_plant.parameters import load_parameters

STICK_TAU_N = load_parameters().stick_time_constant
STICK = {"variance": STICK_VARIANCE, "tau": STICK_TAU_N}
DT = 0.01
# Low-altitude Dryden at 500 ft, moderate turbulence (W20 = 30 kt = 50.6 ft/s), 1000 ft/s.
SIGMA, LENGTH = dryden_low_altitude_scales(500.0, 50.6)
U = 1000.0
T = LENGTH / U


def autocorrelation(x: np.ndarray, lags: np.ndarray) -> np.ndarray:
    """Biased sample autocovariance of a zero-mean series at the given integer lags."""
    n = x.size
    return np.array([np.dot(x[: n - lag], x[lag:]) / n for lag in lags])


def test_pulse_area_matches_samples():
    t = np.arange(0, 200) * DT
    w = rectangular_pulse(t, 8.73, start=0.3, width=0.05)
    assert np.count_nonzero(w) == 5
    assert np.sum(w) * DT == pytest.approx(pulse_area(8.73, 0.05), rel=1e-12)
    assert pulse_amplitude_for_area(pulse_area(8.73, 0.05), 0.05) == pytest.approx(8.73)
    sharp = sharp_gust(t, SHARP_GUST_FT_S)
    assert sharp[0] == SHARP_GUST_FT_S and np.count_nonzero(sharp) == 1


def test_one_minus_cosine_peak_and_duration():
    length, amplitude, start = 500.0, 10.0, 0.5  # ft, ft/s, s
    t = np.arange(0, 200_001) * 1e-5
    w = one_minus_cosine(t, amplitude, length, U, start)
    duration = one_minus_cosine_duration(length, U)
    assert duration == pytest.approx(0.5)
    assert w.max() == pytest.approx(amplitude, rel=1e-9)
    assert t[np.argmax(w)] == pytest.approx(start + duration / 2, abs=1e-5)
    nonzero = t[w > 0]
    assert nonzero[0] == pytest.approx(start, abs=2e-5)
    assert nonzero[-1] == pytest.approx(start + duration, abs=2e-5)
    # Mean value over the gust is amplitude / 2.
    assert np.trapezoid(w, t) == pytest.approx(amplitude / 2 * duration, rel=1e-6)


def test_discretization_is_exact_for_dryden():
    a, b, c = dryden_vertical_filter(SIGMA, LENGTH, U)
    p = stationary_covariance(a, b)
    assert c @ p @ c == pytest.approx(SIGMA**2, rel=1e-10)
    phi, qd = discretize_stochastic(a, b, DT)
    np.testing.assert_allclose(phi @ p @ phi.T + qd, p, rtol=1e-10, atol=1e-14)
    # Discrete autocovariance C Phi^k P C^T equals the continuous one at tau = k dt.
    lags = np.arange(0, 400, 7)
    discrete = [c @ np.linalg.matrix_power(phi, k) @ p @ c for k in lags]
    theory = dryden_vertical_autocorrelation(lags * DT, SIGMA, LENGTH, U)
    np.testing.assert_allclose(discrete, theory, atol=1e-10 * SIGMA**2)
    # The one-sided PSD integrates to sigma^2.
    omega = np.linspace(0, 2e4, 2_000_001)
    psd_integral = np.trapezoid(dryden_vertical_psd(omega, SIGMA, LENGTH, U), omega)
    assert psd_integral == pytest.approx(SIGMA**2, rel=2e-3)


def test_dryden_sample_statistics():
    n = 400_000
    w = dryden_vertical(n, DT, SIGMA, LENGTH, U, seed=7)
    # Standard error of the sample variance: sigma^2 sqrt(2 int rho^2 dtau / (n dt)), and
    # int_{-inf}^{inf} rho^2 dtau = 0.625 T for the Dryden vertical autocorrelation.
    rel_se = math.sqrt(2 * 0.625 * T / (n * DT))
    assert np.var(w) == pytest.approx(SIGMA**2, rel=4 * rel_se)
    lags = np.array([int(T / 2 / DT), int(T / DT), int(2 * T / DT)])
    sample = autocorrelation(w - w.mean(), lags)
    theory = dryden_vertical_autocorrelation(lags * DT, SIGMA, LENGTH, U)
    np.testing.assert_allclose(sample, theory, atol=4 * rel_se * SIGMA**2)
    assert abs(w.mean()) < 4 * SIGMA * math.sqrt(T / (n * DT))


def test_gauss_markov_stick_statistics():
    a_d, q = gauss_markov_coefficients(DT, STICK_VARIANCE, STICK_TAU_N)
    assert a_d == pytest.approx(math.exp(-DT / STICK_TAU_N))
    assert q == pytest.approx(STICK_VARIANCE * (1 - a_d**2))
    n = 400_000
    x = stick_noise(n, DT, **STICK, seed=3)
    rel_se = math.sqrt(2 * STICK_TAU_N / (n * DT))
    assert np.var(x) == pytest.approx(STICK_VARIANCE, rel=4 * rel_se)
    r = autocorrelation(x - x.mean(), np.array([0, 1, 20]))
    tau_hat = -DT / math.log(r[1] / r[0])
    assert tau_hat == pytest.approx(STICK_TAU_N, rel=0.03)
    assert r[2] / r[0] == pytest.approx(math.exp(-20 * DT / STICK_TAU_N), abs=0.02)


def test_same_seed_same_samples_any_access_order():
    a = dryden_vertical(500, DT, SIGMA, LENGTH, U, seed=11)
    b = dryden_vertical(500, DT, SIGMA, LENGTH, U, seed=11)
    c = dryden_vertical(500, DT, SIGMA, LENGTH, U, seed=12)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    seq = dryden_vertical_sequence(SIGMA, LENGTH, U, DT, seed=11)
    assert [seq.sample(k) for k in (10, 3, 499, 0)] == [a[10], a[3], a[499], a[0]]
    stick = stick_noise_sequence(DT, **STICK, seed=5)
    s = stick_noise(100, DT, **STICK, seed=5)
    assert stick.sample(42) == s[42]
    assert stick.sample(7) == s[7]


def test_step_and_doublet():
    t = np.arange(0, 300) * DT
    step = step_command(t, 0.1, 0.5)
    assert np.all(step[:50] == 0) and np.all(step[50:] == 0.1)
    d = doublet_command(t, 0.2, 1.0, 0.5)
    assert np.all(d[100:150] == 0.2) and np.all(d[150:200] == -0.2)
    assert np.all(d[:100] == 0) and np.all(d[200:] == 0)
    assert np.sum(d) == pytest.approx(0.0)


@pytest.mark.parametrize(
    "call",
    [
        lambda: rectangular_pulse(0.0, 1.0, 0.0, 0.0),
        lambda: one_minus_cosine(0.0, 1.0, -1.0, U),
        lambda: dryden_vertical_filter(1.0, 0.0, U),
        lambda: gauss_markov_coefficients(0.0, 1.0, 0.2),
        lambda: dryden_low_altitude_scales(5000.0, 30.0),
        lambda: doublet_command(0.0, 1.0, 0.0, -1.0),
    ],
)
def test_bad_arguments_raise(call):
    with pytest.raises(ValueError):
        call()
