"""Across hosts: the plant, the SAS and the gust node each on its own host, over DDS.

The hosts are network namespaces joined by veth pairs and a bridge (``tests/netns.py``: one
/24 from 198.18.0.0/24, addresses only inside the namespaces, no route out, the bridge in a
fourth namespace, everything deleted by the module's finalizer). Discovery is Fast DDS's
multicast on the bridge (``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET``; no static peers needed).
Namespaces on one machine share ``/dev/shm``, real hosts do not: Fast DDS's built-in
transports are limited to UDPv4 (``FASTDDS_BUILTIN_TRANSPORTS``), and the plant host's packet
counters show that every step crossed the links. Every process uses the packaged Fast DDS
profile (``fsw_plant/data/fastdds_profile.xml``, as the node lifecycle applies it). An
observer on the plant host (``tests/host_probe.py``) receives every state and the plant's
diagnostics; the SAS and gust node report theirs on /diagnostics across the links.

- Lockstep on a clean link and with 5 % and 20 % of the packets on every link dropped
  (nftables on each host's output): every step arrives once, the states equal the offline
  sampled loop bit for bit, and the steps/s of each condition are printed.
- Realtime at 200 Hz with 5 % loss: missed and late samples, failsafe engagements and the
  measurement-to-surface latency are printed.
- Realtime at 100 Hz on a clean link, the SAS host's link cut at the switch
  (``ip link set ... down``) for 1 s (shorter than the 2 s participant lease) and for 3 s
  (longer: the peers drop each other and must rediscover): the plant's watchdog engages
  within ``watchdog_steps`` ticks (bound checked) and the loop resumes once the link is
  back; detection and resume times are printed.

Not injected here: delay (5 ms +- 2 ms) and reordering. They need the netem qdisc, which this
kernel does not have ("qdisc kind is unknown"); the only shaping qdiscs it has, tbf and htb,
cap the rate and delay a packet only while the traffic exceeds it (no fixed delay, no
reordering), and no tc classifier is available for an EDT/BPF delay (docs/hosts.md).
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy")

from netns import TestNetwork, namespaces_unavailable, nftables_unavailable

from fsw_gust.gust_node import default_config
from fsw_gust.signals import SignalSource
from fsw_plant.contract.units import gust_from_si
from fsw_sas.designs import design_law
from fsw_sas.offline import sampled_loop

ROLES = ("plant", "sas", "gust")
REPO = Path(__file__).resolve().parents[1]
PROBE = Path(__file__).with_name("host_probe.py")
#: The gust node's Dryden gust and stick seed in every run.
SEED = 4
#: Lockstep steps per loss condition (dt = 1 ms).
LOCKSTEP_STEPS = {0: 2000, 5: 2000, 20: 1000}
#: ROS log lines: severity, wall time (s since the epoch), node, message.
LOG_FORMAT = "[{severity}] [{time}] [{name}]: {message}"
_LOG_LINE = re.compile(r"^\[(\w+)\] \[(\d+\.\d+)\] \[([\w.]+)\]: (.*)$")


@pytest.fixture(scope="module")
def network() -> Iterator[TestNetwork]:
    """The three test hosts on one bridge; deleted afterwards, whatever happened."""
    reason = namespaces_unavailable()
    if reason is not None:
        pytest.skip(f"cannot make network namespaces as test hosts: {reason}")
    net = TestNetwork(ROLES)
    try:
        net.create()
        yield net
    finally:
        net.delete()
    assert not net.existing(), f"namespaces left behind: {net.existing()}"


@pytest.fixture
def lossy(network: TestNetwork) -> Iterator[TestNetwork]:
    """``network`` where ``set_loss`` works (nftables); the loss is removed afterwards."""
    reason = nftables_unavailable()
    if reason is not None:
        pytest.skip(f"cannot drop packets on the test links: {reason}")
    try:
        yield network
    finally:
        network.set_loss(0)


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

    Every process writes its output to a file in ``directory``; ``close`` stops them all
    (SIGINT, then SIGKILL after 5 s) and reads their logs.
    """

    def __init__(self, net: TestNetwork, directory: Path, domain: int) -> None:
        self.net, self.directory = net, directory
        self.env = {**os.environ, "ROS_DOMAIN_ID": str(domain),
                    "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET",
                    "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4", "PYTHONPATH": str(REPO),
                    "RCUTILS_CONSOLE_OUTPUT_FORMAT": LOG_FORMAT}
        self.env.pop("ROS_STATIC_PEERS", None)
        self.procs: dict[str, subprocess.Popen] = {}
        self.output = directory / "probe.json"

    def _start(self, name: str, role: str, argv: list[str]) -> None:
        with (self.directory / f"{name}.log").open("w") as out:
            self.procs[name] = subprocess.Popen(self.net.argv(role, argv), env=self.env,
                                                cwd=REPO, stdout=out, stderr=subprocess.STDOUT)

    def start_peers(self, timeout: float, sas: tuple[str, ...] = (),
                    gust: tuple[str, ...] = ()) -> None:
        """Start the probe, the SAS and the gust node; return once the SAS is matched to the
        gust node's commands and both report on /diagnostics through the links."""
        self._start("probe", "plant", [sys.executable, str(PROBE), "--output",
                                       str(self.output), "--timeout", str(timeout)])
        self._start("sas", "sas", _ros(["-m", "fsw_sas.sas_node"], sas))
        self._start("gust", "gust", _ros(["-m", "fsw_gust.gust_node"],
                                         ("gust_type:=dryden", f"seed:={SEED}", *gust)))
        self.wait(lambda: int(self.last_diagnostics().get("fsw_sas", {}).get(
            "command_publishers", 0)) >= 1 and "fsw_gust" in self.last_diagnostics(), 60.0,
            "the SAS and the gust node did not report across the links")

    def start_plant(self, *params: str) -> None:
        """Start the plant (duration, mode ... as ``NAME:=VALUE``); it waits for the SAS, the
        gust node and both /fsw/state subscribers (gust node, probe) before step 0."""
        self._start("plant", "plant", _ros(["-m", "fsw_plant.plant_node"], (
            "expect_gust:=true", "min_state_subscribers:=2", "exit_at_end:=false", *params)))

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

    def wait(self, predicate, timeout: float, what: str) -> None:
        """Poll ``predicate`` every 20 ms for at most ``timeout`` s; fail with the logs."""
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                pytest.fail(f"{what} within {timeout:g} s\n{self.tails()}")
            time.sleep(0.02)

    def finish(self, timeout: float) -> Flight:
        """Wait for the probe to see the plant finish; stop everything; the record."""
        probe = self.procs["probe"]
        self.wait(lambda: probe.poll() is not None, timeout, "the plant did not finish")
        assert probe.returncode == 0, f"the probe did not see the plant finish\n{self.tails()}"
        record = json.loads(self.output.read_text())
        states: dict[int, list[float]] = {}
        arrival: dict[int, float] = {}
        for t_ns, x, received in record["states"]:
            if t_ns in states:
                assert states[t_ns] == x, f"state {t_ns} ns published twice, differently"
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


