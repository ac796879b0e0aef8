"""The committed parameter file is what the fitting routine produces, within bounds.

The refit is compared with the committed file within a tolerance derived from the optimizer's
own: each stage's least_squares ends on ftol (``fit.TOLERANCE``), i.e. when a step lowers its
cost C = 0.5 |f|^2 by less than ftol C. Taken at its word, a stage's parameters z (scaled to
[0, 1] between their bounds, as the fit scales them) lie where C exceeds its minimum by at
most ftol C: near the minimum C - C_min = 0.5 dz^T J^T J dz, so each z_i lies within
w_i = sqrt(2 ftol C [(J^T J)^-1]_ii) of the minimizer. Two fits (the committed one and this
one, on whatever numpy/scipy/slycot) can differ by 2 w, plus what an earlier stage's
difference moves the minimizer by (Gauss-Newton: dz*/dz_prev = -(J^T J)^-1 J^T df/dz_prev).
A residual's tolerance is its first-order change over those parameter tolerances.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from fsw_bringup_scripts.fit import STAGES, TOLERANCE, fit
from fsw_plant.parameters import SPECS, default_parameter_path, load_parameters

FITTED = [name for stage in STAGES for name in stage.parameters]
LOWER = np.array([SPECS[n].lower for n in FITTED])
SPAN = np.array([SPECS[n].upper - SPECS[n].lower for n in FITTED])
#: Central-difference step of the Jacobian in scaled parameters (the residuals' rounding,
#: ~1e-15, then errs J by ~1e-9 of itself).
STEP = 1e-6


@pytest.fixture(scope="module")
def result():
    return fit()


def _scaled(params) -> np.ndarray:
    return (np.array([getattr(params, n) for n in FITTED]) - LOWER) / SPAN


def _residuals(params, z: np.ndarray) -> list[np.ndarray]:
    """Every stage's residuals (one array per stage) at scaled fitted parameters z."""
    moved = params.replace(**{n: float(v) for n, v in zip(FITTED, LOWER + z * SPAN,
                                                          strict=True)})
    return [np.array(list(stage.residuals(moved).values())) for stage in STAGES]


@pytest.fixture(scope="module")
def tolerances(result) -> tuple[np.ndarray, np.ndarray]:
    """(scaled parameter tolerances in FITTED order, residual tolerances in stage order)."""
    z = _scaled(result.params)
    columns = []
    for j in range(len(FITTED)):
        dz = np.zeros(len(FITTED))
        dz[j] = STEP
        up, down = _residuals(result.params, z + dz), _residuals(result.params, z - dz)
        columns.append([(a - b) / (2 * STEP) for a, b in zip(up, down, strict=True)])
    jacobians = [np.column_stack([c[s] for c in columns]) for s in range(len(STAGES))]
    tol = np.zeros(len(FITTED))
    done = 0
    for stage, info, jac in zip(STAGES, result.stages, jacobians, strict=True):
        own = slice(done, done + len(stage.parameters))
        inverse = np.linalg.inv(jac[:, own].T @ jac[:, own])
        width = np.sqrt(2.0 * TOLERANCE * info["cost"] * np.diag(inverse))
        moved_by_earlier = -inverse @ jac[:, own].T @ jac[:, :done]
        tol[own] = 2.0 * width + np.abs(moved_by_earlier) @ tol[:done]
        done = own.stop
    return tol, np.abs(np.vstack(jacobians)) @ tol


def test_fit_from_scratch_reproduces_the_committed_parameter_file(result, tolerances):
    committed = load_parameters()
    for name, tol in zip(FITTED, tolerances[0] * SPAN, strict=True):
        ours, theirs = getattr(result.params, name), getattr(committed, name)
        assert abs(ours - theirs) <= tol, (name, ours, theirs, tol)
    for name in SPECS:
        if name not in FITTED:
            assert getattr(result.params, name) == getattr(committed, name), name


def test_parameter_file_records_targets_and_residuals(result, tolerances):
    doc = json.loads(default_parameter_path().read_text())
    assert set(doc["residuals"]) == set(result.residuals)
    assert [s["stage"] for s in doc["stages"]] == [s.name for s in STAGES]
    assert doc["fitted_on"]
    keys = [key for stage in STAGES for key in stage.residuals(result.params)]
    for key, tol in zip(keys, tolerances[1], strict=True):
        assert abs(doc["residuals"][key] - result.residuals[key]) <= tol, (key, tol)


def test_the_derived_tolerances_are_tight(tolerances):
    # Sanity of the derivation: 1e-12 cost tolerance -> parameters within ~1e-7 of their
    # range, residuals within ~1e-6; a broken Jacobian (zero, inf, NaN) fails here.
    params, residuals = tolerances
    assert np.all((params > 0) & (params < 1e-6)), params
    assert np.all((residuals > 0) & (residuals < 1e-5)), residuals


def test_no_fitted_parameter_lands_on_a_bound(result):
    assert result.at_bounds == []


@pytest.mark.parametrize(("stage", "tolerance"), [("rigid", 0.015), ("elastic", 0.015),
                                                  ("flaperon", 0.04)])
def test_fitted_targets_are_met(result, stage, tolerance):
    # Two parameters per stage. Rigid (5 targets) and elastic (6): every residual within
    # 1.5 % (worst: Table 5's fast real root, 1.3 %). Flaperon (8 targets: four roots, three
    # gains and the Table 6 RMS): within 4 % (worst: the slow real root, 3.5 %).
    info = next(s for s in result.stages if s["stage"] == stage)
    worst = max(abs(result.residuals[key]) for key in info["targets"])
    assert worst < tolerance, {key: result.residuals[key] for key in info["targets"]}
