"""Timings of the margins and trade analyses, against a naive per-velocity python-control loop.

Run: python benchmarks/bench_margins.py [--repeats N] [--naive-velocities K]

Prints, for 1000 velocities (300-2500 ft/s, gains fixed at 1000 ft/s): the batched margins
(fsw_sas.cases.case_margins: disk loop at a time and multiloop, classical, stability) of
each design continuous and sampled at 1 ms; the naive equivalent measured in the same run on
K velocities and scaled to 1000 (per velocity: build the named loop with python-control,
control.disk_margins on 500 frequencies, with slycot's ab13md for two inputs, and
control.stability_margins per input), with the ratio; then the fixed-gain stability
boundaries and the Z_T_dot trade family, and the whole beyond-the-paper computation.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import control
import numpy as np

from fsw_sas.cases import CASES, case_margins, loop_arrays
from fsw_sas.flutter import case_boundaries
from fsw_sas.margins import frequency_grid
from fsw_sas.structural import FAMILY, trade_family

VELOCITIES = np.linspace(300.0, 2500.0, 1000)
DESIGNS = ("rigid", "canard", "flaperon", "both")


def timings(fn: Callable[[], object], repeats: int) -> list[float]:
    """Seconds per call of ``fn``, one figure per repeat (after one warm-up call)."""
    fn()
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--naive-velocities", type=int, default=20)
    args = parser.parse_args()
    k = args.naive_velocities
    sub = np.linspace(VELOCITIES[0], VELOCITIES[-1], k)
    print(f"{'path (1000 velocities)':<58} {'median':>9} {'naive':>9} {'ratio':>7}")
    for name in DESIGNS:
        for dt in (None, 1e-3):
            label = f"margins, {name}, " + ("continuous" if dt is None else "sampled 1 ms")
            ts = timings(lambda n=name, d=dt: case_margins(CASES[n], VELOCITIES, dt=d),
                         args.repeats)
            t0 = time.perf_counter()
            naive(name, sub, dt)
            per = (time.perf_counter() - t0) / k * len(VELOCITIES)
            med = statistics.median(ts)
            print(f"{label:<58} {med:8.2f}s {per:8.1f}s {per / med:6.0f}x")
    rows = [
        ("fixed-gain boundaries, 5 designs x (continuous, sampled)",
         lambda: [case_boundaries(c, 1000.0, dt=dt) for c in CASES.values()
                  for dt in (None, 1e-3)]),
        ("Z_T_dot trade family, 3 surface sets x 17 weights",
         lambda: [trade_family(f) for f in FAMILY]),
    ]
    for label, fn in rows:
        print(f"{label:<58} {statistics.median(timings(fn, 1)):8.2f}s")
    from fsw_bringup_scripts.beyond_paper import compute

    t0 = time.perf_counter()
    compute(progress=lambda _: None)
    print(f"{'whole beyond-the-paper computation (fsw-paper sections)':<58} "
          f"{time.perf_counter() - t0:8.2f}s")


if __name__ == "__main__":
    main()
