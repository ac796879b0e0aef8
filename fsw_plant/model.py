"""The linear longitudinal model of the flexible FSW aircraft at any velocity.

State (paper's units): u0 = u/V (1), the body-axis forward velocity perturbation over the
flight velocity V; alpha (rad), the perturbation of the angle of attack (the angle between
the body x-axis and the velocity); theta (rad); q (rad/s); then for each dynamic elastic mode
its coordinate and rate (bending: Z_T, tip displacement over semispan, positive tip-down, and
Z_T_dot in 1/s). Inputs: flaperon and canard deflections (rad, trailing edge down / leading
edge up give positive lift), and the vertical gust velocity (ft/s, positive up, so an updraft
raises alpha). Outputs: u0, n_z (g at the pilot station, positive up), theta (rad), q (rad/s)
as measured on the rigid fuselage, then the elastic coordinates and rates.

Axes and forces. The equations are written in the body-fixed mean axes of the deformed
aircraft (the paper's "mean reference axis"), linearized about level flight at sea level with
the trim angle of attack alpha0 (so U0 = V cos alpha0, W0 = V sin alpha0, theta0 = alpha0).
Quasi-steady incompressible strip theory (geometry.py) gives each lifting element a normal
force, taken along the body z-axis: there is no chordwise aerodynamic force and no drag, and
the thrust is constant (it balances the trim's chordwise weight component, m g sin alpha0).
Table 1 gives no drag data, and the paper's theta gains need zero speed damping. The
equations are then

    du0/dt    = -sin(alpha0) q - (g/V) cos(alpha0) theta,
    dalpha/dt = q - dL / (m V),      dq/dt = dM / I,
    M_e (eta_ddot + 2 zeta w eta_dot + w^2 eta) = dQ,

where dL, dM, dQ are the perturbations of lift, pitching moment and generalized forces:
strip-theory loads on each element's angle of attack, plus the trim loads scaled by the
dynamic-pressure perturbation 2 dV/V = 2 (u0 + sin(alpha0) alpha) (this is how the trim load
enters the bending equation: 2 Q0 dV/V). The -sin(alpha0) q term (the body-axis W0 q) gives
Table 4's u0 eigenvector components their sign and size. The trim (alpha0, canard deflection,
static elastic deflections) solves lift = weight, moment = 0 and the static elastic
equilibrium at each velocity, to first order in alpha0; the wing and canard have no incidence
(their zero-lift lines lie along the body x-axis).

Elastic modes (modes.py). ``flexible=True`` has the first bending mode as a dynamic mode and
the first torsion mode (Table 1: 212.9 rad/s) quasi-statically: its inertia and damping are
dropped and its coordinate, the solution of K_t tau = Q_t(x, u) at each velocity, is
substituted into the other equations, so the model keeps the paper's 6 states. The flaperon's
section moment twists the wing nose-down and cuts its lift: the flaperon's effectiveness
falls with dynamic pressure towards reversal. ``torsion=True`` makes the torsion mode dynamic
(8 states). The quasi-static mode's rigid-body (mean-axis) share is left out of the sensors.

Every strip-theory coefficient is a function of U alone, so models for many velocities are
built at once by broadcasting over a velocity array: ``linearize_batch``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache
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
#: Column of each input in B.
_FLAPERON, _CANARD, _GUST = (INPUTS.index(name) for name in INPUTS)


def state_names(modes: tuple[str, ...]) -> tuple[str, ...]:
    return RIGID_STATES + tuple(name for m in modes for name in MODE_STATES[m])


def output_names(modes: tuple[str, ...]) -> tuple[str, ...]:
    return MEASUREMENTS + state_names(modes)[len(RIGID_STATES):]


@dataclass(frozen=True)
class Coefficients:
    """Velocity-independent pieces of the model.

    ``modes`` holds every elastic mode, the dynamic ones (with states) first, then the
    quasi-static ones named in ``static_modes``. The extended state is the model's state
    followed by one coordinate per quasi-static mode. ``force_x0 + force_x1 / U`` maps the
    extended state to (lift, pitching moment, generalized force of every mode) divided by the
    dynamic pressure; likewise ``force_u0 + force_u1 / U`` for the inputs.
    """

    aircraft: Aircraft
    params: ModelParameters
    layout: Layout
    modes: ModalModel | None
    static_modes: tuple[str, ...]
    force_x0: np.ndarray
    force_x1: np.ndarray
    force_u0: np.ndarray
    force_u1: np.ndarray
    sensor_elastic_rotation: bool

    @property
    def mode_names(self) -> tuple[str, ...]:
        """The dynamic elastic modes (those with states)."""
        if self.modes is None:
            return ()
        return tuple(m for m in self.modes.names if m not in self.static_modes)

    @cached_property
    def structure(self) -> _Structure:
        """Velocity-independent index sets and structural matrices (computed once)."""
        modal = self.modes
        n_dyn = len(self.mode_names)
        n_all = 0 if modal is None else len(modal.names)
        n_x = 4 + 2 * n_dyn
        coord = _coordinates(n_dyn, n_all)
        dyn = np.arange(n_dyn)
        stiffness = modal.stiffness if n_all else np.zeros((0, 0))
        trim_structure = np.zeros((2 + n_all, 2 + n_all))
        trim_structure[2:, 2:] = stiffness
        structural = np.zeros((n_dyn, n_x))
        structural[:, 4 + 2 * dyn] = -stiffness[np.ix_(dyn, dyn)]
        structural[:, 5 + 2 * dyn] = -modal.damping[np.ix_(dyn, dyn)] if n_dyn else 0.0
        static = np.arange(n_dyn, n_all)
        return _Structure(
            n_dynamic=n_dyn, n_states=n_x, coordinates=coord,
            trim_per_q=np.hstack([self.force_x0[:, [1]], self.force_u0[:, [_CANARD]],
                                  self.force_x0[:, coord]]),
            trim_structure=trim_structure,
            mass_inverse=np.linalg.inv(modal.mass[np.ix_(dyn, dyn)]) if n_dyn
            else np.zeros((0, 0)),
            structural=structural,
            static_stiffness=stiffness[np.ix_(static, static)],
        )

    @property
    def states(self) -> tuple[str, ...]:
        return state_names(self.mode_names)

    @property
    def outputs(self) -> tuple[str, ...]:
        return output_names(self.mode_names)


@dataclass(frozen=True)
class _Structure:
    """Index sets and structural matrices of a Coefficients (see Coefficients.structure)."""

    n_dynamic: int
    n_states: int
    coordinates: np.ndarray      # extended-state column of every mode's coordinate
    trim_per_q: np.ndarray       # trim equations per unit dynamic pressure
    trim_structure: np.ndarray   # their elastic restoring part
    mass_inverse: np.ndarray     # inverse generalized mass of the dynamic modes
    structural: np.ndarray       # -K, -C of the dynamic modes on the state
    static_stiffness: np.ndarray  # K of the quasi-static modes


def build_coefficients(
    aircraft: Aircraft,
    params: ModelParameters,
    modes: tuple[str, ...] = ("bending",),
    strips: int = DEFAULT_STRIPS,
    sensor_elastic_rotation: bool = True,
    static_modes: tuple[str, ...] = (),
) -> Coefficients:
    """Assemble the strip-theory coefficients; ``static_modes`` are quasi-static."""
    layout = build_layout(aircraft, params, strips)
    names = tuple(modes) + tuple(static_modes)
    modal = assemble_modes(aircraft, params, layout, names) if names else None
    n_dyn, n_all = len(modes), len(names)
    n_x = 4 + 2 * n_dyn
    n_el = len(layout.x_lift)
    # Angle of attack of each element: alpha_j = (R0 + R1/U) x_ext + (S0 + S1/U) u.
    r0 = np.zeros((n_el, n_x + n_all - n_dyn))
    r1 = np.zeros_like(r0)
    s0 = np.zeros((n_el, len(INPUTS)))
    s1 = np.zeros_like(s0)
    r0[:, 1] = 1.0
    r1[:, 3] = -layout.x_lift
    s0[layout.canard, _CANARD] = 1.0
    s1[:, _GUST] = 1.0
    if modal is not None:
        r0[:, _coordinates(n_dyn, n_all)] = modal.alpha.T
        r1[:, 4 + 2 * np.arange(n_dyn) + 1] = modal.z_lift[:n_dyn].T
    # Force weights: lift (up), pitching moment (nose-up), generalized forces.
    weights = np.vstack([np.ones(n_el), layout.x_lift]
                        + ([-modal.z_lift] if modal is not None else []))
    lift_per_alpha = (layout.area * layout.lift_slope)[:, None]
    force_u0 = weights @ (lift_per_alpha * s0)
    # Flaperon: the flap's section lift on every wing strip, at its centre of pressure.
    wing = layout.is_wing
    flap_lift = np.where(wing, layout.area * layout.flap_lift_slope, 0.0)
    x_flap = np.where(wing, np.nan_to_num(layout.x_flaperon), 0.0)
    flap_weights = np.vstack([np.ones(n_el), x_flap]
                             + ([-modal.z_flaperon] if modal is not None else []))
    force_u0[:, _FLAPERON] += flap_weights @ flap_lift
    return Coefficients(
        aircraft=aircraft, params=params, layout=layout, modes=modal,
        static_modes=tuple(static_modes), force_x0=weights @ (lift_per_alpha * r0),
        force_x1=weights @ (lift_per_alpha * r1), force_u0=force_u0,
        force_u1=weights @ (lift_per_alpha * s1), sensor_elastic_rotation=sensor_elastic_rotation,
    )


def _coordinates(n_dyn: int, n_all: int) -> np.ndarray:
    """Columns of every mode's coordinate in the extended state (dynamic, then static)."""
    n_x = 4 + 2 * n_dyn
    return np.concatenate([4 + 2 * np.arange(n_dyn), n_x + np.arange(n_all - n_dyn)])


