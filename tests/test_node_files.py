"""A corrupt, truncated or mistyped aircraft, model-parameter or gain-schedule file given to the
real node executables (the ament wrappers ``ros2 run`` would start) stops them at start-up with
exit code 2 and one line naming the file and the field."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytest.importorskip("rclpy")

from ament_index_python.packages import get_package_prefix
from ros_helpers import child_processes

from fsw_plant.aircraft import default_aircraft_path
from fsw_plant.parameters import default_parameter_path
from fsw_sas.schedule import synthesize_schedule


def _executable(package: str, name: str) -> str:
    return str(Path(get_package_prefix(package)) / "lib" / package / name)


def _aircraft(tmp: Path, case: str) -> tuple[Path, str]:
    text = default_aircraft_path().read_text()
    path = tmp / f"aircraft_{case}.json"
    if case == "truncated":
        path.write_text(text[: len(text) // 2])
        return path, "not valid JSON"
    doc = json.loads(text)
    if case == "mistyped":
        doc["wing_semispan"]["value"] = "thirteen"
        field = "'wing_semispan'"
    else:  # missing
        del doc["mass"]
        field = "'mass' is missing"
    path.write_text(json.dumps(doc))
    return path, field


def _parameters(tmp: Path, case: str) -> tuple[Path, str]:
    doc = json.loads(default_parameter_path().read_text())
    path = tmp / f"parameters_{case}.json"
    if case == "unknown":
        doc["parameters"]["wing_colour"] = {"value": 1.0, "unit": "1"}
        field = "'parameters.wing_colour'"
    else:  # corrupt
        path.write_bytes(b"\x00\xff{garbage")
        return path, "not valid JSON"
    path.write_text(json.dumps(doc))
    return path, field


def _schedule(tmp: Path, case: str) -> tuple[Path, str]:
    path = tmp / f"schedule_{case}.json"
    synthesize_schedule([800.0, 1000.0, 1200.0]).save(path)
    doc = json.loads(path.read_text())
    if case == "truncated":
        path.write_text(path.read_text()[:100])
        return path, "not valid JSON"
    doc["G_y"] = doc["G_y"][:2]
    path.write_text(json.dumps(doc))
    return path, "'G_y'"


CASES = [
    ("fsw_plant", "plant_node", "aircraft_file", _aircraft, "truncated"),
    ("fsw_plant", "plant_node", "aircraft_file", _aircraft, "mistyped"),
    ("fsw_plant", "plant_node", "aircraft_file", _aircraft, "missing"),
    ("fsw_plant", "plant_node", "parameters_file", _parameters, "unknown"),
    ("fsw_plant", "plant_node", "parameters_file", _parameters, "corrupt"),
    ("fsw_sas", "gain_scheduler", "schedule_file", _schedule, "truncated"),
    ("fsw_sas", "gain_scheduler", "schedule_file", _schedule, "mistyped"),
]


def test_bad_files_stop_the_nodes_with_one_clear_line(tmp_path, capsys):
    with child_processes() as start:
        runs = []
        for package, exe, parameter, make, case in CASES:
            path, field = make(tmp_path, case)
            proc = start([_executable(package, exe), "--ros-args", "-p",
                          f"{parameter}:={path}"])
            runs.append((proc, path, field, f"{exe} {parameter} {case}"))
        for proc, path, field, label in runs:
            _, err = proc.communicate(timeout=30)
            lines = [line for line in err.splitlines() if line.strip()]
            with capsys.disabled():
                print(f"\n{label}: exit {proc.returncode}: {lines}")
            assert proc.returncode == 2, (label, err)
            assert len(lines) == 1 and "Traceback" not in err, (label, err)
            assert str(path) in lines[0] and field in lines[0], (label, lines[0])


#: A hardware profile the executables cannot fly: (package, executable, parameters, what
#: the one line names).
HARDWARE_CASES = [
    ("fsw_plant", "plant_node", ["hardware:=x29", "dt:=0.0003"], "x29"),
    ("fsw_plant", "plant_node", ["hardware:=f16"], "hardware"),
    ("fsw_sas", "sas_node", ["hardware:=x29", "dt:=0.0003"], "x29"),
    ("fsw_sas", "sas_node", ["hardware:=x29", "feedback:=state"], "feedback"),
    ("fsw_sas", "gain_scheduler", ["hardware:=x29", "save_file:=/tmp/x29.json"],
     "save_file"),
]


def test_a_hardware_profile_the_nodes_cannot_fly_stops_them_with_one_line(capsys):
    with child_processes() as start:
        runs = [(start([_executable(package, exe), "--ros-args",
                        *(item for p in parameters for item in ("-p", p))]), name,
                 f"{exe} {' '.join(parameters)}")
                for package, exe, parameters, name in HARDWARE_CASES]
        for proc, name, label in runs:
            _, err = proc.communicate(timeout=60)
            lines = [line for line in err.splitlines() if line.strip()]
            with capsys.disabled():
                print(f"\n{label}: exit {proc.returncode}: {lines}")
            assert proc.returncode == 2, (label, err)
            assert len(lines) == 1 and "Traceback" not in err and name in lines[0], (label,
                                                                                     err)
