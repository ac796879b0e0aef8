"""The plant node's parameters (no ROS): its name, the spec table (``--help`` and
docs/parameters.md come from it) and what the values make: the sampled plant (the paper's,
or a hardware profile's, ``fsw_plant.hardware``), the protocol settings (with the actuator
limits and departure bounds)."""

from __future__ import annotations

from functools import partial

import numpy as np

from fsw_plant.actuators import DEFAULT_LIMITS, ActuatorLimits, limit_values_problem
from fsw_plant.aircraft import load_aircraft
from fsw_plant.contract.param_spec import ParamSpec
from fsw_plant.envelope import DepartureBounds
from fsw_plant.hardware.plant import HardwarePlant
from fsw_plant.hardware.profiles import PROFILES
from fsw_plant.hardware.profiles import profile as hardware_profile
from fsw_plant.model import VELOCITY_RANGE
from fsw_plant.parameters import load_parameters
from fsw_plant.plant_core import FAILSAFES, MODES, START_DELAY_S, PlantSettings
from fsw_plant.sampled_plant import SampledPlant
from fsw_plant.velocity_profile import VelocityProfile

NODE_NAME = "fsw_plant"
_BOUNDS = DepartureBounds()
#: The unit slip of a sample time (every node's ``dt``).
DT_SLIP = "not ms: 1 ms is 0.001"


def profile_problem(values: list[float]) -> str:
    """Why ``values`` is not a velocity profile the plant can fly ('' if it is; empty: none)."""
    if not values:
        return ""
    try:
        profile = VelocityProfile.from_flat(values)
    except ValueError as err:
        return f"velocity_profile: {err}"
    low, high = profile.bounds
    if low < VELOCITY_RANGE[0] or high > VELOCITY_RANGE[1]:
        return (f"velocity_profile airspeeds must lie in {VELOCITY_RANGE[0]:g}.."
                f"{VELOCITY_RANGE[1]:g} ft/s, got {low:g}..{high:g}")
    return ""


#: The actuator limits' values, shared with the SAS node (which clips its commands as the plant
#: does); ``limits.enabled`` is each node's own.
LIMIT_VALUE_SPECS = (
    ParamSpec("limits.position", DEFAULT_LIMITS.position.tolist(), "surface position limits "
              "+- (flaperon, canard)", "rad",
              check=partial(limit_values_problem, "limits.position")),
    ParamSpec("limits.rate", DEFAULT_LIMITS.rate.tolist(), "surface rate limits +- "
              "(flaperon, canard)", "rad/s",
              check=partial(limit_values_problem, "limits.rate")),
)
SPECS = (
    ParamSpec("velocity_ft_s", 1000.0, "true airspeed (the paper's unit); settable at run "
              "time: re-linearized, state kept (not with velocity_profile)", "ft/s",
              *VELOCITY_RANGE),
    ParamSpec("velocity_profile", [], "[t0, v0, t1, v1, ...]: the airspeed flown against "
              "sim time, piecewise linear between breakpoints (s, ft/s; times increasing); "
              "empty = fly velocity_ft_s", kind="float[]", read_only=True,
              check=profile_problem),
    ParamSpec("flexible", True, "true: 6-state model with wing bending; false: rigid 4-state",
              read_only=True),
    ParamSpec("hardware", "ideal", "hardware profile: ideal (the paper's model) or x29 "
              "(servos, sensors, a 40 Hz flight computer: measurements and surfaces at its "
              "frames only, the augmented state on /fsw/state, the servos' limits instead of "
              "limits.*; docs/hardware.md)", choices=tuple(PROFILES), read_only=True),
    ParamSpec("sensor_seed", 0, "seed of the hardware profile's sensor noise", "", 0,
              2**31 - 1, read_only=True),
    ParamSpec("dt", 0.001, "sample time", "s", 1e-5, 0.1, read_only=True,
              slip=DT_SLIP),
    ParamSpec("mode", "lockstep", "lockstep (advance when the SAS answered) or realtime "
              "(wall timer)", choices=MODES, read_only=True),
    ParamSpec("duration", 0.0, "sim time after which the plant stops stepping; 0 = forever",
              "s", 0.0, 1e6),
    ParamSpec("initial_state", [], "x_0 in the paper's units, state order; empty = trim",
              kind="float[]", read_only=True),
    ParamSpec("lockstep_timeout", 1.0, "wall time without an answer before a lockstep "
              "timeout (failsafe, step republished)", "s", 0.01, 3600.0),
    ParamSpec("expect_gust", False, "do not publish step 0 before a /fsw/gust publisher "
              "exists", read_only=True),
    ParamSpec("min_state_subscribers", 0, "do not publish step 0 before /fsw/state has this "
              "many subscribers (observers such as a recorder miss nothing)", "", 0, 100,
              read_only=True),
    ParamSpec("start_delay", START_DELAY_S, "wall time between discovering the peers and step "
              "0, so that endpoints discovered a little later (an observer started before the "
              "graph) are matched too", "s", 0.0, 60.0, read_only=True),
    ParamSpec("exit_at_end", True, "ask the process to exit when duration is reached or "
              "the plant departs", read_only=True),
    ParamSpec("aircraft_file", "", "aircraft JSON (Table 1 data); empty = the packaged file",
              read_only=True),
    ParamSpec("parameters_file", "", "fitted model-parameter JSON; empty = the packaged file",
              read_only=True),
    ParamSpec("gust_timeout", 0.5, "lockstep: wall time the plant waits for the gust once the "
              "surfaces are in; then it flies on with no gust until one arrives", "s",
              0.001, 3600.0),
    ParamSpec("join_grace", 1.0, "lockstep: wall time step 0 waits for a gust publisher to "
              "appear, so that a gust node started with the plant flies from step 0", "s",
              0.0, 60.0),
    ParamSpec("watchdog_steps", 3, "realtime: consecutive ticks without surfaces before the "
              "failsafe", "", 1, 1_000_000),
    ParamSpec("failsafe", "hold", "surfaces while the SAS is silent: hold (last applied) or "
              "neutral (0)", choices=FAILSAFES),
    ParamSpec("limits.enabled", False, "clip the applied surfaces to limits.rate, then "
              "limits.position (hardware ideal; a hardware profile's servos have their own)"),
    *LIMIT_VALUE_SPECS,
    ParamSpec("departure.alpha", _BOUNDS.alpha, "|alpha| beyond which the plant stops "
              "integrating", "rad", 1e-6, 1e6),
    ParamSpec("departure.q", _BOUNDS.q, "|q| beyond which the plant stops integrating",
              "rad/s", 1e-6, 1e6),
    ParamSpec("departure.z_t", _BOUNDS.z_t, "|Z_T| (tip over semispan) beyond which the plant "
              "stops integrating", "", 1e-6, 1e6),
)


