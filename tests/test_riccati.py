"""The batched CARE against scipy, its residual, and the tau_n independence of state gains."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from fsw_plant.model import linearize, linearize_batch
from fsw_sas.riccati import (
    RiccatiError,
    care_batch,
    care_residual,
    lyapunov_batch,
    lyapunov_batch_modal,
)
from fsw_sas.synthesis import augmented_problem, riccati_residual, synthesize


def _random_problems(seed: int, N: int, n: int, m: int):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((N, n, n))
    B = rng.standard_normal((N, n, m))
    F = rng.standard_normal((N, n, n))
    Q = F @ np.swapaxes(F, 1, 2) / n
    G = rng.standard_normal((N, m, m))
    R = G @ np.swapaxes(G, 1, 2) + np.eye(m)
    return A, B, Q, R


def test_batch_care_equals_scipy_on_random_problems():
    A, B, Q, R = _random_problems(7, 40, 5, 2)
    X = care_batch(A, B, Q, R)
    for k in range(len(A)):
        ref = scipy.linalg.solve_continuous_are(A[k], B[k], Q[k], R[k])
        np.testing.assert_allclose(X[k], ref, rtol=0, atol=1e-9 * np.abs(ref).max())
    assert care_residual(A, B, Q, R, X).max() < 1e-12


@pytest.mark.parametrize("flexible", [False, True])
@pytest.mark.parametrize("weights", [(0.0, 1.0), (1.0, 1.0)])
def test_batch_gains_equal_scipy_on_the_aircraft(flexible, weights):
    v = np.linspace(500.0, 2000.0, 16)
    A, B, _, _ = linearize_batch(v, flexible=flexible)
    cols = [i for i, w in enumerate(weights) if w > 0]
    Aa, Ba, Q, R = augmented_problem(A, B[:, :, cols], 3, 0.2,
                                     np.array([w for w in weights if w > 0]), 25.0)
    X = care_batch(Aa, Ba, Q, R)
    assert care_residual(Aa, Ba, Q, R, X).max() < 1e-13
    K = np.linalg.solve(R, np.swapaxes(Ba, 1, 2) @ X)
    for k in range(len(v)):
        ref = np.linalg.solve(R, Ba[k].T @ scipy.linalg.solve_continuous_are(Aa[k], Ba[k], Q, R))
        assert np.abs(K[k] - ref).max() < 1e-9 * np.abs(ref).max()


def test_lyapunov_batch_equals_scipy():
    rng = np.random.default_rng(3)
    A = rng.standard_normal((10, 4, 4)) - 4.0 * np.eye(4)
    W = rng.standard_normal((10, 4, 4))
    W = W + np.swapaxes(W, 1, 2)
    for X in (lyapunov_batch(A, W), lyapunov_batch_modal(A, W),
              lyapunov_batch_modal(A, W, max_condition=0.0)):
        for k in range(10):
            ref = scipy.linalg.solve_continuous_lyapunov(A[k].T, -W[k])
            np.testing.assert_allclose(X[k], ref, rtol=1e-10, atol=1e-12)


def test_unstabilizable_problem_is_reported_by_index():
    A, B, Q, R = _random_problems(1, 3, 3, 1)
    A[1] = np.diag([1.0, -1.0, -2.0])
    B[1] = np.array([[0.0], [1.0], [1.0]])
    with pytest.raises(RiccatiError, match=r"\[1\]"):
        care_batch(A, B, Q, R)


def test_synthesis_residual_is_near_machine_precision():
    for flexible in (False, True):
        plant = linearize(1000.0, flexible=flexible)
        assert riccati_residual(synthesize(plant), plant) < 1e-12


def test_state_gains_do_not_depend_on_tau_n():
    plant = linearize(1000.0)
    designs = [synthesize(plant, gamma=1.0, beta=1.0, tau_n=t) for t in (0.1, 0.2, 0.5)]
    for d in designs[1:]:
        np.testing.assert_allclose(d.G_x, designs[0].G_x, rtol=1e-9,
                                   atol=1e-9 * np.abs(designs[0].G_x).max())
        assert np.abs(d.G_thetac - designs[0].G_thetac).max() > 1e-3 * np.abs(d.G_thetac).max()
