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


def test_a_z_t_dot_weight_gives_the_weighted_design(capsys):
    doc = _json(capsys, ["margins", "--velocity", "1000", "--design", "flaperon",
                         "--z-t-dot-weight", "1", "--dt", "0.001", "--json"])
    ref = case_margins(CASES["flaperon"].weighted(1.0), [1000.0], 1000.0, dt=0.001)
    assert doc["z_t_dot_weight"] == 1.0 and "Z_T_dot weight 1" in doc["case"]
    assert doc["multiloop"]["disk_margin"] == pytest.approx(ref.multiloop_disk_margin[0],
                                                            rel=1e-12)


def test_table_without_json(capsys):
    assert main(["margins", "--velocity", "1000", "--design", "canard", "--dt", "0.001"]) == 0
    out = capsys.readouterr().out
    assert "canard" in out and "multiloop" in out and "MIL-F-9490D" in out
    assert "NOT met" in out  # the canard design's sampled loop keeps under 6 dB upward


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
    (["margins", "--velocity", "1000", "--design", "both", "--z-t-dot-weight", "-1"],
     "--z-t-dot-weight"),
    (["margins", "--velocity", "1000", "--design", "rigid", "--z-t-dot-weight", "1"],
     "--z-t-dot-weight"),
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


# -- on a hardware profile: the flight computer's frame loop, the same keys ------------------
@pytest.mark.parametrize("law", ["compensated", "printed", "designed"])
def test_hardware_margins_have_today_keys_and_the_frame_loop_values(capsys, law):
    from fsw_plant.hardware.profiles import X29
    from fsw_sas.frame_law import FrameLaw
    from fsw_sas.hardware_design import design_on_hardware
    from fsw_sas.hardware_margins import frame_loop_arrays, frame_margins
    from fsw_sas.saturated import fixed_law

    argv = ["margins", "--velocity", "1200", "--design", "both", "--hardware", "x29",
            "--law", law, "--json"]
    if law == "designed":
        argv += ["--rho", "100", "--z-t-dot-weight", "10", "--rate-weight", "0.1"]
    doc = _json(capsys, argv)
    assert list(doc["loops"]) == ["flaperon", "canard"]
    for loop in doc["loops"].values():
        assert set(loop) == LOOP_KEYS and set(loop["classical"]) == CLASSICAL_KEYS
    assert set(doc["multiloop"]) == {"disk_margin", "gain_margin_db", "phase_margin_deg",
                                     "frequency_rad_s"}
    assert doc["hardware"] == "x29" and doc["frame_s"] == 0.025 and doc["delay_s"] == 0.01
    if law == "designed":
        frame_law = design_on_hardware(X29, 1000.0, 0.001, rho=100.0, gamma=1.0, beta=1.0,
                                       z_t_dot_weight=10.0, rate_weight=0.1).law
    else:
        paper = fixed_law(CASES["both"], 1000.0)
        frame_law = FrameLaw.compensated(paper, X29, 0.001) if law == "compensated" \
            else FrameLaw.literal(paper)
    ref = frame_margins(frame_loop_arrays(X29, [1200.0], frame_law, 0.001)).row(0)
    assert doc["stable"] == ref["stable"]
    assert doc["multiloop"]["disk_margin"] == pytest.approx(ref["multiloop"]["disk_margin"],
                                                            rel=1e-12, abs=0.0)
    assert doc["meets_mil_f_9490d"] == ref["meets_mil_f_9490d"]


def test_the_designed_law_meets_6_db_45_deg_on_x29_where_the_paper_does_not(capsys):
    designed = _json(capsys, ["margins", "--velocity", "1000", "--design", "both", "--hardware",
                              "x29", "--law", "designed", "--rho", "100", "--z-t-dot-weight",
                              "10", "--rate-weight", "0.1", "--json"])
    paper = _json(capsys, ["margins", "--velocity", "1000", "--design", "both", "--hardware",
                           "x29", "--json"])
    assert designed["meets_mil_f_9490d"]["classical"]
    assert not paper["meets_mil_f_9490d"]["classical"]
    assert main(["margins", "--velocity", "1000", "--design", "both", "--hardware", "x29"]) == 0
    assert "on x29 (compensated" in capsys.readouterr().out


@pytest.mark.parametrize(("argv", "argument"), [
    (["--hardware", "x30"], "--hardware"),
    (["--hardware", "x29", "--delay", "0.01", "--dt", "0.001"], "--delay"),
    (["--hardware", "x29", "--dt", "0.0003"], "--dt"),
    (["--law", "designed"], "--law"),
    (["--hardware", "x29", "--rho", "10"], "--rho"),
    (["--rate-weight", "1"], "--rate-weight"),
])
def test_bad_hardware_arguments_name_the_argument_in_one_line(capsys, argv, argument):
    assert main(["margins", "--velocity", "1000", "--design", "both", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and argument in err and "error" in err
