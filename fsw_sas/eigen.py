"""Eigenvalue tables in the style of MATLAB ``damp``, with physical mode labels.

For an eigenvalue lambda (1/s): natural frequency w_n = |lambda| (rad/s), damping ratio
zeta = -Re(lambda) / |lambda| (1 for a stable real root, -1 for an unstable one), time
constant tau = -1 / Re(lambda) (s; negative for an unstable root, inf on the imaginary axis).
A root at the origin gets zeta = -1, as in MATLAB.

Modes are labelled from unit-length eigenvectors by which group of states carries the largest
share of the eigenvector (the Euclidean norm of its components in that group, in the model's
own units: u0 1, angles rad, rates rad/s, Z_T 1, Z_T_dot 1/s):

- ``stick``: the stick state theta_c dominates;
- ``pitch divergence``: a real root with positive real part (the unstable attitude root);
- ``bending`` / ``torsion``: a complex pair dominated by that elastic mode's states;
- ``phugoid``: the slowest complex pair dominated by u0 and theta, or a real root so dominated;
- ``short period``: every other root (the attitude roots, real or complex).

A real stable root keeps the ``short period`` label even when its eigenvector is mostly
bending, as the paper calls the coupled real roots of Table 4 (use branch tracking,
fsw_sas.locus, to follow modes through velocity).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: State groups used for labelling; names not listed count for no group.
STATE_GROUPS: dict[str, tuple[str, ...]] = {
    "slow": ("u0", "theta"),
    "attitude": ("alpha", "q"),
    "bending": ("Z_T", "Z_T_dot"),
    "torsion": ("tau_T", "tau_T_dot"),
    "stick": ("theta_c",),
}
MODE_LABELS = ("short period", "phugoid", "bending", "torsion", "stick", "pitch divergence")
#: Imaginary parts below this fraction of |lambda| (or 1e-9 1/s) count as a real root.
REAL_TOLERANCE = 1e-9


@dataclass(frozen=True)
class EigenTable:
    """Eigenvalues of one system, sorted by natural frequency, with their modes.

    ``participation`` has shape (n_roots, n_states): |eigenvector components| of unit-length
    eigenvectors, rows in the order of ``eigenvalues``, columns named by ``states``.
    """

    eigenvalues: np.ndarray
    natural_frequency: np.ndarray
    damping_ratio: np.ndarray
    time_constant: np.ndarray
    labels: tuple[str, ...]
    participation: np.ndarray
    states: tuple[str, ...]


def damp(eigenvalues: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(w_n rad/s, zeta, tau s) of ``eigenvalues`` (any shape), as defined in the module doc."""
    lam = np.asarray(eigenvalues, dtype=complex)
    wn = np.abs(lam)
    with np.errstate(divide="ignore", invalid="ignore"):
        zeta = np.where(wn > 0.0, -lam.real / np.where(wn > 0.0, wn, 1.0), -1.0)
        tau = np.where(lam.real != 0.0, -1.0 / np.where(lam.real != 0.0, lam.real, 1.0), np.inf)
    return wn, zeta, tau


def is_real(eigenvalues: np.ndarray) -> np.ndarray:
    """True where a root is real to within REAL_TOLERANCE (relative to |lambda|)."""
    lam = np.asarray(eigenvalues, dtype=complex)
    return np.abs(lam.imag) <= REAL_TOLERANCE * np.maximum(np.abs(lam), 1.0)


def group_shares(eigenvectors: np.ndarray, states: tuple[str, ...]) -> dict[str, np.ndarray]:
    """Norm of each eigenvector's components in each STATE_GROUPS group.

    ``eigenvectors`` has shape (..., n_states, n_roots) (columns are eigenvectors, as from
    np.linalg.eig); each returned array has shape (..., n_roots).
    """
    mags = np.abs(eigenvectors)
    mags = mags / np.linalg.norm(mags, axis=-2, keepdims=True)
    shares = {}
    for group, names in STATE_GROUPS.items():
        rows = [states.index(s) for s in names if s in states]
        shares[group] = (np.linalg.norm(mags[..., rows, :], axis=-2) if rows
                         else np.zeros(mags.shape[:-2] + mags.shape[-1:]))
    return shares


def label_modes(eigenvalues: np.ndarray, eigenvectors: np.ndarray,
                states: tuple[str, ...]) -> np.ndarray:
    """Mode label of every root (rules in the module doc); stacked inputs allowed.

    ``eigenvalues`` (..., n), ``eigenvectors`` (..., n_states, n). Returns a str array (..., n).
    """
    lam = np.asarray(eigenvalues, dtype=complex)
    shares = group_shares(eigenvectors, states)
    names = list(shares)
    dominant = np.array(names)[np.argmax(np.stack([shares[g] for g in names]), axis=0)]
    real = is_real(lam)
    labels = np.full(lam.shape, "short period", dtype=object)
    slow = dominant == "slow"
    labels[slow & real] = "phugoid"
    complex_slow = slow & ~real
    if np.any(complex_slow):
        wn = np.where(complex_slow, np.abs(lam), np.inf)
        slowest = wn.min(axis=-1, keepdims=True)
        labels[complex_slow & np.isclose(wn, slowest, rtol=1e-9, atol=0.0)] = "phugoid"
    for elastic in ("bending", "torsion"):
        labels[(dominant == elastic) & ~real] = elastic
    labels[real & (lam.real > 0.0)] = "pitch divergence"
    labels[dominant == "stick"] = "stick"
    return labels.astype(str)


def eigen_table(A: np.ndarray, states: tuple[str, ...]) -> EigenTable:
    """Damp-style table of the square matrix ``A`` whose states are named ``states``."""
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or A.shape[0] != len(states):
        raise ValueError(f"A must be square with one row per state, got shape {A.shape} "
                         f"for {len(states)} states")
    lam, vec = np.linalg.eig(A)
    order = np.lexsort((lam.imag, np.abs(lam)))
    lam, vec = lam[order], vec[:, order]
    wn, zeta, tau = damp(lam)
    labels = tuple(label_modes(lam, vec, states).tolist())
    return EigenTable(eigenvalues=lam, natural_frequency=wn, damping_ratio=zeta,
                      time_constant=tau, labels=labels, participation=np.abs(vec).T,
                      states=tuple(states))


def format_table(table: EigenTable, title: str | None = None) -> str:
    """The table as aligned text, one root per line, like MATLAB's ``damp`` printout."""
    head = (f"{'Eigenvalue (1/s)':>26}  {'Frequency (rad/s)':>17}  {'Damping':>8}  "
            f"{'Time const (s)':>14}  Mode")
    lines = [title] if title else []
    lines += [head, "-" * len(head)]
    for lam, wn, zeta, tau, label in zip(table.eigenvalues, table.natural_frequency,
                                         table.damping_ratio, table.time_constant,
                                         table.labels, strict=True):
        sign = "-" if lam.imag < 0 else "+"
        root = f"{lam.real:12.4g} {sign} {abs(lam.imag):9.4g}j"
        lines.append(f"{root:>26}  {wn:17.4g}  {zeta:8.3f}  {tau:14.4g}  {label}")
    return "\n".join(lines)