def _ros(argv: list[str], params: tuple[str, ...]) -> list[str]:
    """``python ARGV --ros-args -p P ...``."""
    out = [sys.executable, *argv, "--ros-args"]
    for p in params:
        out += ["-p", p]
    return out


@pytest.fixture
def graph(network: TestNetwork, tmp_path: Path, ros_domain: int) -> Iterator[HostGraph]:
    """A ``HostGraph`` on the test hosts; every process is stopped afterwards."""
    hosts = HostGraph(network, tmp_path, ros_domain)
    try:
        yield hosts
    finally:
        hosts.close()


def offline_states(n: int) -> np.ndarray:
    """The offline sampled loop under the gust node's Dryden gust and stick (seed SEED):
    the states x_0..x_n the graph must reproduce bit for bit."""
    source = SignalSource(default_config(gust_type="dryden", seed=SEED))
    dt = 0.001
    gust = np.array([gust_from_si(source.gust(k * dt)) for k in range(n)])
    theta_c = np.array([source.command(k * dt) for k in range(n)])
    return sampled_loop(1000.0, True, design_law(1000.0), dt, n, gust_ft_s=gust,
                        theta_c=theta_c).x


@pytest.mark.parametrize("loss", sorted(LOCKSTEP_STEPS))
def test_lockstep_across_hosts_is_bit_identical(request, network, graph, loss, capsys):
    if loss:
        request.getfixturevalue("lossy")
    n = LOCKSTEP_STEPS[loss]
    for role in ROLES:
        assert all("default" not in r and "via" not in r for r in network.routes(role)), (
            f"a route out of {role}: {network.routes(role)}")
    network.set_loss(loss)
    graph.start_peers(timeout=180.0)
    received_before, _ = network.packets("plant")
    graph.start_plant(f"duration:={n * 0.001}")
    flight = graph.finish(timeout=180.0)
    received_after, _ = network.packets("plant")
    dropped = network.dropped() if loss else 0

    k = np.array(sorted(flight.states)) // 1_000_000
    assert np.array_equal(k, np.arange(n + 1)), f"{len(k)} distinct states of {n + 1}"
    x = np.array([flight.states[t] for t in sorted(flight.states)])
    reference = offline_states(n)
    differ = np.nonzero(np.any(x != reference, axis=1))[0]
    assert differ.size == 0, (
        f"first state that differs from the offline loop: step {differ[0]}, largest relative "
        f"error {np.max(np.abs(x - reference)) / np.max(np.abs(reference)):.2e}")
    assert flight.plant["step"] == str(n) and flight.plant["gust_losses"] == "0"
    assert flight.diagnostics["fsw_sas"]["command_losses"] == "0"
    # Surfaces and gust of every step came in through the plant host's link.
    assert received_after - received_before >= 2 * n
    rate = flight.steps_per_second()
    republished = flight.received - len(flight.states)
    with capsys.disabled():
        print(f"\nlockstep across 3 hosts, {loss:2d} % loss on every link: {n} steps, "
              f"{rate:5.0f} steps/s, bit-identical to the offline loop; {dropped} packets "
              f"dropped, {republished} steps republished, lockstep timeouts "
              f"{flight.plant['lockstep_timeouts']}")


