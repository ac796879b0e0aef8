"""Physics checks of the strip-theory, mean-axis aircraft model (each could fail)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from fsw_plant import linearize, linearize_batch, load_aircraft, load_parameters
from fsw_plant.geometry import build_layout, static_margin
from fsw_plant.model import G, coefficients
from fsw_plant.modes import assemble_modes

VELOCITIES = np.linspace(500.0, 2000.0, 61)


def bending_pair(A: np.ndarray) -> complex:
    """The upper-half-plane eigenvalue with the largest imaginary part (the bending root)."""
    eig = np.linalg.eigvals(A)
    return eig[np.argmax(eig.imag)]


def test_static_margin_recomputed_from_the_linear_model():
    ac = load_aircraft()
    rigid = linearize(1000.0, flexible=False)
    A = rigid.A
    lift_alpha = -A[1, 1] * ac.mass * 1000.0  # lb/rad
    moment_alpha = A[3, 1] * ac.pitch_inertia  # ft lb/rad
    x_np = moment_alpha / lift_alpha  # ft forward of the cg
    assert -x_np / ac.mean_aerodynamic_chord == pytest.approx(ac.static_margin, abs=1e-9)
    layout = coefficients(flexible=False).layout
    assert static_margin(layout, ac.mean_aerodynamic_chord) == pytest.approx(-0.34, abs=1e-12)


def test_cg_lies_between_canard_and_wing_stations():
    ac = load_aircraft()
    layout = coefficients(flexible=False).layout
    assert ac.canard_hinge_station < layout.cg_station < ac.wing_root_midchord_station + 60


def test_one_real_root_unstable_at_every_velocity():
    for flexible in (False, True):
        A = linearize_batch(VELOCITIES, flexible=flexible)[0]
        for V, eig in zip(VELOCITIES, np.linalg.eigvals(A), strict=True):
            unstable = eig[eig.real > 0]
            assert len(unstable) == 1, (flexible, V, eig)
            assert abs(unstable[0].imag) < 1e-9, (flexible, V, eig)


def test_bending_root_loses_frequency_with_speed():
    A = linearize_batch(VELOCITIES, flexible=True)[0]
    omega = np.array([abs(bending_pair(a)) for a in A])
    assert np.all(np.diff(omega) < 0.0)
    assert omega[0] < load_aircraft().bending_frequency


def _bending_frequency_change(sweep_deg: float) -> float:
    ac = dataclasses.replace(load_aircraft(), wing_sweep_rad=math.radians(sweep_deg))
    A = linearize_batch([500.0, 2000.0], flexible=True, aircraft=ac)[0]
    return abs(bending_pair(A[1])) / abs(bending_pair(A[0]))


def test_wash_in_sign_forward_sweep_softens_aft_sweep_does_not():
    assert _bending_frequency_change(-30.0) < 0.8
    assert _bending_frequency_change(0.0) > 0.97
    assert _bending_frequency_change(30.0) > 0.97


@pytest.mark.parametrize("exponent", [1.5, 2.0, 2.5, 3.0])
def test_wash_in_lift_per_unit_tip_deflection_does_not_depend_on_mode_shape(exponent):
    ac = load_aircraft()
    params = load_parameters().replace(bending_shape_exponent=exponent)
    coef = coefficients(flexible=True, parameters=params, strips=200)
    layout = coef.layout
    weight = layout.area * layout.lift_slope
    # Lift per unit Z_T from the bending slope alone (the mean-axis pitch part removed).
    wash_in = coef.force_x0[0, 4] - coef.modes.pitch[0] * weight.sum()
    s = ac.wing_sweep_rad
    expected = ac.wing_area * 2 * math.pi * math.cos(s) * math.sin(s) * math.cos(s)
    assert wash_in == pytest.approx(expected, rel=2e-3)


def test_mean_axis_conditions_hold_for_the_assembled_mode():
    """Integrate z dm and x z dm over explicit mass points of the whole aircraft."""
    ac = load_aircraft()
    params = load_parameters()
    layout = build_layout(ac, params, 60)
    modal = assemble_modes(ac, params, layout, ("bending",))
    wing = layout.is_wing
    m_strip = np.full(wing.sum(), params.wing_mass / wing.sum())
    x_strip = layout.x_axis[wing]
    z_strip = (ac.wing_semispan * layout.eta[wing] ** params.bending_shape_exponent
               + modal.heave[0] - modal.pitch[0] * x_strip)
    # The rest of the aircraft: two point masses with the remaining mass, cg and inertia.
    m_rest = ac.mass - m_strip.sum()
    x_rest = -(m_strip @ x_strip) / m_rest
    i_rest = ac.pitch_inertia - m_strip @ x_strip**2 - m_rest * x_rest**2
    d = math.sqrt(i_rest / m_rest)
    x_pts = np.array([x_rest - d, x_rest + d])
    z_pts = modal.heave[0] - modal.pitch[0] * x_pts
    net_force = m_strip @ z_strip + 0.5 * m_rest * z_pts.sum()
    net_moment = m_strip @ (x_strip * z_strip) + 0.5 * m_rest * (x_pts @ z_pts)
    assert abs(net_force) < 1e-10 * params.wing_mass * ac.wing_semispan
    assert abs(net_moment) < 1e-10 * params.wing_mass * ac.wing_semispan * 10.0
    # And the generalized mass equals the integral of z^2 dm over the same points.
    m_gen = m_strip @ z_strip**2 + 0.5 * m_rest * (z_pts @ z_pts)
    assert modal.mass[0, 0] == pytest.approx(m_gen, rel=1e-10)


def test_rigid_model_is_flexible_model_without_elastic_states():
    rigid = linearize(1400.0, flexible=False)
    flex = linearize(1400.0, flexible=True)
    np.testing.assert_allclose(rigid.A, flex.A[:4, :4], rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(rigid.B, flex.B[:4], rtol=1e-13, atol=1e-15)
    rows = [0, 2, 3]  # u0, theta, q; n_z differs by the elastic acceleration at the pilot
    np.testing.assert_allclose(rigid.C[rows], flex.C[rows, :4], rtol=1e-13, atol=1e-15)
    coef = coefficients(flexible=True)
    z_pilot = coef.modes.fuselage_z(coef.layout.x_pilot)[0]
    elastic = -z_pilot * flex.A[5, :4] / G
    np.testing.assert_allclose(rigid.C[1] + elastic, flex.C[1, :4], rtol=1e-12)
    assert list(rigid.state_labels) == list(flex.state_labels)[:4]


def test_flexible_model_feeds_surfaces_through_to_normal_acceleration():
    flex = linearize(1000.0)
    nz = list(flex.output_labels).index("n_z")
    assert abs(flex.D[nz, 1]) > 0.1  # canard, g/rad
    assert abs(flex.D[nz, 0]) > 0.1  # flaperon


def test_steady_pull_up_normal_acceleration():
    """n_z row: a steady pitch rate q at constant alpha gives U q / g at the cg."""
    rigid = linearize(1000.0, flexible=False)
    coef = coefficients(flexible=False)
    nz = list(rigid.output_labels).index("n_z")
    # The C row of n_z on q holds U/g plus the (lift due to q) and pilot-station terms.
    A = rigid.A
    expected = (1000.0 * (1.0 - A[1, 3]) + coef.layout.x_pilot * A[3, 3]) / G
    assert rigid.C[nz, 3] == pytest.approx(expected, rel=1e-12)


def test_torsion_mode_option_adds_a_mode_near_its_frequency():
    flex = linearize(300.0, torsion=True)
    assert list(flex.state_labels)[-2:] == ["tau_T", "tau_T_dot"]
    eig = np.linalg.eigvals(flex.A)
    top = eig[np.argmax(np.abs(eig))]
    assert abs(top) == pytest.approx(load_aircraft().torsion_frequency, rel=0.15)


def test_velocity_must_be_positive():
    with pytest.raises(ValueError, match="velocity"):
        linearize(-10.0)
    with pytest.raises(ValueError, match="velocity"):
        linearize_batch([500.0, float("nan")])
