"""fsw-demo end to end as a process: the graph flies the step gust, records a bag,
summarizes from it."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("rclpy")

from fsw_bringup_scripts.command_docs import listed_files
from fsw_bringup_scripts.graph_bag import read_samples


def demo(*args: str) -> str:
    """Run ``fsw-demo ARGS`` (this checkout) as a process, bounded; returns its stdout."""
    proc = subprocess.run([sys.executable, "-m", "fsw_bringup_scripts.demo", *args],
                          capture_output=True, text=True, timeout=60,
                          cwd=Path(__file__).resolve().parents[1])
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def test_demo_records_a_bag_and_summarizes_it(tmp_path):
    out = demo("--duration", "0.5", "--output", str(tmp_path))
    assert "a step of 8.73 ft/s through /fsw/gust" in out
    assert "summary (from the bag)" in out
    assert (tmp_path / "fsw_demo_fig12.png").stat().st_size > 10_000
    # What docs/running.md lists, and nothing else (no staging directory left behind).
    assert {p.name for p in tmp_path.iterdir()} == listed_files("fsw-demo")
    rec = read_samples(tmp_path / "fsw_demo_bag")
    assert len(rec.t) == 501
    assert rec.gust_ft_s == pytest.approx([8.73] * 501)
    offline = float(re.search(r"max rel. diff. from offline sampled loop\s+(\S+)", out)[1])
    assert offline < 1e-9
    peak_alpha = float(re.search(r"peak \|alpha\| relative to the air \(deg\)\s+(\S+)", out)[1])
    assert peak_alpha == pytest.approx(0.5002, abs=1e-3)  # 8.73/1000 rad
    # A second run into the same directory replaces the bag (a directory: moved aside first).
    demo("--duration", "0.2", "--gust", "initial", "--output", str(tmp_path))
    assert len(read_samples(tmp_path / "fsw_demo_bag").t) == 201
    assert {p.name for p in tmp_path.iterdir()} == listed_files("fsw-demo")