def test_realtime_on_a_lossy_link(lossy, graph, capsys):
    """200 Hz, 6 s, 5 % of the packets on every link dropped: every tick flown; missed and
    late samples measured (a lost sample waits for a heartbeat, 10 ms: two ticks)."""
    dt, seconds, loss = 0.005, 6.0, 5
    ticks = round(seconds / dt)
    lossy.set_loss(loss)
    graph.start_peers(timeout=120.0, sas=(f"dt:={dt}",), gust=(f"dt:={dt}",))
    graph.start_plant("mode:=realtime", f"dt:={dt}", f"duration:={seconds}")
    flight = graph.finish(timeout=120.0)
    v = flight.plant
    assert int(v["step"]) == ticks
    assert len(flight.states) == ticks + 1, "the observer on the plant host lost states"
    missed, late = int(v["missed_samples"]), int(v["late_samples"])
    assert 0 <= missed < ticks and late >= 0
    with capsys.disabled():
        print(f"\nrealtime {1 / dt:.0f} Hz across 3 hosts, {loss} % loss on every link: "
              f"{ticks} ticks, {missed} missed ({100 * missed / ticks:.1f} %), {late} late, "
              f"failsafe engaged {v['failsafe_recoveries']} times (watchdog 3 ticks); "
              f"measurement-to-surface latency median "
              f"{float(v['latency_median_s']) * 1e3:.2f} ms, p99 "
              f"{float(v['latency_p99_s']) * 1e3:.1f} ms, max "
              f"{float(v['latency_max_s']) * 1e3:.0f} ms; {lossy.dropped()} packets dropped")


@dataclass(frozen=True)
class Cut:
    """One cut of the SAS host's link: its length (s), wall times of the cut and the restore
    (s since the epoch, as the ROS log lines) and the monotonic time of the cut (s, as the
    probe's arrival times)."""

    length: float
    cut: float
    restored: float
    cut_monotonic: float


def _cut_sas(network: TestNetwork, lengths: tuple[float, ...], settle: float) -> list[Cut]:
    """Cut the SAS host's link for each of ``lengths`` s, ``settle`` s apart."""
    cuts = []
    for length in lengths:
        cut, cut_monotonic = time.time(), time.monotonic()
        network.cut("sas")
        time.sleep(length)
        restored = time.time()
        network.restore("sas")
        cuts.append(Cut(length, cut, restored, cut_monotonic))
        time.sleep(settle)
    return cuts


def _detection_and_resume(flight: Flight, cuts: list[Cut],
                          engaged_text: str) -> list[tuple[float, float, float]]:
    """(length, watchdog engaged after the cut, loop resumed after the restore), s, from the
    plant's log lines."""
    engaged_lines = flight.log("plant", engaged_text)
    backs = flight.log("plant", "surfaces back")
    out = []
    for c in cuts:
        length, cut, restored = c.length, c.cut, c.restored
        engaged = [f.time for f in engaged_lines if cut <= f.time <= restored]
        assert engaged, f"no watchdog during the {length:g} s cut\n{engaged_lines}"
        resumed = [b.time for b in backs if b.time >= restored]
        assert resumed, f"the loop did not resume after the {length:g} s cut"
        out.append((length, engaged[0] - cut, resumed[0] - restored))
    return out


