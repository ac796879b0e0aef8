"""Free-free elastic modes of the wing in mean axes.

Each mode starts from a cantilever wing deformation (bending: phi(eta) = eta**p, coordinate
Z_T = cantilever tip displacement over the semispan, positive tip-down; torsion:
tau(eta) = sin(pi eta / 2), coordinate = tip twist in rad, nose-up) and adds the rigid heave
h0 and pitch theta0 that make the deformation satisfy the mean-axis conditions of the whole
aircraft: no net translation (integral of z dm = 0) and no net rotation
(integral of x z dm = 0). Displacements z are in ft, positive down; x is ft forward of the cg.

The streamwise angle of attack of a swept strip changes by sin(Lambda) dz/ds under bending
(Lambda positive aft, s along the elastic axis): wash-in for forward sweep. Torsion changes
it by cos(Lambda) times the twist.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fsw_plant.aircraft import Aircraft
from fsw_plant.geometry import Layout
from fsw_plant.parameters import ModelParameters

#: Mode name -> (coordinate state name, rate state name).
MODE_STATES = {"bending": ("Z_T", "Z_T_dot"), "torsion": ("tau_T", "tau_T_dot")}


@dataclass(frozen=True)
class ModalModel:
    """Elastic modes sampled at the lifting elements of a Layout.

    Per-mode arrays have shape (n_modes, n_elements); per-mode scalars shape (n_modes,).
    """

    names: tuple[str, ...]
    z_lift: np.ndarray       # ft per unit coordinate at each element's lift point (down)
    z_flaperon: np.ndarray   # ft per unit coordinate where flaperon lift acts (0 off the wing)
    alpha: np.ndarray        # rad of streamwise angle of attack per unit coordinate
    heave: np.ndarray        # h0, ft down per unit coordinate (mean-axis rigid part)
    pitch: np.ndarray        # theta0, rad nose-up per unit coordinate (mean-axis rigid part)
    mass: np.ndarray         # generalized mass matrix, slug*ft^2 (n_modes, n_modes)
    stiffness: np.ndarray    # generalized stiffness matrix
    damping: np.ndarray      # generalized damping matrix

    def fuselage_z(self, x: float) -> np.ndarray:
        """Displacement (ft, down) of the rigid fuselage at x ft fwd of cg, per coordinate."""
        return self.heave - self.pitch * x


def _bending(layout: Layout, params: ModelParameters):
    """Cantilever bending: z(eta, xi) = b [phi - xi sinL phi'/L_s]; AoA = sinL b phi'/L_s."""
    p = params.bending_shape_exponent
    eta = layout.eta
    phi = eta**p
    dphi = p * eta ** (p - 1.0)
    b, sweep, ls = layout.semispan, layout.sweep, layout.axis_length
    slope = b * dphi / ls  # dz/ds per unit Z_T

    def z_at(x_point):
        xi = x_point - layout.x_axis  # ft forward of the elastic axis, streamwise
        return b * phi - xi * math.sin(sweep) * slope

    alpha = math.sin(sweep) * slope
    z_mass = b * phi  # mass on the elastic axis
    return z_at, alpha, z_mass, None


def _torsion(layout: Layout, params: ModelParameters):
    """Cantilever torsion about the elastic axis: z = -xi cosL tau, AoA = cosL tau."""
    tau = np.sin(0.5 * math.pi * layout.eta)
    sweep = layout.sweep

    def z_at(x_point):
        xi = x_point - layout.x_axis
        return -xi * math.cos(sweep) * tau

    alpha = math.cos(sweep) * tau
    return z_at, alpha, np.zeros_like(tau), tau


def assemble_modes(
    ac: Aircraft, params: ModelParameters, layout: Layout, names: tuple[str, ...] = ("bending",)
) -> ModalModel:
    """Build the free-free modes ``names`` (subset of 'bending', 'torsion') in mean axes."""
    unknown = [n for n in names if n not in MODE_STATES]
    if unknown:
        raise ValueError(f"unknown elastic mode {unknown[0]!r}; known: {sorted(MODE_STATES)}")
    wing = layout.is_wing
    n_strips = int(wing.sum())
    strip_mass = params.wing_mass / n_strips  # both wings
    # Pitch inertia per strip about the elastic axis (both wings), for torsion.
    strip_inertia = params.wing_torsional_inertia * 2.0 * layout.axis_length / n_strips
    x_mass = np.where(wing, layout.x_axis, 0.0)
    x_flap = np.where(wing, np.nan_to_num(layout.x_flaperon), 0.0)
    frequency = {"bending": ac.bending_frequency, "torsion": ac.torsion_frequency}
    builders = {"bending": _bending, "torsion": _torsion}

    z_lift, z_flap, alpha, heave, pitch, local_z, local_rot = [], [], [], [], [], [], []
    for name in names:
        z_at, a, z_mass, rotation = builders[name](layout, params)
        z_mass = np.where(wing, z_mass, 0.0)
        rotation = np.where(wing, rotation, 0.0) if rotation is not None else np.zeros(len(wing))
        # Mean axes: m h0 = -int z dm; I theta0 = int x z dm (rotation about the swept
        # elastic axis moves the chordwise mass spread by -cos(L) J tau per unit length).
        h0 = -strip_mass * z_mass.sum() / ac.mass
        th0 = (strip_mass * (x_mass * z_mass).sum()
               - math.cos(layout.sweep) * strip_inertia * rotation.sum()) / ac.pitch_inertia
        z_lift.append(np.where(wing, z_at(layout.x_lift), 0.0) + h0 - th0 * layout.x_lift)
        z_flap.append(np.where(wing, z_at(x_flap) + h0 - th0 * x_flap, 0.0))
        alpha.append(np.where(wing, a, 0.0) + th0)
        heave.append(h0)
        pitch.append(th0)
        local_z.append(z_mass)
        local_rot.append(rotation)

    heave_a, pitch_a = np.array(heave), np.array(pitch)
    lz, lr = np.array(local_z), np.array(local_rot)
    mass = (strip_mass * lz @ lz.T + strip_inertia * lr @ lr.T
            - ac.mass * np.outer(heave_a, heave_a) - ac.pitch_inertia * np.outer(pitch_a, pitch_a))
    omega = np.array([frequency[name] for name in names])
    stiffness = np.diag(omega**2 * np.diag(mass))
    damping = np.diag(2.0 * params.structural_damping_ratio * omega * np.diag(mass))
    return ModalModel(
        names=tuple(names),
        z_lift=np.array(z_lift),
        z_flaperon=np.array(z_flap),
        alpha=np.array(alpha),
        heave=heave_a,
        pitch=pitch_a,
        mass=mass,
        stiffness=stiffness,
        damping=damping,
    )
