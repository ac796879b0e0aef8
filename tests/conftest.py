"""Shared test fixtures: ROS traffic isolation.

Every test process (each pytest-xdist worker too) takes a ROS_DOMAIN_ID of its own, uses
LOCALHOST discovery, and names a foreign graph it meets on its domain:

- ``reserve_domain`` takes the first domain from 1 + pid % 200 on (1..200; 0, the default, is
  left to interactive use) that no other test process holds (an exclusive ``flock`` on
  ``<tmp>/fsw-ros-domain-N.lock``, released when the process exits) and on which no other
  process's participant shows up within ``PROBE_S`` (a graph started by hand, or by a checkout
  whose tests take no lock). The run's header (or, with xdist, its summary) says which domain
  each process took and why it passed over others. ``other_ros_domain`` does the same in
  201..232 for the tests that need a second domain.
- A failing test's report gets a section naming the processes other than this one and its
  children that have endpoints on the domain: pid, command line and node names. Fast DDS
  writes the low 16 bits of the process id into bytes 4-5 of a participant's GUID prefix
  (after the vendor id 1.15 and the host id), so an endpoint's gid names its process.

Tests that need rclpy create their own ``rclpy.Context`` through the ``ros_context`` fixture,
which is shut down afterwards.
"""

from __future__ import annotations

import fcntl
import importlib.util
import os
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import pytest

HAVE_RCLPY = importlib.util.find_spec("rclpy") is not None
#: The domains a test process takes its own from; 0 is left to interactive use.
DOMAINS = range(1, 201)
#: The second domains (``other_ros_domain``), outside DOMAINS.
OTHER_DOMAINS = range(201, 233)
#: How long a new domain is watched for another process's participants, s (discovery on one
#: host takes well under 0.5 s).
PROBE_S = 1.0
#: Fast DDS's vendor id, the first two bytes of its GUID prefixes.
FAST_DDS_VENDOR = b"\x01\x0f"
LOCK_DIR = Path(tempfile.gettempdir())
#: The slowest modules, slowest first (module time in an xdist run of the whole suite, s, on
#: the quiet 2-core machine: 130, 69, 51, 47, 42, 32, 30, 25, 23, 22, 21, 21; the next 20, of
#: 803 s in all). They start first, so that the workers (``--dist loadfile``: a module's tests
#: on one worker, its module fixtures once) finish together; the rest keep their order.
FIRST_MODULES = (
    "test_envelope_graph.py", "test_cross_host.py", "test_envelope_x29.py", "test_paper.py",
    "test_cli_errors.py", "test_graph_bag.py", "test_margins.py", "test_signals.py",
    "test_scenario_departure.py", "test_live.py", "test_external_recorder.py",
    "test_graph_stick_rms.py",
)
#: The lock files held (open) for the life of this process.
_held: list = []
#: What this process took: {"main": domain, "other": domain}, and the notes on the way.
_taken: dict[str, int] = {}
_notes: list[str] = []

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_LOCALHOST_ONLY", None)
# The project installs its ament index into the interpreter's prefix (the venv).
os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)
# The graph's Fast DDS profile, as every node process uses it (the child processes inherit it).
if HAVE_RCLPY:
    from fsw_plant.contract.runtime import apply_dds_profile

    apply_dds_profile()


def _ours() -> set[int]:
    """This process and its descendants (pids)."""
    parents: dict[int, int] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        parents[int(stat.parent.name)] = int(fields[1])
    ours, grew = {os.getpid()}, True
    while grew:
        more = {pid for pid, ppid in parents.items() if ppid in ours} - ours
        ours |= more
        grew = bool(more)
    return ours


def _describe(pid16: int, nodes: set[str]) -> str:
    """The live processes whose pid's low 16 bits are ``pid16``, with ``nodes``."""
    lines = []
    for proc in Path("/proc").glob("[0-9]*"):
        if int(proc.name) & 0xFFFF == pid16:
            try:
                argv = (proc / "cmdline").read_bytes().split(b"\0")
            except OSError:
                continue
            lines.append(f"pid {proc.name}: {b' '.join(argv).decode(errors='replace').strip()}")
    who = "; ".join(lines) or f"pid {pid16} (mod 65536; gone)"
    known = sorted(n for n in nodes if n != "_NODE_NAME_UNKNOWN_")
    return f"{who} (nodes: {', '.join(known) or 'not yet announced'})"


def _foreign_endpoints(node) -> dict[int | None, set[str]]:
    """{pid mod 65536 (None: not Fast DDS): node names} of the endpoints ``node`` has
    discovered that belong to processes other than this one and its descendants."""
    ours = {pid & 0xFFFF for pid in _ours()}
    found: dict[int | None, set[str]] = {}
    for topic, _ in node.get_topic_names_and_types():
        for info in (*node.get_publishers_info_by_topic(topic),
                     *node.get_subscriptions_info_by_topic(topic)):
            gid = bytes(info.endpoint_gid)
            pid16 = int.from_bytes(gid[4:6], "little") if gid[:2] == FAST_DDS_VENDOR else None
            if pid16 not in ours:
                found.setdefault(pid16, set()).add(f"{info.node_namespace.rstrip('/')}/"
                                                   f"{info.node_name}")
    return found


