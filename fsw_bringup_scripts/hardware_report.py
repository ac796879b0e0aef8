"""The hardware study as a report: ``python -m fsw_bringup_scripts.hardware_report --output DIR``
writes DIR/hardware.md (tables) and DIR/hardware.json.

What it computes (fsw_sas.hardware_study, every figure in the loop that flies):

1. the profiles, every number beside its source (docs/hardware.md gives the references);
2. the build-up: each of the paper's designs (fixed at the design velocity) on the paper's
   model, continuous and at the graph's 1 ms, then with the x29 servos at 1 ms, at 40 Hz,
   with the delay and with the filters, flown as printed and with the servo-model
   compensation: which part of the sampled margin collapse was the algebraic loop;
3. the paper's designs on each profile: margins, first instabilities, bending damping, the
   sharp gust's q peak, stick-noise activity;
4. designs made on the hardware (the weight grid at the design velocity) and the
   recommendation per profile (ideal: fsw_sas.structural's; x29: hardware_study.recommend);
5. the band: the best design on the weight grid at each of BAND_VELOCITIES, and the
   recommended weights flown scheduled and with fixed gains over the envelope;
6. fsw-envelope's ramp (600 -> 2400 ft/s in its Dryden turbulence and stick noise) flown
   offline on x29 with the recommended weights, scheduled and fixed.

Exit codes: 0 written; 2 a bad argument (one line on stderr).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fsw_bringup_scripts.beyond_paper import ENVELOPE, envelope_disturbances
from fsw_bringup_scripts.cli import OneLineArgumentParser, output_dir
from fsw_plant.hardware.computer import FlightComputer
from fsw_plant.hardware.plant import HardwarePlant
from fsw_plant.hardware.profiles import IDEAL, X29, HardwareProfile
from fsw_plant.paper import DESIGN_VELOCITY
from fsw_sas.cases import CASES
from fsw_sas.frame_law import FrameLaw
from fsw_sas.hardware_design import design_on_hardware, schedule_on_hardware
from fsw_sas.hardware_margins import frame_loop_arrays, frame_margins
from fsw_sas.hardware_offline import fly_hardware
from fsw_sas.hardware_study import (
    DT,
    Candidate,
    DelayBound,
    Figures,
    buildup,
    delay_bound,
    figures,
    ideal_figures,
    recommend,
    search,
)
from fsw_sas.margin_algorithms import disk_gain_phase
from fsw_sas.margins import REQUIRED_DISK_MARGIN, Margins
from fsw_sas.saturated import fixed_law
from fsw_sas.structural import RECOMMENDED, recommended_law

#: The paper's designs of the study (fsw_sas.cases names).
PAPER_DESIGNS = ("rigid", "canard", "flaperon", "both")
#: Table 5's surface sets, the families of designs on hardware.
FAMILIES = ("canard", "flaperon", "both")
#: Velocities of the band's per-velocity search, ft/s.
BAND_VELOCITIES = (400.0, 600.0, 800.0, 1000.0, 1200.0, 1400.0, 1600.0, 2000.0)
#: Velocities of the recommended weights' sweep, ft/s.
SWEEP = np.arange(300.0, 2501.0, 25.0)
#: Computation delays of the sensitivity table, s (x29's assumed 10 ms among them).
DELAYS = (0.0, 0.005, 0.010, 0.015, 0.020, 0.025)


@dataclass(frozen=True)
class HardwareReport:
    """Everything the report tabulates (module doc)."""

    profiles: list[dict]
    buildup: dict[str, list[tuple[str, Margins]]]
    paper: dict[str, dict[str, Figures]]
    candidates: dict[str, list[Candidate]]
    recommended: dict[str, Figures]
    recommended_weights: dict | None
    band: list[dict]
    sweep: dict[str, Margins]
    ramp: dict[str, dict]
    delays: list[dict]


def profile_rows(profile: HardwareProfile) -> dict:
    """A profile's numbers in SI-ish units for the table (deg, deg/s, rad/s, ms)."""
    if profile.ideal:
        return {"name": profile.name, "description": profile.description}
    servos = {s: {"bandwidth_rad_s": sv.bandwidth_rad_s, "order": sv.order,
                  "damping": sv.damping, "rate_limit_deg_s": math.degrees(sv.rate_limit_rad_s),
                  "travel_deg": math.degrees(sv.position_limit_rad)}
              for s, sv in profile.servos.items()}
    sensors = {y: {"bandwidth_rad_s": sn.bandwidth_rad_s, "damping": sn.damping,
                   "noise": sn.noise, "bias": sn.bias} for y, sn in profile.sensors.items()}
    return {"name": profile.name, "description": profile.description, "servos": servos,
            "sensors": sensors, "frame_ms": 1e3 * profile.computer.frame(DT),
            "delay_ms": 1e3 * profile.computer.delay_s}


