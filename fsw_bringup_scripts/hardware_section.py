"""fsw-paper's hardware section: the paper's designs on the X-29A-like profile beside the design
made on it (docs/hardware.md). A quick part of ``fsw_bringup_scripts.hardware_report``, which
adds the weight search, the velocity band, the offline ramp and the delay table (several
minutes):

1. the x29 profile's numbers (their sources: docs/hardware.md);
2. the build-up at the design velocity of Table 5's three designs (gains fixed there): the
   paper's model continuous and at the graph's 1 ms, then the x29 servos ten times faster,
   the servos, the 40 Hz frame, the delay, the filters, each flown as printed and with the
   servo-model compensation (fsw_sas.hardware_study.buildup): which part of the sampled
   margin collapse was the algebraic loop and which is physical;
3. at the design velocity, gains fixed: the paper's designs on ``ideal`` at 1 ms and on x29
   with the compensation, and the design made on x29 with the recommended weights
   (fsw_sas.hardware_study.RECOMMENDED_X29): margins, the first instabilities up and down,
   the bending damping (each in the loop that flies), the sharp gust's q peak, the
   stick-noise activity and its share of plant steps beyond a rate limit;
4. margins against velocity every SWEEP_STEP_FT_S ft/s: the recommended weights scheduled
   and fixed on x29, the paper's combined design fixed, compensated on x29 and at 1 ms on
   ``ideal``.

``compute()`` returns ``HardwareSection``; ``markdown`` and ``document`` (hardware.json) its
text and numbers; ``FIGURES`` its two figures in fsw-paper's style. Velocities ft/s.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure

from fsw_bringup_scripts.beyond_paper import intervals, spans
from fsw_bringup_scripts.figure_style import (
    REQUIREMENT_STYLE,
    design_line,
    figure_legend,
    new_figure,
    reference_line,
)
from fsw_bringup_scripts.hardware_report import (
    FAMILIES,
    FIGURE_HEAD,
    MARGIN_HEAD,
    _figure_row,
    _jsonable,
    _margin_cells,
    _table,
    bound_lines,
    profile_rows,
)
from fsw_plant.hardware.profiles import IDEAL, X29
from fsw_plant.paper import DESIGN_VELOCITY
from fsw_sas.cases import CASES, case_margins
from fsw_sas.frame_law import FrameLaw
from fsw_sas.hardware_design import design_on_hardware, schedule_on_hardware
from fsw_sas.hardware_margins import frame_loop_arrays, frame_margins
from fsw_sas.hardware_study import (
    DT,
    RECOMMENDED_X29,
    Figures,
    airframe_bending,
    buildup,
    delay_bound,
    figures,
    ideal_figures,
    recommended_weights,
)
from fsw_sas.margins import REQUIRED_DISK_MARGIN, REQUIRED_PHASE_MARGIN_DEG, Margins
from fsw_sas.saturated import fixed_law

#: Step of the coarse margin sweep, ft/s, over SWEEP_RANGE_FT_S.
SWEEP_STEP_FT_S = 100.0
SWEEP_RANGE_FT_S = (300.0, 2500.0)
#: The recommended design's line styles (scheduled, fixed).
RECOMMENDED_LINES = {"scheduled": {"color": "k", "ls": "-", "lw": 1.6},
                     "fixed": {"color": "k", "ls": "--", "lw": 1.2}}


@dataclass(frozen=True)
class HardwareSection:
    """What the section shows (module doc): ``buildup`` by family, ``designs`` by label,
    ``sweep`` (margins over ``velocities``) by label, ``seconds`` its computation time."""

    profiles: list[dict]
    buildup: dict[str, list[tuple[str, Margins]]]
    designs: dict[str, Figures]
    velocities: np.ndarray
    sweep: dict[str, Margins]
    seconds: float


def recommended_label() -> str:
    surfaces, rho, weight, rate = RECOMMENDED_X29
    return (f"designed on x29 ({surfaces}, rho {rho:g}, Z_T_dot weight {weight:g}, rate "
            f"weight {rate:g})")


def designs(families: tuple[str, ...] = FAMILIES) -> dict[str, Figures]:
    """Section 3's figures by label: each of ``families``' paper design on ``ideal`` at 1 ms
    and compensated on x29, then the design made on x29 with the recommended weights; the
    first instabilities searched in each design's own loop (x29: the frame loop)."""
    out = {}
    for name in families:
        case = CASES[name]
        law = fixed_law(case, DESIGN_VELOCITY)
        out[f"{case.label} on ideal, 1 ms"] = ideal_figures(case.label, case, law)
        out[f"{case.label} on x29, compensated"] = figures(
            f"{case.label}, compensated", X29, FrameLaw.compensated(law, X29, DT))
    law = design_on_hardware(X29, DESIGN_VELOCITY, DT, **recommended_weights()).law
    out[recommended_label()] = figures(recommended_label(), X29, law)
    return out


