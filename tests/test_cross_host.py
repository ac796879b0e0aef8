"""Across hosts: the plant, the SAS and the gust node each on its own host, over DDS.

The hosts are network namespaces joined by veth pairs and a bridge (``tests/netns.py``: one
/24 from 198.18.0.0/24, addresses only inside the namespaces, no route out, the bridge in a
fourth namespace, everything deleted by the module's finalizer). Discovery is Fast DDS's
multicast on the bridge (``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET``; no static peers needed).
The processes are run by ``tests/host_graph.py``: namespaces on one machine share
``/dev/shm``, real hosts do not, so Fast DDS's built-in transports are limited to UDPv4, and
the plant host's packet counters show that every step crossed the links. Every process uses
the packaged Fast DDS profile (``fsw_plant/data/fastdds_profile.xml``, as the node lifecycle
applies it). An observer on the plant host (``tests/host_probe.py``) receives every state and
the plant's diagnostics; the SAS and the gust node report theirs on /diagnostics across the
links. The plant starts once the SAS reports that it is matched to the gust node's commands
(a SAS that has not yet discovered a command publisher answers with theta_c = 0).

- Lockstep on a clean link and with 5 % and 20 % of the packets on every link dropped
  (nftables on each host's output): every step arrives once, the states equal the offline
  sampled loop bit for bit, and the steps/s of each condition are printed.
- Realtime at 200 Hz with 5 % loss: missed and late samples, failsafe engagements and the
  measurement-to-surface latency are printed.
- The SAS host's link cut at the switch (``ip link set ... down``): realtime at 100 Hz for
  0.5 s (shorter than the 2 s participant lease): the plant's watchdog engages within
  ``watchdog_steps`` ticks (bound checked) and the loop resumes once the link is back;
  lockstep for 1 s and 3 s (longer than the lease: the peers drop each other and rediscover):
  lockstep timeout within its bound, resume, no step lost, bit-identical through the 1 s cut.
  Detection and resume times are printed.

Not injected here: delay (5 ms +- 2 ms) and reordering. They need the netem qdisc, which this
kernel does not have ("qdisc kind is unknown"); the only shaping qdiscs it has, tbf and htb,
cap the rate and delay a packet only while the traffic exceeds it (no fixed delay, no
reordering), and no tc classifier is available for an EDT/BPF delay (docs/hosts.md).
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy")

from host_graph import (
    ROLES,
    HostGraph,
    cut_sas,
    detection_and_resume,
    offline_states,
)
from netns import (
    MULTICAST_TABLE,
    TestNetwork,
    made_network,
    namespaces_unavailable,
    nftables_unavailable,
)

#: Lockstep steps per loss condition (dt = 1 ms).
LOCKSTEP_STEPS = {0: 2000, 5: 2000, 20: 1000}
#: Scheduling slack on the watchdog bounds, s: on the shared 2-core machine a sleeping thread
#: has been measured waking up to 0.1-0.25 s late under load (bench_graph's sleep loop).
SLACK = 0.15


@pytest.fixture(scope="module")
def network() -> Iterator[TestNetwork]:
    """The three test hosts on one bridge; deleted afterwards, whatever happened."""
    reason = namespaces_unavailable()
    if reason is not None:
        pytest.skip(f"cannot make network namespaces as test hosts: {reason}")
    with made_network(ROLES) as net:
        yield net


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


@pytest.fixture
def graph(network: TestNetwork, tmp_path: Path, ros_domain: int) -> Iterator[HostGraph]:
    """A ``HostGraph`` on the test hosts; every process is stopped afterwards."""
    hosts = HostGraph(network, tmp_path, ros_domain)
    try:
        yield hosts
    finally:
        hosts.close()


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


def test_lockstep_with_static_peers_and_no_multicast(lossy, tmp_path, ros_domain, capsys):
    """A network that filters multicast: every multicast packet the hosts send is dropped,
    discovery goes by unicast to ``ROS_STATIC_PEERS``; the loop is the offline loop's."""
    n = 1000
    lossy.block_multicast(True)
    graph = HostGraph(lossy, tmp_path, ros_domain, static_peers=True)
    try:
        graph.start_peers(timeout=120.0)
        graph.start_plant(f"duration:={n * 0.001}")
        flight = graph.finish(timeout=120.0)
        multicast = lossy.dropped(MULTICAST_TABLE)
    finally:
        graph.close()
        lossy.block_multicast(False)
    assert multicast > 0, "no multicast was sent: the block tested nothing"
    x = np.array([flight.states[t] for t in sorted(flight.states)])
    assert len(x) == n + 1 and np.array_equal(x, offline_states(n))
    with capsys.disabled():
        print(f"\nlockstep across 3 hosts, multicast dropped, ROS_STATIC_PEERS: {n} steps, "
              f"{flight.steps_per_second():.0f} steps/s, bit-identical to the offline loop; "
              f"{multicast} multicast packets dropped")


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
    # A lost sample waits for its repair, two ticks or more: lost measurements and surfaces
    # miss ticks, and their answers come late. A late answer is one whose tick was flown
    # without it, so at most one per missed tick.
    assert 0 < late <= missed < ticks, (late, missed)
    with capsys.disabled():
        print(f"\nrealtime {1 / dt:.0f} Hz across 3 hosts, {loss} % loss on every link: "
              f"{ticks} ticks, {missed} missed ({100 * missed / ticks:.1f} %), {late} late, "
              f"failsafe engaged {v['failsafe_recoveries']} times (watchdog 3 ticks); "
              f"measurement-to-surface latency median "
              f"{float(v['latency_median_s']) * 1e3:.2f} ms, p99 "
              f"{float(v['latency_p99_s']) * 1e3:.1f} ms, max "
              f"{float(v['latency_max_s']) * 1e3:.0f} ms; {lossy.dropped()} packets dropped")


