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

from fsw_bringup_scripts.envelope_scenario import Scenario
from fsw_gust.gusts import DRYDEN_HIGH_ALTITUDE_LENGTH_FT, dryden_vertical
from fsw_gust.signals import SignalConfig
from fsw_gust.stick import stick_noise
from fsw_plant import paper
from fsw_plant.actuators import DEFAULT_LIMITS
from fsw_plant.contract.units import M_PER_FT
from fsw_plant.model import SURFACES
from fsw_plant.parameters import load_parameters
from fsw_sas.cases import (
    CASES,
    DesignCase,
    LoopArrays,
    arrays_margins,
    case_margins,
    law_arrays,
    loop_arrays,
)
from fsw_sas.flutter import (
    NYQUIST_MODE,
    Boundary,
    case_roots,
    open_loop_changes,
    stability_changes,
)
from fsw_sas.limits import continuous_delay_bound, delay_limit, sample_time_limit
from fsw_sas.margins import (
    REQUIRED_DISK_MARGIN,
    REQUIRED_GAIN_MARGIN_DB,
    REQUIRED_PHASE_MARGIN_DEG,
    Margins,
)
from fsw_sas.saturated import TOLERANCE_FT_S as DEPARTURE_TOLERANCE_FT_S
from fsw_sas.saturated import departure_velocity, profile_departure
from fsw_sas.structural import (
    CONTINUOUS_CRITERIA,
    CRITERIA,
    DEFAULT_WEIGHTS,
    FAMILY,
    FLUTTER_MARGIN,
    PITCH_GUST_RATIO,
    RECOMMENDED,
    TradePoint,
    bending_authority,
    bending_roots,
    criteria,
    recommend,
    reversal_velocity,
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
#: Z_T_dot weights whose scheduled designs (the recommended surfaces) are swept for the
#: requirement (the recommended weight is added).
SCHEDULED_WEIGHTS = (0.0, 0.3, 1.0, 3.0)
#: The fsw-envelope scenario (its defaults), flown offline for the report.
ENVELOPE = Scenario()
#: Its disturbances: the gust node's default Dryden turbulence (RMS, m/s; scale length
#: MIL-HDBK-1797's, the filter at the design velocity) and the paper's stick noise, seeded.
DRYDEN_SIGMA_M_S = SignalConfig.__dataclass_fields__["dryden_sigma"].default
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


def _key(case: DesignCase) -> tuple:
    """What the margins of a case depend on (a weighted case with weight 0 is its base)."""
    return (case.design_flexible, case.plant_flexible, case.surfaces,
            tuple(sorted(case.synthesis_weights().items())))


class Sweeps:
    """Margins over SWEEP by (case, gains, model), each law and loop built once."""

    def __init__(self) -> None:
        self.arrays: dict[tuple, LoopArrays] = {}
        self.margins: dict[tuple, Margins] = {}

    def __call__(self, case: DesignCase, gains: str, model: str) -> Margins:
        key = (_key(case), gains, model)
        if key not in self.margins:
            if key[:2] not in self.arrays:
                self.arrays[key[:2]] = loop_arrays(case, SWEEP, GAINS[gains])
            self.margins[key] = arrays_margins(self.arrays[key[:2]], dt=MODELS[model])
        return self.margins[key]


def _first_aircraft_mode(changes: list[Boundary]) -> float | None:
    """The first change to an unstable aircraft mode (not the Nyquist feedthrough mode)."""
    return next((b.velocity for b in changes if b.becomes == "unstable"
                 and b.mode != NYQUIST_MODE), None)


def _scheduled_damping(case: DesignCase) -> np.ndarray:
    """Bending damping ratio of the scheduled design of ``case`` at TABLE_VELOCITIES."""
    arrays = loop_arrays(case, TABLE_VELOCITIES, None)
    root, zeta = bending_roots(arrays.closed_loop, case.plant_states)
    return np.where(np.abs(root.imag) < 1e-9 * np.abs(root), 1.0, zeta)


def envelope_disturbances(steps: int) -> tuple[np.ndarray, np.ndarray]:
    """(gust ft/s, stick rad/s) per step of the offline fsw-envelope run: Dryden vertical
    turbulence of DRYDEN_SIGMA_M_S RMS (its filter at the design velocity, the scenario's
    seed) and the Gauss-Markov stick noise (Table 6's variance, the fitted tau_n, seed + 1), as
    the gust node makes them by default."""
    gust = dryden_vertical(steps, ENVELOPE.dt, DRYDEN_SIGMA_M_S / M_PER_FT,
                           DRYDEN_HIGH_ALTITUDE_LENGTH_FT, paper.DESIGN_VELOCITY, ENVELOPE.seed)
    stick = stick_noise(steps, ENVELOPE.dt, variance=paper.STICK_VARIANCE,
                        tau=load_parameters().stick_time_constant, seed=ENVELOPE.seed + 1)
    return gust, stick


def compute(progress: Callable[[str], object] = print) -> dict:
    """Every figure of the beyond-the-paper sections (arrays and plain numbers)."""
    t0 = time.perf_counter()
    V = paper.DESIGN_VELOCITY
    sweep = Sweeps()
    sweeps = {(name, g, mdl): sweep(CASES[name], g, mdl)
              for name in ORDER for g in GAINS for mdl in MODELS}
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
    feed, limits, laws = {}, {}, {}
    for name in ORDER:
        laws[name] = law_arrays(CASES[name], [V], V)
        a = loop_arrays(CASES[name], [V], law=laws[name])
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
            roots = case_roots(case, V, dt, laws[name])
            boundaries[(name, mdl)] = {
                d: stability_changes(roots, case.plant_states, V, d, dt=dt)
                for d in ("up", "down")}
    open_loop = open_loop_changes(True)
    limited = {}
    for name in ORDER:
        guess = _first_aircraft_mode(boundaries[(name, "sampled")]["up"]) or SWEEP[-1]
        limited[name] = departure_velocity(CASES[name], V, V, SWEEP[-1], dt=GRAPH_DT_S,
                                           duration=LIMITED_HORIZON_S, guess=guess)
    progress(f"  stability boundaries, rate-limited departures "
             f"({time.perf_counter() - t0:.1f} s)")
    gust, stick = envelope_disturbances(ENVELOPE.steps)
    law, _ = ENVELOPE.initial_law("fixed")
    case = CASES[ENVELOPE.design]
    envelope = {lim: profile_departure(case, ENVELOPE.fixed_ft_s, ENVELOPE.profile,
                                       ENVELOPE.dt, limits=DEFAULT_LIMITS if lim else None,
                                       gust_ft_s=gust, theta_c=stick,
                                       x0=np.zeros(len(case.plant_states)), law=law)
                for lim in (True, False)}
    column = SURFACES.index(law.surfaces[0])
    stick_rate = {
        "rms_deg_s": float(np.degrees(abs(law.K_c[0]) * np.sqrt(paper.STICK_VARIANCE * 2.0 / (
            load_parameters().stick_time_constant * GRAPH_DT_S)))),
        "limit_deg_s": float(np.degrees(DEFAULT_LIMITS.rate[column]))}
    progress(f"  the graph's fixed-gain departure, offline ({time.perf_counter() - t0:.1f} s)")
    trades = {fam: trade_family(fam, DEFAULT_WEIGHTS, dt=GRAPH_DT_S) for fam in FAMILY}
    fam, weight = RECOMMENDED
    rec = next((p for p in trades[fam] if np.isclose(p.z_t_dot_weight, weight)), None) \
        or trade_family(fam, [weight], dt=GRAPH_DT_S)[0]
    picks = {"graph": recommend(trades), "continuous": recommend(trades, CONTINUOUS_CRITERIA)}
    rec_case = CASES[fam].weighted(weight)
    rec_sweeps = {(g, mdl): sweep(rec_case, g, mdl) for g in GAINS for mdl in MODELS}
    scheduled_weights = {}
    for w in sorted({*SCHEDULED_WEIGHTS, weight}):
        case = CASES[fam].weighted(w)
        m = sweep(case, "scheduled", "sampled")
        scheduled_weights[w] = {"stable": intervals(SWEEP, m.stable),
                                "classical": intervals(SWEEP, m.meets_classical),
                                "disk": intervals(SWEEP, m.meets_disk),
                                "damping": _scheduled_damping(case)}
    physics = {"bending_reversal_ft_s": reversal_velocity("flaperon", "Z_T_dot", 300.0, V + 500.0),
               "lift_reversal_ft_s": reversal_velocity("flaperon", "alpha", V, 3000.0),
               "authority": bending_authority(TABLE_VELOCITIES)}
    progress(f"  structural-mode designs ({time.perf_counter() - t0:.1f} s)")
    return {"sweeps": sweeps, "points": points, "interp": interp, "feed": feed,
            "limits": limits, "boundaries": boundaries, "open_loop": open_loop,
            "limited": limited, "envelope": envelope, "stick_rate": stick_rate,
            "trades": trades, "recommended": rec, "picks": picks, "rec_sweeps": rec_sweeps,
            "scheduled_weights": scheduled_weights, "physics": physics,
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
        style = {"color": "k", "ls": "--", "lw": 1.2,
                 "label": f"recommended ({RECOMMENDED[0]}, w = {RECOMMENDED[1]:g})"}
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


def _mil(m: Margins, k: int) -> str:
    met = [kind for kind, ok in (("classical", m.meets_classical[k]),
                                 ("disk", m.meets_disk[k])) if ok]
    return " + ".join(met) or "no"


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
                          _mil(m, k)]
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


def _family(p: TradePoint) -> str:
    return p.case.name.split("+")[0]


def _trade_table(pts: list[TradePoint]) -> str:
    lines = ["| design | bending root | zeta | RMS rad (Table 6) | gust peak q rad/s | "
             "gust peak Z_T | first instability up ft/s: continuous / sampled / sampled "
             "aircraft mode | sampled disk | sampled GM up/down dB, PM deg | "
             "MIL classical: sampled / continuous |",
             "|---|---|---:|---|---:|---:|---|---:|---|---|"]
    for p in pts:
        paper_rms = paper.TABLE6[_family(p)]
        rms = ", ".join(f"{s} {v:.4f}" + (f" ({paper_rms[('flaperon', 'canard').index(s)]})"
                                           if p.z_t_dot_weight == 0.0 else "")
                        for s, v in p.rms.items())
        m = p.margins_sampled
        lines.append(
            f"| {p.case.name} | {p.bending_root.real:.2f} +- j{abs(p.bending_root.imag):.2f} | "
            f"{p.bending_damping:.3f} | {rms} | {p.gust_q_peak:.4f} | {p.gust_z_t_peak:.5f} | "
            f"{_f(p.boundary_up.velocity, '.0f')} ({p.boundary_up.mode}) / "
            f"{_f(p.boundary_up_sampled.velocity, '.0f')} ({p.boundary_up_sampled.mode}) / "
            f"{_f(p.boundary_up_aircraft.velocity, '.0f')} | "
            f"{m.multiloop_disk_margin[0]:.3f} | {_f(np.min(m.gain_margin_up_db[0]))}/"
            f"{_f(np.min(m.gain_margin_down_db[0]))}, {_f(worst_phase_deg(m)[0], '.1f')} | "
            f"{'yes' if m.meets_classical[0] else 'no'} / "
            f"{'yes' if p.margins.meets_classical[0] else 'no'} |")
    return "\n".join(lines)


def _margins_sections(result: dict, figures: dict[str, str]) -> list[str]:
    V = paper.DESIGN_VELOCITY
    out = ["## Beyond the paper: margins at the actuator inputs\n"]
    out.append(
        "Loop broken at the surface inputs (loop at a time, the other loop closed; and both at "
        "once), continuous (Eqs. 9/12) and the graph's sampled law at "
        f"dt = {GRAPH_DT_S:g} s (y_k = C x_k + D v_(k-1), u_k = K_y y_k + K_u u_(k-1), the "
        "design model's n_z feedthrough D_m compensated). Disk margins are balanced (skew 0); "
        "'disk' is the multiloop disk margin with its gain (dB) and phase (deg) margins; "
        "GM/PM are classical, the worst loop. MIL: 'classical' = every loop keeps 6 dB both "
        "ways and 45 deg (MIL-F-9490D); 'disk' = the multiloop disk keeps 6 dB and 45 deg "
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
    return out


def _feedthrough_sections(result: dict) -> list[str]:
    V = paper.DESIGN_VELOCITY
    out = ["## Beyond the paper: what the n_z feedthrough does\n"]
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
        "frequency. At the design point:\n")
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
    neutral = [CASES[n].label for n in ORDER if np.max(result["feed"][n]["L_inf"]) > 0.5]
    out.append(
        f"Largest dt of the sampled law (no extra delay) and largest pure delay at the "
        f"actuator inputs of the sampled loop at dt = {GRAPH_DT_S:g} s that keep 6 dB / 45 deg "
        f"at {V:g} ft/s; 'none' = fails already at the smallest value (dt = 0.1 ms, no delay). "
        "A delay between k and k+1 samples moves the measured feedthrough by one sample at "
        "the instant it reaches k+1, so a limit the feedthrough sets sits just under a whole "
        "sample. The "
        "continuous loop keeps 6 dB under no delay at all where abs(L_i(inf)) > 1/2 (a delay "
        "turns the feedthrough loop into a circle of that radius): "
        f"{'; '.join(neutral) if neutral else 'no design here'}.\n")
    lines = ["| design | dt, classical | dt, disk | delay, classical | delay, disk |",
             "|---|---|---|---|---|"]
    for name in ORDER:
        lim = result["limits"][name]
        lines.append(f"| {CASES[name].label} | {_limit_text(lim['classical']['dt'])} | "
                     f"{_limit_text(lim['disk']['dt'])} | "
                     f"{_limit_text(lim['classical']['delay'], GRAPH_DT_S)} | "
                     f"{_limit_text(lim['disk']['delay'], GRAPH_DT_S)} |")
    out.append("\n".join(lines) + "\n")
    return out


def _boundary_sections(result: dict) -> list[str]:
    V = paper.DESIGN_VELOCITY
    out = ["## Beyond the paper: flutter and divergence with fixed gains\n"]
    out.append(
        f"Gains fixed at {V:g} ft/s; each change of the number of unstable roots from "
        f"{V:g} ft/s up to 3000 and down to 300 ft/s, located to 0.05 ft/s, with the mode "
        "named by the eigenvector of the root that crossed (fsw_sas.flutter). The open loop "
        "is unstable everywhere (pitch divergence); its further changes are listed.\n")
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
        "with the limits (fsw_sas.saturated.departure_velocity: frozen velocity, gains fixed "
        f"at {V:g} ft/s, from the sharp gust, departure = the plant's bounds within "
        f"{LIMITED_HORIZON_S:g} s, to {DEPARTURE_TOLERANCE_FT_S:g} ft/s), the graph's loop "
        "departs near the first "
        "aircraft-mode boundary instead:\n")
    lines = ["| design | sampled linear boundary ft/s | first aircraft mode ft/s | departs "
             "with the limits ft/s | above the aircraft mode | reason | steps with a limit "
             "active |", "|---|---:|---:|---:|---:|---|---:|"]
    for name in ORDER:
        v, run = result["limited"][name]
        changes = result["boundaries"][(name, "sampled")]["up"]
        first = next((b.velocity for b in changes if b.becomes == "unstable"), None)
        aircraft = _first_aircraft_mode(changes)
        above = (f"{v / aircraft - 1.0:+.1%}" if run and aircraft else "-")
        lines.append(f"| {CASES[name].label} | {_f(first, '.0f')} | {_f(aircraft, '.0f')} | "
                     f"{_f(v, '.0f') if run else 'none to ' + format(SWEEP[-1], '.0f')} | "
                     f"{above} | {run.reason.replace('|', '&#124;') if run else '-'} | "
                     f"{format(run.saturated_fraction, '.0%') if run else '-'} |")
    out.append("\n".join(lines) + "\n")
    e = ENVELOPE
    out.append("## Beyond the paper: the graph's fixed-gain departure, offline\n")
    out.append(
        f"The fsw-envelope scenario's fixed-gain run, flown offline: {CASES[e.design].label}, "
        f"gains fixed at {e.fixed_ft_s:g} ft/s, accelerating from trim at {e.start_ft_s:g} "
        f"to {e.end_ft_s:g} ft/s at {e.acceleration:g} ft/s^2, in Dryden turbulence "
        f"({DRYDEN_SIGMA_M_S:g} m/s RMS, L = {DRYDEN_HIGH_ALTITUDE_LENGTH_FT:g} ft, seed "
        f"{e.seed}) with the stick noise (V = {paper.STICK_VARIANCE:g} (rad/s)^2), the plant "
        "node's frozen-coefficient profile (fsw_sas.saturated.profile_departure). Without "
        "limits it is the loop `fsw-envelope` flies through the graph, whose bags match it "
        "exactly. Beside it, the linear boundaries of the same sampled loop:\n")
    lines = ["| actuator limits | departs at ft/s | reason | limit active from ft/s | sampled "
             "linear boundary | first aircraft mode | continuous | departure vs boundary |",
             "|---|---:|---|---:|---:|---:|---:|---|"]
    for limited, r in result["envelope"].items():
        target = r.aircraft_boundary if limited else r.linear_boundary
        versus = (f"{r.velocity / target.velocity - 1.0:+.1%} of the "
                  f"{'aircraft mode' if limited else 'linear boundary'}"
                  if r.departed and target.velocity else "-")
        lines.append(
            f"| {'the plant node defaults' if limited else 'none'} | {_f(r.velocity, '.0f')} | "
            f"{(r.reason or '-').replace('|', '&#124;')} | {_f(r.saturation_velocity, '.0f')} "
            f"| {_f(r.linear_boundary.velocity, '.0f')} ({r.linear_boundary.mode}) | "
            f"{_f(r.aircraft_boundary.velocity, '.0f')} ({r.aircraft_boundary.mode}) | "
            f"{_f(r.continuous_boundary.velocity, '.0f')} | {versus} |")
    out.append("\n".join(lines) + "\n")
    out.append(
        "An accelerating loop departs past its linear boundary by the speed it gains while "
        "the unstable mode grows from the disturbance's level to the departure bounds, so "
        "the graph's departure is to be compared with this nonlinear prediction of the same "
        "loop, profile and disturbances; it meets the linear boundary only as the "
        "acceleration goes to zero.\n")
    rate = result["stick_rate"]
    out.append(
        "The limits are active from the start because of the stick noise, not the loop: "
        "the Gauss-Markov stick is not differentiable, and sampled at dt its increments "
        "reach the surfaces through the law's direct stick gain K_c, a commanded surface "
        f"rate of RMS abs(K_c) sigma sqrt(2 / (tau_n dt)) = {rate['rms_deg_s']:.0f} deg/s "
        f"against the {rate['limit_deg_s']:.0f} deg/s rate limit (here "
        f"{result['envelope'][True].limited_fraction:.0%} of the steps flown with a limit "
        "active). A run in the paper's stick noise at 1 ms is rate-limited at every speed.\n")
    return out