def _paper_figures() -> dict[str, dict[str, Figures]]:
    out = {}
    for name in PAPER_DESIGNS:
        case = CASES[name]
        law = fixed_law(case, DESIGN_VELOCITY)
        row = {"ideal": ideal_figures(case.label, case, law)}
        if case.plant_flexible:
            row["x29 compensated"] = figures(f"{case.label}, compensated", X29,
                                             FrameLaw.compensated(law, X29, DT))
            row["x29 as printed"] = figures(f"{case.label}, as printed", X29,
                                            FrameLaw.literal(law))
        out[name] = row
    return out


def _band() -> list[dict]:
    rows = []
    for v in BAND_VELOCITIES:
        for family in FAMILIES:
            law = fixed_law(CASES[family], v)
            paper = figures(family, X29, FrameLaw.compensated(law, X29, DT), v, activity=False)
            candidates = search(X29, family, paper, v)
            best = max(candidates, key=lambda c: float(c.figures.margins.multiloop_disk_margin[0]))
            chosen = recommend(candidates)
            rows.append({"velocity_ft_s": v, "surfaces": family,
                         "best_multiloop_disk_margin": float(
                             best.figures.margins.multiloop_disk_margin[0]),
                         "best_label": best.figures.label,
                         "meets_disk": bool(best.figures.margins.meets_disk[0]),
                         "classical_designs": sum(bool(c.figures.margins.meets_classical[0])
                                                  for c in candidates),
                         "recommended": None if chosen is None else chosen.figures.label,
                         "paper_multiloop_disk_margin": float(
                             paper.margins.multiloop_disk_margin[0]),
                         "delay_bound_disk_margin": delay_bound(X29, v).disk_margin()})
    return rows


def _ramp(weights: dict) -> dict[str, dict]:
    gust, stick = envelope_disturbances(ENVELOPE.steps)
    laws = {"scheduled": schedule_on_hardware(X29, ENVELOPE.grid, DT, **weights),
            "fixed": design_on_hardware(X29, DESIGN_VELOCITY, DT, **weights).law}
    out = {}
    for name, law in laws.items():
        plant = HardwarePlant(ENVELOPE.start_ft_s, DT, X29, profile=ENVELOPE.profile,
                              seed=ENVELOPE.seed + 2)
        run = fly_hardware(plant, law, gust, stick)
        out[name] = {"departed": run.departed, "velocity_ft_s": plant.velocity_ft_s,
                     "time_s": float(run.t[-1]), "frames": len(run.frames),
                     "rate_limited_frames": run.rate_limited_frames,
                     "position_limited_steps": run.position_limited_steps}
    return out


def _delays(weights: dict) -> list[dict]:
    """The recommended weights designed for, and the paper's combined design flown on, x29
    with each of DELAYS: how much the assumed delay matters."""
    rows = []
    paper = fixed_law(CASES["both"], DESIGN_VELOCITY)
    for delay in DELAYS:
        hardware = X29.with_(f"x29, delay {1e3 * delay:g} ms",
                             computer=FlightComputer(X29.computer.frame_s, delay))
        design = design_on_hardware(hardware, DESIGN_VELOCITY, DT, **weights)
        ours = frame_margins(frame_loop_arrays(hardware, [DESIGN_VELOCITY], design.law, DT))
        theirs = frame_margins(frame_loop_arrays(
            hardware, [DESIGN_VELOCITY], FrameLaw.compensated(paper, hardware, DT), DT))
        rows.append({"delay_ms": 1e3 * delay, "designed": ours.row(0), "paper": theirs.row(0)})
    return rows


