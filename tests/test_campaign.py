"""fsw-campaign at a small size: the spec, a campaign on a real LocalCluster, resume, a failed
task, the statistics against the covariance prediction, and bad command lines."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time

import pytest

pytest.importorskip("distributed")
pytest.importorskip("pyarrow")

from fsw_bringup_scripts.campaign import check_table, main, run_campaign
from fsw_bringup_scripts.campaign_spec import SpecError, campaign_from, load_spec
from fsw_bringup_scripts.campaign_tasks import read_results, tasks

SPEC = """
duration_s = 2.0
realizations = 24
block = 12
statistics_start_s = 0.5
velocities = [900, 1100]
designs = ["canard", "schedule"]
levels = {canard = [0.02], n_z = [1.0]}
[turbulence]
sigma_ft_s = [0.0, 3.0]
"""


@pytest.fixture(scope="module")
def scheduler():
    """A real two-worker LocalCluster for the module's campaigns (its address)."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as cluster:
        yield cluster.scheduler_address


def write(tmp_path, text: str, name: str = "spec.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_spec_makes_every_combination_with_the_same_seeds_in_each(tmp_path):
    campaign = load_spec(write(tmp_path, SPEC + '[[faults]]\nkind = "bias"\n'
                                              'measurement = "n_z"\nvalue = 0.1\ntime_s = 1.0\n'))
    assert len(campaign.cases) == 2 * 2 * 2 * 2          # velocities, designs, sigma, faults
    assert len({c.key for c in campaign.cases}) == len(campaign.cases)
    assert campaign.seeds() == list(range(0, 48, 2))
    all_tasks = tasks(campaign)
    assert len(all_tasks) == len(campaign.cases) * 2
    assert [t.seeds for t in all_tasks[:2]] == [tuple(range(0, 24, 2)), tuple(range(24, 48, 2))]
    assert sum(c.linear for c in campaign.cases) == 8     # no limits, no fault
    yaml = pytest.importorskip("yaml")
    same = load_spec(write(tmp_path, yaml.safe_dump({
        "duration_s": 2.0, "realizations": 24, "block": 12, "statistics_start_s": 0.5,
        "velocities": [900, 1100], "designs": ["canard", "schedule"],
        "levels": {"canard": [0.02], "n_z": [1.0]}, "turbulence": {"sigma_ft_s": [0.0, 3.0]}}),
        "spec.yaml"))
    assert [c.key for c in same.cases] == [c.key for c in load_spec(write(tmp_path, SPEC)).cases]


@pytest.mark.parametrize(("change", "names"), [
    ({"designs": ["paper"]}, "designs[0]"),
    ({"velocities": [50]}, "velocities[0]"),
    ({"realizations": 0}, "realizations"),
    ({"hardware": ["x29"]}, "hardware[0]: the x29 profile is not yet supported"),
    ({"hardware": ["x30"]}, "hardware[0]: one of ideal"),
    ({"colour": 1}, "colour"),
    ({"faults": [{"kind": "stuck", "surface": "rudder", "time_s": 1.0}]}, "faults[0].surface"),
    ({"faults": [{"kind": "stuck", "surface": "canard", "time_s": 9.0}]}, "faults[0].time_s"),
    ({"levels": {"alpha": [1.0]}}, "levels.alpha"),
    ({"profiles": [{"points": [[0, 900], [0, 1000]]}]}, "profiles[0].points"),
])
def test_a_bad_spec_names_its_field(change, names):
    spec = {"duration_s": 2.0, "realizations": 4, "velocities": [1000.0], **change}
    with pytest.raises(SpecError, match=names.replace("[", r"\[").replace("]", r"\]")):
        campaign_from(spec)


@pytest.mark.parametrize(("argv", "reason"), [
    (["missing.toml"], "cannot read missing.toml"),
    (["SPEC", "--workers", "0"], "--workers"),
    (["SPEC", "--scheduler", "localhost:8786"], "not an address"),
    (["BAD"], "designs[0]"),
    (["X29"], "hardware[0]: the x29 profile is not yet supported by the batched simulator"),
])
def test_a_bad_command_line_is_one_line_and_exit_code_2(tmp_path, capsys, argv, reason):
    spec = write(tmp_path, SPEC)
    bad = write(tmp_path, 'duration_s = 1.0\nrealizations = 2\ndesigns = ["x"]\n', "bad.toml")
    x29 = write(tmp_path, SPEC.replace("[turbulence]", 'hardware = "x29"\n[turbulence]'),
                "x29.toml")
    argv = [{"SPEC": str(spec), "BAD": str(bad), "X29": str(x29)}.get(a, a) for a in argv]
    with pytest.raises(SystemExit) as exit_info:
        main([*argv, "--output", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert exit_info.value.code == 2
    assert len(err.strip().splitlines()) == 1 and reason in err


def test_a_campaign_flies_resumes_and_agrees_with_the_covariance_prediction(tmp_path,
                                                                           scheduler):
    campaign = load_spec(write(tmp_path, SPEC))
    out = tmp_path / "out"
    first = run_campaign(campaign, out, scheduler=scheduler, progress=False)
    assert first.complete and not first.failures, first.problems
    assert len(first.flown) == len(tasks(campaign)) and not first.skipped
    assert first.dashboard.startswith("http")
    for name in ("summary.csv", "summary.md", "statistics.json", "rms_vs_velocity.png",
                 "exceedance.png"):
        assert (out / name).stat().st_size > 0
    rows = json.loads((out / "statistics.json").read_text())
    linear = [s for s in first.statistics if s.case.linear]
    assert len(linear) == len(campaign.cases)
    for s in linear:
        for name, (_, window, agrees) in s.prediction.items():
            assert agrees, (s.case.label(), name, s.rms[name], window)
    assert all(row["p_departure"] == 0.0 for row in rows)
    assert all(0.0 <= row["p_peak_canard>0.02"] <= 1.0 for row in rows)
    # Resume: nothing is flown again; a lost file is flown again, and only it.
    again = run_campaign(campaign, out, scheduler=scheduler, progress=False, statistics=False)
    assert again.flown == [] and len(again.skipped) == len(tasks(campaign)) and again.complete
    lost = tasks(campaign)[3]
    lost.path(out / "results").unlink()
    assert check_table(campaign, read_results(tasks(campaign), out / "results")) == [
        f"case {lost.case.label()} realization {r} is missing" for r in range(12, 24)]
    resumed = run_campaign(campaign, out, scheduler=scheduler, progress=False,
                           statistics=False)
    assert resumed.flown == [lost.key] and resumed.complete


def test_a_failed_task_is_reported_with_its_case_and_seeds_and_the_rest_is_flown(tmp_path,
                                                                                  capsys,
                                                                                  scheduler):
    spec = write(tmp_path, 'duration_s = 1.0\nrealizations = 4\nvelocities = [1000, 2900]\n'
                           'designs = ["schedule"]\n')
    code = main([str(spec), "--output", str(tmp_path / "out"), "--scheduler", scheduler,
                 "--no-progress"])
    err = capsys.readouterr().err
    assert code == 1
    assert "task failed: 2900 ft/s, schedule" in err and "seeds 0-6" in err
    assert "outside the schedule" in err
    run = json.loads(next((tmp_path / "out" / "runs").glob("*.json")).read_text())
    assert len(run["flown"]) == 1 and len(run["failures"]) == 1
    assert run["failures"][0]["seeds"] == [0, 2, 4, 6]
    assert not run["complete"] and "2900 ft/s" in run["problems"][0]
    assert math.isclose(run["flight_steps"], 4 * 1000)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_stops_the_campaign_with_one_line_and_what_is_stored_stays(tmp_path, signum):
    spec = write(tmp_path, "duration_s = 20.0\nrealizations = 2048\nblock = 64\n"
                           "velocities = [1000]\n")
    out = tmp_path / "out"
    process = subprocess.Popen([sys.executable, "-m", "fsw_bringup_scripts.campaign", str(spec),
                                "--output", str(out), "--workers", "1", "--no-progress"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120.0
        while not list((out / "results").glob("*/*.parquet")):
            assert process.poll() is None and time.monotonic() < deadline
            time.sleep(0.05)
        process.send_signal(signum)
        _, err = process.communicate(timeout=120)
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    assert process.returncode == 128 + signum
    name = signal.Signals(signum).name
    assert err.strip().splitlines() == [
        f"fsw-campaign: interrupted by {name}; the tasks stored in {out / 'results'} stay: "
        "run again to resume"]
    stored = list((out / "results").glob("*/*.parquet"))
    assert 0 < len(stored) < 32