def settings(v: dict[str, object]) -> PlantSettings:
    """The protocol settings of the parameter values ``v`` (by name, as ``SPECS`` reads them)."""
    return PlantSettings(mode=v["mode"], lockstep_timeout=v["lockstep_timeout"],
                         gust_timeout=v["gust_timeout"], join_grace=v["join_grace"],
                         watchdog_steps=v["watchdog_steps"],
                         failsafe=v["failsafe"], start_delay=v["start_delay"],
                         duration_ns=round(v["duration"] * 1e9),
                         velocity_ft_s=v["velocity_ft_s"], limits=limits(v), bounds=bounds(v))


def make_plant(v: dict[str, object]) -> SampledPlant | HardwarePlant:
    """The sampled plant the parameter values ``v`` describe (dt rounded to whole ns; limits
    and bounds come with the settings): the paper's, or the ``hardware`` profile's (its
    frame and delay must be whole numbers of steps: ValueError)."""
    dt_ns = round(v["dt"] * 1e9)
    common = {"flexible": v["flexible"],
              "x0": np.array(v["initial_state"]) if v["initial_state"] else None,
              "aircraft": load_aircraft(v["aircraft_file"] or None),
              "parameters": load_parameters(v["parameters_file"] or None),
              "profile": profile(v)}
    if v["hardware"] == "ideal":
        return SampledPlant(v["velocity_ft_s"], dt_ns * 1e-9, **common)
    problem = timing_problem(v["hardware"], dt_ns * 1e-9)
    if problem:
        raise ValueError(problem)
    return HardwarePlant(v["velocity_ft_s"], dt_ns * 1e-9, hardware_profile(v["hardware"]),
                         seed=v["sensor_seed"], **common)


def timing_problem(hardware: str, dt: float) -> str:
    """Why the profile ``hardware``'s flight computer cannot run on plant steps of ``dt`` s
    ('' if it can: its frame and delay are whole numbers of steps)."""
    computer = hardware_profile(hardware).computer
    try:
        computer.frame_steps(dt)
        computer.delay_steps(dt)
    except ValueError as err:
        return f"parameter dt: {dt:g} s does not fit hardware {hardware}: {err}"
    return ""


def profile(v: dict[str, object]) -> VelocityProfile | None:
    """The velocity profile flown (None: the fixed ``velocity_ft_s``)."""
    return VelocityProfile.from_flat(v["velocity_profile"]) if v["velocity_profile"] else None


def limits(v: dict[str, object]) -> ActuatorLimits | None:
    """The actuator limits the plant applies (None: limits off, or a hardware profile, whose
    servos have their own)."""
    if not v["limits.enabled"] or v["hardware"] != "ideal":
        return None
    return limit_values(v)


def limit_values(v: dict[str, object]) -> ActuatorLimits:
    """The actuator limits set by ``LIMIT_VALUE_SPECS`` (rad, rad/s)."""
    return ActuatorLimits(position=np.array(v["limits.position"]),
                          rate=np.array(v["limits.rate"]))


def bounds(v: dict[str, object]) -> DepartureBounds:
    """The departure bounds."""
    return DepartureBounds(alpha=v["departure.alpha"], q=v["departure.q"],
                           z_t=v["departure.z_t"])
