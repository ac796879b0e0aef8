"""Command-line helpers shared by the bringup tools: one-line errors, argparse types, outputs
and signals.

Every command answers a bad value or an impossible combination with exit code 2 and one line
on stderr, ``PROG: error: argument OPTION: REASON`` (``OneLineArgumentParser``). The type
functions below check a value while the arguments are parsed, before anything heavy is
imported: numbers (finite, in a range, integers), node lists, and output paths.

The rule for outputs, the same for every command (``--output``, ``-o``, ``--bag``): a command
creates its output (a file, a bag directory, or a directory it writes into) but never a missing
parent of it. The parent must be an existing directory this process can write in (probed: a
directory is made and removed there), else the path is refused at once, before any work. A
directory written into may exist already: what the command writes replaces the entries of the
same names, nothing else in it is touched.

Outputs are all or nothing: a file is written under a hidden temporary name beside its final
one, ``.NAME.partial-PID...`` (``staged_file``), a command's set of files in its output
directory into a hidden staging directory there, ``.PROG.partial-...``
(``staged_directory``), and renamed into place when complete, so nothing half-written ever
sits under a final name.

Signals (``stoppable``): SIGINT and SIGTERM end a command cleanly. A command that does a
bounded job stops at once with one line on stderr, ``PROG: interrupted by SIGINT; ...`` (what
became of its outputs), and exit code 128 + the signal's number: 130 for SIGINT, 143 for
SIGTERM. Where a ROS executor spins (the graph, its children) a signal is only recorded
(``SIGNALS.deferred``): the spinning stops, the graph is torn down in order, and the command
is interrupted after that, never inside a callback.
"""

from __future__ import annotations

import argparse
import functools
import math
import os
import shutil
import signal
import sys
import tempfile
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import NoReturn

#: The nodes a graph run can start (fsw_bringup_scripts.graph builds them).
NODES = ("plant", "sas", "injector", "gust", "scheduler")
#: Nodes that publish /fsw/gust: a graph may hold one of them.
GUST_SOURCES = ("injector", "gust")
#: Exit code of a scenario command whose aircraft departed (the flight is reported).
EXIT_DEPARTED = 3
#: Key of a bag's metadata custom data that marks the run it holds as cut short (the value
#: says how); ``fsw-bag info`` prints it.
PARTIAL_KEY = "partial"


class OneLineArgumentParser(argparse.ArgumentParser):
    """``ArgumentParser`` whose errors are one line, ``PROG: error: MESSAGE``, exit code 2.

    Subparsers made with ``add_subparsers().add_parser`` are of the same class.
    """

    def error(self, message: str) -> NoReturn:
        """Print ``PROG: error: MESSAGE`` to stderr (no usage block) and exit with code 2."""
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        sys.exit(2)


def one_line(error: object) -> str:
    """``str(error)`` on one line (line breaks and runs of blanks become one space)."""
    return " ".join(str(error).split())


