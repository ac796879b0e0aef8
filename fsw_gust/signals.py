"""What the gust node injects, as a pure function of simulation time (no ROS).

``SignalConfig`` holds the node's parameters in SI units (m, m/s, s, rad/s);
``validate(config)`` lists what is wrong with one; ``SignalSource(config).sample(t)`` returns the
vertical gust velocity (m/s, positive up) and the commanded pitch rate (rad/s, positive nose-up)
for simulation time ``t`` (s). Random signals are indexed by the sample number
``k = round(t / dt)``, so a sample depends only on the configuration and ``t``, not on the order
or number of earlier calls: two runs with the same seed inject the same numbers.

The commanded pitch rate is the deterministic command (none, step or doublet) plus, when
enabled, the Gauss-Markov stick noise (``fsw_gust.stick``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from fsw_gust.gusts import dryden_vertical_sequence, one_minus_cosine, rectangular_pulse
from fsw_gust.stick import doublet_command, step_command, stick_noise_sequence

GUST_TYPES = ("none", "sharp", "one_minus_cosine", "dryden")
COMMAND_TYPES = ("none", "step", "doublet")


@dataclass(frozen=True, kw_only=True)
class SignalConfig:
    """Gust and pitch-rate-command configuration, SI units.

    Attributes:
        gust_type: one of GUST_TYPES.
        gust_amplitude: sharp-pulse height or 1-cosine peak, m/s, positive up.
        gust_start: time the gust starts, s.
        pulse_width: width of the sharp gust's rectangular pulse, s.
        gust_length: total length of the 1-cosine gust, m.
        velocity: airspeed U for the 1-cosine and Dryden gusts, m/s.
        dryden_sigma: RMS of the Dryden vertical gust, m/s.
        dryden_length: Dryden vertical scale length L_w, m.
        seed: seed of the random signals (the stick noise uses seed + 1).
        stick_noise: add the Gauss-Markov stick noise to the command.
        stick_variance: stationary variance V of the stick noise, (rad/s)^2.
        stick_tau: correlation time tau_n of the stick noise, s.
        command_type: one of COMMAND_TYPES.
        command_amplitude: step or doublet amplitude, rad/s, positive nose-up.
        command_start: time the step or doublet starts, s.
        doublet_width: duration of each half of the doublet, s.
        dt: simulation sample interval, s; sample k belongs to time k dt.

    ``gust_amplitude``, ``velocity``, ``dryden_length``, ``stick_variance`` and ``stick_tau``
    have no default here: they come from the paper, MIL-HDBK-1797 and the fitted model, in
    units this module does not convert (the gust node's parameter table supplies the paper's
    8.73 ft/s and 1000 ft/s, the 1750 ft scale length, V = 0.061 (rad/s)^2 and the fitted
    tau_n, in SI).
    Other defaults: no gust, the stick noise on (seed 0), dt = 1 ms as the plant's default.
    """

    gust_type: str = "none"
    gust_amplitude: float
    gust_start: float = 0.0
    pulse_width: float = 0.01
    gust_length: float = 100.0
    velocity: float
    dryden_sigma: float = 1.0
    dryden_length: float
    seed: int = 0
    stick_noise: bool = True
    stick_variance: float
    stick_tau: float
    command_type: str = "none"
    command_amplitude: float = 0.0
    command_start: float = 0.0
    doublet_width: float = 0.5
    dt: float = 0.001

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of the configuration fields (= the node's signal parameters)."""
        return tuple(f.name for f in fields(cls))


def validate(config: SignalConfig) -> list[str]:
    """Everything wrong with ``config``, as human-readable reasons (empty if it is usable)."""
    problems = []
    if config.gust_type not in GUST_TYPES:
        problems.append(f"gust_type {config.gust_type!r} is not one of {', '.join(GUST_TYPES)}")
    if config.command_type not in COMMAND_TYPES:
        problems.append(
            f"command_type {config.command_type!r} is not one of {', '.join(COMMAND_TYPES)}"
        )
    positive = ("pulse_width", "gust_length", "velocity", "dryden_length", "stick_tau",
                "doublet_width", "dt")
    for name in positive:
        value = getattr(config, name)
        if not (math.isfinite(value) and value > 0.0):
            problems.append(f"{name} must be a positive finite number, got {value}")
    for name in ("dryden_sigma", "stick_variance", "gust_start", "command_start"):
        value = getattr(config, name)
        if not (math.isfinite(value) and value >= 0.0):
            problems.append(f"{name} must be a non-negative finite number, got {value}")
    for name in ("gust_amplitude", "command_amplitude"):
        if not math.isfinite(getattr(config, name)):
            problems.append(f"{name} must be finite")
    if config.seed < 0:
        problems.append(f"seed must be >= 0, got {config.seed}")
    if config.gust_type == "sharp" and config.pulse_width < config.dt * (1 - 1e-9):
        problems.append(
            f"pulse_width {config.pulse_width} s is shorter than one sample dt {config.dt} s"
        )
    return problems


class SignalSource:
    """Gust and pitch-rate-command samples for a validated ``SignalConfig``."""

    def __init__(self, config: SignalConfig) -> None:
        problems = validate(config)
        if problems:
            raise ValueError("; ".join(problems))
        self.config = config
        c = config
        self._dryden = (
            dryden_vertical_sequence(c.dryden_sigma, c.dryden_length, c.velocity, c.dt, c.seed)
            if c.gust_type == "dryden"
            else None
        )
        self._stick = (
            stick_noise_sequence(c.dt, variance=c.stick_variance, tau=c.stick_tau,
                                 seed=c.seed + 1)
            if c.stick_noise
            else None
        )

    def index(self, t: float) -> int:
        """Sample number of simulation time t (s): round(t / dt), never negative."""
        return max(0, round(t / self.config.dt))

    def gust(self, t: float) -> float:
        """Vertical gust velocity at time t, m/s, positive up."""
        c = self.config
        if c.gust_type == "sharp":
            return float(rectangular_pulse(t, c.gust_amplitude, c.gust_start, c.pulse_width))
        if c.gust_type == "one_minus_cosine":
            return float(
                one_minus_cosine(t, c.gust_amplitude, c.gust_length, c.velocity, c.gust_start)
            )
        if self._dryden is not None:
            if t < c.gust_start - 1e-9:
                return 0.0
            return self._dryden.sample(self.index(t - c.gust_start))
        return 0.0

    def command(self, t: float) -> float:
        """Commanded pitch rate at time t, rad/s, positive nose-up."""
        c = self.config
        if c.command_type == "step":
            value = float(step_command(t, c.command_amplitude, c.command_start))
        elif c.command_type == "doublet":
            value = float(
                doublet_command(t, c.command_amplitude, c.command_start, c.doublet_width)
            )
        else:
            value = 0.0
        if self._stick is not None:
            value += self._stick.sample(self.index(t))
        return value

    def sample(self, t: float) -> tuple[float, float]:
        """``(gust m/s positive up, pitch-rate command rad/s positive nose-up)`` at time t."""
        return self.gust(t), self.command(t)