def _sweep(velocities: np.ndarray) -> dict[str, Margins]:
    weights = recommended_weights()
    scheduled = schedule_on_hardware(X29, velocities, DT, **weights)
    fixed = design_on_hardware(X29, DESIGN_VELOCITY, DT, **weights).law
    paper = fixed_law(CASES["both"], DESIGN_VELOCITY)
    return {
        "designed on x29, scheduled": frame_margins(frame_loop_arrays(
            X29, velocities, list(scheduled.laws), DT)),
        "designed on x29, fixed": frame_margins(frame_loop_arrays(X29, velocities, fixed, DT)),
        "paper's both, x29 compensated": frame_margins(frame_loop_arrays(
            X29, velocities, FrameLaw.compensated(paper, X29, DT), DT)),
        "paper's both, ideal 1 ms": case_margins(CASES["both"], velocities, DESIGN_VELOCITY,
                                                 dt=DT),
    }


def compute(progress: Callable[[str], object] = print) -> HardwareSection:
    """The section's figures (module doc)."""
    t0 = time.perf_counter()
    buildup_steps = {name: buildup(CASES[name], X29) for name in FAMILIES}
    progress(f"  hardware: build-up ({time.perf_counter() - t0:.1f} s)")
    designs_now = designs()
    progress(f"  hardware: designs at {DESIGN_VELOCITY:g} ft/s "
             f"({time.perf_counter() - t0:.1f} s)")
    low, high = SWEEP_RANGE_FT_S
    velocities = np.arange(low, high + SWEEP_STEP_FT_S / 2, SWEEP_STEP_FT_S)
    sweep = _sweep(velocities)
    progress(f"  hardware: margins against velocity ({time.perf_counter() - t0:.1f} s)")
    return HardwareSection([profile_rows(p) for p in (IDEAL, X29)], buildup_steps, designs_now,
                           velocities, sweep, time.perf_counter() - t0)


def _spans(velocities: np.ndarray, ok: np.ndarray) -> str:
    found = intervals(velocities, ok)
    return spans(found) + (" ft/s" if found else "")


