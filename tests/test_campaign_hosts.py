"""A campaign across network-namespaced hosts: the Dask scheduler, two workers and the client
each on its own namespace (tests/netns.py: addresses only inside, from 198.18.0.0/24, no route
out), joined by a bridge. The workers fly the tasks over the link and store them; the client
finds the table complete, and each worker's address is on the rows it flew."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("distributed")
pytest.importorskip("pyarrow")

from fsw_bringup_scripts.campaign import check_table
from fsw_bringup_scripts.campaign_spec import load_spec
from fsw_bringup_scripts.campaign_tasks import read_results, tasks
from tests.netns import made_network, namespaces_unavailable

ROLES = ("scheduler", "worker1", "worker2", "client")
PORT = 8786
SPEC = """
duration_s = 2.0
realizations = 64
block = 16
velocities = [900, 1100]
[turbulence]
sigma_ft_s = [3.0]
"""
DASK = str(Path(sys.executable).with_name("dask"))
#: Longest wait for the workers to join, s.
JOIN_S = 120.0

pytestmark = pytest.mark.skipif(namespaces_unavailable() is not None,
                                reason=str(namespaces_unavailable()))


@pytest.fixture
def network():
    with made_network(ROLES, tag=f"fswc{os.getpid() % 100000}") as net:
        yield net


def test_a_campaign_flies_on_workers_on_other_hosts(tmp_path, network):
    address = f"tcp://{network.addresses['scheduler']}:{PORT}"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    processes = [subprocess.Popen(network.argv("scheduler", [
        DASK, "scheduler", "--host", network.addresses["scheduler"], "--port", str(PORT),
        "--no-dashboard"]), **quiet)]
    try:
        for role in ("worker1", "worker2"):
            processes.append(subprocess.Popen(network.argv(role, [
                DASK, "worker", address, "--host", network.addresses[role], "--nthreads", "1",
                "--no-nanny", "--no-dashboard", "--name", role]), **quiet))
        probe = [sys.executable, "-c", "import sys; from distributed import Client; "
                 f"c = Client('{address}', timeout=10); c.wait_for_workers(2, timeout=10); "
                 "print(sorted(c.scheduler_info()['workers']))"]
        deadline = time.monotonic() + JOIN_S
        while True:
            joined = subprocess.run(network.argv("client", probe), capture_output=True,
                                    text=True, timeout=60)
            if joined.returncode == 0 or time.monotonic() > deadline:
                break
        assert joined.returncode == 0, joined.stderr[-500:]
        assert network.addresses["worker1"] in joined.stdout
        assert network.addresses["worker2"] in joined.stdout
        spec = tmp_path / "spec.toml"
        spec.write_text(SPEC)
        out = tmp_path / "out"
        done = subprocess.run(network.argv("client", [
            sys.executable, "-m", "fsw_bringup_scripts.campaign", str(spec), "--output",
            str(out), "--scheduler", address, "--no-progress"]), capture_output=True, text=True,
            timeout=600)
        assert done.returncode == 0, done.stderr[-2000:]
        print("\n" + next(line for line in done.stdout.splitlines() if ": run " in line))
    finally:
        for p in processes:
            if p.poll() is None:
                p.kill()
            p.wait(timeout=30)
    campaign = load_spec(spec)
    table = read_results(tasks(campaign), out / "results")
    assert check_table(campaign, table) == []
    hosts = {w.split("//")[1].split(":")[0] for w in table.column("worker").to_pylist()}
    assert hosts == {network.addresses["worker1"], network.addresses["worker2"]}
    run = json.loads(next((out / "runs").glob("*.json")).read_text())
    assert len(run["flown"]) == len(tasks(campaign)) and run["complete"]
    for role in ROLES:
        assert all("default" not in r for r in network.routes(role))