def compute() -> HardwareReport:
    """The whole study (module doc); about a minute on one core."""
    paper = _paper_figures()
    candidates = {f: search(X29, f, paper[f]["x29 compensated"]) for f in FAMILIES}
    chosen = recommend([c for cs in candidates.values() for c in cs])
    surfaces, weight = RECOMMENDED
    recommended = {"ideal": ideal_figures(f"{surfaces}, Z_T_dot weight {weight:g}",
                                          CASES[surfaces].weighted(weight), recommended_law())}
    weights = None
    sweep, ramp, delays = {}, {}, []
    if chosen is not None:
        recommended["x29"] = chosen.figures
        case = CASES[chosen.surfaces]
        weights = {"rho": chosen.rho, "gamma": case.gamma, "beta": case.beta,
                   "z_t_dot_weight": chosen.z_t_dot_weight, "rate_weight": chosen.rate_weight}
        scheduled = schedule_on_hardware(X29, SWEEP, DT, **weights)
        sweep = {"scheduled": frame_margins(frame_loop_arrays(X29, SWEEP, list(scheduled.laws),
                                                              DT)),
                 "fixed": frame_margins(frame_loop_arrays(X29, SWEEP, chosen.law, DT))}
        ramp = _ramp(weights)
        delays = _delays(weights)
    return HardwareReport([profile_rows(p) for p in (IDEAL, X29)],
                          {n: buildup(CASES[n], X29) for n in FAMILIES}, paper, candidates,
                          recommended, weights, _band(), sweep, ramp, delays)


def _fmt(x: float, digits: int = 3) -> str:
    if x is None:
        return "none"
    if isinstance(x, float) and not math.isfinite(x):
        return "inf" if x > 0 else "-inf" if x < 0 else "nan"
    return f"{x:.{digits}g}"


def bound_lines(bound: DelayBound, achieved: float) -> list[str]:
    """The physical limit on the multiloop disk margin (fsw_sas.hardware_study.delay_bound)
    beside ``achieved``, as a paragraph."""
    ms = {k: 1e3 * v for k, v in bound.lags.items()}
    limit = bound.disk_margin()
    gain, phase = disk_gain_phase(limit)
    needed = math.log(1.0 / REQUIRED_DISK_MARGIN + 0.5) / bound.unstable_root
    return [f"The physical limit at {bound.velocity:g} ft/s: the airframe's unstable root is "
            f"p = {bound.unstable_root:.2f} 1/s and the loop's delay tau = servo lag "
            f"{ms['servo']:.1f} + half the frame {ms['hold']:.1f} + computation delay "
            f"{ms['delay']:.1f} + filter group delay {ms['filter']:.1f} = {1e3 * bound.tau:.1f} "
            f"ms, so any law's |T| at the servo inputs peaks at least at e^(p tau) = "
            f"{bound.peak_t():.3f} and its multiloop disk margin is at most 1 / (e^(p tau) - "
            f"1/2) = {limit:.3f} ({float(gain):.1f} dB / {float(phase):.1f} deg): the target "
            f"{REQUIRED_DISK_MARGIN:.3f} would need tau <= {1e3 * needed:.1f} ms. The design "
            f"made on x29 reaches {achieved:.3f}, {100 * achieved / limit:.0f} % of the limit. "
            f"The true delays alone (the hold and the computation, {1e3 * bound.pure_delay:.1f} "
            f"ms) would allow {bound.disk_margin(bound.pure_delay):.2f}; counting the servo's "
            "and the filters' lags as delay makes the limit an estimate, not a theorem (they "
            "are minimum phase: a law can lead part of them back, paying with "
            "gain at the bending mode and up to the frame's Nyquist frequency). "
            "docs/hardware.md gives the argument and its source.",
            ""]


def bending_cell(damping: float) -> str:
    """A bending damping ratio to four decimals: the paper's designs move the airframe's
    root by a few 1e-4, which three figures hide."""
    return f"{damping:.4f}"