def foreign_participants(domain: int, seconds: float = PROBE_S) -> list[str]:
    """One line per other process (not this one or its children) with a participant on
    ``domain``, watched for up to ``seconds`` (returns as soon as one shows up)."""
    import rclpy
    from rclpy.node import Node

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    try:
        with warnings.catch_warnings():  # lark (loaded with the first node) on Python's sre
            warnings.simplefilter("ignore", DeprecationWarning)
            node = Node("fsw_test_domain_probe", context=context)
        deadline = time.monotonic() + seconds
        found = _foreign_endpoints(node)
        while not found and time.monotonic() < deadline:
            time.sleep(0.05)
            found = _foreign_endpoints(node)
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
    return [("a participant of another vendor" if pid16 is None else _describe(pid16, nodes))
            for pid16, nodes in found.items()]


def reserve_domain(domains: range, start: int) -> int:
    """The first domain of ``domains`` from ``start`` on (wrapping) that this process can lock
    and on which no other process's participant shows up; held until the process exits."""
    for i in range(len(domains)):
        domain = domains[(start - domains.start + i) % len(domains)]
        lock = open(LOCK_DIR / f"fsw-ros-domain-{domain}.lock", "w")  # noqa: SIM115 (held)
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            lock.close()
            _notes.append(f"domain {domain} is held by another test process")
            continue
        foreign = foreign_participants(domain) if HAVE_RCLPY else []
        if foreign:
            lock.close()
            _notes.append(f"domain {domain} is in use by {'; '.join(foreign)}")
            continue
        _held.append(lock)
        return domain
    raise RuntimeError(f"no free ROS domain in {domains.start}..{domains.stop - 1}: "
                       + "; ".join(_notes))


def _summary() -> str:
    taken = ", ".join(f"{role} {d}" for role, d in _taken.items())
    passed = f"; passed over: {'; '.join(_notes)}" if _notes else ""
    return f"ROS domains of pid {os.getpid()}: {taken}{passed}"


def pytest_configure(config) -> None:
    """Take this process's domain, unless it is an xdist controller (it runs no test)."""
    if getattr(config.option, "numprocesses", None) and not hasattr(config, "workerinput"):
        return
    _taken["main"] = reserve_domain(DOMAINS, 1 + os.getpid() % len(DOMAINS))
    os.environ["ROS_DOMAIN_ID"] = str(_taken["main"])


def pytest_collection_modifyitems(config, items) -> None:
    """FIRST_MODULES first, in that order; every other test after them, in its order."""
    def rank(item) -> int:
        name = item.path.name
        return FIRST_MODULES.index(name) if name in FIRST_MODULES else len(FIRST_MODULES)

    items.sort(key=rank)


def pytest_report_header(config) -> str | None:
    return _summary() if _taken else None


def pytest_sessionfinish(session) -> None:
    """An xdist worker hands its domains to the controller (``pytest_testnodedown``)."""
    if hasattr(session.config, "workeroutput"):
        session.config.workeroutput["ros_domains"] = _summary()


@pytest.hookimpl(optionalhook=True)
def pytest_testnodedown(node, error) -> None:
    if "ros_domains" in getattr(node, "workeroutput", {}):
        _notes.append(node.workeroutput["ros_domains"])


def pytest_terminal_summary(terminalreporter) -> None:
    if not _taken and _notes:
        terminalreporter.write_sep("-", "ROS domains")
        for line in _notes:
            terminalreporter.write_line(line)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """A failing test's report names the other processes on its ROS domain."""
    outcome = yield
    report = outcome.get_result()
    if report.failed and call.when == "call" and HAVE_RCLPY and "main" in _taken:
        lines = foreign_participants(_taken["main"])
        report.sections.append((f"other processes on ROS domain {_taken['main']}",
                                "\n".join(lines) or "none"))


@pytest.fixture
def ros_domain() -> int:
    """The ROS_DOMAIN_ID of this test process (also set in os.environ for children)."""
    return _taken["main"]


@pytest.fixture(scope="session")
def other_ros_domain() -> int:
    """A second domain of this process's own (201..232), for tests that run two graphs."""
    if "other" not in _taken:
        _taken["other"] = reserve_domain(OTHER_DOMAINS, OTHER_DOMAINS.start
                                         + os.getpid() % len(OTHER_DOMAINS))
    return _taken["other"]


@pytest.fixture
def children():
    """The ``fsw-run --nodes ...`` processes a test started (append them): killed if still
    running afterwards, each one's exit code and the end of its output printed."""
    procs: list[subprocess.Popen] = []
    yield procs
    for proc in procs:
        if proc.poll() is None:
            proc.kill()
        out = proc.communicate(timeout=10)[0]
        print(f"--- {' '.join(proc.args[3:5])} (exit {proc.returncode}):\n{out[-4000:]}")


@pytest.fixture
def ros_context():
    """A fresh, initialized rclpy Context for one test, shut down afterwards."""
    rclpy = pytest.importorskip("rclpy")
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=_taken["main"])
    try:
        yield context
    finally:
        if context.ok():
            rclpy.shutdown(context=context)
