"""Clean errors everywhere: every command line and node executable answers a bad value or an
impossible combination with exit code 2 and one line on stderr naming the argument.

One table, ``CASES``: the program, its arguments (``{tmp}``, ``{file}``, ``{bag}``, ... are
paths made by the ``paths`` fixture) and the words the one line must contain (the argument,
and where it helps the reason). Every case runs as its own process, from the source tree,
all of them in parallel with a bound on each (a case that starts flying instead of refusing
fails by that bound, not by hanging the suite). A case passes when the process exits with
code 2, stderr is exactly one non-empty line containing every expected word, and neither
stream holds a Python traceback. The program's name starts the line for the command lines.
An output whose parent directory is missing is refused by every command (the one output rule,
``fsw_bringup_scripts.cli``), and nothing is created.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy")

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from fsw_bringup_scripts.bag_tools import main as bag_main

ROOT = Path(__file__).resolve().parents[1]
#: Longest a case may take, s: refusing is a matter of a Python start and the imports.
CASE_TIMEOUT_S = 60.0
#: Cases run at once (each is mostly a Python start: imports, little computation).
WORKERS = 4

MODULES = {
    "fsw-run": "fsw_bringup_scripts.run",
    "fsw-demo": "fsw_bringup_scripts.demo",
    "fsw-offdesign": "fsw_bringup_scripts.offdesign",
    "fsw-envelope": "fsw_bringup_scripts.envelope",
    "fsw-model": "fsw_bringup_scripts.model_cli",
    "fsw-bag": "fsw_bringup_scripts.bag_tools",
    "fsw-record": "fsw_bringup_scripts.record",
    "fsw-fit": "fsw_bringup_scripts.fit_cli",
    "fsw-paper": "fsw_bringup_scripts.paper_cli",
    "plant_node": "fsw_plant.plant_node",
    "sas_node": "fsw_sas.sas_node",
    "gust_node": "fsw_gust.gust_node",
    "gain_scheduler": "fsw_sas.scheduler_node",
}


@dataclass(frozen=True)
class Case:
    """``program`` run with ``args``; its one stderr line must contain every word of ``says``."""

    program: str
    args: tuple[str, ...]
    says: tuple[str, ...]

    @property
    def id(self) -> str:
        return f"{self.program} {' '.join(self.args)}"


def case(program: str, args: str, *says: str) -> Case:
    return Case(program, tuple(args.split()), says)


def ros(program: str, param: str, *says: str) -> Case:
    """A node executable with ``--ros-args -p PARAM`` (``NAME:=VALUE``)."""
    return Case(program, ("--ros-args", "-p", param), says)


GUST = "--nodes plant,sas,gust"
#: The words of the one output rule's refusal: an output's parent must exist.
NO_PARENT = ("not an existing directory",)
CASES = [
    # fsw-run: numbers, names, choices, combinations, the bag path
    case("fsw-run", "--velocity 50", "--velocity", "[100, 3000]"),
    case("fsw-run", "--velocity fast", "--velocity", "fast"),
    case("fsw-run", "--velocity nan", "--velocity", "finite"),
    case("fsw-run", "--dt 0", "--dt"),
    case("fsw-run", "--dt -0.001", "--dt"),
    case("fsw-run", f"--dt 0.00005 {GUST}", "--dt", "gust"),
    case("fsw-run", "--duration -1", "--duration"),
    case("fsw-run", "--duration inf", "--duration", "finite"),
    case("fsw-run", "--nodes plant,autopilot", "--nodes", "autopilot"),
    case("fsw-run", "--nodes ,", "--nodes"),
    case("fsw-run", "--nodes plant,plant", "--nodes", "twice"),
    case("fsw-run", "--nodes plant,sas,injector,gust", "--nodes", "injector", "gust"),
    case("fsw-run", "--processes three", "--processes"),
    case("fsw-run", "--executor multi", "--executor"),
    case("fsw-run", "--mode warp", "--mode"),
    case("fsw-run", "--state-subscribers -1", "--state-subscribers"),
    case("fsw-run", "--state-subscribers two", "--state-subscribers"),
    case("fsw-run", "--design elastic", "--design"),
    case("fsw-run", "--design-velocity 5000", "--design-velocity"),
    case("fsw-run", "--rigid --design flexible --duration 1", "--design", "Z_T"),
    case("fsw-run", f"--seed -1 {GUST}", "--seed"),
    case("fsw-run", "--seed 1.5", "--seed"),
    case("fsw-run", f"--gust-pulse 1e6 {GUST}", "--gust-pulse"),
    case("fsw-run", "--gust-pulse 8.73", "--gust-pulse", "injector"),
    case("fsw-run", "--alpha0 nan", "--alpha0"),
    case("fsw-run", "--alpha0 1.0", "--alpha0", "departure"),
    case("fsw-run", "--bag /proc/fsw/bag", "--bag"),
    case("fsw-run", "--bag {file}/bag", "--bag"),
    case("fsw-run", "--bag {dir}", "--bag", "exists"),
    case("fsw-run", "--bag {tmp}/missing/bag", "--bag", *NO_PARENT),
    case("fsw-run", "--processes per-node --bag {tmp}/b", "--bag", "one"),
    case("fsw-run", "--graph plant,nope", "--graph", "nope"),
    case("fsw-run", "--nodes sas --graph plant", "--graph", "sas"),
    case("fsw-run", "--speed 1000", "--speed"),
    case("fsw-run", "--hardware f16", "--hardware", "f16"),
    case("fsw-run", "--hardware x29 --dt 0.0003", "--dt", "x29"),
    case("fsw-run", "--hardware x29 --sensor-seed -1", "--sensor-seed"),
    # fsw-demo
    case("fsw-demo", "--duration 0 --output {tmp}/demo1", "--duration"),
    case("fsw-demo", "--duration 20 --output {tmp}/demo2", "--duration"),
    case("fsw-demo", "--gust initial --duration -1 --output {tmp}/demo3", "--duration"),
    case("fsw-demo", "--dt 0 --output {tmp}/demo4", "--dt"),
    case("fsw-demo", "--dt 0.5 --output {tmp}/demo5", "--dt"),
    case("fsw-demo", "--dt x --output {tmp}/demo6", "--dt"),
    case("fsw-demo", "--gust gusty --output {tmp}/demo7", "--gust"),
    case("fsw-demo", "--storage zip --output {tmp}/demo8", "--storage"),
    case("fsw-demo", "--executor multi --output {tmp}/demo9", "--executor"),
    case("fsw-demo", "--output /proc/fsw/out", "--output"),
    case("fsw-demo", "--output {file}", "--output"),
    case("fsw-demo", "--output {tmp}/missing/demo", "--output", *NO_PARENT),
    # fsw-offdesign
    case("fsw-offdesign", "--velocity 50", "--velocity"),
    case("fsw-offdesign", "--velocity abc", "--velocity"),
    case("fsw-offdesign", "--velocity 2500", "--velocity", "schedule"),
    case("fsw-offdesign", "--duration 0", "--duration"),
    case("fsw-offdesign", "--duration -3", "--duration"),
    case("fsw-offdesign", "--duration 1e9", "--duration"),
    case("fsw-offdesign", "--design elastic", "--design"),
    case("fsw-offdesign", "--executor multi", "--executor"),
    # fsw-envelope (each case with its own --output: nothing is flown)
    case("fsw-envelope", "--start 50 --output {tmp}/e1", "--start"),
    case("fsw-envelope", "--end fast --output {tmp}/e2", "--end"),
    case("fsw-envelope", "--start 1000 --end 1000 --output {tmp}/e3", "--end"),
    case("fsw-envelope", "--acceleration 0 --output {tmp}/e4", "--acceleration"),
    case("fsw-envelope", "--acceleration 1e-9 --output {tmp}/e5", "--acceleration"),
    case("fsw-envelope", "--fixed 5000 --output {tmp}/e6", "--fixed"),
    case("fsw-envelope", "--threshold -1 --output {tmp}/e7", "--threshold"),
    case("fsw-envelope", "--dt 0 --output {tmp}/e8", "--dt"),
    case("fsw-envelope", "--seed -1 --output {tmp}/e9", "--seed"),
    case("fsw-envelope", "--design elastic --output {tmp}/e10", "--design"),
    case("fsw-envelope", "--flights fixed,loop --output {tmp}/e11", "--flights"),
    case("fsw-envelope", "--processes three --output {tmp}/e12", "--processes"),
    case("fsw-envelope", "--output /proc/fsw/out", "--output"),
    case("fsw-envelope", "--output {file}", "--output"),
    case("fsw-envelope", "--output {tmp}/missing/envelope", "--output", *NO_PARENT),
    case("fsw-envelope", "--hardware f16 --output {tmp}/e13", "--hardware"),
    case("fsw-envelope", "--hardware x29 --dt 0.0003 --output {tmp}/e14", "--dt", "x29"),
    case("fsw-envelope", "--blend-time -1 --output {tmp}/e15", "--blend-time"),
    # fsw-model
    case("fsw-model", "eig --velocity 50", "--velocity"),
    case("fsw-model", "eig --velocity x", "--velocity"),
    case("fsw-model", "eig", "--velocity"),
    case("fsw-model", "plot", "command", "plot"),
    case("fsw-model", "export --velocity 1000 --output {tmp}/m.txt", "--output"),
    case("fsw-model", "export --velocity 1000 --output /proc/fsw/m.json", "--output"),
    case("fsw-model", "export --velocity 1000 --output {file}/m.json", "--output"),
    case("fsw-model", "export --velocity 1000 --output {tmp}/missing/m.json", "--output",
         *NO_PARENT),
    case("fsw-model", "locus --points 1 --output {tmp}/l.png", "--points"),
    case("fsw-model", "locus --from 1500 --to 1000 --output {tmp}/l.png", "--to"),
    case("fsw-model", "locus --output /proc/fsw/l.png", "--output"),
    case("fsw-model", "locus --output {tmp}/missing/l.png", "--output", *NO_PARENT),
    case("fsw-model", "margins --velocity 1400 --design canard --rigid", "--rigid"),
    case("fsw-model", "margins --velocity 1400 --design both --delay 0.01", "--delay"),
    case("fsw-model", "margins --velocity 1400 --design both --dt 0", "--dt"),
    case("fsw-model", "margins --velocity 1400 --design nope", "--design"),
    case("fsw-model", "margins --velocity 1400 --design both --z-t-dot-weight -1",
         "--z-t-dot-weight"),
    case("fsw-model", "margins --velocity 1400 --design rigid --z-t-dot-weight 0.2",
         "--z-t-dot-weight", "rigid"),
    case("fsw-model", "export --velocity 1000 --hardware x29 --dt 0.0003 --output {tmp}/h.json",
         "--dt", "x29"),
    case("fsw-model", "export --velocity 1000 --dt 0.001 --output {tmp}/h2.json", "--dt"),
    case("fsw-model", "margins --velocity 1000 --design both --hardware nope", "--hardware"),
    case("fsw-model", "margins --velocity 1000 --design both --law designed", "--law"),
    # fsw-bag
    case("fsw-bag", "", "command"),
    case("fsw-bag", "info {tmp}/missing", "missing"),
    case("fsw-bag", "info {file}", "not a rosbag2 bag"),
    case("fsw-bag", "info {corrupt}", "metadata.yaml"),
    case("fsw-bag", "info {killed}", "fsw-bag recover"),
    case("fsw-bag", "info {truncated}", "truncated"),
    case("fsw-bag", "plot {empty} --topic /fsw/state --field alpha --output {tmp}/e.png",
         "/fsw/state", "no messages"),
    case("fsw-bag", "plot {bag} --topic /fsw/nope --field alpha --output {tmp}/n.png",
         "--topic", "/fsw/nope"),
    case("fsw-bag", "plot {bag} --topic /fsw/state --field beta --output {tmp}/b.png",
         "--field", "beta"),
    case("fsw-bag", "plot {bag} --topic /fsw/state --field velocity.alpha --output {tmp}/v.png",
         "--field", "velocity"),
    case("fsw-bag", "plot {bag} --topic /fsw/state --field alpha --output /proc/fsw/a.png",
         "--output"),
    case("fsw-bag", "plot {bag} --topic /fsw/state --field alpha --output {tmp}/a.xyz",
         "--output"),
    case("fsw-bag", "plot {bag} --topic /fsw/state --field alpha --output {tmp}/missing/a.png",
         "--output", *NO_PARENT),
    case("fsw-bag", "recover {tmp}/missing", "missing"),
    case("fsw-bag", "recover {bag}", "metadata.yaml"),
    case("fsw-bag", "recover {garbage}", "not an MCAP file"),
    # fsw-record
    case("fsw-record", "", "--output"),
    case("fsw-record", "-o /proc/fsw/bag", "--output"),
    case("fsw-record", "-o {file}/bag", "--output"),
    case("fsw-record", "-o {dir}", "--output", "exists"),
    case("fsw-record", "-o {tmp}/missing/bag", "--output", *NO_PARENT),
    case("fsw-record", "-o {tmp}/r1 --duration 0", "--duration"),
    case("fsw-record", "-o {tmp}/r2 --duration abc", "--duration"),
    case("fsw-record", "-o {tmp}/r3 --duration inf", "--duration"),
    case("fsw-record", "-o {tmp}/r4 --flush-period 0", "--flush-period"),
    case("fsw-record", "-o {tmp}/r5 --storage zip", "--storage"),
    case("fsw-record", "-o {tmp}/r6 --topic not/a/full/topic", "--topic"),
    case("fsw-record", "-o {tmp}/r7 --ros-args -p use_sim_time", "-p use_sim_time"),
    # fsw-fit: the output is checked before the fit
    case("fsw-fit", "--output /proc/fsw/p.json", "--output"),
    case("fsw-fit", "--output {dir}", "--output"),
    case("fsw-fit", "--output {file}/p.json", "--output"),
    case("fsw-fit", "--output {tmp}/missing/p.json", "--output", *NO_PARENT),
    case("fsw-fit", "--output {tmp}/fit.json --bogus", "--bogus"),
    # fsw-paper
    case("fsw-paper", "", "--output"),
    case("fsw-paper", "--output /proc/fsw/out", "--output"),
    case("fsw-paper", "--output {file}", "--output"),
    case("fsw-paper", "--output {tmp}/missing/a/b", "--output", *NO_PARENT),
    # node executables: --ros-args -p NAME:=VALUE
    ros("plant_node", "velocity_ft_s:=50", "velocity_ft_s"),
    ros("plant_node", "velocity_ft_s:=fast", "velocity_ft_s", "fast"),
    ros("plant_node", "dt:=0", "dt"),
    ros("plant_node", "mode:=warp", "mode", "warp"),
    ros("plant_node", "duration:=-1", "duration"),
    ros("plant_node", "flexible:=maybe", "flexible"),
    ros("plant_node", "velocty_ft_s:=1000", "velocty_ft_s", "unknown"),
    ros("plant_node", "initial_state:=[0.0,1.0]", "initial_state"),
    ros("plant_node", "aircraft_file:=/nonexistent.json", "/nonexistent.json"),
    case("plant_node", "--ros-args -p velocity_ft_s", "velocity_ft_s"),
    case("plant_node", "--ros-args --params-file /nonexistent.yaml", "/nonexistent.yaml"),
    case("plant_node", "--ros-args --bogus", "--bogus"),
    case("plant_node", "--bogus", "--bogus"),
    ros("sas_node", "gains.G_y:=[1.0]", "gains"),
    ros("sas_node", "feedback:=magic", "feedback"),
    ros("sas_node", "velocity_ft_s:=0", "velocity_ft_s"),
    ros("sas_node", "gains.measurements:=[u0,bogus,theta,q]", "bogus"),
    ros("sas_node", "blend_tme:=1.0", "blend_tme", "unknown"),
    ros("gust_node", "gust_type:=hurricane", "gust_type"),
    ros("gust_node", "dt:=0", "dt"),
    ros("gust_node", "seed:=-1", "seed"),
    ros("gust_node", "stick_variance:=-1.0", "stick_variance"),
    ros("gain_scheduler", "velocity_ft_s:=0", "velocity_ft_s"),
    ros("gain_scheduler", "schedule_file:=/nonexistent.json", "/nonexistent.json"),
    ros("gain_scheduler", "rho:=0", "rho"),
]


@pytest.fixture(scope="module")
def paths(tmp_path_factory) -> dict[str, str]:
    """The files the cases refer to: a regular file, a directory, bags good and bad."""
    tmp = tmp_path_factory.mktemp("cli_errors")
    (tmp / "regular").write_text("a regular file\n")
    (tmp / "existing").mkdir()
    typestore = get_typestore(Stores.ROS2_JAZZY)
    joint_state = typestore.types["sensor_msgs/msg/JointState"]
    header = typestore.types["std_msgs/msg/Header"]
    time_msg = typestore.types["builtin_interfaces/msg/Time"]

    def write_bag(path: Path, messages: int) -> None:
        writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
        writer.open()
        connection = writer.add_connection("/fsw/state", joint_state.__msgtype__,
                                           typestore=typestore)
        for k in range(messages):
            msg = joint_state(header=header(stamp=time_msg(sec=0, nanosec=k * 1_000_000),
                                            frame_id=""),
                              name=["alpha"], position=np.array([0.001 * k]),
                              velocity=np.zeros(0), effort=np.zeros(0))
            writer.write(connection, k * 1_000_000,
                         typestore.serialize_cdr(msg, joint_state.__msgtype__))
        writer.close()

    write_bag(tmp / "bag", 10)
    write_bag(tmp / "empty", 0)
    write_bag(tmp / "truncated", 200)
    storage = tmp / "truncated" / "truncated.mcap"
    storage.write_bytes(storage.read_bytes()[:-200])     # the summary and footer torn off
    write_bag(tmp / "corrupt", 3)
    (tmp / "corrupt" / "metadata.yaml").write_text("rosbag2_bagfile_information: [unclosed\n")
    write_bag(tmp / "killed", 3)
    (tmp / "killed" / "metadata.yaml").unlink()
    (tmp / "garbage").mkdir()
    (tmp / "garbage" / "garbage.mcap").write_bytes(b"not an mcap file at all")
    return {"tmp": str(tmp), "file": str(tmp / "regular"), "dir": str(tmp / "existing"),
            **{name: str(tmp / name) for name in ("bag", "empty", "truncated", "corrupt",
                                                  "killed", "garbage")}}


@dataclass(frozen=True)
class Outcome:
    code: int | None
    stdout: str
    stderr: str
    seconds: float


def run_case(c: Case, paths: dict[str, str]) -> Outcome:
    argv = [sys.executable, "-m", MODULES[c.program], *(a.format(**paths) for a in c.args)]
    start = time.monotonic()
    try:
        done = subprocess.run(argv, capture_output=True, text=True, timeout=CASE_TIMEOUT_S,
                              cwd=ROOT, env={**os.environ, "PYTHONUNBUFFERED": "1"})
    except subprocess.TimeoutExpired as err:
        return Outcome(None, str(err.stdout or ""), str(err.stderr or ""),
                       time.monotonic() - start)
    return Outcome(done.returncode, done.stdout, done.stderr, time.monotonic() - start)


@pytest.fixture(scope="module")
def outcomes(paths) -> dict[str, Outcome]:
    """Every case's outcome, run in parallel once for the module."""
    with ThreadPoolExecutor(WORKERS) as pool:
        results = dict(zip([c.id for c in CASES],
                           pool.map(lambda c: run_case(c, paths), CASES), strict=True))
    slowest = sorted(results.items(), key=lambda kv: -kv[1].seconds)[:3]
    print("slowest cases: " + "; ".join(f"{k} {o.seconds:.1f} s" for k, o in slowest))
    return results


