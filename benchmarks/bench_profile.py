"""What flying a velocity profile costs: the model grid's error, the step, the lockstep graph.

    python benchmarks/bench_profile.py [--steps 20000] [--repeats 3]

- Interpolation error: the grid's (Ad, Bd, C, D) at the midpoints between its 1 ft/s points
  against linearizing and discretizing at that exact speed, 600-2400 ft/s (largest entry
  difference over the matrix's largest entry).
- Build time of the grid (600-2400 ft/s, flexible, dt = 1 ms) and the pure step cost
  (``SampledPlant.step``) at a fixed velocity and on the profile.
- Lockstep throughput of the one-process graph (plant + injector + SAS, flexible design) at
  1000 ft/s and on a 600 -> 2400 ft/s ramp over the same steps, interleaved, median of
  ``--repeats``; the ratio is the issue's figure (target >= 0.8).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from fsw_bringup_scripts.graph import GraphConfig, make_factories
from fsw_bringup_scripts.injector import calm
from fsw_plant.contract.runtime import StopFlag, init_context, make_executor, spin_until
from fsw_plant.linear_model import linear_model
from fsw_plant.sampled_plant import SampledPlant, discretize, model_grid
from fsw_plant.velocity_profile import VelocityProfile
from fsw_sas.designs import design_law

DT = 0.001
LOW, HIGH = 600.0, 2400.0


def interpolation_error() -> tuple[float, float]:
    """(worst relative error, speed where it occurs) at the grid's midpoints."""
    grid = model_grid(LOW, HIGH, DT)
    worst, where = 0.0, LOW
    for v in grid.velocities[:-1] + 0.5 * (grid.velocities[1] - grid.velocities[0]):
        model = linear_model(float(v), flexible=True)
        Ad, Bd = discretize(model.A, model.B, DT)
        for got, exact in zip(grid.at(float(v)), (Ad, Bd, model.C, model.D), strict=True):
            error = float(np.max(np.abs(got - exact)) / np.max(np.abs(exact)))
            if error > worst:
                worst, where = error, float(v)
    return worst, where


def step_cost(plant: SampledPlant, steps: int) -> float:
    """Seconds per ``SampledPlant.step`` over ``steps`` steps."""
    surfaces = np.zeros(2)
    start = time.perf_counter()
    for _ in range(steps):
        plant.step(surfaces, 0.1)
    return (time.perf_counter() - start) / steps


def graph_rate(steps: int, profile: VelocityProfile | None) -> float:
    """Lockstep steps/s of the one-process graph (counted by the plant)."""
    config = GraphConfig(flexible=True, dt=DT, duration=steps * DT,
                         velocity_profile=profile.flat() if profile else [],
                         law=design_law(1000.0, flexible=True), injection=calm,
                         lockstep_timeout=5.0)
    context = init_context()
    executor = make_executor(config.executor, context)
    stop = StopFlag()
    made = [f(context, stop) for f in make_factories(config, ("plant", "sas", "injector"))]
    for node in made:
        executor.add_node(node)
    try:
        spin_until(executor, stop, 600.0, shutdown=False)
        return made[0].protocol.steps_per_second
    finally:
        executor.shutdown(timeout_sec=2.0)
        for node in made:
            node.destroy_node()
        context.try_shutdown()


def main() -> int:
    p = argparse.ArgumentParser(description="velocity-profile benchmark")
    p.add_argument("--steps", type=int, default=20000, help="lockstep steps per run (>= 1000)")
    p.add_argument("--repeats", type=int, default=3, help="runs per figure (>= 1)")
    args = p.parse_args()
    if args.steps < 1000:
        p.error("argument --steps: must be >= 1000")
    if args.repeats < 1:
        p.error("argument --repeats: must be >= 1")
    ramp = VelocityProfile.ramp(LOW, HIGH, (HIGH - LOW) / (args.steps * DT))
    print("interpolation error at the grid midpoints ...", file=sys.stderr, flush=True)
    worst, where = interpolation_error()
    start = time.perf_counter()
    model_grid(LOW, HIGH, DT)
    build = time.perf_counter() - start
    fixed_step = step_cost(SampledPlant(1000.0, DT), args.steps)
    profile_step = step_cost(SampledPlant(1000.0, DT, profile=ramp), args.steps)
    runs = []
    for r in range(args.repeats):
        print(f"lockstep run {r + 1} of {args.repeats}", file=sys.stderr, flush=True)
        runs.append((graph_rate(args.steps, None), graph_rate(args.steps, ramp)))
    fixed, profiled = (statistics.median(column) for column in zip(*runs, strict=True))
    print(f"\nmodel grid {LOW:g}-{HIGH:g} ft/s every 1 ft/s, flexible, dt = {DT:g} s")
    print(f"  largest interpolation error   {worst:.2e} of the largest entry "
          f"(at {where:g} ft/s)")
    print(f"  grid build                    {build * 1e3:.0f} ms")
    print(f"  SampledPlant.step fixed       {fixed_step * 1e6:.1f} us")
    print(f"  SampledPlant.step on profile  {profile_step * 1e6:.1f} us")
    print(f"\nlockstep one process, {args.steps} steps, median of {args.repeats}")
    print(f"  fixed 1000 ft/s               {fixed:8.0f} steps/s")
    print(f"  ramp {LOW:g} -> {HIGH:g} ft/s       {profiled:8.0f} steps/s")
    print(f"  ratio                         {profiled / fixed:8.2f}   (target >= 0.80)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