def _margin_cells(m: Margins) -> list[str]:
    """stable, multiloop disk, per loop disk, PM, GM up/down, MIL-F-9490D classical/disk."""
    loops = ", ".join(_fmt(float(a)) for a in m.disk_margin[0])
    pm = ", ".join(_fmt(float(a), 3) for a in m.phase_margin_deg[0])
    gm = ", ".join(f"{_fmt(float(u))}/{_fmt(float(d))}"
                   for u, d in zip(m.gain_margin_up_db[0], m.gain_margin_down_db[0],
                                   strict=True))
    return ["yes" if m.stable[0] else "no", _fmt(float(m.multiloop_disk_margin[0])), loops,
            pm, gm, "yes" if m.meets_classical[0] else "no", "yes" if m.meets_disk[0] else "no"]


MARGIN_HEAD = ["stable", "multiloop disk", "disk per loop", "PM deg", "GM up/down dB",
               "6 dB / 45 deg", "disk >= 0.828"]


def _table(head: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(head) + " |", "|" + "---|" * len(head),
            *("| " + " | ".join(r) + " |" for r in rows), ""]


def _figure_row(label: str, f: Figures) -> list[str]:
    stick = f.activity
    rms = "-" if stick is None else ", ".join(f"{math.degrees(x):.3g}" for x in stick.position_rms)
    rate = "-" if stick is None else ", ".join(f"{math.degrees(x):.3g}" for x in stick.rate_rms)
    share = "-" if stick is None else ", ".join(f"{100 * x:.3g}" for x in
                                                stick.rate_limited_share)
    bound = f"{_fmt(f.upper.velocity, 4)} ({f.upper.mode or '-'}) / {_fmt(f.lower.velocity, 4)}"
    tracking = "-" if stick is None else _fmt(stick.tracking_rms)
    return [label, *_margin_cells(f.margins), bound, bending_cell(f.bending_damping),
            _fmt(f.gust_q_peak), rms, rate, share, tracking]


FIGURE_HEAD = ["design", *MARGIN_HEAD, "first instability up (mode) / down, ft/s",
               "bending damping", "gust q peak rad/s", "stick RMS deg", "stick rate RMS deg/s",
               "% steps beyond rate limit", "q - theta_c RMS rad/s"]


