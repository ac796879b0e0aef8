"""Velocity root loci: eigenvalues over a velocity grid, tracked into continuous branches.

Roots at neighbouring grid points are matched by a minimum-cost assignment
(scipy.optimize.linear_sum_assignment) between each branch's linear prediction
2 lambda_k - lambda_(k-1) and the roots at k+1, with cost |predicted - root|. Predicting
rather than matching to the last value keeps two roots that cross (or a complex pair that
meets on the real axis and splits into two real roots) on smooth branches instead of
bouncing off each other.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import scipy.optimize


def track_order(roots: np.ndarray) -> np.ndarray:
    """Permutation (N, n) that puts the roots (N, n) of each grid point onto branches.

    ``roots[k, order[k, j]]`` is branch j at grid point k. Branches start in the order of
    the roots at the first grid point sorted by real then imaginary part.
    """
    roots = np.asarray(roots)
    if roots.ndim != 2:
        raise ValueError(f"roots must have shape (N, n), got {roots.shape}")
    N, n = roots.shape
    order = np.empty((N, n), dtype=int)
    order[0] = np.lexsort((roots[0].imag, roots[0].real))
    previous = current = roots[0, order[0]]
    for k in range(1, N):
        predicted = 2.0 * current - previous if k > 1 else current
        cost = np.abs(predicted[:, None] - roots[k][None, :])
        _, cols = scipy.optimize.linear_sum_assignment(cost)
        order[k] = cols
        previous, current = current, roots[k, cols]
    return order


def track_branches(roots: np.ndarray) -> np.ndarray:
    """Roots (N, n) rearranged into continuous branches (N, n); see ``track_order``."""
    roots = np.asarray(roots)
    return np.take_along_axis(roots, track_order(roots), axis=1)


def stacked_matrices(system: Callable[[float], np.ndarray] | np.ndarray,
                     velocities: np.ndarray) -> np.ndarray:
    """A stacked (N, n, n) from an array (returned as is) or a callable velocity -> A."""
    v = np.asarray(velocities, dtype=float)
    if callable(system):
        A = np.stack([np.asarray(system(float(x)), dtype=float) for x in v])
    else:
        A = np.asarray(system, dtype=float)
    if A.ndim != 3 or A.shape[1] != A.shape[2] or A.shape[0] != len(v):
        raise ValueError(f"need one square A per velocity ({len(v)}), got shape {A.shape}")
    return A


def velocity_locus(system: Callable[[float], np.ndarray] | np.ndarray,
                   velocities) -> np.ndarray:
    """Eigenvalue branches (N, n), 1/s, of A(V) over ``velocities`` (N,) ft/s.

    ``system`` is a callable velocity -> A (n, n) or the stacked A (N, n, n), e.g. the first
    element of fsw_plant.linearize_batch. Eigenvalues are computed in one stacked call.
    """
    A = stacked_matrices(system, np.asarray(velocities, dtype=float))
    return track_branches(np.linalg.eigvals(A))
