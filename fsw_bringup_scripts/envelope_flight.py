"""The envelope scenario through the graph (``fsw_bringup_scripts.envelope_scenario``).

``fly`` runs one flight in one process (``fsw_bringup_scripts.graph_bag.run_recorded``) or one
process per node (this package's ``envelope`` module again, one node each, with the recorder
in the calling process and the plant waiting for it), records it to a bag, and ``analyse``
reads the bag back: the flight, its replay offline through the SAS's own protocol with the
recorded law changes (``fsw_sas.scheduled_flight.fly_changes``, the graph's loop sample for
sample), where it departed, and the linear boundary of the fixed-gain sampled loop
(``fsw_sas.flutter.case_boundaries``; on a hardware profile the frame loop's,
``fsw_sas.hardware_margins.frame_roots``) that departure is compared with.

Units: ft/s and ft/s^2 for speeds and accelerations, s, rad; the gust node's parameters SI.
"""

from __future__ import annotations

import math
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from fsw_bringup_scripts.cli import SIGNALS
from fsw_bringup_scripts.envelope_scenario import Scenario
from fsw_bringup_scripts.graph_bag import BagSamples, read_samples
from fsw_plant.hardware.plant import HardwarePlant
from fsw_plant.hardware.profiles import profile
from fsw_plant.model import SURFACES
from fsw_plant.sampled_plant import SampledPlant
from fsw_sas.cases import CASES
from fsw_sas.flutter import Boundary, case_boundaries, first_instability
from fsw_sas.scheduled_flight import DEFAULT_SETTINGS, Flight, fly_changes

#: Width of the speed bands of the surface RMS, ft/s.
BAND_FT_S = 300.0
#: Wall time a flight may take, s (a 60 s ramp flies in well under a minute).
WALL_TIMEOUT_S = 900.0
#: Wall time the nodes of a per-node flight get to exit after the plant, s.
EXIT_TIMEOUT_S = 10.0


@dataclass(frozen=True)
class Band:
    """A speed band [low, high) ft/s of a flight: surface RMS (rad, by SURFACES name) and the
    fraction of its steps whose command the SAS counted beyond the actuator limits."""

    low: float
    high: float
    rms: dict[str, float]
    saturated: float


@dataclass(frozen=True)
class FlightResult:
    """One recorded flight read back: the bag's samples, its offline replay, the airspeed of
    each recorded step (ft/s) and where the plant departed (None: it flew the whole ramp)."""

    flight: str
    bag: Path
    samples: BagSamples
    replay: Flight
    replay_error: float
    departure_ft_s: float | None
    wall_s: float

    def bands(self) -> list[Band]:
        """The flight per BAND_FT_S speed band: surface RMS and saturated fraction."""
        v, u, saturated = self.replay.velocity[:len(self.replay.u)], self.replay.u, \
            self.replay.saturated
        rows = []
        low = math.floor(v.min() / BAND_FT_S) * BAND_FT_S
        while low <= v.max():
            inside = (v >= low) & (v < low + BAND_FT_S)
            if inside.any():
                rows.append(Band(low, low + BAND_FT_S, {
                    s: float(np.sqrt(np.mean(u[inside, SURFACES.index(s)] ** 2)))
                    for s in SURFACES}, float(np.mean(saturated[inside]))))
            low += BAND_FT_S
        return rows


def _run_children(scenario: Scenario, flight: str, bag: Path,
                  progress: Callable[[float], None] | None) -> None:
    """One process per node, the recorder here; returns when the plant has exited and the
    recorder has taken what the others sent. SIGINT/SIGTERM in a ``stoppable`` command end the
    flight: the children are stopped (SIGTERM), the bag closed, then ``Interrupted``."""
    from fsw_bringup_scripts.record import GRAPH_TOPICS, BagRecorder, open_writer
    from fsw_plant.contract.runtime import (
        drain_executor,
        init_context,
        make_executor,
        stop_processes,
    )
    from fsw_plant.contract.topics import AIRSPEED

    with SIGNALS.deferred():
        context = init_context()
        writer = open_writer(bag)
        recorder = BagRecorder(writer, expected_topics=GRAPH_TOPICS, context=context)
        executor = make_executor("single", context)
        executor.add_node(recorder)
        children: dict[str, subprocess.Popen] = {}
        try:
            for node in scenario.nodes(flight):
                children[node] = subprocess.Popen(
                    [sys.executable, "-m", "fsw_bringup_scripts.envelope", "--child", node,
                     "--flight", flight, *scenario.arguments()])
            deadline = time.monotonic() + WALL_TIMEOUT_S
            plant = children["plant"]
            while plant.poll() is None and time.monotonic() < deadline:
                SIGNALS.raise_if_received()
                executor.spin_once(timeout_sec=0.1)
                if progress is not None:
                    progress(recorder.counts.get(AIRSPEED, 0) * scenario.dt)
            SIGNALS.raise_if_received()
            if plant.poll() is None:
                raise TimeoutError(f"the {flight} flight did not finish within "
                                   f"{WALL_TIMEOUT_S:g} s")
            drain_executor(executor, 0.25, lambda: sum(recorder.counts.values()))
        finally:
            stop_processes(children.values(), signal.SIGTERM, EXIT_TIMEOUT_S)
            recorder.stop()
            executor.shutdown(timeout_sec=1.0)
            recorder.destroy_node()
            writer.close()
            context.try_shutdown()
    failed = {n: c.returncode for n, c in children.items() if c.returncode not in (0, None)}
    if failed:
        raise RuntimeError(f"nodes exited with errors: {failed}")


