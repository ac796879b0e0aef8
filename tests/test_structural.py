"""The structural-mode design: the recommendation is what its stated criteria pick, the
physics stated beside it holds, and the recommended law flies in the graph's loop."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from fsw_plant.model import linearize_batch
from fsw_plant.paper import DESIGN_VELOCITY
from fsw_plant.sampled_plant import SampledPlant
from fsw_sas.offline import fly
from fsw_sas.saturated import sharp_gust_state
from fsw_sas.schedule import synthesize_schedule
from fsw_sas.structural import (
    CONTINUOUS_CRITERIA,
    CRITERIA,
    DEFAULT_WEIGHTS,
    FAMILY,
    RECOMMENDED,
    bending_authority,
    criteria,
    recommend,
    recommended_law,
    reversal_velocity,
    trade_family,
)


@pytest.fixture(scope="module")
def trades():
    weights = sorted({*DEFAULT_WEIGHTS.tolist(), RECOMMENDED[1]})
    return {family: trade_family(family, weights) for family in FAMILY}


def _at(points, weight):
    return next(p for p in points if np.isclose(p.z_t_dot_weight, weight))


def test_the_recommendation_is_what_the_criteria_pick(trades):
    family, weight = RECOMMENDED
    points = trades[family]
    chosen = _at(points, weight)
    assert all(criteria(chosen, points[0])[name] for name in CRITERIA)
    best = recommend(trades)
    assert best is not None and best.case.surfaces == chosen.case.surfaces
    # The weights are a third of a decade apart; the recommendation may sit one step from
    # the grid's best, but not lose more than 0.01 of damping to it.
    assert best.bending_damping <= chosen.bending_damping + 0.01
    assert chosen.bending_damping > points[0].bending_damping


def test_the_canard_damps_the_bending_mode_but_no_canard_loop_keeps_6_db_sampled(trades):
    # What docs/margins.md says of the choice: at equal weight the canard sets damp the
    # bending mode clearly more than the flaperon ("clearly": by 0.05 of damping ratio at
    # weight 1), and neither keeps MIL-F-9490D in the graph's sampled loop at any weight,
    # Table 5's designs included; asked of the continuous loop instead, the criteria pick a
    # canard set.
    flaperon = _at(trades["flaperon"], 1.0).bending_damping
    for family in ("canard", "both"):
        assert _at(trades[family], 1.0).bending_damping > flaperon + 0.05
        assert not any(p.margins_sampled.meets_classical[0] for p in trades[family])
    continuous = recommend(trades, CONTINUOUS_CRITERIA)
    assert "canard" in continuous.case.surfaces
    assert continuous.bending_damping > _at(trades["flaperon"], RECOMMENDED[1]).bending_damping


def test_the_flaperons_bending_force_reverses_below_its_lift_just_under_the_design_point():
    bending = reversal_velocity("flaperon", "Z_T_dot", 300.0, DESIGN_VELOCITY + 500.0)
    lift = reversal_velocity("flaperon", "alpha", DESIGN_VELOCITY, 3000.0)
    assert bending is not None and lift is not None and bending < lift
    # "Just under": within 10 % below the design velocity.
    assert 0.9 * DESIGN_VELOCITY < bending < DESIGN_VELOCITY
    B = linearize_batch(np.array([bending - 1.0, bending + 1.0]), flexible=True)[1]
    assert B[0, 5, 0] * B[1, 5, 0] < 0.0
    assert reversal_velocity("canard", "Z_T_dot", 300.0, 3000.0) is None
    authority = bending_authority([DESIGN_VELOCITY, 800.0])
    # At the design point the canard drives the bending mode several (> 2) times harder;
    # away from the reversal the flaperon is the stronger one.
    assert authority["canard"][0] > 2.0 * authority["flaperon"][0]
    assert authority["flaperon"][1] > authority["canard"][1]


def test_the_recommended_law_is_the_trade_design_and_flies_in_the_graphs_loop(trades):
    family, weight = RECOMMENDED
    law = recommended_law()
    design = _at(trades[family], weight)
    assert law.surfaces == design.case.surfaces
    # Through its six outputs the law is the state feedback at the design point (Eq. 8).
    plant = SampledPlant(DESIGN_VELOCITY, 1e-3)
    rows = [plant.outputs.index(y) for y in law.measurements]
    cols = [("flaperon", "canard").index(s) for s in law.surfaces]
    K_x = np.linalg.solve(np.eye(len(cols)) - law.G_y @ plant.D[np.ix_(rows, cols)],
                          law.G_y @ plant.C[rows])
    np.testing.assert_allclose(K_x, design.G_x, rtol=1e-9, atol=1e-12)
    # The scheduler builds the same law from its parameters.
    schedule = synthesize_schedule([900.0, DESIGN_VELOCITY, 1100.0], flexible=True, gamma=1.0,
                                   beta=0.0, z_t_dot_weight=weight)
    np.testing.assert_allclose(schedule.law(DESIGN_VELOCITY).G_y, law.G_y, rtol=1e-9,
                               atol=1e-12)
    plant.x = sharp_gust_state(plant, DESIGN_VELOCITY)
    start = np.abs(plant.x).max()
    run = fly(plant, law, np.zeros(3000), np.zeros(3000))
    assert run.departed == ""
    # After 3 s the fast states have settled (the pitch-rate SAS leaves theta where it is).
    fast = [plant.states.index(s) for s in ("alpha", "q", "Z_T", "Z_T_dot")]
    assert np.abs(run.x[-1, fast]).max() < 0.1 * start


def test_recommend_needs_each_family_to_start_unweighted(trades):
    with pytest.raises(ValueError, match="unweighted"):
        recommend({"flaperon": trades["flaperon"][1:]})


def test_the_docs_state_this_recommendation_and_no_table_of_model_numbers():
    # docs/margins.md keeps methods and explanations; the numbers are fsw-paper's report.
    text = (Path(__file__).resolve().parents[1] / "docs" / "margins.md").read_text()
    flat = " ".join(text.split())
    family, weight = RECOMMENDED
    assert f"the {family} alone with `z_t_dot_weight = {weight:g}`" in flat
    assert f"`z_t_dot_weight: {weight:g}`" in flat
    assert not re.search(r"^\|(\s*:?-+:?\s*\|)+\s*$", text, re.MULTILINE), "a table"
