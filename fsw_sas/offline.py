"""Offline references for the node graph, computed with the core only (no ROS).

``sampled_loop`` is the graph's own recursion (fsw_sas.sampled_data) on the same model, gains
and dt; ``continuous_initial`` and ``continuous_impulse`` are the continuous-time closed loop
(Eqs. 9/12) the sampled loop converges to as dt -> 0; ``stick_rms`` the stationary RMS of
the surfaces under the pilot's stick noise, sampled-data and continuous. All in the paper's
units.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from fsw_plant.discrete import discretize
from fsw_plant.model import INPUTS, linearize
from fsw_plant.paper import STICK_VARIANCE
from fsw_sas.gain_sets import GainSet
from fsw_sas.implementation import OutputFeedbackLaw, output_feedback_loop
from fsw_sas.rms import rms_activity, sampled_stick_rms
from fsw_sas.sampled_data import SampledResponse, discrete_law, simulate


@dataclass(frozen=True)
class Reference:
    """t (s), states x (N+1, n) in the plant's state order, surfaces u (N+1, m) (rad)."""

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    states: tuple[str, ...]


def sampled_loop(velocity_ft_s: float, flexible: bool, gains: GainSet, dt: float, n_steps: int,
                 x0: np.ndarray | None = None, gust_ft_s: np.ndarray | None = None,
                 theta_c: np.ndarray | None = None) -> SampledResponse:
    """The graph's sampled-data loop offline: gust (ft/s) and theta_c (rad/s) per step."""
    plant = linearize(float(velocity_ft_s), flexible=flexible)
    Ad, Bd = discretize(plant.A, plant.B, dt)
    law = discrete_law(gains.G_y, gains.G_thetac, gains.feedthrough)
    rows = [plant.output_labels.index(y) for y in gains.measurements]
    cols = [plant.input_labels.index(s) for s in gains.surfaces]
    disturbance = np.zeros((n_steps, len(INPUTS)))
    if gust_ft_s is not None:
        disturbance[:, INPUTS.index("gust")] = gust_ft_s
    x0 = np.zeros(plant.nstates) if x0 is None else np.asarray(x0, dtype=float)
    stick = np.zeros(n_steps) if theta_c is None else np.asarray(theta_c, dtype=float)
    return simulate(Ad, Bd, np.asarray(plant.C), np.asarray(plant.D), law, rows, cols, x0,
                    disturbance, stick, dt)


def _loop(velocity_ft_s: float, flexible: bool, gains: GainSet) -> control.StateSpace:
    plant = linearize(float(velocity_ft_s), flexible=flexible)
    law = OutputFeedbackLaw(G_y=gains.G_y, G_thetac=gains.G_thetac, surfaces=gains.surfaces,
                            outputs=gains.measurements)
    return output_feedback_loop(plant, law)


def continuous_initial(velocity_ft_s: float, flexible: bool, gains: GainSet, t: np.ndarray,
                       x0: np.ndarray) -> Reference:
    """Continuous closed-loop response from x(0) = x0, no gust, no stick."""
    loop = _loop(velocity_ft_s, flexible, gains)
    response = control.initial_response(loop, T=t, X0=x0)
    m = len(gains.surfaces)
    return Reference(t=np.asarray(t), x=np.asarray(response.states).T,
                     u=np.asarray(response.outputs)[-m:].T, states=tuple(loop.state_labels))


def continuous_impulse(velocity_ft_s: float, flexible: bool, gains: GainSet, t: np.ndarray,
                       area_ft: float) -> Reference:
    """Continuous closed-loop state response to a gust impulse of ``area_ft`` (ft/s x s)."""
    loop = _loop(velocity_ft_s, flexible, gains)
    x_jump = np.asarray(loop.B)[:, loop.input_labels.index("gust")] * area_ft
    response = control.initial_response(loop, T=t, X0=x_jump)
    m = len(gains.surfaces)
    return Reference(t=np.asarray(t), x=np.asarray(response.states).T,
                     u=np.asarray(response.outputs)[-m:].T, states=tuple(loop.state_labels))


def stick_rms(velocity_ft_s: float, flexible: bool, gains: GainSet, dt: float, *,
              tau_n: float | None = None, variance: float = STICK_VARIANCE,
              ) -> tuple[dict[str, float], dict[str, float]]:
    """Stationary RMS (rad) of each of ``gains.surfaces`` under the stick noise (tau_n s, None
    = the fitted value; variance (rad/s)^2): (sampled-data loop at ``dt`` s, continuous loop)."""
    plant = linearize(float(velocity_ft_s), flexible=flexible)
    Ad, Bd = discretize(plant.A, plant.B, dt)
    rows = [plant.output_labels.index(y) for y in gains.measurements]
    cols = [plant.input_labels.index(s) for s in gains.surfaces]
    law = discrete_law(gains.G_y, gains.G_thetac, gains.feedthrough)
    D = np.asarray(plant.D)
    u_rms, _ = sampled_stick_rms(Ad, Bd[:, cols], np.asarray(plant.C)[rows],
                                 D[np.ix_(rows, cols)], law, dt, tau_n=tau_n, variance=variance)
    continuous = rms_activity(_loop(velocity_ft_s, flexible, gains), tau_n=tau_n,
                              variance=variance)
    return (dict(zip(gains.surfaces, u_rms.tolist(), strict=True)),
            {s: continuous[s] for s in gains.surfaces})
