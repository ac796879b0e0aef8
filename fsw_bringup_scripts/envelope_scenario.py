"""The envelope scenario (pure, no ROS): the flight both of ``fsw-envelope``'s runs share.

The plant flies a constant-acceleration ramp (``velocity_profile``) in Dryden turbulence from
the gust node (its default sigma and seed; the filter at the gust node's ``velocity``), with
the pilot's stick noise. Flight ``fixed``: the SAS keeps one design's gains at
``fixed_ft_s``. Flight ``scheduled``: the SAS starts with the schedule's gains at the start
speed and the gain scheduler follows ``/fsw/airspeed`` (pushing past ``threshold_ft_s``). Both
use one schedule, synthesized on a GRID_STEP_FT_S grid over the ramp, so the fixed gains are
the schedule's at ``fixed_ft_s``. ``fsw_bringup_scripts.envelope_flight`` flies it through the
graph; the report's offline run (``beyond_paper``) flies the same scenario.

On a ``hardware`` profile the plant and the SAS fly the profile (sensor noise seed + 2) and
the schedule is designed on the hardware (fsw_sas.hardware_design.schedule_on_hardware) with
the design's surfaces and the weights recommended for the profile (HARDWARE_WEIGHTS, from
fsw_sas.hardware_study; ``both`` is the recommended design itself); the scheduler pushes
frame laws. Those designs are sensitive to the airspeed above 1800 ft/s (at 2100 ft/s the
frame loop of gains 5 ft/s behind the airspeed diverges at +0.07 1/s), so on hardware the
scheduler follows closely and the SAS switches at once (HARDWARE_FOLLOWING: threshold
1 ft/s, no blend; with 10 ft/s and 0.5 s blends the flight departs at 1829 ft/s, offline).

Units: ft/s and ft/s^2 for speeds and accelerations, s, rad; the gust node's parameters SI.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from fsw_plant.velocity_profile import VelocityProfile
from fsw_sas.control_law import ControlLaw
from fsw_sas.designs import scheduled_law
from fsw_sas.frame_law import FrameLaw
from fsw_sas.hardware_design import HardwareSchedule
from fsw_sas.hardware_study import RECOMMENDED_X29
from fsw_sas.schedule import GainSchedule, synthesize_schedule

if TYPE_CHECKING:
    from fsw_bringup_scripts.graph import GraphConfig

FLIGHTS = ("fixed", "scheduled")
#: The designs a scenario can fly: the scheduler's weights, by ``fsw_sas.cases.CASES`` name.
DESIGNS = {
    "rigid": {"flexible_design": False, "gamma": 0.0, "beta": 1.0},
    "canard": {"flexible_design": True, "gamma": 0.0, "beta": 1.0},
    "flaperon": {"flexible_design": True, "gamma": 1.0, "beta": 0.0},
    "both": {"flexible_design": True, "gamma": 1.0, "beta": 1.0},
}
#: Velocity step of the schedule's grid, ft/s.
GRID_STEP_FT_S = 100.0
#: The weights of a design on each hardware profile besides the surfaces (the study's
#: recommendation: rho, Z_T_dot weight, servo-rate weight).
HARDWARE_WEIGHTS = {"x29": dict(zip(("rho", "z_t_dot_weight", "rate_weight"),
                                    RECOMMENDED_X29[1:], strict=True))}
#: The scheduler's threshold (ft/s) and the SAS's blend time (s) of each kind of scenario.
FOLLOWING = {"ideal": (10.0, 0.5), "hardware": (1.0, 0.0)}


@dataclass(frozen=True)
class Scenario:
    """The flight of both runs (see the module docstring); speeds ft/s, ``acceleration``
    ft/s^2 (> 0), ``dt`` s, ``seed`` of the Dryden (seed) and stick (seed + 1) noise."""

    design: str = "flaperon"
    start_ft_s: float = 600.0
    end_ft_s: float = 2400.0
    acceleration: float = 30.0
    fixed_ft_s: float = 1000.0
    threshold_ft_s: float = FOLLOWING["ideal"][0]
    dt: float = 0.001
    seed: int = 0
    stick_noise: bool = True
    hardware: str = "ideal"
    blend_time: float = FOLLOWING["ideal"][1]

    def __post_init__(self) -> None:
        if self.design not in DESIGNS:
            raise ValueError(f"design must be one of {', '.join(DESIGNS)}, got {self.design!r}")
        if self.hardware != "ideal" and self.hardware not in HARDWARE_WEIGHTS:
            raise ValueError(f"no recommended weights for hardware {self.hardware!r}")
        low, high = sorted((self.start_ft_s, self.end_ft_s))
        if not low <= self.fixed_ft_s <= high:
            raise ValueError(f"the fixed gains' velocity {self.fixed_ft_s:g} ft/s is outside "
                             f"the ramp {low:g}..{high:g} ft/s")

    @property
    def profile(self) -> VelocityProfile:
        return VelocityProfile.ramp(self.start_ft_s, self.end_ft_s, self.acceleration)

    @property
    def steps(self) -> int:
        """Steps of the whole ramp."""
        return round(self.profile.duration / self.dt)

    @property
    def grid(self) -> np.ndarray:
        """The schedule's velocities: every GRID_STEP_FT_S over the ramp, ft/s."""
        low, high = self.profile.bounds
        first = math.floor(low / GRID_STEP_FT_S) * GRID_STEP_FT_S
        last = math.ceil(high / GRID_STEP_FT_S) * GRID_STEP_FT_S
        return np.arange(first, last + GRID_STEP_FT_S / 2, GRID_STEP_FT_S)

    @property
    def sensor_seed(self) -> int:
        """The seed of the hardware profile's sensor noise."""
        return self.seed + 2

    def _weights(self) -> dict[str, object]:
        """The scheduler's design parameters (DESIGNS; on hardware HARDWARE_WEIGHTS too)."""
        if self.hardware == "ideal":
            return dict(DESIGNS[self.design])
        return {**DESIGNS[self.design], **HARDWARE_WEIGHTS[self.hardware],
                "hardware": self.hardware, "dt": float(self.dt)}

    def scheduler_parameters(self) -> dict[str, object]:
        return {"follow": True, "follow_threshold_ft_s": float(self.threshold_ft_s),
                "grid_ft_s": [float(v) for v in self.grid], **self._weights()}

    @cached_property
    def schedule(self) -> GainSchedule | HardwareSchedule:
        """The schedule the scheduler synthesizes with ``scheduler_parameters``."""
        from fsw_sas.scheduler_params import make_schedule

        if self.hardware == "ideal":
            weights = DESIGNS[self.design]
            return synthesize_schedule(self.grid, flexible=weights["flexible_design"],
                                       gamma=weights["gamma"], beta=weights["beta"])
        return make_schedule(self._scheduler_values())[0]

    def _scheduler_values(self) -> dict[str, object]:
        """Every scheduler parameter value of ``scheduler_parameters`` (the rest defaults)."""
        from fsw_sas.scheduler_params import SPECS

        return {**{spec.name: spec.coerce(spec.default_value()) for spec in SPECS},
                **self.scheduler_parameters()}

    def initial_law(self, flight: str) -> tuple[ControlLaw | FrameLaw, float]:
        """The SAS's law at step 0 and the velocity of its gains, ft/s."""
        velocity = self.fixed_ft_s if flight == "fixed" else self.start_ft_s
        if self.hardware != "ideal":
            from fsw_sas.scheduler_params import scheduled

            source = "fixed gains" if flight == "fixed" else f"{self.hardware} schedule"
            return scheduled(self.schedule, velocity, source, self._scheduler_values()), velocity
        source = "fixed gains" if flight == "fixed" else "flexible schedule" if DESIGNS[
            self.design]["flexible_design"] else "rigid schedule"
        return scheduled_law(self.schedule, velocity, source), velocity

    def nodes(self, flight: str) -> tuple[str, ...]:
        return ("plant", "sas", "gust") + (("scheduler",) if flight == "scheduled" else ())

    def config(self, flight: str, min_state_subscribers: int = 0) -> GraphConfig:
        """The graph of ``flight`` (``min_state_subscribers``: observers in other processes the
        plant waits for, e.g. the recorder of a per-node flight)."""
        from fsw_bringup_scripts.graph import GraphConfig

        law, velocity = self.initial_law(flight)
        return GraphConfig(
            velocity_ft_s=self.start_ft_s, velocity_profile=self.profile.flat(),
            flexible=True, dt=self.dt, duration=self.steps * self.dt, law=law,
            law_velocity_ft_s=velocity, min_state_subscribers=min_state_subscribers,
            lockstep_timeout=5.0, hardware=self.hardware, sensor_seed=self.sensor_seed,
            blend_time=self.blend_time,
            gust_parameters={"gust_type": "dryden", "stick_noise": self.stick_noise,
                             "seed": self.seed, "dt": self.dt},
            scheduler_parameters=self.scheduler_parameters() if flight == "scheduled" else {})

    def arguments(self) -> list[str]:
        """The command-line options of this scenario (``fsw-envelope``'s)."""
        out = []
        for name, value in asdict(self).items():
            option = f"--{name.replace('_ft_s', '').replace('_', '-')}"
            if isinstance(value, bool):
                out += [] if value else [f"--no-{option[2:]}"]
            else:
                out += [option, str(value)]
        return out