def test_every_case_id_is_unique():
    assert len({c.id for c in CASES}) == len(CASES)


def test_every_program_is_covered():
    assert {c.program for c in CASES} == set(MODULES)


def test_a_refused_output_creates_nothing(outcomes, paths):
    """Every command refused an output under {tmp}/missing: none created the missing parent."""
    refused = [c for c in CASES if "{tmp}/missing/" in " ".join(c.args)]
    assert {c.program for c in refused} >= {"fsw-run", "fsw-demo", "fsw-envelope", "fsw-model",
                                            "fsw-bag", "fsw-record", "fsw-fit", "fsw-paper"}
    assert all(outcomes[c.id].code == 2 for c in refused)
    assert not (Path(paths["tmp"]) / "missing").exists()


def test_an_empty_bag_has_a_sane_summary(paths, capsys):
    assert bag_main(["info", paths["empty"]]) == 0
    out = capsys.readouterr().out
    assert "messages: 0" in out and "no messages" in out and "/fsw/state" in out
    assert "start:" not in out and "-9223372036" not in out


@pytest.mark.parametrize("c", CASES, ids=[c.id for c in CASES])
def test_bad_argument_is_one_line_and_exit_2(c: Case, outcomes, paths):
    out = outcomes[c.id]
    shown = f"exit {out.code} after {out.seconds:.1f} s\nstderr:\n{out.stderr[-3000:]}\n" \
            f"stdout:\n{out.stdout[-1000:]}"
    assert out.code is not None, f"no answer within {CASE_TIMEOUT_S} s: {shown}"
    assert "Traceback" not in out.stderr + out.stdout, shown
    assert out.code == 2, shown
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, shown
    (line,) = lines
    for word in (c.program, *c.says):
        assert word.format(**paths) in line, f"{word!r} not in the line: {shown}"