def number(low: float | None = None, high: float | None = None, *, above: float | None = None,
           unit: str = "", integer: bool = False) -> Callable[[str], float]:
    """argparse type: a finite number (an integer with ``integer``) in ``[low, high]`` and
    greater than ``above`` (each bound optional); ``unit`` is named in the reason."""
    suffix = f" {unit}" if unit else ""

    def parse(text: str) -> float:
        try:
            value = int(text) if integer else float(text)
        except ValueError:
            what = "an integer" if integer else "a number"
            raise argparse.ArgumentTypeError(f"{text!r} is not {what}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"must be finite, got {text}")
        if above is not None and not value > above:
            raise argparse.ArgumentTypeError(f"must be > {above:g}{suffix}, got {text}")
        if (low is not None and value < low) or (high is not None and value > high):
            lo = "-inf" if low is None else f"{low:g}"
            hi = "inf" if high is None else f"{high:g}"
            raise argparse.ArgumentTypeError(f"{text}{suffix} is outside [{lo}, {hi}]{suffix}")
        return value

    return parse


def node_list(text: str) -> tuple[str, ...]:
    """argparse type: a comma list of graph nodes (NODES), each once, at most one gust source."""
    names = tuple(name.strip() for name in text.split(",") if name.strip())
    if not names:
        raise argparse.ArgumentTypeError(f"no node named; choose from {','.join(NODES)}")
    unknown = [name for name in names if name not in NODES]
    if unknown:
        raise argparse.ArgumentTypeError(f"unknown node {unknown[0]!r}; choose from "
                                         f"{','.join(NODES)}")
    twice = sorted({name for name in names if names.count(name) > 1})
    if twice:
        raise argparse.ArgumentTypeError(f"{twice[0]} named twice")
    sources = [name for name in names if name in GUST_SOURCES]
    if len(sources) > 1:
        raise argparse.ArgumentTypeError(f"{' and '.join(sources)} both publish /fsw/gust; "
                                         "choose one")
    return names


def _writable_dir_problem(directory: Path) -> str:
    """Why nothing can be created in the existing ``directory`` ('' if it can: a temporary
    directory is made there and removed)."""
    try:
        Path(tempfile.mkdtemp(dir=directory, prefix=".fsw-write-test-")).rmdir()
    except OSError as err:
        return f"cannot write in {directory}: {err.strerror or err}"
    return ""


def _require_writable_parent(text: str, path: Path, verb: str) -> None:
    """Raise ``ArgumentTypeError`` ("cannot VERB TEXT: why") unless ``path``'s parent is an
    existing directory this process can write in (the rule for every output)."""
    if not path.parent.is_dir():
        raise argparse.ArgumentTypeError(f"cannot {verb} {text}: {path.parent} is not an "
                                         "existing directory")
    problem = _writable_dir_problem(path.parent)
    if problem:
        raise argparse.ArgumentTypeError(f"cannot {verb} {text}: {problem}")


def new_path(text: str) -> Path:
    """argparse type: a path to create (a bag directory): it must not exist yet, and its parent
    must be an existing directory this process can write in."""
    path = Path(text)
    if path.exists() or path.is_symlink():
        raise argparse.ArgumentTypeError(f"{text} exists already; not overwriting")
    _require_writable_parent(text, path, "create")
    return path


def output_file(text: str) -> Path:
    """argparse type: a file to write (replaced if it exists) in an existing directory this
    process can write in."""
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text} is a directory, not a file")
    _require_writable_parent(text, path, "write")
    return path


def output_dir(text: str) -> Path:
    """argparse type: a directory to write into: an existing one this process can write in, or
    a new one (created by the command) whose parent is such a directory."""
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text} is not a directory")
    if not path.is_dir():
        _require_writable_parent(text, path, "create")
        return path
    problem = _writable_dir_problem(path)
    if problem:
        raise argparse.ArgumentTypeError(f"cannot write into {text}: {problem}")
    return path


#: The signals that stop a command.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Interrupted(BaseException):
    """SIGINT or SIGTERM (``signum``) cut a command's work short.

    A BaseException, like KeyboardInterrupt, so that no ``except Exception`` takes it for a
    failure of the work. Whoever holds an output on the way out adds a note (``add_note``)
    saying what became of it; ``stoppable`` prints them in its one line.
    """

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum

    @property
    def exit_code(self) -> int:
        """128 + the signal's number: 130 for SIGINT, 143 for SIGTERM."""
        return 128 + self.signum

    def line(self, prog: str) -> str:
        """The one line on stderr: ``PROG: interrupted by SIGINT; NOTE; ...``."""
        notes = getattr(self, "__notes__", [])
        return "; ".join([f"{prog}: interrupted by {self}", *notes])


class StopSignals:
    """SIGINT/SIGTERM while a ``stoppable`` command runs: the first one received, raised as
    ``Interrupted`` at once, or only recorded while signals are ``deferred``."""

    def __init__(self) -> None:
        self.received: int | None = None
        self._listeners: list[Callable[[], None]] = []

    def handle(self, signum: int, _frame: object) -> None:
        """The signal handler: record ``signum``; tell the listeners of a deferred region, or
        raise ``Interrupted`` outside one."""
        if self.received is None:
            self.received = signum
        if not self._listeners:
            raise Interrupted(signum)
        for listener in list(self._listeners):
            listener()

    @contextmanager
    def installed(self) -> Iterator[None]:
        """Handle SIGINT/SIGTERM with ``handle`` inside the block (in the main thread only:
        Python runs signal handlers there), the previous handlers restored after it; what was
        received is forgotten on both sides of it (a later block in the process starts anew)."""
        self.received = None
        previous = {}
        try:
            if threading.current_thread() is threading.main_thread():
                previous = {s: signal.signal(s, self.handle) for s in STOP_SIGNALS}
            yield
        finally:
            for s, handler in previous.items():
                signal.signal(s, handler)
            self.received = None

    @contextmanager
    def deferred(self, listener: Callable[[], None] = lambda: None) -> Iterator[None]:
        """Inside the block a signal only calls ``listener`` (e.g. to stop an executor
        spinning: a Python signal handler that raises would raise inside an rclpy callback);
        ``raise_if_received`` raises at the block's safe points, and the block's normal end
        raises ``Interrupted`` if a signal arrived."""
        self._listeners.append(listener)
        try:
            yield
        finally:
            self._listeners.remove(listener)
        self.raise_if_received()

    def raise_if_received(self) -> None:
        """Raise ``Interrupted`` if a stop signal has arrived."""
        if self.received is not None:
            raise Interrupted(self.received)