def _structural_sections(result: dict, figures: dict[str, str]) -> list[str]:
    V = paper.DESIGN_VELOCITY
    trades, rec, picks = result["trades"], result["recommended"], result["picks"]
    fam, weight = RECOMMENDED
    out = ["## Beyond the paper: the structural-mode design (the paper's last sentence)\n"]
    out.append(
        "Z_T_dot (and optionally Z_T) weighted in J (`z_t_dot_weight`, `z_t_weight` of "
        "`fsw_sas.synthesis.synthesize` and `fsw_sas.schedule.synthesize_schedule`), with the "
        f"canard, the flaperon and both, at {V:g} ft/s, rho = {paper.RHO:g}. Figures: "
        f"bending-mode damping, stick-noise RMS (V = {paper.STICK_VARIANCE:g} (rad/s)^2), "
        f"peaks of q and Z_T after the {paper.SHARP_GUST_FT_S:g} ft/s sharp gust, the first "
        "instability above the design velocity with the gains fixed, and the sampled-data "
        "margins at the design point.\n")
    out.append(f"![trade curves]({figures['trade']})\n")
    shown = (0.0, 0.1, 1.0, 10.0)
    out.append(_trade_table([p for pts in trades.values() for p in pts
                             if any(np.isclose(p.z_t_dot_weight, w) for w in shown)]) + "\n")
    phys = result["physics"]
    authority = phys["authority"]
    k = TABLE_VELOCITIES.index(V)
    ratio = authority["canard"][k] / authority["flaperon"][k]
    out.append(
        "**Which surface can damp the bending mode here.** The modal controllability of the "
        "bending mode (|T^-1 B|, Eq. 13, per rad) at "
        + ", ".join(f"{v:g}" for v in TABLE_VELOCITIES) + " ft/s is "
        + "; ".join(f"{s} " + ", ".join(f"{x:.0f}" for x in authority[s]) for s in authority)
        + f". At {V:g} ft/s the canard's is {ratio:.1f} "
        "times the flaperon's: the flaperon's generalized bending force changes sign at "
        f"{_f(phys['bending_reversal_ft_s'], '.0f')} ft/s, below its lift reversal at "
        f"{_f(phys['lift_reversal_ft_s'], '.0f')} ft/s. Its nose-down hinge moment twists the "
        "wing, and the lift the twist removes sits on the outer wing, where the bending shape "
        "is largest, so it cancels the flap's own bending force at a lower dynamic pressure "
        "than its lift. The design point sits just above that cancellation, where a weight on "
        "Z_T_dot buys the flaperon little damping and costs pitch response; the canard (at "
        "the nose, driving the free-free mode through the rigid pitch and heave) damps it "
        "strongly.\n")
    out.append(
        "**Criteria** (fsw_sas.structural.criteria, at the design point with the gains fixed, "
        "against the unweighted design of the same surfaces): "
        f"(1) {CRITERIA[0]}: MIL-F-9490D loop at a time in the graph's sampled loop; "
        f"(2) {CRITERIA[1]}: the sampled loop's first aircraft-mode instability at least "
        f"{FLUTTER_MARGIN:g} V (MIL-A-8870's 15 % on speed); (3) {CRITERIA[2]}: at most "
        f"{PITCH_GUST_RATIO:g} times the unweighted design's; (4) {CRITERIA[3]}: no surface "
        "more active. Among the designs meeting all four, the largest bending damping.\n")
    lines = ["| surfaces | criteria met by the unweighted design | best weight meeting all | "
             "its zeta | best meeting (2)-(4) with the continuous loop's 6 dB / 45 deg | "
             "its zeta |", "|---|---|---:|---:|---:|---:|"]
    for family, pts in trades.items():
        base = pts[0]
        met = criteria(base, base)
        best = recommend({family: pts})
        alt = recommend({family: pts}, CONTINUOUS_CRITERIA)
        lines.append(
            f"| {family} | {', '.join(n for n in CRITERIA if met[n]) or 'none'} | "
            f"{_f(best.z_t_dot_weight, '.3g') if best else 'none'} | "
            f"{_f(best.bending_damping, '.3f') if best else '-'} | "
            f"{_f(alt.z_t_dot_weight, '.3g') if alt else 'none'} | "
            f"{_f(alt.bending_damping, '.3f') if alt else '-'} |")
    out.append("\n".join(lines) + "\n")
    graph, cont = picks["graph"], picks["continuous"]
    base = trades[fam][0]
    out.append(
        f"**Recommended: {fam}, z_t_dot_weight = {weight:g}** (fsw_sas.structural.RECOMMENDED; "
        f"the criteria pick {graph.case.name if graph else 'nothing'}). Beside the paper's "
        "Table 5 designs (weight 0, this model):\n")
    out.append(_trade_table([pts[0] for pts in trades.values()] + [rec]) + "\n")
    out.append(
        f"It raises the bending damping from {base.bending_damping:.3f} to "
        f"{rec.bending_damping:.3f}, with flaperon RMS {base.rms[fam]:.4f} -> "
        f"{rec.rms[fam]:.4f} rad, Z_T gust peak {base.gust_z_t_peak:.5f} -> "
        f"{rec.gust_z_t_peak:.5f}, q gust peak {base.gust_q_peak:.4f} -> {rec.gust_q_peak:.4f} "
        f"rad/s and the fixed-gain aircraft-mode boundary "
        f"{_f(base.boundary_up_aircraft.velocity, '.0f')} -> "
        f"{_f(rec.boundary_up_aircraft.velocity, '.0f')} ft/s. With the continuous loop's "
        f"margins in place of the sampled loop's, the criteria would pick "
        f"{cont.case.name if cont else 'nothing'}"
        + (f" (zeta {cont.bending_damping:.3f})" if cont else "")
        + ": the canard is the surface that damps this bending mode, but the graph's sampled "
        "law leaves no canard loop 6 dB (the n_z feedthrough section).\n")
    out.append(
        "In a schedule the weight pays where the flaperon has bending authority, away from "
        "its bending-force reversal. The scheduled designs with the recommended surfaces, by "
        "weight: where their sampled loop is stable and where it keeps 6 dB / 45 deg (ft/s), "
        "and their bending "
        "damping at " + ", ".join(f"{v:g}" for v in TABLE_VELOCITIES) + " ft/s (1 = the "
        "bending root is real, overdamped):\n")
    lines = ["| z_t_dot_weight | stable | classical | disk | bending damping |",
             "|---:|---|---|---|---|"]
    for w, d in result["scheduled_weights"].items():
        lines.append(f"| {w:g} | {_spans(d['stable'])} | {_spans(d['classical'])} | "
                     f"{_spans(d['disk'])} | "
                     + ", ".join(f"{z:.3f}" for z in d["damping"]) + " |")
    out.append("\n".join(lines) + "\n")
    gains = "; ".join(f"{s}: " + ", ".join(f"{g:.4g}" for g in row)
                      for s, row in zip(rec.case.surfaces, rec.G_x, strict=True))
    out.append(
        f"Its state gains (u0, alpha, theta, q, Z_T, Z_T_dot) at {V:g} ft/s are {gains}. To fly "
        "it in the graph: the law `fsw_sas.structural.recommended_law()` (a ControlLaw for the "
        "graph's `law`), or the gain scheduler with `flexible_design: true`, `gamma: "
        f"{paper.DESIGN_WEIGHTS[fam][0]:g}`, `beta: {paper.DESIGN_WEIGHTS[fam][1]:g}`, "
        f"`z_t_dot_weight: {weight:g}`.\n")
    return out


