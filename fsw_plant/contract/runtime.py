"""The one lifecycle of every node process: start, spin, clean shutdown on SIGINT/SIGTERM.

Nodes never spin themselves. ``run`` spins a set of nodes in one executor in the main thread
until SIGINT/SIGTERM (or a node's request to stop), then stops the executor and only then
destroys the nodes (rclpy#1644). rclpy's own signal handlers are not installed
(``SignalHandlerOptions.NO``): they have been seen to leave an EventsExecutor spinning on
SIGTERM. ``node_main`` is the entry point of each executable: ``--help`` prints the node's
parameters (from its spec table) instead of starting it; a node that cannot start from its
command line (an unknown option or parameter name, ROS arguments rcl cannot parse), its
parameters or its files prints one line, ``EXECUTABLE: error: cannot start: REASON``, and
exits with code 2.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from importlib import resources

import rclpy
from rclpy.context import Context
from rclpy.duration import Duration
from rclpy.exceptions import ParameterException
from rclpy.executors import Executor, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.logging import LoggingSeverity, get_logger_level, set_logger_level
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

from fsw_plant.contract.param_spec import ParamSpec, help_text

EXECUTORS = ("events", "single")
#: How long a process that finished its work (the plant at its duration) waits for its reliable
#: readers to acknowledge what it published, s: a recorder in another process that fell
#: behind catches up before the samples it lacks go away with the process.
ACK_TIMEOUT_S = 20.0
#: The same wait after SIGINT/SIGTERM, s: every process exits within 2 s of a signal.
SIGNAL_ACK_TIMEOUT_S = 0.3
#: Longest drain of a stopping reader's backlog (see ``run``), s: every process exits within
#: 2 s of SIGINT/SIGTERM.
DRAIN_LIMIT_S = 1.0
#: The environment variable through which Fast DDS (2.x, as in Jazzy) reads XML profiles.
DDS_PROFILE_VARIABLE = "FASTRTPS_DEFAULT_PROFILES_FILE"
#: Parameters rclpy declares on every node itself (besides a node's spec table).
RCLPY_PARAMETERS = ("use_sim_time", "start_type_description_service")


class StartError(ValueError):
    """A process cannot start from its command line: the reason, in one line."""


def dds_profile() -> str:
    """Path of the packaged Fast DDS profile (``fsw_plant/data/fastdds_profile.xml``)."""
    return str(resources.files("fsw_plant") / "data" / "fastdds_profile.xml")


def apply_dds_profile() -> str:
    """Use the packaged Fast DDS profile in this process (and its children) unless the user
    set ``FASTRTPS_DEFAULT_PROFILES_FILE``; returns the profile in force. Call it before the
    first ``rclpy.init`` (DDS reads the profile when a context's participant is created)."""
    return os.environ.setdefault(DDS_PROFILE_VARIABLE, dds_profile())


def init_context(args: list[str] | None = None,
                 signal_handler_options: SignalHandlerOptions = SignalHandlerOptions.NO
                 ) -> Context:
    """A new initialized rclpy Context with the graph's DDS profile.

    ROS arguments that rcl cannot parse (``-p NAME`` without ``:=VALUE``, a missing
    ``--params-file``, an unknown flag after ``--ros-args``) raise ``StartError`` with rcl's
    reason; rcl's own ERROR line about them is muted, so that the caller's line is the only one.
    """
    apply_dds_profile()
    context = Context()
    before = get_logger_level("rcl")
    set_logger_level("rcl", LoggingSeverity.FATAL)
    try:
        rclpy.init(args=args, context=context, signal_handler_options=signal_handler_options)
    except _rclpy.RCLError as err:
        raise StartError(rcl_reason(err)) from None
    except _rclpy.UnknownROSArgsError as err:
        raise StartError(f"unknown ROS arguments {err}") from None
    finally:
        if get_logger_level("rcl") == LoggingSeverity.FATAL:  # not set by --log-level
            set_logger_level("rcl", before)
    return context


def rcl_reason(err: Exception) -> str:
    """rcl's error text without its prefix and source locations (``, at FILE:LINE``)."""
    text = str(err).removeprefix("failed to initialize rcl: ")
    return re.sub(r", at [^,]*:\d+", "", text).strip()


def make_executor(kind: str, context: Context) -> Executor:
    """'events' -> rclpy.experimental.EventsExecutor; 'single' -> SingleThreadedExecutor."""
    if kind == "events":
        return EventsExecutor(context=context)
    if kind == "single":
        return SingleThreadedExecutor(context=context)
    raise ValueError(f"executor must be one of {EXECUTORS}, got {kind!r}")


class StopFlag:
    """A stop request shared by the nodes of one process (set by signals or by a node).

    It is also an rclpy Future, so executors can spin until it is set without returning to
    Python after every callback.
    """

    def __init__(self) -> None:
        self._event = threading.Event()
        self.future: Future = Future()
        self.by_signal = False

    def set(self, by_signal: bool = False) -> None:
        """Ask the process to stop (``by_signal``: SIGINT/SIGTERM, which wants a quick exit;
        else a node finished its work, and its readers are given time to catch up)."""
        self.by_signal |= by_signal
        self._event.set()
        if not self.future.done():
            self.future.set_result(True)

    def is_set(self) -> bool:
        return self._event.is_set()

    def wait(self, timeout: float) -> bool:
        return self._event.wait(timeout)


def spin_until(executor: Executor, stop: StopFlag, timeout: float | None = None,
               every: Callable[[], None] | None = None, shutdown: bool = True) -> bool:
    """Spin ``executor`` in the calling thread until ``stop`` is set (or ``timeout`` s passed).

    Spins in slices of 0.1 s (``spin_until_future_complete`` on the stop future), so that
    Python signal handlers, which run only between bytecodes of the main thread, get their
    turn: an EventsExecutor inside ``spin()`` keeps the interpreter away and the process then
    ignores SIGTERM. ``every`` is called between slices. Returns True if ``stop`` was set.
    With ``shutdown`` the executor is shut down before returning (entities may then be
    destroyed).
    """
    deadline = None if timeout is None else time.monotonic() + timeout
    while not stop.is_set() and (deadline is None or time.monotonic() < deadline):
        executor.spin_until_future_complete(stop.future, timeout_sec=0.1)
        if every is not None:
            every()
    if shutdown:
        executor.shutdown(timeout_sec=2.0)
    return stop.is_set()


def run(factories: Sequence[Callable[[Context, StopFlag], Node]], executor_kind: str = "events",
        args: list[str] | None = None, drain: float = 0.0,
        progress: Callable[[], int] | None = None, prog: str = "") -> int:
    """Create the nodes with ``factories`` in a fresh context and spin them until a signal.

    ``drain`` (s wall): keep spinning this long after the stop, so that messages already sent
    (e.g. the last sample, to a recorder in this process) are delivered; with ``progress`` (a
    count that grows while messages are taken, e.g. a recorder's), keep spinning until it has
    not grown for ``drain`` s (at most ``DRAIN_LIMIT_S``): a reader that fell behind takes
    what its history still holds. Publishers then wait for their readers' acknowledgements
    (``wait_for_readers``) before the nodes are destroyed. Returns the process
    exit code (0 on SIGINT/SIGTERM or when a node sets the stop flag; 2 when rcl refuses the
    ROS arguments or a node cannot be created from its parameters or files: one line on stderr,
    ``PROG: error: cannot start: REASON``, says why, e.g. the file and field of a bad data
    file; ``prog`` defaults to the name of ``sys.argv[0]``).
    """
    label = prog or os.path.basename(sys.argv[0])
    try:
        context = init_context(args)
    except StartError as err:
        print(f"{label}: error: cannot start: {err}", file=sys.stderr)
        return 2
    stop = StopFlag()
    previous = {s: signal.signal(s, lambda *_: stop.set(by_signal=True)) for s in (signal.SIGINT,
                                                                   signal.SIGTERM)}
    nodes: list[Node] = []
    try:
        try:
            for make in factories:
                nodes.append(make(context, stop))
        except (ValueError, ParameterException) as err:
            print(f"{label}: error: cannot start: {err}", file=sys.stderr)
            return 2

        executor = make_executor(executor_kind, context)
        for node in nodes:
            executor.add_node(node)
        spin_until(executor, stop, shutdown=drain <= 0.0)
        if drain > 0.0:
            drain_executor(executor, drain, progress)
            executor.shutdown(timeout_sec=2.0)
        wait_for_readers(nodes, SIGNAL_ACK_TIMEOUT_S if stop.by_signal else ACK_TIMEOUT_S)
    finally:
        for node in nodes:
            node.destroy_node()
        if context.ok():
            rclpy.shutdown(context=context)
        for s, handler in previous.items():
            signal.signal(s, handler)
    return 0


def drain_executor(executor: Executor, quiet: float,
                   progress: Callable[[], int] | None = None) -> None:
    """Spin ``executor`` for ``quiet`` s, or with ``progress`` until it has not grown for
    ``quiet`` s (at most DRAIN_LIMIT_S in all)."""
    start = time.monotonic()
    last, since = (progress() if progress else 0), start
    while time.monotonic() - since < quiet and time.monotonic() - start < DRAIN_LIMIT_S:
        executor.spin_once(timeout_sec=0.02)
        now_count = progress() if progress else last
        if now_count != last:
            last, since = now_count, time.monotonic()


def stop_processes(processes: Iterable[subprocess.Popen], signum: int,
                   timeout: float) -> None:
    """Send ``signum`` to every process still running, then wait for each (at most
    ``timeout`` s per process) and kill the ones that have not exited."""
    processes = list(processes)
    for proc in processes:
        if proc.poll() is None:
            proc.send_signal(signum)
    for proc in processes:
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def wait_for_readers(nodes: Sequence[Node], timeout: float = ACK_TIMEOUT_S) -> bool:
    """Wait (at most ``timeout`` s in all) until every reliable reader has acknowledged what
    the ``nodes`` published, so that nothing is lost when the process exits; True if all did.
    A reader that does not within the time is named in one log line."""
    deadline = time.monotonic() + timeout
    complete = True
    for node in nodes:
        for publisher in list(node.publishers):
            left = max(0.0, deadline - time.monotonic())
            if not publisher.wait_for_all_acked(Duration(seconds=left)):
                complete = False
                node.get_logger().info(f"{publisher.topic_name}: readers have not acknowledged "
                                       f"every sample after {timeout:g} s; exiting anyway")
    return complete


def node_main(factory: Callable[[Context, StopFlag], Node], node_name: str, executable: str,
              specs: Sequence[ParamSpec], args: list[str] | None = None) -> int:
    """Entry point of one node executable: ``--help`` / ``-h`` (before ``--ros-args``) prints
    the parameters and exits 0; an option before ``--ros-args`` or a ``-p`` for a parameter the
    node does not have is refused (one line, exit code 2; rclpy would ignore the parameter);
    otherwise ``run`` the node."""
    argv = sys.argv[1:] if args is None else list(args)
    executable = invoked_as(executable) if args is None else executable
    own = argv[:argv.index("--ros-args")] if "--ros-args" in argv else argv
    if "--help" in own or "-h" in own:
        print(help_text(node_name, executable, specs))
        return 0
    unknown = [a for a in own if a.startswith("-")]
    if unknown:
        print(f"{executable}: error: unknown option {unknown[0]} (parameters go after "
              "--ros-args -p NAME:=VALUE; see --help)", file=sys.stderr)
        return 2
    known = {spec.name for spec in specs} | set(RCLPY_PARAMETERS)
    strange = [name for name in parameter_names(argv, node_name) if name not in known]
    if strange:
        print(f"{executable}: error: cannot start: unknown parameter {strange[0]!r} of "
              f"{node_name} (see --help)", file=sys.stderr)
        return 2
    return run([factory], args=[sys.argv[0], *argv], prog=executable)


def invoked_as(executable: str) -> str:
    """The name this process was started as (``sys.argv[0]``'s, e.g. the console script
    ``fsw-plant-node``), or ``executable`` when that names no program: the ament executable
    runs ``python -c`` (``-c``), ``python -m`` gives the module's file (``*.py``)."""
    name = os.path.basename(sys.argv[0])
    return executable if name in ("", "-c") or name.endswith(".py") else name


def parameter_names(argv: Sequence[str], node_name: str) -> list[str]:
    """Names of the parameters that ``argv`` sets for ``node_name`` with ``-p``/``--param``
    ``NAME:=VALUE`` inside ``--ros-args`` (``NODE:NAME:=VALUE`` for another node, or an item
    without ``:=``, is left to rcl)."""
    names: list[str] = []
    inside = False
    for i, item in enumerate(argv):
        if item == "--ros-args":
            inside = True
        elif item == "--":
            inside = False
        elif inside and item in ("-p", "--param") and i + 1 < len(argv) and ":=" in argv[i + 1]:
            target, _, name = argv[i + 1].split(":=", 1)[0].rpartition(":")
            if target.lstrip("/") in ("", node_name, "*", "**"):
                names.append(name)
    return names
