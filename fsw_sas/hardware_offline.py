"""The graph's loop on hardware, offline: the hardware plant and the flight computer's law.

``fly_hardware`` flies a ``fsw_plant.hardware.plant.HardwarePlant`` with a
``fsw_sas.frame_law.FrameLaw``, one plant step after the other, as the nodes will: at each
frame instant the computer reads the sensors, computes u_j from them, its own state and the
stick's theta_c (read at the same instant), advances its state and gives the plant u_j (which
reaches the servos after the delay); every step the plant advances with that step's gust.
Surfaces the law does not drive are commanded to zero. ``fly_profile`` flies a profile by
name: ``ideal`` is ``fsw_sas.offline.fly`` itself on ``fsw_plant.sampled_plant.SampledPlant``
(the paper's model, bit for bit what the project flew before hardware profiles), any other
``fly_hardware``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fsw_plant.hardware.plant import HardwarePlant
from fsw_plant.hardware.profiles import profile
from fsw_plant.model import SURFACES
from fsw_plant.names import indices
from fsw_plant.sampled_plant import SampledPlant
from fsw_sas.control_law import ControlLaw
from fsw_sas.frame_law import FrameLaw
from fsw_sas.hardware_design import HardwareSchedule
from fsw_sas.offline import fly


@dataclass(frozen=True)
class HardwareResponse:
    """A hardware flight: states z_k (k = 0..K, the plant's augmented ``states``), and at the
    frame instants (``frames``, their step numbers) the measurements y and commands u;
    ``departed``; steps with a rate limit and with a travel limit active (any servo), and
    the frames whose command met a rate limit while the servos held it."""

    t: np.ndarray
    z: np.ndarray
    frames: np.ndarray
    y: np.ndarray
    u: np.ndarray
    states: tuple[str, ...]
    departed: str = ""
    rate_limited_steps: int = 0
    position_limited_steps: int = 0
    rate_limited_frames: int = 0

    @property
    def rate_limited_fraction(self) -> float:
        """Share of the commands (frames) that met a rate limit."""
        return self.rate_limited_frames / max(len(self.frames), 1)


def fly_hardware(plant: HardwarePlant, law: FrameLaw | HardwareSchedule, gust_ft_s: np.ndarray,
                 theta_c: np.ndarray, s0: np.ndarray | None = None) -> HardwareResponse:
    """Fly ``plant`` with ``law`` for K = len(theta_c) steps from its current state (gust ft/s
    and theta_c rad/s per plant step; the computer reads theta_c at its frame instants);
    stops at a departure. ``s0``: the law's state at the start (default at rest). A
    schedule gives, at each frame, its law at the plant's airspeed of that step."""
    schedule = law if isinstance(law, HardwareSchedule) else None
    if schedule is not None:
        law = schedule.at(plant.velocity_ft_s)
    rows = indices(plant.measurements, law.measurements, "measurement")
    cols = indices(SURFACES, law.surfaces, "surface")
    s = law.initial_state if s0 is None else np.asarray(s0, dtype=float)
    zs, frames, ys, us = [plant.z], [], [], []
    rate_steps = position_steps = 0
    limited_frames: set[int] = set()
    departed = ""
    full = np.zeros(len(SURFACES))
    for k in range(len(theta_c)):
        if plant.frame_now():
            if schedule is not None:
                law = schedule.at(plant.velocity_ft_s)
            y = plant.measure()
            u = law.command(y[rows], s, float(theta_c[k]))
            s = law.advance(s, u)
            full[cols] = u
            plant.command(full)
            frames.append(plant.k)
            ys.append(y)
            us.append(u)
        outcome = plant.step(float(gust_ft_s[k]))
        if outcome.rate_limited:
            rate_steps += 1
            limited_frames.add((k - plant.delay_steps) // plant.frame_steps)
        position_steps += outcome.position_limited
        departed = outcome.departed
        if departed:
            break
        zs.append(plant.z)
    return HardwareResponse(t=plant.dt * np.arange(len(zs)), z=np.array(zs),
                            frames=np.array(frames, dtype=int), y=np.array(ys),
                            u=np.array(us), states=plant.states, departed=departed,
                            rate_limited_steps=rate_steps,
                            position_limited_steps=position_steps,
                            rate_limited_frames=len(limited_frames))


def fly_profile(hardware: str, velocity_ft_s: float, dt: float, law: ControlLaw | FrameLaw,
                gust_ft_s: np.ndarray, theta_c: np.ndarray, *, x0: np.ndarray | None = None,
                seed: int = 0, flexible: bool = True) -> np.ndarray:
    """The states the graph publishes on /fsw/state (k = 0..K, K = len(theta_c)) when the
    SAS flies ``law`` on the profile named ``hardware`` from ``x0`` (the aircraft's state;
    default trim): ``ideal``, the paper's model with ``fsw_sas.offline.fly``; any other, its
    augmented state with ``fly_hardware`` (sensor noise seeded ``seed``), a ControlLaw with
    its servo-model compensation, as the SAS flies its ``gains.*``. Stops at a departure."""
    hw = profile(hardware)
    if hw.ideal:
        plant = SampledPlant(velocity_ft_s, dt, flexible=flexible, x0=x0)
        return fly(plant, law, gust_ft_s, theta_c).x
    plant = HardwarePlant(velocity_ft_s, dt, hw, flexible=flexible, x0=x0, seed=seed)
    if isinstance(law, ControlLaw):
        law = FrameLaw.compensated(law, hw, dt)
    return fly_hardware(plant, law, gust_ft_s, theta_c).z
