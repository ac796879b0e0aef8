"""``fsw-envelope``'s 600 -> 2400 ft/s ramp on the x29 profile through the real graph (a file of
its own: 60,000 graph steps, the suite's longest test, run beside the others)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

pytest.importorskip("rclpy")


@pytest.mark.timeout(900)
def test_fsw_envelope_on_x29_flies_the_whole_ramp_scheduled(tmp_path):
    """The issue's target: fsw-envelope's 600 -> 2400 ft/s ramp on x29, the design made on the
    hardware scheduled (1 ft/s, switched at once), without departure."""
    out = subprocess.run([sys.executable, "-m", "fsw_bringup_scripts.envelope", "--output",
                          str(tmp_path), "--hardware", "x29", "--flights", "scheduled"],
                         capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr[-3000:]
    summary = json.loads((tmp_path / "summary.json").read_text())
    scheduled = summary["scheduled"]
    assert scheduled["departure_ft_s"] is None and scheduled["steps"] == 60000
    assert scheduled["replay_error"] == 0.0 and scheduled["saturated_fraction"] == 0.0
    assert scheduled["law_changes"] > 1500                     # every 1 ft/s
    assert summary["scenario"]["hardware"] == "x29" and summary["scenario"]["design"] == "both"
    assert "hardware x29" in out.stdout