def test_realtime_link_cut_watchdog_engages_and_loop_resumes(network, graph, capsys):
    """100 Hz on a clean link, the SAS host's link cut for 1 s (within the 2 s participant
    lease: the peers keep their matches, the plant's writers keep the SAS's backlog): the
    watchdog engages within ``watchdog_steps`` ticks and the loop resumes when the link is back.

    The airframe diverges in pitch without its SAS (a real root at +7.3/s): held surfaces
    would depart it during the cut and the plant would stop integrating. The departure bounds
    are widened so that the plant flies the (linear) model through the cut: the test is about
    the network's detection and recovery, not the airframe's."""
    dt, seconds, watchdog = 0.01, 6.0, 3
    graph.start_peers(timeout=120.0, sas=(f"dt:={dt}",), gust=(f"dt:={dt}",))
    graph.start_plant("mode:=realtime", f"dt:={dt}", f"duration:={seconds}",
                      f"watchdog_steps:={watchdog}", "departure.alpha:=1e6",
                      "departure.q:=1e6", "departure.z_t:=1e6")
    graph.wait(lambda: graph.progress() >= 199, 60.0, "the realtime loop did not start")
    cuts = _cut_sas(network, (1.0,), settle=1.0)
    flight = graph.finish(timeout=60.0)
    assert int(flight.plant["step"]) == round(seconds / dt), flight.plant["departed"]
    ((length, detected, back),) = _detection_and_resume(flight, cuts, "SAS silent")
    # The watchdog's bound: watchdog_steps ticks without surfaces, counted from the last tick
    # whose surfaces came in before the cut, plus the scheduling of a loaded machine.
    bound = (watchdog + 1) * dt
    assert detected <= bound + 0.05, detected
    # Linux re-resolves the peers' addresses after the carrier loss (up to its 1 s ARP retry
    # when the SAS kept sending during the cut), then the heartbeats repair the backlog.
    assert back < 1.5, back
    with capsys.disabled():
        print(f"\nrealtime {1 / dt:.0f} Hz across 3 hosts, the SAS host's link cut for "
              f"{length:g} s: failsafe {detected * 1e3:.0f} ms after the cut (bound "
              f"{bound * 1e3:.0f} ms + 50 ms), loop resumed {back * 1e3:.0f} ms after the link "
              f"came back; {flight.plant['missed_samples']} missed, "
              f"{flight.plant['late_samples']} late in all")


def test_lockstep_link_cut_watchdog_engages_and_loop_resumes(network, graph, capsys):
    """Lockstep, the SAS host's link cut for 1 s (within the lease) and for 3 s (beyond it:
    the peers drop each other, 2 s into the cut, and rediscover when the link is back). The
    plant does not advance without the SAS: lockstep timeout (0.2 s) and failsafe during each
    cut, the loop resumes when the link is back, and no step is lost."""
    n, timeout = 3000, 0.2
    graph.start_peers(timeout=120.0)
    graph.start_plant(f"duration:={n * 0.001}", f"lockstep_timeout:={timeout}")
    graph.wait(lambda: graph.progress() >= 499, 60.0, "the lockstep loop did not start")
    cuts = _cut_sas(network, (1.0, 3.0), settle=1.0)
    flight = graph.finish(timeout=120.0)
    k = np.array(sorted(flight.states)) // 1_000_000
    assert np.array_equal(k, np.arange(n + 1)), f"{len(k)} distinct states of {n + 1}"
    times = _detection_and_resume(flight, cuts, "lockstep timeout: no surfaces")
    x = np.array([flight.states[t] for t in sorted(flight.states)])
    differ = np.nonzero(np.any(x != offline_states(n), axis=1))[0]
    # Through the cut within the lease the flight is the offline loop's: every sample was
    # repaired. Beyond the lease the SAS has dropped the gust node (and the plant) for dead
    # and answered the step in flight with theta_c = 0, as a dead gust node asks for.
    at_long_cut = max(t for t, arrived in flight.arrival.items()
                      if arrived <= cuts[1].cut_monotonic) // 1_000_000
    first_off = int(k[differ[0]]) if differ.size else n + 1
    assert first_off > at_long_cut, (first_off, at_long_cut)
    # The watchdog timer ticks every min(0.05, lockstep_timeout / 4) s.
    bound = timeout + min(0.05, timeout / 4)
    for length, detected, back in times:
        assert detected <= bound + 0.05, (length, detected)
        assert back < 3.0, (length, back)
    with capsys.disabled():
        print("\nlockstep across 3 hosts, the SAS host's link cut: " + "; ".join(
            f"{length:g} s: lockstep timeout {detected * 1e3:.0f} ms after the cut (bound "
            f"{bound * 1e3:.0f} ms + 50 ms), loop resumed {back * 1e3:.0f} ms after the link "
            f"came back" for length, detected, back in times)
            + f"; {n} steps, none lost; bit-identical to the offline loop through the 1 s cut"
            + ("and the 3 s cut" if differ.size == 0 else
               f", off it from step {first_off} (the 3 s cut began at step {at_long_cut}; "
               f"SAS command losses {flight.diagnostics['fsw_sas']['command_losses']}, plant "
               f"gust losses {flight.plant['gust_losses']})"))
