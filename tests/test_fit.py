"""The committed parameter file is what the fitting routine produces, within bounds."""

from __future__ import annotations

import json

import pytest

from fsw_bringup_scripts.fit import STAGES, fit
from fsw_plant.parameters import SPECS, default_parameter_path, load_parameters


@pytest.fixture(scope="module")
def result():
    return fit()


def test_fit_from_scratch_reproduces_the_committed_parameter_file(result):
    committed = load_parameters()
    for name in SPECS:
        assert getattr(result.params, name) == pytest.approx(getattr(committed, name),
                                                             rel=1e-7), name


def test_parameter_file_records_targets_and_residuals(result):
    doc = json.loads(default_parameter_path().read_text())
    assert set(doc["residuals"]) == set(result.residuals)
    assert [s["stage"] for s in doc["stages"]] == [s.name for s in STAGES]
    assert doc["fitted_on"]
    for key, value in doc["residuals"].items():
        assert value == pytest.approx(result.residuals[key], abs=1e-7), key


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
