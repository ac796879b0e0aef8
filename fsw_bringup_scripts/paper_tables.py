"""Tables 3-6 of the paper recomputed from the fitted model, beside the published values,
and the computations behind the report's arguments (``analyses``).

Every comparison row is (key, paper, ours, relative error, fitted?, compared?). Relative error
is |ours - paper| / |paper| (complex numbers by modulus). A row is 'fitted' when its key is
one of the targets the fit used (recorded in the parameter file); every other row is a
prediction. Table 5's elastic gains are listed but not compared: the paper prints them in a
unit about 440 times larger than its own Table 4 Z_T (see ``elastic_gain_evidence``).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import control
import numpy as np
from scipy.optimize import brentq

from fsw_bringup_scripts.fit import split_eigenvalues
from fsw_bringup_scripts.locus_figure import PHUGOID_LIMIT
from fsw_plant import linearize, linearize_batch, load_parameters, paper
from fsw_plant.model import coefficients, trim
from fsw_plant.parameters import default_parameter_path
from fsw_sas.implementation import output_feedback_law, output_feedback_loop, state_feedback_loop
from fsw_sas.rms import rms_activity
from fsw_sas.synthesis import Design, synthesize


@dataclass(frozen=True)
class Row:
    key: str
    paper: complex | float
    ours: complex | float
    fitted: bool
    note: str = ""
    compared: bool = True

    @property
    def error(self) -> float:
        return float(abs(self.ours - self.paper) / abs(self.paper))


def one_digit_interval(value: float) -> tuple[float, float]:
    """Rounding interval [lo, hi) of a positive number printed with one significant digit."""
    unit = 10.0 ** math.floor(math.log10(abs(value)))
    return abs(value) - 0.5 * unit, abs(value) + 0.5 * unit


def fitted_keys() -> set[str]:
    """Targets the committed fit used (from the parameter file)."""
    doc = json.loads(default_parameter_path().read_text())
    return set(doc.get("residuals", {}))


def _named_roots(eigenvalues: np.ndarray) -> dict[str, complex]:
    ev = split_eigenvalues(eigenvalues)
    out = {"fast": complex(ev["real"][0]), "slow": complex(ev["real"][1])}
    if "bending" in ev:
        out["bending"] = ev["bending"]
    if "phugoid" in ev:
        out["phugoid"] = ev["phugoid"]
    return out


def unit_eigenvector(A: np.ndarray, eigenvalue: complex) -> np.ndarray:
    """Unit-length eigenvector of A for the eigenvalue nearest ``eigenvalue``."""
    w, v = np.linalg.eig(A)
    i = int(np.argmin(np.abs(w - eigenvalue)))
    return v[:, i] / np.linalg.norm(v[:, i])


def designs(tau_n: float | None = None) -> dict[str, tuple[Design, object]]:
    """The paper's four designs at 1000 ft/s, rho = 25: rigid canard and Table 5's three."""
    tau = load_parameters().stick_time_constant if tau_n is None else tau_n
    rigid = linearize(paper.DESIGN_VELOCITY, flexible=False)
    flex = linearize(paper.DESIGN_VELOCITY)
    out = {"rigid": (synthesize(rigid, rho=paper.RHO, tau_n=tau), rigid)}
    for case, (gamma, beta) in paper.DESIGN_WEIGHTS.items():
        out[case] = (synthesize(flex, rho=paper.RHO, gamma=gamma, beta=beta, tau_n=tau), flex)
    return out


def compute(tau_n: float | None = None) -> dict:
    """All table rows and the machine-readable values (tables.json layout)."""
    fitted = fitted_keys()
    rows: list[Row] = []

    def add(key: str, theirs, ours, note: str = "", compared: bool = True) -> None:
        # A complex target is fitted through its real and imaginary parts.
        if key in paper.PRINTED:
            note = f"printed {paper.PRINTED[key]:g}, a misprint: docs/paper.md"
        if key in paper.ONE_DIGIT:
            lo, hi = one_digit_interval(theirs)
            inside = "inside" if lo <= abs(ours) < hi else "outside"
            note = f"printed with one digit, {lo:.3g}-{hi:.3g}: ours is {inside}"
        rows.append(Row(key, theirs, ours, key in fitted or f"{key}.real" in fitted, note,
                        compared))

    d = designs(tau_n)
    rigid_design, rigid = d["rigid"]
    t3 = paper.TABLE3
    for state, value in t3["gains"].items():
        add(f"table3.gains.{state}", value, rigid_design.gain("canard", state))
    roots = _named_roots(rigid_design.closed_loop_eigenvalues)
    add("table3.eigenvalues.short_period_fast", t3["eigenvalues"][0], roots["fast"])
    add("table3.eigenvalues.short_period_slow", t3["eigenvalues"][1], roots["slow"])
    add("table3.eigenvalues.phugoid", t3["eigenvalues"][2], roots["phugoid"])

    sf = state_feedback_loop(rigid, rigid_design)
    t4r = paper.TABLE4["rigid"]
    rigid_vectors = []
    for name, root, theirs in zip(("fast", "slow"), (roots["fast"], roots["slow"]),
                                  t4r["eigenvectors"], strict=True):
        vec = np.abs(unit_eigenvector(sf.A, root))
        rigid_vectors.append(dict(zip(paper.STATES, map(float, vec), strict=True)))
        for state, value in theirs.items():
            add(f"table4.rigid.eigenvectors.{name}.{state}", value,
                float(vec[paper.STATES.index(state)]))

    law = output_feedback_law(rigid_design, rigid)
    flex = linearize(paper.DESIGN_VELOCITY)
    of = output_feedback_loop(flex, law)
    froots = _named_roots(np.linalg.eigvals(of.A))
    t4f = paper.TABLE4["flexible"]
    flex_vectors = []
    for name, theirs_root, theirs_vec in zip(("fast", "slow", "bending"), t4f["eigenvalues"],
                                             t4f["eigenvectors"], strict=True):
        add(f"table4.flexible.eigenvalues.{name}", theirs_root, froots[name])
        vec = np.abs(unit_eigenvector(of.A, froots[name]))
        flex_vectors.append(dict(zip(paper.FLEX_STATES, map(float, vec), strict=True)))
        for state, value in theirs_vec.items():
            add(f"table4.flexible.eigenvectors.{name}.{state}", value,
                float(vec[paper.FLEX_STATES.index(state)]))

    # Signs relative to q in the real modes (paper: u0 + in the rigid implementation; Z_T +,
    # Z_T_dot - in the flexible one).
    signs = {}
    for name in ("fast", "slow"):
        vec = unit_eigenvector(of.A, froots[name])
        q = vec[paper.FLEX_STATES.index("q")]
        signs[name] = {s: int(np.sign((vec[paper.FLEX_STATES.index(s)] / q).real))
                       for s in ("Z_T", "Z_T_dot")}
        rvec = unit_eigenvector(sf.A, roots[name])
        signs[name]["rigid u0"] = int(np.sign((rvec[0] / rvec[3]).real))

    table5 = {}
    elastic_ratios = {}
    for case in paper.DESIGN_WEIGHTS:
        design, _ = d[case]
        target = paper.TABLE5[case]
        croots = _named_roots(design.closed_loop_eigenvalues)
        for name, theirs in zip(("bending", "fast", "slow"), target["eigenvalues"], strict=True):
            add(f"table5.{case}.eigenvalues.{name}", theirs, croots[name])
        for surface, gains in target["gains"].items():
            for state, value in gains.items():
                ours = design.gain(surface, state)
                key = f"table5.{case}.gains.{surface}.{state}"
                if state in ("Z_T", "Z_T_dot"):
                    elastic_ratios[f"{case}.{surface}.{state}"] = ours / value
                    add(key, value, ours, "elastic gain: printed in another unit, see report",
                        compared=False)
                elif f"table5.{case}.gains.{state}" in fitted:
                    rows.append(Row(key, value, ours, True))
                else:
                    add(key, value, ours)
        table5[case] = {
            "eigenvalues": [croots["bending"], croots["fast"], croots["slow"]],
            "gains": {s: {st: design.gain(s, st) for st in (*paper.FLEX_STATES, "theta_c")}
                      for s in design.surfaces},
        }

    table6 = {}
    for case in paper.DESIGN_WEIGHTS:
        design, plant = d[case]
        rms = rms_activity(state_feedback_loop(plant, design), tau_n=design.tau_n,
                           variance=paper.STICK_VARIANCE)
        pair = [rms.get("flaperon"), rms.get("canard")]
        table6[case] = pair
        for surface, theirs, ours in zip(("flaperon", "canard"), paper.TABLE6[case], pair,
                                         strict=True):
            if theirs is not None:
                add(f"table6.{case}.{surface}", theirs, ours)

    values = {
        "table3": {"gains": {s: rigid_design.gain("canard", s) for s in t3["gains"]},
                   "eigenvalues": [roots["fast"], roots["slow"], roots["phugoid"]]},
        "table4": {"rigid": {"eigenvalues": [roots["fast"], roots["slow"]],
                             "eigenvectors": rigid_vectors},
                   "flexible": {"eigenvalues": [froots["fast"], froots["slow"],
                                                froots["bending"]],
                                "eigenvectors": flex_vectors}},
        "table5": table5,
        "table6": table6,
    }
    return {"rows": rows, "values": values, "elastic_gain_ratios": elastic_ratios,
            "fitted": sorted(fitted), "table4_signs": signs,
            "analyses": analyses(d, of, froots, elastic_ratios)}


def _with(plant: control.StateSpace, A: np.ndarray | None = None,
          C: np.ndarray | None = None) -> control.StateSpace:
    """``plant`` with A or C replaced, names kept."""
    return control.ss(plant.A if A is None else A, plant.B, plant.C if C is None else C,
                      plant.D, states=list(plant.state_labels),
                      inputs=list(plant.input_labels), outputs=list(plant.output_labels))


def elastic_gain_evidence(of: control.StateSpace, froots: dict[str, complex],
                          flex: control.StateSpace, scale: float) -> dict:
    """Evidence on the unit of Table 5's elastic gains.

    Z_T/q of the real modes of Table 4's flexible implementation (a ratio a unit change of
    Z_T would scale), ours and the paper's; and the closed-loop roots of the paper's own
    printed canard-only gains flown on our flexible model, as printed and with the elastic
    gains multiplied by ``scale``.
    """
    t4 = paper.TABLE4["flexible"]["eigenvectors"]
    ratio = {}
    for j, name in enumerate(("fast", "slow")):
        vec = unit_eigenvector(of.A, froots[name])
        ratio[name] = {"ours": float((vec[4] / vec[3]).real),
                       "paper": t4[j]["Z_T"] / t4[j]["q"]}
    printed = paper.TABLE5["canard"]["gains"]["canard"]
    roots = {}
    for label, k in (("printed", 1.0), ("scaled", scale)):
        G = np.array([[printed["u0"], printed["alpha"], printed["theta"], printed["q"],
                       k * printed["Z_T"], k * printed["Z_T_dot"]]])
        named = _named_roots(np.linalg.eigvals(flex.A + flex.B[:, [1]] @ G))
        roots[label] = {"fast": named["fast"].real, "slow": named["slow"].real}
    return {"zt_over_q": ratio, "printed_gains_roots": roots, "scale": scale}


def u0_gain_contradiction(d: dict) -> dict:
    """Table 5 / Table 3 gain ratios, paper's and ours; and the alpha-row speed derivative
    scale s (Z_u -> s Z_u in both models) that makes Table 3's u0 gain 0.007, with what it
    does to the phugoid, the theta gain and Table 5's u0 gain."""
    t3, t5 = paper.TABLE3["gains"], paper.TABLE5["canard"]["gains"]["canard"]
    rigid_design, rigid = d["rigid"]
    flex_design, flex = d["canard"]
    ratios = {s: {"paper": t5[s] / t3[s],
                  "ours": flex_design.gain("canard", s) / rigid_design.gain("canard", s)}
              for s in ("u0", "alpha", "theta", "q", "theta_c")}

    def scaled(plant: control.StateSpace, s: float):
        A = plant.A.copy()
        A[1, 0] *= s
        return synthesize(_with(plant, A=A), rho=paper.RHO, tau_n=rigid_design.tau_n)

    s = brentq(lambda k: scaled(rigid, k).gain("canard", "u0") - t3["u0"], 0.2, 1.0,
               xtol=1e-6)
    design = scaled(rigid, s)
    phugoid = _named_roots(design.closed_loop_eigenvalues)["phugoid"]
    return {"ratios": ratios, "z_u_scale": s, "phugoid": phugoid,
            "theta_gain": design.gain("canard", "theta"),
            "table5_u0_gain": scaled(flex, s).gain("canard", "u0")}


