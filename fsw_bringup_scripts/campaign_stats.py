"""A campaign's statistics, summary table and figures, from its table of realizations.

Per case, over the realizations that did not depart: the RMS of each statistics signal
(the root of the mean over realizations of each flight's mean square over its statistics
window) with a 95 % interval (Student t on the flights' mean squares, the root of its ends);
per exceedance level, the probability that a flight's peak |value| passes it (Wilson 95 %
interval) and the mean fraction of the window above it; over all realizations the
probability of departure and of a limit hit (Wilson). For a case whose loop is linear
(``CaseSpec.linear``) the covariance prediction (``fsw_sas.covariance``) of the same sampled
loop stands beside it: ``agrees`` says whether the expected mean square over the window lies in
the Monte Carlo interval. Figures: the RMS against velocity with its bands per design, and the
exceedance curves (the fraction of flights whose peak passes a level, against the level).
Legends sit outside the axes.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fsw_bringup_scripts.campaign_spec import Campaign, CaseSpec
from fsw_bringup_scripts.campaign_tasks import batch_case, level_column
from fsw_sas.batch import STATISTIC_SIGNALS

#: Unit of each statistics signal (the paper's).
SIGNAL_UNITS = {"flaperon": "rad", "canard": "rad", "flaperon_rate": "rad/s",
                "canard_rate": "rad/s", "n_z": "g", "q": "rad/s", "Z_T": "-"}
#: z of the two-sided 95 % interval of a proportion (Wilson).
Z95 = 1.959963984540054


def wilson(successes: int, trials: int) -> tuple[float, float, float]:
    """(p, low, high): a proportion and its Wilson 95 % interval (NaN for no trials)."""
    if trials == 0:
        return math.nan, math.nan, math.nan
    p = successes / trials
    z2 = Z95 * Z95
    centre = (p + z2 / (2 * trials)) / (1 + z2 / trials)
    half = Z95 * math.sqrt(p * (1 - p) / trials + z2 / (4 * trials * trials)) / (1 + z2 / trials)
    return p, max(0.0, centre - half), min(1.0, centre + half)


def rms_interval(mean_squares: np.ndarray) -> tuple[float, float, float]:
    """(RMS, low, high) from per-flight mean squares: the t 95 % interval of their mean, as
    RMS (NaN below two flights)."""
    from scipy import stats

    n = len(mean_squares)
    if n < 2:
        value = math.sqrt(mean_squares[0]) if n else math.nan
        return value, math.nan, math.nan
    mean = float(np.mean(mean_squares))
    half = float(stats.t.ppf(0.975, n - 1) * np.std(mean_squares, ddof=1) / math.sqrt(n))
    return math.sqrt(mean), math.sqrt(max(mean - half, 0.0)), math.sqrt(mean + half)


@dataclass
class CaseStatistics:
    """The statistics of one case (see the module doc); ``rms`` and ``prediction`` by
    signal, ``exceedance`` by (signal, level)."""

    case: CaseSpec
    realizations: int
    expected: int
    departure: tuple[float, float, float]
    limit_hit: tuple[float, float, float]
    limited_fraction: float
    rms: dict[str, tuple[float, float, float]]
    exceedance: dict[tuple[str, float], tuple[float, float, float, float]]
    prediction: dict[str, tuple[float, float, bool]] = field(default_factory=dict)
    peaks: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    graph_flights: int = 0
    graph_mismatches: int = 0
    graph_changed_answers: int = 0


def _column(table, name: str) -> np.ndarray:
    return table.column(name).to_numpy(zero_copy_only=False)


def case_statistics(campaign: Campaign, table, graph: list[dict] = ()) -> list[CaseStatistics]:
    """The statistics of every case of ``campaign`` with rows in ``table``; ``graph``: the
    graph flights' comparisons (``campaign_graph``)."""
    import pyarrow.compute as pc

    out = []
    for case in campaign.cases:
        rows = table.filter(pc.equal(table.column("case"), case.key))
        n = rows.num_rows
        if n == 0:
            continue
        departed = _column(rows, "departed") != ""
        limited = _column(rows, "limited_steps")
        steps = np.maximum(_column(rows, "steps"), 1)
        flew = ~departed
        stats = CaseStatistics(case, n, campaign.realizations, wilson(int(departed.sum()), n),
                               wilson(int((limited > 0).sum()), n),
                               float(np.mean(limited / steps)), {}, {})
        for signal in STATISTIC_SIGNALS:
            if f"ms_{signal}" in rows.column_names:
                stats.rms[signal] = rms_interval(_column(rows, f"ms_{signal}")[flew])
                stats.peaks[signal] = _column(rows, f"peak_{signal}")[flew]
        for signal, level in campaign.levels:
            if signal in stats.peaks:
                p = wilson(int((stats.peaks[signal] > level).sum()), int(flew.sum()))
                fraction = _column(rows, level_column(signal, level))[flew]
                stats.exceedance[(signal, level)] = (*p, float(np.mean(fraction))
                                                     if len(fraction) else math.nan)
        if case.linear and flew.any():
            stats.prediction = _prediction(case, stats.rms)
        flights = [row for row in graph if row["case"] == case.key]
        stats.graph_flights = len(flights)
        stats.graph_mismatches = sum(not row["agrees"] for row in flights)
        stats.graph_changed_answers = sum(row["changed_answers"] for row in flights)
        out.append(stats)
    return out


