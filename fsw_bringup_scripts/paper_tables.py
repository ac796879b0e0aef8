"""Tables 3-6 of the paper recomputed from the fitted model, beside the published values.

Every comparison row is (key, paper, ours, relative error, fitted?). Relative error is
|ours - paper| / |paper| (complex numbers by modulus). A row is 'fitted' when its key is one of
the targets the fit used (recorded in the parameter file); every other row is a prediction.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from fsw_bringup_scripts.fit import split_eigenvalues
from fsw_plant import linearize, load_parameters, paper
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

    @property
    def error(self) -> float:
        return float(abs(self.ours - self.paper) / abs(self.paper))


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

    def add(key: str, theirs, ours, note: str = "") -> None:
        # A complex target is fitted through its real and imaginary parts.
        rows.append(Row(key, theirs, ours, key in fitted or f"{key}.real" in fitted, note))

    d = designs(tau_n)
    rigid_design, rigid = d["rigid"]
    t3 = paper.TABLE3
    for state, value in t3["gains"].items():
        note = "printed -3.144 (misprint, docs/paper.md)" if state == "q" else ""
        add(f"table3.gains.{state}", value, rigid_design.gain("canard", state), note)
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

    # Signs of the elastic components relative to q in the real modes (paper: Z_T +, Z_T_dot -).
    signs = {}
    for name in ("fast", "slow"):
        vec = unit_eigenvector(of.A, froots[name])
        q = vec[paper.FLEX_STATES.index("q")]
        signs[name] = {s: int(np.sign((vec[paper.FLEX_STATES.index(s)] / q).real))
                       for s in ("Z_T", "Z_T_dot")}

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
                    add(key, value, ours, "elastic gain: printed scale differs, see report")
                else:
                    rows.append(Row(key, value, ours, f"table5.{case}.gains.{state}" in fitted))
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
            "fitted": sorted(fitted), "table4_signs": signs}