@pytest.mark.serial
def test_realtime_link_cut_watchdog_engages_and_loop_resumes(network, graph, capsys):
    """100 Hz on a clean link, the SAS host's link cut for 0.5 s (within the 2 s participant
    lease: the peers keep their matches, the plant's writers keep the SAS's backlog): the
    watchdog engages within ``watchdog_steps`` ticks and the loop resumes when the link is back.

    The airframe diverges in pitch without its SAS (a real root at +7.3/s): held surfaces
    depart it about 1 s into a cut and the plant would stop integrating. The departure bounds
    are widened (to the largest the parameters take) so that the plant flies the (linear)
    model through the cut and the resume: the test is about the network's detection and
    recovery, not the airframe's."""
    dt, seconds, watchdog = 0.01, 6.0, 3
    graph.start_peers(timeout=120.0, sas=(f"dt:={dt}",), gust=(f"dt:={dt}",))
    graph.start_plant("mode:=realtime", f"dt:={dt}", f"duration:={seconds}",
                      f"watchdog_steps:={watchdog}", "departure.alpha:=1e6",
                      "departure.q:=1e6", "departure.z_t:=1e6")
    graph.wait(lambda: graph.progress() >= 199, 60.0, "the realtime loop did not start")
    cuts = cut_sas(network, (0.5,), settle=1.5)
    flight = graph.finish(timeout=60.0)
    assert int(flight.plant["step"]) == round(seconds / dt), flight.plant["departed"]
    ((length, detected, back),) = detection_and_resume(flight, cuts, "SAS silent")
    # The watchdog's bound: watchdog_steps ticks without surfaces, counted from the last tick
    # whose surfaces came in before the cut, plus the scheduling of a loaded machine.
    bound = (watchdog + 1) * dt
    assert detected <= bound + SLACK, detected
    # Linux re-resolves the peers' addresses after the carrier loss (up to its 1 s ARP retry
    # when the SAS kept sending during the cut), then the heartbeats repair the backlog.
    assert back < 1.5, back
    with capsys.disabled():
        print(f"\nrealtime {1 / dt:.0f} Hz across 3 hosts, the SAS host's link cut for "
              f"{length:g} s: failsafe {detected * 1e3:.0f} ms after the cut (bound "
              f"{bound * 1e3:.0f} ms), loop resumed {back * 1e3:.0f} ms after the link "
              f"came back; {flight.plant['missed_samples']} missed, "
              f"{flight.plant['late_samples']} late in all")


@pytest.mark.serial
def test_lockstep_link_cut_watchdog_engages_and_loop_resumes(network, graph, capsys):
    """Lockstep, the SAS host's link cut for 1 s (within the lease) and for 3 s (beyond it:
    the peers drop each other, 2 s into the cut, and rediscover when the link is back). The
    plant does not advance without the SAS: lockstep timeout (0.2 s) and failsafe during each
    cut, the loop resumes when the link is back, and no step is lost."""
    n, timeout = 3000, 0.2
    graph.start_peers(timeout=120.0)
    graph.start_plant(f"duration:={n * 0.001}", f"lockstep_timeout:={timeout}")
    graph.wait(lambda: graph.progress() >= 499, 60.0, "the lockstep loop did not start")
    cuts = cut_sas(network, (1.0, 3.0), settle=1.0)
    flight = graph.finish(timeout=120.0)
    k = np.array(sorted(flight.states)) // 1_000_000
    assert np.array_equal(k, np.arange(n + 1)), f"{len(k)} distinct states of {n + 1}"
    times = detection_and_resume(flight, cuts, "lockstep timeout: no surfaces")
    x = np.array([flight.states[t] for t in sorted(flight.states)])
    differ = np.nonzero(np.any(x != offline_states(n), axis=1))[0]
    # The step in flight at each cut: the one the plant's lockstep timeouts name.
    stuck = [min(int(m.group(1)) for m in (re.search(r"\(step (\d+)\)", line.text)
                                           for line in flight.log("plant", "lockstep timeout")
                                           if c.cut <= line.time <= c.restored) if m)
             for c in cuts]
    # Through the cut within the lease the flight is the offline loop's: every sample was
    # repaired. Beyond the lease the SAS drops the gust node (and the plant) for dead; it
    # answers the step in flight with theta_c = 0 when that step reaches it before the gust
    # node is rediscovered, as it does for a dead gust node.
    first_off = int(k[differ[0]]) if differ.size else n + 1
    assert first_off > stuck[1], (first_off, stuck)
    # The watchdog timer ticks every min(0.05, lockstep_timeout / 4) s, and the second tick
    # past the deadline declares the timeout (fsw_plant.plant_lockstep).
    bound = timeout + 2 * min(0.05, timeout / 4)
    for length, detected, back in times:
        assert detected <= bound + SLACK, (length, detected)
        assert back < 3.0, (length, back)
    with capsys.disabled():
        print("\nlockstep across 3 hosts, the SAS host's link cut: " + "; ".join(
            f"{length:g} s: lockstep timeout {detected * 1e3:.0f} ms after the cut (bound "
            f"{bound * 1e3:.0f} ms), loop resumed {back * 1e3:.0f} ms after the link "
            f"came back" for length, detected, back in times)
            + f"; {n} steps, none lost; bit-identical to the offline loop through the 1 s cut"
            + (" and the 3 s cut" if differ.size == 0 else
               f", off it from step {first_off} (step {stuck[1]} was in flight at the 3 s cut; "
               f"SAS command losses {flight.diagnostics['fsw_sas']['command_losses']}, plant "
               f"gust losses {flight.plant['gust_losses']})"))
