"""``fsw-run``: start any subset of the graph, in one process (one executor) or one per node.

    fsw-run --nodes plant,sas --processes one --velocity 1000 --duration 3 --design flexible
    fsw-run --nodes plant,sas,gust --hardware x29 --duration 3

With ``--processes per-node`` each node runs in its own child process (this script again,
one node each); SIGINT/SIGTERM are forwarded to the children, which are killed if they do
not exit. ``--bag PATH`` (one process) records the run with a ``BagRecorder`` in the same
executor, created first and subscribed to the sample topics at once; the bag is closed on
exit, however the run ends. A run that SIGINT/SIGTERM stops before ``--duration`` says so in
one line on stderr (where the plant was), and its bag is marked partial in its metadata
(custom data ``partial``, which ``fsw-bag info`` prints). The gust node flies the pilot's
stick noise unless ``--no-stick-noise`` (its own default, so that fsw-run and the gust node
started with no arguments fly the same loop). ``--live`` starts ``fsw-live`` beside the graph,
in its own process, to watch the flight in Foxglove (docs/live.md), and stops it after.
``--hardware NAME`` flies the plant and the SAS on a hardware profile (``ideal``, the paper's
model, by default; docs/hardware.md): the SAS flies the design with the servo-model
compensation at the flight computer's frame.

Every value is checked before anything starts, with the nodes' own parameter rules and the
combinations (a design whose measurements the plant does not produce, a gust pulse without
a gust source, ...): a bad one is one line on stderr naming the option, exit code 2. Exit
code 0 when the plant reaches ``--duration`` or on SIGINT/SIGTERM (a run until stopped: the
signal is its normal end); 3 (``EXIT_DEPARTED``) when the aircraft departed before
``--duration`` (one line on stderr says where; the plant stops integrating and the run ends).
"""

from __future__ import annotations

import argparse
import signal
import subprocess
import sys
from typing import TYPE_CHECKING

from fsw_bringup_scripts.cli import (
    EXIT_DEPARTED,
    GUST_SOURCES,
    NODES,
    PARTIAL_KEY,
    SIGNALS,
    STOP_SIGNALS,
    OneLineArgumentParser,
    new_path,
    node_list,
    number,
    stoppable,
)
from fsw_bringup_scripts.live_child import LiveChildError, live_beside, without_live_options
from fsw_bringup_scripts.live_settings import DEFAULT_PORT
from fsw_plant.contract.runtime import EXECUTORS
from fsw_plant.hardware.profiles import PROFILES

if TYPE_CHECKING:
    from fsw_bringup_scripts.graph import GraphConfig

#: Wall time the recording process keeps spinning after the stop (last samples), s.
DRAIN_S = 0.2
#: The option that sets each node parameter fsw-run gives (for the one-line errors).
OPTION_OF = {"velocity_ft_s": "--velocity", "dt": "--dt", "pulse_width": "--dt",
             "duration": "--duration", "min_state_subscribers": "--state-subscribers",
             "initial_state": "--alpha0", "gust_amplitude": "--gust-pulse", "seed": "--seed",
             "sensor_seed": "--sensor-seed"}


def parser() -> argparse.ArgumentParser:
    p = OneLineArgumentParser(prog="fsw-run", description=__doc__.split("\n\n")[0])
    p.add_argument("--nodes", type=node_list, default=("plant", "sas"),
                   help=f"comma list from {','.join(NODES)} (default plant,sas)")
    p.add_argument("--processes", choices=("one", "per-node"), default="one")
    p.add_argument("--executor", choices=EXECUTORS, default="events")
    p.add_argument("--velocity", type=number(unit="ft/s"), default=1000.0,
                   help="plant airspeed, ft/s")
    p.add_argument("--rigid", action="store_true", help="rigid 4-state plant")
    p.add_argument("--hardware", choices=tuple(PROFILES), default="ideal",
                   help="hardware profile of the plant and the SAS (default ideal: the "
                   "paper's model; x29: servos, sensors, a 40 Hz flight computer)")
    p.add_argument("--sensor-seed", type=number(low=0, integer=True), default=0,
                   help="seed of the hardware profile's sensor noise")
    p.add_argument("--dt", type=number(above=0.0, unit="s"), default=0.001,
                   help="sample time, s")
    p.add_argument("--duration", type=number(low=0.0, unit="s"), default=0.0,
                   help="sim time, s (0 = forever)")
    p.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep")
    p.add_argument("--state-subscribers", type=number(low=0, integer=True), default=0,
                   help="lockstep: the plant waits for this many /fsw/state subscribers "
                   "before step 0 (observers in other processes)")
    p.add_argument("--alpha0", type=number(unit="rad"), default=0.0, help="initial alpha, rad")
    p.add_argument("--design", choices=("rigid", "flexible"), default="rigid",
                   help="SAS gains: design-point rigid (4 measurements) or flexible (6)")
    p.add_argument("--design-velocity", type=number(unit="ft/s"), default=1000.0,
                   help="ft/s")
    p.add_argument("--gust-pulse", type=number(unit="ft/s"), default=0.0,
                   help="injector or gust node: one-sample vertical gust pulse at t = 0, ft/s")
    p.add_argument("--stick-noise", action=argparse.BooleanOptionalAction, default=True,
                   help="gust node: add the pilot's Gauss-Markov stick noise to the command "
                        "(default: on, the gust node's own default)")
    p.add_argument("--seed", type=number(low=0, integer=True), default=0,
                   help="gust node: seed of the random signals")
    p.add_argument("--bag", type=new_path, default=None,
                   help="one process only: record to this new bag (MCAP) with a recorder in "
                        "the same executor, subscribed to the sample topics from the start")
    p.add_argument("--live", action="store_true",
                   help="start fsw-live beside the graph (its own process) to watch the flight "
                        "in Foxglove; it prints where to connect")
    p.add_argument("--live-port", type=number(0, 65535, integer=True), default=DEFAULT_PORT,
                   help=f"with --live: fsw-live's port (default {DEFAULT_PORT}; 0 picks one)")
    p.add_argument("--graph", type=node_list, default=None,
                   help="all nodes of the graph when this process runs only some of them "
                        "(default: --nodes); the plant waits for an injector in the graph")
    return p