def markdown(result: dict, figures: dict[str, str]) -> list[str]:
    """The report sections (markdown strings)."""
    out = ["# Beyond the paper\n",
           "Everything below goes beyond Gilbert, Schmidt & Weisshaar (1984): analyses of the "
           "same designs the paper does not make. `docs/margins.md` gives the methods and "
           f"conventions; these sections were computed in {result['seconds']:.1f} s.\n"]
    return (out + _margins_sections(result, figures) + _feedthrough_sections(result)
            + _boundary_sections(result) + _structural_sections(result, figures))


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


def _trade_row(p: TradePoint) -> dict:
    return {"surfaces": list(p.case.surfaces), "z_t_dot_weight": p.z_t_dot_weight,
            "z_t_weight": p.z_t_weight, "bending_root": p.bending_root,
            "bending_damping": p.bending_damping, "rms_rad": p.rms,
            "gust_q_peak_rad_s": p.gust_q_peak, "gust_z_t_peak": p.gust_z_t_peak,
            "boundary_up": p.boundary_up, "boundary_up_sampled": p.boundary_up_sampled,
            "boundary_up_aircraft": p.boundary_up_aircraft,
            "margins": p.margins.row(0), "sampled_margins": p.margins_sampled.row(0),
            "state_gains": p.G_x}


