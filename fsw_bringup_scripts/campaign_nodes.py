"""One campaign graph flight with one process per node, and the SAS-restart fault.

``fly_per_node(config, domain, ...)`` starts the plant, the SAS and the gust node as their
own executables (``python -m fsw_plant.plant_node`` ...), each with a parameter file made
from the ``GraphConfig``, on ROS domain ``domain`` with LOCALHOST discovery, and records
``/fsw/state`` and ``/fsw/surfaces`` with a ``Probe`` in this process. The plant waits for
two ``/fsw/state`` observers in other processes (the gust node and the probe) before step 0,
so the probe misses no sample. With ``restart_step`` the SAS process is SIGKILLed as soon as
the probe has seen the state of that step, and a new SAS process is started at once; the
flight goes on when it answers (lockstep: the plant holds the step it is on and publishes it
again until a SAS answers). Every child is killed and reaped on the way out.

``replay(plant, law, gust, theta_c, answers)`` flies the offline loop (``fsw_sas.offline.fly``
step for step) but takes the graph's recorded answer wherever it differs from the law's: the
steps where it did are the answers the restart changed, and the replayed states must equal the
graph's bit for bit (nothing else differed).
"""

from __future__ import annotations

import numbers
import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import rclpy

from fsw_bringup_scripts.graph import GraphConfig, Probe, Recording
from fsw_bringup_scripts.run import DRAIN_S
from fsw_gust import gust_params
from fsw_plant import plant_params
from fsw_plant.contract.runtime import make_executor
from fsw_plant.model import SURFACES
from fsw_plant.names import indices
from fsw_plant.sampled_plant import SampledPlant
from fsw_sas import sas_params
from fsw_sas.control_law import ControlLaw

#: The node modules started, in order, with their node names.
NODE_MODULES = (("sas", "fsw_sas.sas_node", sas_params.NODE_NAME),
                ("gust", "fsw_gust.gust_node", gust_params.NODE_NAME),
                ("plant", "fsw_plant.plant_node", plant_params.NODE_NAME))
#: ``/fsw/state`` observers outside the plant's process: the gust node and the probe.
STATE_OBSERVERS = 2
#: How long a node process gets to exit on SIGINT at the end before it is killed, s.
EXIT_S = 5.0
#: Executor spin period while waiting on the probe, s.
SPIN_S = 0.02


@dataclass(frozen=True)
class NodeFlight:
    """What a per-node flight recorded; ``killed_at_step``: the last step the probe had seen
    when the SAS was killed (-1: no restart), ``stall_s``: the longest wall time between two
    new states after the kill (the loop standing while the new SAS starts)."""

    recording: Recording
    killed_at_step: int = -1
    stall_s: float = 0.0


def _yaml_value(value: object) -> str:
    """A parameter value in the parameter file's YAML (floats at full precision)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return repr(float(value))
    if isinstance(value, str):
        return "'" + value.replace("'", "''") + "'"
    return "[" + ", ".join(_yaml_value(v) for v in value) + "]"


def parameter_file(directory: Path, node: str, values: dict[str, object]) -> Path:
    """Write ``values`` as ``node``'s ROS parameter file in ``directory``; returns its path."""
    lines = [f"{node}:", "  ros__parameters:"]
    lines += [f"    {name}: {_yaml_value(value)}" for name, value in values.items()]
    path = Path(directory) / f"{node}.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path


def node_parameters(config: GraphConfig) -> dict[str, dict[str, object]]:
    """Each node's parameters (kind -> name -> value) for a per-node flight of ``config``."""
    plant = {p.name: p.value for p in config.plant_parameters()}
    plant["min_state_subscribers"] = STATE_OBSERVERS
    return {"plant": plant, "sas": {p.name: p.value for p in config.sas_parameters()},
            "gust": dict(config.gust_parameters)}


