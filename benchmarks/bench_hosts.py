"""Across hosts: the graph on namespaced test hosts, per Fast DDS profile and link condition.

    sudo python benchmarks/bench_hosts.py [--steps 2000] [--loss 0,5,20] [--repeats 1]
        [--budget 60] [--realtime-seconds 10] [--rates 100,200] [--realtime-loss 5]
        [--profiles packaged,defaults] [--sections lockstep,realtime,cut]

Needs root (network namespaces, tests/netns.py) and nftables for the loss. The plant, the
SAS and the gust node run one per host as in tests/test_cross_host.py (tests/host_graph.py:
Dryden gust and stick, the rigid design-point SAS on the flexible plant, an observer on the
plant host). Prints:

- lockstep steps/s on one host (the three node processes in one namespace, Fast DDS's default
  transports: shared memory) and across three hosts (UDPv4 over the veth links) with each
  ``--loss`` % of the packets dropped on every link, for each profile: ``packaged``
  (fsw_plant/data/fastdds_profile.xml), ``defaults`` (Fast DDS's built-in defaults) or the
  path of any Fast DDS XML profile. A run that has not finished after ``--budget`` s of wall
  time is cut short and its rate is taken over the steps flown (marked ``*``); whether the
  states equal the offline loop is checked on those steps;
- realtime at each of ``--rates`` Hz for ``--realtime-seconds`` s with ``--realtime-loss`` %:
  missed and late samples, failsafe engagements, measurement-to-surface latency;
- the SAS host's link cut for 1 s in realtime at 100 Hz on a clean link, with the kernel's
  address resolution (ARP) as it is and with permanent neighbour entries: watchdog
  engagement and resume times (``--repeats`` runs each).

Each table is printed as soon as its runs are done.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from host_graph import (
    Flight,
    HostGraph,
    HostGraphError,
    cut_sas,
    detection_and_resume,
    offline_states,
)
from netns import TestNetwork, namespaces_unavailable, nftables_unavailable

from fsw_plant.contract.runtime import DDS_PROFILE_VARIABLE, dds_profile

DOMAIN = 17


class OneHost(TestNetwork):
    """Every role on one namespaced host: the processes talk over its loopback."""

    __test__ = False

    def __init__(self, tag: str) -> None:
        super().__init__(("plant",), tag=tag)

    def argv(self, role: str, argv: list[str]) -> list[str]:
        return super().argv("plant", argv)


def profile_file(name: str) -> str:
    """The value of FASTRTPS_DEFAULT_PROFILES_FILE for a ``--profiles`` entry ('' = Fast DDS's
    defaults)."""
    return {"packaged": dds_profile(), "defaults": ""}.get(name, name)


def lockstep(net: TestNetwork, directory: Path, steps: int, budget: float,
             transports: str | None) -> tuple[float, bool, bool]:
    """(steps/s, finished within the budget, states equal to the offline loop); one line on
    stderr with the run's republished steps and lockstep timeouts."""
    graph = HostGraph(net, directory, DOMAIN, transports=transports)
    try:
        # The probe ends at the plant's finish or after its timeout (start-up included).
        graph.start_peers(timeout=budget + 30.0)
        graph.start_plant(f"duration:={steps * 0.001}")
        flight = graph.finish(timeout=budget + 60.0, require_end=False)
    finally:
        graph.close()
    rate = flight.steps_per_second() if len(flight.states) > 1 else 0.0
    print(f"  {len(flight.states) - 1} steps, {rate:.0f} steps/s, "
          f"{flight.received - len(flight.states)} republished, lockstep timeouts "
          f"{flight.plant.get('lockstep_timeouts')}", file=sys.stderr, flush=True)
    return rate, flight.plant.get("finished") == "True", identical(flight)


def identical(flight: Flight) -> bool:
    """Whether the states flown equal the offline loop's, bit for bit."""
    stamps = sorted(flight.states)
    if not stamps:
        return False
    n = stamps[-1] // 1_000_000
    if stamps != [k * 1_000_000 for k in range(n + 1)]:
        return False
    x = np.array([flight.states[t] for t in stamps])
    return bool(np.array_equal(x, offline_states(n)))


def realtime(net: TestNetwork, directory: Path, rate: float, seconds: float) -> Flight:
    """One realtime run at ``rate`` Hz for ``seconds`` s."""
    dt = 1.0 / rate
    graph = HostGraph(net, directory, DOMAIN)
    try:
        graph.start_peers(timeout=seconds + 120.0, sas=(f"dt:={dt}",), gust=(f"dt:={dt}",))
        graph.start_plant("mode:=realtime", f"dt:={dt}", f"duration:={seconds}")
        return graph.finish(timeout=seconds + 120.0)
    finally:
        graph.close()


def cut(net: TestNetwork, directory: Path) -> tuple[float, float]:
    """(watchdog engaged after the cut, loop resumed after the restore), s: realtime 100 Hz,
    the SAS host's link cut for 1 s (departure bounds widened: the airframe diverges without
    its SAS)."""
    graph = HostGraph(net, directory, DOMAIN)
    try:
        graph.start_peers(timeout=120.0, sas=("dt:=0.01",), gust=("dt:=0.01",))
        graph.start_plant("mode:=realtime", "dt:=0.01", "duration:=7.0", "departure.alpha:=1e6",
                          "departure.q:=1e6", "departure.z_t:=1e6")
        graph.wait(lambda: graph.progress() >= 199, 60.0, "the realtime loop did not start")
        cuts = cut_sas(net, (1.0,), settle=1.0)
        flight = graph.finish(timeout=60.0)
    finally:
        graph.close()
    ((_, detected, back),) = detection_and_resume(flight, cuts, "SAS silent")
    return detected, back