#: The process's stop signals (signals are per process).
SIGNALS = StopSignals()

Main = Callable[[list[str] | None], int]


def stoppable(prog: str, *, until_stopped: bool = False) -> Callable[[Main], Main]:
    """Decorate a command's ``main(argv)`` so that SIGINT/SIGTERM end it cleanly.

    A bounded job prints ``Interrupted.line`` and returns 130 (SIGINT) or 143 (SIGTERM). With
    ``until_stopped`` (a command that runs until it is stopped: a signal is its normal end) an
    ``Interrupted`` returns 0 and prints nothing (the command says what it flew itself).
    """
    def decorate(main: Main) -> Main:
        @functools.wraps(main)
        def wrapped(argv: list[str] | None = None) -> int:
            with SIGNALS.installed():
                try:
                    return main(argv)
                except Interrupted as stop:
                    if until_stopped:
                        return 0
                    print(stop.line(prog), file=sys.stderr)
                    return stop.exit_code
        return wrapped
    return decorate


def partial_name(final: Path) -> Path:
    """The hidden temporary name of an output while it is written: ``.NAME.partial-PID`` plus
    NAME's suffix (writers that pick the format by the suffix see the final one)."""
    return final.with_name(f".{final.name}.partial-{os.getpid()}{final.suffix}")


@contextmanager
def staged_file(final: Path) -> Iterator[Path]:
    """Yield the temporary path to write ``final``'s content to; renamed onto ``final`` when
    the block ends normally (replacing it at once), removed when it raises (``final`` is then
    left as it was, and an ``Interrupted`` says so)."""
    temp = partial_name(final)
    try:
        yield temp
        os.replace(temp, final)
    except Interrupted as stop:
        stop.add_note(f"{final} left as it was")
        raise
    finally:
        temp.unlink(missing_ok=True)


@contextmanager
def staged_directory(final: Path, prog: str) -> Iterator[Path]:
    """Yield a hidden staging directory to write a command's outputs into; when the block ends
    normally, each of its entries replaces the entry of the same name in ``final`` (created
    if missing; signals deferred meanwhile). When the block raises, the staging directory is
    removed: nothing of the run reaches ``final``, and an ``Interrupted`` says so."""
    created = not final.exists()
    final.mkdir(exist_ok=True)
    staging = Path(tempfile.mkdtemp(dir=final, prefix=f".{prog}.partial-"))
    moved = False
    try:
        yield staging
        with SIGNALS.deferred():
            _move_entries(staging, final, prog)
            moved = True
    except Interrupted as stop:
        stop.add_note(f"its outputs in {final} are complete" if moved
                      else f"nothing written to {final}"
                      + ("" if created else " (left as it was)"))
        raise
    finally:
        shutil.rmtree(staging, ignore_errors=True)
        if created and not moved and not any(final.iterdir()):
            final.rmdir()


def _move_entries(source: Path, target: Path, prog: str) -> None:
    """Rename every entry of ``source`` into ``target``; an entry there of the same name is
    replaced (a directory, e.g. a bag, moved aside first and removed after)."""
    aside = Path(tempfile.mkdtemp(dir=target, prefix=f".{prog}.replaced-"))
    try:
        for entry in sorted(source.iterdir()):
            old = target / entry.name
            if (old.is_dir() and not old.is_symlink()) or (entry.is_dir() and old.exists()):
                os.replace(old, aside / entry.name)
            os.replace(entry, old)
    finally:
        shutil.rmtree(aside, ignore_errors=True)
