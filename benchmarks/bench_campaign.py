"""One campaign on one and on two Dask workers: the time to fly it and the speed-up.

Run: python benchmarks/bench_campaign.py [--realizations N] [--duration S] [--velocities N]

The campaign: the integrated canard design at N velocities (800-1200 ft/s), Dryden 3 ft/s
and the stick, limits off and on, ``--realizations`` per case in blocks of 256, ``--duration``
s at 1 kHz. For each worker count a LocalCluster of single-threaded worker processes is
started and warmed (one small task per worker: imports and laws), then the campaign is flown
into a fresh directory and timed (submission to the last stored file). The load average is
printed before and after: measure on a quiet machine, the figures are for the record only
there. The defaults (8 cases x 1024 realizations x 10 s: 81.9 M flight-steps per worker
count) take about a minute here.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--realizations", type=int, default=1024)
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--velocities", type=int, default=4)
    args = parser.parse_args()
    from distributed import LocalCluster

    from fsw_bringup_scripts.campaign import run_campaign
    from fsw_bringup_scripts.campaign_spec import campaign_from

    spec = {"duration_s": args.duration, "realizations": args.realizations, "block": 256,
            "statistics_start_s": 1.0,
            "velocities": [float(v) for v in np.linspace(800.0, 1200.0, args.velocities)],
            "designs": ["canard"], "limits": [False, True],
            "turbulence": {"sigma_ft_s": [3.0]}}
    campaign = campaign_from(spec)
    warm = campaign_from({**spec, "duration_s": 0.1, "statistics_start_s": 0.0,
                          "realizations": 2, "block": 1})
    times = {}
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    for workers in (1, 2):
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                          dashboard_address=":0") as cluster, tempfile.TemporaryDirectory() as d:
            run_campaign(warm, Path(d) / "warm", scheduler=cluster.scheduler_address,
                         progress=False, statistics=False)
            start = time.perf_counter()
            run = run_campaign(campaign, Path(d) / "run", scheduler=cluster.scheduler_address,
                               progress=False, statistics=False)
            times[workers] = time.perf_counter() - start
            print(f"{workers} worker(s): {len(run.flown)} tasks, {run.flight_steps:,} "
                  f"flight-steps in {times[workers]:.1f} s "
                  f"({run.flight_steps / times[workers] / 1e6:.2f} M flight-steps/s)")
    print(f"speed-up from one to two workers: {times[1] / times[2]:.2f} (load average "
          f"{os.getloadavg()[0]:.1f})")


if __name__ == "__main__":
    main()
