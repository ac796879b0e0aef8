"""Modal controllability and observability, paper Eqs. (13)-(15).

With x = T q and T the modal matrix of unit-length eigenvectors of A, the modal input matrix
T^-1 B measures how strongly each surface drives each mode, and E T how strongly each mode
shows in the variables p = E x (E selects e.g. q, or Z_T, or the paper's q - theta_c). Only
magnitudes are meaningful: each eigenvector is defined up to a unit complex factor, which
multiplies row i of T^-1 B by its inverse and column i of E T by itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fsw_sas.locus import stacked_matrices, track_order


@dataclass(frozen=True)
class ModalMeasures:
    """Eigenvalues and modal measures, over a velocity grid when stacked.

    Shapes (single system / stacked over N velocities): ``eigenvalues`` (n,) / (N, n);
    ``controllability`` = |T^-1 B| (n, m) / (N, n, m), rows are modes, columns ``inputs``;
    ``observability`` = |E T| transposed to (n, p) / (N, n, p), columns ``outputs``.
    """

    eigenvalues: np.ndarray
    controllability: np.ndarray
    observability: np.ndarray
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]


def selection(states: tuple[str, ...], names: tuple[str, ...]) -> np.ndarray:
    """E (len(names), len(states)) picking the named states (rows of the identity)."""
    missing = [s for s in names if s not in states]
    if missing:
        raise ValueError(f"unknown state {missing[0]!r}; states are {list(states)}")
    return np.eye(len(states))[[states.index(s) for s in names]]


def modal_matrices(A: np.ndarray, B: np.ndarray,
                   E: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(eigenvalues, T^-1 B, E T) with unit-length eigenvectors; stacked inputs allowed.

    A (..., n, n), B (..., n, m), E (..., p, n). Returns complex arrays (..., n),
    (..., n, m), (..., p, n); the columns of T are normalized to unit Euclidean length.
    """
    lam, T = np.linalg.eig(np.asarray(A, dtype=float))
    T = T / np.linalg.norm(T, axis=-2, keepdims=True)
    return lam, np.linalg.solve(T, np.asarray(B, dtype=float)), np.asarray(E, dtype=float) @ T


def modal_measures(A, B, E, *, inputs: tuple[str, ...],
                   outputs: tuple[str, ...]) -> ModalMeasures:
    """Magnitudes of T^-1 B and E T for one system (2-D arrays) or stacked (N, n, n).

    Stacked systems (a velocity grid) have their modes tracked into continuous branches as
    fsw_sas.locus does, so mode j is the same physical mode at every velocity.
    """
    lam, ctrb, obsv = modal_matrices(A, B, E)
    if lam.ndim == 2:
        order = track_order(lam)
        lam = np.take_along_axis(lam, order, axis=1)
        ctrb = np.take_along_axis(ctrb, order[:, :, None], axis=1)
        obsv = np.take_along_axis(obsv, order[:, None, :], axis=2)
    return ModalMeasures(eigenvalues=lam, controllability=np.abs(ctrb),
                         observability=np.swapaxes(np.abs(obsv), -1, -2),
                         inputs=tuple(inputs), outputs=tuple(outputs))


def modal_measures_over_velocity(system, B, E, velocities, *, inputs: tuple[str, ...],
                                 outputs: tuple[str, ...]) -> ModalMeasures:
    """``modal_measures`` over ``velocities`` ft/s; ``system`` is stacked A or velocity -> A.

    B is (N, n, m) or (n, m) (broadcast), E is (p, n).
    """
    A = stacked_matrices(system, np.asarray(velocities, dtype=float))
    B = np.broadcast_to(np.asarray(B, dtype=float), A.shape[:1] + np.shape(B)[-2:])
    return modal_measures(A, B, E, inputs=inputs, outputs=outputs)
