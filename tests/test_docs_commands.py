"""docs/running.md's statements about the commands hold: the timing table is the recorded
measurement's, the files it lists for fsw-paper are the ones fsw-paper wrote, and its error
examples are what the commands print."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from fsw_bringup_scripts.command_docs import RECORD, RUNNING, TABLES, listed_files
from fsw_bringup_scripts.contract_docs import stale_tables

ROOT = Path(__file__).resolve().parents[1]
#: Where scripts/test.sh has fsw-paper write before the tests run.
PAPER_OUTPUT = ROOT / "out" / "paper"
#: The console scripts sit beside the interpreter of the installation.
BIN = Path(sys.executable).parent


def test_the_timing_table_is_the_recorded_measurement():
    assert stale_tables(tables=TABLES) == [], "run: python benchmarks/time_commands.py"
    record = json.loads(RECORD.read_text())
    assert record["commands"], "an empty record"
    for entry in record["commands"]:
        assert (BIN / entry["command"].split()[0]).is_file(), entry["command"]
        assert entry["seconds"] and all(s > 0 for s in entry["seconds"]), entry


def test_the_files_listed_for_fsw_paper_are_the_files_it_wrote():
    if not (PAPER_OUTPUT / "report.md").is_file():
        pytest.skip(f"no {PAPER_OUTPUT.relative_to(ROOT)}: scripts/test.sh runs "
                    "fsw-paper --output out/paper before the tests")
    written = {p.name for p in PAPER_OUTPUT.iterdir() if not p.name.startswith(".")}
    listed = listed_files("fsw-paper")
    assert written == listed, (
        f"written, not listed: {sorted(written - listed)}; listed, not written: "
        f"{sorted(listed - written)} (an out/paper from an older run keeps files it no longer "
        "writes: remove it and run fsw-paper --output out/paper)")


def error_examples() -> list[tuple[list[str], str]]:
    """The ``$ COMMAND`` lines of the errors section's example block and the line after each."""
    text = RUNNING.read_text()
    section = text[text.index("## Errors, signals and exit codes"):]
    block = re.search(r"```\n(.*?)```", section, re.DOTALL).group(1).splitlines()
    return [(line[2:].split(), block[i + 1]) for i, line in enumerate(block)
            if line.startswith("$ ")]


def test_the_error_examples_are_what_the_commands_print():
    pytest.importorskip("rclpy")  # fsw-plant-node's example
    examples = error_examples()
    assert len(examples) >= 4

    def answer(argv: list[str]) -> subprocess.CompletedProcess:
        return subprocess.run([str(BIN / argv[0]), *argv[1:]], capture_output=True, text=True,
                              timeout=60, cwd=ROOT)

    with ThreadPoolExecutor(4) as pool:
        answers = list(pool.map(answer, [argv for argv, _ in examples]))
    for (argv, expected), done in zip(examples, answers, strict=True):
        assert done.returncode == 2, (argv, done.stderr)
        assert done.stderr.strip() == expected, argv
