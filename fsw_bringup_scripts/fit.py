"""Identify the model parameters that Table 1 does not pin from the paper's own numbers.

Three deterministic least-squares stages (scipy.optimize.least_squares, trust-region
reflective, within each parameter's physical bounds), each fitting few parameters to a
declared set of paper targets; every other number of the paper is then a prediction.

1. Rigid geometry and stick: canard aerodynamic-centre station and stick time constant tau_n,
   to Table 3 (short-period eigenvalues; alpha, q and stick gains). The phugoid, the u0 and
   theta gains and Table 4 are predictions (there is no drag parameter: the model has no
   drag).
2. Wing elasticity: wing mass and bending mode shape, to the canard-only column of Table 5
   (eigenvalues; alpha and q gains).
3. Flaperon: flap-chord ratio (Glauert's thin-airfoil flap) and the wing's torsional inertia
   (with the Table 1 torsion frequency, its torsional stiffness), to the flaperon-only design
   of Table 5 (eigenvalues; alpha, q and stick gains) and its Table 6 RMS. The combined
   design, every theta and u0 gain and the other Table 6 entries stay predictions.

Held fixed (documented choices, not fitted): structural damping 2 %; the wing's elastic and
mass axis at its quarter chord, the aerodynamic centre (the paper's 6-state model has no
twist under the wing's own angle-of-attack loads; only the flaperon's moment twists the wing,
and a fit that frees the axis puts it at 0.25 c within 0.01 c); pilot station FS 200 in (about
24 ft ahead of the cg; it only enters n_z, and no target of the paper fixes it). Residuals are
relative errors.

Command line (fsw_bringup_scripts.fit_cli): ``fsw-fit [--output FILE]`` rewrites the packaged
parameter file.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from fsw_plant import paper
from fsw_plant.aircraft import load_aircraft
from fsw_plant.model import linearize
from fsw_plant.parameters import SPECS, ModelParameters

#: Starting point of the fit (also the fixed values of the parameters no stage fits).
START = ModelParameters(
    canard_ac_station=380.0,
    wing_elastic_axis=0.25,
    wing_mass=60.0,
    bending_shape_exponent=2.0,
    structural_damping_ratio=0.02,
    flaperon_chord_ratio=0.15,
    pilot_station=200.0,
    wing_torsional_inertia=2.0,
    stick_time_constant=0.2,
)

#: least_squares' termination tolerances (dimensionless), one value for all three: ftol on the
#: relative cost reduction of a step, xtol on the step relative to the scaled parameters, gtol
#: on the scaled gradient. Every stage here ends on ftol.
TOLERANCE = 1e-12


def split_eigenvalues(eigenvalues: np.ndarray) -> dict[str, complex | list[float]]:
    """Name the closed-loop roots: 'bending' (fastest complex pair, upper member),
    'phugoid' (slowest complex pair), 'real' (real roots, most negative first)."""
    ev = np.asarray(eigenvalues)
    upper = ev[ev.imag > 1e-9]
    real = np.sort(ev[np.abs(ev.imag) <= 1e-9].real)
    out: dict[str, complex | list[float]] = {"real": [float(r) for r in real]}
    if len(upper):
        out["phugoid"] = complex(upper[np.argmin(np.abs(upper))])
        if len(upper) > 1:
            out["bending"] = complex(upper[np.argmax(np.abs(upper))])
    return out


def design_eigenvalues_and_gains(params: ModelParameters, flexible: bool, case: str):
    """Closed-loop eigenvalues and gains of the paper's design ``case`` at 1000 ft/s."""
    from fsw_sas.synthesis import synthesize  # fsw_sas builds on fsw_plant

    gamma, beta = paper.DESIGN_WEIGHTS[case]
    plant = linearize(paper.DESIGN_VELOCITY, flexible=flexible, parameters=params)
    design = synthesize(plant, rho=paper.RHO, gamma=gamma, beta=beta,
                        tau_n=params.stick_time_constant)
    return design, plant


def _rel(ours: float, theirs: float) -> float:
    return (ours - theirs) / abs(theirs)


def rigid_residuals(params: ModelParameters) -> dict[str, float]:
    design, _ = design_eigenvalues_and_gains(params, False, "canard")
    real = split_eigenvalues(design.closed_loop_eigenvalues)["real"]
    t3 = paper.TABLE3
    res = {
        "table3.eigenvalues.short_period_fast": _rel(real[0], t3["eigenvalues"][0].real),
        "table3.eigenvalues.short_period_slow": _rel(real[1], t3["eigenvalues"][1].real),
    }
    for state in ("alpha", "q", "theta_c"):
        res[f"table3.gains.{state}"] = _rel(design.gain("canard", state), t3["gains"][state])
    return res


