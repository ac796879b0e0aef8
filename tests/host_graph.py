"""Run the graph's processes on namespaced test hosts and read what they left.

``HostGraph`` starts an observer (``tests/host_probe.py``) on the plant host, the SAS and the
gust node on theirs, then the plant, each as ``ip netns exec HOST python -m ...`` with the
graph's environment: one ROS domain, ``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET`` (Fast DDS
multicast on the bridge), Fast DDS's built-in transports limited to UDPv4 (namespaces on one
machine share ``/dev/shm``, real hosts do not, so every sample crosses the links), this
checkout on ``PYTHONPATH`` and ROS log lines with wall-clock stamps. Every process writes its
output to a file; ``finish`` returns a ``Flight``: every state the observer received, the
plant's last diagnostics, the other nodes' (through the links) and each process's log lines.
``cut_sas`` cuts the SAS host's link; ``detection_and_resume`` reads the watchdog and resume
times from the plant's log. ``offline_states`` is the offline loop the lockstep graph must
reproduce bit for bit. Used by tests/test_cross_host.py and benchmarks/bench_hosts.py.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from netns import TestNetwork

from fsw_gust.gust_params import default_config
from fsw_gust.signals import SignalSource
from fsw_plant.contract.units import gust_from_si
from fsw_sas.designs import design_law
from fsw_sas.offline import sampled_loop

ROLES = ("plant", "sas", "gust")
REPO = Path(__file__).resolve().parents[1]
PROBE = Path(__file__).with_name("host_probe.py")
#: The gust node's Dryden gust and stick seed in every run.
SEED = 4
#: ROS log lines: severity, wall time (s since the epoch), node, message.
LOG_FORMAT = "[{severity}] [{time}] [{name}]: {message}"
_LOG_LINE = re.compile(r"^\[(\w+)\] \[(\d+\.\d+)\] \[([\w.]+)\]: (.*)$")


class HostGraphError(RuntimeError):
    """A run across the hosts did not do what was waited for (the processes' output tails in
    the message)."""


@dataclass
class LogLine:
    """One ROS log line of a node process: wall time (s since the epoch) and text."""

    severity: str
    time: float
    text: str


@dataclass
class Flight:
    """What one run across the hosts left: the probe's record and each process's log."""

    states: dict[int, list[float]]
    received: int
    arrival: dict[int, float]
    plant: dict[str, str]
    diagnostics: dict[str, dict[str, str]]
    logs: dict[str, list[LogLine]] = field(default_factory=dict)

    def steps_per_second(self) -> float:
        """Distinct steps per wall second between the first and the last state's arrival."""
        times = sorted(self.arrival.values())
        return (len(times) - 1) / (times[-1] - times[0])

    def log(self, role: str, pattern: str) -> list[LogLine]:
        """The ``role`` process's log lines that contain ``pattern``."""
        return [line for line in self.logs.get(role, []) if pattern in line.text]


