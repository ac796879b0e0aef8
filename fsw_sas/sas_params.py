"""The SAS node's parameters (no ROS): its name, the spec table (``--help`` and
docs/parameters.md come from it) and the protocol settings the values make.

The default gains are the paper's design point (1000 ft/s, rho = 25, canard, rigid design
through u0, n_z, theta, q), synthesized on first use (``design_point``): a node declares them
at start; ``--help`` only says what they are. On a ``hardware`` profile the law is the flight
computer's frame law (``law``: fsw_sas.sas_frame).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache

from fsw_plant.contract.param_spec import ParamSpec
from fsw_plant.hardware.profiles import PROFILES, profile
from fsw_plant.model import VELOCITY_RANGE
from fsw_plant.plant_params import DT_SLIP, LIMIT_VALUE_SPECS, limit_values, timing_problem
from fsw_sas.designs import design_law
from fsw_sas.sas_frame import Law, law_from_parameters
from fsw_sas.sas_protocol import SasSettings

NODE_NAME = "fsw_sas"
#: ``feedback``: the input topic of the law (output: /fsw/measurements; state: /fsw/state).
FEEDBACK_CHOICES = ("output", "state")
#: What ``--help`` says of the default gains.
DESIGN_POINT = "the design point's (synthesized at start)"


@cache
def design_point() -> dict[str, object]:
    """The ``gains.*`` values of the paper's design point (synthesized once, on first use)."""
    return design_law(1000.0).parameters()


def _design(name: str) -> Callable[[], object]:
    return lambda: design_point()[name]


SPECS = (
    ParamSpec("gains.surfaces", DESIGN_POINT, "surface names of the law's rows (flaperon, "
              "canard)", kind="str[]", lazy_default=_design("gains.surfaces")),
    ParamSpec("gains.measurements", DESIGN_POINT, "signal names of the law's columns (as on "
              "the input topic)", kind="str[]", lazy_default=_design("gains.measurements")),
    ParamSpec("gains.G_y", DESIGN_POINT, "output gains, surfaces x measurements row-major, "
              "u = +G_y y (paper's units)", "rad per unit", kind="float[]",
              lazy_default=_design("gains.G_y")),
    ParamSpec("gains.G_thetac", DESIGN_POINT, "stick gains per surface", "rad per rad/s",
              kind="float[]", lazy_default=_design("gains.G_thetac")),
    ParamSpec("gains.feedthrough", DESIGN_POINT, "design-model surface feedthrough D_m, "
              "measurements x surfaces row-major (empty: none)", kind="float[]",
              lazy_default=_design("gains.feedthrough")),
    ParamSpec("gains.description", DESIGN_POINT, "which law this is", kind="str",
              lazy_default=_design("gains.description")),
    ParamSpec("frame_law.K_y", [], "hardware profiles: a frame law's measurement gains, "
              "surfaces x measurements row-major (empty: the gains.* law with the servo-model "
              "compensation; fsw_sas.sas_frame)", "rad per unit", kind="float[]"),
    ParamSpec("frame_law.K_c", [], "a frame law's stick gains per surface", "rad per rad/s",
              kind="float[]"),
    ParamSpec("frame_law.states", [], "names of a frame law's own state (the computer's "
              "model of its servos, filters and commands on their way)", kind="str[]"),
    ParamSpec("frame_law.K_s", [], "a frame law's gains on its own state, surfaces x states "
              "row-major", kind="float[]"),
    ParamSpec("frame_law.A_s", [], "a frame law's state transition over one frame, states x "
              "states row-major", kind="float[]"),
    ParamSpec("frame_law.B_s", [], "a frame law's state input (its commands), states x "
              "surfaces row-major", kind="float[]"),
    ParamSpec("hardware", "ideal", "hardware profile of the plant: ideal (the paper's "
              "sampled law on every sample) or x29 (a frame law answering the frame instants "
              "only; docs/hardware.md)", choices=tuple(PROFILES), read_only=True),
    ParamSpec("feedback", "output", "output: /fsw/measurements; state: /fsw/state (state "
              "feedback; hardware ideal only)", choices=FEEDBACK_CHOICES, read_only=True),
    ParamSpec("velocity_ft_s", 1000.0, "airspeed the gains are for (set with them by the "
              "scheduler); a blend's frozen-loop check uses the model there", "ft/s",
              *VELOCITY_RANGE),
    ParamSpec("blend_time", 0.5, "sample time over which new gains are blended in; 0 = "
              "switch at once", "s", 0.0, 3600.0),
    ParamSpec("command_timeout", 0.5, "wall time a sample waits for its pitch-rate "
              "command", "s", 1e-3, 3600.0),
    ParamSpec("join_grace", 1.0, "wall time the first sample waits for a pitch-rate "
              "command publisher to appear, so that a gust node started with the SAS "
              "commands from the first step", "s", 0.0, 60.0),
    ParamSpec("future_horizon", 1.0, "refuse samples stamped more than this after the "
              "last accepted one", "s", 1e-6, 1e6),
    ParamSpec("dt", 0.001, "the plant's sample time (for the rate limits and the hardware "
              "computer's frame)", "s", 1e-5, 0.1, read_only=True, slip=DT_SLIP),
    ParamSpec("limits.enabled", False, "clip the commands to limits.rate and "
              "limits.position as the plant does; off: commands beyond them are counted "
              "(saturated_commands) without a warning (hardware ideal only: a profile's "
              "servos limit themselves)"),
    *LIMIT_VALUE_SPECS,
)


def settings(v: dict[str, object]) -> SasSettings:
    """The protocol settings of the parameter values ``v`` (by name, as ``SPECS`` reads them)."""
    ideal = v["hardware"] == "ideal"
    return SasSettings(command_timeout=v["command_timeout"], join_grace=v["join_grace"],
                       blend_time=v["blend_time"], dt=v["dt"],
                       limits=limit_values(v) if ideal else None,
                       clip=v["limits.enabled"] and ideal,
                       warn_saturation=v["limits.enabled"], future_horizon=v["future_horizon"],
                       hardware=v["hardware"])


def make_law(v: dict[str, object]) -> Law:
    """The law the parameter values ``v`` make (fsw_sas.sas_frame); LawError or ValueError
    naming what is wrong (a profile whose frame does not fit ``dt``, state feedback on a
    profile)."""
    if v["hardware"] != "ideal":
        problem = timing_problem(v["hardware"], v["dt"])
        if problem:
            raise ValueError(problem)
        if v["feedback"] != "output":
            raise ValueError("parameter feedback: a hardware profile's computer reads its "
                             "sensors on /fsw/measurements (feedback output)")
    return law_from_parameters(v, profile(v["hardware"]), v["dt"])
