"""What docs/running.md says about the commands, generated or read back for the tests.

    python -m fsw_bringup_scripts.command_docs          # check: exit 1 if the table is stale
    python -m fsw_bringup_scripts.command_docs --write  # rewrite it from the record

How long the commands take: ``benchmarks/time_commands.py`` runs them and writes the record
``benchmarks/command_times.json`` (wall time of each run, s; the date, commit, cores and load
average of the sitting); ``times_table`` renders it between ``<!-- generated: command times
-->`` and ``<!-- end generated -->`` in docs/running.md, and ``tests/test_docs_commands.py``
fails when the two differ.

What each command writes: the table "What each command writes" lists the files by hand;
``listed_files`` reads a command's row back (```fig01.png`-`fig15.png``` stands for the
numbered run) for the tests that compare it with what the command wrote.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

from fsw_bringup_scripts.contract_docs import DOCS, stale_tables

RECORD = Path(__file__).resolve().parents[1] / "benchmarks" / "command_times.json"
RUNNING = DOCS / "running.md"


def times_table(record: dict | None = None) -> str:
    """The record (default: RECORD's) as a Markdown table, and the sitting it was measured in."""
    record = json.loads(RECORD.read_text()) if record is None else record
    rows = ["| command | wall time, s | runs |", "|---|---|---|"]
    for entry in record["commands"]:
        seconds = entry["seconds"]
        span = f"{min(seconds):.0f}" if round(min(seconds)) == round(max(seconds)) else (
            f"{min(seconds):.0f}-{max(seconds):.0f}")
        rows.append(f"| `{entry['command']}` | {span} | {len(seconds)} |")
    load = ", ".join(f"{x:.1f}" for x in record["load_average"])
    rows += ["", f"Measured on {record['date']} at commit {record['commit']}, "
             f"{record['cpus']} cores, load average {load} at the start."]
    return "\n".join(rows)


TABLES = {"command times": ("running.md", times_table)}


def listed_files(command: str) -> set[str]:
    """The names docs/running.md's table "What each command writes" lists for ``command`` (the
    row whose first cell starts with it), numbered runs expanded."""
    for line in RUNNING.read_text().splitlines():
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        if len(cells) == 2 and cells[0].startswith(f"`{command} "):
            return _expand(cells[1])
    raise LookupError(f"docs/running.md lists no files for {command}")


def _expand(cell: str) -> set[str]:
    """The backticked names of a table cell; ```a01.png`-`a15.png``` is a01.png ... a15.png."""
    names: set[str] = set()
    for first, last in re.findall(r"`([^`]+)`(?:-`([^`]+)`)?", cell):
        if not last:
            names.add(first)
            continue
        (head, low, tail), (_, high, _) = (re.fullmatch(r"(\D*)(\d+)(.*)", n).groups()
                                           for n in (first, last))
        names |= {f"{head}{k:0{len(low)}d}{tail}" for k in range(int(low), int(high) + 1)}
    return names


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="command_docs", description=__doc__.split("\n")[0])
    parser.add_argument("--write", action="store_true", help="rewrite the stale table")
    args = parser.parse_args(argv)
    stale = stale_tables(write=args.write, tables=TABLES)
    for name in stale:
        print(f"{'rewrote' if args.write else 'stale'}: {name}", file=sys.stderr)
    return 1 if stale and not args.write else 0


if __name__ == "__main__":
    raise SystemExit(main())
