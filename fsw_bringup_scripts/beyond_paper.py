"""Beyond the paper: margins across the envelope, sample-time and delay limits, flutter and
divergence of fixed gains, and the Z_T_dot-weighted structural-mode designs (issue 11).

``sections(out)`` computes it all (fsw_sas.cases, margins, limits, flutter, structural), writes
its figures ``beyond_*.png`` and ``beyond_paper.json`` into ``out`` and returns the markdown
sections of ``report.md`` (fsw_bringup_scripts.paper_report appends them after the paper's
tables). Every number is computed from the model as it is in this checkout.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from fsw_plant import paper
from fsw_sas.cases import CASES, case_margins, loop_arrays
from fsw_sas.flutter import Boundary, case_roots, open_loop_changes, stability_changes
from fsw_sas.limits import continuous_delay_bound, delay_limit, sample_time_limit
from fsw_sas.margins import (
    REQUIRED_DISK_MARGIN,
    REQUIRED_GAIN_MARGIN_DB,
    REQUIRED_PHASE_MARGIN_DEG,
    Margins,
)
from fsw_sas.saturated import departure_velocity
from fsw_sas.structural import (
    DEFAULT_WEIGHTS,
    FAMILY,
    RECOMMENDED,
    TradePoint,
    trade_family,
)

#: The graph's sample time, s (the plant node's default ``dt`` parameter).
GRAPH_DT_S = 1e-3
#: The analysis sweep, ft/s (the issue's 300-2500 ft/s, 1000 velocities).
SWEEP = np.linspace(300.0, 2500.0, 1000)
#: Table velocities: Table 2's L, D, O, H.
TABLE_VELOCITIES = tuple(paper.VELOCITY_LABELS.values())
#: The gain scheduler's kind of grid (100 ft/s) over the sweep, for the interpolation check.
SCHEDULE_GRID = np.arange(300.0, 2501.0, 100.0)
ORDER = ("rigid/rigid", "rigid", "canard", "flaperon", "both")
#: Horizon of the rate-limited frozen-velocity runs, s.
LIMITED_HORIZON_S = 5.0
#: Z_T_dot weights whose scheduled flaperon designs are swept for the requirement.
SCHEDULED_WEIGHTS = (0.0, 0.05, 0.1, 0.2, 0.5)
GAINS = {"fixed": paper.DESIGN_VELOCITY, "scheduled": None}
MODELS = {"continuous": None, "sampled": GRAPH_DT_S}


def worst_gain_db(m: Margins) -> np.ndarray:
    """The smaller of the upward and downward classical gain margins over the loops, dB."""
    return np.minimum(m.gain_margin_up_db, m.gain_margin_down_db).min(axis=-1)


def worst_phase_deg(m: Margins) -> np.ndarray:
    return m.phase_margin_deg.min(axis=-1)


def intervals(v: np.ndarray, ok: np.ndarray) -> list[tuple[float, float]]:
    """Velocity intervals (ft/s) where ``ok`` holds on the grid ``v``."""
    out, start = [], None
    for k, flag in enumerate(ok):
        if flag and start is None:
            start = k
        if not flag and start is not None:
            out.append((float(v[start]), float(v[k - 1])))
            start = None
    if start is not None:
        out.append((float(v[start]), float(v[-1])))
    return out


def _spans(spans: list[tuple[float, float]]) -> str:
    return ", ".join(f"{a:.0f}-{b:.0f}" for a, b in spans) if spans else "nowhere"


def _f(x: float, fmt: str = ".2f") -> str:
    if x is None or np.isnan(x):
        return "-"
    return "inf" if np.isinf(x) else format(x, fmt)


def compute(progress: Callable[[str], object] = print) -> dict:
    """Every figure of the beyond-the-paper sections (arrays and plain numbers)."""
    t0 = time.perf_counter()
    sweeps = {(name, g, mdl): case_margins(CASES[name], SWEEP, dv, dt=dt)
              for name in ORDER for g, dv in GAINS.items() for mdl, dt in MODELS.items()}
    progress(f"  margins over {len(SWEEP)} velocities x {len(sweeps)} loops "
             f"({time.perf_counter() - t0:.1f} s)")
    points = {(name, g, mdl): case_margins(CASES[name], TABLE_VELOCITIES, dv, dt=dt)
              for name in ORDER for g, dv in GAINS.items() for mdl, dt in MODELS.items()}
    interp = {}
    for name in ORDER:
        m = case_margins(CASES[name], SWEEP, None, dt=GRAPH_DT_S, schedule_grid=SCHEDULE_GRID)
        ref = sweeps[(name, "scheduled", "sampled")]
        diff = np.abs(m.multiloop_disk_margin - ref.multiloop_disk_margin)
        k = int(np.argmax(diff))
        interp[name] = {"max": float(diff[k]), "at_ft_s": float(SWEEP[k]),
                        "median": float(np.median(diff)),
                        "stability_differs_ft_s": _spans(intervals(SWEEP,
                                                                   m.stable != ref.stable))}
    feed, limits = {}, {}
    for name in ORDER:
        a = loop_arrays(CASES[name], [paper.DESIGN_VELOCITY])
        K_y, _ = a.sampled_gains
        feed[name] = {"G_y_D": np.linalg.eigvals((a.G_y @ a.D)[0]),
                      "K_y_D": np.linalg.eigvals((K_y @ a.D)[0]),
                      "L_inf": continuous_delay_bound(a)[0]}
        limits[name] = {kind: {"dt": sample_time_limit(a, kind),
                               "delay": delay_limit(a, GRAPH_DT_S, kind)}
                        for kind in ("classical", "disk")}
    progress(f"  limits, feedthrough ({time.perf_counter() - t0:.1f} s)")
    boundaries = {}
    for name in ORDER:
        case = CASES[name]
        for mdl, dt in MODELS.items():
            roots = case_roots(case, paper.DESIGN_VELOCITY, dt)
            boundaries[(name, mdl)] = {
                d: stability_changes(roots, case.plant_states, paper.DESIGN_VELOCITY, d, dt=dt)
                for d in ("up", "down")}
    open_loop = open_loop_changes(True)
    limited = {name: departure_velocity(CASES[name], paper.DESIGN_VELOCITY,
                                        paper.DESIGN_VELOCITY, SWEEP[-1], dt=GRAPH_DT_S,
                                        duration=LIMITED_HORIZON_S, points=8)
               for name in ORDER}
    progress(f"  stability boundaries ({time.perf_counter() - t0:.1f} s)")
    trades = {fam: trade_family(fam, DEFAULT_WEIGHTS, dt=GRAPH_DT_S) for fam in FAMILY}
    fam, weight = RECOMMENDED
    recommended = trade_family(fam, [0.0, weight], dt=GRAPH_DT_S)
    rec_case = CASES[fam].weighted(weight)
    rec_sweeps = {(g, mdl): case_margins(rec_case, SWEEP, dv, dt=dt)
                  for g, dv in GAINS.items() for mdl, dt in MODELS.items()}
    scheduled_weights = {}
    for w in SCHEDULED_WEIGHTS:
        m = case_margins(CASES[fam].weighted(w), SWEEP, None, dt=GRAPH_DT_S)
        scheduled_weights[w] = {"classical": intervals(SWEEP, m.meets_classical),
                                "disk": intervals(SWEEP, m.meets_disk)}
    progress(f"  structural-mode designs ({time.perf_counter() - t0:.1f} s)")
    return {"sweeps": sweeps, "points": points, "interp": interp, "feed": feed,
            "limits": limits, "boundaries": boundaries, "open_loop": open_loop,
            "limited": limited,
            "trades": trades, "recommended": recommended, "rec_sweeps": rec_sweeps,
            "scheduled_weights": scheduled_weights,
            "seconds": time.perf_counter() - t0}


def margins_figure(out: Path, result: dict, gains: str) -> str:
    """Three rows (multiloop disk margin, worst classical gain margin, worst phase margin)
    by two columns (continuous, sampled at the graph's dt) over the sweep."""
    fig, axes = plt.subplots(3, 2, figsize=(11, 9.5), sharex=True)
    for col, mdl in enumerate(MODELS):
        for name in ORDER:
            m = result["sweeps"][(name, gains, mdl)]
            label = CASES[name].label
            axes[0, col].plot(SWEEP, np.minimum(m.multiloop_disk_margin, 2.5), label=label)
            axes[1, col].plot(SWEEP, np.clip(worst_gain_db(m), 0.0, 30.0), label=label)
            axes[2, col].plot(SWEEP, np.clip(worst_phase_deg(m), 0.0, 180.0), label=label)
        m = result["rec_sweeps"][(gains, mdl)]
        style = {"color": "k", "ls": "--", "lw": 1.2, "label": "recommended (flaperon, w)"}
        axes[0, col].plot(SWEEP, np.minimum(m.multiloop_disk_margin, 2.5), **style)
        axes[1, col].plot(SWEEP, np.clip(worst_gain_db(m), 0.0, 30.0), **style)
        axes[2, col].plot(SWEEP, np.clip(worst_phase_deg(m), 0.0, 180.0), **style)
        for ax, level in zip(axes[:, col], (REQUIRED_DISK_MARGIN, REQUIRED_GAIN_MARGIN_DB,
                                            REQUIRED_PHASE_MARGIN_DEG), strict=True):
            ax.axhline(level, color="r", lw=0.8, ls=":")
            ax.grid(alpha=0.3)
        title = "continuous" if mdl == "continuous" else f"sampled, dt = {GRAPH_DT_S:g} s"
        axes[0, col].set_title(f"{gains} gains, {title}")
        axes[2, col].set_xlabel("velocity, ft/s")
    axes[0, 0].set_ylabel("multiloop disk margin (clipped 2.5)")
    axes[1, 0].set_ylabel("worst classical GM, dB (clipped 30)")
    axes[2, 0].set_ylabel("worst phase margin, deg")
    axes[0, 1].legend(fontsize=7, loc="upper right")
    fig.suptitle("Margins at the actuator inputs (0 = unstable); red: MIL-F-9490D "
                 "6 dB / 45 deg (disk: 0.828)")
    fig.tight_layout()
    name = f"beyond_margins_{gains}.png"
    fig.savefig(out / name, dpi=110)
    plt.close(fig)
    return name


def trade_figure(out: Path, result: dict) -> str:
    """Trade curves over the Z_T_dot weight for the three surface sets."""
    fig, axes = plt.subplots(2, 3, figsize=(13, 7.5))
    w_plot = np.where(DEFAULT_WEIGHTS > 0, DEFAULT_WEIGHTS, DEFAULT_WEIGHTS[1] / 3.0)
    for fam in FAMILY:
        pts: list[TradePoint] = result["trades"][fam]
        axes[0, 0].plot(w_plot, [p.bending_damping for p in pts], "o-", ms=3, label=fam)
        for s in pts[0].rms:
            axes[0, 1].plot(w_plot, [p.rms[s] for p in pts], "o-", ms=3, label=f"{fam}: {s}")
        axes[0, 2].plot(w_plot, [p.gust_q_peak for p in pts], "o-", ms=3, label=f"{fam}: q")
        axes[1, 0].plot(w_plot, [p.gust_z_t_peak for p in pts], "o-", ms=3, label=fam)
        axes[1, 1].plot(w_plot, [p.boundary_up.velocity or np.nan for p in pts], "o-", ms=3,
                        label=f"{fam}: continuous")
        axes[1, 1].plot(w_plot, [p.boundary_up_sampled.velocity or np.nan for p in pts],
                        "x--", ms=3, label=f"{fam}: sampled")
        axes[1, 2].plot(w_plot, [worst_gain_db(p.margins_sampled)[0] for p in pts], "o-",
                        ms=3, label=f"{fam}: GM (dB)")
        axes[1, 2].plot(w_plot, [worst_phase_deg(p.margins_sampled)[0] / 10.0 for p in pts],
                        "x--", ms=3, label=f"{fam}: PM / 10 (deg)")
    titles = ("bending-mode damping ratio", "stick-noise RMS surface, rad",
              "gust peak |q|, rad/s", "gust peak |Z_T|", "fixed-gain boundary, ft/s",
              f"sampled ({GRAPH_DT_S:g} s) worst margins")
    for ax, title in zip(axes.ravel(), titles, strict=True):
        ax.set_xscale("log")
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("Z_T_dot weight (leftmost point: 0)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    axes[1, 2].axhline(REQUIRED_GAIN_MARGIN_DB, color="r", lw=0.8, ls=":")
    axes[1, 2].axhline(REQUIRED_PHASE_MARGIN_DEG / 10.0, color="m", lw=0.8, ls=":")
    axes[0, 0].axvline(RECOMMENDED[1], color="k", lw=0.8, ls="--")
    fig.suptitle(f"Designs with Z_T_dot in the cost, {paper.DESIGN_VELOCITY:g} ft/s, "
                 f"rho = {paper.RHO:g}")
    fig.tight_layout()
    name = "beyond_trade.png"
    fig.savefig(out / name, dpi=110)
    plt.close(fig)
    return name


def _margin_table(result: dict, gains: str) -> str:
    head = ("| design | V ft/s | continuous: disk (DGM dB / DPM deg) | GM up / down dB | "
            "PM deg | MIL | sampled 1 ms: disk (DGM / DPM) | GM up / down dB | PM deg | MIL |")
    lines = [head, "|---|---:|---|---|---:|---|---|---|---:|---|"]
    for name in ORDER:
        for k, v in enumerate(TABLE_VELOCITIES):
            cells = [CASES[name].label, f"{v:.0f}"]
            for mdl in MODELS:
                m = result["points"][(name, gains, mdl)]
                if not m.stable[k]:
                    cells += ["unstable", "-", "-", "no"]
                    continue
                up = np.min(m.gain_margin_up_db[k])
                down = np.min(m.gain_margin_down_db[k])
                cells += [f"{m.multiloop_disk_margin[k]:.3f} ({_f(m.multiloop_gain_margin_db[k])}"
                          f" / {_f(m.multiloop_phase_margin_deg[k], '.1f')})",
                          f"{_f(up)} / {_f(down)}", _f(worst_phase_deg(m)[k], ".1f"),
                          ("classical" if m.meets_classical[k] else "no")
                          + (" + disk" if m.meets_disk[k] else "")]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _where_met(result: dict, gains: str) -> str:
    lines = ["| design | continuous: classical | continuous: disk | sampled: classical | "
             "sampled: disk |", "|---|---|---|---|---|"]
    for name in ORDER:
        cells = [CASES[name].label]
        for mdl in MODELS:
            m = result["sweeps"][(name, gains, mdl)]
            cells += [_spans(intervals(SWEEP, m.meets_classical)),
                      _spans(intervals(SWEEP, m.meets_disk))]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _boundary_text(changes: list[Boundary]) -> str:
    if not changes:
        return "none in range"
    parts = []
    for b in changes:
        verb = "goes unstable" if b.becomes == "unstable" else "restabilizes"
        parts.append(f"{b.velocity:.0f}: {b.mode} {verb} ({b.frequency:.1f} rad/s)")
    return "; ".join(parts)


def _limit_text(x: float | None, dt: float | None = None) -> str:
    if x is None:
        return "beyond the grid"
    if x == 0.0:
        return "none"
    if dt is not None:
        samples = x / dt
        if abs(samples - round(samples)) < 2e-3 and round(samples) > 0:
            return f"just under {round(samples)} sample(s) ({x * 1e3:.2f} ms)"
    return f"{x * 1e3:.2f} ms"


def _trade_table(pts: list[TradePoint]) -> str:
    lines = ["| design | bending root | zeta | RMS rad (Table 6) | gust peak q rad/s | "
             "gust peak Z_T | boundary up ft/s (cont / sampled) | sampled disk | "
             "sampled GM up/down dB, PM deg | MIL (sampled) |",
             "|---|---|---:|---|---:|---:|---|---:|---|---|"]
    for p in pts:
        paper_rms = paper.TABLE6[p.case.name.split("+")[0]]
        rms = ", ".join(f"{s} {v:.4f}" + (f" ({paper_rms[('flaperon', 'canard').index(s)]})"
                                           if p.z_t_dot_weight == 0.0 else "")
                        for s, v in p.rms.items())
        m = p.margins_sampled
        lines.append(
            f"| {p.case.name} | {p.bending_root.real:.2f} +- j{abs(p.bending_root.imag):.2f} | "
            f"{p.bending_damping:.3f} | {rms} | {p.gust_q_peak:.4f} | {p.gust_z_t_peak:.5f} | "
            f"{_f(p.boundary_up.velocity, '.0f')} ({p.boundary_up.mode}) / "
            f"{_f(p.boundary_up_sampled.velocity, '.0f')} ({p.boundary_up_sampled.mode}) | "
            f"{m.multiloop_disk_margin[0]:.3f} | {_f(np.min(m.gain_margin_up_db[0]))}/"
            f"{_f(np.min(m.gain_margin_down_db[0]))}, {_f(worst_phase_deg(m)[0], '.1f')} | "
            f"{'yes' if m.meets_classical[0] else 'no'} |")
    return "\n".join(lines)


def markdown(result: dict, figures: dict[str, str]) -> list[str]:
    """The report sections (markdown strings)."""
    V = paper.DESIGN_VELOCITY
    out = ["# Beyond the paper\n",
           "Everything below goes beyond Gilbert, Schmidt & Weisshaar (1984): analyses of the "
           "same designs the paper does not make. `docs/margins.md` gives the conventions; "
           f"these sections were computed in {result['seconds']:.1f} s.\n"]
    out.append("## Beyond the paper: margins at the actuator inputs\n")
    out.append(
        "Loop broken at the surface inputs (loop at a time, the other loop closed; and both at "
        "once), continuous (Eqs. 9/12) and the graph's sampled law at "
        f"dt = {GRAPH_DT_S:g} s (y_k = C x_k + D v_(k-1), u_k = K_y y_k + K_u u_(k-1), the "
        "design model's n_z feedthrough D_m compensated). Disk margins are balanced (skew 0); "
        "'disk' is the multiloop disk margin with its gain (dB) and phase (deg) margins; "
        "GM/PM are classical, the worst loop. MIL: 'classical' = every loop keeps 6 dB both "
        "ways and 45 deg (MIL-F-9490D); '+ disk' = the multiloop disk keeps 6 dB and 45 deg "
        f"for all inputs at once (alpha >= {REQUIRED_DISK_MARGIN:.3f}).\n")
    for gains in GAINS:
        what = (f"Fixed gains (designed at {V:g} ft/s)" if gains == "fixed"
                else "Scheduled gains (re-synthesized at each velocity, D_m there)")
        out.append(f"### {what}\n")
        out.append(_margin_table(result, gains) + "\n")
        out.append(f"Where the requirement is met over {SWEEP[0]:.0f}-{SWEEP[-1]:.0f} ft/s "
                   f"({len(SWEEP)} velocities), ft/s:\n")
        out.append(_where_met(result, gains) + "\n")
        out.append(f"![margins, {gains} gains]({figures[gains]})\n")
    out.append("Interpolating the schedule linearly between designs every 100 ft/s (as the "
               "gain scheduler does) instead of re-synthesizing at every velocity changes the "
               "sampled multiloop disk margin by (median, largest at):\n")
    lines = ["| design | median | largest | at ft/s | stability differs at ft/s |",
             "|---|---:|---:|---:|---|"]
    for name in ORDER:
        d = result["interp"][name]
        lines.append(f"| {CASES[name].label} | {d['median']:.2g} | {d['max']:.3g} | "
                     f"{d['at_ft_s']:.0f} | {d['stability_differs_ft_s']} |")
    out.append("\n".join(lines) + "\n")
    out.append("## Beyond the paper: what the n_z feedthrough does\n")
    out.append(
        "The LQR return difference at the input, I - G_x (sI - A)^-1 B, satisfies Kalman's "
        "inequality: -6 dB..inf and 60 deg loop at a time, a balanced disk margin >= 2/3. The "
        "output-feedback law measures n_z, which the surfaces drive directly (D != 0), and its "
        "return difference is (I - G_y D)(I - K_x (sI - A)^-1 B): at the design point the "
        "LQR's times the constant I - G_y D. The guarantees do not carry over; the loop also "
        "never rolls off (L(inf) = -G_y D). In the sampled law the factor becomes "
        "(I + K_y D z^-1)^-1: I - G_y D at low frequency but (I - K_y D)^-1 at Nyquist, so as "
        "dt -> 0 the disk margin tends to 1/max(peak of |S - 1/2|, 1/2 + |K_y D|) rather than "
        "to the continuous value (a one-input loop), and off the design point the "
        "uncompensated part K_y (D(V) - D_m) recursion destabilizes the loop at the Nyquist "
        "frequency.\n")
    lines = ["| design | eig(G_y D) | eig(K_y D) | 1/2 + abs(K_y D) (sampled limit) | "
             "abs(L_i(inf)) (continuous) |", "|---|---|---|---|---|"]
    for name in ORDER:
        f = result["feed"][name]
        g = ", ".join(f"{x.real:.3f}" for x in f["G_y_D"])
        k = ", ".join(f"{x.real:.3f}" for x in f["K_y_D"])
        circle = ", ".join(f"{0.5 + abs(x):.3f}" for x in f["K_y_D"])
        linf = ", ".join(f"{x:.3f}" for x in f["L_inf"])
        lines.append(f"| {CASES[name].label} | {g} | {k} | {circle} | {linf} |")
    out.append("\n".join(lines) + "\n")
    out.append("## Beyond the paper: largest sample time and delay at the design point\n")
    out.append(
        f"Largest dt of the sampled law (no extra delay) and largest pure delay at the "
        f"actuator inputs of the sampled loop at dt = {GRAPH_DT_S:g} s that keep 6 dB / 45 deg "
        f"at {V:g} ft/s; 'none' = fails already at the smallest value (dt = 0.1 ms, no delay). "
        "A delay between k and k+1 samples moves the measured feedthrough by one sample at "
        "the instant it reaches k+1, so the limits sit just under whole samples. The "
        "continuous loop keeps 6 dB under no delay at all where abs(L_i(inf)) > 1/2 (all "
        "designs here): a delay turns the feedthrough loop into a circle of that radius.\n")
    lines = ["| design | dt, classical | dt, disk | delay, classical | delay, disk |",
             "|---|---|---|---|---|"]
    for name in ORDER:
        lim = result["limits"][name]
        lines.append(f"| {CASES[name].label} | {_limit_text(lim['classical']['dt'])} | "
                     f"{_limit_text(lim['disk']['dt'])} | "
                     f"{_limit_text(lim['classical']['delay'], GRAPH_DT_S)} | "
                     f"{_limit_text(lim['disk']['delay'], GRAPH_DT_S)} |")
    out.append("\n".join(lines) + "\n")
    out.append("## Beyond the paper: flutter and divergence with fixed gains\n")
    out.append(
        f"Gains fixed at {V:g} ft/s; each change of the number of unstable roots from "
        f"{V:g} ft/s up to 3000 and down to 300 ft/s, bisected to 0.05 ft/s, with the mode "
        "named by the eigenvector of the root that crossed (fsw_sas.flutter). The open loop "
        "is unstable everywhere (pitch divergence); its first further change is listed.\n")
    lines = ["| design | loop | upward | downward |", "|---|---|---|---|"]
    lines.append(f"| open loop (flexible) | - | {_boundary_text(result['open_loop'])} | - |")
    for name in ORDER:
        for mdl in MODELS:
            b = result["boundaries"][(name, mdl)]
            lines.append(f"| {CASES[name].label} | {mdl} | {_boundary_text(b['up'])} | "
                         f"{_boundary_text(b['down'])} |")
    out.append("\n".join(lines) + "\n")
    out.append(
        "The sampled loop's first boundary is the Nyquist-frequency feedthrough mode, which "
        "alternates the surface command every sample; the plant's actuator rate limit (60 "
        f"deg/s, {60.0 * GRAPH_DT_S:g} deg per step) holds it to a small limit cycle. Flown "
        "with the limits (fsw_sas.saturated: frozen velocity, gains fixed at "
        f"{V:g} ft/s, from the sharp gust, {LIMITED_HORIZON_S:g} s), the graph's loop "
        "departs only where an aircraft mode goes unstable:\n")
    lines = ["| design | sampled linear boundary ft/s | departs with the limits ft/s | "
             "reason | steps with a limit active |", "|---|---:|---:|---|---:|"]
    for name in ORDER:
        v, run = result["limited"][name]
        first = next((b for b in result["boundaries"][(name, "sampled")]["up"]
                      if b.becomes == "unstable"), None)
        lines.append(f"| {CASES[name].label} | {_f(first.velocity if first else None, '.0f')}"
                     f" | {_f(v, '.0f') if run else 'none to ' + format(SWEEP[-1], '.0f')} | "
                     f"{run.reason.replace('|', '&#124;') if run else '-'} | "
                     f"{format(run.saturated_fraction, '.0%') if run else '-'} |")
    out.append("\n".join(lines) + "\n")
    fam, weight = RECOMMENDED
    out.append("## Beyond the paper: the structural-mode design (the paper's last sentence)\n")
    out.append(
        "Z_T_dot (and optionally Z_T) weighted in J (`z_t_dot_weight`, `z_t_weight` of "
        "`fsw_sas.synthesis.synthesize` and `fsw_sas.schedule.synthesize_schedule`), with the "
        f"canard, the flaperon and both, at {V:g} ft/s, rho = {paper.RHO:g}. Figures: "
        "bending-mode damping, stick-noise RMS (V = 0.061 (rad/s)^2), peaks of q and Z_T "
        "after the 8.73 ft/s sharp gust, the first instability above the design velocity with "
        "the gains fixed, and the sampled-data margins at the design point.\n")
    out.append(f"![trade curves]({figures['trade']})\n")
    rows = [p for fam_pts in result["trades"].values() for p in fam_pts
            if p.z_t_dot_weight in (0.0, DEFAULT_WEIGHTS[8], DEFAULT_WEIGHTS[11])]
    out.append(_trade_table(rows) + "\n")
    base, rec = result["recommended"]
    out.append(
        f"**Recommended: {fam} only, z_t_dot_weight = {weight:g}** (scheduler parameter "
        f"`z_t_dot_weight`). Beside the paper's Table 5 designs (weight 0, ours):\n")
    out.append(_trade_table([p for fam_pts in result["trades"].values() for p in fam_pts
                             if p.z_t_dot_weight == 0.0] + [rec]) + "\n")
    scheduled = result["rec_sweeps"][("scheduled", "sampled")]
    gains = "; ".join(f"{s}: " + ", ".join(f"{g:.4g}" for g in row)
                      for s, row in zip(rec.case.surfaces, rec.G_x, strict=True))
    out.append(
        f"Its state gains (u0, alpha, theta, q, Z_T, Z_T_dot) are {gains}. It raises the "
        f"bending damping from {base.bending_damping:.3f} to {rec.bending_damping:.3f} with "
        f"less flaperon activity ({base.rms[fam]:.4f} -> {rec.rms[fam]:.4f} rad), a smaller "
        f"Z_T gust peak ({base.gust_z_t_peak:.5f} -> {rec.gust_z_t_peak:.5f}) and the same q "
        f"peak ({base.gust_q_peak:.4f} -> {rec.gust_q_peak:.4f} rad/s), keeps 6 dB / 45 deg "
        f"in the graph's sampled loop (the only Table 5 surface set that does: the canard's "
        f"n_z feedthrough leaves the canard loop under 6 dB), and gives up some fixed-gain "
        f"speed range ({_f(base.boundary_up_sampled.velocity, '.0f')} -> "
        f"{_f(rec.boundary_up_sampled.velocity, '.0f')} ft/s sampled), which scheduling "
        "recovers: with scheduled gains it keeps the requirement over "
        f"{_spans(intervals(SWEEP, scheduled.meets_classical))} ft/s (sampled, classical).\n")
    out.append(
        "A constant weight in a schedule damps the bending mode more at higher dynamic "
        "pressure, where the unweighted design is already well damped, and costs upward gain "
        "margin there (the K_y D feedthrough grows). Where the scheduled flaperon designs "
        "keep 6 dB / 45 deg in the sampled loop, by weight (ft/s):\n")
    lines = ["| z_t_dot_weight | classical | disk |", "|---:|---|---|"]
    for w, spans in result["scheduled_weights"].items():
        lines.append(f"| {w:g} | {_spans(spans['classical'])} | {_spans(spans['disk'])} |")
    out.append("\n".join(lines) + "\n")
    return out


def _jsonable(value):
    if isinstance(value, Boundary):
        return value.as_dict()
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, complex | np.complexfloating):
        return [float(value.real), float(value.imag)]
    if isinstance(value, float | np.floating):
        v = float(value)
        return v if np.isfinite(v) else ("inf" if v > 0 else None if np.isnan(v) else "-inf")
    return value


def document(result: dict) -> dict:
    """The machine-readable part (beyond_paper.json): tables, limits, boundaries, designs."""
    table = {f"{name}|{g}|{mdl}": {f"{v:.0f}": m.row(k) for k, v in enumerate(TABLE_VELOCITIES)}
             for (name, g, mdl), m in result["points"].items()}
    boundaries = {f"{name}|{mdl}": b for (name, mdl), b in result["boundaries"].items()}
    trade = {fam: [{"z_t_dot_weight": p.z_t_dot_weight, "bending_damping": p.bending_damping,
                    "rms_rad": p.rms, "gust_q_peak_rad_s": p.gust_q_peak,
                    "gust_z_t_peak": p.gust_z_t_peak, "boundary_up": p.boundary_up,
                    "boundary_up_sampled": p.boundary_up_sampled,
                    "sampled_margins": p.margins_sampled.row(0)} for p in pts]
             for fam, pts in result["trades"].items()}
    fam, weight = RECOMMENDED
    return _jsonable({"graph_dt_s": GRAPH_DT_S, "margins": table, "limits": result["limits"],
                      "interpolation": result["interp"],
                      "scheduled_weights": {f"{w:g}": v for w, v in
                                            result["scheduled_weights"].items()},
                      "feedthrough": result["feed"], "boundaries": boundaries,
                      "open_loop": result["open_loop"], "trade": trade,
                      "limited_departure_ft_s": {n: v for n, (v, _) in
                                                 result["limited"].items()},
                      "recommended": {"surfaces": fam, "z_t_dot_weight": weight}})


def append_to_report(out: Path, progress: Callable[[str], object] = print) -> None:
    """The hook of ``fsw-paper``: append the sections to ``out``/report.md."""
    text = "\n".join(sections(out, progress))
    with (out / "report.md").open("a") as fh:
        fh.write("\n" + text + "\n")


def sections(out: Path, progress: Callable[[str], object] = print) -> list[str]:
    """Compute, write the figures and beyond_paper.json into ``out``; the markdown sections."""
    progress("beyond the paper: margins, limits, boundaries, structural-mode designs ...")
    result = compute(progress)
    figures = {g: margins_figure(out, result, g) for g in GAINS}
    figures["trade"] = trade_figure(out, result)
    (out / "beyond_paper.json").write_text(json.dumps(document(result), indent=1) + "\n")
    return markdown(result, figures)
