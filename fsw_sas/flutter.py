"""Stability boundaries in speed of fixed-gain loops and the open loop: flutter, divergence.

Starting from a reference velocity (the design velocity of fixed gains, or the lowest velocity
for the open loop, which always has its unstable pitch-divergence root) the boundary is the
first velocity, scanning up or down, where the number of unstable closed-loop roots changes:
located on a grid, then by bisection to ``TOLERANCE_FT_S``. The root that crossed (at the
velocity just past the boundary, the unstable root nearest the stability limit) is named by
its eigenvector's state groups (fsw_sas.eigen.group_shares, model units):

- ``body-freedom flutter``: an oscillatory root dominated by the bending states (the free-free
  bending mode, coupled with rigid pitch in mean axes);
- ``bending divergence``: a real root dominated by the bending states;
- ``short period``: a root dominated by the attitude states (alpha, q), real or oscillatory;
- ``phugoid``: dominated by u0 and theta;
- ``algebraic loop (n_z feedthrough)``: continuous loops only, a real root through infinity
  where det(I - G_y D(V)) = 0 (D grows with dynamic pressure);
- ``feedthrough (Nyquist)``: sampled loops only, a root above half the Nyquist frequency, where
  no aircraft mode lives: the sampled law's surface-feedthrough recursion u_k ~ K_y (D - D_m)
  u_{k-1} (fsw_sas.control_law) growing past 1 off the design point.

Continuous loops: roots of A + B K_x, s in 1/s. Sampled loops (the graph's law at dt): roots z
of the transition matrix (fsw_sas.margins.sampled_closed_loop), reported as s = log(z) / dt.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from fsw_plant.model import linearize_batch, state_names
from fsw_sas.cases import DesignCase, law_arrays, loop_arrays
from fsw_sas.eigen import group_shares
from fsw_sas.margins import Sampling, sampled_closed_loop

#: Bisection stops when the bracket is narrower than this, ft/s.
TOLERANCE_FT_S = 0.05
#: Highest and lowest velocities searched, ft/s (inside the model's envelope).
SEARCH_RANGE = (300.0, 3000.0)
GRID_POINTS = 271
#: A continuous root faster than this (1/s) has come through infinity (the algebraic loop).
ALGEBRAIC_LOOP_1_S = 1e4


@dataclass(frozen=True)
class Boundary:
    """The first change of stability from ``start`` ft/s towards ``direction`` ('up'/'down').

    ``velocity`` None: none inside the search range. ``eigenvalue`` (1/s, continuous
    equivalent) and ``frequency`` (rad/s) of the root that crossed, ``mode`` its name (see the
    module doc), ``shares`` its eigenvector's group norms, ``becomes`` 'unstable' or
    'stable' (a root returning to the stable side).
    """

    start: float
    direction: str
    velocity: float | None
    eigenvalue: complex | None = None
    frequency: float | None = None
    mode: str | None = None
    shares: dict[str, float] | None = None
    becomes: str = "unstable"

    def as_dict(self) -> dict:
        ev = None if self.eigenvalue is None else [self.eigenvalue.real, self.eigenvalue.imag]
        return {"start_ft_s": self.start, "direction": self.direction,
                "velocity_ft_s": self.velocity, "eigenvalue": ev,
                "frequency_rad_s": self.frequency, "mode": self.mode, "shares": self.shares,
                "becomes": self.becomes}


Roots = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


def classify(eigenvalue: complex, vector: np.ndarray, states: tuple[str, ...],
             nyquist: float | None = None) -> tuple[str, dict[str, float]]:
    """Mode name (module doc) and group shares of one root (1/s) with eigenvector on states."""
    with np.errstate(invalid="ignore", divide="ignore"):
        groups = group_shares(vector[:, None], states)
    shares = {k: float(v[0]) for k, v in groups.items()}
    if nyquist is not None and abs(eigenvalue.imag) > 0.5 * nyquist:
        return "feedthrough (Nyquist)", shares
    if nyquist is None and abs(eigenvalue) > ALGEBRAIC_LOOP_1_S:
        return "algebraic loop (n_z feedthrough)", shares
    oscillatory = abs(eigenvalue.imag) > 1e-6 * max(abs(eigenvalue), 1.0)
    dominant = max(("bending", "attitude", "slow"), key=lambda g: shares[g])
    if dominant == "bending":
        return ("body-freedom flutter" if oscillatory else "bending divergence"), shares
    if dominant == "slow":
        return "phugoid", shares
    return "short period", shares


def _continuous_roots(matrices: Callable[[np.ndarray], np.ndarray]) -> Roots:
    def roots(v):
        lam, vec = np.linalg.eig(matrices(v))
        return lam, vec
    return roots


def _unstable(lam: np.ndarray, discrete: bool) -> np.ndarray:
    return (np.abs(lam) > 1.0) if discrete else (lam.real > 0.0)


def _count(roots: Roots, v: np.ndarray, discrete: bool) -> np.ndarray:
    """Number of unstable roots at each velocity."""
    return _unstable(roots(v)[0], discrete).sum(axis=-1)


def _bisect(count: Callable[[np.ndarray], np.ndarray], inside: float, outside: float,
            base: int) -> tuple[float, float]:
    while abs(outside - inside) > TOLERANCE_FT_S:
        mid = 0.5 * (inside + outside)
        inside, outside = (mid, outside) if count(np.array([mid]))[0] == base \
            else (inside, mid)
    return inside, outside


def _crossing_root(roots: Roots, states: tuple[str, ...], velocity: float, gained: bool,
                   dt: float | None) -> tuple[complex, str, dict[str, float]]:
    """The root nearest the stability limit on the unstable (``gained``) or stable side."""
    discrete = dt is not None
    lam, vec = roots(np.array([velocity]))
    lam, vec = lam[0], vec[0]
    distance = (np.abs(lam) - 1.0) if discrete else lam.real
    side = distance > 0.0 if gained else distance <= 0.0
    candidates = np.flatnonzero(side)
    i = candidates[int(np.argmin(np.abs(distance[candidates])))]
    s = np.log(complex(lam[i])) / dt if discrete else complex(lam[i])
    mode, shares = classify(s, vec[:len(states), i], states, np.pi / dt if discrete else None)
    return s, mode, shares


def stability_changes(roots: Roots, states: tuple[str, ...], start: float, direction: str,
                      *, dt: float | None = None, search=SEARCH_RANGE) -> list[Boundary]:
    """Every change of the number of unstable roots from ``start`` ft/s towards
    ``direction`` ('up' or 'down') inside ``search`` (see the module doc), nearest first.
    ``roots(v)`` returns eigenvalues (N, k) and eigenvectors (N, k, k) of the loops at
    velocities v (N,) ft/s; with ``dt`` s they are sampled-data roots z (the first
    len(states) rows of an eigenvector are the aircraft state)."""
    if direction not in ("up", "down"):
        raise ValueError(f"direction must be 'up' or 'down', got {direction!r}")
    end = search[1] if direction == "up" else search[0]
    if (direction == "up" and start >= end) or (direction == "down" and start <= end):
        return []
    discrete = dt is not None
    grid = np.linspace(start, end, GRID_POINTS)

    def count(v):
        return _count(roots, v, discrete)
    counts = count(grid)
    out = []
    for k in np.flatnonzero(counts[1:] != counts[:-1]):
        inside, outside = _bisect(count, grid[k], grid[k + 1], int(counts[k]))
        gained = counts[k + 1] > counts[k]
        s, mode, shares = _crossing_root(roots, states, outside if gained else inside,
                                         bool(gained), dt)
        out.append(Boundary(start, direction, float(0.5 * (inside + outside)), s,
                            float(abs(s.imag)), mode, shares,
                            "unstable" if gained else "stable"))
    return out


def first_instability(roots: Roots, states: tuple[str, ...], start: float, direction: str,
                      *, dt: float | None = None, search=SEARCH_RANGE) -> Boundary:
    """The first root going unstable from ``start`` towards ``direction`` (``velocity`` None
    if none in ``search``); arguments as ``stability_changes``."""
    for change in stability_changes(roots, states, start, direction, dt=dt, search=search):
        if change.becomes == "unstable":
            return change
    return Boundary(start, direction, None)


def open_loop_changes(flexible: bool = True, search=SEARCH_RANGE) -> list[Boundary]:
    """The open loop's stability changes scanning up from the lowest velocity (its pitch
    divergence is unstable everywhere and is the baseline)."""
    states = state_names(("bending",) if flexible else ())

    def roots(v):
        return np.linalg.eig(linearize_batch(v, flexible=flexible)[0])
    return stability_changes(roots, states, search[0], "up", search=search)


def case_roots(case: DesignCase, design_velocity: float, dt: float | None = None) -> Roots:
    """Roots of ``case``'s loops with gains fixed at ``design_velocity`` ft/s, continuous or
    the graph's sampled loop at ``dt`` s, as a function of velocity (for the functions above)."""
    law = law_arrays(case, [design_velocity], design_velocity)

    def roots(v):
        arrays = loop_arrays(case, v, law=law)
        if dt is None:
            return np.linalg.eig(arrays.closed_loop)
        K_y, K_u = arrays.sampled_gains
        return np.linalg.eig(sampled_closed_loop(arrays.A, arrays.B, arrays.C, arrays.D,
                                                 K_y, K_u, Sampling(dt)))
    return roots


def case_boundaries(case: DesignCase, design_velocity: float, *, dt: float | None = None,
                    search=SEARCH_RANGE) -> tuple[Boundary, Boundary]:
    """(upper, lower) first instabilities of ``case`` with gains fixed at ``design_velocity``
    ft/s, continuous or the graph's sampled loop at ``dt`` s."""
    roots = case_roots(case, design_velocity, dt)
    return tuple(first_instability(roots, case.plant_states, design_velocity, d, dt=dt,
                                   search=search) for d in ("up", "down"))
