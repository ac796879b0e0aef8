"""Eigen tables, branch tracking, modal measures, stick-noise RMS and gust responses."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from fsw_plant.model import linearize, linearize_batch
from fsw_plant.sampled_plant import discretize
from fsw_sas.eigen import MODE_LABELS, damp, eigen_table, format_table, label_modes
from fsw_sas.implementation import output_feedback_law, output_feedback_loop, state_feedback_loop
from fsw_sas.locus import track_branches, velocity_locus
from fsw_sas.modal import (
    modal_matrices,
    modal_measures,
    modal_measures_over_velocity,
    selection,
)
from fsw_sas.responses import free_response, gust_response
from fsw_sas.rms import rms_activity, stick_augmented
from fsw_sas.synthesis import synthesize


def test_damp_of_a_known_second_order_system_and_real_roots():
    wn, zeta = 3.0, 0.2
    A = scipy.linalg.block_diag([[0.0, 1.0], [-wn**2, -2 * zeta * wn]], [[-2.0]], [[4.0]])
    table = eigen_table(A, ("alpha", "q", "u0", "theta"))
    pair = np.abs(table.eigenvalues.imag) > 0
    np.testing.assert_allclose(table.natural_frequency[pair], wn)
    np.testing.assert_allclose(table.damping_ratio[pair], zeta)
    np.testing.assert_allclose(table.time_constant[pair], 1.0 / (zeta * wn))
    w, z, tau = damp(np.array([-2.0, 4.0]))
    np.testing.assert_allclose(w, [2.0, 4.0])
    np.testing.assert_allclose(z, [1.0, -1.0])
    np.testing.assert_allclose(tau, [0.5, -0.25])
    assert list(table.natural_frequency) == sorted(table.natural_frequency)


@pytest.mark.parametrize("velocity", [500.0, 1000.0, 1400.0, 2000.0])
def test_open_loop_labels_of_the_flexible_aircraft(velocity):
    plant = linearize(velocity)
    table = eigen_table(plant.A, tuple(plant.state_labels))
    labels = list(table.labels)
    assert set(labels) <= set(MODE_LABELS)
    assert labels.count("phugoid") == 2 and labels.count("bending") == 2
    assert labels.count("pitch divergence") == 1
    unstable = table.eigenvalues[labels.index("pitch divergence")]
    assert unstable.real > 0 and unstable.imag == 0
    phugoid = table.eigenvalues[np.array(labels) == "phugoid"]
    assert np.all(np.abs(phugoid) == np.abs(table.eigenvalues).min())
    text = format_table(table, "title")
    assert text.splitlines()[0] == "title" and len(text.splitlines()) == 3 + len(labels)


def test_stick_state_is_labelled_stick():
    plant = linearize(1000.0, flexible=False)
    A = scipy.linalg.block_diag(plant.A, [[-5.0]])
    A[3, 4] = 0.3
    lam, vec = np.linalg.eig(A)
    labels = label_modes(lam, vec, (*plant.state_labels, "theta_c"))
    assert labels[np.argmin(np.abs(lam + 5.0))] == "stick"


def _shuffled(roots, seed=0):
    rng = np.random.default_rng(seed)
    return np.array([rng.permutation(r) for r in roots])


def test_branches_stay_on_their_lines_when_two_real_roots_cross():
    t = np.linspace(0.0, 1.0, 101)
    roots = np.stack([-1.0 + 2.0 * t, 1.0 - 2.0 * t, -3.0 + 0.0 * t], axis=1).astype(complex)
    branches = track_branches(_shuffled(roots))
    lines = {tuple(np.round(b.real, 12)) for b in branches.T}
    assert lines == {tuple(np.round(r.real, 12)) for r in roots.T}


def test_complex_pair_splitting_into_real_roots_gives_continuous_branches():
    t = np.linspace(0.0, 1.0, 401)
    c = 1.0 - 2.0 * t
    A = np.zeros((len(t), 3, 3))
    A[:, 0, 0] = A[:, 1, 1] = -1.0
    A[:, 0, 1] = 1.0
    A[:, 1, 0] = -c
    A[:, 2, 2] = -1.0 + 3.0 * t
    branches = velocity_locus(A, t)
    steps = np.abs(np.diff(branches, axis=0))
    assert steps.max() < 3.0 * np.sqrt(t[1])
    np.testing.assert_allclose(np.sort_complex(branches[-1]),
                               np.sort_complex(np.linalg.eigvals(A[-1])), atol=1e-12)


def test_open_loop_locus_is_continuous_and_accepts_a_callable():
    v = np.linspace(500.0, 2000.0, 300)
    A = linearize_batch(v)[0]
    branches = velocity_locus(A, v)
    assert branches.shape == (300, 6)
    assert np.abs(np.diff(branches, axis=0)).max() < 2.0
    from_callable = velocity_locus(lambda x: linearize(x).A, v[:20])
    np.testing.assert_allclose(from_callable, branches[:20], rtol=1e-12)


def test_modal_measures_rebuild_the_transfer_function():
    plant = linearize(1000.0)
    states = tuple(plant.state_labels)
    B = plant.B[:, :2]
    E = selection(states, ("q", "Z_T"))
    lam, ctrb, obsv = modal_matrices(plant.A, B, E)
    np.testing.assert_allclose(np.linalg.norm(np.linalg.eig(plant.A)[1], axis=0), 1.0)
    s = 2.0 + 3.0j
    direct = E @ np.linalg.solve(s * np.eye(6) - plant.A, B)
    modal = (obsv / (s - lam)) @ ctrb
    np.testing.assert_allclose(modal, direct, rtol=1e-9, atol=1e-12)


def test_modal_measures_over_velocity_follow_the_branches():
    v = np.linspace(500.0, 2000.0, 50)
    A, B, _, _ = linearize_batch(v)
    states = linearize(1000.0).state_labels
    E = selection(tuple(states), ("q",))
    m = modal_measures(A, B[:, :, :2], E, inputs=("flaperon", "canard"), outputs=("q",))
    assert m.controllability.shape == (50, 6, 2) and m.observability.shape == (50, 6, 1)
    np.testing.assert_allclose(m.eigenvalues, velocity_locus(A, v))
    from_callable = modal_measures_over_velocity(lambda x: linearize(x).A, B[0, :, :2], E, v,
                                                 inputs=m.inputs, outputs=m.outputs)
    np.testing.assert_allclose(from_callable.eigenvalues, m.eigenvalues, rtol=1e-12)
    k = 17
    single = modal_measures(A[k], B[k, :, :2], E, inputs=m.inputs, outputs=m.outputs)
    for j, lam in enumerate(m.eigenvalues[k]):
        i = np.argmin(np.abs(single.eigenvalues - lam))
        np.testing.assert_allclose(m.controllability[k, j], single.controllability[i], rtol=1e-8)
        np.testing.assert_allclose(m.observability[k, j], single.observability[i], rtol=1e-8)


@pytest.fixture(scope="module")
def canard_loop():
    plant = linearize(1000.0)
    return state_feedback_loop(plant, synthesize(plant))


def test_rms_matches_a_seeded_monte_carlo_of_the_exactly_discretized_loop(canard_loop):
    """Independent chains of the exact discretization (Van Loan noise covariance).

    Each of the 64 chains (20 s burn-in, 80 s record) gives one time-averaged variance; the
    chains are independent, so their spread / sqrt(64) is the standard error of the mean.
    Only outputs whose correlation time is short against the record are compared (the
    phugoid, time constant ~100 s, dominates u0 and theta).
    """
    tau_n, V, dt = 0.2, 0.061, 0.005
    i = canard_loop.input_labels.index("theta_c")
    A_a, G, C_a = stick_augmented(canard_loop.A, canard_loop.B[:, i], canard_loop.C,
                                  canard_loop.D[:, i], tau_n)
    n = len(A_a)
    W = 2.0 * V / tau_n
    van_loan = scipy.linalg.expm(np.block([[-A_a, W * G @ G.T], [np.zeros((n, n)), A_a.T]]) * dt)
    phi = van_loan[n:, n:].T
    Qd = phi @ van_loan[:n, n:]
    # Qd is only positive semidefinite (the noise drives the stick alone): factor by eigh.
    w, U = np.linalg.eigh(0.5 * (Qd + Qd.T))
    L = U * np.sqrt(np.clip(w, 0.0, None))
    rng = np.random.default_rng(20240613)
    chains, burn, record = 64, round(20 / dt), round(80 / dt)
    x = np.zeros((chains, n))
    sums = np.zeros((chains, C_a.shape[0]))
    for k in range(burn + record):
        x = x @ phi.T + rng.standard_normal((chains, n)) @ L.T
        if k >= burn:
            sums += (x @ C_a.T) ** 2
    var = sums / record
    mean, err = var.mean(axis=0), var.std(axis=0, ddof=1) / np.sqrt(chains)
    rms = rms_activity(canard_loop, tau_n=tau_n, variance=V)
    for name in ("canard", "q", "n_z", "Z_T", "Z_T_dot"):
        j = canard_loop.output_labels.index(name)
        assert abs(mean[j] - rms[name] ** 2) < 4.0 * err[j], name
    assert rms["theta_c"] == pytest.approx(np.sqrt(V))


def test_rms_scales_with_the_stick_standard_deviation(canard_loop):
    a = rms_activity(canard_loop, variance=0.061)
    b = rms_activity(canard_loop, variance=4 * 0.061)
    for name in a:
        assert b[name] == pytest.approx(2.0 * a[name], rel=1e-12)


def test_gust_impulse_equals_the_limit_of_short_pulses(canard_loop):
    area = 8.73
    response = gust_response(canard_loop, amplitude=8.73, duration=1.0, t_final=1.0, dt=0.01)
    j = canard_loop.input_labels.index("gust")
    errors = []
    for width in (1e-3, 1e-4):
        _, Bd = discretize(canard_loop.A, canard_loop.B[:, [j]], width)
        x_pulse = Bd[:, 0] * (area / width)
        x_first = scipy.linalg.expm(canard_loop.A * (0.01 - width)) @ x_pulse
        later = free_response(canard_loop.A, x_first, 0.01, 99)
        scale = np.abs(response.states[1:]).max(axis=0)
        errors.append((np.abs(later - response.states[1:]).max(axis=0) / scale).max())
    assert errors[1] < 0.01 and errors[1] < 0.15 * errors[0]
    assert response.q.shape == response.alpha.shape == response.Z_T.shape == (101,)
    assert np.abs(response.q).max() > 0


def test_gust_response_on_a_rigid_loop_has_no_bending():
    plant = linearize(1000.0, flexible=False)
    loop = state_feedback_loop(plant, synthesize(plant))
    response = gust_response(loop, t_final=0.5)
    assert response.Z_T is None and response.time[-1] == pytest.approx(0.5)


def test_output_feedback_equals_state_feedback_at_design_only():
    """Same A and stick path at the design point (the gust path differs: output feedback
    also sees the gust through the n_z measurement's D_gust)."""
    rigid = linearize(1000.0, flexible=False)
    design = synthesize(rigid, velocity=1000.0)
    law = output_feedback_law(design, rigid)
    same_o, same_s = output_feedback_loop(rigid, law), state_feedback_loop(rigid, design)
    for a, b in ((same_o.A, same_s.A), (same_o.B[:, 0], same_s.B[:, 0]),
                 (same_o.C, same_s.C), (same_o.D[:, 0], same_s.D[:, 0])):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * np.abs(b).max())
    off = linearize(1400.0, flexible=False)
    diff = output_feedback_loop(off, law).A - state_feedback_loop(off, design).A
    assert np.abs(diff).max() > 1e-3 * np.abs(off.A).max()


def test_flexible_output_feedback_with_six_outputs_equals_state_feedback():
    plant = linearize(1000.0)
    design = synthesize(plant)
    law = output_feedback_law(design, plant, tuple(plant.output_labels))
    np.testing.assert_allclose(output_feedback_loop(plant, law).A,
                               state_feedback_loop(plant, design).A,
                               rtol=1e-9, atol=1e-9 * np.abs(plant.A).max())
