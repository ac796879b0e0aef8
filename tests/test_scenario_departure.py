"""A departure in a scenario command is a reported outcome, not a crash.

``fsw-offdesign --design flexible``: the design-point flexible gains depart at 1400 ft/s within
20 ms (the sampled loop's one-sample feedthrough mismatch, see fsw_bringup_scripts.offdesign);
the command reports that flight up to its departure beside the scheduled one, which flies to
the end, and exits 0. With the rigid design at 2000 ft/s the scheduled flight departs too:
exit code 3 and a last line saying so. ``fsw-run`` with a duration, in one process or one per
node, ends at a departure with exit code 3 and one line saying where, instead of waiting
forever for a duration the plant no longer reaches.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("rclpy")

ROOT = Path(__file__).resolve().parents[1]


def command(module: str, *args: str, timeout: float = 120.0) -> subprocess.CompletedProcess:
    """``python -m MODULE ARGS`` from this checkout, bounded."""
    return subprocess.run([sys.executable, "-m", module, *args], capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT)


def test_offdesign_reports_the_departed_flight_beside_the_scheduled_one():
    proc = command("fsw_bringup_scripts.offdesign", "--design", "flexible", "--duration", "0.5")
    shown = proc.stdout + proc.stderr[-2000:]
    assert "Traceback" not in shown
    assert proc.returncode == 0, shown
    a = re.search(r"A: .*\n\s+(\d+) steps, DEPARTED: departure at t = ([\d.]+) s", proc.stdout)
    assert a is not None, shown
    assert 0 < int(a[1]) < 50 and float(a[2]) < 0.05
    assert re.search(r"B: .*\n\s+500 steps, flown to the end \(0.5 s\)", proc.stdout), shown
    # The departed flight never reached the second window of the comparison.
    row = re.search(r"the same from t = 0.1 s on\s+(\S+)\s+(\S+)", proc.stdout)
    assert row is not None and row[1] == "nan" and float(row[2]) < 0.05, shown


def test_offdesign_exits_3_when_the_scheduled_flight_departs_too():
    proc = command("fsw_bringup_scripts.offdesign", "--velocity", "2000", "--duration", "1")
    assert "Traceback" not in proc.stdout + proc.stderr
    assert proc.returncode == 3, proc.stdout + proc.stderr[-2000:]
    assert proc.stdout.count("DEPARTED: departure at") == 2
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith("fsw-offdesign: the aircraft departed on the scheduled gains too")


@pytest.mark.parametrize("processes", ["one", "per-node"])
def test_run_ends_at_a_departure_with_exit_3(processes):
    # The flexible design-point gains at 1400 ft/s after the sharp gust's alpha: a departure
    # at step 19 of a 3 s run.
    proc = command("fsw_bringup_scripts.run", "--nodes", "plant,sas", "--processes", processes,
                   "--design", "flexible", "--velocity", "1400", "--alpha0", str(8.73 / 1400),
                   "--duration", "3", timeout=60.0)
    assert "Traceback" not in proc.stdout + proc.stderr
    assert proc.returncode == 3, proc.stderr[-2000:]
    last = proc.stderr.strip().splitlines()[-1]
    assert re.match(r"fsw-run: the aircraft departed after \d+ steps: departure at t = 0.01",
                    last), last
