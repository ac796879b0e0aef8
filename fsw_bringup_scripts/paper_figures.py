"""Figures 1-15 of the paper from the fitted model, the claims the paper's text makes, and
three figures the paper does not have (flaperon effectiveness, Fig. 2 read both ways is in
fig02, Table 4's sensitivity to the n_z pickup).

Root loci are over 500-2000 ft/s (Table 2's L..H), upper half plane, phugoid roots left out
as in the paper (locus_figure.draw_locus names the branches and marks Table 2's
velocities); designs are the paper's, at 1000 ft/s with rho = 25.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from fsw_bringup_scripts.locus_figure import PHUGOID_LIMIT, draw_locus
from fsw_bringup_scripts.paper_tables import (
    EFFECTIVENESS_VELOCITIES,
    attitude_roots,
    bending_divergence_velocity,
    designs,
    flaperon_effectiveness,
    pickup_loop_roots,
    sign_change,
)
from fsw_plant import linearize, linearize_batch, paper
from fsw_plant.model import INPUTS, state_names
from fsw_sas.implementation import (
    output_feedback_gains,
    output_feedback_law,
    output_feedback_loop,
    state_feedback_loop,
)
from fsw_sas.modal import modal_measures_over_velocity, selection
from fsw_sas.responses import sharp_gust_response
from fsw_sas.synthesis import synthesize

#: Velocity grid of the loci, ft/s.
LOCUS_VELOCITIES = np.linspace(500.0, 2000.0, 151)
#: Wider grid used only to find where branches cross into the right half-plane.
STABILITY_VELOCITIES = np.linspace(500.0, 3000.0, 501)
#: Grid on which the band of stable velocities around the design point is found, ft/s.
BAND_VELOCITIES = np.linspace(100.0, 3000.0, 581)
#: Scales of Table 4's n_z pickup (the Z_T column of the n_z output) in its sensitivity figure.
PICKUP_SCALES = np.linspace(0.8, 1.4, 241)
RIGID = state_names(())
FLEX = state_names(("bending",))


def closed_loop_matrices(velocities: np.ndarray, flexible: bool, gain: np.ndarray,
                         surfaces: tuple[str, ...], outputs: bool) -> np.ndarray:
    """Stacked closed-loop A over velocity: state feedback u = G x, or output feedback
    u = (I - G_y D)^-1 G_y C x when ``outputs`` (G is then G_y on (u0, n_z, theta, q))."""
    A, B, C, D = linearize_batch(velocities, flexible=flexible)
    cols = [INPUTS.index(s) for s in surfaces]
    Bs = B[:, :, cols]
    if not outputs:
        return A + Bs @ gain
    Cy, Dy, Dw = C[:, :4], D[:, :4][:, :, cols], D[:, :4][:, :, [INPUTS.index("gust")]]
    K_x, _, _ = output_feedback_gains(gain, np.zeros(len(surfaces)), Cy, Dy, Dw)
    return A + Bs @ K_x


def instability_velocity(A: np.ndarray, velocities: np.ndarray) -> float | None:
    """Lowest velocity (ft/s, interpolated) where a root enters the right half-plane."""
    top = np.max(np.linalg.eigvals(A).real, axis=1)
    idx = np.flatnonzero(top > 0.0)
    if len(idx) == 0:
        return None
    k = idx[0]
    if k == 0:
        return float(velocities[0])
    v0, v1, a0, a1 = velocities[k - 1], velocities[k], top[k - 1], top[k]
    return float(v0 + (v1 - v0) * (-a0) / (a1 - a0))


def stable_band(A: np.ndarray, velocities: np.ndarray) -> tuple[float, float]:
    """(lowest, highest) velocity of the contiguous stable band that holds the design
    velocity, ft/s, on the grid ``velocities`` (a band edge on the grid's end is that end)."""
    stable = np.max(np.linalg.eigvals(A).real, axis=1) < 0.0
    k = int(np.argmin(np.abs(velocities - paper.DESIGN_VELOCITY)))
    if not stable[k]:
        raise ValueError("the design is unstable at the design velocity")
    lo = k
    while lo > 0 and stable[lo - 1]:
        lo -= 1
    hi = k
    while hi < len(stable) - 1 and stable[hi + 1]:
        hi += 1
    return float(velocities[lo]), float(velocities[hi])


def _save(fig, out: Path, name: str) -> None:
    fig.savefig(out / f"{name}.png", dpi=110)
    plt.close(fig)


def locus_figure(out: Path, number: int, A: np.ndarray, states: tuple[str, ...],
                 title: str) -> tuple[np.ndarray, list[str]]:
    """Draw and save Fig. ``number``; returns its branches and their names."""
    fig, ax = plt.subplots(figsize=(8.4, 4.8), layout="constrained")
    drawn = draw_locus(ax, LOCUS_VELOCITIES, A, states)
    ax.set_title(f"Fig. {number}: {title}", fontsize=10)
    _save(fig, out, f"fig{number:02d}")
    return drawn


def redesigned_matrices(velocities: np.ndarray, flexible: bool, gamma: float = 0.0,
                        beta: float = 1.0) -> np.ndarray:
    """Closed-loop A over velocity with the design re-synthesized at every velocity."""
    A = []
    for v in velocities:
        plant = linearize(float(v), flexible=flexible)
        design = synthesize(plant, rho=paper.RHO, gamma=gamma, beta=beta)
        cols = [INPUTS.index(s) for s in design.surfaces]
        A.append(plant.A + plant.B[:, cols] @ design.G_x)
    return np.array(A)


def response_figure(out: Path, number: int, responses: list[tuple[str, object]],
                    title: str) -> None:
    fig, axes = plt.subplots(2, 1, figsize=(6.4, 5.6), sharex=True)
    for label, r in responses:
        axes[0].plot(r.time, np.degrees(r.q), label=label)
        axes[1].plot(r.time, np.degrees(r.alpha), label=label)
    axes[0].set_ylabel("pitch rate q, deg/s")
    axes[1].set_ylabel("angle of attack, deg")
    axes[1].set_xlabel("time after the 8.73 ft/s gust, s")
    axes[0].set_title(f"Fig. {number}: {title}", fontsize=10)
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    _save(fig, out, f"fig{number:02d}")


def modal_figure(out: Path, number: int, velocities: np.ndarray, measure: np.ndarray,
                 eigenvalues: np.ndarray, ylabel: str, title: str) -> dict[str, np.ndarray]:
    """Plot one measure (N, n) per mode class; returns the classes' curves."""
    classes = mode_classes(eigenvalues)
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    curves = {}
    for name, cols in classes.items():
        curve = np.max(measure[:, cols], axis=1) if cols else np.zeros(len(velocities))
        curves[name] = curve
        ax.plot(velocities, curve, label=name)
    ax.set_xlabel("velocity, ft/s")
    ax.set_ylabel(ylabel)
    ax.set_title(f"Fig. {number}: {title}", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    _save(fig, out, f"fig{number:02d}")
    return curves


def mode_classes(eigenvalues: np.ndarray) -> dict[str, list[int]]:
    """Branch indices of the complex (bending), real stable and real unstable modes.

    A branch belongs to a class by its value at the design velocity; phugoid branches left out.
    """
    k = int(np.argmin(np.abs(LOCUS_VELOCITIES - paper.DESIGN_VELOCITY)))
    lam = eigenvalues[k]
    fast = np.abs(lam) > PHUGOID_LIMIT
    return {
        "complex (bending)": list(np.flatnonzero(fast & (lam.imag > 1e-6))),
        "real stable": list(np.flatnonzero(fast & (np.abs(lam.imag) <= 1e-6) & (lam.real < 0))),
        "real unstable": list(np.flatnonzero(fast & (np.abs(lam.imag) <= 1e-6)
                                             & (lam.real > 0))),
    }


def claim(figure: str, text: str, holds: bool, evidence: str, reading: str = "") -> dict:
    """One claim of the paper's text; ``reading`` states how the figure is read."""
    return {"figure": figure, "claim": text, "holds": bool(holds), "evidence": evidence,
            "reading": reading}


def make_all(out: Path, tables: dict, progress: Callable[[str], object] = print) -> list[dict]:
    """Write fig01..fig15 (and the extra figures) into ``out``; return the figure claims."""
    d = designs()
    rigid_design, rigid = d["rigid"]
    law = output_feedback_law(rigid_design, rigid)
    claims: list[dict] = []
    V = LOCUS_VELOCITIES

    # Fig. 1: open loop.
    A_open = linearize_batch(V, flexible=True)[0]
    locus_figure(out, 1, A_open, FLEX, "open-loop velocity root locus (flexible aircraft)")
    eig = np.linalg.eigvals(A_open)
    fast = np.abs(eig) > PHUGOID_LIMIT
    unstable = fast & (eig.real > 0)
    n_unstable = np.sum(unstable, axis=1)
    phugoid_re = np.max(np.abs(eig.real[~fast]))
    claims.append(claim("Fig. 1", "one real root is unstable at every velocity (phugoid not "
                        "shown)",
                        np.all(n_unstable == 1) and np.all(np.abs(eig.imag[unstable]) < 1e-9),
                        f"unstable non-phugoid roots per velocity: {n_unstable.min()}.."
                        f"{n_unstable.max()} over {V[0]:.0f}-{V[-1]:.0f} ft/s; smallest "
                        f"unstable root {np.min(np.max(eig.real, axis=1)):.2f} 1/s; the "
                        f"drag-free phugoid is neutral (|real part| <= {phugoid_re:.4f} 1/s)"))

    # Figs. 2 and 3: rigid design on the rigid aircraft, state vs output feedback. Fig. 2 is
    # drawn both ways: the 1000 ft/s gains held (A) and a design per velocity (B).
    A2 = closed_loop_matrices(V, False, rigid_design.G_x, rigid_design.surfaces, False)
    A2b = redesigned_matrices(V, False)
    A3 = closed_loop_matrices(V, False, law.G_y, law.surfaces, True)
    fig, axes = plt.subplots(1, 2, figsize=(13.0, 4.8), layout="constrained")
    b2, _ = draw_locus(axes[0], V, A2, RIGID)
    b2b, _ = draw_locus(axes[1], V, A2b, RIGID)
    axes[0].set_title("Fig. 2 (A): Table 3 gains held, state feedback", fontsize=10)
    axes[1].set_title("Fig. 2 (B): a design per velocity (rho = 25), state feedback",
                      fontsize=10)
    _save(fig, out, "fig02")
    locus_figure(out, 3, A3, RIGID, "rigid design, output feedback (rigid aircraft)")
    for reading, branches in (("A: Table 3 gains held", b2), ("B: a design per velocity", b2b)):
        complex_v = V[np.max(np.abs(branches.imag), axis=1) > 1e-9]
        where = (f"complex between {complex_v[0]:.0f} and {complex_v[-1]:.0f} ft/s"
                 if len(complex_v) else "real throughout")
        low = np.sort_complex(branches[0])
        claims.append(claim("Fig. 2", "short-period roots real and stable over 500-2000 ft/s",
                            len(complex_v) == 0 and np.max(branches.real) < 0,
                            f"{where}; at 500 ft/s {_roots(low)}; max real part "
                            f"{np.max(branches.real):.2f} 1/s", reading=reading))
    diff = np.max(np.abs(np.sort_complex(np.linalg.eigvals(A2)) -
                         np.sort_complex(np.linalg.eigvals(A3))), axis=1)
    kd = int(np.argmin(np.abs(V - 1000.0)))
    ko = int(np.argmin(np.abs(V - 1400.0)))
    claims.append(claim("Fig. 3 vs 2", "output and state feedback of the same gains agree at "
                        "the design condition and differ off-design",
                        diff[kd] < 1e-6 and diff[ko] > 0.1,
                        f"max root difference {diff[kd]:.1e} 1/s at 1000 ft/s, "
                        f"{diff[ko]:.2f} 1/s at 1400 ft/s, {diff[-1]:.2f} 1/s at 2000 ft/s",
                        reading="A (a comparison of implementations of one set of gains)"))

    # Figs. 4-5: gust responses, rigid design, rigid vs flexible aircraft.
    progress("gust responses ...")
    resp = {}
    for number, velocity in ((4, 1000.0), (5, 1400.0)):
        r_rigid = sharp_gust_response(
            output_feedback_loop(linearize(velocity, flexible=False), law), velocity)
        r_flex = sharp_gust_response(output_feedback_loop(linearize(velocity), law), velocity)
        resp[velocity] = (r_rigid, r_flex)
        response_figure(out, number, [("rigid aircraft", r_rigid), ("flexible aircraft", r_flex)],
                        f"rigid design, output feedback, {velocity:.0f} ft/s")

    # Fig. 6: rigid design on the flexible aircraft; stability boundaries vs Fig. 3.
    A6 = closed_loop_matrices(V, True, law.G_y, law.surfaces, True)
    b6, names6 = locus_figure(out, 6, A6, FLEX,
                              "rigid design, output feedback on the flexible aircraft")
    unstable6 = sorted({names6[j] for j in np.flatnonzero(b6[-1].real > 0)})
    Vs = STABILITY_VELOCITIES
    v3 = instability_velocity(closed_loop_matrices(Vs, False, law.G_y, law.surfaces, True), Vs)
    v6 = instability_velocity(closed_loop_matrices(Vs, True, law.G_y, law.surfaces, True), Vs)
    claims.append(claim("Fig. 6 vs 3", "with the rigid design on the flexible aircraft a branch "
                        "goes unstable at a lower velocity than on the rigid aircraft",
                        v6 is not None and (v3 is None or v6 < v3),
                        f"flexible: unstable from {_v(v6)}; rigid: {_v(v3)} "
                        f"(searched {Vs[0]:.0f}-{Vs[-1]:.0f} ft/s). The branch unstable at "
                        f"{V[-1]:.0f} ft/s is the {', '.join(unstable6) or 'none'} branch (the "
                        "one through that root at 1000 ft/s); the paper's text has the "
                        "'rigid-body' branch go unstable here",
                        reading="the 1000 ft/s gains held (output feedback)"))

    # Figs. 7-10: modal observability and controllability of the open-loop flexible aircraft.
    A, B, _, _ = linearize_batch(V, flexible=True)
    E = selection(FLEX, ("q", "Z_T_dot"))
    mm = modal_measures_over_velocity(A, B[:, :, :2], E, V, inputs=("flaperon", "canard"),
                                      outputs=("q", "Z_T_dot"))
    obs_q = modal_figure(out, 7, V, mm.observability[:, :, 0], mm.eigenvalues,
                         "|E T| for E = q", "modal observability in pitch rate")
    obs_z = modal_figure(out, 8, V, mm.observability[:, :, 1], mm.eigenvalues,
                         "|E T| for E = Z_T_dot", "modal observability in wing-tip bending rate")
    ctrl_c = modal_figure(out, 9, V, mm.controllability[:, :, 1], mm.eigenvalues,
                          "|T^-1 B| canard", "modal controllability of the canard")
    modal_figure(out, 10, V, mm.controllability[:, :, 0], mm.eigenvalues,
                 "|T^-1 B| flaperon", "modal controllability of the flaperon")
    bend_q = obs_q["complex (bending)"]
    bend_z = obs_z["complex (bending)"]
    claims.append(claim("Fig. 7-8", "the complex mode is nearly all wing bending: almost "
                        "unobservable in pitch rate, near 1 in tip bending rate",
                        np.max(bend_q) < 0.1 and np.min(bend_z) > 0.9,
                        f"bending mode in q: max {np.max(bend_q):.3f}; in Z_T_dot: min "
                        f"{np.min(bend_z):.3f} over {V[0]:.0f}-{V[-1]:.0f} ft/s"))
    threshold = 0.5

    def first_above(curve: np.ndarray) -> float | None:
        above = V[curve > threshold]
        return float(above[0]) if len(above) else None

    both = np.minimum(obs_z["real stable"], obs_z["real unstable"])
    v_both = first_above(both)
    claims.append(claim("Fig. 8", "above about 1100-1200 ft/s the real modes (both of them) "
                        "contribute significantly to bending: observability in Z_T_dot > 0.5",
                        v_both is not None and 1000.0 <= v_both <= 1300.0,
                        f"both real modes exceed {threshold} from {_v(v_both)} (real stable "
                        f"from {_v(first_above(obs_z['real stable']))}, real unstable from "
                        f"{_v(first_above(obs_z['real unstable']))}); at 500 ft/s "
                        f"{both[0]:.2f}"))
    kd9 = {name: float(curve[kd]) for name, curve in ctrl_c.items()}
    claims.append(claim("Fig. 9", "all modes, bending included, are highly controllable by "
                        "the canard",
                        min(kd9.values()) > 0.1 * max(kd9.values()),
                        "canard |T^-1 B| at 1000 ft/s: "
                        + ", ".join(f"{k} {v:.3g}" for k, v in kd9.items())))

    # Figs. 11-15: flexible designs (state feedback on the flexible aircraft).
    flex_design, _ = d["canard"]
    A11 = closed_loop_matrices(V, True, flex_design.G_x, flex_design.surfaces, False)
    b11, _ = locus_figure(out, 11, A11, FLEX, "flexible canard design")
    v11 = instability_velocity(closed_loop_matrices(Vs, True, flex_design.G_x,
                                                    flex_design.surfaces, False), Vs)
    claims.append(claim("Fig. 11 vs 6", "the flexible design stays stable to a higher "
                        "velocity than the rigid design on the flexible aircraft",
                        v6 is not None and (v11 is None or v11 > v6),
                        f"flexible design unstable from {_v(v11)}; rigid design on the "
                        f"flexible aircraft from {_v(v6)}",
                        reading="the 1000 ft/s gains held (a design per velocity, an LQR, "
                                "could not go unstable)"))
    sp11 = np.sort(b11[kd][np.abs(b11[kd].imag) < 1e-9].real)[:2]
    sp2d = np.sort(b2[kd][np.abs(b2[kd].imag) < 1e-9].real)[:2]
    close = np.max(np.abs(sp11 - sp2d) / np.abs(sp2d))
    low11 = np.sort_complex(b11[0][np.abs(b11[0].imag) < 20.0])
    claims.append(claim("Fig. 11 vs 2", "the short-period branch is close to the rigid "
                        "design's, real roots almost identical at 1000 ft/s",
                        close < 0.15,
                        f"real roots at 1000 ft/s: {sp11[0]:.2f}, {sp11[1]:.2f} (flexible "
                        f"design) vs {sp2d[0]:.2f}, {sp2d[1]:.2f} (Fig. 2); largest "
                        f"difference {close:.1%}. At 500 ft/s: {_roots(low11)} (Fig. 11) vs "
                        f"{_roots(np.sort_complex(b2[0]))} (Fig. 2 A) and "
                        f"{_roots(np.sort_complex(b2b[0]))} (Fig. 2 B)",
                        reading="A (Fig. 11 holds the 1000 ft/s gains; so does Fig. 2 A)"))
    flex_resp = {}
    for number, velocity in ((12, 1000.0), (13, 1400.0)):
        r = sharp_gust_response(state_feedback_loop(linearize(velocity), flex_design), velocity)
        flex_resp[velocity] = r
        response_figure(out, number, [("rigid design, rigid aircraft", resp[velocity][0]),
                                      ("flexible design, flexible aircraft", r)],
                        f"flexible canard design, {velocity:.0f} ft/s")
    ref = resp[1000.0][0]
    dev12 = _deviation(flex_resp[1000.0], ref)
    dev4 = _deviation(resp[1000.0][1], ref)
    claims.append(claim("Fig. 12 vs 4", "with the flexible design the elastic contribution is "
                        "barely visible at the design condition (closer to the rigid analysis "
                        "than the rigid design on the flexible aircraft)",
                        dev12 < dev4,
                        f"max |q - q_rigid| / max |q_rigid|: {dev12:.1%} (Fig. 12) vs "
                        f"{dev4:.1%} (Fig. 4)"))

    flap_design, _ = d["flaperon"]
    both_design, _ = d["both"]
    A14 = closed_loop_matrices(V, True, flap_design.G_x, flap_design.surfaces, False)
    A15 = closed_loop_matrices(V, True, both_design.G_x, both_design.surfaces, False)
    locus_figure(out, 14, A14, FLEX, "flexible design, flaperon only")
    locus_figure(out, 15, A15, FLEX, "flexible design, canard and flaperon")
    Vb = BAND_VELOCITIES
    band14 = stable_band(closed_loop_matrices(Vb, True, flap_design.G_x, flap_design.surfaces,
                                              False), Vb)
    band11 = stable_band(closed_loop_matrices(Vb, True, flex_design.G_x, flex_design.surfaces,
                                              False), Vb)
    v_rev = sign_change(EFFECTIVENESS_VELOCITIES,
                              flaperon_effectiveness(EFFECTIVENESS_VELOCITIES)["lift, torsion"])
    r14 = sharp_gust_response(state_feedback_loop(linearize(1000.0), flap_design), 1000.0)
    peak14 = float(np.max(np.abs(r14.q)))
    peak12 = float(np.max(np.abs(flex_resp[1000.0].q)))
    claims.append(claim("Fig. 14", "flaperon-only control stabilizes the aircraft at the design "
                        "condition but is less desirable than canard-only: it stays stable over "
                        "a narrower band of velocities",
                        band14[1] - band14[0] < band11[1] - band11[0],
                        f"stable from {band14[0]:.0f} to {band14[1]:.0f} ft/s (flaperon) vs "
                        f"{band11[0]:.0f} to {band11[1]:.0f} ft/s (canard; grid "
                        f"{Vb[0]:.0f}-{Vb[-1]:.0f} ft/s); the flaperon's lift reverses at "
                        f"{_v(v_rev)}"
                        f"; peak gust pitch rate at 1000 ft/s {np.degrees(peak14):.3f} deg/s "
                        f"(flaperon) vs {np.degrees(peak12):.3f} deg/s (canard), so the gust "
                        "response alone does not show it",
                        reading="the 1000 ft/s gains held"))
    signs = tables["table4_signs"]
    expected = {"Z_T": 1, "Z_T_dot": -1, "rigid u0": 1}
    claims.append(claim("Table 4 (signs)", "Z_T is positive tip-down: in both real modes of the "
                        "flexible implementation Z_T has the sign of q and Z_T_dot the opposite; "
                        "in both rigid modes u0 has the sign of q",
                        all(signs[m] == expected for m in ("fast", "slow")),
                        "signs relative to q: " + "; ".join(
                            f"{m}: Z_T {signs[m]['Z_T']:+d}, Z_T_dot {signs[m]['Z_T_dot']:+d}, "
                            f"rigid u0 {signs[m]['rigid u0']:+d}"
                            for m in ("fast", "slow")) + " (paper: +, -, + in both)"))
    t6 = tables["values"]["table6"]
    ordering = t6["canard"][1] > t6["both"][1] and t6["flaperon"][0] > t6["both"][0]
    claims.append(claim("Table 6", "adding the flaperon lowers both surfaces' RMS a little "
                        "(canard-only canard > combined canard; flaperon-only flaperon > "
                        "combined flaperon)", ordering,
                        f"canard {t6['canard'][1]:.4f} > {t6['both'][1]:.4f}; flaperon "
                        f"{t6['flaperon'][0]:.4f} > {t6['both'][0]:.4f} rad"))
    flaperon_effectiveness_figure(out)
    pickup_figure(out, rigid_design, rigid)
    return claims


def flaperon_effectiveness_figure(out: Path) -> None:
    V = EFFECTIVENESS_VELOCITIES
    curves = flaperon_effectiveness(V)
    fig, ax = plt.subplots(figsize=(7.6, 4.6), layout="constrained")
    for name, curve in curves.items():
        ax.plot(V, curve, label=name)
    v_rev = sign_change(V, curves["lift, torsion"])
    if v_rev is not None:
        ax.axvline(v_rev, color="C3", ls=":", lw=1.0,
                   label=f"lift reversal (torsion), {v_rev:.0f} ft/s")
    v_div = bending_divergence_velocity()
    if v_div is not None:
        ax.axvline(v_div, color="C2", ls="-.", lw=1.0,
                   label=f"static bending divergence (wash-in), {v_div:.0f} ft/s")
    ax.set_ylim(-2.0, 4.0)
    ax.axvline(paper.DESIGN_VELOCITY, color="0.5", ls="--", lw=0.8, label="design, 1000 ft/s")
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("velocity (sea level), ft/s")
    ax.set_ylabel("flexible / rigid wing")
    ax.set_title("Flaperon effectiveness: thin-airfoil flap on the torsionally flexible wing",
                 fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    _save(fig, out, "flaperon_effectiveness")


def pickup_figure(out: Path, design, rigid) -> None:
    flex = linearize(paper.DESIGN_VELOCITY)
    pickup = flex.C[1, 4] * PICKUP_SCALES
    attitude = attitude_roots(pickup_loop_roots(PICKUP_SCALES, design, rigid))
    fig, ax = plt.subplots(figsize=(7.6, 4.6), layout="constrained")
    for j, name in enumerate(("faster", "slower")):
        ax.plot(-pickup, attitude[:, j].real, color=f"C{j}", lw=1.3,
                label=f"{name} attitude root (real part; one pair once they merge)")
    for value in (-13.56, -8.24):
        ax.axhline(value, color="C3", ls=":", lw=1.0,
                   label="Table 4 (paper): -13.56, -8.24" if value == -13.56 else None)
    ax.axvline(-flex.C[1, 4], color="0.5", ls="--", lw=0.8,
               label=f"this model: {-flex.C[1, 4]:.0f} g per unit Z_T")
    ax.set_xlabel("-C[n_z, Z_T]: static elastic n_z pickup at the pilot, g per unit Z_T")
    ax.set_ylabel("real part, 1/s")
    ax.set_title("Table 4 flexible implementation: real roots against the n_z pickup",
                 fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    _save(fig, out, "table4_pickup")


def _roots(roots: np.ndarray) -> str:
    """Roots as text, each conjugate pair once (upper member, +- j)."""
    parts = []
    for z in roots:
        if z.imag < -1e-9:
            continue
        parts.append(f"{z.real:.2f} +- j{z.imag:.2f}" if z.imag > 1e-9 else f"{z.real:.2f}")
    return ", ".join(parts)


def _v(v: float | None) -> str:
    return "never (stable throughout)" if v is None else f"{v:.0f} ft/s"


def _deviation(r, ref) -> float:
    return float(np.max(np.abs(r.q - ref.q)) / np.max(np.abs(ref.q)))
