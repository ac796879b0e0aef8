"""The paper's numbers, reproduced: tolerances and the reason for each.

Fitted targets must sit within the fit's residual (1-2 %). Predictions get the tolerance the
model honestly reaches, stated beside each check; the report explains the larger misses.
"""

from __future__ import annotations

import json

import pytest

from fsw_bringup_scripts.paper_report import reproduce
from fsw_bringup_scripts.paper_tables import compute

FIGURES = [f"fig{n:02d}.png" for n in range(1, 16)]


@pytest.fixture(scope="module")
def rows():
    return {row.key: row for row in compute()["rows"]}


@pytest.fixture(scope="module")
def paper_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    reproduce(out, progress=lambda _msg: None)
    return out


def check(rows, keys, tolerance):
    for key in keys:
        assert rows[key].error < tolerance, (key, rows[key].paper, rows[key].ours)


def test_table3_fitted_eigenvalues_within_1_percent(rows):
    check(rows, ["table3.eigenvalues.short_period_fast", "table3.eigenvalues.short_period_slow",
                 "table3.eigenvalues.phugoid"], 0.01)


def test_table3_alpha_q_stick_gains_within_2_percent(rows):
    check(rows, ["table3.gains.alpha", "table3.gains.q", "table3.gains.theta_c"], 0.02)


def test_table4_rigid_eigenvectors_predicted_within_1_percent(rows):
    keys = [f"table4.rigid.eigenvectors.{m}.{s}" for m in ("fast", "slow")
            for s in ("alpha", "theta", "q")]
    check(rows, keys, 0.01)


def test_table4_flexible_implementation_predicted(rows):
    # Bending root within 2 %; the real roots within 25 % (the report explains the miss).
    check(rows, ["table4.flexible.eigenvalues.bending"], 0.02)
    check(rows, ["table4.flexible.eigenvalues.fast", "table4.flexible.eigenvalues.slow"], 0.25)
    check(rows, ["table4.flexible.eigenvectors.bending.Z_T",
                 "table4.flexible.eigenvectors.bending.Z_T_dot"], 0.01)


def test_table5_canard_eigenvalues_within_2_percent_and_stick_gain(rows):
    check(rows, [f"table5.canard.eigenvalues.{n}" for n in ("bending", "fast", "slow")], 0.02)
    check(rows, ["table5.canard.gains.canard.theta_c"], 0.02)  # predicted


def test_table5_combined_design_predicted_within_1_percent(rows):
    check(rows, [f"table5.both.eigenvalues.{n}" for n in ("bending", "fast", "slow")], 0.01)
    check(rows, ["table5.both.gains.canard.q", "table5.both.gains.canard.u0"], 0.02)
    check(rows, ["table5.both.gains.canard.alpha", "table5.both.gains.canard.theta_c"], 0.05)


def test_table5_flaperon_gains_within_what_the_model_reaches(rows):
    # Flaperon effectiveness is fitted to eigenvalues only; its gains miss by 9-26 %.
    keys = [f"table5.flaperon.gains.flaperon.{s}" for s in ("alpha", "q", "theta_c")]
    keys += [f"table5.both.gains.flaperon.{s}" for s in ("alpha", "q", "theta_c")]
    check(rows, keys, 0.30)


def test_table5_elastic_gains_differ_by_one_common_scale():
    ratios = list(compute()["elastic_gain_ratios"].values())
    mags = [abs(r) for r in ratios]
    assert min(mags) > 300 and max(mags) < 600
    assert max(mags) / min(mags) < 1.4


def test_table6_rms(rows):
    check(rows, ["table6.canard.canard", "table6.both.canard"], 0.05)
    check(rows, ["table6.flaperon.flaperon", "table6.both.flaperon"], 0.30)


def test_fsw_paper_writes_report_tables_and_figures(paper_dir):
    for name in ["report.md", "tables.json", *FIGURES]:
        assert (paper_dir / name).stat().st_size > 1000, name
    doc = json.loads((paper_dir / "tables.json").read_text())
    assert set(doc["table3"]["gains"]) == {"u0", "alpha", "theta", "q", "theta_c"}
    assert len(doc["table4"]["rigid"]["eigenvectors"]) == 2
    assert set(doc["table4"]["rigid"]["eigenvectors"][0]) == {"u0", "alpha", "theta", "q"}
    assert len(doc["table4"]["flexible"]["eigenvalues"]) == 3
    for case in ("canard", "flaperon", "both"):
        assert {"eigenvalues", "gains"} <= set(doc["table5"][case])
        assert len(doc["table6"][case]) == 2
    assert doc["table6"]["both"][0] < doc["table6"]["both"][1]  # [flaperon, canard]
    assert "table3.gains.alpha" in doc["fitted"]
    assert all(isinstance(z, list) and len(z) == 2 for z in doc["table3"]["eigenvalues"])
    report = (paper_dir / "report.md").read_text()
    for title in ("Table 3", "Table 4", "Table 5", "Table 6", "Figures"):
        assert title in report


HOLDING_CLAIMS = ["Fig. 1", "Fig. 3 vs 2", "Fig. 6 vs 3", "Fig. 7-8", "Fig. 8", "Fig. 9",
                  "Fig. 11 vs 6", "Fig. 11 vs 2", "Fig. 12 vs 4", "Fig. 14", "Table 4 (signs)",
                  "Table 6"]


@pytest.mark.parametrize("figure", HOLDING_CLAIMS)
def test_figure_claim_holds(paper_dir, figure):
    claims = json.loads((paper_dir / "tables.json").read_text())["claims"]
    match = [c for c in claims if c["figure"] == figure]
    assert match and match[0]["holds"], match
