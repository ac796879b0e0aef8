"""fsw-model margins: JSON keys and values against the library, the table, one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from fsw_bringup_scripts.model_cli import main
from fsw_sas.cases import CASES, case_margins

LOOP_KEYS = {"disk_margin", "gain_margin_db", "phase_margin_deg", "disk_frequency_rad_s",
             "classical"}
CLASSICAL_KEYS = {"gain_margin_up_db", "gain_margin_down_db", "phase_margin_deg",
                  "crossover_frequency_rad_s", "delay_margin_s"}


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize(("design", "surfaces"), [("rigid", ["canard"]),
                                                  ("flaperon", ["flaperon"]),
                                                  ("both", ["flaperon", "canard"])])
def test_json_has_every_loop_and_the_multiloop_figures(capsys, design, surfaces):
    doc = _json(capsys, ["margins", "--velocity", "1400", "--design", design, "--dt", "0.001",
                         "--json"])
    assert list(doc["loops"]) == surfaces
    for loop in doc["loops"].values():
        assert set(loop) == LOOP_KEYS and set(loop["classical"]) == CLASSICAL_KEYS
    assert set(doc["multiloop"]) == {"disk_margin", "gain_margin_db", "phase_margin_deg",
                                     "frequency_rad_s"}
    assert set(doc["meets_mil_f_9490d"]) == {"classical", "disk"}
    assert doc["design_velocity_ft_s"] == 1000.0 and doc["dt_s"] == 0.001
    ref = case_margins(CASES[design], [1400.0], 1000.0, dt=0.001)
    assert doc["multiloop"]["disk_margin"] == pytest.approx(ref.multiloop_disk_margin[0],
                                                            rel=1e-12)


def test_scheduled_continuous_rigid_aircraft_and_unbounded_margins(capsys):
    doc = _json(capsys, ["margins", "--velocity", "1000", "--design-velocity", "1000",
                         "--design", "rigid", "--rigid", "--json"])
    assert doc["aircraft"] == "rigid" and doc["outputs"] == ["u0", "n_z", "theta", "q"]
    canard = doc["loops"]["canard"]
    # Continuous: no upward gain limit ("inf"), delay margin 0 (|L(inf)| = |G_y D| > 1).
    assert canard["classical"]["gain_margin_up_db"] == "inf"
    assert canard["classical"]["delay_margin_s"] == 0.0
    assert doc["stable"] and doc["meets_mil_f_9490d"]["classical"]


def test_table_without_json(capsys):
    assert main(["margins", "--velocity", "1000", "--design", "canard", "--dt", "0.001"]) == 0
    out = capsys.readouterr().out
    assert "canard" in out and "multiloop" in out and "MIL-F-9490D" in out
    assert "NOT met" in out  # the canard design's sampled loop keeps only ~4.5 dB upward


@pytest.mark.parametrize(("argv", "argument"), [
    (["margins", "--velocity", "1000", "--design", "canard", "--dt", "-1"], "--dt"),
    (["margins", "--velocity", "1000", "--design", "canard", "--dt", "x"], "--dt"),
    (["margins", "--velocity", "9000", "--design", "canard"], "--velocity"),
    (["margins", "--velocity", "1000", "--design", "ailerons"], "--design"),
    (["margins", "--velocity", "1000", "--design", "canard", "--rigid"], "--rigid"),
    (["margins", "--velocity", "1000", "--design", "canard", "--delay", "0.01"], "--delay"),
    (["margins", "--velocity", "1000", "--design-velocity", "0", "--design", "both"],
     "--design-velocity"),
    (["margins", "--design", "both"], "--velocity"),
])
def test_bad_arguments_name_the_argument_in_one_line_and_exit_2(capsys, argv, argument):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and argument in err and "error" in err


def test_console_module_exits_2_without_traceback():
    proc = subprocess.run([sys.executable, "-m", "fsw_bringup_scripts.model_cli", "margins",
                           "--velocity", "1000", "--design", "both", "--dt", "0"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
