"""The flight software in the loop: realizations of a campaign flown through the real graph.

``graph_flight(case, realization, seed, ..., processes)`` flies one realization through the
node graph (the plant, the SAS and the gust node configured with the case's signals and the
realization's seed, in lockstep, on its own ROS domain): in this process
(``fsw_bringup_scripts.graph.run_lockstep``, ``processes = "one"``) or with one process per
node (``fsw_bringup_scripts.campaign_nodes``, ``"per-node"``), and compares the states it
recorded with the single offline flight of the same seed (``fsw_sas.offline.fly`` on the gust
node's signals): the graph must reproduce it bit for bit, and the batched loop
(``fsw_sas.batch``) to 1e-12 (``batch_relative``).

A case with a SAS-restart fault is flown per node, its SAS process SIGKILLed once the step of
``time_s`` is out and started again. The offline loop cannot fly that; what is checked
instead: the flight reaches its end, and the offline loop replayed on the graph's answers
(``campaign_nodes.replay``: the law's command wherever the graph's answer equals it, the
graph's where it does not) reproduces the graph's states bit for bit, so that the answers the
restart changed (``changed_answers``, the steps lost) are all that differed; the surfaces' RMS
of the graph flight and of the undisturbed offline flight are stored beside each other.

A worker process flies its graphs on a domain of ``GRAPH_DOMAINS`` that it claims for its
life (an exclusive lock on ``<tmp>/fsw-campaign-domain-<d>.lock``, the first free one), so that
the graphs of two workers, of this campaign or another on the same machine, never meet;
LOCALHOST discovery keeps them off the network.

The graph flies the cases a graph can fly from its parameters: fixed gains or the schedule's
law at a fixed velocity or along a profile, Dryden and stick; limits and surface or sensor
faults are flown offline only (``graph_case_problem`` says why a case is not). ``agrees``
is the verdict: bit for bit, or for a restart the replay's; a row that does not agree is a
mismatch.
"""

from __future__ import annotations

import fcntl
import os
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fsw_bringup_scripts.campaign_signals import single_signals
from fsw_bringup_scripts.campaign_spec import GRAPH_FAULT_KINDS, Campaign, CaseSpec
from fsw_bringup_scripts.campaign_tasks import batch_case, law_of, signal_config
from fsw_plant.names import indices
from fsw_plant.paper import DESIGN_VELOCITY
from fsw_sas.batch import BatchFlight

#: ROS domains of the campaign's graphs (one per worker; above the tests' 1..200).
GRAPH_DOMAINS = (201, 232)
#: Wall time one graph flight may take at most, s per second of sim time (and at least 60 s).
WALL_PER_SIM_S = 30.0


@dataclass(frozen=True)
class GraphTask:
    """Realization ``realization`` (seed ``seed``) of ``case`` flown through the graph, its
    nodes in one process or one per node (``processes``)."""

    case: CaseSpec
    realization: int
    seed: int
    processes: str = "one"

    @property
    def key(self) -> str:
        return f"{self.case.key}-graph-{self.processes}-{self.realization:06d}"

    @property
    def seeds(self) -> tuple[int, ...]:
        return (self.seed,)

    def path(self, results: Path) -> Path:
        return (Path(results) / "graph" / self.processes / self.case.key
                / f"{self.realization:06d}.parquet")


def graph_tasks(campaign: Campaign) -> list[GraphTask]:
    """The graph flights of ``campaign``: its first ``graph_realizations()`` realizations of
    every case the graph can fly (per node for a SAS restart, else as the spec says)."""
    seeds = campaign.seeds()[:campaign.graph_realizations()]
    return [GraphTask(case, r, seed, "per-node" if restart_step(case) is not None
                      else campaign.graph_processes)
            for case in campaign.cases if not graph_case_problem(case)
            for r, seed in enumerate(seeds)]


def read_graph(flights: list[GraphTask], results: Path) -> list[dict]:
    """The stored comparisons of ``flights`` (those that exist), one dict each."""
    import pyarrow.parquet as pq

    return [pq.read_table(g.path(results)).to_pylist()[0] for g in flights
            if g.path(results).exists()]


def graph_case_problem(case: CaseSpec) -> str:
    """Why the graph cannot fly ``case`` from its parameters ('' if it can)."""
    if case.limits:
        return "actuator limits are flown offline only"
    if case.fault is not None and case.fault.kind not in GRAPH_FAULT_KINDS:
        return "surface and sensor faults are flown offline only"
    return ""


def restart_step(case: CaseSpec) -> int | None:
    """The step after which the case's SAS is restarted (None: no restart)."""
    if case.fault is None or case.fault.kind != "sas_restart":
        return None
    return round(case.fault.time_s / case.dt)


#: The domain this process claimed and its lock file (held open for the life of the process).
_claimed: list = []


def _domain() -> int:
    """This process's graph domain (see the module doc); RuntimeError when all are taken."""
    if not _claimed:
        low, high = GRAPH_DOMAINS
        for domain in range(low, high + 1):
            lock = (Path(tempfile.gettempdir()) / f"fsw-campaign-domain-{domain}.lock").open("a")
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                lock.close()
                continue
            _claimed.extend((domain, lock))
            break
        else:
            raise RuntimeError(f"every graph domain {low}-{high} is taken by another worker "
                               "on this machine")
    return _claimed[0]