def document(result: dict) -> dict:
    """The machine-readable part (beyond_paper.json): tables, limits, boundaries, designs."""
    table = {f"{name}|{g}|{mdl}": {f"{v:.0f}": m.row(k) for k, v in enumerate(TABLE_VELOCITIES)}
             for (name, g, mdl), m in result["points"].items()}
    boundaries = {f"{name}|{mdl}": b for (name, mdl), b in result["boundaries"].items()}
    trade = {fam: [_trade_row(p) for p in pts] for fam, pts in result["trades"].items()}
    fam, weight = RECOMMENDED
    base = result["trades"][fam][0]
    envelope = {("limited" if lim else "unlimited"): {
        "departure_ft_s": r.velocity, "time_s": r.time, "reason": r.reason,
        "saturation_from_ft_s": r.saturation_velocity, "limited_fraction": r.limited_fraction,
        "linear_boundary": r.linear_boundary, "aircraft_boundary": r.aircraft_boundary,
        "continuous_boundary": r.continuous_boundary} for lim, r in result["envelope"].items()}
    return _jsonable({
        "graph_dt_s": GRAPH_DT_S, "margins": table, "limits": result["limits"],
        "interpolation": result["interp"],
        "scheduled_weights": {f"{w:g}": v for w, v in result["scheduled_weights"].items()},
        "feedthrough": result["feed"], "boundaries": boundaries,
        "open_loop": result["open_loop"], "trade": trade,
        "limited_departure_ft_s": {n: v for n, (v, _) in result["limited"].items()},
        "envelope": {"case": ENVELOPE.design, "ramp_ft_s_ft_s2": (
            ENVELOPE.start_ft_s, ENVELOPE.end_ft_s, ENVELOPE.acceleration),
            "dryden_sigma_m_s": DRYDEN_SIGMA_M_S, "seed": ENVELOPE.seed, **envelope},
        "physics": result["physics"], "stick_rate": result["stick_rate"],
        "recommended": {"surfaces": fam, "z_t_dot_weight": weight,
                        "criteria": criteria(result["recommended"], base),
                        "design": _trade_row(result["recommended"]),
                        "picked": {k: None if p is None else p.case.name
                                   for k, p in result["picks"].items()}}})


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
