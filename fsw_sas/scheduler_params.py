"""The gain-scheduler node's parameters (no ROS): its name, the spec table (``--help`` and
docs/parameters.md come from it), the rule across parameters and the schedule the values
make (``make_schedule``: the paper's, or with ``hardware`` designs on the hardware)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from fsw_plant.contract.param_spec import ParamSpec
from fsw_plant.hardware.profiles import PROFILES
from fsw_plant.model import VELOCITY_RANGE
from fsw_plant.parameters import load_parameters
from fsw_plant.plant_params import DT_SLIP, timing_problem

if TYPE_CHECKING:
    from fsw_sas.hardware_design import HardwareSchedule
    from fsw_sas.schedule import GainSchedule

NODE_NAME = "fsw_gain_scheduler"
#: How long a reload waits for the SAS's parameter service, s (wall).
SERVICE_TIMEOUT_S = 5.0
#: The synthesis weights: a change is synthesized at the next reload.
WEIGHTS = ("rho", "gamma", "beta", "tau_n", "z_t_dot_weight", "z_t_weight", "rate_weight")
_LATER = "; a change is synthesized at the next reload"

SPECS = (
    ParamSpec("velocity_ft_s", 1000.0, "schedule velocity (within the model's envelope)",
              "ft/s", *VELOCITY_RANGE),
    ParamSpec("follow", False, "follow /fsw/airspeed: push by itself whenever the airspeed "
              "has moved more than follow_threshold_ft_s since the last push; a reload "
              "uses the last airspeed heard", read_only=True),
    ParamSpec("follow_threshold_ft_s", 10.0, "airspeed change since the last push that "
              "makes a following scheduler push again", "ft/s", 0.0, 1000.0),
    ParamSpec("grid_ft_s", [600.0 + 100.0 * i for i in range(19)], "velocity grid of the "
              "synthesized schedule", "ft/s", 1.0, 1e5, read_only=True),
    ParamSpec("flexible_design", False, "design on the flexible model, flown through six "
              "outputs", read_only=True),
    ParamSpec("rho", 25.0, "control weight rho" + _LATER, above=0.0),
    ParamSpec("gamma", 0.0, "flaperon weight gamma" + _LATER, low=0.0),
    ParamSpec("beta", 1.0, "canard weight beta" + _LATER, low=0.0),
    ParamSpec("tau_n", load_parameters().stick_time_constant, "stick Gauss-Markov time "
              "constant (default: fitted)" + _LATER, "s", above=0.0),
    ParamSpec("z_t_dot_weight", 0.0, "weight on the wing-tip bending rate Z_T_dot in the "
              "cost (flexible_design only; 0 = the paper's designs; the recommended "
              "structural-mode design: docs/margins.md)" + _LATER, low=0.0),
    ParamSpec("z_t_weight", 0.0, "weight on the wing-tip deflection Z_T in the cost "
              "(flexible_design only)" + _LATER, low=0.0),
    ParamSpec("hardware", "ideal", "ideal: the paper's laws (gains.*); a hardware profile "
              "(x29): laws designed on its servos and flight computer (fsw_sas."
              "hardware_design.schedule_on_hardware), pushed as frame_law.* into a SAS on "
              "the same profile", choices=tuple(PROFILES), read_only=True),
    ParamSpec("rate_weight", 0.0, "hardware: weight on each servo's rate in the cost, per "
              "(rad/s)^2" + _LATER, low=0.0),
    ParamSpec("dt", 0.001, "hardware: the plant's sample time (the flight computer's frame "
              "and delay in plant steps)", "s", 1e-5, 0.1, read_only=True, slip=DT_SLIP),
    ParamSpec("schedule_file", "", "JSON schedule to load instead of synthesizing",
              read_only=True),
    ParamSpec("save_file", "", "write the schedule held to this JSON file at start-up",
              read_only=True),
    ParamSpec("sas_node", "fsw_sas", "SAS node name"),
)


def together(v: dict[str, object]) -> str:
    """The rule across the parameter values ``v`` ('' if it holds)."""
    if v["gamma"] == 0.0 and v["beta"] == 0.0:
        return "gamma and beta must not both be 0 (no surface)"
    return ""


def hardware_problem(v: dict[str, object]) -> str:
    """Why the node cannot start with the values ``v`` on its hardware profile ('' if it can)."""
    if v["hardware"] == "ideal":
        return ""
    for name in ("schedule_file", "save_file"):
        if v[name]:
            return (f"parameter {name}: a hardware schedule is designed at start-up "
                    "(files hold the paper's schedules: hardware ideal)")
    return timing_problem(v["hardware"], v["dt"])


def scheduled(schedule: GainSchedule | HardwareSchedule, velocity_ft_s: float, source: str,
              v: dict[str, object]):
    """The schedule's law at ``velocity_ft_s`` (ValueError off its grid), named for
    ``/fsw/gain_changes``: a ``ControlLaw`` or, on hardware, a ``FrameLaw``."""
    from fsw_sas.designs import scheduled_law
    from fsw_sas.schedule import GainSchedule

    if isinstance(schedule, GainSchedule):
        return scheduled_law(schedule, velocity_ft_s, source)
    weights = ", ".join(f"{k} {float(v[k]):g}" for k in ("rho", "z_t_dot_weight",
                                                         "rate_weight") if v[k] or k == "rho")
    return schedule.law(float(velocity_ft_s), f"{source} at {velocity_ft_s:g} ft/s: designed "
                                              f"on {v['hardware']}, {weights}")


def make_schedule(v: dict[str, object]) -> tuple[GainSchedule | HardwareSchedule, str]:
    """The schedule the parameter values ``v`` make and its source (what the laws' names
    say): loaded from ``schedule_file``, synthesized on ``grid_ft_s``, or on a hardware
    profile designed on the hardware. SynthesisError or ValueError when it cannot be made."""
    import numpy as np

    from fsw_sas.schedule import GainSchedule, synthesize_schedule

    weights = {k: float(v[k]) for k in WEIGHTS if k != "rate_weight"}
    grid = np.asarray(v["grid_ft_s"], dtype=float)
    flexible = bool(v["flexible_design"])
    if v["hardware"] != "ideal":
        from fsw_plant.hardware.profiles import profile
        from fsw_sas.hardware_design import schedule_on_hardware

        schedule = schedule_on_hardware(profile(v["hardware"]), grid, v["dt"],
                                        flexible=flexible, rate_weight=v["rate_weight"],
                                        **weights)
        return schedule, f"{v['hardware']} schedule"
    if v["schedule_file"]:
        return GainSchedule.load(v["schedule_file"]), f"schedule {v['schedule_file']}"
    return (synthesize_schedule(grid, flexible=flexible, **weights),
            "flexible schedule" if flexible else "rigid schedule")
