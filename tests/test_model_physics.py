"""Physics checks of the strip-theory, mean-axis aircraft model (each could fail)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from fsw_plant import linearize, linearize_batch, load_aircraft, load_parameters
from fsw_plant.geometry import build_layout, flap_theory, static_margin
from fsw_plant.model import RHO_SEA_LEVEL, G, coefficients, trim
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
    # The alpha column also holds the trim lift's dynamic-pressure term 2 m g sin(alpha0).
    alpha0 = trim(coefficients(flexible=False), 1000.0).alpha[0]
    lift_alpha = -A[1, 1] * ac.mass * 1000.0 - 2.0 * ac.mass * G * math.sin(alpha0)  # lb/rad
    moment_alpha = A[3, 1] * ac.pitch_inertia  # ft lb/rad
    x_np = moment_alpha / lift_alpha  # ft forward of the cg
    assert -x_np / ac.mean_aerodynamic_chord == pytest.approx(ac.static_margin, abs=1e-9)
    layout = coefficients(flexible=False).layout
    assert static_margin(layout, ac.mean_aerodynamic_chord) == pytest.approx(-0.34, abs=1e-12)


def test_cg_lies_between_canard_and_wing_stations():
    ac = load_aircraft()
    layout = coefficients(flexible=False).layout
    assert ac.canard_hinge_station < layout.cg_station < ac.wing_root_midchord_station + 60


def test_one_real_root_unstable_at_every_velocity_and_a_neutral_phugoid():
    """Fig. 1 (phugoid not shown): one real unstable root. Without drag the phugoid has no
    speed damping: |Re| below 0.01 1/s (it is -0.0075 only once the SAS closes the loop)."""
    for flexible in (False, True):
        A = linearize_batch(VELOCITIES, flexible=flexible)[0]
        for V, eig in zip(VELOCITIES, np.linalg.eigvals(A), strict=True):
            fast = eig[np.abs(eig) > 0.5]
            unstable = fast[fast.real > 0]
            assert len(unstable) == 1, (flexible, V, eig)
            assert abs(unstable[0].imag) < 1e-9, (flexible, V, eig)
            phugoid = eig[np.abs(eig) <= 0.5]
            assert len(phugoid) == 2 and np.all(np.abs(phugoid.real) < 0.01), (V, phugoid)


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


def test_flexible_model_with_a_stiff_wing_is_the_rigid_model():
    """Bending and torsion 10^4 times stiffer: the rigid-body rows become the rigid model's."""
    stiff = dataclasses.replace(load_aircraft(), bending_frequency=7e5, torsion_frequency=2e6)
    rigid = linearize(1400.0, flexible=False)
    flex = linearize(1400.0, flexible=True, aircraft=stiff)
    np.testing.assert_allclose(flex.A[:4, :4], rigid.A, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(flex.B[:4], rigid.B, rtol=1e-6, atol=1e-9)
    rows = [0, 2, 3]  # u0, theta, q; n_z differs by the elastic acceleration at the pilot
    np.testing.assert_allclose(flex.C[rows, :4], rigid.C[rows], rtol=1e-9, atol=1e-6)
    assert list(rigid.state_labels) == list(flex.state_labels)[:4]


def test_rigid_model_n_z_elastic_pickup():
    rigid = linearize(1400.0, flexible=False)
    flex = linearize(1400.0, flexible=True)
    coef = coefficients(flexible=True)
    z_pilot = coef.modes.fuselage_z(coef.layout.x_pilot)[0]
    # n_z = [V (q - alpha_dot) + x_p q_dot - z_pilot Z_T_ddot] / g on the flexible model.
    expected = (-1400.0 * flex.A[1] + coef.layout.x_pilot * flex.A[3] - z_pilot * flex.A[5]) / G
    expected[3] += 1400.0 / G
    np.testing.assert_allclose(flex.C[1], expected, rtol=1e-12, atol=1e-12)
    assert rigid.C.shape == (4, 4)


def test_no_drag_body_axis_u_equation():
    """du0/dt = -sin(alpha0) q - (g/V) cos(alpha0) theta: no speed damping, no surface."""
    for flexible in (False, True):
        V = 1000.0
        model = linearize(V, flexible=flexible)
        alpha0 = trim(coefficients(flexible=flexible), V).alpha[0]
        expected = np.zeros(model.A.shape[0])
        expected[2] = -G / V * math.cos(alpha0)
        expected[3] = -math.sin(alpha0)
        np.testing.assert_array_equal(model.A[0], expected)
        np.testing.assert_array_equal(model.B[0], 0.0)


def test_trim_balances_weight_and_moment():
    ac = load_aircraft()
    V = np.array([500.0, 1000.0, 2000.0])
    rigid = trim(coefficients(flexible=False), V)
    # Linear aerodynamics without incidence: the rigid trim angles scale with 1/qbar.
    np.testing.assert_allclose(rigid.alpha * V**2, rigid.alpha[0] * 500.0**2, rtol=1e-12)
    np.testing.assert_allclose(rigid.canard * V**2, rigid.canard[0] * 500.0**2, rtol=1e-12)
    assert 0.5 < math.degrees(rigid.alpha[1]) < 1.2  # about 0.84 deg at 1000 ft/s
    coef = coefficients(flexible=False)
    qbar = 0.5 * RHO_SEA_LEVEL * 1000.0**2
    loads = qbar * (coef.force_x0[:, 1] * rigid.alpha[1] + coef.force_u0[:, 1] * rigid.canard[1])
    assert loads[0] == pytest.approx(ac.mass * G, rel=1e-12)
    assert abs(loads[1]) < 1e-9 * ac.mass * G
    flex = trim(coefficients(flexible=True), V)
    # The 1 g wing load bends the tip up (Z_T < 0) and the wash-in lowers the trim alpha.
    assert np.all(flex.elastic[:, 0] < 0.0)
    assert np.all(flex.alpha < rigid.alpha)


def test_trim_load_enters_the_bending_equation():
    """dQ = 2 Q0 dV/V with Q0 = K eta0 the trim load's generalized force."""
    coef = coefficients(flexible=True)
    V = 1000.0
    tr = trim(coef, V)
    model = linearize(V)
    q0 = tr.generalized_load[0, 0]
    assert q0 == pytest.approx(coef.modes.stiffness[0, 0] * tr.elastic[0, 0], rel=1e-12)
    assert model.A[5, 0] == pytest.approx(2.0 * q0 / coef.modes.mass[0, 0], rel=1e-9)
    assert model.A[5, 0] < 0.0  # faster flight loads the wing more: tip up


@pytest.mark.parametrize(("ratio", "tau", "moment"), [(0.1, 0.3958, -0.540),
                                                       (0.25, 0.6090, -0.6495),
                                                       (0.3, 0.6607, -0.6416)])
def test_glauert_flap_section(ratio, tau, moment):
    flap = flap_theory(ratio)
    assert flap.effectiveness == pytest.approx(tau, abs=5e-4)
    assert flap.moment_slope == pytest.approx(moment, abs=5e-4)
    assert flap.center_of_pressure == pytest.approx(0.25 - moment / (2 * math.pi * tau),
                                                    abs=1e-3)


def test_rigid_wing_flaperon_is_the_thin_airfoil_flap():
    ac = load_aircraft()
    params = load_parameters()
    V = 1000.0
    rigid = linearize(V, flexible=False)
    qbar = 0.5 * RHO_SEA_LEVEL * V**2
    cl_delta = flap_theory(params.flaperon_chord_ratio).effectiveness * 2 * math.pi * math.cos(
        ac.wing_sweep_rad)
    layout = coefficients(flexible=False).layout
    strips_area = layout.area[layout.is_wing].sum()  # 2 b c = 180.2 ft^2 (Table 1: 180)
    assert -rigid.B[1, 0] * ac.mass * V == pytest.approx(qbar * strips_area * cl_delta,
                                                         rel=1e-12)


def _flaperon_lift(V: float, flexible: bool) -> float:
    model = linearize(V, flexible=flexible)
    return -model.B[1, 0] * load_aircraft().mass * V


def test_torsion_cuts_the_flaperon_lift_towards_reversal():
    """Quasi-static torsion: the flap moment twists the wing nose-down; the flaperon's lift
    effectiveness (flexible / rigid wing) falls with dynamic pressure and reverses."""
    speeds = np.array([300.0, 600.0, 900.0, 1200.0, 1500.0, 2000.0])
    ratio = np.array([_flaperon_lift(v, True) / _flaperon_lift(v, False) for v in speeds])
    assert ratio[0] > 0.9
    assert np.all(np.diff(ratio) < 0.0)
    assert ratio[-1] < 0.0  # reversed at 2000 ft/s
    # The angle-of-attack lift is untouched: the elastic axis is at the aerodynamic centre.
    flex, rigid = linearize(1000.0), linearize(1000.0, flexible=False)
    assert flex.A[1, 1] == pytest.approx(rigid.A[1, 1], rel=2e-3)


def test_quasi_static_torsion_is_the_slow_limit_of_the_dynamic_mode():
    """The 6-state model's open-loop roots (bending, short period) within 2 % of the 8-state
    model with a dynamic torsion mode at 212.9 rad/s."""
    six = np.linalg.eigvals(linearize(1000.0).A)
    eight = np.linalg.eigvals(linearize(1000.0, torsion=True).A)
    for root in six[np.abs(six) > 0.5]:
        nearest = eight[np.argmin(np.abs(eight - root))]
        assert abs(nearest - root) < 0.02 * abs(root), (root, nearest)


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