def _prediction(case: CaseSpec, rms: dict) -> dict[str, tuple[float, float, bool]]:
    from fsw_sas.covariance import predict

    try:
        prediction = predict(batch_case(case))
    except ValueError:
        return {}
    out = {}
    for signal, stationary, window in zip(prediction.signals, prediction.stationary_rms,
                                          prediction.window_rms, strict=True):
        value, low, high = rms.get(signal, (math.nan,) * 3)
        agrees = (value == window == 0.0) or bool(low <= window <= high)
        out[signal] = (float(stationary), float(window), agrees)
    return out


def summary_rows(statistics: list[CaseStatistics]) -> list[dict[str, object]]:
    """One row per case for the summary table (CSV and Markdown)."""
    rows = []
    for s in statistics:
        row: dict[str, object] = {
            "case": s.case.key, "label": s.case.label(), "velocity_ft_s": s.case.velocity_ft_s,
            "design": s.case.design, "limits": s.case.limits,
            "turbulence_ft_s": s.case.turbulence_ft_s,
            "fault": s.case.fault.label() if s.case.fault else "",
            "realizations": s.realizations, "complete": s.realizations == s.expected,
            "p_departure": s.departure[0], "p_departure_low": s.departure[1],
            "p_departure_high": s.departure[2], "p_limit_hit": s.limit_hit[0],
            "limited_fraction": s.limited_fraction, "graph_flights": s.graph_flights,
            "graph_mismatches": s.graph_mismatches,
            "graph_changed_answers": s.graph_changed_answers}
        for signal, (value, low, high) in s.rms.items():
            row.update({f"rms_{signal}": value, f"rms_{signal}_low": low,
                        f"rms_{signal}_high": high})
            if signal in s.prediction:
                stationary, window, agrees = s.prediction[signal]
                row.update({f"cov_{signal}": stationary, f"cov_window_{signal}": window,
                            f"agrees_{signal}": agrees})
        for (signal, level), (p, low, high, fraction) in s.exceedance.items():
            row.update({f"p_peak_{signal}>{level:g}": p, f"p_peak_{signal}>{level:g}_low": low,
                        f"p_peak_{signal}>{level:g}_high": high,
                        f"time_{signal}>{level:g}": fraction})
        rows.append(row)
    return rows


def write_summary(statistics: list[CaseStatistics], out: Path) -> list[Path]:
    """summary.csv, summary.md and statistics.json in ``out``; the paths written."""
    rows = summary_rows(statistics)
    names = list(dict.fromkeys(k for row in rows for k in row))
    csv_path, md_path, json_path = out / "summary.csv", out / "summary.md", out / "statistics.json"
    with csv_path.open("w", newline="") as f:
        writer = csv.DictWriter(f, names)
        writer.writeheader()
        writer.writerows(rows)
    md_path.write_text(markdown(statistics))
    json_path.write_text(json.dumps([{k: _jsonable(v) for k, v in row.items()} for row in rows],
                                    indent=1, allow_nan=False))
    return [csv_path, md_path, json_path]


def _jsonable(value: object) -> object:
    """A plain JSON value: numpy scalars as Python ones, a NaN (no flights) as null."""
    if isinstance(value, np.generic):
        value = value.item()
    return None if isinstance(value, float) and not math.isfinite(value) else value


def _fmt(x: float) -> str:
    return "-" if not math.isfinite(x) else f"{x:.4g}"


def _interval(value: tuple[float, float, float]) -> str:
    return f"{_fmt(value[0])} [{_fmt(value[1])}, {_fmt(value[2])}]"