@dataclass(frozen=True)
class Trim:
    """Level-flight trim at each of N velocities.

    ``alpha`` (N,) and ``canard`` (N,), rad: trim angle of attack of the body x-axis and
    canard deflection; ``elastic`` (N, modes): static elastic coordinates of every mode
    (dynamic, then quasi-static); ``generalized_load`` (N, modes): the trim loads'
    generalized forces Q0 = K eta0 (lb ft per unit coordinate).
    """

    alpha: np.ndarray
    canard: np.ndarray
    elastic: np.ndarray
    generalized_load: np.ndarray


def _velocities(velocity) -> np.ndarray:
    U = np.atleast_1d(np.asarray(velocity, dtype=float))
    if U.ndim != 1 or np.any(~np.isfinite(U)) or np.any(U <= 0.0):
        raise ValueError(f"velocity must be positive and finite (ft/s), got {velocity!r}")
    return U


def trim(coef: Coefficients, velocity) -> Trim:
    """Level-flight trim at every velocity in ``velocity`` (ft/s): lift = weight, zero
    pitching moment, static elastic equilibrium, flaperon undeflected (first order in alpha0).
    """
    return _trim(coef, _velocities(velocity))


def _trim(coef: Coefficients, U: np.ndarray) -> Trim:
    st = coef.structure
    qbar = 0.5 * RHO_SEA_LEVEL * U**2
    # Unknowns (alpha0, canard0, eta0); rows (lift, moment, generalized forces).
    system = qbar[:, None, None] * st.trim_per_q - st.trim_structure
    rhs = np.zeros((len(U), system.shape[1], 1))
    rhs[:, 0] = coef.aircraft.mass * G
    sol = np.linalg.solve(system, rhs)[..., 0]
    eta0 = sol[:, 2:]
    return Trim(alpha=sol[:, 0], canard=sol[:, 1], elastic=eta0,
                generalized_load=eta0 @ st.trim_structure[2:, 2:].T)


