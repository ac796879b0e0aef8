"""The one output rule and the stop signals of every command, as plain objects
(fsw_bringup_scripts.cli): an output's parent must exist; outputs are all or nothing; a signal
is raised at once, or only recorded where an executor spins."""

from __future__ import annotations

import argparse
import os
import signal

import pytest

from fsw_bringup_scripts.cli import (
    SIGNALS,
    Interrupted,
    new_path,
    output_dir,
    output_file,
    staged_directory,
    staged_file,
    stoppable,
)


def entries(directory) -> dict[str, bytes | dict]:
    """Everything under ``directory`` (hidden entries too): file bytes, sub-directories."""
    return {p.name: entries(p) if p.is_dir() else p.read_bytes() for p in directory.iterdir()}


@pytest.mark.parametrize("check", [new_path, output_file, output_dir])
def test_every_output_needs_an_existing_parent(tmp_path, check):
    target = tmp_path / "missing" / "out"
    with pytest.raises(argparse.ArgumentTypeError, match="missing is not an existing directory"):
        check(str(target))
    assert not (tmp_path / "missing").exists()
    assert check(str(tmp_path / "out")) == tmp_path / "out"  # the parent exists: accepted
    assert not (tmp_path / "out").exists()  # and nothing is made before the work


def test_an_output_directory_may_exist_but_not_be_a_file(tmp_path):
    assert output_dir(str(tmp_path)) == tmp_path
    (tmp_path / "file").write_text("x")
    with pytest.raises(argparse.ArgumentTypeError, match="is not a directory"):
        output_dir(str(tmp_path / "file"))


def test_a_staged_file_replaces_the_file_when_complete(tmp_path):
    final = tmp_path / "model.json"
    final.write_text("old")
    with staged_file(final) as temp:
        assert temp.parent == tmp_path and temp.suffix == ".json" and temp.name.startswith(".")
        temp.write_text("new")
        assert final.read_text() == "old"  # nothing under the final name until complete
    assert entries(tmp_path) == {"model.json": b"new"}


def test_an_interrupted_staged_file_leaves_the_file(tmp_path):
    final = tmp_path / "model.json"
    final.write_text("old")
    with pytest.raises(Interrupted) as stop, staged_file(final) as temp:
        temp.write_text("half")
        raise Interrupted(signal.SIGINT)
    assert entries(tmp_path) == {"model.json": b"old"}
    assert stop.value.line("fsw-model") == (
        f"fsw-model: interrupted by SIGINT; {final} left as it was")
    assert stop.value.exit_code == 130


def test_a_staged_directory_moves_its_entries_in_when_complete(tmp_path):
    final = tmp_path / "out"
    (final / "bag").mkdir(parents=True)
    (final / "bag" / "old.mcap").write_bytes(b"old bag")
    (final / "figure.png").write_bytes(b"old figure")
    (final / "kept.txt").write_bytes(b"not ours")
    with staged_directory(final, "fsw-demo") as staging:
        (staging / "bag").mkdir()
        (staging / "bag" / "new.mcap").write_bytes(b"new bag")
        (staging / "figure.png").write_bytes(b"new figure")
        assert (final / "figure.png").read_bytes() == b"old figure"
    assert entries(final) == {"bag": {"new.mcap": b"new bag"}, "figure.png": b"new figure",
                              "kept.txt": b"not ours"}


@pytest.mark.parametrize("existed", [True, False])
def test_an_interrupted_staged_directory_writes_nothing(tmp_path, existed):
    final = tmp_path / "out"
    if existed:
        final.mkdir()
        (final / "figure.png").write_bytes(b"old figure")
    before = entries(tmp_path)
    with pytest.raises(Interrupted) as stop, staged_directory(final, "fsw-paper") as staging:
        (staging / "figure.png").write_bytes(b"half")
        raise Interrupted(signal.SIGTERM)
    assert entries(tmp_path) == before  # a directory the run created is removed with it
    assert stop.value.line("fsw-paper") == (
        f"fsw-paper: interrupted by SIGTERM; nothing written to {final}"
        + (" (left as it was)" if existed else ""))
    assert stop.value.exit_code == 143


def test_a_signal_while_the_outputs_move_in_leaves_them_complete(tmp_path):
    final = tmp_path / "out"
    try:
        with pytest.raises(Interrupted) as stop, staged_directory(final, "fsw-paper") as staging:
            (staging / "report.md").write_text("complete")
            SIGNALS.received = signal.SIGINT  # as if it arrived while the entries are moved
    finally:
        SIGNALS.received = None
    assert entries(final) == {"report.md": b"complete"}
    assert stop.value.line("fsw-paper").endswith(f"its outputs in {final} are complete")


def test_a_signal_raises_at_once_outside_a_deferred_region():
    with SIGNALS.installed(), pytest.raises(Interrupted) as stop:
        os.kill(os.getpid(), signal.SIGTERM)
        for _ in range(1000):  # the handler runs between bytecodes of the main thread
            pass
    assert stop.value.signum == signal.SIGTERM
    assert SIGNALS.received is None  # forgotten after the block: later code is not interrupted


def test_a_deferred_signal_tells_the_listener_and_raises_at_the_end():
    told: list[bool] = []
    ran_on = False
    with (SIGNALS.installed(), pytest.raises(Interrupted) as stop,
          SIGNALS.deferred(lambda: told.append(True))):
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(1000):
            pass
        ran_on = True  # the block was not interrupted: it tears down in order
    assert ran_on and told == [True] and stop.value.signum == signal.SIGINT


def test_installed_restores_the_previous_handlers():
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    with SIGNALS.installed():
        assert signal.getsignal(signal.SIGINT) == SIGNALS.handle
    assert {s: signal.getsignal(s) for s in before} == before


def test_stoppable_turns_an_interruption_into_one_line_and_its_exit_code(capsys):
    def work(_argv):
        error = Interrupted(signal.SIGINT)
        error.add_note("out left as it was")
        raise error

    assert stoppable("fsw-x")(work)([]) == 130
    assert capsys.readouterr().err == "fsw-x: interrupted by SIGINT; out left as it was\n"
    assert stoppable("fsw-run", until_stopped=True)(work)([]) == 0
    assert capsys.readouterr().err == ""