def _worker() -> tuple[int, str]:
    """This worker's graph domain and Dask address ('' outside a Dask worker)."""
    try:
        from distributed import get_worker
        address = get_worker().address
    except (ImportError, ValueError):
        address = ""
    return _domain(), address


def graph_config(case: CaseSpec, seed: int):
    """The graph's configuration of one realization (``GraphConfig``)."""
    from dataclasses import fields

    from fsw_bringup_scripts.graph import GraphConfig

    config = signal_config(case)
    gust = {f.name: getattr(config, f.name) for f in fields(config)}
    gust["seed"] = int(seed)
    law_velocity = case.velocity_ft_s if case.design == "schedule" else DESIGN_VELOCITY
    profile = [x for pair in case.profile for x in pair] if case.profile else []
    return GraphConfig(velocity_ft_s=case.velocity_ft_s, velocity_profile=profile,
                       flexible=True, dt=case.dt, duration=case.n_steps * case.dt,
                       law=law_of(case.design, case.velocity_ft_s),
                       law_velocity_ft_s=law_velocity, gust_parameters=gust)


def compare(graph_states: np.ndarray, offline_states: np.ndarray) -> tuple[bool, float]:
    """(bit-identical, largest |difference| over the steps both have; inf if none)."""
    n = min(len(graph_states), len(offline_states))
    same = graph_states.shape == offline_states.shape and np.array_equal(graph_states,
                                                                         offline_states)
    worst = float(np.max(np.abs(graph_states[:n] - offline_states[:n]))) if n else float("inf")
    return same, worst


def graph_flight(case: CaseSpec, realization: int, seed: int, results: str, run: str,
                 processes: str = "one") -> dict:
    """Fly one realization through the graph, compare it with its offline flight, and store
    the comparison (``RESULTS/graph/<processes>/<case>/<realization>.parquet``); returns the
    row (see the module doc)."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    import rclpy

    from fsw_bringup_scripts.campaign_nodes import fly_per_node, replay
    from fsw_bringup_scripts.graph import run_lockstep
    from fsw_plant.contract.runtime import apply_dds_profile
    from fsw_sas.offline import fly

    problem = graph_case_problem(case)
    if problem:
        raise ValueError(f"the graph cannot fly {case.label()}: {problem}")
    restart = restart_step(case)
    if restart is not None and processes != "per-node":
        raise ValueError("a SAS restart is flown with one process per node")
    path = GraphTask(case, realization, seed, processes).path(Path(results))
    if path.exists():     # flown already (see campaign_tasks.run_task)
        return {**pq.read_table(path).to_pylist()[0], "stored": True}
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    apply_dds_profile()
    domain, worker = _worker()
    wall_timeout = max(60.0, WALL_PER_SIM_S * case.duration_s)
    start = time.perf_counter()
    killed_at, stall = -1, 0.0
    if processes == "per-node":
        flown = fly_per_node(graph_config(case, seed), domain, wall_timeout, restart)
        recording, killed_at, stall = flown.recording, flown.killed_at_step, flown.stall_s
    else:
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=domain)
        try:
            recording, _ = run_lockstep(graph_config(case, seed), ("plant", "sas", "gust"),
                                        context=context, wall_timeout=wall_timeout)
        finally:
            if context.ok():
                rclpy.shutdown(context=context)
    seconds = time.perf_counter() - start
    gust, theta = single_signals(signal_config(case), seed, case.n_steps)
    batch = batch_case(case)
    offline = fly(batch.plant(), batch.law, gust, theta)
    identical, worst = compare(recording.x, offline.x)
    answers = recording.u[:, indices(recording.surfaces, batch.law.surfaces, "surface")]
    replayed = replay(batch.plant(), batch.law, gust, theta, answers)
    window = slice(round(case.statistics_start_s / case.dt), case.n_steps)
    full = len(recording.x) == case.n_steps + 1
    batched = BatchFlight(batch).fly([seed], record=True).record[0].x
    scale = np.maximum(np.abs(offline.x).max(axis=0), 1e-300)
    batch_relative = (float((np.abs(batched - offline.x).max(axis=0) / scale).max())
                      if batched.shape == offline.x.shape else float("inf"))
    replay_identical = full and np.array_equal(replayed.x, recording.x)
    row = {"case": case.key, "realization": realization, "seed": seed,
           "processes": processes, "identical": identical,
           "agrees": identical if restart is None else replay_identical,
           "max_difference": worst, "restart_step": -1 if restart is None else restart,
           "killed_at_step": killed_at, "stall_s": stall,
           "changed_answers": len(replayed.changed),
           "first_changed": replayed.changed[0] if replayed.changed else -1,
           "replay_identical": replay_identical,
           "surface_rms_graph": float(np.sqrt(np.mean(answers[window] ** 2))),
           "surface_rms_offline": float(np.sqrt(np.mean(offline.u[window] ** 2))),
           "graph_states": len(recording.x),
           "offline_states": len(offline.x), "batch_relative": batch_relative,
           "domain": domain, "worker": worker, "seconds": seconds, "run": run}
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(f".{path.name}.{os.getpid()}.partial")
    pq.write_table(pa.table({k: [v] for k, v in row.items()}), partial)
    os.replace(partial, path)
    return row