def batch_matrices(coef: Coefficients, velocity) -> tuple[np.ndarray, ...]:
    """A, B (inputs INPUTS), C, D for every velocity in ``velocity`` (ft/s), stacked.

    Returns arrays of shape (N, n, n), (N, n, 3), (N, p, n), (N, p, 3).
    """
    U = _velocities(velocity)
    ac, st = coef.aircraft, coef.structure
    n_dyn, n_x = st.n_dynamic, st.n_states
    N = len(U)
    m, inertia = ac.mass, ac.pitch_inertia
    qbar = 0.5 * RHO_SEA_LEVEL * U**2
    u_inv = (1.0 / U)[:, None, None]
    tr = _trim(coef, U)
    sin_a0, cos_a0 = np.sin(tr.alpha), np.cos(tr.alpha)
    # Loads per extended state: element angles of attack times q S a, then the trim loads
    # scaled by 2 dV/V = 2 (u0 + sin(alpha0) alpha).
    Fx = qbar[:, None, None] * (coef.force_x0 + coef.force_x1 * u_inv)
    Fu = qbar[:, None, None] * (coef.force_u0 + coef.force_u1 * u_inv)
    trim_loads = np.hstack([np.full((N, 1), m * G), np.zeros((N, 1)), tr.generalized_load])
    Fx[:, :, 0] += 2.0 * trim_loads
    Fx[:, :, 1] += 2.0 * trim_loads * sin_a0[:, None]
    Fx, Fu = _condense_static(coef, Fx, Fu)
    lift_x, moment_x, gen_x = Fx[:, 0], Fx[:, 1], Fx[:, 2:]
    lift_u, moment_u, gen_u = Fu[:, 0], Fu[:, 1], Fu[:, 2:]

    A = np.zeros((N, n_x, n_x))
    B = np.zeros((N, n_x, len(INPUTS)))
    mU = (m * U)[:, None]
    # u0 row: body-axis kinematics; no chordwise aerodynamic force, constant thrust.
    A[:, 0, 2] = -G / U * cos_a0
    A[:, 0, 3] = -sin_a0
    # alpha row: m V (dalpha/dt - q) = -dL.
    A[:, 1] = -lift_x / mU
    A[:, 1, 3] += 1.0
    B[:, 1] = -lift_u / mU
    A[:, 2, 3] = 1.0
    A[:, 3] = moment_x / inertia
    B[:, 3] = moment_u / inertia
    if n_dyn:
        ic = 4 + 2 * np.arange(n_dyn)
        A[:, ic, ic + 1] = 1.0
        A[:, ic + 1] = np.einsum("ij,njk->nik", st.mass_inverse, gen_x + st.structural)
        B[:, ic + 1] = np.einsum("ij,njk->nik", st.mass_inverse, gen_u)

    C, D = _outputs(coef, U, A, B)
    return A, B, C, D