def combination_problem(args: argparse.Namespace, graph: tuple[str, ...]) -> str:
    """Why the options cannot fly together ('' if they can), checked before any import of
    the graph: the graph holds --nodes, --bag needs one process, a pulse needs a gust source."""
    missing = [node for node in args.nodes if node not in graph]
    if missing:
        return f"argument --graph: must hold every node of --nodes; {missing[0]} is not in it"
    if args.bag is not None and args.processes == "per-node" and len(args.nodes) > 1:
        return "argument --bag: needs --processes one (the recorder shares the executor)"
    if args.gust_pulse and not set(graph) & set(GUST_SOURCES):
        return ("argument --gust-pulse: no gust source in the graph; add injector or gust "
                "to --nodes")
    return ""


def graph_problem(args: argparse.Namespace, config: GraphConfig, graph: tuple[str, ...]) -> str:
    """Why ``config`` cannot fly ('' if it can): a value the nodes' parameter specs refuse (named
    by its option), or a design flown through measurements the plant does not produce."""
    from fsw_bringup_scripts.graph import parameter_problems
    from fsw_plant.linear_model import linear_model
    from fsw_plant.plant_params import timing_problem

    if config.hardware != "ideal" and timing_problem(config.hardware, config.dt):
        return (f"argument --dt: {config.dt:g} s does not fit hardware {config.hardware} "
                f"(its frame and delay must be whole numbers of steps)")
    for node, name, reason in parameter_problems(config, graph):
        option = OPTION_OF.get(name)
        where = f"argument {option}: " if option else ""
        return f"{where}{reason} ({node} node)"
    if "plant" in graph and "sas" in graph and config.law is not None:
        produced = linear_model(config.velocity_ft_s, flexible=config.flexible).output_labels
        lacking = [name for name in config.law.measurements if name not in produced]
        if lacking:
            return (f"argument --design: the {args.design} design flies on "
                    f"{', '.join(lacking)}, which the {'rigid' if args.rigid else 'flexible'} "
                    "plant does not measure")
    return ""