class HostGraph:
    """The graph's processes on the test hosts: probe (plant host), SAS, gust node, plant.

    ``transports``: Fast DDS's built-in transports (``FASTDDS_BUILTIN_TRANSPORTS``; None:
    its default, shared memory and UDPv4, as processes on one real host use them).
    ``static_peers``: every host's address in ``ROS_STATIC_PEERS`` (discovery by unicast to
    them, for networks that filter multicast).

    Every process writes its output to a file in ``directory``; ``close`` stops them all
    (SIGINT, then SIGKILL after 5 s) and reads their logs.
    """

    def __init__(self, net: TestNetwork, directory: Path, domain: int,
                 transports: str | None = "UDPv4", static_peers: bool = False) -> None:
        self.net, self.directory = net, directory
        self.env = {**os.environ, "ROS_DOMAIN_ID": str(domain),
                    "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET", "PYTHONPATH": str(REPO),
                    "RCUTILS_CONSOLE_OUTPUT_FORMAT": LOG_FORMAT}
        self.env.pop("ROS_STATIC_PEERS", None)
        self.env.pop("FASTDDS_BUILTIN_TRANSPORTS", None)
        if transports is not None:
            self.env["FASTDDS_BUILTIN_TRANSPORTS"] = transports
        if static_peers:
            self.env["ROS_STATIC_PEERS"] = ";".join(net.addresses.values())
        self.procs: dict[str, subprocess.Popen] = {}
        self.output = directory / "probe.json"
        self._sas: tuple[str, ...] = ()

    def _start(self, name: str, role: str, argv: list[str]) -> None:
        with (self.directory / f"{name}.log").open("a") as out:
            self.procs[name] = subprocess.Popen(self.net.argv(role, argv), env=self.env,
                                                cwd=REPO, stdout=out, stderr=subprocess.STDOUT)

    def start_peers(self, timeout: float, sas: tuple[str, ...] = (),
                    gust: tuple[str, ...] = ()) -> None:
        """Start the probe, the SAS and the gust node; return once the SAS is matched to the
        gust node's commands and both report on /diagnostics through the links."""
        self._start("probe", "plant", [sys.executable, str(PROBE), "--output",
                                       str(self.output), "--timeout", str(timeout)])
        self._sas = sas
        self._start("sas", "sas", ros_argv(["-m", "fsw_sas.sas_node"], sas))
        self._start("gust", "gust", ros_argv(["-m", "fsw_gust.gust_node"],
                                         ("gust_type:=dryden", f"seed:={SEED}", *gust)))
        self.wait(lambda: int(self.last_diagnostics().get("fsw_sas", {}).get(
            "command_publishers", 0)) >= 1 and "fsw_gust" in self.last_diagnostics(), 60.0,
            "the SAS and the gust node did not report across the links")

    def start_plant(self, *params: str) -> None:
        """Start the plant (duration, mode ... as ``NAME:=VALUE``); it waits for the SAS, the
        gust node and both /fsw/state subscribers (gust node, probe) before step 0."""
        self._start("plant", "plant", ros_argv(["-m", "fsw_plant.plant_node"], (
            "expect_gust:=true", "min_state_subscribers:=2", "exit_at_end:=false", *params)))

    def kill(self, name: str) -> None:
        """SIGKILL the ``name`` process (a crash) and wait for it."""
        self.procs[name].kill()
        self.procs[name].wait()

    def restart_sas(self) -> None:
        """A new SAS process on the SAS host, as ``start_peers`` started the first (its output
        follows the first's in sas.log)."""
        self._start("sas", "sas", ros_argv(["-m", "fsw_sas.sas_node"], self._sas))

    def probe_lines(self) -> list[str]:
        return (self.directory / "probe.log").read_text().splitlines()

    def last_diagnostics(self) -> dict[str, dict[str, str]]:
        """The last /diagnostics values of each node other than the plant, as probed."""
        last: dict[str, dict[str, str]] = {}
        for line in self.probe_lines():
            if line.startswith("diag "):
                _, node, values = line.split(" ", 2)
                last[node] = json.loads(values)
        return last

    def progress(self) -> int:
        """The last step the probe has reported (-1 before any)."""
        steps = [int(line.split()[1]) for line in self.probe_lines()
                 if line.startswith("state ")]
        return steps[-1] if steps else -1

    def wait(self, predicate: Callable[[], bool], timeout: float, what: str) -> None:
        """Poll ``predicate`` every 20 ms for at most ``timeout`` s; fail with the logs."""
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                raise HostGraphError(f"{what} within {timeout:g} s\n{self.tails()}")
            time.sleep(0.02)

    def finish(self, timeout: float, require_end: bool = True) -> Flight:
        """Wait for the probe to end (it ends when the plant reports that it finished, or at
        its own timeout); stop everything; the record. With ``require_end`` a probe that did
        not see the plant finish is an error; without, the record holds what arrived."""
        probe = self.procs["probe"]
        self.wait(lambda: probe.poll() is not None, timeout, "the probe did not end")
        if require_end and probe.returncode != 0:
            raise HostGraphError(f"the probe did not see the plant finish\n{self.tails()}")
        record = json.loads(self.output.read_text())
        states: dict[int, list[float]] = {}
        arrival: dict[int, float] = {}
        for t_ns, x, received in record["states"]:
            if t_ns in states:
                if states[t_ns] != x:
                    raise HostGraphError(f"state {t_ns} ns published twice, differently")
            else:
                states[t_ns], arrival[t_ns] = x, received
        diagnostics = self.last_diagnostics()
        return Flight(states, len(record["states"]), arrival, record["plant"], diagnostics,
                      self.close())

    def close(self) -> dict[str, list[LogLine]]:
        """Stop every process (SIGINT, SIGKILL after 5 s) and return their parsed logs."""
        for proc in self.procs.values():
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
        deadline = time.monotonic() + 5.0
        for proc in self.procs.values():
            try:
                proc.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=5.0)
        logs = {}
        for name in self.procs:
            lines = (self.directory / f"{name}.log").read_text().splitlines()
            logs[name] = [LogLine(m.group(1), float(m.group(2)), m.group(4))
                          for m in map(_LOG_LINE.match, lines) if m]
        return logs

    def tails(self) -> str:
        """The last lines of every process's output (for a failure message)."""
        return "\n".join(
            f"--- {name}:\n" + "\n".join(
                (self.directory / f"{name}.log").read_text().splitlines()[-12:])
            for name in self.procs)


