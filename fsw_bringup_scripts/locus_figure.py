"""Fig. 1: the open-loop velocity root locus, upper half plane, phugoid roots left out."""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from fsw_plant.model import coefficients, linearize_batch
from fsw_sas.eigen import label_modes
from fsw_sas.locus import track_order

#: Table 2: figure labels and flight velocities, ft/s.
FIGURE_LABELS = {"L": 500.0, "D": 1000.0, "O": 1400.0, "H": 2000.0}


def labelled_branches(A: np.ndarray, states: tuple[str, ...]) -> tuple[np.ndarray, list[str]]:
    """Tracked branches (N, n) of stacked A and each branch's most frequent mode label."""
    lam, vec = np.linalg.eig(A)
    labels = label_modes(lam, vec, states)
    order = track_order(lam)
    lam = np.take_along_axis(lam, order, axis=1)
    labels = np.take_along_axis(labels, order, axis=1)
    names = []
    for column in labels.T:
        values, counts = np.unique(column, return_counts=True)
        names.append(str(values[np.argmax(counts)]))
    return lam, names


def open_loop_locus_figure(v_from: float, v_to: float, points: int, *,
                           flexible: bool = True) -> Figure:
    """Agg-backed Figure of the open-loop root locus from ``v_from`` to ``v_to`` ft/s."""
    v = np.linspace(v_from, v_to, points)
    states = coefficients(flexible=flexible).states
    lam, names = labelled_branches(linearize_batch(v, flexible=flexible)[0], states)
    fig = Figure(figsize=(7.0, 5.0))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    tol = 1e-9 * np.maximum(np.abs(lam), 1.0)
    shown = [j for j, name in enumerate(names) if name != "phugoid"]
    for j in shown:
        branch = np.where(lam[:, j].imag >= -tol[:, j], lam[:, j], np.nan)
        if np.all(np.isnan(branch)):
            continue
        ax.plot(branch.real, branch.imag, lw=1.2, label=names[j])
    marks = {k: x for k, x in FIGURE_LABELS.items() if v_from <= x <= v_to}
    if marks:
        A_marks = linearize_batch(np.array(list(marks.values())), flexible=flexible)[0]
        for letter, A in zip(marks, A_marks, strict=True):
            roots, vec = np.linalg.eig(A)
            keep = (label_modes(roots, vec, states) != "phugoid") & (roots.imag >= -1e-9)
            ax.plot(roots[keep].real, roots[keep].imag, "k.", ms=5)
            for r in roots[keep]:
                ax.annotate(letter, (r.real, r.imag), textcoords="offset points",
                            xytext=(4, 4), fontsize=9)
    ax.axvline(0.0, color="0.6", lw=0.8)
    ax.set_ylim(bottom=-2.0)
    ax.set_xlabel("Real part, 1/s")
    ax.set_ylabel("Imaginary part, rad/s")
    model = "flexible" if flexible else "rigid"
    ax.set_title(f"Open-loop velocity root locus, {model} aircraft, {v_from:g}-{v_to:g} ft/s "
                 "(phugoid not shown)", fontsize=10)
    handles, labels = ax.get_legend_handles_labels()
    unique = dict(zip(labels, handles, strict=True))
    ax.legend(unique.values(), unique.keys(), fontsize=8, loc="upper left")
    ax.grid(True, lw=0.4)
    return fig
