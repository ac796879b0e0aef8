"""``fsw-run``: start any subset of the graph, in one process (one executor) or one per node.

    fsw-run --nodes plant,sas --processes one --velocity 1000 --duration 3 --design flexible

With ``--processes per-node`` each node runs in its own child process (this script again,
one node each); SIGINT/SIGTERM are forwarded to the children, which are killed if they do
not exit. The process exits 0 when the plant reaches ``--duration`` or on SIGINT/SIGTERM.
``--bag PATH`` (one process) records the run with a ``BagRecorder`` in the same executor,
created first and subscribed to the sample topics at once; the bag is closed on exit.
"""

from __future__ import annotations

import argparse
import signal
import subprocess
import sys
from typing import TYPE_CHECKING

from fsw_bringup_scripts.cli import NODES
from fsw_plant.contract.runtime import EXECUTORS, run

if TYPE_CHECKING:
    from fsw_bringup_scripts.graph import GraphConfig

#: Wall time the recording process keeps spinning after the stop (last samples), s.
DRAIN_S = 0.2


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--nodes", default="plant,sas", help=f"comma list from {','.join(NODES)}")
    p.add_argument("--processes", choices=("one", "per-node"), default="one")
    p.add_argument("--executor", choices=EXECUTORS, default="events")
    p.add_argument("--velocity", type=float, default=1000.0, help="plant airspeed, ft/s")
    p.add_argument("--rigid", action="store_true", help="rigid 4-state plant")
    p.add_argument("--dt", type=float, default=0.001, help="sample time, s")
    p.add_argument("--duration", type=float, default=0.0, help="sim time, s (0 = forever)")
    p.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep")
    p.add_argument("--state-subscribers", type=int, default=0,
                   help="lockstep: the plant waits for this many /fsw/state subscribers "
                   "before step 0 (observers in other processes)")
    p.add_argument("--alpha0", type=float, default=0.0, help="initial alpha, rad")
    p.add_argument("--design", choices=("rigid", "flexible"), default="rigid",
                   help="SAS gains: design-point rigid (4 measurements) or flexible (6)")
    p.add_argument("--design-velocity", type=float, default=1000.0, help="ft/s")
    p.add_argument("--gust-pulse", type=float, default=0.0,
                   help="injector or gust node: one-sample vertical gust pulse at t = 0, ft/s")
    p.add_argument("--stick-noise", action="store_true",
                   help="gust node: add the pilot's Gauss-Markov stick noise to the command")
    p.add_argument("--seed", type=int, default=0, help="gust node: seed of the random signals")
    p.add_argument("--bag", default="",
                   help="one process only: record to this new bag (MCAP) with a recorder in "
                        "the same executor, subscribed to the sample topics from the start")
    p.add_argument("--graph", default="",
                   help="all nodes of the graph when this process runs only some of them "
                        "(default: --nodes); the plant waits for an injector in the graph")
    return p


def config_from(args: argparse.Namespace, graph: list[str]) -> GraphConfig:
    """The graph configuration of the parsed arguments (``graph``: every node of the run)."""
    from fsw_bringup_scripts.graph import GraphConfig
    from fsw_bringup_scripts.injector import pulse
    from fsw_plant.contract.units import gust_to_si
    from fsw_sas.designs import design_law

    flexible = not args.rigid
    x0 = [0.0] * (6 if flexible else 4)
    x0[1] = args.alpha0
    return GraphConfig(
        velocity_ft_s=args.velocity, flexible=flexible, dt=args.dt, duration=args.duration,
        mode=args.mode, initial_state=x0 if args.alpha0 else [],
        law=design_law(args.design_velocity, flexible=args.design == "flexible"),
        injection=pulse(args.gust_pulse) if "injector" in graph else None,
        gust_parameters={"gust_type": "sharp" if args.gust_pulse else "none",
                         "gust_amplitude": gust_to_si(args.gust_pulse),
                         "pulse_width": args.dt, "dt": args.dt,
                         "stick_noise": args.stick_noise,
                         "seed": args.seed} if "gust" in graph else {},
        min_state_subscribers=args.state_subscribers, executor=args.executor)


def _without(argv: list[str], options: tuple[str, ...]) -> list[str]:
    """``argv`` without the given options and their values (``--opt v`` or ``--opt=v``)."""
    out: list[str] = []
    skip = False
    for a in argv:
        if skip:
            skip = False
        elif a in options:
            skip = True
        elif not a.startswith(tuple(f"{o}=" for o in options)):
            out.append(a)
    return out


def run_per_node(nodes: list[str], argv: list[str]) -> int:
    """One child process per node; forwards SIGINT/SIGTERM; returns the worst exit code."""
    base = _without(argv, ("--nodes", "--processes", "--graph"))
    children = [subprocess.Popen([sys.executable, "-m", "fsw_bringup_scripts.run",
                                  "--nodes", node, "--graph", ",".join(nodes), *base])
                for node in nodes]

    def forward(signum, _frame) -> None:
        for child in children:
            if child.poll() is None:
                child.send_signal(signum)

    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, forward)
    try:
        plant = children[nodes.index("plant")] if "plant" in nodes else None
        if plant is not None:
            plant.wait()
            forward(signal.SIGTERM, None)
        for child in children:
            child.wait(timeout=None if plant is None else 10.0)
    finally:
        for child in children:
            if child.poll() is None:
                child.kill()
                child.wait()
    return max(abs(child.returncode) for child in children)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    args = parser().parse_args(argv)
    nodes = [n for n in args.nodes.split(",") if n]
    if args.processes == "per-node" and len(nodes) > 1:
        if args.bag:
            parser().error("--bag needs --processes one")
        return run_per_node(nodes, argv)
    # The graph is imported only now: --help and argument errors answer at once.
    from fsw_bringup_scripts.graph import make_factories
    from fsw_bringup_scripts.record import GRAPH_TOPICS, BagRecorder, open_writer

    config = config_from(args, args.graph.split(",") if args.graph else nodes)
    local: dict = {}
    factories = make_factories(config, tuple(nodes), local)

    def registered(factory):
        def make(ctx, stop):
            node = factory(ctx, stop)
            local[node.get_name()] = node
            return node
        return make

    if not args.bag:
        return run([registered(f) for f in factories], args.executor, args=[])
    writer = open_writer(args.bag)
    try:
        recorder = [lambda ctx, stop: BagRecorder(writer, expected_topics=GRAPH_TOPICS,
                                                  context=ctx)]
        return run(recorder + [registered(f) for f in factories], args.executor, args=[],
                   drain=DRAIN_S)
    finally:
        writer.close()


if __name__ == "__main__":
    raise SystemExit(main())