def ros_argv(argv: list[str], params: tuple[str, ...]) -> list[str]:
    """``python ARGV --ros-args -p P ...``."""
    out = [sys.executable, *argv, "--ros-args"]
    for p in params:
        out += ["-p", p]
    return out


def offline_states(n: int) -> np.ndarray:
    """The offline sampled loop under the gust node's Dryden gust and stick (seed SEED):
    the states x_0..x_n the graph must reproduce bit for bit."""
    source = SignalSource(default_config(gust_type="dryden", seed=SEED))
    dt = 0.001
    gust = np.array([gust_from_si(source.gust(k * dt)) for k in range(n)])
    theta_c = np.array([source.command(k * dt) for k in range(n)])
    return sampled_loop(1000.0, True, design_law(1000.0), dt, n, gust_ft_s=gust,
                        theta_c=theta_c).x


@dataclass(frozen=True)
class Cut:
    """One cut of the SAS host's link: its length and the wall times of the cut and the
    restore (s since the epoch, as the ROS log lines)."""

    length: float
    cut: float
    restored: float


def cut_sas(network: TestNetwork, lengths: tuple[float, ...], settle: float) -> list[Cut]:
    """Cut the SAS host's link for each of ``lengths`` s, ``settle`` s apart."""
    cuts = []
    for length in lengths:
        cut = time.time()
        network.cut("sas")
        time.sleep(length)
        restored = time.time()
        network.restore("sas")
        cuts.append(Cut(length, cut, restored))
        time.sleep(settle)
    return cuts


def detection_and_resume(flight: Flight, cuts: list[Cut],
                          engaged_text: str) -> list[tuple[float, float, float]]:
    """(length, watchdog engaged after the cut, loop resumed after the restore), s, from the
    plant's log lines."""
    engaged_lines = flight.log("plant", engaged_text)
    backs = flight.log("plant", "surfaces back")
    out = []
    for c in cuts:
        length, cut, restored = c.length, c.cut, c.restored
        engaged = [f.time for f in engaged_lines if cut <= f.time <= restored]
        if not engaged:
            raise HostGraphError(f"no watchdog during the {length:g} s cut")
        resumed = [b.time for b in backs if b.time >= restored]
        if not resumed:
            raise HostGraphError(f"the loop did not resume after the {length:g} s cut")
        out.append((length, engaged[0] - cut, resumed[0] - restored))
    return out
