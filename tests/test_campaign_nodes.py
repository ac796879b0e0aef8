"""The flight software in the loop with one process per node: the campaign's graph flights
reproduce their offline flights bit for bit; a SAS process killed and restarted mid-flight
changes exactly the answers the replayed offline loop finds, and nothing else."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("rclpy")
pytest.importorskip("distributed")

from fsw_bringup_scripts.campaign import run_campaign
from fsw_bringup_scripts.campaign_graph import GRAPH_DOMAINS, graph_tasks
from fsw_bringup_scripts.campaign_nodes import _yaml_value, replay
from fsw_bringup_scripts.campaign_signals import single_signals
from fsw_bringup_scripts.campaign_spec import SpecError, campaign_from
from fsw_bringup_scripts.campaign_tasks import batch_case, signal_config
from fsw_sas.offline import fly

SPEC = {"duration_s": 0.3, "realizations": 2, "block": 2, "graph_fraction": 0.5,
        "graph_processes": "per-node", "velocities": [1000.0], "designs": ["canard"],
        "turbulence": {"sigma_ft_s": [3.0]},
        "faults": [{"kind": "sas_restart", "time_s": 0.1}]}


def test_per_node_graphs_are_bit_identical_and_a_restart_changes_only_its_answers(tmp_path):
    campaign = campaign_from(SPEC)
    flights = graph_tasks(campaign)
    assert [(g.processes, g.case.fault is None) for g in flights] == [
        ("per-node", True), ("per-node", False)]
    run = run_campaign(campaign, tmp_path / "out", workers=2, progress=False)
    assert run.complete and not run.failures, (run.problems, run.failures)
    assert len(run.graph) == 2 and run.mismatches == []
    plain, restarted = sorted(run.graph, key=lambda row: row["restart_step"])
    assert plain["identical"] and plain["max_difference"] == 0.0
    assert plain["changed_answers"] == 0 and plain["killed_at_step"] == -1
    assert GRAPH_DOMAINS[0] <= plain["domain"] <= GRAPH_DOMAINS[1]
    assert restarted["restart_step"] == 100 and restarted["killed_at_step"] >= 100
    assert restarted["graph_states"] == 301 and restarted["replay_identical"]
    assert restarted["first_changed"] >= 100 and restarted["changed_answers"] >= 1
    assert not restarted["identical"] and restarted["stall_s"] > 0.0
    stats = {s.case.fault is None: s for s in run.statistics}
    assert stats[True].graph_changed_answers == 0 and stats[True].graph_mismatches == 0
    assert stats[False].graph_changed_answers == restarted["changed_answers"]
    assert f"| 0 of 1 | {restarted['changed_answers']} |" in (
        tmp_path / "out" / "summary.md").read_text()
    print(f"\nSAS restart: killed at step {restarted['killed_at_step']}, "
          f"{restarted['changed_answers']} answers changed (first at step "
          f"{restarted['first_changed']}), the loop stood {restarted['stall_s']:.2f} s; "
          f"surface RMS {restarted['surface_rms_graph']:.5f} rad against "
          f"{restarted['surface_rms_offline']:.5f} undisturbed")


def test_the_replay_finds_a_changed_answer_and_reproduces_the_flight():
    case = campaign_from({**SPEC, "faults": []}).cases[0]
    gust, theta = single_signals(signal_config(case), 0, case.n_steps)
    batch = batch_case(case)
    offline = fly(batch.plant(), batch.law, gust, theta)
    assert replay(batch.plant(), batch.law, gust, theta, offline.u).changed == ()
    answers = offline.u.copy()
    answers[150] += 1e-3
    again = replay(batch.plant(), batch.law, gust, theta, answers)
    assert again.changed[0] == 150 and len(again.changed) > 1     # the states moved after it
    assert np.array_equal(again.x[:151], offline.x[:151])
    assert not np.array_equal(again.x[151:], offline.x[151:])


def test_parameter_file_values_keep_their_type_and_every_digit():
    assert _yaml_value(np.float64(0.1)) == "0.1" and _yaml_value(1000.0) == "1000.0"
    assert _yaml_value(np.int64(3)) == "3" and _yaml_value(True) == "true"
    assert _yaml_value(["canard", "it's"]) == "['canard', 'it''s']"
    assert float(_yaml_value(1 / 3)) == 1 / 3


@pytest.mark.parametrize(("change", "names"), [
    ({"graph_processes": "two"}, "graph_processes"),
    ({"graph_fraction": 0.0}, "faults: a sas_restart"),
    ({"faults": [{"kind": "sas_restart", "time_s": 0.3}]}, "faults[0].time_s"),
])
def test_bad_graph_options_name_the_field(change, names):
    with pytest.raises(SpecError, match=names.replace("[", r"\[").replace("]", r"\]")):
        campaign_from({**SPEC, **change})