def _condense_static(coef: Coefficients, Fx: np.ndarray, Fu: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Loads on the states and inputs with the quasi-static modes solved out.

    ``Fx`` (N, rows, extended states) and ``Fu`` (N, rows, inputs) are loads in lb (lb ft);
    each quasi-static mode s obeys K_s eta_s = Q_s(x, eta_s, u), so eta_s = S_x x + S_u u and
    the returned loads on (lift, moment, dynamic modes' generalized forces) are
    F[:, :n_x] + F[:, static] S_x and F_u + F[:, static] S_u.
    """
    st = coef.structure
    n_dyn, n_x = st.n_dynamic, st.n_states
    n_dr = 2 + n_dyn
    if Fx.shape[2] == n_x:
        return Fx[:, :n_dr], Fu[:, :n_dr]
    lhs = st.static_stiffness - Fx[:, n_dr:, n_x:]
    coupling = Fx[:, :n_dr, n_x:]
    s_xu = np.linalg.solve(lhs, np.concatenate([Fx[:, n_dr:, :n_x], Fu[:, n_dr:]], axis=2))
    return (Fx[:, :n_dr, :n_x] + coupling @ s_xu[:, :, :n_x],
            Fu[:, :n_dr] + coupling @ s_xu[:, :, n_x:])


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
        z_pilot = modal.fuselage_z(x_p)[:n_modes]
        ic = 4 + 2 * np.arange(n_modes)
        C[:, 1] -= np.einsum("i,nik->nk", z_pilot, A[:, ic + 1])
        D[:, 1] -= np.einsum("i,nik->nk", z_pilot, B[:, ic + 1])
        if coef.sensor_elastic_rotation:
            C[:, 2, ic] = modal.pitch[:n_modes]
            C[:, 3, ic + 1] = modal.pitch[:n_modes]
        C[:, 4 + np.arange(2 * n_modes), 4 + np.arange(2 * n_modes)] = 1.0
    C[:, 1] /= G
    D[:, 1] /= G
    return C, D


@lru_cache(maxsize=32)
def _cached_coefficients(
    aircraft: Aircraft, params: ModelParameters, modes: tuple[str, ...], strips: int,
    sensor_elastic_rotation: bool, static_modes: tuple[str, ...],
) -> Coefficients:
    return build_coefficients(aircraft, params, modes, strips, sensor_elastic_rotation,
                              static_modes)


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
    """The (cached) model coefficients for the packaged or given data.

    ``flexible=True``: bending dynamic and torsion quasi-static, or both dynamic with
    ``torsion=True``; ``flexible=False``: the rigid aircraft (no elastic mode at all).
    """
    modes: tuple[str, ...] = ()
    static: tuple[str, ...] = ()
    if flexible:
        modes, static = (("bending", "torsion"), ()) if torsion else (("bending",), ("torsion",))
    elif torsion:
        raise ValueError("torsion=True needs flexible=True")
    return _cached_coefficients(
        aircraft or _default_aircraft(), parameters or _default_parameters(), modes, strips,
        sensor_elastic_rotation, static,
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
    first wing bending mode (Eq. 1), with the first torsion mode quasi-static, or dynamic
    (two more states) with ``torsion=True``.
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
