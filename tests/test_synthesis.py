"""The stochastic regulator and its implementations (real Riccati solutions)."""

from __future__ import annotations

import control
import numpy as np
import pytest

from fsw_plant import linearize
from fsw_plant.sampled_plant import SampledPlant, discretize
from fsw_sas.implementation import (
    ImplementationError,
    output_feedback_law,
    output_feedback_loop,
    state_feedback_loop,
)
from fsw_sas.synthesis import SynthesisError, riccati_residual, synthesize


@pytest.fixture(scope="module")
def rigid():
    return linearize(1000.0, flexible=False)


def test_riccati_residual_near_machine_precision(rigid):
    design = synthesize(rigid)
    assert riccati_residual(design, rigid) < 1e-12
    flex = linearize(1000.0)
    both = synthesize(flex, gamma=1.0, beta=1.0)
    # 1e-11: the drag-free model's open-loop phugoid is neutral (|Re| < 1e-3 1/s), which
    # conditions the two-surface Riccati equation worse than the old drag model did (relative
    # residual 1.1e-12 now, 5.5e-14 with drag); still ~1e4 machine epsilons.
    assert riccati_residual(both, flex) < 1e-11


def test_state_gains_do_not_depend_on_tau_n(rigid):
    a = synthesize(rigid, tau_n=0.1)
    b = synthesize(rigid, tau_n=0.5)
    np.testing.assert_allclose(a.G_x, b.G_x, rtol=1e-9)
    assert abs(a.G_thetac[0] - b.G_thetac[0]) > 1e-3


def test_zero_weight_removes_the_surface(rigid):
    design = synthesize(rigid, gamma=0.0, beta=1.0)
    assert design.surfaces == ("canard",)
    assert design.G_x.shape == (1, 4)
    flap = synthesize(rigid, gamma=1.0, beta=0.0)
    assert flap.surfaces == ("flaperon",)


def test_closed_loop_is_stable_and_sign_is_paper_convention(rigid):
    design = synthesize(rigid)
    loop = state_feedback_loop(rigid, design)
    assert np.max(np.linalg.eigvals(loop.A).real) < 0
    # u = +G x: the closed loop is A + B G.
    np.testing.assert_allclose(loop.A, rigid.A + rigid.B[:, [1]] @ design.G_x, rtol=1e-14)
    # A nose-up pitch rate error asks for nose-down canard (negative q gain).
    assert design.gain("canard", "q") < 0


def test_output_feedback_equals_state_feedback_at_design_and_differs_off_design(rigid):
    design = synthesize(rigid)
    law = output_feedback_law(design, rigid)
    sf = state_feedback_loop(rigid, design)
    of = output_feedback_loop(rigid, law)
    scale = np.abs(sf.A).max()
    assert np.abs(sf.A - of.A).max() < 1e-9 * scale
    np.testing.assert_allclose(sf.B[:, 0], of.B[:, 0], rtol=1e-9, atol=1e-12)
    off = linearize(1400.0, flexible=False)
    sf_off = np.sort_complex(np.linalg.eigvals(state_feedback_loop(off, design).A))
    of_off = np.sort_complex(np.linalg.eigvals(output_feedback_loop(off, law).A))
    assert np.max(np.abs(sf_off - of_off)) > 0.1


def test_output_feedback_needs_square_c():
    flex = linearize(1000.0)
    design = synthesize(flex)
    with pytest.raises(ImplementationError, match="not square"):
        output_feedback_law(design, flex, outputs=("u0", "n_z", "theta", "q"))
    law = output_feedback_law(design, flex, outputs=tuple(flex.output_labels))
    sf = state_feedback_loop(flex, design)
    of = output_feedback_loop(flex, law)
    assert np.abs(sf.A - of.A).max() < 1e-9 * np.abs(sf.A).max()


def test_singular_c_is_a_clear_error(rigid):
    design = synthesize(rigid)
    C = rigid.C.copy()
    C[1] = C[0]  # n_z row equal to the u0 row
    singular = control.ss(rigid.A, rigid.B, C, rigid.D, states=rigid.state_labels,
                          inputs=rigid.input_labels, outputs=rigid.output_labels)
    with pytest.raises(ImplementationError, match="singular"):
        output_feedback_law(design, singular)


def test_bad_weights_are_rejected(rigid):
    with pytest.raises(SynthesisError, match="rho"):
        synthesize(rigid, rho=0.0)
    with pytest.raises(SynthesisError, match="at least one"):
        synthesize(rigid, gamma=0.0, beta=0.0)
    with pytest.raises(SynthesisError, match="tau_n"):
        synthesize(rigid, tau_n=-1.0)


def test_zoh_discretization_is_exact_for_constant_input(rigid):
    """One sampled-plant step of 10 ms equals two of 5 ms under the same held inputs."""
    x0 = np.array([0.01, 0.02, 0.0, 0.1])
    surfaces, gust = np.array([0.0, 0.01]), 0.3
    whole = SampledPlant(1000.0, 0.01, flexible=False, x0=x0)
    halves = SampledPlant(1000.0, 0.005, flexible=False, x0=x0)
    assert whole.step(surfaces, gust).departed == ""
    for _ in range(2):
        assert halves.step(surfaces, gust).departed == ""
    np.testing.assert_allclose(whole.x, halves.x, rtol=1e-11, atol=1e-14)
    assert (whole.k, halves.k) == (1, 2)
    np.testing.assert_array_equal(whole.v_held, [0.0, 0.01, 0.3])
    with pytest.raises(ValueError, match="dt"):
        discretize(rigid.A, rigid.B, 0.0)