def markdown(section: HardwareSection) -> str:
    """The section of report.md."""
    x29 = section.profiles[1]
    servo = ", ".join(f"{s} {v['bandwidth_rad_s']:.1f} rad/s, {v['rate_limit_deg_s']:g} deg/s, "
                      f"+-{v['travel_deg']:g} deg" for s, v in x29["servos"].items())
    lines = ["## Hardware: servos, sensors and a 40 Hz flight computer (x29)", "",
             f"The x29 profile (docs/hardware.md gives the source of every number): servos "
             f"{servo}; a {x29['frame_ms']:g} ms frame, a {x29['delay_ms']:g} ms computation "
             "delay, second-order anti-aliasing filters and instrument noise on every "
             "measurement. The graph flies it with `hardware:=x29` on the plant and the SAS "
             "(`fsw-run --hardware x29`), bit for bit the offline loop "
             "(`fsw_sas.hardware_offline.fly_hardware`). Margins are at the servo inputs, in "
             "the loop that flies; `python -m fsw_bringup_scripts.hardware_report` adds the "
             "weight search, the band and the offline ramp.", ""]
    lines += [f"### Build-up at {DESIGN_VELOCITY:g} ft/s (gains fixed there)", "",
              "The one-sample algebraic loop through the n_z feedthrough is what takes the "
              "paper's designs under 6 dB at 1 ms; a servo makes the surface a state and, "
              "with the servo-model compensation, gives the margin back (servos 10x faster); "
              "the servo lag, the frame, the delay and the filters then take what is "
              "physical. Flown as printed, the canard and combined designs are unstable on "
              "any servo (eig(G_y D) > 1).", ""]
    for name, steps in section.buildup.items():
        lines += [f"#### {CASES[name].label}", ""]
        lines += _table(["loop", *MARGIN_HEAD], [[s, *_margin_cells(m)] for s, m in steps])
    lines += [f"### The designs at {DESIGN_VELOCITY:g} ft/s", ""]
    lines += _table(FIGURE_HEAD, [_figure_row(label, f) for label, f in section.designs.items()])
    damping, frequency = airframe_bending()
    lines += ["Each row's first instabilities (gains fixed) and bending damping are its own "
              "loop's: on x29 the frame loop's roots z, the damping -Re(ln z) / |ln z|. The "
              f"airframe's own bending root at {DESIGN_VELOCITY:g} ft/s, no control, has "
              f"damping {damping:.4f} at {frequency:.1f} rad/s: the paper's designs (rho 25) "
              "hardly move it on either profile; the design made on x29, whose cost weights "
              "Z_T_dot, adds a little. Under the paper's stick noise the paper's design point "
              "flown compensated on x29 departs within 1.5 s in the graph (its servos saturate "
              "and a 0.1 disk margin does not survive it); the design made on x29 keeps its "
              "servos below their rate limits.", ""]
    made = section.designs[recommended_label()].margins.multiloop_disk_margin[0]
    lines += bound_lines(delay_bound(X29), float(made))
    lines += [f"### Margins against velocity (every {SWEEP_STEP_FT_S:g} ft/s)", ""]
    rows = []
    for label, m in section.sweep.items():
        rows.append([label, _spans(section.velocities, m.stable),
                     _spans(section.velocities, m.meets_classical),
                     _spans(section.velocities, m.meets_disk)])
    lines += _table(["design", "stable", "6 dB / 45 deg loop at a time", "disk >= 0.828"], rows)
    lines += [f"Computed in {section.seconds:.1f} s. Figures: `hardware_buildup.png`, "
              "`hardware_margins.png`.", ""]
    return "\n".join(lines)


def document(section: HardwareSection) -> dict:
    """hardware.json: the profiles, the build-up, the designs, the sweep (null: not finite)."""
    return _jsonable({
        "profiles": section.profiles,
        "buildup": {n: [{"loop": s, **m.row(0)} for s, m in steps]
                    for n, steps in section.buildup.items()},
        "designs": {label: f.as_dict() for label, f in section.designs.items()},
        "sweep": {label: {"velocities_ft_s": section.velocities.tolist(),
                          "stable": m.stable.tolist(),
                          "meets_classical": m.meets_classical.tolist(),
                          "multiloop_disk_margin": m.multiloop_disk_margin.tolist(),
                          "worst_phase_margin_deg": m.phase_margin_deg.min(axis=-1).tolist()}
                  for label, m in section.sweep.items()},
        "seconds": section.seconds})


def _worst_phase(m: Margins) -> np.ndarray:
    return np.clip(m.phase_margin_deg.min(axis=-1), 0.0, 180.0)


