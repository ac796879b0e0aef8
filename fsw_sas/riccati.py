"""Continuous algebraic Riccati equations solved for a whole stack of problems at once.

For each problem, the stabilizing X = X^T of

    A^T X + X A - X B R^-1 B^T X + Q = 0

is found from the stable invariant subspace of the Hamiltonian H = [[A, -B R^-1 B^T],
[-Q, -A^T]] (one stacked np.linalg.eig call; the n eigenvectors with Re(lambda) < 0 span
[U1; U2] and X = U2 U1^-1), then polished by Newton-Kleinman steps: with K = R^-1 B^T X and
A_k = A - B K, the next X solves the Lyapunov equation A_k^T X + X A_k = -(Q + K^T R K),
here through the stacked eigen-decomposition of A_k (a Kronecker-product solve with n^2
unknowns where its eigenvectors are ill-conditioned; meant for small n, <= ~10).
The steps are taken in defect-correction form, X <- X + D with A_k^T D + D A_k = -Res(X),
which is Newton's step exactly but keeps the small correction accurate. One step brings the
relative residual of well-conditioned problems to ~1e-15; on ill-conditioned ones (a nearly
uncontrollable mode) neither this nor scipy's Schur method does better than ~1e-11.
"""

from __future__ import annotations

import numpy as np


class RiccatiError(np.linalg.LinAlgError):
    """No stabilizing solution for some problems of the stack (their indices are listed)."""


def _flat(a: np.ndarray, batch: tuple[int, ...], tail: tuple[int, int]) -> np.ndarray:
    return np.broadcast_to(a, batch + tail).reshape((-1, *tail))


def lyapunov_batch(A: np.ndarray, W: np.ndarray) -> np.ndarray:
    """X (N, n, n) solving A^T X + X A + W = 0 for stacked A, W (N, n, n).

    Solved as (A^T kron I + I kron A^T) vec(X) = -vec(W) (row-major vec). A must have no
    two eigenvalues summing to zero (true when every A is stable).
    """
    N, n, _ = A.shape
    At = np.swapaxes(A, 1, 2)
    eye = np.eye(n)
    L = (np.einsum("bij,kl->bikjl", At, eye) + np.einsum("ij,bkl->bikjl", eye, At))
    x = np.linalg.solve(L.reshape(N, n * n, n * n), -W.reshape(N, n * n, 1))
    X = x.reshape(N, n, n)
    return 0.5 * (X + np.swapaxes(X, 1, 2))


def lyapunov_batch_modal(A: np.ndarray, W: np.ndarray,
                         max_condition: float = 1e6) -> np.ndarray:
    """As ``lyapunov_batch``, through the eigen-decomposition A = V diag(lambda) V^-1.

    With Y = V^T X V the equation becomes diagonal: Y_ij = -(V^T W V)_ij / (lambda_i +
    lambda_j), and X = V^-T Y V^-1. Problems whose eigenvector matrix is worse conditioned
    than ``max_condition`` (Frobenius estimate) are solved by ``lyapunov_batch`` instead.
    Cheaper than the Kronecker form; its accuracy degrades with the conditioning of V.
    """
    lam, V = np.linalg.eig(A)
    Vinv = np.linalg.inv(V)
    Vt, Vinv_t = np.swapaxes(V, 1, 2), np.swapaxes(Vinv, 1, 2)
    Y = -(Vt @ W @ V) / (lam[:, :, None] + lam[:, None, :])
    X = (Vinv_t @ Y @ Vinv).real
    X = 0.5 * (X + np.swapaxes(X, 1, 2))
    cond = np.linalg.norm(V, axis=(1, 2)) * np.linalg.norm(Vinv, axis=(1, 2))
    poor = ~(cond <= max_condition)
    if poor.any():
        X[poor] = lyapunov_batch(A[poor], W[poor])
    return X


def care_residual(A, B, Q, R, X) -> np.ndarray:
    """Relative residual ||A^T X + X A - X B R^-1 B^T X + Q|| / (||A^T X|| + ||Q||), Frobenius.

    Inputs broadcast over leading dimensions; returns shape (...).
    """
    XB = X @ B
    res = (np.swapaxes(A, -1, -2) @ X + X @ A - XB @ np.linalg.solve(R, np.swapaxes(XB, -1, -2))
           + Q)
    scale = (np.linalg.norm(np.swapaxes(A, -1, -2) @ X, axis=(-2, -1))
             + np.linalg.norm(np.broadcast_to(Q, res.shape), axis=(-2, -1)))
    return np.linalg.norm(res, axis=(-2, -1)) / scale


def care_batch(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, *,
               newton_steps: int = 1) -> np.ndarray:
    """Stabilizing solutions X (..., n, n) of the CARE for stacked A (..., n, n), B (..., n, m).

    Q (..., n, n) symmetric positive semidefinite and R (..., m, m) symmetric positive
    definite broadcast against A's leading dimensions. Raises RiccatiError naming the
    (flat) problem indices whose Hamiltonian has eigenvalues on the imaginary axis or whose
    solution does not stabilize A - B R^-1 B^T X.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n, m = B.shape[-2:]
    batch = np.broadcast_shapes(A.shape[:-2], B.shape[:-2], np.shape(Q)[:-2], np.shape(R)[:-2])
    A, B = _flat(A, batch, (n, n)), _flat(B, batch, (n, m))
    Q, R = _flat(np.asarray(Q, dtype=float), batch, (n, n)), _flat(np.asarray(R, float),
                                                                     batch, (m, m))
    Bt = np.swapaxes(B, 1, 2)
    S = B @ np.linalg.solve(R, Bt)
    H = np.block([[A, -S], [-Q, -np.swapaxes(A, 1, 2)]])
    lam, V = np.linalg.eig(H)
    scale = np.abs(lam).max(axis=1, keepdims=True)
    stable = lam.real < -1e-12 * scale
    bad = (np.abs(lam.real) <= 1e-12 * scale).any(axis=1) | (stable.sum(axis=1) != n)
    idx = np.argsort(lam.real, axis=1)[:, :n]
    U = np.take_along_axis(V, idx[:, None, :], axis=2)
    U1, U2 = U[:, :n], U[:, n:]
    # Problems without a solution get a harmless stand-in so that the stacked solves run.
    U1[bad], U2[bad] = np.eye(n), 0.0
    try:
        X = np.linalg.solve(np.swapaxes(U1, 1, 2), np.swapaxes(U2, 1, 2))
    except np.linalg.LinAlgError:
        bad |= ~(np.linalg.cond(U1) < 1e12)
        U1[bad], U2[bad] = np.eye(n), 0.0
        X = np.linalg.solve(np.swapaxes(U1, 1, 2), np.swapaxes(U2, 1, 2))
    X = np.swapaxes(X, 1, 2).real
    X = 0.5 * (X + np.swapaxes(X, 1, 2))
    At = np.swapaxes(A, 1, 2)
    for _ in range(newton_steps):
        closed = np.where(bad[:, None, None], -np.eye(n), A - S @ X)
        residual = np.where(bad[:, None, None], 0.0, At @ X + X @ A - X @ S @ X + Q)
        X = X + lyapunov_batch_modal(closed, residual)
    closed = np.linalg.eigvals(A - S @ X)
    bad |= (closed.real.max(axis=1) >= 0.0) | ~np.isfinite(X).all(axis=(1, 2))
    if bad.any():
        raise RiccatiError("no stabilizing Riccati solution for problem(s) "
                           f"{np.flatnonzero(bad).tolist()}")
    return X.reshape((*batch, n, n))
