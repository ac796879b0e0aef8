"""The envelope scenario's figure: both flights overlaid against sim time.

Rows: airspeed (ft/s), q (deg/s), alpha (deg), Z_T (tip deflection over the semispan, %),
flaperon and canard (deg), and the velocity of the gains the SAS flies (ft/s, stepping at
each law change; a change is blended in over the SAS's blend time). The fixed-gain flight's
departure and the linear boundary of its sampled loop are marked on the airspeed row; the
axes' ranges leave out the departing flight's last second (its divergence runs off them).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from fsw_plant.model import SURFACES

COLORS = {"fixed": "tab:red", "scheduled": "tab:blue"}
#: The last seconds of a departing flight left out of the axes' ranges, s.
DIVERGENCE_S = 1.0


def draw(scenario, results: dict, path: Path, boundary_ft_s: float | None = None) -> None:
    """Write the figure of ``results`` (flight -> envelope_flight.FlightResult) to ``path``."""
    rows = [("airspeed, ft/s", lambda r: r.samples.airspeed_ft_s, 1.0),
            ("q, deg/s", lambda r: r.samples.state("q"), np.degrees(1.0)),
            ("alpha, deg", lambda r: r.samples.state("alpha"), np.degrees(1.0)),
            ("Z_T, % semispan", lambda r: r.samples.state("Z_T"), 100.0),
            ("flaperon, deg", lambda r: r.replay.u[:, SURFACES.index("flaperon")],
             np.degrees(1.0)),
            ("canard, deg", lambda r: r.replay.u[:, SURFACES.index("canard")],
             np.degrees(1.0)),
            ("gains for, ft/s", lambda r: r.replay.law_velocity(), 1.0)]
    figure = Figure(figsize=(10.0, 13.0))
    FigureCanvasAgg(figure)
    axes = figure.subplots(len(rows), 1, sharex=True)
    for ax, (label, series, scale) in zip(axes, rows, strict=True):
        shown = []
        for name, result in results.items():
            y = np.asarray(series(result)) * scale
            t = np.arange(len(y)) * scenario.dt
            ax.plot(t, y, color=COLORS[name], linewidth=0.6, label=name)
            # A departing flight's last second diverges by orders of magnitude: the axes show
            # the flights up to then, and the divergence leaves them.
            cut = len(y) - round(DIVERGENCE_S / scenario.dt) if result.departure_ft_s else len(y)
            shown.append(y[:max(cut, 1)])
        low, high = (f(np.nanmin(v) if f is min else np.nanmax(v) for v in shown)
                     for f in (min, max))
        pad = 0.15 * (high - low) or 1.0
        ax.set_ylim(low - pad, high + pad)
        ax.set_ylabel(label)
        ax.grid(True, linewidth=0.3)
    fixed = results.get("fixed")
    if fixed is not None and fixed.departure_ft_s is not None:
        t_dep = (len(fixed.replay.u) - 1) * scenario.dt
        for ax in axes:
            ax.axvline(t_dep, color=COLORS["fixed"], linestyle=":", linewidth=0.8)
        axes[0].annotate(f"fixed gains depart at {fixed.departure_ft_s:.0f} ft/s",
                         (t_dep, fixed.departure_ft_s), xytext=(6, -12),
                         textcoords="offset points", fontsize=8, color=COLORS["fixed"])
    if boundary_ft_s is not None:
        axes[0].axhline(boundary_ft_s, color="0.4", linestyle="--", linewidth=0.8,
                        label=f"linear boundary {boundary_ft_s:.0f} ft/s")
    axes[0].legend(loc="upper left", fontsize=8)
    axes[-1].set_xlabel("sim time, s")
    figure.suptitle(f"{scenario.design} design, {scenario.start_ft_s:g} -> "
                    f"{scenario.end_ft_s:g} ft/s at {scenario.acceleration:g} ft/s^2: fixed "
                    f"gains ({scenario.fixed_ft_s:g} ft/s) and the schedule following")
    figure.tight_layout()
    figure.savefig(path, dpi=110)
