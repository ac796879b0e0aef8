"""``fsw-demo``: the design-point closed loop through the node graph, like the paper's Fig. 12.

1000 ft/s, flexible aircraft, the integrated flexible canard design (rho = 25) flown through the
six measurements (u0, n_z, theta, q, Z_T, Z_T_dot), lockstep at dt = 1 ms, the sharp 8.73 ft/s
gust. The gust is modelled by default as its initial-condition equivalent: the aircraft is
suddenly at alpha = 8.73/U rad (0.5 deg) relative to the air, x(0) = (0, 8.73/U, 0, 0, 0, 0),
which is what an impulsive gust that has just passed leaves behind; ``--gust pulse`` instead
injects a one-sample pulse of 8.73 ft/s through /fsw/gust (an impulse of 8.73 dt ft) from the
stand-in injector, ``--gust node`` the same pulse from fsw_gust's gust node (``sharp``,
pulse width dt). Prints a summary, compares with the offline responses computed with the
core, and writes a PNG.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from fsw_bringup_scripts.graph import GraphConfig, Recording, run_lockstep
from fsw_bringup_scripts.injector import pulse
from fsw_plant.ros_units import gust_to_si
from fsw_sas.gain_sets import GainSet, design_gain_set
from fsw_sas.offline import Reference, continuous_impulse, continuous_initial, sampled_loop

GUST_FT_S = 8.73


def settling_time(t: np.ndarray, signal: np.ndarray, fraction: float = 0.05) -> float:
    """Last time |signal| exceeds ``fraction`` of its peak, s."""
    above = np.nonzero(np.abs(signal) > fraction * np.max(np.abs(signal)))[0]
    return float(t[above[-1]]) if len(above) else 0.0


def summary(rec: Recording, velocity_ft_s: float, gains: GainSet,
            gust: str) -> tuple[dict[str, float], Reference]:
    """Peaks, settling time, RMS surfaces, differences from the offline responses; and the
    continuous-time reference."""
    n = len(rec.t) - 1
    dt = float(rec.t[1] - rec.t[0])
    if gust in ("pulse", "node"):
        w = np.zeros(n)
        w[0] = GUST_FT_S
        offline = sampled_loop(velocity_ft_s, True, gains, dt, n, gust_ft_s=w)
        cont = continuous_impulse(velocity_ft_s, True, gains, rec.t, GUST_FT_S * dt)
    else:
        x0 = rec.x[0]
        offline = sampled_loop(velocity_ft_s, True, gains, dt, n, x0=x0)
        cont = continuous_initial(velocity_ft_s, True, gains, rec.t, x0)
    i = {name: rec.states.index(name) for name in ("alpha", "q", "Z_T")}
    return {
        "peak |q| (deg/s)": float(np.degrees(np.max(np.abs(rec.x[:, i["q"]])))),
        "peak |alpha| (deg)": float(np.degrees(np.max(np.abs(rec.x[:, i["alpha"]])))),
        "peak |Z_T| (tip/semispan)": float(np.max(np.abs(rec.x[:, i["Z_T"]]))),
        "q settling time, 5 % (s)": settling_time(rec.t, rec.x[:, i["q"]]),
        "RMS canard (deg)": float(np.degrees(np.sqrt(np.mean(rec.u[:, 0] ** 2)))),
        "max rel. diff. from offline sampled loop": float(
            np.max(np.abs(rec.x - offline.x)) / np.max(np.abs(offline.x))),
        "max rel. diff. of q from continuous time": float(
            np.max(np.abs(rec.x[2:, i["q"]] - cont.x[2:, i["q"]]))
            / np.max(np.abs(cont.x[:, i["q"]]))),
    }, cont


def plot(rec: Recording, cont: Reference, path: str, velocity_ft_s: float) -> None:
    """Pitch rate and alpha vs time (deg/s, deg): graph and continuous-time reference."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(6, 5))
    for ax, name, unit in zip(axes, ("q", "alpha"), ("deg/s", "deg"), strict=True):
        j = rec.states.index(name)
        ax.plot(rec.t, np.degrees(rec.x[:, j]), label="node graph (lockstep)")
        ax.plot(cont.t, np.degrees(cont.x[:, j]), "--", label="continuous time")
        ax.set_ylabel(f"{name} ({unit})")
        ax.grid(True)
    axes[0].legend()
    axes[0].set_title(f"Flexible aircraft, integrated canard design, {velocity_ft_s:g} ft/s")
    axes[1].set_xlabel("t (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def fly(velocity_ft_s: float, gains: GainSet, gust: str, duration: float, dt: float,
        executor: str, quiet: bool = False) -> Recording:
    """Run the lockstep graph once in this process and return what the probe recorded."""
    x0 = [0.0] * 6
    if gust == "initial":
        x0[1] = GUST_FT_S / velocity_ft_s
    gust_node = {"gust_type": "sharp", "gust_amplitude": gust_to_si(GUST_FT_S),
                 "pulse_width": dt, "dt": dt}
    config = GraphConfig(velocity_ft_s=velocity_ft_s, flexible=True, dt=dt, duration=duration,
                         initial_state=x0 if gust == "initial" else [], gains=gains,
                         injection=pulse(GUST_FT_S) if gust == "pulse" else None,
                         gust_parameters=gust_node if gust == "node" else {},
                         executor=executor)
    nodes = {"initial": ("plant", "sas"), "pulse": ("plant", "sas", "injector"),
             "node": ("plant", "sas", "gust")}[gust]

    def progress(t: float) -> None:
        if not quiet:
            print(f"\r  sim t = {t:6.3f} / {duration:g} s", end="", file=sys.stderr, flush=True)

    rec, _ = run_lockstep(config, nodes, progress=progress)
    if not quiet:
        print(file=sys.stderr)
    return rec


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description="Design-point closed loop through the node graph")
    p.add_argument("--gust", choices=("initial", "pulse", "node"), default="initial")
    p.add_argument("--duration", type=float, default=3.0, help="s")
    p.add_argument("--dt", type=float, default=0.001, help="s")
    p.add_argument("--executor", choices=("events", "single"), default="events")
    p.add_argument("--output", default=".", help="directory for fsw_demo_fig12.png")
    args = p.parse_args(argv)
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    png = out / "fsw_demo_fig12.png"
    gains = design_gain_set(1000.0, flexible=True)
    print(f"gains: {gains.description}; measurements {', '.join(gains.measurements)}")
    start = time.monotonic()
    rec = fly(1000.0, gains, args.gust, args.duration, args.dt, args.executor)
    wall = time.monotonic() - start
    values, cont = summary(rec, 1000.0, gains, args.gust)
    print(f"{len(rec.t) - 1} lockstep steps in {wall:.2f} s wall "
          f"({(len(rec.t) - 1) / wall:.0f} steps/s incl. start-up)")
    for key, value in values.items():
        print(f"  {key:45s} {value:.6g}")
    plot(rec, cont, str(png), 1000.0)
    print(f"figure: {png}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