def pickup_loop_roots(scales: np.ndarray, design: Design,
                      rigid: control.StateSpace) -> np.ndarray:
    """Roots (len(scales), 6) of Table 4's flexible implementation (the rigid design's output
    feedback on the flexible aircraft at 1000 ft/s) with the Z_T column of the n_z output
    (its static elastic pickup, g per unit Z_T) multiplied by each scale."""
    law = output_feedback_law(design, rigid)
    flex = linearize(paper.DESIGN_VELOCITY)
    roots = []
    for k in scales:
        C = flex.C.copy()
        C[1, 4] *= k
        roots.append(np.linalg.eigvals(output_feedback_loop(_with(flex, C=C), law).A))
    return np.array(roots)


def attitude_roots(roots: np.ndarray) -> np.ndarray:
    """The two attitude roots of each row of ``roots`` (not the phugoid, slower than
    PHUGOID_LIMIT, nor the bending pair, above 30 rad/s), sorted by real part: (N, 2)."""
    out = []
    for row in roots:
        pick = row[(np.abs(row) > PHUGOID_LIMIT) & (np.abs(row.imag) < 30.0)]
        out.append(pick[np.argsort(pick.real)])
    return np.array(out)


def pickup_sensitivity(design: Design, rigid: control.StateSpace) -> dict:
    """Pickup scales at which Table 4's real roots take the paper's values, and merge."""
    t4 = paper.TABLE4["flexible"]["eigenvalues"]

    def root(k: float, j: int) -> float:
        return float(attitude_roots(pickup_loop_roots(np.array([k]), design, rigid))[0, j].real)

    def merged(k: float) -> bool:
        pair = attitude_roots(pickup_loop_roots(np.array([k]), design, rigid))[0]
        return bool(abs(pair[0].imag) > 1e-9)

    lo, hi = 1.0, 1.6
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if merged(mid) else (mid, hi)
    pickup = float(linearize(paper.DESIGN_VELOCITY).C[1, 4])
    return {"pickup": pickup,
            "fast_scale": brentq(lambda k: root(k, 0) - t4[0].real, 0.8, lo, xtol=1e-6),
            "slow_scale": brentq(lambda k: root(k, 1) - t4[1].real, 0.8, lo, xtol=1e-6),
            "merge_scale": hi}