def fly(scenario: Scenario, flight: str, bag: Path, processes: str = "one",
        progress: Callable[[float], None] | None = None) -> float:
    """Fly ``flight`` through the graph and record it to the new bag ``bag``; the wall time
    (s). ``progress`` is called with the sim time flown (s)."""
    from fsw_bringup_scripts.graph_bag import run_recorded

    start = time.monotonic()
    if processes == "one":
        run_recorded(scenario.config(flight), scenario.nodes(flight), bag,
                     wall_timeout=WALL_TIMEOUT_S, progress=progress)
    elif processes == "per-node":
        _run_children(scenario, flight, bag, progress)
    else:
        raise ValueError(f"processes must be one or per-node, got {processes!r}")
    return time.monotonic() - start


def analyse(scenario: Scenario, flight: str, bag: Path, wall_s: float = math.nan
            ) -> FlightResult:
    """Read a recorded flight back and replay it offline (see the module docstring)."""
    samples = read_samples(bag)
    if len(samples.x) == 0 or not samples.law_changes:
        raise ValueError(f"{bag}: no states or no law changes recorded")
    # Every sample answered: the gust and command of the last state too, so that a departed
    # flight's replay flies the step that departed.
    steps = min(len(samples.gust_ft_s), len(samples.theta_c), scenario.steps)
    law, velocity = scenario.initial_law(flight)
    settings = replace(DEFAULT_SETTINGS, dt=scenario.dt, blend_time=scenario.blend_time)
    if scenario.hardware == "ideal":
        plant = SampledPlant(scenario.start_ft_s, scenario.dt, flexible=True,
                             profile=scenario.profile)
    else:
        plant = HardwarePlant(scenario.start_ft_s, scenario.dt, profile(scenario.hardware),
                              profile=scenario.profile, seed=scenario.sensor_seed)
        settings = replace(settings, limits=None, hardware=scenario.hardware)
    replay = fly_changes(plant, law, velocity, samples.law_changes,
                         samples.gust_ft_s[:steps], samples.theta_c[:steps], settings)
    n = min(len(replay.x), len(samples.x))
    scale = float(np.max(np.abs(replay.x[:n]), axis=0).max())
    error = float(np.max(np.abs(samples.x[:n] - replay.x[:n])) / scale)
    return FlightResult(flight, bag, samples, replay, error,
                        float(replay.velocity[-1]) if replay.departed else None, wall_s)


def fixed_gain_boundary(scenario: Scenario) -> Boundary:
    """The first instability above ``fixed_ft_s`` of the fixed-gain sampled loop at ``dt``:
    the flexible plant with the fixed law (its feedthrough compensation for the design model
    at ``fixed_ft_s``, the mismatch off design included); on a hardware profile the fixed frame
    law's frame loop."""
    law, _ = scenario.initial_law("fixed")
    if scenario.hardware != "ideal":
        from fsw_sas.hardware_margins import frame_roots

        hardware = profile(scenario.hardware)
        roots = frame_roots(hardware, law, scenario.dt)
        states = HardwarePlant(scenario.fixed_ft_s, scenario.dt, hardware).aircraft_states
        return first_instability(roots, states, scenario.fixed_ft_s, "up",
                                 dt=hardware.computer.frame(scenario.dt),
                                 search=scenario.profile.bounds)
    up, _ = case_boundaries(CASES[scenario.design], scenario.fixed_ft_s, dt=scenario.dt,
                            search=scenario.profile.bounds,
                            law=(law.G_y[None], law.G_thetac[None], law.feedthrough[None]))
    return up
