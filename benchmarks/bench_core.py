"""Median timings of the core numerical paths against their targets.

Run: python benchmarks/bench_core.py [--repeats N]

Prints one table row per path: median and best of several repeats, the target, and whether
the median meets it; then the largest relative gain difference between the batched gain
schedule and the one-at-a-time scipy reference measured in the same run.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import control
import numpy as np

from fsw_plant.model import batch_matrices, coefficients, linearize, linearize_batch
from fsw_sas.locus import velocity_locus
from fsw_sas.schedule import synthesize_schedule, synthesize_schedule_scipy


def timings(fn: Callable[[], object], repeats: int, number: int = 1) -> list[float]:
    """Seconds per call of ``fn``, one figure per repeat (each the mean of ``number`` calls)."""
    fn()
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        out.append((time.perf_counter() - t0) / number)
    return out


def _fmt(seconds: float) -> str:
    return f"{seconds * 1e6:9.1f} us" if seconds < 1e-3 else f"{seconds * 1e3:9.2f} ms"


def relative_gain_difference(a, b) -> float:
    """max over velocities of max|G_a - G_b| / max|G_b| (G_y and G_thetac together)."""
    ga = np.concatenate([a.G_y.reshape(len(a.velocities), -1), a.G_thetac], axis=1)
    gb = np.concatenate([b.G_y.reshape(len(b.velocities), -1), b.G_thetac], axis=1)
    return float(np.max(np.abs(ga - gb).max(axis=1) / np.abs(gb).max(axis=1)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args()
    r = args.repeats
    v = np.linspace(500.0, 2000.0, 1000)
    coef = coefficients(flexible=True)
    A, B, C, D = batch_matrices(coef, 1000.0)
    names = {"states": list(coef.states), "inputs": ["flaperon", "canard", "gust"],
             "outputs": list(coef.outputs)}

    rows = [
        ("linearize(1000), flexible: raw matrices (batch_matrices)",
         timings(lambda: batch_matrices(coef, 1000.0), r, 200), 200e-6),
        ("  named control.ss construction alone", timings(
            lambda: control.ss(A[0], B[0], C[0], D[0], **names), r, 200), None),
        ("linearize(1000), flexible: named StateSpace",
         timings(lambda: linearize(1000.0), r, 200), 200e-6),
        ("open-loop root locus, flexible, 1000 velocities (model + eig + tracking)",
         timings(lambda: velocity_locus(linearize_batch(v)[0], v), r), 0.3),
    ]
    schedules = {}
    for flexible in (False, True):
        model = "flexible" if flexible else "rigid"
        rows.append((f"gain schedule, {model} design, 1000 velocities (batched CARE)",
                     timings(lambda f=flexible: synthesize_schedule(v, flexible=f), r), 0.1))
        t0 = time.perf_counter()
        schedules[flexible] = (synthesize_schedule(v, flexible=flexible),
                               synthesize_schedule_scipy(v, flexible=flexible))
        rows.append((f"  scipy solve_continuous_are loop, {model}, 1000 velocities (1 run)",
                     [time.perf_counter() - t0], None))

    print(f"{'path':<76} {'median':>12} {'best':>12} {'target':>10}  ok")
    for label, ts, target in rows:
        tgt = "" if target is None else _fmt(target).strip()
        ok = "" if target is None else ("yes" if statistics.median(ts) < target else "NO")
        print(f"{label:<76} {_fmt(statistics.median(ts)):>12} {_fmt(min(ts)):>12} "
              f"{tgt:>10}  {ok}")
    for flexible, (fast, ref) in schedules.items():
        model = "flexible" if flexible else "rigid"
        print(f"max relative gain difference, batched vs scipy, {model} canard-only design: "
              f"{relative_gain_difference(fast, ref):.2e}")


if __name__ == "__main__":
    main()
