"""The laws the graph flies: the design at one velocity, or a schedule's law at a velocity.

The rigid design (the paper's Table 3 case) is flown through (u0, n_z, theta, q) by Eq. (8);
the integrated flexible design through the six outputs (u0, n_z, theta, q, Z_T, Z_T_dot), for
which C is square. Every law carries the surface feedthrough of its design model
(fsw_sas.control_law) and a description shown in the SAS diagnostics and reload replies.
"""

from __future__ import annotations

from fsw_plant.linear_model import linear_model
from fsw_sas.control_law import ControlLaw
from fsw_sas.implementation import output_feedback_law
from fsw_sas.schedule import GainSchedule
from fsw_sas.synthesis import synthesize


def describe(velocity_ft_s: float, flexible: bool, surfaces: tuple[str, ...], rho: float,
             source: str, z_t_dot_weight: float = 0.0, z_t_weight: float = 0.0) -> str:
    """Human-readable name of a law (shown in the SAS diagnostics and reload replies)."""
    model = "flexible" if flexible else "rigid"
    elastic = "".join(f", {name} {w:g}" for name, w in (("Z_T_dot weight", z_t_dot_weight),
                                                       ("Z_T weight", z_t_weight)) if w)
    return (f"{source}: {model}-model design at {velocity_ft_s:g} ft/s, "
            f"surfaces {'+'.join(surfaces)}, rho {rho:g}{elastic}")


def design_law(velocity_ft_s: float = 1000.0, *, flexible: bool = False, rho: float = 25.0,
               gamma: float = 0.0, beta: float = 1.0, tau_n: float | None = None,
               z_t_dot_weight: float = 0.0, z_t_weight: float = 0.0) -> ControlLaw:
    """The output-feedback law designed at ``velocity_ft_s`` (default: the paper's 1000 ft/s
    canard design on the rigid model through the four measurements; ``flexible``: the flexible
    model through its six outputs). ``tau_n`` None: the fitted stick time constant; the
    elastic weights (flexible only) add Z_T_dot and Z_T to the cost (fsw_sas.synthesis)."""
    plant = linear_model(velocity_ft_s, flexible=flexible)
    design = synthesize(plant, rho=rho, gamma=gamma, beta=beta, tau_n=tau_n,
                        velocity=float(velocity_ft_s), z_t_dot_weight=z_t_dot_weight,
                        z_t_weight=z_t_weight)
    return output_feedback_law(design, plant, tuple(plant.output_labels), describe(
        velocity_ft_s, flexible, design.surfaces, rho, "design point", z_t_dot_weight,
        z_t_weight))


def scheduled_law(schedule: GainSchedule, velocity_ft_s: float, source: str) -> ControlLaw:
    """The schedule's law at ``velocity_ft_s`` (ValueError outside its grid)."""
    return schedule.law(float(velocity_ft_s), describe(
        velocity_ft_s, schedule.flexible, schedule.surfaces, schedule.rho, source,
        schedule.z_t_dot_weight, schedule.z_t_weight))
