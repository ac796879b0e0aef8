"""A campaign's tasks: a block of realizations of one case, flown by ``fsw_sas.batch`` and
stored as one Parquet file under a deterministic key.

``tasks(campaign)`` cuts every case into blocks of ``campaign.block`` realizations; a task's
key is its case's key and its block number, and its result lives at
``RESULTS/<case key>/<block>.parquet``, written to a temporary name and renamed (a file that
exists is complete). ``run_task`` is what a Dask worker runs: it flies the block on one BLAS
thread and writes one row per realization (the seed, the steps flown, why it departed, the
steps with a limit active, and per statistics signal the mean square over the statistics
window and the peak |value|, the fraction of the window above each level, and who flew it:
the run, host:pid and the Dask worker's address).
``missing(tasks, results)`` lists the tasks without a result: a resumed campaign flies only
those.
"""

from __future__ import annotations

import functools
import os
import socket
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fsw_bringup_scripts.campaign_signals import deterministic_signals, noise_inputs
from fsw_bringup_scripts.campaign_spec import GRAPH_FAULT_KINDS, Campaign, CaseSpec
from fsw_gust.gust_params import default_config
from fsw_plant.actuators import DEFAULT_LIMITS
from fsw_plant.contract.units import M_PER_FT
from fsw_plant.paper import DESIGN_VELOCITY, DESIGN_WEIGHTS
from fsw_plant.velocity_profile import VelocityProfile
from fsw_sas.batch import BatchCase, BatchFlight, Fault
from fsw_sas.control_law import ControlLaw
from fsw_sas.designs import design_law, scheduled_law
from fsw_sas.structural import recommended_law


@dataclass(frozen=True)
class Task:
    """Realizations ``first`` .. ``first + len(seeds) - 1`` of ``case`` (block ``block``)."""

    case: CaseSpec
    block: int
    first: int
    seeds: tuple[int, ...]
    levels: tuple[tuple[str, float], ...] = ()

    @property
    def key(self) -> str:
        return f"{self.case.key}-{self.block:05d}"

    def path(self, results: Path) -> Path:
        return Path(results) / self.case.key / f"{self.block:05d}.parquet"

    def label(self) -> str:
        return (f"{self.case.label()}; realizations {self.first}-"
                f"{self.first + len(self.seeds) - 1} (seeds {self.seeds[0]}-{self.seeds[-1]})")


def tasks(campaign: Campaign) -> list[Task]:
    """Every task of ``campaign``, case by case, block by block."""
    seeds = campaign.seeds()
    out = []
    for case in campaign.cases:
        for block, first in enumerate(range(0, len(seeds), campaign.block)):
            out.append(Task(case, block, first, tuple(seeds[first:first + campaign.block]),
                            campaign.levels))
    return out


def missing(all_tasks: list[Task], results: Path) -> list[Task]:
    """The tasks whose result file does not exist yet."""
    return [t for t in all_tasks if not t.path(results).exists()]


@functools.lru_cache(maxsize=1)
def _schedule():
    """The gain scheduler node's default schedule (its parameter defaults)."""
    from fsw_sas.schedule import synthesize_schedule
    from fsw_sas.scheduler_params import SPECS
    d = {spec.name: spec.default for spec in SPECS}
    weights = {k: float(d[k]) for k in ("rho", "gamma", "beta", "tau_n", "z_t_dot_weight",
                                        "z_t_weight")}
    return synthesize_schedule(np.asarray(d["grid_ft_s"], dtype=float),
                               flexible=bool(d["flexible_design"]), **weights)


@functools.lru_cache(maxsize=64)
def law_of(design: str, velocity_ft_s: float) -> ControlLaw:
    """The law of ``design`` (campaign_spec.DESIGNS) flown at ``velocity_ft_s`` ft/s: fixed
    gains designed at the paper's 1000 ft/s, or the schedule's law at the velocity."""
    if design == "rigid":
        return design_law(DESIGN_VELOCITY)
    if design in DESIGN_WEIGHTS:
        gamma, beta = DESIGN_WEIGHTS[design]
        return design_law(DESIGN_VELOCITY, flexible=True, gamma=gamma, beta=beta)
    if design == "recommended":
        return recommended_law(DESIGN_VELOCITY)
    if design == "schedule":
        return scheduled_law(_schedule(), velocity_ft_s, "campaign schedule")
    raise ValueError(f"unknown design {design!r}")