def buildup_figure(section: HardwareSection) -> Figure:
    """The build-up's multiloop disk margin and worst phase margin, stage by stage, each
    Table 5 design in its colour: compensated solid, as printed dashed."""
    fig = new_figure((12.0, 7.5))
    axes = fig.subplots(2, 1, sharex=True)
    for name, steps in section.buildup.items():
        base = [m for _, m in steps[:2]]
        stages = list(dict.fromkeys(s.rsplit(", ", 1)[0] for s, _ in steps[2:]))
        labels = ["paper's model, continuous", "paper's model, 1 ms", *stages]
        x = np.arange(len(labels))
        by = dict(steps)
        for kind, style in (("compensated", "o-"), ("as printed", "x--")):
            ms = base + [by[f"{s}, {kind}"] for s in stages]
            disk = [min(float(m.multiloop_disk_margin[0]), 2.5) for m in ms]
            pm = [float(_worst_phase(m)[0]) for m in ms]
            design_line(axes[0], x, disk, name, style, label=f"{CASES[name].label}, {kind}")
            design_line(axes[1], x, pm, name, style, label=f"{CASES[name].label}, {kind}")
    reference_line(axes[0], f"MIL-F-9490D: disk margin {REQUIRED_DISK_MARGIN:.3f}",
                   y=REQUIRED_DISK_MARGIN, **REQUIREMENT_STYLE)
    reference_line(axes[1], f"MIL-F-9490D: {REQUIRED_PHASE_MARGIN_DEG:g} deg",
                   y=REQUIRED_PHASE_MARGIN_DEG, **REQUIREMENT_STYLE)
    axes[0].set_ylabel("multiloop disk margin (clipped 2.5)")
    axes[1].set_ylabel("worst phase margin, deg")
    axes[1].set_xticks(x, labels, rotation=20, ha="right", fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle(f"Table 5's designs as x29's hardware is added, {DESIGN_VELOCITY:g} ft/s "
                 "(0 = unstable)")
    figure_legend(fig, axes, where="outside right upper")
    return fig


def margins_figure(section: HardwareSection) -> Figure:
    """Multiloop disk margin and worst phase margin against velocity: the recommended weights
    scheduled and fixed on x29 (black), the paper's combined design on x29 and on ideal."""
    fig = new_figure((11.0, 7.5))
    axes = fig.subplots(2, 1, sharex=True)
    v = section.velocities
    for ax, value in ((axes[0], lambda m: np.minimum(m.multiloop_disk_margin, 2.5)),
                      (axes[1], _worst_phase)):
        for kind, style in RECOMMENDED_LINES.items():
            ax.plot(v, value(section.sweep[f"designed on x29, {kind}"]),
                    label=f"{recommended_label()}, {kind}", **style)
        design_line(ax, v, value(section.sweep["paper's both, x29 compensated"]), "both", "-",
                    label="both (Table 5), fixed, on x29 compensated")
        design_line(ax, v, value(section.sweep["paper's both, ideal 1 ms"]), "both", ":",
                    label="both (Table 5), fixed, on ideal at 1 ms")
        ax.grid(alpha=0.3)
    reference_line(axes[0], f"MIL-F-9490D: disk margin {REQUIRED_DISK_MARGIN:.3f}",
                   y=REQUIRED_DISK_MARGIN, **REQUIREMENT_STYLE)
    reference_line(axes[1], f"MIL-F-9490D: {REQUIRED_PHASE_MARGIN_DEG:g} deg",
                   y=REQUIRED_PHASE_MARGIN_DEG, **REQUIREMENT_STYLE)
    for ax in axes:
        reference_line(ax, f"design velocity {DESIGN_VELOCITY:g} ft/s", x=DESIGN_VELOCITY)
    axes[0].set_ylabel("multiloop disk margin (clipped 2.5)")
    axes[1].set_ylabel("worst phase margin, deg")
    axes[1].set_xlabel("velocity, ft/s")
    fig.suptitle("Margins at the servo inputs on x29 (0 = unstable)")
    figure_legend(fig, axes, where="outside lower center", ncols=2)
    return fig


#: The section's figures, by file name (without .png).
FIGURES: dict[str, Callable[[HardwareSection], Figure]] = {
    "hardware_buildup": buildup_figure,
    "hardware_margins": margins_figure,
}

