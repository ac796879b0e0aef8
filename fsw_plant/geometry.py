"""Strip-theory layout of the lifting surfaces relative to the centre of gravity.

Positions x are in ft, positive forward of the centre of gravity (cg); fuselage stations
(Table 1) are in inches, positive aft. The wing is cut into spanwise strips of one
semispan (the other wing is its mirror image, so strip areas count both wings). Quasi-steady,
incompressible strip theory: a wing strip has the streamwise section lift slope
2 pi cos(Lambda) and lifts at its quarter chord; the all-moving canard has 2 pi and lifts at
its aerodynamic centre. The cg station follows from the Table 1 static margin.

The full-span trailing-edge flaperon follows thin-airfoil flap theory (Glauert): a flap of
chord ratio E = c_f / c deflected by delta (trailing edge down) adds the section lift of an
angle of attack tau(E) delta and a nose-down section moment about the quarter chord; together
they are one lift acting at a centre of pressure behind the quarter chord (``flap_theory``).
Strip forces are normal to the surface (no chordwise force, see model.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fsw_plant.aircraft import Aircraft
from fsw_plant.parameters import ModelParameters

INCHES_PER_FOOT = 12.0
#: Default number of spanwise strips on one wing.
DEFAULT_STRIPS = 40


@dataclass(frozen=True)
class Layout:
    """Lifting elements (wing strips then the canard) and reference points.

    Arrays have one entry per element; the last element is the canard.
    """

    x_lift: np.ndarray        # ft fwd of cg, where the element's lift acts
    x_flaperon: np.ndarray    # ft fwd of cg, where flaperon lift acts (wing strips)
    flap_lift_slope: float    # 1/rad, streamwise section lift per radian of flaperon
    x_axis: np.ndarray        # ft fwd of cg, elastic/mass axis at the strip's station
    eta: np.ndarray           # y / semispan of the strip centre (0 for the canard)
    area: np.ndarray          # ft^2 (both wings for a strip)
    lift_slope: np.ndarray    # 1/rad, streamwise section lift slope
    is_wing: np.ndarray       # bool
    cg_station: float         # in
    x_pilot: float            # ft fwd of cg
    sweep: float              # rad, positive aft
    semispan: float           # ft
    axis_length: float        # ft, semispan / cos(sweep), along the elastic axis

    @property
    def canard(self) -> int:
        return len(self.x_lift) - 1


@dataclass(frozen=True)
class FlapSection:
    """Thin-airfoil (Glauert) section properties of a trailing-edge flap, per radian.

    ``effectiveness`` tau = d(alpha_equivalent)/d(delta); ``lift_slope`` = 2 pi tau and
    ``moment_slope`` (about the quarter chord, nose-up positive, so negative) are those of a
    two-dimensional thin airfoil; ``center_of_pressure`` = 1/4 - moment_slope / lift_slope is
    where their resultant acts, fraction of chord from the leading edge.
    """

    chord_ratio: float
    effectiveness: float
    lift_slope: float
    moment_slope: float
    center_of_pressure: float


def flap_theory(chord_ratio: float) -> FlapSection:
    """Glauert's thin-airfoil flap: with cos(theta_h) = 2 E - 1 (hinge at 1 - E of chord),
    c_l,delta = 2 (pi - theta_h + sin theta_h) and
    c_m,c/4,delta = -sin(theta_h) (1 - cos(theta_h)) / 2."""
    if not 0.0 < chord_ratio < 1.0:
        raise ValueError(f"flap-chord ratio must lie in (0, 1), got {chord_ratio!r}")
    theta = math.acos(2.0 * chord_ratio - 1.0)
    lift = 2.0 * (math.pi - theta + math.sin(theta))
    moment = -0.5 * math.sin(theta) * (1.0 - math.cos(theta))
    return FlapSection(chord_ratio=chord_ratio, effectiveness=lift / (2.0 * math.pi),
                       lift_slope=lift, moment_slope=moment,
                       center_of_pressure=0.25 - moment / lift)


def _wing_strips(ac: Aircraft, params: ModelParameters, n: int):
    """Wing strips at stations measured from the root midchord (x fwd, ft)."""
    dy = ac.wing_semispan / n
    y = (np.arange(n) + 0.5) * dy
    c = ac.wing_chord
    # Leading edge at each strip, ft forward of the root midchord: sweep moves it aft.
    x_le = 0.5 * c - y * math.tan(ac.wing_sweep_rad)
    x_lift = x_le - 0.25 * c
    x_flap = x_le - flap_theory(params.flaperon_chord_ratio).center_of_pressure * c
    x_axis = x_le - params.wing_elastic_axis * c
    area = 2.0 * c * dy
    return y, x_lift, x_flap, x_axis, np.full(n, area)


def wing_section_lift_slope(ac: Aircraft) -> float:
    """Streamwise section lift slope of the swept wing, 1/rad: 2 pi cos(Lambda)."""
    return 2.0 * math.pi * math.cos(ac.wing_sweep_rad)


CANARD_LIFT_SLOPE = 2.0 * math.pi


def build_layout(ac: Aircraft, params: ModelParameters, strips: int = DEFAULT_STRIPS) -> Layout:
    """Place wing strips and the canard relative to the cg implied by the static margin."""
    y, xw_lift, xw_flap, xw_axis, aw = _wing_strips(ac, params, strips)
    a_wing = wing_section_lift_slope(ac)
    # Positions relative to the root midchord (ft fwd); the canard from the stations.
    x_canard = (ac.wing_root_midchord_station - params.canard_ac_station) / INCHES_PER_FOOT
    x_lift = np.append(xw_lift, x_canard)
    slope = np.append(np.full(strips, a_wing), CANARD_LIFT_SLOPE)
    area = np.append(aw, ac.canard_area)
    weight = slope * area
    x_np = float(weight @ x_lift / weight.sum())
    # Static margin (x_np - x_cg)/mac with x aft-positive, so x_cg (fwd) = x_np + sm * mac.
    x_cg = x_np + ac.static_margin * ac.mean_aerodynamic_chord
    cg_station = ac.wing_root_midchord_station - x_cg * INCHES_PER_FOOT
    shift = -x_cg
    return Layout(
        x_lift=x_lift + shift,
        x_flaperon=np.append(xw_flap, np.nan) + shift,
        # The flap's section effectiveness on the swept strip's own lift slope.
        flap_lift_slope=flap_theory(params.flaperon_chord_ratio).effectiveness * a_wing,
        x_axis=np.append(xw_axis, np.nan) + shift,
        eta=np.append(y / ac.wing_semispan, 0.0),
        area=area,
        lift_slope=slope,
        is_wing=np.append(np.ones(strips, bool), False),
        cg_station=cg_station,
        x_pilot=(cg_station - params.pilot_station) / INCHES_PER_FOOT,
        sweep=ac.wing_sweep_rad,
        semispan=ac.wing_semispan,
        axis_length=ac.wing_semispan / math.cos(ac.wing_sweep_rad),
    )


def static_margin(layout: Layout, mac: float) -> float:
    """Static margin (x_np - x_cg)/mac, positive when the neutral point is aft of the cg."""
    weight = layout.lift_slope * layout.area
    x_np = float(weight @ layout.x_lift / weight.sum())
    return -x_np / mac
