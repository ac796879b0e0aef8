"""Velocity root-locus figures: named branches, Table 2's velocities marked, upper half plane.

Each branch is tracked through velocity (fsw_sas.locus) and named by the mode label
(fsw_sas.eigen: short period, pitch divergence, bending, ...) of its root at the design
velocity, 1000 ft/s (the label its eigenvectors carry most often when the locus does not
reach 1000 ft/s); branches of the same name share one colour and one legend entry. Only the
upper half plane is drawn, so a conjugate pair appears (and is labelled) once. Table 2's
velocities are marked with one marker shape each (L 500, D 1000, O 1400, H 2000 ft/s),
explained in the legend, which sits outside the axes so that no label covers a branch.
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from fsw_plant.model import coefficients, linearize_batch
from fsw_plant.paper import DESIGN_VELOCITY, VELOCITY_LABELS
from fsw_sas.eigen import label_modes
from fsw_sas.locus import track_order

#: Marker of each Table 2 label.
MARKERS = {"L": "o", "D": "s", "O": "^", "H": "D"}
#: Colour of each branch name.
COLOURS = {"short period": "C0", "pitch divergence": "C3", "bending": "C1", "torsion": "C2",
           "phugoid": "C7", "stick": "C4"}
#: Branches whose roots all stay slower than this (1/s) are the phugoid, left out.
PHUGOID_LIMIT = 0.5


def labelled_branches(A: np.ndarray, states: tuple[str, ...],
                      at: int | None = None) -> tuple[np.ndarray, list[str]]:
    """Tracked branches (N, n) of stacked A and each branch's mode label: its label at grid
    point ``at``, or its most frequent label when ``at`` is None."""
    lam, vec = np.linalg.eig(A)
    labels = label_modes(lam, vec, states)
    order = track_order(lam)
    lam = np.take_along_axis(lam, order, axis=1)
    labels = np.take_along_axis(labels, order, axis=1)
    if at is not None:
        return lam, [str(name) for name in labels[at]]
    names = []
    for column in labels.T:
        values, counts = np.unique(column, return_counts=True)
        names.append(str(values[np.argmax(counts)]))
    return lam, names


def draw_locus(ax: Axes, velocities: np.ndarray, A: np.ndarray,
               states: tuple[str, ...]) -> tuple[np.ndarray, list[str]]:
    """Draw the locus of stacked A (N, n, n) over ``velocities`` ft/s on ``ax``.

    Returns the drawn branches (N, k), phugoid left out as in the paper, and their names.
    """
    v = np.asarray(velocities, dtype=float)
    at = int(np.argmin(np.abs(v - DESIGN_VELOCITY))) if v[0] <= DESIGN_VELOCITY <= v[-1] else None
    lam, names = labelled_branches(A, states, at)
    shown = [j for j, name in enumerate(names)
             if name != "phugoid" and np.max(np.abs(lam[:, j])) > PHUGOID_LIMIT]
    tol = 1e-9 * np.maximum(np.abs(lam), 1.0)
    upper = np.where(lam.imag >= -tol, lam, np.nan)
    labelled: set[str] = set()
    for j in shown:
        name = names[j]
        ax.plot(upper[:, j].real, upper[:, j].imag, lw=1.3, color=COLOURS.get(name, "C5"),
                label=None if name in labelled else name)
        labelled.add(name)
    for letter, speed in VELOCITY_LABELS.items():
        if not v[0] <= speed <= v[-1]:
            continue
        k = int(np.argmin(np.abs(v - speed)))
        points = upper[k, shown]
        ax.plot(points.real, points.imag, ls="none", marker=MARKERS[letter], ms=6,
                mfc="none", mec="k", label=f"{letter}: {speed:.0f} ft/s")
    ax.axvline(0.0, color="0.6", lw=0.8)
    top = max(1.0, 1.08 * float(np.nanmax(upper[:, shown].imag)))
    ax.set_ylim(-0.04 * top, top)
    ax.set_xlabel("real part, 1/s")
    ax.set_ylabel("imaginary part, rad/s")
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.legend(title="branches; Table 2 velocities", fontsize=8, title_fontsize=8,
              loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    return lam[:, shown], [names[j] for j in shown]


def open_loop_locus_figure(v_from: float, v_to: float, points: int, *,
                           flexible: bool = True) -> Figure:
    """Agg-backed Figure of the open-loop root locus from ``v_from`` to ``v_to`` ft/s."""
    v = np.linspace(v_from, v_to, points)
    states = coefficients(flexible=flexible).states
    fig = Figure(figsize=(8.4, 5.0), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    draw_locus(ax, v, linearize_batch(v, flexible=flexible)[0], states)
    model = "flexible" if flexible else "rigid"
    ax.set_title(f"Open-loop velocity root locus, {model} aircraft, {v_from:g}-{v_to:g} ft/s "
                 "(phugoid not shown)", fontsize=10)
    return fig