def lockstep_section(args: argparse.Namespace, hosts: TestNetwork, one: TestNetwork,
                     directory: Path) -> None:
    losses = [int(v) for v in args.loss.split(",")]
    rows = []
    for name in args.profiles.split(","):
        os.environ[DDS_PROFILE_VARIABLE] = profile_file(name)
        row = [name]
        for loss in [None, *losses]:
            runs = []
            for r in range(args.repeats):
                where = "one host" if loss is None else f"3 hosts, {loss} % loss"
                print(f"lockstep {name}, {where}: run {r + 1}", file=sys.stderr, flush=True)
                hosts.set_loss(loss or 0)
                runs.append(lockstep(one if loss is None else hosts, directory, args.steps,
                                     args.budget, None if loss is None else "UDPv4"))
            rate = statistics.median(run[0] for run in runs)
            mark = "" if all(run[1] for run in runs) else "*"
            same = "=" if all(run[2] for run in runs) else "!"
            row.append(f"{rate:7.1f}{mark}{same}")
        rows.append(row)
    hosts.set_loss(0)
    os.environ[DDS_PROFILE_VARIABLE] = dds_profile()
    print(f"\nlockstep, {args.steps} steps of 1 ms, steps/s (median of {args.repeats}; "
          f"* = cut short at {args.budget:g} s, rate over the steps flown; = bit-identical "
          f"to the offline loop, ! not)")
    head = ["profile", "one host", *(f"3 hosts {loss} %" for loss in losses)]
    print("  " + " ".join(f"{h:>14s}" for h in head))
    for row in rows:
        print("  " + " ".join(f"{c:>14s}" for c in row), flush=True)


def realtime_section(args: argparse.Namespace, hosts: TestNetwork, directory: Path) -> None:
    hosts.set_loss(args.realtime_loss)
    print(f"\nrealtime, 3 hosts, {args.realtime_loss} % loss on every link, "
          f"{args.realtime_seconds:g} s, packaged profile")
    print(f"  {'rate':>6s} {'ticks':>6s} {'missed':>7s} {'late':>6s} {'failsafe':>9s} "
          f"{'latency median':>15s} {'p99':>8s} {'max':>8s}", flush=True)
    for rate in (float(v) for v in args.rates.split(",")):
        print(f"realtime {rate:g} Hz", file=sys.stderr, flush=True)
        v = realtime(hosts, directory, rate, args.realtime_seconds).plant
        print(f"  {rate:4.0f}Hz {v['step']:>6s} {v['missed_samples']:>7s} "
              f"{v['late_samples']:>6s} {v['failsafe_recoveries']:>9s} "
              f"{float(v['latency_median_s']) * 1e3:12.2f} ms "
              f"{float(v['latency_p99_s']) * 1e3:5.1f} ms "
              f"{float(v['latency_max_s']) * 1e3:5.0f} ms", flush=True)
    hosts.set_loss(0)


def cut_section(args: argparse.Namespace, hosts: TestNetwork, directory: Path) -> None:
    print("\nSAS host's link cut for 1 s, realtime 100 Hz, clean link (watchdog 3 ticks)",
          flush=True)
    for name in ("kernel ARP", "permanent neighbours"):
        if name == "permanent neighbours":
            hosts.pin_neighbours()
        for r in range(args.repeats):
            print(f"link cut, {name}: run {r + 1}", file=sys.stderr, flush=True)
            try:
                detected, back = cut(hosts, directory)
            except HostGraphError as err:
                print(f"  {name:22s} {str(err).splitlines()[0]}", flush=True)
                continue
            print(f"  {name:22s} failsafe {detected * 1e3:4.0f} ms after the cut, loop "
                  f"resumed {back * 1e3:4.0f} ms after the link came back", flush=True)


def main() -> int:
    p = argparse.ArgumentParser(description="graph across namespaced test hosts")
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--loss", default="0,5,20", help="comma-separated %% per link")
    p.add_argument("--repeats", type=int, default=1)
    p.add_argument("--budget", type=float, default=60.0, help="s wall per lockstep run")
    p.add_argument("--realtime-seconds", type=float, default=10.0)
    p.add_argument("--rates", default="100,200", help="comma-separated Hz")
    p.add_argument("--realtime-loss", type=int, default=5)
    p.add_argument("--profiles", default="packaged,defaults")
    p.add_argument("--sections", default="lockstep,realtime,cut")
    args = p.parse_args()
    sections = set(args.sections.split(","))
    if args.steps < 1 or args.repeats < 1 or args.budget <= 0 or args.realtime_seconds <= 0:
        p.error("--steps, --repeats, --budget and --realtime-seconds must be positive")
    if not sections <= {"lockstep", "realtime", "cut"}:
        p.error("--sections: lockstep, realtime, cut")
    reason = namespaces_unavailable() or nftables_unavailable()
    if reason is not None:
        print(f"bench_hosts: {reason}", file=sys.stderr)
        return 2
    tag = f"fswb{os.getpid()}"
    hosts, one = TestNetwork(("plant", "sas", "gust"), tag=tag), OneHost(f"{tag}x")
    with tempfile.TemporaryDirectory() as tmp:
        try:
            hosts.create()
            one.create()
            if "lockstep" in sections:
                lockstep_section(args, hosts, one, Path(tmp))
            if "realtime" in sections:
                realtime_section(args, hosts, Path(tmp))
            if "cut" in sections:
                cut_section(args, hosts, Path(tmp))
        finally:
            hosts.delete()
            one.delete()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
