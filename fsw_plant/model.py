"""The linear longitudinal model of the flexible FSW aircraft at any velocity.

State (paper's units): u0 = u/U (1), alpha (rad), theta (rad), q (rad/s), then for each
elastic mode its coordinate and rate (bending: Z_T, tip displacement over semispan, positive
tip-down, and Z_T_dot in 1/s). Inputs: flaperon and canard deflections (rad, trailing edge
down / leading edge up give positive lift), and the vertical gust velocity (ft/s, positive up,
so an updraft raises alpha). Outputs: u0, n_z (g at the pilot station, positive up), theta
(rad), q (rad/s) as measured on the rigid fuselage, then the elastic coordinates and rates.

Level flight at sea level, stability axes, quasi-steady incompressible strip theory
(geometry.py) and the mean-axis free-free modes (modes.py). Every aerodynamic coefficient is
a function of U alone, so models for many velocities are built at once by broadcasting over
a velocity array: ``linearize_batch``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from fsw_plant.aircraft import Aircraft, load_aircraft
from fsw_plant.geometry import DEFAULT_STRIPS, Layout, build_layout
from fsw_plant.modes import MODE_STATES, ModalModel, assemble_modes
from fsw_plant.parameters import ModelParameters, load_parameters

if TYPE_CHECKING:
    import control

#: Sea-level air density, slug/ft^3 (ISA).
RHO_SEA_LEVEL = 0.0023769
#: Standard gravity, ft/s^2.
G = 32.174

RIGID_STATES = ("u0", "alpha", "theta", "q")
SURFACES = ("flaperon", "canard")
DISTURBANCES = ("gust",)
INPUTS = SURFACES + DISTURBANCES
MEASUREMENTS = ("u0", "n_z", "theta", "q")
#: Velocity envelope the model is meant for, ft/s.
VELOCITY_RANGE = (100.0, 3000.0)


def state_names(modes: tuple[str, ...]) -> tuple[str, ...]:
    return RIGID_STATES + tuple(name for m in modes for name in MODE_STATES[m])


def output_names(modes: tuple[str, ...]) -> tuple[str, ...]:
    return MEASUREMENTS + state_names(modes)[len(RIGID_STATES):]


@dataclass(frozen=True)
class Coefficients:
    """Velocity-independent pieces of the model: A(U) = sum of powers of U times these.

    ``force_x0 + force_x1 / U`` maps the state to (lift, pitching moment, generalized forces)
    divided by dynamic pressure; likewise ``force_u0 + force_u1 / U`` for the inputs.
    """

    aircraft: Aircraft
    params: ModelParameters
    layout: Layout
    modes: ModalModel | None
    force_x0: np.ndarray
    force_x1: np.ndarray
    force_u0: np.ndarray
    force_u1: np.ndarray
    sensor_elastic_rotation: bool

    @property
    def mode_names(self) -> tuple[str, ...]:
        return () if self.modes is None else self.modes.names

    @property
    def states(self) -> tuple[str, ...]:
        return state_names(self.mode_names)

    @property
    def outputs(self) -> tuple[str, ...]:
        return output_names(self.mode_names)


def build_coefficients(
    aircraft: Aircraft,
    params: ModelParameters,
    modes: tuple[str, ...] = ("bending",),
    strips: int = DEFAULT_STRIPS,
    sensor_elastic_rotation: bool = True,
) -> Coefficients:
    """Assemble the strip-theory force coefficients for the flexible aircraft."""
    layout = build_layout(aircraft, params, strips)
    modal = assemble_modes(aircraft, params, layout, modes) if modes else None
    n_modes = len(modes)
    n_x = 4 + 2 * n_modes
    n_el = len(layout.x_lift)
    i_coord = 4 + 2 * np.arange(n_modes)
    # Angle of attack of each element: alpha_j = (R0 + R1/U) x + (S0 + S1/U) u.
    r0 = np.zeros((n_el, n_x))
    r1 = np.zeros((n_el, n_x))
    s0 = np.zeros((n_el, len(INPUTS)))
    s1 = np.zeros((n_el, len(INPUTS)))
    r0[:, 1] = 1.0
    r1[:, 3] = -layout.x_lift
    s0[layout.canard, INPUTS.index("canard")] = 1.0
    s1[:, INPUTS.index("gust")] = 1.0
    if modal is not None:
        r0[:, i_coord] = modal.alpha.T
        r1[:, i_coord + 1] = modal.z_lift.T
    # Force weights: lift (up), pitching moment (nose-up), generalized forces.
    weights = np.vstack([np.ones(n_el), layout.x_lift]
                        + ([-modal.z_lift] if modal is not None else []))
    lift_per_alpha = layout.area * layout.lift_slope
    force_x0 = weights @ (lift_per_alpha[:, None] * r0)
    force_x1 = weights @ (lift_per_alpha[:, None] * r1)
    force_u0 = weights @ (lift_per_alpha[:, None] * s0)
    force_u1 = weights @ (lift_per_alpha[:, None] * s1)
    # Flaperon: section lift per radian on every wing strip, acting at its centre of pressure.
    wing = layout.is_wing
    flap_lift = np.where(wing, layout.area * params.flaperon_lift_effectiveness, 0.0)
    x_flap = np.where(wing, np.nan_to_num(layout.x_flaperon), 0.0)
    flap_weights = np.vstack([np.ones(n_el), x_flap]
                             + ([-modal.z_flaperon] if modal is not None else []))
    force_u0[:, INPUTS.index("flaperon")] += flap_weights @ flap_lift
    return Coefficients(aircraft, params, layout, modal, force_x0, force_x1, force_u0, force_u1,
                        sensor_elastic_rotation)


def batch_matrices(coef: Coefficients, velocity) -> tuple[np.ndarray, ...]:
    """A, B (inputs INPUTS), C, D for every velocity in ``velocity`` (ft/s), stacked.

    Returns arrays of shape (N, n, n), (N, n, 3), (N, p, n), (N, p, 3).
    """
    U = np.atleast_1d(np.asarray(velocity, dtype=float))
    if np.any(~np.isfinite(U)) or np.any(U <= 0.0):
        raise ValueError(f"velocity must be positive and finite (ft/s), got {velocity!r}")
    ac, params, modal = coef.aircraft, coef.params, coef.modes
    n_modes = len(coef.mode_names)
    n_x = 4 + 2 * n_modes
    m, inertia, S = ac.mass, ac.pitch_inertia, ac.wing_area
    qbar = 0.5 * RHO_SEA_LEVEL * U**2
    u_inv = (1.0 / U)[:, None, None]
    Fx = qbar[:, None, None] * (coef.force_x0 + coef.force_x1 * u_inv)
    Fu = qbar[:, None, None] * (coef.force_u0 + coef.force_u1 * u_inv)
    lift_x, moment_x, gen_x = Fx[:, 0], Fx[:, 1], Fx[:, 2:]
    lift_u, moment_u, gen_u = Fu[:, 0], Fu[:, 1], Fu[:, 2:]

    N = len(U)
    A = np.zeros((N, n_x, n_x))
    B = np.zeros((N, n_x, len(INPUTS)))
    mU = (m * U)[:, None]
    induced = 1.0 / (math.pi * params.oswald_efficiency * ac.wing_aspect_ratio)
    cl0 = m * G / (qbar * S)
    drag0 = qbar * S * (params.zero_lift_drag_coefficient + induced * cl0**2)
    # u0 row: m U du0/dt = -2 D0 u0 - 2 K CL0 dL + L0 alpha - m g theta (stability axes).
    induced_drag = (2.0 * induced * cl0)[:, None]
    A[:, 0] = -induced_drag * lift_x / mU
    A[:, 0, 0] += -2.0 * drag0 / (m * U)
    A[:, 0, 1] += G / U
    A[:, 0, 2] += -G / U
    B[:, 0] = -induced_drag * lift_u / mU
    # alpha row: m U (dalpha/dt - q) = -(dL_aero + 2 L0 u0).
    A[:, 1] = -lift_x / mU
    A[:, 1, 0] += -2.0 * G / U
    A[:, 1, 3] += 1.0
    B[:, 1] = -lift_u / mU
    A[:, 2, 3] = 1.0
    A[:, 3] = moment_x / inertia
    B[:, 3] = moment_u / inertia
    if n_modes:
        minv = np.linalg.inv(modal.mass)
        ic = 4 + 2 * np.arange(n_modes)
        A[:, ic, ic + 1] = 1.0
        structural = np.zeros((n_modes, n_x))
        structural[:, ic] = -modal.stiffness
        structural[:, ic + 1] = -modal.damping
        A[:, ic + 1] = np.einsum("ij,njk->nik", minv, gen_x + structural)
        B[:, ic + 1] = np.einsum("ij,njk->nik", minv, gen_u)

    C, D = _outputs(coef, U, A, B)
    return A, B, C, D


def _outputs(coef: Coefficients, U: np.ndarray, A: np.ndarray, B: np.ndarray):
    modal = coef.modes
    n_modes = len(coef.mode_names)
    N, n_x, _ = A.shape
    C = np.zeros((N, 4 + 2 * n_modes, n_x))
    D = np.zeros((N, 4 + 2 * n_modes, B.shape[2]))
    x_p = coef.layout.x_pilot
    C[:, 0, 0] = 1.0
    C[:, 2, 2] = 1.0
    C[:, 3, 3] = 1.0
    # n_z (g, up) = [U (q - alpha_dot) + x_p q_dot - sum z_pilot,i eta_ddot_i] / g.
    Uc = U[:, None]
    C[:, 1] = -Uc * A[:, 1] + x_p * A[:, 3]
    C[:, 1, 3] += U
    D[:, 1] = -Uc * B[:, 1] + x_p * B[:, 3]
    if n_modes:
        z_pilot = modal.fuselage_z(x_p)
        ic = 4 + 2 * np.arange(n_modes)
        C[:, 1] -= np.einsum("i,nik->nk", z_pilot, A[:, ic + 1])
        D[:, 1] -= np.einsum("i,nik->nk", z_pilot, B[:, ic + 1])
        if coef.sensor_elastic_rotation:
            C[:, 2, ic] = modal.pitch
            C[:, 3, ic + 1] = modal.pitch
        C[:, 4 + np.arange(2 * n_modes), 4 + np.arange(2 * n_modes)] = 1.0
    C[:, 1] /= G
    D[:, 1] /= G
    return C, D


@lru_cache(maxsize=32)
def _cached_coefficients(
    aircraft: Aircraft, params: ModelParameters, modes: tuple[str, ...], strips: int,
    sensor_elastic_rotation: bool,
) -> Coefficients:
    return build_coefficients(aircraft, params, modes, strips, sensor_elastic_rotation)


@lru_cache(maxsize=1)
def _default_aircraft() -> Aircraft:
    return load_aircraft()


@lru_cache(maxsize=1)
def _default_parameters() -> ModelParameters:
    return load_parameters()


def coefficients(
    *,
    flexible: bool = True,
    torsion: bool = False,
    aircraft: Aircraft | None = None,
    parameters: ModelParameters | None = None,
    strips: int = DEFAULT_STRIPS,
    sensor_elastic_rotation: bool = True,
) -> Coefficients:
    """The (cached) model coefficients for the packaged or given data."""
    modes: tuple[str, ...] = ()
    if flexible:
        modes = ("bending", "torsion") if torsion else ("bending",)
    elif torsion:
        raise ValueError("torsion=True needs flexible=True")
    return _cached_coefficients(
        aircraft or _default_aircraft(), parameters or _default_parameters(), modes, strips,
        sensor_elastic_rotation,
    )


def linearize(
    velocity: float,
    *,
    flexible: bool = True,
    torsion: bool = False,
    aircraft: Aircraft | None = None,
    parameters: ModelParameters | None = None,
    strips: int = DEFAULT_STRIPS,
    sensor_elastic_rotation: bool = True,
) -> control.StateSpace:
    """Linear model at ``velocity`` ft/s, sea level, as a named python-control StateSpace.

    ``flexible=False`` gives the rigid 4-state aircraft (Eq. 2); ``flexible=True`` adds the
    first wing bending mode (Eq. 1) and, with ``torsion=True``, the first torsion mode.
    Inputs are ('flaperon', 'canard', 'gust'); see the module docstring for units.
    """
    if not np.isscalar(velocity):
        raise TypeError("velocity must be a scalar (use linearize_batch for arrays)")
    coef = coefficients(flexible=flexible, torsion=torsion, aircraft=aircraft,
                        parameters=parameters, strips=strips,
                        sensor_elastic_rotation=sensor_elastic_rotation)
    A, B, C, D = batch_matrices(coef, velocity)
    import control  # on first use: ~1 s to import (fsw_plant.linear_model does without)

    return control.ss(A[0], B[0], C[0], D[0], states=list(coef.states), inputs=list(INPUTS),
                      outputs=list(coef.outputs), name=f"fsw_{round(velocity)}")


def linearize_batch(velocities, **kwargs) -> tuple[np.ndarray, ...]:
    """(A, B, C, D) stacked over ``velocities`` ft/s; keyword arguments as ``linearize``."""
    return batch_matrices(coefficients(**kwargs), velocities)