def signal_config(case: CaseSpec):
    """The gust node's configuration of the case (SI): Dryden at the case's first airspeed,
    the stick noise."""
    return default_config(gust_type="dryden" if case.turbulence_ft_s > 0.0 else "none",
                          dryden_sigma=case.turbulence_ft_s * M_PER_FT,
                          dryden_length=case.length_ft * M_PER_FT,
                          velocity=case.velocity_ft_s * M_PER_FT, stick_noise=case.stick,
                          stick_variance=case.stick_variance, stick_tau=case.stick_tau_s,
                          dt=case.dt)


def batch_case(case: CaseSpec) -> BatchCase:
    """The ``fsw_sas.batch`` case of a campaign case (the flexible aircraft; a fault that only
    the graph flies, a SAS restart, is left out: the batch flies the loop without it)."""
    config = signal_config(case)
    n = case.n_steps
    gust, theta = deterministic_signals(config, n)
    profile = None
    if case.profile is not None:
        profile = VelocityProfile(tuple(t for t, _ in case.profile),
                                  tuple(v for _, v in case.profile))
    faults = ()
    if case.fault is not None and case.fault.kind not in GRAPH_FAULT_KINDS:
        f = case.fault
        faults = (Fault(f.kind, f.name, round(f.time_s / case.dt), f.value),)
    return BatchCase(case.velocity_ft_s, law_of(case.design, case.velocity_ft_s), case.dt, n,
                     profile=profile, limits=DEFAULT_LIMITS if case.limits else None,
                     noise=noise_inputs(config, n), gust_ft_s=gust, theta_c=theta,
                     faults=faults, statistics_start=round(case.statistics_start_s / case.dt))


def level_column(signal: str, level: float) -> str:
    return f"above_{signal}_{level:g}"


def run_task(task: Task, results: str, run: str) -> dict:
    """Fly ``task`` and write its Parquet file (see the module doc); returns the key, the
    flight-steps flown, the seconds it took and who flew it. A task whose file exists is not
    flown again (``stored``)."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    from threadpoolctl import threadpool_limits

    path = task.path(Path(results))
    if path.exists():     # flown already (Dask re-runs a task whose worker died before the
        return {"key": task.key, "flight_steps": 0, "stored": True}   # client had its result)
    start = time.perf_counter()
    with threadpool_limits(1):
        result = BatchFlight(batch_case(task.case)).fly(task.seeds, levels=task.levels)
    flown_by = f"{socket.gethostname()}:{os.getpid()}"
    try:
        from distributed import get_worker
        worker = get_worker().address
    except (ImportError, ValueError):     # not on a Dask worker
        worker = ""
    samples = np.maximum(result.samples, 1)
    columns = {
        "case": [task.case.key] * len(task.seeds),
        "realization": np.arange(task.first, task.first + len(task.seeds)),
        "seed": np.asarray(task.seeds),
        "steps": result.steps, "samples": result.samples,
        "departed": result.departed, "limited_steps": result.limited_steps,
    }
    for j, signal in enumerate(result.signals):
        columns[f"ms_{signal}"] = result.sumsq[:, j] / samples
        columns[f"peak_{signal}"] = result.peak[:, j]
    for j, (signal, level) in enumerate(task.levels):
        columns[level_column(signal, level)] = result.above[:, j] / samples
    columns["run"] = [run] * len(task.seeds)
    columns["flown_by"] = [flown_by] * len(task.seeds)
    columns["worker"] = [worker] * len(task.seeds)
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(f".{path.name}.{os.getpid()}.partial")
    pq.write_table(pa.table(columns), partial)
    os.replace(partial, path)
    return {"key": task.key, "flight_steps": int(result.steps.sum()),
            "seconds": time.perf_counter() - start, "flown_by": flown_by}


def read_results(all_tasks: list[Task], results: Path):
    """The campaign's table (pyarrow) from the tasks' files that exist, in task order."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    tables = [pq.read_table(t.path(results)) for t in all_tasks if t.path(results).exists()]
    return pa.concat_tables(tables, promote_options="default") if tables else None