def elastic_residuals(params: ModelParameters) -> dict[str, float]:
    design, _ = design_eigenvalues_and_gains(params, True, "canard")
    ev = split_eigenvalues(design.closed_loop_eigenvalues)
    target = paper.TABLE5["canard"]
    bend = ev["bending"]
    res = {
        "table5.canard.eigenvalues.bending.real": _rel(bend.real, target["eigenvalues"][0].real),
        "table5.canard.eigenvalues.bending.imag": _rel(bend.imag, target["eigenvalues"][0].imag),
        "table5.canard.eigenvalues.fast": _rel(ev["real"][0], target["eigenvalues"][1].real),
        "table5.canard.eigenvalues.slow": _rel(ev["real"][1], target["eigenvalues"][2].real),
    }
    for state in ("alpha", "q"):
        res[f"table5.canard.gains.{state}"] = _rel(design.gain("canard", state),
                                                   target["gains"]["canard"][state])
    return res


def flaperon_residuals(params: ModelParameters) -> dict[str, float]:
    from fsw_sas.implementation import state_feedback_loop
    from fsw_sas.rms import rms_activity

    design, plant = design_eigenvalues_and_gains(params, True, "flaperon")
    ev = split_eigenvalues(design.closed_loop_eigenvalues)
    target = paper.TABLE5["flaperon"]
    bend = ev["bending"]
    res = {
        "table5.flaperon.eigenvalues.bending.real": _rel(bend.real,
                                                         target["eigenvalues"][0].real),
        "table5.flaperon.eigenvalues.bending.imag": _rel(bend.imag,
                                                         target["eigenvalues"][0].imag),
        "table5.flaperon.eigenvalues.fast": _rel(ev["real"][0], target["eigenvalues"][1].real),
        "table5.flaperon.eigenvalues.slow": _rel(ev["real"][1], target["eigenvalues"][2].real),
    }
    for state in ("alpha", "q", "theta_c"):
        res[f"table5.flaperon.gains.{state}"] = _rel(design.gain("flaperon", state),
                                                     target["gains"]["flaperon"][state])
    rms = rms_activity(state_feedback_loop(plant, design), tau_n=design.tau_n,
                       variance=paper.STICK_VARIANCE)
    res["table6.flaperon.flaperon"] = _rel(rms["flaperon"], paper.TABLE6["flaperon"][0])
    return res


@dataclass(frozen=True)
class Stage:
    name: str
    parameters: tuple[str, ...]
    residuals: Callable[[ModelParameters], dict[str, float]]


STAGES = (
    Stage("rigid", ("canard_ac_station", "stick_time_constant"), rigid_residuals),
    Stage("elastic", ("wing_mass", "bending_shape_exponent"), elastic_residuals),
    Stage("flaperon", ("flaperon_chord_ratio", "wing_torsional_inertia"), flaperon_residuals),
)


@dataclass(frozen=True)
class FitResult:
    params: ModelParameters
    residuals: dict[str, float]
    at_bounds: list[str]
    stages: list[dict]


def _run_stage(stage: Stage, params: ModelParameters) -> tuple[ModelParameters, dict]:
    names = stage.parameters
    lower = np.array([SPECS[n].lower for n in names])
    upper = np.array([SPECS[n].upper for n in names])
    scale = upper - lower

    def with_values(z: np.ndarray) -> ModelParameters:
        return params.replace(**{n: float(v) for n, v in zip(names, lower + z * scale,
                                                              strict=True)})

    def fun(z: np.ndarray) -> np.ndarray:
        return np.array(list(stage.residuals(with_values(z)).values()))

    z0 = np.array([(getattr(params, n) - lo) / s for n, lo, s in zip(names, lower, scale,
                                                                    strict=True)])
    sol = least_squares(fun, z0, bounds=(0.0, 1.0), x_scale=0.1, xtol=TOLERANCE,
                        ftol=TOLERANCE, gtol=TOLERANCE, max_nfev=400)
    fitted = with_values(sol.x)
    at_bounds = [n for n, z in zip(names, sol.x, strict=True) if min(z, 1.0 - z) < 1e-4]
    return fitted, {"stage": stage.name, "parameters": list(names),
                    "targets": list(stage.residuals(fitted)), "at_bounds": at_bounds,
                    "cost": float(sol.cost), "evaluations": int(sol.nfev)}


def fit(start: ModelParameters = START) -> FitResult:
    """Run every stage in order from ``start``; deterministic."""
    load_aircraft()  # fail early on a bad aircraft file
    params = start
    stages = []
    for stage in STAGES:
        params, info = _run_stage(stage, params)
        stages.append(info)
    residuals: dict[str, float] = {}
    for stage in STAGES:
        residuals.update(stage.residuals(params))
    at_bounds = [n for info in stages for n in info["at_bounds"]]
    return FitResult(params, residuals, at_bounds, stages)