def markdown(report: HardwareReport) -> str:
    """The report's tables (module doc)."""
    lines = ["# Hardware: the paper's designs on servos, sensors and a 40 Hz computer", ""]
    lines += ["## 2. Build-up at 1000 ft/s (gains fixed there)", ""]
    for name, steps in report.buildup.items():
        lines += [f"### {CASES[name].label}", ""]
        lines += _table(["loop", *MARGIN_HEAD], [[s, *_margin_cells(m)] for s, m in steps])
    lines += ["## 3. The paper's designs on each profile (1000 ft/s)", ""]
    rows = [_figure_row(f"{name}: {kind}", f) for name, row in report.paper.items()
            for kind, f in row.items()]
    lines += _table(FIGURE_HEAD, rows)
    lines += ["## 4. Recommended designs", ""]
    lines += _table(FIGURE_HEAD, [_figure_row(f"{p}: {f.label}", f)
                                  for p, f in report.recommended.items()])
    if report.recommended_weights:
        lines += [f"x29 weights: {report.recommended_weights}", ""]
    passing = [c for cs in report.candidates.values() for c in cs if c.passes]
    lines += [f"Designs on x29 meeting every criterion at 1000 ft/s: {len(passing)} of "
              f"{sum(len(c) for c in report.candidates.values())}.", ""]
    if "x29" in report.recommended:
        lines += bound_lines(delay_bound(X29),
                             float(report.recommended["x29"].margins.multiloop_disk_margin[0]))
    lines += ["## 5. The band: the best design of the weight grid at each velocity (x29)", ""]
    lines += _table(["V ft/s", "surfaces", "best multiloop disk", "best design",
                     "classical designs", "recommended there", "paper's (compensated)",
                     "limit 1 / (e^(p tau) - 1/2)"],
                    [[_fmt(r["velocity_ft_s"], 4), r["surfaces"],
                      _fmt(r["best_multiloop_disk_margin"]), r["best_label"],
                      str(r["classical_designs"]), r["recommended"] or "none",
                      _fmt(r["paper_multiloop_disk_margin"]),
                      _fmt(r["delay_bound_disk_margin"])] for r in report.band])
    above = [f"{r['surfaces']} at {_fmt(r['velocity_ft_s'], 4)} ft/s" for r in report.band
             if r["best_multiloop_disk_margin"] > r["delay_bound_disk_margin"]]
    lines += ["Best designs above the limit estimate (their law leads part of the servo's and "
              f"the filters' lags back): {', '.join(above) or 'none'}.", ""]
    for kind, m in report.sweep.items():
        ok = SWEEP[m.meets_classical]
        disk = SWEEP[m.meets_disk]
        where = f"{_fmt(ok.min(), 4)}..{_fmt(ok.max(), 4)} ft/s" if ok.size else "nowhere"
        lines += [f"Recommended weights, {kind}: 6 dB / 45 deg over {where} ({ok.size} of "
                  f"{SWEEP.size} velocities); disk >= 0.828 at {disk.size} velocities.", ""]
    lines += ["## 5b. The assumed delay (1000 ft/s, x29 otherwise)", ""]
    lines += _table(["delay ms", "designed: multiloop disk", "designed: PM deg",
                     "designed: 6 dB / 45 deg", "paper's both: multiloop disk",
                     "paper's both: PM deg"],
                    [[_fmt(r["delay_ms"]), _fmt(r["designed"]["multiloop"]["disk_margin"]),
                      ", ".join(_fmt(x["classical"]["phase_margin_deg"])
                                for x in r["designed"]["loops"].values()),
                      "yes" if r["designed"]["meets_mil_f_9490d"]["classical"] else "no",
                      _fmt(r["paper"]["multiloop"]["disk_margin"]),
                      ", ".join(_fmt(x["classical"]["phase_margin_deg"])
                                for x in r["paper"]["loops"].values())] for r in report.delays])
    lines += ["## 6. fsw-envelope's ramp on x29, offline", ""]
    lines += _table(["flight", "departed", "at ft/s", "time s", "frames at a rate limit"],
                    [[k, v["departed"].replace("|", "\\|") or "no", _fmt(v["velocity_ft_s"], 4),
                      _fmt(v["time_s"], 4), f"{v['rate_limited_frames']} of {v['frames']}"]
                     for k, v in report.ramp.items()])
    return "\n".join(lines)


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer | np.bool_):
        return value.item()
    return value


def document(report: HardwareReport) -> dict:
    """The report as JSON-ready data (non-finite numbers as null)."""
    return _jsonable({
        "profiles": report.profiles,
        "buildup": {n: [{"loop": s, **m.row(0)} for s, m in steps]
                    for n, steps in report.buildup.items()},
        "paper": {n: {k: f.as_dict() for k, f in row.items()}
                  for n, row in report.paper.items()},
        "recommended": {p: f.as_dict() for p, f in report.recommended.items()},
        "recommended_weights": report.recommended_weights,
        "band": report.band, "ramp": report.ramp, "delays": report.delays,
        "sweep": {k: {"velocities_ft_s": SWEEP.tolist(),
                      "meets_classical": m.meets_classical.tolist(),
                      "multiloop_disk_margin": m.multiloop_disk_margin.tolist()}
                  for k, m in report.sweep.items()}})


def main(argv: list[str] | None = None) -> int:
    """``python -m fsw_bringup_scripts.hardware_report --output DIR``; returns the status."""
    parser = OneLineArgumentParser(prog="hardware_report", description=__doc__.split("\n\n")[0])
    parser.add_argument("--output", type=output_dir, required=True,
                        help="directory to write into (created with its parents if missing)")
    args = parser.parse_args(argv)
    from threadpoolctl import threadpool_limits

    with threadpool_limits(1):
        report = compute()
    directory = Path(args.output)
    directory.mkdir(parents=True, exist_ok=True)
    (directory / "hardware.md").write_text(markdown(report) + "\n")
    (directory / "hardware.json").write_text(json.dumps(document(report), indent=1) + "\n")
    print(f"wrote {directory / 'hardware.md'} and {directory / 'hardware.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
