"""Aircraft data of Table 1, loaded from a JSON file with units and validated on load.

Units are the paper's: ft, slug, s, rad (angles are stored in degrees in the file and
converted here). Fuselage stations are in inches, positive aft, as in Table 1.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

#: Field name -> (unit in the file, must be positive).
FIELDS: dict[str, tuple[str, bool]] = {
    "mass": ("slug", True),
    "pitch_inertia": ("slug*ft^2", True),
    "wing_semispan": ("ft", True),
    "wing_sweep": ("deg", False),
    "wing_area": ("ft^2", True),
    "wing_taper_ratio": ("1", True),
    "wing_aspect_ratio": ("1", True),
    "wing_chord": ("ft", True),
    "canard_area": ("ft^2", True),
    "canard_hinge_station": ("in", True),
    "wing_root_midchord_station": ("in", True),
    "static_margin": ("mac", False),
    "bending_frequency": ("rad/s", True),
    "torsion_frequency": ("rad/s", True),
}

#: Relative tolerance of the geometric consistency checks (Table 1 prints 3-4 digits).
CONSISTENCY_RTOL = 0.01


class DataFileError(ValueError):
    """A data file is missing, unreadable, or has a bad field; the message names both."""


@dataclass(frozen=True)
class Aircraft:
    """Table 1 of the paper in consistent units (ft, slug, s, rad; stations in inches aft)."""

    mass: float
    pitch_inertia: float
    wing_semispan: float
    wing_sweep_rad: float
    wing_area: float
    wing_taper_ratio: float
    wing_aspect_ratio: float
    wing_chord: float
    canard_area: float
    canard_hinge_station: float
    wing_root_midchord_station: float
    static_margin: float
    bending_frequency: float
    torsion_frequency: float

    @property
    def mean_aerodynamic_chord(self) -> float:
        """Mean aerodynamic chord, ft (the chord itself for taper ratio 1)."""
        lam = self.wing_taper_ratio
        return self.wing_chord * 2.0 / 3.0 * (1 + lam + lam**2) / (1 + lam)


def _read_json(path: Path) -> dict:
    try:
        text = path.read_text()
    except OSError as err:
        raise DataFileError(f"{path}: cannot read: {err.strerror}") from None
    except UnicodeDecodeError as err:
        raise DataFileError(f"{path}: not valid JSON (not UTF-8 text: {err.reason} at byte "
                            f"{err.start})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise DataFileError(f"{path}: not valid JSON (line {err.lineno}: {err.msg})") from None
    if not isinstance(data, dict):
        raise DataFileError(f"{path}: top level must be a JSON object")
    return data


def field_value(data: dict, name: str, unit: str, path: Path) -> float:
    """Return the float value of ``data[name]`` = {"value": v, "unit": unit}, or raise naming it."""
    if name not in data:
        raise DataFileError(f"{path}: field '{name}' is missing")
    entry = data[name]
    if not isinstance(entry, dict) or "value" not in entry:
        raise DataFileError(f"{path}: field '{name}' must be an object with 'value' and 'unit'")
    if entry.get("unit") != unit:
        raise DataFileError(
            f"{path}: field '{name}' has unit {entry.get('unit')!r}, expected {unit!r}"
        )
    value = entry["value"]
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise DataFileError(f"{path}: field '{name}' must be a finite number, got {value!r}")
    return float(value)


def _check_consistency(ac: Aircraft, path: Path) -> None:
    span = 2.0 * ac.wing_semispan
    checks = [
        ("wing_area", ac.wing_area, span * ac.wing_chord, "2 * wing_semispan * wing_chord"),
        ("wing_aspect_ratio", ac.wing_aspect_ratio, span**2 / ac.wing_area,
         "(2 * wing_semispan)^2 / wing_area"),
    ]
    for name, value, implied, formula in checks:
        if abs(value - implied) > CONSISTENCY_RTOL * abs(implied):
            raise DataFileError(
                f"{path}: field '{name}' = {value:g} disagrees with {formula} = {implied:g}"
            )
    if ac.wing_taper_ratio != 1.0:
        raise DataFileError(
            f"{path}: field 'wing_taper_ratio' = {ac.wing_taper_ratio:g}: only the paper's "
            "untapered wing (1.0) is modelled"
        )
    if not -60.0 < math.degrees(ac.wing_sweep_rad) < 60.0:
        raise DataFileError(f"{path}: field 'wing_sweep' must lie within +-60 deg")
    if ac.canard_hinge_station >= ac.wing_root_midchord_station:
        raise DataFileError(
            f"{path}: field 'canard_hinge_station' must lie ahead of (less than) "
            "'wing_root_midchord_station'"
        )
    if ac.torsion_frequency <= ac.bending_frequency:
        raise DataFileError(
            f"{path}: field 'torsion_frequency' must exceed 'bending_frequency'"
        )


DEFAULT_AIRCRAFT_FILE = "aircraft.json"


def default_aircraft_path() -> Path:
    """The packaged Table 1 file."""
    return Path(str(resources.files("fsw_plant") / "data" / DEFAULT_AIRCRAFT_FILE))


def load_aircraft(path: str | Path | None = None) -> Aircraft:
    """Load and validate Table 1 data; ``None`` loads the packaged paper data.

    Raises DataFileError with the file and field for a missing, mistyped, non-positive
    or inconsistent value (for example area, span and chord that disagree).
    """
    path = Path(path) if path is not None else default_aircraft_path()
    data = _read_json(path)
    values = {}
    for name, (unit, positive) in FIELDS.items():
        value = field_value(data, name, unit, path)
        if positive and value <= 0.0:
            raise DataFileError(f"{path}: field '{name}' must be positive, got {value:g}")
        values[name] = value
    sweep = values.pop("wing_sweep")
    aircraft = Aircraft(wing_sweep_rad=math.radians(sweep), **values)
    _check_consistency(aircraft, path)
    return aircraft