def fly_per_node(config: GraphConfig, domain: int, wall_timeout: float,
                 restart_step: int | None = None) -> NodeFlight:
    """Fly ``config`` (plant, SAS, gust node) with one process per node on ``domain``; see
    the module doc. TimeoutError if the plant does not reach its duration in
    ``wall_timeout`` s, RuntimeError if a node process exits early."""
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain),
           "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    children: dict[str, subprocess.Popen] = {}
    probe = executor = None
    with tempfile.TemporaryDirectory(prefix="fsw-campaign-nodes-") as directory:
        values = node_parameters(config)
        files = {kind: parameter_file(Path(directory), name, values[kind])
                 for kind, _, name in NODE_MODULES}
        logs: dict[str, Path] = {}

        def start(kind: str) -> subprocess.Popen:
            module = next(m for k, m, _ in NODE_MODULES if k == kind)
            logs[kind] = Path(directory) / f"{kind}-{len(logs)}.log"
            with logs[kind].open("w") as log:
                children[kind] = subprocess.Popen(
                    [sys.executable, "-m", module, "--ros-args", "--params-file",
                     str(files[kind])], env=env, stdout=log, stderr=subprocess.STDOUT)
            return children[kind]

        try:
            probe = Probe(context)
            executor = make_executor("single", context)
            executor.add_node(probe)
            for kind, _, _ in NODE_MODULES:
                start(kind)
            step_ns = round(config.dt * 1e9)
            end_ns = round(config.duration / config.dt) * step_ns
            killed_at, stall, newest, advanced = -1, 0.0, -1, time.monotonic()
            deadline = time.monotonic() + wall_timeout
            while end_ns not in probe.states:
                if time.monotonic() > deadline:
                    raise TimeoutError(f"the per-node graph did not finish within "
                                       f"{wall_timeout:g} s of wall time")
                executor.spin_once(timeout_sec=SPIN_S)
                seen = max(probe.states, default=-1) // step_ns
                if seen > newest:
                    now = time.monotonic()
                    if killed_at >= 0:
                        stall = max(stall, now - advanced)
                    newest, advanced = seen, now
                if restart_step is not None and killed_at < 0 and seen >= restart_step:
                    children["sas"].send_signal(signal.SIGKILL)
                    children["sas"].wait(timeout=EXIT_S)
                    killed_at = seen
                    start("sas")
                for kind, proc in children.items():
                    if proc.poll() is not None and (kind != "plant" or proc.returncode):
                        tail = " ".join(logs[kind].read_text().split()[-40:])
                        raise RuntimeError(f"the {kind} node exited with {proc.returncode}: "
                                           f"{tail}")
            settle = time.monotonic() + DRAIN_S     # the last surfaces reach the probe
            while time.monotonic() < settle:
                executor.spin_once(timeout_sec=SPIN_S)
            return NodeFlight(probe.recording(), killed_at, stall)
        finally:
            for proc in children.values():
                if proc.poll() is None:
                    proc.send_signal(signal.SIGINT)
            for proc in children.values():
                try:
                    proc.wait(timeout=EXIT_S)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait(timeout=EXIT_S)
            if executor is not None:
                executor.shutdown(timeout_sec=2.0)
            if probe is not None:
                probe.destroy_node()
            if context.ok():
                rclpy.shutdown(context=context)


@dataclass(frozen=True)
class Replay:
    """The offline loop replayed on a graph's answers: its states, the steps whose recorded
    answer differed from the law's (``changed``)."""

    x: np.ndarray
    changed: tuple[int, ...]


def replay(plant: SampledPlant, law: ControlLaw, gust_ft_s: np.ndarray, theta_c: np.ndarray,
           answers: np.ndarray) -> Replay:
    """Fly ``plant`` with ``law`` as ``fsw_sas.offline.fly`` does (no limits, no departure
    check: a graph flight that flew to its end), taking ``answers[k]`` (the law's surfaces, rad)
    wherever it differs from the law's command at step k; see the module doc."""
    rows = indices(plant.outputs, law.measurements, "output")
    columns = indices(SURFACES, law.surfaces, "surface")
    xs, changed = [plant.x], []
    for k in range(min(len(theta_c), len(answers))):
        surfaces = plant.held_surfaces()
        u = law.command(plant.measure()[rows], surfaces[columns], float(theta_c[k]))
        if not np.array_equal(u, answers[k]):
            changed.append(k)
            u = np.asarray(answers[k], dtype=float)
        surfaces[columns] = u
        plant.step(surfaces, float(gust_ft_s[k]))
        xs.append(plant.x)
    return Replay(np.array(xs), tuple(changed))