def flaperon_effectiveness(velocities: np.ndarray) -> dict[str, np.ndarray]:
    """Static flaperon loads of the flexible aircraft over the rigid wing's, per velocity.

    'lift, torsion' is the 6-state model's flaperon lift (torsion quasi-static, bending held);
    'lift, torsion + bending' and 'moment, torsion + bending' also let the bending mode
    deflect statically (rigid-body states held at zero). Moments are about the cg.
    """
    v = np.asarray(velocities, dtype=float)
    A, B, _, _ = linearize_batch(v, flexible=True)
    _, Br, _, _ = linearize_batch(v, flexible=False)
    z_static = -B[:, 5, 0] / A[:, 5, 4]
    return {"lift, torsion": B[:, 1, 0] / Br[:, 1, 0],
            "lift, torsion + bending": (B[:, 1, 0] + A[:, 1, 4] * z_static) / Br[:, 1, 0],
            "moment, torsion + bending": (B[:, 3, 0] + A[:, 3, 4] * z_static) / Br[:, 3, 0]}


def sign_change(velocities: np.ndarray, values: np.ndarray) -> float | None:
    """Lowest velocity (ft/s, interpolated) where ``values`` changes sign."""
    idx = np.flatnonzero(np.sign(values[1:]) != np.sign(values[:-1]))
    if not len(idx):
        return None
    k = idx[0]
    return float(velocities[k] - values[k] * (velocities[k + 1] - velocities[k])
                 / (values[k + 1] - values[k]))


