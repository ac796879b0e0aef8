"""Command-line helpers shared by the bringup tools: one-line errors and argparse types.

Every command answers a bad value or an impossible combination with exit code 2 and one line
on stderr, ``PROG: error: argument OPTION: REASON`` (``OneLineArgumentParser``). The type
functions below check a value while the arguments are parsed, before anything heavy is
imported: numbers (finite, in a range, integers), node lists, and output paths, which are
probed (a directory made and removed where the output will go) so that a path that cannot
be written is refused at once instead of after the work.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import NoReturn

#: The nodes a graph run can start (fsw_bringup_scripts.graph builds them).
NODES = ("plant", "sas", "injector", "gust", "scheduler")
#: Nodes that publish /fsw/gust: a graph may hold one of them.
GUST_SOURCES = ("injector", "gust")
#: Exit code of a scenario command whose aircraft departed (the flight is reported).
EXIT_DEPARTED = 3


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
    """Why nothing can be created in ``directory`` or in its nearest existing ancestor ('' if
    it can: a temporary directory is made there and removed)."""
    existing = directory
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        return f"{existing} is not a directory"
    try:
        Path(tempfile.mkdtemp(dir=existing, prefix=".fsw-write-test-")).rmdir()
    except OSError as err:
        return f"cannot write in {existing}: {err.strerror or err}"
    return ""


def _require_writable_parent(text: str, path: Path, verb: str) -> None:
    """Raise ``ArgumentTypeError`` ("cannot VERB TEXT: why") unless ``path``'s parent is an
    existing directory this process can write in."""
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
    """argparse type: a directory to write into, created with its parents if missing."""
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text} is not a directory")
    problem = _writable_dir_problem(path)
    if problem:
        raise argparse.ArgumentTypeError(f"cannot write into {text}: {problem}")
    return path
