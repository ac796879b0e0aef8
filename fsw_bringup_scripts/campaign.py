"""``fsw-campaign``: fly a clearance campaign from a spec file on Dask distributed.

    fsw-campaign SPEC [--output DIR] [--scheduler tcp://HOST:PORT] [--workers N]

The spec (``fsw_bringup_scripts.campaign_spec``) makes the cases; each is cut into tasks of
``block`` realizations (``campaign_tasks``). Without ``--scheduler`` the campaign starts a
Dask ``LocalCluster`` on this machine (one single-threaded worker process per core, or
``--workers``); with it, it uses that cluster as it is. Tasks are Dask futures, nothing
else: the scheduler places them, and a task whose worker dies is flown again elsewhere.

Nothing is lost: every task writes its own Parquet file under ``DIR/results`` under its
deterministic key, so a campaign run again after a killed worker, a killed client or a
stopped machine flies only the tasks without a file. A task that fails is reported with its
case and seeds (``DIR/runs/<run>.json``) and the campaign goes on (exit code 1 at the end).
When every task has its file the table is checked (each realization of each case once), and
the statistics, ``summary.csv``, ``summary.md``, ``statistics.json`` and the figures are
written to DIR (``campaign_stats``). A progress line runs on stderr, and the Dask dashboard's
address is printed.

Python: ``run_campaign(load_spec(path), Path(out))`` returns a ``CampaignRun``.
"""

from __future__ import annotations

import json
import logging
import os
import socket
import sys
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from fsw_bringup_scripts.campaign_spec import Campaign, SpecError, load_spec
from fsw_bringup_scripts.cli import (
    Interrupted,
    OneLineArgumentParser,
    number,
    one_line,
    output_dir,
    stoppable,
)

if TYPE_CHECKING:    # the tasks import the designs (python-control): after the arguments
    from fsw_bringup_scripts.campaign_graph import GraphTask
    from fsw_bringup_scripts.campaign_tasks import Task

#: The dashboard port a LocalCluster asks for first (any free port when it is taken).
DASHBOARD_PORT = 8787
#: How long a LocalCluster's workers get to exit at the end, s.
CLOSE_TIMEOUT_S = 60.0


@dataclass
class CampaignRun:
    """What one run did: ``flown`` task keys (this run's), ``skipped`` (files already there),
    ``failures`` (key, case and seeds, error), the table check, the statistics and files."""

    run: str
    flown: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failures: list[dict] = field(default_factory=list)
    flight_steps: int = 0
    seconds: float = 0.0
    complete: bool = False
    problems: list[str] = field(default_factory=list)
    statistics: list = field(default_factory=list)
    written: list[Path] = field(default_factory=list)
    dashboard: str = ""
    graph: list[dict] = field(default_factory=list)
    mismatches: list[dict] = field(default_factory=list)


def check_table(campaign: Campaign, table) -> list[str]:
    """What is wrong with the campaign's table: a duplicate or a missing realization."""
    if table is None:
        return ["no results"]
    cases = table.column("case").to_pylist()
    realizations = table.column("realization").to_pylist()
    seen: dict[tuple[str, int], int] = {}
    for pair in zip(cases, realizations, strict=True):
        seen[pair] = seen.get(pair, 0) + 1
    problems = [f"case {c} realization {r} appears {n} times"
                for (c, r), n in seen.items() if n > 1]
    for case in campaign.cases:
        for r in range(campaign.realizations):
            if (case.key, r) not in seen:
                problems.append(f"case {case.label()} realization {r} is missing")
    return problems


def _free(port: int) -> bool:
    with socket.socket() as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def _client(scheduler: str | None, workers: int | None):
    """A client of the given scheduler, or of a new LocalCluster (its workers' own log lines
    muted: a task's failure reaches the campaign through its future)."""
    from dask.distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler, timeout=30), None
    cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                           processes=True, silence_logs=logging.CRITICAL, dashboard_address=(
                               f":{DASHBOARD_PORT}" if _free(DASHBOARD_PORT) else ":0"))
    return Client(cluster), cluster