def markdown(statistics: list[CaseStatistics]) -> str:
    """The summary as Markdown tables: the cases, then the Monte Carlo against the covariance
    prediction for the linear ones."""
    lines = ["| case | flights | P(departure) [95 %] | P(limit hit) | canard RMS rad [95 %] | "
             "canard rate RMS rad/s | n_z RMS g | Z_T RMS | q RMS rad/s | graph: mismatches | "
             "graph: answers changed |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for s in statistics:
        rms = [_interval(s.rms.get(signal, (math.nan,) * 3))
               for signal in ("canard", "canard_rate", "n_z", "Z_T", "q")]
        lines.append(f"| {s.case.label()} | {s.realizations}/{s.expected} | "
                     f"{_interval(s.departure)} | {_fmt(s.limit_hit[0])} | "
                     + " | ".join(rms) + f" | {s.graph_mismatches} of {s.graph_flights} | "
                     f"{s.graph_changed_answers} |")
    linear = [s for s in statistics if s.prediction]
    if linear:
        lines += ["", "Monte Carlo against the covariance prediction (linear cases):", "",
                  "| case | signal | Monte Carlo RMS [95 %] | covariance, window | "
                  "covariance, stationary | agrees |", "|---|---|---|---|---|---|"]
        for s in linear:
            for signal, (stationary, window, agrees) in s.prediction.items():
                if window == 0.0:
                    continue
                lines.append(f"| {s.case.label()} | {signal} | {_interval(s.rms[signal])} | "
                             f"{_fmt(window)} | {_fmt(stationary)} | "
                             f"{'yes' if agrees else 'NO'} |")
    return "\n".join(lines) + "\n"


def write_figures(statistics: list[CaseStatistics], out: Path,
                  signals: tuple[str, ...] = ("canard", "canard_rate", "n_z", "Z_T")) -> list[Path]:
    """rms_vs_velocity.png (fixed-velocity cases, one line and band per design, hardware,
    limits, turbulence and fault) and exceedance.png (one curve per case)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    fixed = [s for s in statistics if s.case.profile is None]
    groups: dict[str, list[CaseStatistics]] = {}
    for s in fixed:
        c = s.case
        name = (f"{c.design}, {c.hardware}, limits {'on' if c.limits else 'off'}, "
                f"Dryden {c.turbulence_ft_s:g}" + (f", {c.fault.label()}" if c.fault else ""))
        groups.setdefault(name, []).append(s)
    if groups:
        fig, axes = plt.subplots(1, len(signals), figsize=(4.2 * len(signals), 3.6),
                                 squeeze=False)
        colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
        if len(groups) > len(colours):
            colours = [plt.get_cmap("tab20")(i % 20) for i in range(len(groups))]
        for ax, signal in zip(axes[0], signals, strict=True):
            for i, (name, members) in enumerate(groups.items()):
                members = sorted(members, key=lambda s: s.case.velocity_ft_s)
                v = [s.case.velocity_ft_s for s in members]
                value, low, high = (np.array([s.rms.get(signal, (math.nan,) * 3)[j]
                                              for s in members]) for j in range(3))
                colour = colours[i % len(colours)]
                ax.plot(v, value, "o-", color=colour, label=name, markersize=3)
                ax.fill_between(v, low, high, color=colour, alpha=0.25, linewidth=0)
            ax.set_xlabel("velocity, ft/s")
            ax.set_ylabel(f"RMS {signal}, {SIGNAL_UNITS[signal]}")
            ax.grid(alpha=0.3)
        handles, labels = axes[0][0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="lower center", ncol=min(3, len(labels)),
                   frameon=False, fontsize=8)
        fig.tight_layout(rect=(0, 0.06 + 0.04 * math.ceil(len(labels) / 3), 1, 1))
        written.append(out / "rms_vs_velocity.png")
        fig.savefig(written[-1], dpi=120)
        plt.close(fig)
    with_peaks = [s for s in statistics if s.peaks]
    if with_peaks:
        fig, axes = plt.subplots(1, len(signals), figsize=(4.2 * len(signals), 3.6),
                                 squeeze=False)
        for ax, signal in zip(axes[0], signals, strict=True):
            for s in with_peaks:
                peaks = np.sort(s.peaks.get(signal, np.array([])))
                if len(peaks) and peaks[-1] > 0.0:
                    survival = 1.0 - np.arange(len(peaks)) / len(peaks)
                    ax.step(peaks, survival, where="post", label=s.case.label())
            ax.set_xlabel(f"level, {SIGNAL_UNITS[signal]}")
            ax.set_ylabel(f"P(peak |{signal}| > level)")
            ax.set_yscale("log")
            ax.grid(alpha=0.3, which="both")
        legend = {}     # every case's curve, also one the first signal lacks (never moved)
        for ax in axes[0]:
            legend.update({label: handle for handle, label in
                           zip(*ax.get_legend_handles_labels(), strict=True)
                           if label not in legend})
        handles, labels = list(legend.values()), list(legend)
        if labels:
            fig.legend(handles, labels, loc="lower center", ncol=min(2, len(labels)),
                       frameon=False, fontsize=7)
        fig.tight_layout(rect=(0, 0.06 + 0.035 * math.ceil(len(labels) / 2), 1, 1))
        written.append(out / "exceedance.png")
        fig.savefig(written[-1], dpi=120)
        plt.close(fig)
    return written
