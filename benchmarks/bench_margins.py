"""Timings of the margins and trade analyses, against a naive per-velocity python-control loop.

Run: python benchmarks/bench_margins.py [--repeats N] [--naive-velocities K] [--blas-threads T]

Prints, for 1000 velocities (300-2500 ft/s, gains fixed at 1000 ft/s): the batched margins
(fsw_sas.cases.case_margins: disk loop at a time and multiloop, classical, stability) of
each design continuous and sampled at 1 ms; the naive equivalent measured in the same run on
K velocities and scaled to 1000 (per velocity: build the named loop with python-control,
control.disk_margins on 500 frequencies, with slycot's ab13md for two inputs, and
control.stability_margins per input), with the ratio; then the fixed-gain stability
boundaries, the Z_T_dot trade family, the rate-limited departures, the fsw-envelope
scenario's offline run and the whole beyond-the-paper computation. Each figure is the median
of the repeats, wall clock and this process's CPU time (on a shared machine the wall clock
includes waiting for a core). BLAS runs with T threads (default 1, as fsw-paper runs it).
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import control
import numpy as np
from threadpoolctl import threadpool_limits

from fsw_plant.velocity_profile import VelocityProfile
from fsw_sas.cases import CASES, case_margins, loop_arrays
from fsw_sas.flutter import case_boundaries
from fsw_sas.margins import frequency_grid
from fsw_sas.saturated import departure_velocity, profile_departure
from fsw_sas.structural import FAMILY, trade_family

VELOCITIES = np.linspace(300.0, 2500.0, 1000)
DESIGNS = ("rigid", "canard", "flaperon", "both")


def timings(fn: Callable[[], object], repeats: int) -> tuple[float, float]:
    """Median (wall, CPU) seconds per call of ``fn`` over ``repeats`` calls after a warm-up."""
    fn()
    wall, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return statistics.median(wall), statistics.median(cpu)


def naive(name: str, velocities: np.ndarray, dt: float | None) -> None:
    """The per-velocity python-control loop the batched path replaces."""
    case = CASES[name]
    omega = frequency_grid(dt)[1:-1] if dt is None else frequency_grid(dt)[1:]
    for v in velocities:
        a = loop_arrays(case, [v])
        A, B, C, D, G = a.A[0], a.B[0], a.C[0], a.D[0], a.G_y[0]
        if dt is None:
            L = control.ss(A, B, -G @ C, -G @ D)
        else:
            n, m = B.shape
            sys_d = control.c2d(control.ss(A, B, np.eye(n), 0.0), dt)
            P = control.ss(np.block([[sys_d.A, np.zeros((n, m))], [np.zeros((m, n + m))]]),
                           np.vstack([sys_d.B, np.eye(m)]), np.hstack([C, D]),
                           np.zeros((C.shape[0], m)), dt)
            K_y, K_u = (x[0] for x in a.sampled_gains)
            L = -(control.ss(K_u, K_y, K_u, K_y, dt) * P)
        control.disk_margins(L, omega)
        closed = control.feedback(L, np.eye(L.ninputs))
        np.linalg.eigvals(closed.A)
        for i in range(L.ninputs):
            control.stability_margins(L[i, i])


def _row(label: str, wall: float, cpu: float, naive_s: float | None = None) -> None:
    ratio = f"{naive_s:8.1f}s {naive_s / wall:6.0f}x" if naive_s is not None else ""
    print(f"{label:<58} {wall:8.2f}s {cpu:8.2f}s {ratio}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--naive-velocities", type=int, default=20)
    parser.add_argument("--blas-threads", type=int, default=1)
    args = parser.parse_args()
    k = args.naive_velocities
    sub = np.linspace(VELOCITIES[0], VELOCITIES[-1], k)
    with threadpool_limits(limits=args.blas_threads, user_api="blas"):
        print(f"{'path (1000 velocities)':<58} {'wall':>9} {'cpu':>9} {'naive':>9} "
              f"{'ratio':>7}")
        for name in DESIGNS:
            for dt in (None, 1e-3):
                label = f"margins, {name}, " + ("continuous" if dt is None else "sampled 1 ms")
                wall, cpu = timings(lambda n=name, d=dt: case_margins(CASES[n], VELOCITIES,
                                                                      dt=d), args.repeats)
                t0 = time.perf_counter()
                naive(name, sub, dt)
                _row(label, wall, cpu, (time.perf_counter() - t0) / k * len(VELOCITIES))
        rows = [
            ("fixed-gain boundaries, 5 designs x (continuous, sampled)",
             lambda: [case_boundaries(c, 1000.0, dt=dt) for c in CASES.values()
                      for dt in (None, 1e-3)]),
            ("Z_T_dot trade family, 3 surface sets x 17 weights",
             lambda: [trade_family(f) for f in FAMILY]),
            ("rate-limited departure (frozen, 5 s), rigid design",
             lambda: departure_velocity(CASES["rigid"], 1000.0, 1000.0, 2500.0,
                                        guess=1694.0)),
            ("fsw-envelope profile 600-2400 ft/s at 30 ft/s^2, rigid design",
             lambda: profile_departure(CASES["rigid"], 1000.0,
                                       VelocityProfile.ramp(600.0, 2400.0, 30.0))),
        ]
        for label, fn in rows:
            _row(label, *timings(fn, 1))
        from fsw_bringup_scripts.beyond_paper import compute

        _row("whole beyond-the-paper computation (fsw-paper sections)",
             *timings(lambda: compute(progress=lambda _: None), 1))


if __name__ == "__main__":
    main()
