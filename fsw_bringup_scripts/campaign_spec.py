"""A clearance campaign's spec file (TOML, or YAML with pyyaml) and the cases it makes.

A spec names what varies; the campaign flies every combination (the cases) with the same
realizations (seeds) in each, so that cases compare on common random numbers::

    duration_s = 20.0            # sim time of each flight, s
    dt = 0.001                   # s
    realizations = 200           # per case
    seed = 0                     # realization r flies seed + 2 r (Dryden seed, stick seed + 1)
    block = 100                  # realizations per task (one Parquet file each)
    statistics_start_s = 2.0     # statistics from this sim time on
    velocities = [800, 1000, 1200]          # ft/s, fixed airspeed cases
    profiles = [{name = "ramp", points = [[0, 900], [10, 1300]]}]   # (s, ft/s) breakpoints
    designs = ["canard", "both", "recommended", "schedule"]         # DESIGNS
    hardware = ["ideal"]                    # HARDWARE (x29: refused, not yet supported)
    limits = [false, true]                  # actuator limits off / on
    levels = {canard = [0.01, 0.02], n_z = [0.5]}   # exceedance levels, signal units
    graph_fraction = 0.05                   # also through the node graph (first realizations)
    graph_processes = "one"                 # the graph's nodes in one process, or "per-node"
    [turbulence]
    sigma_ft_s = [0.0, 3.0]                 # Dryden intensities (0: none), ft/s
    length_ft = 1750.0                      # Dryden scale length L_w, ft
    [stick]
    enabled = true
    variance = 0.061                        # (rad/s)^2, the paper's V
    tau_s = 0.2                             # default: the fitted stick time constant
    [[faults]]                              # each entry adds a case beside the fault-free one
    kind = "stuck"                          # stuck | failed (to value_deg) | bias (value)
                                            # | sas_restart (the graph's SAS, at time_s)
    surface = "canard"                      # or measurement = "n_z" for a bias
    time_s = 5.0

Every mistake is a ``SpecError`` naming the field and the reason. Units are the paper's (ft,
ft/s, rad, rad/s) except where a name says deg.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import tomllib
from dataclasses import asdict, dataclass
from pathlib import Path

from fsw_plant.hardware.profiles import PROFILES
from fsw_plant.model import SURFACES, VELOCITY_RANGE
from fsw_plant.paper import STICK_VARIANCE
from fsw_plant.parameters import load_parameters
from fsw_plant.velocity_profile import VelocityProfile
from fsw_sas.batch import FAULT_KINDS, STATISTIC_SIGNALS

#: Designs a case may fly: the paper's (Table 3's rigid canard; Table 5's flexible canard,
#: flaperon and both, designed at 1000 ft/s), the recommended structural-mode design, and the
#: gain schedule's law at the case's velocity.
DESIGNS = ("rigid", "canard", "flaperon", "both", "recommended", "schedule")
#: Hardware profiles the campaign flies: the paper's ideal hardware. The other profiles of
#: ``fsw_plant.hardware.profiles`` (servos, sensor noise, the flight computer's frame law) are
#: refused by name: the batched simulator does not fly them yet.
HARDWARE = ("ideal",)
#: Fault kinds flown only through the graph: the SAS process killed and restarted.
GRAPH_FAULT_KINDS = ("sas_restart",)
#: How a graph flight runs its nodes: all in one process, or one process per node.
GRAPH_PROCESSES = ("one", "per-node")
#: Most steps of one flight.
MAX_STEPS = 10_000_000


class SpecError(ValueError):
    """A spec that does not make a campaign; the message names the field."""


@dataclass(frozen=True)
class FaultSpec:
    """A fault from ``time_s`` on (``fsw_sas.batch.Fault``): a surface's or a measurement's."""

    kind: str
    name: str
    time_s: float
    value: float = 0.0

    def label(self) -> str:
        if self.kind == "sas_restart":
            return f"SAS restart at {self.time_s:g} s"
        value = f" {self.value:g}" if self.kind != "stuck" else ""
        return f"{self.kind} {self.name}{value} at {self.time_s:g} s"


@dataclass(frozen=True)
class CaseSpec:
    """One case: everything a flight of it depends on except the seed."""

    velocity_ft_s: float
    profile: tuple[tuple[float, float], ...] | None
    profile_name: str
    design: str
    hardware: str
    limits: bool
    turbulence_ft_s: float
    length_ft: float
    stick: bool
    stick_variance: float
    stick_tau_s: float
    fault: FaultSpec | None
    duration_s: float
    dt: float
    statistics_start_s: float

    @property
    def key(self) -> str:
        """A deterministic key of the case (16 hex digits of the SHA-256 of its fields)."""
        text = json.dumps(asdict(self), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    @property
    def n_steps(self) -> int:
        return round(self.duration_s / self.dt)

    @property
    def linear(self) -> bool:
        """Whether the loop is linear (the covariance prediction holds)."""
        return not self.limits and self.fault is None and self.profile is None

    def label(self) -> str:
        where = self.profile_name if self.profile else f"{self.velocity_ft_s:g} ft/s"
        parts = [where, self.design, self.hardware, f"limits {'on' if self.limits else 'off'}",
                 f"Dryden {self.turbulence_ft_s:g} ft/s", "stick" if self.stick else "no stick"]
        if self.fault:
            parts.append(self.fault.label())
        return ", ".join(parts)


@dataclass(frozen=True)
class Campaign:
    """The cases, the realizations (seeds) of each and how they are cut into tasks."""

    cases: tuple[CaseSpec, ...]
    realizations: int
    seed: int
    block: int
    levels: tuple[tuple[str, float], ...] = ()
    name: str = "campaign"
    graph_fraction: float = 0.0
    graph_processes: str = "one"

    def graph_realizations(self) -> int:
        """How many realizations of each case (the first ones) are also flown through the
        graph."""
        return math.ceil(self.graph_fraction * self.realizations)

    def seeds(self) -> list[int]:
        """The seeds of realizations 0 .. realizations - 1 (two apart: a realization's Dryden
        seed s and stick seed s + 1 are its own)."""
        return [self.seed + 2 * r for r in range(self.realizations)]


def _number(spec: dict, name: str, default: float | None = None, *, low: float | None = None,
            above: float | None = None, integer: bool = False) -> float:
    value = spec.get(name, default)
    if value is None:
        raise SpecError(f"{name}: missing")
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(
            value):
        raise SpecError(f"{name}: needs a finite number, got {value!r}")
    if integer and value != int(value):
        raise SpecError(f"{name}: needs an integer, got {value!r}")
    if low is not None and value < low:
        raise SpecError(f"{name}: needs >= {low:g}, got {value!r}")
    if above is not None and value <= above:
        raise SpecError(f"{name}: needs > {above:g}, got {value!r}")
    return int(value) if integer else float(value)


def _list(spec: dict, name: str, default: list) -> list:
    value = spec.get(name, default)
    value = value if isinstance(value, list) else [value]
    if not value:
        raise SpecError(f"{name}: must not be empty")
    return value


def _velocities(spec: dict) -> list[tuple[float, tuple | None, str]]:
    out = []
    low, high = VELOCITY_RANGE
    for i, v in enumerate(spec.get("velocities", [] if "profiles" in spec else [1000.0])):
        if isinstance(v, bool) or not isinstance(v, int | float) or not low <= v <= high:
            raise SpecError(f"velocities[{i}]: needs a number in [{low:g}, {high:g}] ft/s, "
                            f"got {v!r}")
        out.append((float(v), None, ""))
    for i, profile in enumerate(spec.get("profiles", [])):
        where = f"profiles[{i}]"
        if not isinstance(profile, dict) or "points" not in profile:
            raise SpecError(f"{where}: needs points = [[t_s, v_ft_s], ...]")
        try:
            points = tuple((float(t), float(v)) for t, v in profile["points"])
        except (TypeError, ValueError):
            raise SpecError(f"{where}.points: needs [t_s, v_ft_s] pairs") from None
        try:
            made = VelocityProfile(tuple(t for t, _ in points), tuple(v for _, v in points))
        except ValueError as err:
            raise SpecError(f"{where}.points: {err}") from None
        if not (low <= made.bounds[0] and made.bounds[1] <= high):
            raise SpecError(f"{where}.points: airspeeds must lie in [{low:g}, {high:g}] ft/s")
        out.append((points[0][1], points, str(profile.get("name", f"profile {i}"))))
    if not out:
        raise SpecError("velocities: give velocities or profiles")
    return out


def _faults(spec: dict, duration: float) -> list[FaultSpec | None]:
    out: list[FaultSpec | None] = [None]
    for i, fault in enumerate(spec.get("faults", [])):
        where = f"faults[{i}]"
        if not isinstance(fault, dict):
            raise SpecError(f"{where}: needs a table (kind, surface or measurement, time_s)")
        kind = fault.get("kind")
        if kind not in FAULT_KINDS + GRAPH_FAULT_KINDS:
            raise SpecError(f"{where}.kind: one of {', '.join(FAULT_KINDS + GRAPH_FAULT_KINDS)}"
                            f", got {kind!r}")
        time_s = _number(fault, "time_s", low=0.0)
        if time_s >= duration:
            raise SpecError(f"{where}.time_s: {time_s:g} s is not before the end of the flight")
        if kind == "sas_restart":
            name, value = "sas", 0.0
        elif kind == "bias":
            name = fault.get("measurement")
            value = _number(fault, "value")
            if not isinstance(name, str):
                raise SpecError(f"{where}.measurement: a bias needs the measurement it biases")
        else:
            name = fault.get("surface")
            if name not in SURFACES:
                raise SpecError(f"{where}.surface: one of {', '.join(SURFACES)}, got {name!r}")
            value = math.radians(_number(fault, "value_deg", 0.0)) if kind == "failed" else 0.0
        out.append(FaultSpec(kind, name, time_s, value))
    return out


def _levels(spec: dict) -> tuple[tuple[str, float], ...]:
    levels = spec.get("levels", {})
    if not isinstance(levels, dict):
        raise SpecError("levels: needs a table of signal = [levels]")
    out = []
    for signal, values in levels.items():
        if signal not in STATISTIC_SIGNALS:
            raise SpecError(f"levels.{signal}: not a statistics signal "
                            f"({', '.join(STATISTIC_SIGNALS)})")
        for value in values if isinstance(values, list) else [values]:
            out.append((signal, _number({"level": value}, "level", above=0.0)))
    return tuple(out)


def campaign_from(spec: dict) -> Campaign:
    """The campaign of a parsed spec (see the module doc); SpecError if it makes none."""
    known = {"name", "duration_s", "dt", "realizations", "seed", "block", "statistics_start_s",
             "velocities", "profiles", "designs", "hardware", "limits", "levels", "turbulence",
             "stick", "faults", "graph_fraction", "graph_processes"}
    unknown = sorted(set(spec) - known)
    if unknown:
        raise SpecError(f"{unknown[0]}: unknown field (known: {', '.join(sorted(known))})")
    dt = _number(spec, "dt", 0.001, above=0.0)
    duration = _number(spec, "duration_s", above=0.0)
    if round(duration / dt) > MAX_STEPS:
        raise SpecError(f"duration_s: {duration:g} s at dt {dt:g} s is more than {MAX_STEPS} "
                        "steps")
    start = _number(spec, "statistics_start_s", 0.0, low=0.0)
    if start >= duration:
        raise SpecError(f"statistics_start_s: {start:g} s is not before the end of the flight")
    designs = _list(spec, "designs", ["canard"])
    for i, design in enumerate(designs):
        if design not in DESIGNS:
            raise SpecError(f"designs[{i}]: one of {', '.join(DESIGNS)}, got {design!r}")
    hardware = _list(spec, "hardware", ["ideal"])
    for i, name in enumerate(hardware):
        if name in PROFILES and name not in HARDWARE:
            raise SpecError(f"hardware[{i}]: the {name} profile is not yet supported by the "
                            "batched simulator (its servos, sensor noise and frame law); "
                            f"campaigns fly {', '.join(HARDWARE)}")
        if name not in HARDWARE:
            raise SpecError(f"hardware[{i}]: one of {', '.join(HARDWARE)}, got {name!r}")
    limits = _list(spec, "limits", [False])
    if not all(isinstance(x, bool) for x in limits):
        raise SpecError("limits: needs true or false (or a list of them)")
    turbulence = spec.get("turbulence", {})
    sigmas = _list(turbulence, "sigma_ft_s", [0.0])
    for i, s in enumerate(sigmas):
        _number({f"turbulence.sigma_ft_s[{i}]": s}, f"turbulence.sigma_ft_s[{i}]", low=0.0)
    length = _number(turbulence, "length_ft", 1750.0, above=0.0)
    stick = spec.get("stick", {})
    stick_on = stick.get("enabled", True)
    if not isinstance(stick_on, bool):
        raise SpecError("stick.enabled: needs true or false")
    variance = _number(stick, "variance", STICK_VARIANCE, low=0.0)
    tau = _number(stick, "tau_s", load_parameters().stick_time_constant, above=0.0)
    fraction = _number(spec, "graph_fraction", 0.0, low=0.0)
    if fraction > 1.0:
        raise SpecError(f"graph_fraction: needs a fraction in [0, 1], got {fraction!r}")
    processes = spec.get("graph_processes", "one")
    if processes not in GRAPH_PROCESSES:
        raise SpecError(f"graph_processes: one of {', '.join(GRAPH_PROCESSES)}, got "
                        f"{processes!r}")
    faults = _faults(spec, duration)
    if fraction == 0.0 and any(f is not None and f.kind in GRAPH_FAULT_KINDS for f in faults):
        raise SpecError("faults: a sas_restart is flown through the graph only: it needs "
                        "graph_fraction > 0")
    cases = []
    for (velocity, profile, profile_name), design, hw, lim, sigma, fault in itertools.product(
            _velocities(spec), designs, hardware, limits, sigmas, faults):
        if design == "schedule" and profile is not None:
            raise SpecError("designs: the schedule flies fixed velocities in a campaign (the "
                            "scheduler's pushes along a profile are fsw-envelope's)")
        cases.append(CaseSpec(velocity, profile, profile_name, design, hw, lim, float(sigma),
                              length, stick_on, variance, tau, fault, duration, dt, start))
    return Campaign(tuple(cases), _number(spec, "realizations", above=0.0, integer=True),
                    _number(spec, "seed", 0, low=0.0, integer=True),
                    _number(spec, "block", 100, above=0.0, integer=True), _levels(spec),
                    str(spec.get("name", "campaign")), fraction, processes)


def load_spec(path: Path) -> Campaign:
    """Read a TOML (or, with pyyaml, YAML) spec file; SpecError for an unreadable one."""
    try:
        text = Path(path).read_text()
    except OSError as err:
        raise SpecError(f"cannot read {path}: {err.strerror}") from None
    if Path(path).suffix in (".yaml", ".yml"):
        try:
            import yaml
        except ImportError:
            raise SpecError(f"{path}: YAML specs need pyyaml (pip install pyyaml)") from None
        try:
            spec = yaml.safe_load(text)
        except yaml.YAMLError as err:
            raise SpecError(f"{path}: not YAML: {' '.join(str(err).split())}") from None
    else:
        try:
            spec = tomllib.loads(text)
        except tomllib.TOMLDecodeError as err:
            raise SpecError(f"{path}: not TOML: {err}") from None
    if not isinstance(spec, dict):
        raise SpecError(f"{path}: the spec must be a table of fields")
    return campaign_from(spec)