class _Progress:
    """One line on stderr: tasks done of all, flight-steps, failures, elapsed time."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.total, self.done, self.failed, self.steps = total, 0, 0, 0
        self.start, self.enabled = time.perf_counter(), enabled
        self.tty = sys.stderr.isatty()
        self._shown = -1

    def update(self, steps: int = 0, failed: bool = False) -> None:
        self.done += 1
        self.failed += failed
        self.steps += steps
        if not self.enabled:
            return
        tenth = self.done * 10 // max(self.total, 1)
        if not self.tty and tenth == self._shown and self.done < self.total:
            return
        self._shown = tenth
        width = 30
        filled = width * self.done // max(self.total, 1)
        elapsed = time.perf_counter() - self.start
        line = (f"fsw-campaign: [{'#' * filled}{'.' * (width - filled)}] {self.done}/"
                f"{self.total} tasks, {self.steps:.3g} flight-steps, {self.failed} failed, "
                f"{elapsed:.0f} s")
        print(("\r" if self.tty else "") + line, end="" if self.tty else "\n",
              file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.enabled and self.tty:
            print(file=sys.stderr)


def fly_tasks(client, todo: list[Task], graphs: list[GraphTask], results: Path,
              run: CampaignRun, progress: _Progress) -> None:
    """Submit ``todo`` and the ``graphs`` as Dask futures and collect them as they finish."""

    from fsw_bringup_scripts.campaign_graph import graph_flight
    from fsw_bringup_scripts.campaign_tasks import run_task

    futures = {client.submit(graph_flight, g.case, g.realization, g.seed, str(results),
                             run.run, g.processes, pure=False,
                             key=f"fsw-campaign-{g.key}-{run.run}"): g
               for g in graphs}
    futures.update({client.submit(run_task, task, str(results), run.run, pure=False,
                                  key=f"fsw-campaign-{task.key}-{run.run}"): task
                    for task in todo})
    try:
        _collect(futures, run, progress)
    except BaseException:     # a signal: nothing more is gathered, nothing more is flown,
        logging.getLogger("distributed").setLevel(logging.CRITICAL)   # and Dask's teardown
        client.cancel(list(futures), force=True)                     # complaints are noise
        raise


def _collect(futures: dict, run: CampaignRun, progress: _Progress) -> None:
    """Record each future's result (or failure) as it finishes."""
    from dask.distributed import as_completed

    for future in as_completed(futures):
        task = futures[future]
        try:
            info = future.result()
        except Exception as err:   # a failed task is reported and the campaign goes on
            run.failures.append({"task": task.key, "case": task.case.label(),
                                 "seeds": list(task.seeds), "error": one_line(err)})
            progress.update(failed=True)
            continue
        if info.get("stored"):
            run.skipped.append(task.key)
            progress.update()
            continue
        run.flown.append(task.key)
        steps = info.get("flight_steps", 0)
        run.flight_steps += steps
        progress.update(steps)


def run_campaign(campaign: Campaign, out: Path, *, scheduler: str | None = None,
                 workers: int | None = None, progress: bool = True,
                 statistics: bool = True) -> CampaignRun:
    """Fly the tasks of ``campaign`` that have no result in ``out/results`` yet, then (when
    every task has one) check the table and write the statistics (see the module doc)."""
    from fsw_bringup_scripts.campaign_graph import graph_tasks, read_graph
    from fsw_bringup_scripts.campaign_tasks import missing, read_results, tasks

    results = out / "results"
    results.mkdir(parents=True, exist_ok=True)
    run = CampaignRun(time.strftime("%Y%m%dT%H%M%S") + "-" + uuid.uuid4().hex[:6])
    all_tasks = tasks(campaign)
    todo = missing(all_tasks, results)
    all_graphs = graph_tasks(campaign)
    graphs = missing(all_graphs, results)
    run.skipped = [t.key for t in all_tasks + all_graphs if t not in todo + graphs]
    start = time.perf_counter()
    if todo or graphs:
        client, cluster = _client(scheduler, workers)
        try:
            run.dashboard = client.dashboard_link or ""
            print(f"fsw-campaign: {len(todo)} of {len(all_tasks)} tasks and {len(graphs)} of "
                  f"{len(all_graphs)} graph flights to fly on "
                  f"{len(client.scheduler_info()['workers'])} workers; dashboard "
                  f"{run.dashboard or 'not available'}", flush=True)
            bar = _Progress(len(todo) + len(graphs), progress)
            try:
                fly_tasks(client, todo, graphs, results, run, bar)
            finally:
                bar.close()
        finally:
            client.close()
            if cluster is not None:
                cluster.close(timeout=CLOSE_TIMEOUT_S)
    run.seconds = time.perf_counter() - start
    table = read_results(all_tasks, results)
    run.problems = check_table(campaign, table)
    run.problems += [f"graph flight {g.case.label()} realization {g.realization} is missing"
                     for g in all_graphs if not g.path(results).exists()]
    run.graph = read_graph(all_graphs, results)
    run.mismatches = [row for row in run.graph if not row["agrees"]]
    run.complete = not run.problems
    if run.complete and statistics:
        from fsw_bringup_scripts.campaign_stats import (
            case_statistics,
            write_figures,
            write_summary,
        )
        run.statistics = case_statistics(campaign, table, run.graph)
        run.written = write_summary(run.statistics, out) + write_figures(run.statistics, out)
    runs = out / "runs"
    runs.mkdir(exist_ok=True)
    (runs / f"{run.run}.json").write_text(json.dumps({
        "run": run.run, "flown": run.flown, "skipped": run.skipped, "failures": run.failures,
        "flight_steps": run.flight_steps, "seconds": run.seconds, "complete": run.complete,
        "problems": run.problems[:100], "dashboard": run.dashboard,
        "graph_flights": len(run.graph), "mismatches": run.mismatches}, indent=1))
    return run


