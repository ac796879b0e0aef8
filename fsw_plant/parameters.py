"""Model parameters that Table 1 does not pin, with units, bounds and meaning.

They are fitted to the paper's own numbers by ``fsw_bringup_scripts.fit`` and stored in
``data/model_parameters.json``; every one is explicit and named here.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from fsw_plant.aircraft import DataFileError, _read_json, field_value


@dataclass(frozen=True)
class ParameterSpec:
    """Unit, physical bounds and meaning of one model parameter."""

    unit: str
    lower: float
    upper: float
    description: str


SPECS: dict[str, ParameterSpec] = {
    "canard_ac_station": ParameterSpec(
        "in", 330.0, 420.0,
        "fuselage station of the canard aerodynamic centre (Table 1 gives the hinge at 380)"),
    "wing_elastic_axis": ParameterSpec(
        "chord", 0.15, 0.65,
        "chordwise position of the wing elastic and mass axis, fraction of chord from the "
        "leading edge (Table 1 locates the wing by its root midchord)"),
    "wing_mass": ParameterSpec(
        "slug", 5.0, 150.0,
        "mass of both wings, uniform along the elastic axis (part of the Table 1 mass)"),
    "bending_shape_exponent": ParameterSpec(
        "1", 1.3, 3.0,
        "first bending mode shape of the cantilever wing, phi(eta) = eta**p, eta = y/semispan"),
    "structural_damping_ratio": ParameterSpec(
        "1", 0.0, 0.10, "structural damping ratio of every elastic mode"),
    "flaperon_chord_ratio": ParameterSpec(
        "1", 0.03, 0.40,
        "flap-chord ratio E = c_f/c of the full-span trailing-edge flaperon; thin-airfoil "
        "(Glauert) theory turns it into the flap's section lift and pitching moment"),
    "pilot_station": ParameterSpec(
        "in", 0.0, 380.0, "fuselage station of the pilot (n_z sensor), ahead of the canard"),
    "wing_torsional_inertia": ParameterSpec(
        "slug*ft", 0.1, 50.0,
        "pitch inertia of the wing per unit length about its elastic axis; with the Table 1 "
        "torsion frequency it sets the wing's torsional stiffness"),
    "stick_time_constant": ParameterSpec(
        "s", 0.02, 2.0,
        "tau_n of the stable Gauss-Markov stick d(delta_s)/dt = -delta_s/tau_n + v (Eq. 3)"),
}


@dataclass(frozen=True)
class ModelParameters:
    """Values of the parameters in SPECS (units there)."""

    canard_ac_station: float
    wing_elastic_axis: float
    wing_mass: float
    bending_shape_exponent: float
    structural_damping_ratio: float
    flaperon_chord_ratio: float
    pilot_station: float
    wing_torsional_inertia: float
    stick_time_constant: float

    def replace(self, **changes: float) -> ModelParameters:
        """A copy with some values changed (bounds are checked)."""
        new = dataclasses.replace(self, **changes)
        new.check_bounds()
        return new

    def check_bounds(self, path: Path | str = "<parameters>") -> None:
        for name, spec in SPECS.items():
            value = getattr(self, name)
            if not spec.lower <= value <= spec.upper:
                raise DataFileError(
                    f"{path}: field '{name}' = {value:g} {spec.unit} is outside its physical "
                    f"bounds [{spec.lower:g}, {spec.upper:g}]"
                )


DEFAULT_PARAMETER_FILE = "model_parameters.json"


def default_parameter_path() -> Path:
    return Path(str(resources.files("fsw_plant") / "data" / DEFAULT_PARAMETER_FILE))


def load_parameters(path: str | Path | None = None) -> ModelParameters:
    """Load and validate model parameters; ``None`` loads the packaged fitted file."""
    path = Path(path) if path is not None else default_parameter_path()
    data = _read_json(path)
    if not isinstance(data.get("parameters"), dict):
        raise DataFileError(f"{path}: field 'parameters' (an object) is missing")
    entries = data["parameters"]
    unknown = sorted(set(entries) - set(SPECS))
    if unknown:
        raise DataFileError(f"{path}: unknown field 'parameters.{unknown[0]}'")
    values = {
        name: field_value(entries, name, spec.unit, path) for name, spec in SPECS.items()
    }
    params = ModelParameters(**values)
    params.check_bounds(path)
    return params


def parameters_document(params: ModelParameters, **extra: object) -> dict:
    """The JSON document for ``params`` (with unit and description), plus ``extra`` keys."""
    doc: dict = dict(extra)
    doc["parameters"] = {
        name: {"value": getattr(params, name), "unit": spec.unit,
               "bounds": [spec.lower, spec.upper], "description": spec.description}
        for name, spec in SPECS.items()
    }
    return doc


def write_parameters(path: str | Path, params: ModelParameters, **extra: object) -> None:
    Path(path).write_text(json.dumps(parameters_document(params, **extra), indent=2) + "\n")