def bounds_problem(args: argparse.Namespace) -> str:
    """Why --design-velocity or --alpha0 is out of the model's bounds ('' if neither is)."""
    from fsw_plant.envelope import DepartureBounds
    from fsw_plant.model import VELOCITY_RANGE

    lo, hi = VELOCITY_RANGE
    if not lo <= args.design_velocity <= hi:
        return (f"argument --design-velocity: {args.design_velocity:g} ft/s is outside the "
                f"model's range [{lo:g}, {hi:g}] ft/s")
    bound = DepartureBounds().alpha
    if abs(args.alpha0) >= bound:
        return (f"argument --alpha0: |alpha0| = {abs(args.alpha0):g} rad is at or beyond the "
                f"plant's departure bound {bound:.4g} rad")
    return ""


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
        law_velocity_ft_s=args.design_velocity, hardware=args.hardware,
        sensor_seed=args.sensor_seed,
        injection=pulse(args.gust_pulse) if "injector" in graph else None,
        gust_parameters={"dt": args.dt, "gust_type": "sharp" if args.gust_pulse else "none",
                         "gust_amplitude": gust_to_si(args.gust_pulse),
                         "pulse_width": args.dt,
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
    """One child process per node; SIGINT/SIGTERM forwarded once to each child (a second
    signal could reach a child that is already exiting, after its handlers are gone); when the
    plant exits the others get SIGTERM. Returns the worst exit code (128 + N for a child
    killed by signal N)."""
    base = _without(argv, ("--nodes", "--processes", "--graph"))
    children: list[subprocess.Popen] = []
    signalled: set[int] = set()
    received: list[int] = []

    def forward(signum, _frame) -> None:
        received.append(signum)
        for i, child in enumerate(children):
            if i not in signalled and child.poll() is None:
                signalled.add(i)
                child.send_signal(signum)

    for s in STOP_SIGNALS:
        signal.signal(s, forward)
    try:
        for node in nodes:
            children.append(subprocess.Popen(
                [sys.executable, "-m", "fsw_bringup_scripts.run", "--nodes", node, "--graph",
                 ",".join(nodes), *base]))
            if received:  # a signal while the children were started
                forward(received[0], None)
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
    return max(128 - child.returncode if child.returncode < 0 else child.returncode
               for child in children)


@stoppable("fsw-run", until_stopped=True)
def main(argv: list[str] | None = None) -> int:
    """Entry point of ``fsw-run``; the exit code (see the module docstring)."""
    argv = sys.argv[1:] if argv is None else argv
    p = parser()
    args = p.parse_args(argv)
    nodes = tuple(args.nodes)
    graph = tuple(args.graph or nodes)
    problem = combination_problem(args, graph)
    if problem:
        p.error(problem)
    # The graph is imported only now: --help and argument errors answer at once.
    problem = bounds_problem(args)
    config = None if problem else config_from(args, list(graph))
    problem = problem or graph_problem(args, config, graph)
    if problem:
        p.error(problem)
    if not args.live:
        return fly(args, argv, nodes, config)
    try:
        with live_beside(int(args.live_port)):
            return fly(args, without_live_options(argv), nodes, config)
    except LiveChildError as err:
        p.error(f"argument --live: {err}")


def fly(args: argparse.Namespace, argv: list[str], nodes: tuple[str, ...],
        config: GraphConfig) -> int:
    """Fly the checked ``config``: one child process per node, or ``nodes`` in this one."""
    if args.processes == "per-node" and len(nodes) > 1:
        return run_per_node(list(nodes), argv)
    from fsw_bringup_scripts.graph import make_factories
    from fsw_bringup_scripts.record import GRAPH_TOPICS, BagRecorder, open_writer
    from fsw_plant.contract.runtime import run

    local: dict = {}
    factories = make_factories(config, nodes, local)

    def registered(factory):
        def make(ctx, stop):
            node = factory(ctx, stop)
            local[node.get_name()] = node
            return node
        return make

    writer = None if args.bag is None else open_writer(args.bag)
    code: int | None = None  # stays None when the run raises (Interrupted before it started)
    try:
        if writer is None:
            code = run([registered(f) for f in factories], args.executor, args=[],
                       prog="fsw-run")
        else:
            recorder = [lambda ctx, stop: BagRecorder(writer, expected_topics=GRAPH_TOPICS,
                                                      context=ctx)]
            code = run(recorder + [registered(f) for f in factories], args.executor, args=[],
                       drain=DRAIN_S, prog="fsw-run")
    finally:
        # However the run ended (its end, a signal during it or before it): say what was not
        # flown, mark the bag, close it; a signal meanwhile waits until the bag is closed.
        with SIGNALS.deferred():
            note = "" if code else stopped_early(args, nodes, local.get("fsw_plant"))
            if writer is not None:
                if note:
                    writer.set_custom_data(PARTIAL_KEY, note)
                writer.close()
            if note:
                marked = f"; the bag {args.bag} is marked partial" if writer else ""
                print(f"fsw-run: {note}{marked}", file=sys.stderr)
    return departure_code(code, local.get("fsw_plant"))


def stopped_early(args: argparse.Namespace, nodes: tuple[str, ...], plant) -> str:
    """How the run was cut short of ``--duration`` ('' if it was not: the plant finished or
    departed, runs until stopped (``--duration 0``), or runs in another process)."""
    if "plant" not in nodes or args.duration == 0.0:
        return ""
    if plant is None:
        return "stopped before the plant started"
    if plant.protocol.finished:
        return ""
    return (f"stopped at t = {plant.protocol.t_ns * 1e-9:.3f} s of --duration {args.duration:g} s "
            f"({plant.protocol.k} steps)")


def departure_code(code: int, plant) -> int:
    """``code``, or EXIT_DEPARTED with one line on stderr when ``plant`` (the plant node of
    this process, if any) stopped at a departure."""
    if code == 0 and plant is not None and plant.protocol.departed:
        print(f"fsw-run: the aircraft departed after {plant.protocol.k} steps: "
              f"{plant.protocol.departed}", file=sys.stderr)
        return EXIT_DEPARTED
    return code


if __name__ == "__main__":
    raise SystemExit(main())