@stoppable("fsw-campaign")
def main(argv: list[str] | None = None) -> int:
    p = OneLineArgumentParser(prog="fsw-campaign", description=__doc__.split("\n\n")[0])
    p.add_argument("spec", help="campaign spec file (.toml, or .yaml with pyyaml)")
    p.add_argument("--output", type=output_dir, default=Path("out/campaign"),
                   help="directory of the results, statistics and figures (default "
                        "out/campaign); a campaign run again here resumes")
    p.add_argument("--scheduler", help="address of a running Dask scheduler, "
                                       "tcp://HOST:PORT (default: a LocalCluster here)")
    p.add_argument("--workers", type=number(low=1, integer=True), default=None,
                   help="worker processes of the LocalCluster (default: one per core)")
    p.add_argument("--no-progress", action="store_true", help="no progress line on stderr")
    args = p.parse_args(argv)
    if args.scheduler and not args.scheduler.startswith(("tcp://", "tls://", "inproc://")):
        p.error(f"argument --scheduler: {args.scheduler!r} is not an address "
                "(tcp://HOST:PORT)")
    if args.scheduler and args.workers:
        p.error("argument --workers: a running cluster's workers are its own (--scheduler)")
    try:
        campaign = load_spec(Path(args.spec))
    except SpecError as err:
        p.error(f"argument spec: {one_line(err)}")
    try:
        run = run_campaign(campaign, args.output, scheduler=args.scheduler,
                           workers=int(args.workers) if args.workers else None,
                           progress=not args.no_progress)
    except Interrupted as stop:
        stop.add_note(f"the tasks stored in {args.output / 'results'} stay: run again to "
                      "resume")
        raise
    except OSError as err:
        print(f"fsw-campaign: error: {one_line(err)}", file=sys.stderr)
        return 1
    for failure in run.failures:
        print(f"fsw-campaign: task failed: {failure['case']}, seeds {failure['seeds'][0]}-"
              f"{failure['seeds'][-1]}: {failure['error']}", file=sys.stderr)
    print(f"fsw-campaign: run {run.run}: flew {len(run.flown)} tasks ({run.flight_steps:,} "
          f"flight-steps) in {run.seconds:.1f} s, {len(run.skipped)} already stored, "
          f"{len(run.failures)} failed")
    for row in run.mismatches:
        print(f"fsw-campaign: graph mismatch: case {row['case']} realization "
              f"{row['realization']} (seed {row['seed']}): largest difference "
              f"{row['max_difference']:.3g}", file=sys.stderr)
    if run.graph:
        print(f"fsw-campaign: {len(run.graph)} graph flights, {len(run.mismatches)} "
              "mismatches with the offline loop")
    if run.complete:
        for path in run.written:
            print(f"fsw-campaign: wrote {path}")
    else:
        print(f"fsw-campaign: incomplete: {len(run.problems)} problems, first: "
              f"{run.problems[0]}", file=sys.stderr)
    return 0 if run.complete and not run.failures and not run.mismatches else 1


if __name__ == "__main__":
    sys.exit(main())