#: Velocity grid of the flaperon-effectiveness figure and of the reversal search, ft/s.
EFFECTIVENESS_VELOCITIES = np.linspace(100.0, 2000.0, 191)
#: Grid of the bending-divergence search, ft/s.
DIVERGENCE_VELOCITIES = np.linspace(500.0, 3000.0, 501)


def bending_divergence_velocity() -> float | None:
    """Velocity (ft/s) where the bending mode's static stiffness, aerodynamics included
    (rigid-body states held), reaches zero: the forward-swept wing's wash-in divergence."""
    V = DIVERGENCE_VELOCITIES
    return sign_change(V, -linearize_batch(V, flexible=True)[0][:, 5, 4])


def analyses(d: dict, of: control.StateSpace, froots: dict[str, complex],
             elastic_ratios: dict[str, float]) -> dict:
    """Everything the report argues with, computed (tables.json 'analyses')."""
    mags = np.abs(np.array(list(elastic_ratios.values())))
    scale = float(np.exp(np.mean(np.log(mags))))
    rigid_design, rigid = d["rigid"]
    V = EFFECTIVENESS_VELOCITIES
    eff = flaperon_effectiveness(V)
    k = int(np.argmin(np.abs(V - paper.DESIGN_VELOCITY)))
    alpha0 = {name: math.degrees(trim(coefficients(flexible=flexible),
                                      paper.DESIGN_VELOCITY).alpha[0])
              for name, flexible in (("rigid", False), ("flexible", True))}
    return {
        "trim_alpha_deg": alpha0,
        "elastic_gains": elastic_gain_evidence(of, froots, linearize(paper.DESIGN_VELOCITY),
                                               scale),
        "u0_gains": u0_gain_contradiction(d),
        "pickup": pickup_sensitivity(rigid_design, rigid),
        "flaperon": {"lift_ratio": float(eff["lift, torsion"][k]),
                     "moment_ratio": float(eff["moment, torsion + bending"][k]),
                     "reversal_velocity": sign_change(V, eff["lift, torsion"]),
                     "reversal_velocity_bent": sign_change(V, eff["lift, torsion + bending"]),
                     "bending_divergence_velocity": bending_divergence_velocity()},
    }
