"""The graph's loop with the SAS's law changes, offline (no ROS): replay and prediction.

``fly_changes`` flies the plant node's ``SampledPlant`` (with or without a velocity profile)
and the SAS node's own ``SasProtocol`` (pairing, blending, limits) step by step, applying each
recorded law change (``fsw_sas.law_record.RecordedChange``, e.g. a bag's ``/fsw/gain_changes``)
just before the sample it first flew. Driven by the bag's gust and stick sequences it is the
graph's flight sample for sample (the graph's test checks it to 1e-9).

On a hardware profile the plant is the plant node's ``HardwarePlant``: the SAS's protocol (its
frame law) reads the sensors at the frame instants, its command reaches the servos after the
computer's delay, every step integrates its gust; ``u`` are then the surface positions and
``saturated`` the steps with a servo limit active.

``fly_schedule`` predicts a scheduled flight without the graph: the scheduler's rule (a push
whenever the airspeed of a sample has moved more than ``threshold_ft_s`` from the velocity of
the last push, the first push at the first sample) with each push flying from the next sample.
In the graph a push arrives a few samples later (the scheduler hears the airspeed, then sets
the SAS's parameters through a service); the recorded changes say exactly when.

Units: the paper's (ft/s, rad, rad/s; gust ft/s positive up); times s, stamps ns.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from fsw_plant.actuators import DEFAULT_LIMITS
from fsw_plant.hardware.plant import HardwarePlant
from fsw_plant.model import SURFACES
from fsw_plant.names import indices
from fsw_plant.sampled_plant import SampledPlant
from fsw_sas.control_law import ControlLaw
from fsw_sas.law_record import RecordedChange
from fsw_sas.sas_frame import Law
from fsw_sas.sas_protocol import Answer, LawChange, SasProtocol, SasSettings

#: The SAS node's defaults: limits counted (saturation), not clipped; 0.5 s blends.
DEFAULT_SETTINGS = SasSettings(dt=0.001, limits=DEFAULT_LIMITS)


@dataclass(frozen=True)
class Flight:
    """Histories at t_k = k dt: states ``x`` (k = 0..N, plant state order), surfaces ``u`` (k
    = 0..N-1, SURFACES order, as the plant applied them), ``velocity`` (airspeed of each
    step, ft/s); ``changes``: each law change as it flew (its first sample's stamp);
    ``departed``: why the plant stopped before N steps ('' if it flew them all);
    ``saturated``: per step, whether the SAS counted its command beyond the actuator limits;
    ``limited_steps``: steps on which the plant's own limits were active."""

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    velocity: np.ndarray
    changes: tuple[RecordedChange, ...]
    departed: str
    saturated: np.ndarray
    limited_steps: int

    def law_velocity(self) -> np.ndarray:
        """The velocity of the gains flown at each step (ft/s): the target of the last change
        that had taken effect (NaN before the first)."""
        out = np.full(len(self.u), np.nan)
        dt_ns = round((self.t[1] - self.t[0]) * 1e9) if len(self.t) > 1 else 1
        for change in self.changes:
            out[change.t_ns // dt_ns:] = change.velocity_ft_s
        return out


def _fly(plant: SampledPlant | HardwarePlant, law: Law, velocity_ft_s: float,
         change_at: Callable[[int], tuple[Law, float] | None],
         gust_ft_s: np.ndarray, theta_c: np.ndarray, settings: SasSettings) -> Flight:
    if len(gust_ft_s) != len(theta_c):
        raise ValueError(f"gust_ft_s and theta_c need one value per step, got "
                         f"{len(gust_ft_s)} and {len(theta_c)}")
    protocol = SasProtocol(law, settings, "/fsw/measurements", "/fsw/pitch_rate_command",
                           lambda: 0.0, velocity_ft_s)
    hardware = isinstance(plant, HardwarePlant)
    names = plant.measurements if hardware else plant.outputs
    dt_ns = round(plant.dt * 1e9)
    xs, us, speeds, changes, saturated = [plant.z if hardware else plant.x], [], [], [], []
    departed, limited = "", 0
    for k in range(len(theta_c)):
        change = change_at(k)
        if change is not None:
            protocol.change_law(*change)
        sec, nanosec = divmod(k * dt_ns, 1_000_000_000)
        protocol.on_command(sec, nanosec, float(theta_c[k]))
        speeds.append(plant.velocity_ft_s)
        answer, before = None, protocol.saturated
        if not hardware or plant.frame_now():
            for action in protocol.on_sample(sec, nanosec, names, plant.measure()):
                if type(action) is Answer:
                    answer = action
                elif type(action) is LawChange:
                    changes.append(RecordedChange(k * dt_ns, action.law, action.velocity_ft_s,
                                                  action.blend_time))
        outcome = _step(plant, answer, float(gust_ft_s[k]))
        saturated.append(outcome.position_limited or outcome.rate_limited if hardware
                         else protocol.saturated > before)
        limited += outcome.position_limited or outcome.rate_limited
        if outcome.departed:
            departed = outcome.departed
            break
        xs.append(plant.z if hardware else plant.x)
        us.append(plant.surfaces() if hardware else plant.held_surfaces())
    return Flight(t=plant.dt * np.arange(len(xs)), x=np.array(xs), u=np.array(us),
                  velocity=np.array(speeds), changes=tuple(changes), departed=departed,
                  saturated=np.array(saturated[:len(us)], dtype=bool), limited_steps=limited)


def _step(plant: SampledPlant | HardwarePlant, answer: Answer | None, gust_ft_s: float):
    """One step of the plant with the SAS's ``answer`` (None: none at this step, hardware)."""
    if isinstance(plant, HardwarePlant):
        if answer is not None:
            surfaces = plant.commanded()
            surfaces[indices(SURFACES, answer.surfaces, "surface")] = answer.u
            plant.command(surfaces)
        return plant.step(gust_ft_s)
    surfaces = plant.held_surfaces()
    surfaces[indices(SURFACES, answer.surfaces, "surface")] = answer.u
    return plant.step(surfaces, gust_ft_s)


def fly_changes(plant: SampledPlant | HardwarePlant, law: Law, velocity_ft_s: float,
                changes: Sequence[RecordedChange], gust_ft_s: np.ndarray,
                theta_c: np.ndarray, settings: SasSettings = DEFAULT_SETTINGS) -> Flight:
    """Fly from the plant's state with ``law`` (gains for ``velocity_ft_s``) and the recorded
    ``changes`` (each applied before the sample stamped ``t_ns``; one at t = 0 replaces
    ``law``), gust (ft/s) and theta_c (rad/s) per step; stops at a departure."""
    dt_ns = round(plant.dt * 1e9)
    by_step = {}
    for change in changes:
        if change.t_ns % dt_ns:
            raise ValueError(f"law change stamped {change.t_ns} ns is not a sample of dt "
                             f"{plant.dt:g} s")
        by_step[change.t_ns // dt_ns] = (change.law, change.velocity_ft_s)
    first = by_step.pop(0, None)
    if first is not None:
        law, velocity_ft_s = first
    return _fly(plant, law, velocity_ft_s, by_step.get, np.asarray(gust_ft_s, dtype=float),
                np.asarray(theta_c, dtype=float), settings)


def fly_schedule(plant: SampledPlant, schedule_law: Callable[[float], ControlLaw],
                 threshold_ft_s: float, gust_ft_s: np.ndarray, theta_c: np.ndarray,
                 settings: SasSettings = DEFAULT_SETTINGS) -> Flight:
    """Predict the scheduled flight: ``schedule_law(V)`` pushed at the first sample and
    whenever the airspeed has moved more than ``threshold_ft_s`` since the last push, each
    flying from the next sample (see the module docstring)."""
    if not threshold_ft_s >= 0.0:
        raise ValueError(f"threshold_ft_s must be >= 0, got {threshold_ft_s!r}")
    pushed = plant.velocity_ft_s

    def change_at(k: int) -> tuple[ControlLaw, float] | None:
        nonlocal pushed
        heard = plant.profile.velocity((k - 1) * plant.dt) if plant.profile else pushed
        if k == 0 or abs(heard - pushed) <= threshold_ft_s:
            return None
        pushed = heard
        return schedule_law(heard), heard

    return _fly(plant, schedule_law(pushed), pushed, change_at,
                np.asarray(gust_ft_s, dtype=float), np.asarray(theta_c, dtype=float), settings)
