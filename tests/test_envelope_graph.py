"""The envelope scenario through the real graph over DDS: a scheduled flight along a velocity
profile, recorded to a bag, is the offline loop flown with the same profile and the same law
changes, in one process and with one process per node (the scheduler then pushes to the SAS
in another process through its parameter service); and ``fsw-envelope`` across the fixed
gains' boundary: they depart within 2 % of the linear boundary of their sampled loop, the
schedule flies the whole ramp. (test_envelope_x29.py: the whole ramp on x29.)"""

from __future__ import annotations

import itertools
import json
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("rclpy")

from fsw_bringup_scripts.command_docs import listed_files
from fsw_bringup_scripts.envelope_flight import analyse, fly
from fsw_bringup_scripts.envelope_scenario import Scenario

#: 900 -> 1300 ft/s in 2 s: the schedule is pushed about 40 times.
SHORT = Scenario(start_ft_s=900.0, end_ft_s=1300.0, acceleration=200.0)


@pytest.mark.parametrize("processes", ["one", "per-node"])
def test_a_scheduled_flight_is_the_offline_loop_with_its_law_changes(tmp_path, processes):
    bag = tmp_path / "scheduled"
    fly(SHORT, "scheduled", bag, processes)
    result = analyse(SHORT, "scheduled", bag)
    samples = result.samples
    assert len(samples.x) == SHORT.steps + 1 and result.departure_ft_s is None
    # The graph's states against the offline loop driven by the bag's gust, stick and law
    # changes: lockstep is deterministic, so the tolerance only covers rounding.
    assert result.replay_error <= 1e-9, result.replay_error
    # The airspeed of every step, as the plant flew it.
    expected = [SHORT.profile.velocity(k * SHORT.dt) for k in range(SHORT.steps + 1)]
    np.testing.assert_allclose(samples.airspeed_ft_s, expected, rtol=1e-14)
    # The scheduler followed: a push each time the airspeed moved past 10 ft/s.
    speeds = np.array([c.velocity_ft_s for c in samples.law_changes])
    assert speeds[0] == 900.0 and speeds[-1] > 1280.0
    assert len(speeds) >= 30 and np.all(np.diff(speeds[1:]) > SHORT.threshold_ft_s)
    assert all(c.blend_time == 0.5 for c in samples.law_changes[1:])


#: fsw-envelope across the fixed gains' boundary (1643 ft/s, the sampled loop's first instability
#: above the fixed gains' 1000 ft/s; they depart about 15 ft/s after it): about 45,000 graph steps
#: instead of the default 600 -> 2400 ft/s ramp's 95,000, the same checks.
ACROSS = Scenario(start_ft_s=1000.0, end_ft_s=1700.0)


@pytest.mark.timeout(600)
def test_fsw_envelope_fixed_gains_depart_at_the_boundary_and_the_schedule_flies(tmp_path):
    out = subprocess.run([sys.executable, "-m", "fsw_bringup_scripts.envelope", "--output",
                          str(tmp_path), "--start", "1000", "--end", "1700"],
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    assert {p.name for p in tmp_path.iterdir()} == listed_files("fsw-envelope")
    summary = json.loads((tmp_path / "summary.json").read_text())
    fixed, scheduled = summary["fixed"], summary["scheduled"]
    # The fixed gains' feedthrough (Nyquist) mode goes unstable at the linear boundary; the
    # plant departs once the growing mode has reached its bounds from the turbulence, about
    # 0.5 s (15 ft/s) later at 30 ft/s^2: within the 2 %.
    assert fixed["departure_ft_s"] is not None
    assert abs(summary["fixed_boundary"]["departure_error"]) < 0.02, summary["fixed_boundary"]
    assert scheduled["departure_ft_s"] is None and scheduled["steps"] == ACROSS.steps
    assert fixed["replay_error"] <= 1e-9 and scheduled["replay_error"] <= 1e-9
    bands = scheduled["bands"]
    assert bands[0]["low"] <= 1000.0 < bands[0]["high"]           # the bands span the ramp
    assert bands[-1]["low"] < 1700.0 <= bands[-1]["high"]
    assert all(a["high"] == b["low"] for a, b in itertools.pairwise(bands))
    assert all(b["rms"]["flaperon"] > 0.0 and b["rms"]["canard"] == 0.0 for b in bands)
    assert (tmp_path / "envelope.png").stat().st_size > 50_000
    assert "departure" in out.stdout and "per speed band" in out.stdout


#: The same ramp on x29: the scheduler designs on the hardware and pushes frame laws.
SHORT_X29 = Scenario(start_ft_s=900.0, end_ft_s=1300.0, acceleration=200.0, design="both",
                     hardware="x29")


@pytest.mark.parametrize("processes", ["one", "per-node"])
def test_a_scheduled_hardware_flight_is_the_offline_loop_with_its_frame_law_changes(
        tmp_path, processes):
    from fsw_sas.frame_law import FrameLaw

    bag = tmp_path / "scheduled"
    fly(SHORT_X29, "scheduled", bag, processes)
    result = analyse(SHORT_X29, "scheduled", bag)
    samples = result.samples
    assert len(samples.x) == SHORT_X29.steps + 1 and result.departure_ft_s is None
    assert samples.states[6:8] == ("flaperon", "canard")      # the augmented state
    assert result.replay_error == 0.0, result.replay_error
    changes = samples.law_changes
    assert all(isinstance(c.law, FrameLaw) for c in changes) and len(changes) >= 30
    assert all(c.t_ns % 25_000_000 == 0 for c in changes)      # each flies from a frame
    assert "x29 schedule" in changes[-1].law.description
    assert not result.replay.saturated.any()                   # no servo limit reached
