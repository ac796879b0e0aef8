"""Surface RMS under the pilot's stick noise: the lockstep graph against the Lyapunov prediction.

The gust node's stick noise (seeded, V = 0.061 (rad/s)^2, ``stick_tau`` = the fitted tau_n of
the model parameters, the one the design uses by default) drives the flexible design-point
loop with both surfaces (gamma = 1) for 40,000 steps at dt = 10 ms (400 s of sim time). The
measured RMS of each surface must match the stationary RMS of the SAMPLED-DATA loop
(discrete Lyapunov equation, fsw_sas.rms.sampled_stick_rms) within its statistical error.

Error estimate: batch means. After a 5 s transient the run is cut into 20 batches of 19.75 s,
about 60 correlation times of the surfaces (~0.3 s) each, so the batch mean squares are nearly
independent; the standard error of the RMS is std(batch mean squares) / sqrt(20) / (2 RMS).
At dt = 10 ms the sampled loop's RMS is a few per cent above the continuous loop's (printed
beside it), comparable to the statistical error (about 2 %), so only the sampled prediction is
asserted.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("rclpy")

from fsw_bringup_scripts.graph import GraphConfig, run_lockstep
from fsw_plant.parameters import load_parameters
from fsw_sas.designs import design_law
from fsw_sas.offline import stick_rms

DT = 0.01
STEPS = 40_000
TRANSIENT_S = 5.0
BATCHES = 20


def batch_means_rms(u: np.ndarray, batches: int) -> tuple[float, float]:
    """RMS of ``u`` and its standard error from ``batches`` contiguous batch mean squares."""
    usable = len(u) - len(u) % batches
    mean_squares = np.mean(np.reshape(u[:usable] ** 2, (batches, -1)), axis=1)
    rms = float(np.sqrt(np.mean(mean_squares)))
    return rms, float(np.std(mean_squares, ddof=1) / np.sqrt(batches) / (2.0 * rms))


def test_surface_rms_matches_the_sampled_data_lyapunov_prediction(ros_context, capfd):
    tau_n = load_parameters().stick_time_constant
    gains = design_law(1000.0, flexible=True, gamma=1.0, tau_n=tau_n)
    assert gains.surfaces == ("flaperon", "canard")
    config = GraphConfig(velocity_ft_s=1000.0, flexible=True, dt=DT, duration=STEPS * DT,
                         law=gains, gust_parameters={"stick_noise": True, "seed": 11, "dt": DT,
                                                           "stick_tau": tau_n})
    rec, nodes = run_lockstep(config, ("plant", "sas", "gust"), context=ros_context,
                              wall_timeout=60.0)
    assert nodes["plant"].protocol.timeouts == 0
    assert len(rec.t_u) == STEPS + 1
    stationary = rec.t_u >= TRANSIENT_S
    sampled, continuous = stick_rms(1000.0, True, gains, DT, tau_n=tau_n)
    for j, surface in enumerate(gains.surfaces):
        rms, error = batch_means_rms(rec.u[stationary, j], BATCHES)
        predicted = sampled[surface]
        with capfd.disabled():
            print(f"\n{surface}: measured {np.degrees(rms):.4f} +- {np.degrees(error):.4f} deg, "
                  f"sampled-data {np.degrees(predicted):.4f} deg, continuous "
                  f"{np.degrees(continuous[surface]):.4f} deg")
        assert error < 0.04 * predicted  # the run is long enough to test anything
        assert abs(rms - predicted) < 3.0 * error, surface
