"""Realtime mode beside a CPU hog: missed/late samples and latency from the plant's diagnostics.

    python benchmarks/bench_realtime_load.py [--seconds 30] [--executor events]
                                             [--cases none,busy,busy-niced]

The graph (plant + SAS, flexible plant, flexible design-point gains, six measurements, one
process) runs in realtime at 500 Hz (dt = 2 ms) for ``--seconds`` s of wall time, once per
case: ``none`` alone; ``busy`` beside one Python process spinning at 100 % CPU for the
duration (nice 0, like the graph); ``busy-niced`` the same spinner at nice 19. The spinner
ends itself after the run's length plus 5 s and is killed in any case when the run ends.
Printed per case, from the plant's diagnostics values (the numbers it publishes on
/diagnostics): steps, missed samples (surfaces not back before the next tick), late samples
(surfaces that arrived after that), measurement-to-surface latency median and p99.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from fsw_bringup_scripts.graph import GraphConfig, run_lockstep
from fsw_sas.designs import design_law

CASES = {"none": None, "busy": 0, "busy-niced": 19}
DT = 0.002


def spinner(seconds: float, niceness: int) -> subprocess.Popen:
    """A Python process spinning at 100 % CPU for ``seconds`` s at ``niceness``."""
    code = (f"import time\nend = time.monotonic() + {seconds!r}\n"
            "while time.monotonic() < end:\n    pass")
    return subprocess.Popen([sys.executable, "-c", code],
                            preexec_fn=lambda: os.nice(niceness) if niceness else None)


def realtime_run(seconds: float, executor: str, niceness: int | None) -> dict[str, object]:
    """One realtime run of ``seconds`` s; the plant's diagnostics values at the end."""
    config = GraphConfig(flexible=True, dt=DT, mode="realtime", duration=seconds,
                         law=design_law(1000.0, flexible=True), executor=executor)
    busy = None if niceness is None else spinner(seconds + 5.0, niceness)
    try:
        time.sleep(0.2)
        _, nodes = run_lockstep(config, ("plant", "sas"), wall_timeout=seconds + 30.0)
        return nodes["plant"].protocol.values()
    finally:
        if busy is not None:
            busy.kill()
            busy.wait()


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seconds", type=float, default=30.0, help="wall time per case, s")
    p.add_argument("--executor", choices=("events", "single"), default="events")
    p.add_argument("--cases", default=",".join(CASES), help=f"comma list from {','.join(CASES)}")
    args = p.parse_args()
    cases = [c for c in args.cases.split(",") if c]
    unknown = set(cases) - set(CASES)
    if unknown:
        p.error(f"unknown cases {sorted(unknown)}")
    print(f"realtime 500 Hz, plant + SAS in one process ({args.executor}), "
          f"{args.seconds:g} s per case, {os.cpu_count()} CPUs")
    print(f"  {'case':12s} {'steps':>7s} {'missed':>7s} {'late':>6s} {'median':>9s} {'p99':>9s}")
    for case in cases:
        v = realtime_run(args.seconds, args.executor, CASES[case])
        median, p99 = float(v["latency_median_s"]) * 1e6, float(v["latency_p99_s"]) * 1e6
        print(f"  {case:12s} {v['step']:>7} {v['missed_samples']:>7} {v['late_samples']:>6} "
              f"{median:7.0f}us {p99:7.0f}us", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
