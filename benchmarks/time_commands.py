"""Wall time of the long-running commands, as a user runs them: the record of docs/running.md's
table "How long they take".

Run: python benchmarks/time_commands.py [--repeats 3]

Each command runs ``--repeats`` times as its console script, with its defaults except the
output (new, in a fresh temporary directory), one after the other; each must exit 0. The
wall time of each run, from start to exit (interpreter start and imports included), goes into
``benchmarks/command_times.json`` with the date, the commit, the cores and the load average at
the start, and the table in docs/running.md is rewritten from it
(``fsw_bringup_scripts.command_docs``). Graph commands fly on ROS_DOMAIN_ID (default
1 + pid % 200) with LOCALHOST discovery.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # this checkout's docs and record, not an installed copy's

from fsw_bringup_scripts.command_docs import RECORD, TABLES  # noqa: E402
from fsw_bringup_scripts.contract_docs import stale_tables  # noqa: E402

#: The commands timed, as the docs name them (DIR: a new directory, FILE: a new file, both in a
#: fresh temporary directory).
COMMANDS = (
    "fsw-paper --output DIR",
    "fsw-fit --output FILE",
    "fsw-demo --output DIR",
    "fsw-offdesign",
    "fsw-envelope --output DIR",
)


def time_once(command: str, env: dict[str, str]) -> float:
    """Run ``command`` once (DIR, FILE new in a temporary directory); its wall time, s."""
    work = Path(tempfile.mkdtemp(prefix="fsw-time-"))
    paths = {"DIR": str(work / "out"), "FILE": str(work / "out.json")}
    try:
        argv = [paths.get(part, part) for part in command.split()]
        argv[0] = shutil.which(argv[0]) or argv[0]
        start = time.perf_counter()
        done = subprocess.run(argv, cwd=work, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - start
        if done.returncode != 0:
            raise SystemExit(f"{command}: exit {done.returncode}: {done.stderr[-2000:]}")
        return wall
    finally:
        shutil.rmtree(work, ignore_errors=True)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    env.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 200))
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                            capture_output=True, text=True).stdout.strip()
    record = {"date": datetime.date.today().isoformat(), "commit": commit,
              "cpus": os.cpu_count(), "load_average": list(os.getloadavg()), "commands": []}
    for command in COMMANDS:
        seconds = []
        for _ in range(args.repeats):
            seconds.append(round(time_once(command, env), 1))
            print(f"{command}: {seconds[-1]:.1f} s", file=sys.stderr, flush=True)
        record["commands"].append({"command": command, "seconds": seconds})
    RECORD.write_text(json.dumps(record, indent=1) + "\n")
    stale_tables(write=True, tables=TABLES)
    print(TABLES["command times"][1]())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
