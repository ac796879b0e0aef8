"""Gain sets for the SAS node: design-point laws, schedules (rigid or flexible design), files.

A gain set is an output-feedback law ``u = G_y y + G_thetac theta_c`` (paper's sign, rad of
surface per unit of measurement in the paper's units) plus the surface feedthrough ``D_m`` of
its design model at the same velocity, which the sampled SAS uses to solve the algebraic loop
(see fsw_sas.sampled_data). The rigid design (the paper's Table 3 case) is flown through
(u0, n_z, theta, q) by Eq. (8); the integrated flexible design through the six outputs
(u0, n_z, theta, q, Z_T, Z_T_dot), for which C is square.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fsw_plant.model import SURFACES, linearize, output_names, state_names
from fsw_sas.implementation import OutputFeedbackLaw, output_feedback_law
from fsw_sas.schedule import GainSchedule
from fsw_sas.synthesis import synthesize

#: Every signal name a gain may refer to (model outputs and states, with elastic modes).
KNOWN_SIGNALS = frozenset(output_names(("bending", "torsion"))) | frozenset(
    state_names(("bending", "torsion")))
KNOWN_SURFACES = frozenset(SURFACES)


@dataclass(frozen=True)
class GainSet:
    """One SAS law with names: G_y (m, p), G_thetac (m,), feedthrough D_m (p, m)."""

    G_y: np.ndarray
    G_thetac: np.ndarray
    feedthrough: np.ndarray
    surfaces: tuple[str, ...]
    measurements: tuple[str, ...]
    description: str

    def parameters(self) -> dict[str, object]:
        """The SAS node's ``gains.*`` parameter values (row-major double arrays)."""
        return {
            "gains.surfaces": list(self.surfaces),
            "gains.measurements": list(self.measurements),
            "gains.G_y": [float(v) for v in np.ravel(self.G_y)],
            "gains.G_thetac": [float(v) for v in np.ravel(self.G_thetac)],
            "gains.feedthrough": [float(v) for v in np.ravel(self.feedthrough)],
            "gains.description": self.description,
        }


def describe(velocity_ft_s: float, flexible: bool, surfaces: tuple[str, ...], rho: float,
             source: str) -> str:
    """Human-readable name of a gain set (shown in the SAS diagnostics and reload replies)."""
    model = "flexible" if flexible else "rigid"
    return (f"{source}: {model}-model design at {velocity_ft_s:g} ft/s, "
            f"surfaces {'+'.join(surfaces)}, rho {rho:g}")


def from_law(law: OutputFeedbackLaw, velocity_ft_s: float, flexible: bool,
             description: str) -> GainSet:
    """Attach the design model's surface feedthrough at ``velocity_ft_s`` to ``law``."""
    plant = linearize(float(velocity_ft_s), flexible=flexible)
    rows = [plant.output_labels.index(y) for y in law.outputs]
    cols = [plant.input_labels.index(s) for s in law.surfaces]
    return GainSet(G_y=np.atleast_2d(law.G_y), G_thetac=np.ravel(law.G_thetac),
                   feedthrough=np.asarray(plant.D)[np.ix_(rows, cols)],
                   surfaces=tuple(law.surfaces), measurements=tuple(law.outputs),
                   description=description)


def design_law(velocity_ft_s: float, *, flexible: bool = False, rho: float = 25.0,
               gamma: float = 0.0, beta: float = 1.0,
               tau_n: float | None = None) -> OutputFeedbackLaw:
    """Output-feedback law of the design at ``velocity_ft_s``: rigid model through the four
    measurements (Eq. 8), or flexible model through its six outputs. ``tau_n`` None: the
    fitted stick time constant."""
    plant = linearize(float(velocity_ft_s), flexible=flexible)
    design = synthesize(plant, rho=rho, gamma=gamma, beta=beta, tau_n=tau_n,
                        velocity=float(velocity_ft_s))
    return output_feedback_law(design, plant, outputs=tuple(plant.output_labels))


def design_gain_set(velocity_ft_s: float = 1000.0, *, flexible: bool = False, rho: float = 25.0,
                    gamma: float = 0.0, beta: float = 1.0, tau_n: float | None = None) -> GainSet:
    """The gain set designed at one velocity (default: the paper's 1000 ft/s canard design)."""
    law = design_law(velocity_ft_s, flexible=flexible, rho=rho, gamma=gamma, beta=beta,
                     tau_n=tau_n)
    return from_law(law, velocity_ft_s, flexible,
                    describe(velocity_ft_s, flexible, law.surfaces, rho, "design point"))


def scheduled_gain_set(schedule: GainSchedule, velocity_ft_s: float, source: str) -> GainSet:
    """The schedule's law at ``velocity_ft_s`` (ValueError outside its grid), with feedthrough."""
    law = schedule.law(float(velocity_ft_s))
    flexible = schedule.flexible
    return from_law(law, velocity_ft_s, flexible,
                    describe(velocity_ft_s, flexible, law.surfaces, schedule.rho, source))
