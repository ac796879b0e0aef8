"""Aircraft and parameter files: a clear error naming the file and the field."""

from __future__ import annotations

import json

import pytest

from fsw_plant.aircraft import DataFileError, default_aircraft_path, load_aircraft
from fsw_plant.parameters import default_parameter_path, load_parameters

PAPER = json.loads(default_aircraft_path().read_text())


def write(tmp_path, doc) -> str:
    path = tmp_path / "aircraft.json"
    path.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return str(path)


def test_packaged_table1_loads():
    ac = load_aircraft()
    assert ac.mass == 496.9
    assert ac.mean_aerodynamic_chord == pytest.approx(6.93)


@pytest.mark.parametrize(
    ("change", "pattern"),
    [
        (lambda d: d.pop("mass"), "'mass' is missing"),
        (lambda d: d["wing_area"].update(value=-180.0), "'wing_area' must be positive"),
        (lambda d: d["wing_area"].update(value=150.0), "'wing_area' = 150 disagrees"),
        (lambda d: d["wing_chord"].update(value="6.93"), "'wing_chord' must be a finite number"),
        (lambda d: d["canard_hinge_station"].update(unit="ft"), "'canard_hinge_station' has unit"),
        (lambda d: d["wing_aspect_ratio"].update(value=5.0), "'wing_aspect_ratio' = 5"),
    ],
)
def test_bad_aircraft_field_is_named(tmp_path, change, pattern):
    doc = json.loads(json.dumps(PAPER))
    change(doc)
    path = write(tmp_path, doc)
    with pytest.raises(DataFileError, match=pattern) as err:
        load_aircraft(path)
    assert path in str(err.value)


def test_truncated_aircraft_file(tmp_path):
    path = write(tmp_path, json.dumps(PAPER)[:200])
    with pytest.raises(DataFileError, match="not valid JSON"):
        load_aircraft(path)


def test_missing_file(tmp_path):
    with pytest.raises(DataFileError, match="cannot read"):
        load_aircraft(tmp_path / "nope.json")


def test_parameters_out_of_bounds_and_unknown(tmp_path):
    doc = json.loads(default_parameter_path().read_text())
    doc["parameters"]["structural_damping_ratio"]["value"] = 0.5
    path = tmp_path / "p.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(DataFileError, match=r"'structural_damping_ratio' = 0\.5"):
        load_parameters(path)
    doc["parameters"]["structural_damping_ratio"]["value"] = 0.02
    doc["parameters"]["fudge"] = {"value": 1.0, "unit": "1"}
    path.write_text(json.dumps(doc))
    with pytest.raises(DataFileError, match=r"unknown field 'parameters\.fudge'"):
        load_parameters(path)
