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


def test_fitted_targets_are_met(result):
    # Each fitted target within 1.5 % (the worst, Table 5's fast real root, is 1.2 %).
    worst = max(abs(v) for v in result.residuals.values())
    assert worst < 0.015, result.residuals
