"""Offline references for the node graph, computed with the core only (no ROS).

``fly`` / ``sampled_loop`` fly the graph's own loop offline: the same ``SampledPlant`` step the
plant node uses and the same ``ControlLaw.command`` the SAS node uses, one after the other, so
the graph equals this loop by construction (its tests check it over DDS to 1e-9).
``continuous_initial`` and ``continuous_impulse`` are the continuous-time closed loop
(Eqs. 9/12) the sampled loop converges to as dt -> 0; ``stick_rms`` the stationary RMS of
the surfaces under the pilot's stick noise, sampled-data and continuous. All in the paper's
units.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from fsw_plant.model import SURFACES, linearize
from fsw_plant.names import indices
from fsw_plant.paper import STICK_VARIANCE
from fsw_plant.sampled_plant import SampledPlant
from fsw_sas.control_law import ControlLaw
from fsw_sas.implementation import output_feedback_loop
from fsw_sas.rms import rms_activity, sampled_stick_rms


@dataclass(frozen=True)
class SampledResponse:
    """Histories at t_k = k dt: states x_k (k = 0..N), measurements y_k and commands u_k
    (k = 0..N-1); ``departed``: why the loop stopped before N steps ('' if it did not; then
    the last command is the one that would have departed); ``limited_steps``: steps on which
    an actuator limit was active (the plant's limits, if it has any)."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    u: np.ndarray
    departed: str = ""
    limited_steps: int = 0


@dataclass(frozen=True)
class Reference:
    """t (s), states x (N+1, n) in the plant's state order, surfaces u (N+1, m) (rad)."""

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    states: tuple[str, ...]


def fly(plant: SampledPlant, law: ControlLaw, gust_ft_s: np.ndarray,
        theta_c: np.ndarray) -> SampledResponse:
    """Fly ``plant`` with ``law`` for N = len(theta_c) steps from its current state: gust
    (ft/s, positive up) and theta_c (rad/s) per step; stops at a departure. The plant's
    surfaces outside the law keep their held values."""
    rows = indices(plant.outputs, law.measurements, "output")
    columns = indices(SURFACES, law.surfaces, "surface")
    xs, ys, us = [plant.x], [], []
    departed, limited = "", 0
    for k in range(len(theta_c)):
        y = plant.measure()
        surfaces = plant.held_surfaces()
        u = law.command(y[rows], surfaces[columns], float(theta_c[k]))
        surfaces[columns] = u
        ys.append(y)
        us.append(u)
        outcome = plant.step(surfaces, float(gust_ft_s[k]))
        limited += outcome.position_limited or outcome.rate_limited
        departed = outcome.departed
        if departed:
            break
        xs.append(plant.x)
    return SampledResponse(t=plant.dt * np.arange(len(xs)), x=np.array(xs), y=np.array(ys),
                           u=np.array(us), departed=departed, limited_steps=limited)


def sampled_loop(velocity_ft_s: float, flexible: bool, law: ControlLaw, dt: float,
                 n_steps: int, x0: np.ndarray | None = None,
                 gust_ft_s: np.ndarray | None = None,
                 theta_c: np.ndarray | None = None) -> SampledResponse:
    """The graph's sampled-data loop offline from x0 (default trim): gust (ft/s) and theta_c
    (rad/s) per step (default zero)."""
    plant = SampledPlant(velocity_ft_s, dt, flexible=flexible, x0=x0)
    gust = np.zeros(n_steps) if gust_ft_s is None else np.asarray(gust_ft_s, dtype=float)
    stick = np.zeros(n_steps) if theta_c is None else np.asarray(theta_c, dtype=float)
    return fly(plant, law, gust, stick)


def _loop(velocity_ft_s: float, flexible: bool, law: ControlLaw) -> control.StateSpace:
    return output_feedback_loop(linearize(float(velocity_ft_s), flexible=flexible), law)


def continuous_initial(velocity_ft_s: float, flexible: bool, law: ControlLaw, t: np.ndarray,
                       x0: np.ndarray) -> Reference:
    """Continuous closed-loop response from x(0) = x0, no gust, no stick."""
    loop = _loop(velocity_ft_s, flexible, law)
    response = control.initial_response(loop, T=t, X0=x0)
    m = len(law.surfaces)
    return Reference(t=np.asarray(t), x=np.asarray(response.states).T,
                     u=np.asarray(response.outputs)[-m:].T, states=tuple(loop.state_labels))


def continuous_impulse(velocity_ft_s: float, flexible: bool, law: ControlLaw, t: np.ndarray,
                       area_ft: float) -> Reference:
    """Continuous closed-loop state response to a gust impulse of ``area_ft`` (ft/s x s)."""
    loop = _loop(velocity_ft_s, flexible, law)
    x_jump = np.asarray(loop.B)[:, loop.input_labels.index("gust")] * area_ft
    response = control.initial_response(loop, T=t, X0=x_jump)
    m = len(law.surfaces)
    return Reference(t=np.asarray(t), x=np.asarray(response.states).T,
                     u=np.asarray(response.outputs)[-m:].T, states=tuple(loop.state_labels))


def stick_rms(velocity_ft_s: float, flexible: bool, law: ControlLaw, dt: float, *,
              tau_n: float | None = None, variance: float = STICK_VARIANCE,
              ) -> tuple[dict[str, float], dict[str, float]]:
    """Stationary RMS (rad) of each of ``law.surfaces`` under the stick noise (tau_n s, None
    = the fitted value; variance (rad/s)^2): (sampled-data loop at ``dt`` s, continuous loop)."""
    plant = SampledPlant(velocity_ft_s, dt, flexible=flexible)
    rows = indices(plant.outputs, law.measurements, "output")
    cols = indices(SURFACES, law.surfaces, "surface")
    u_rms, _ = sampled_stick_rms(plant.Ad, plant.Bd[:, cols], plant.C[rows],
                                 plant.D[np.ix_(rows, cols)], law, dt, tau_n=tau_n,
                                 variance=variance)
    continuous = rms_activity(_loop(velocity_ft_s, flexible, law), tau_n=tau_n,
                              variance=variance)
    return (dict(zip(law.surfaces, u_rms.tolist(), strict=True)),
            {s: continuous[s] for s in law.surfaces})
