"""fsw-model: eigen tables, export round trips in three formats, the locus PNG, errors."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
import scipy.io

from fsw_bringup_scripts.model_cli import main
from fsw_plant.model import linearize

JSON_KEYS = {"velocity_ft_s", "states", "inputs", "disturbances", "outputs", "A", "B",
             "B_gust", "C", "D"}


def _check_matrices(get, velocity, flexible):
    plant = linearize(velocity, flexible=flexible)
    np.testing.assert_array_equal(get("A"), plant.A)
    np.testing.assert_array_equal(get("B"), plant.B[:, :2])
    np.testing.assert_array_equal(np.reshape(get("B_gust"), (-1,)), plant.B[:, 2])
    np.testing.assert_array_equal(get("C"), plant.C)
    np.testing.assert_array_equal(get("D"), plant.D[:, :2])
    np.testing.assert_array_equal(np.reshape(get("D_gust"), (-1,)), plant.D[:, 2])


@pytest.mark.parametrize("rigid", [False, True])
def test_export_json_round_trip(tmp_path, rigid):
    out = tmp_path / "m.json"
    assert main(["export", "--velocity", "1400", "--output", str(out)]
                + (["--rigid"] if rigid else [])) == 0
    doc = json.loads(out.read_text())
    assert set(doc) >= JSON_KEYS
    assert doc["velocity_ft_s"] == 1400.0
    assert doc["inputs"] == ["flaperon", "canard"] and doc["disturbances"] == ["gust"]
    assert doc["states"] == list(linearize(1400.0, flexible=not rigid).state_labels)
    _check_matrices(lambda k: np.array(doc[k]), 1400.0, not rigid)


def test_export_npz_round_trip(tmp_path):
    out = tmp_path / "m.npz"
    assert main(["export", "--velocity", "800", "--output", str(out)]) == 0
    with np.load(out) as data:
        assert list(data["outputs"]) == list(linearize(800.0).output_labels)
        assert float(data["velocity_ft_s"]) == 800.0
        _check_matrices(lambda k: data[k], 800.0, True)


def test_export_mat_round_trip(tmp_path):
    out = tmp_path / "m.mat"
    assert main(["export", "--velocity", "2000", "--rigid", "--output", str(out)]) == 0
    data = scipy.io.loadmat(out)
    assert [str(s[0]) for s in data["states"].ravel()] == ["u0", "alpha", "theta", "q"]
    assert float(data["velocity_ft_s"].squeeze()) == 2000.0
    _check_matrices(lambda k: data[k], 2000.0, False)


def test_eig_prints_a_table_per_velocity(capsys):
    assert main(["eig", "--velocity", "500", "1000", "1400", "2000"]) == 0
    out = capsys.readouterr().out
    assert out.count("Open-loop flexible aircraft") == 4
    assert out.count("pitch divergence") == 4 and out.count("bending") == 8


def test_locus_writes_a_png(tmp_path):
    out = tmp_path / "fig1.png"
    assert main(["locus", "--from", "500", "--to", "2000", "--points", "60",
                 "--output", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("argv", [
    ["eig", "--velocity", "-500"],
    ["eig", "--velocity", "fast"],
    ["eig", "--velocity", "1000", "--bogus"],
    ["frobnicate"],
    ["export", "--velocity", "1000", "--output", "model.txt"],
    ["export", "--velocity", "1000", "--output", "/nonexistent-dir/model.json"],
    ["locus", "--points", "1", "--output", "x.png"],
    ["locus", "--from", "1500", "--to", "1000", "--output", "x.png"],
    ["locus", "--output", "x.svg"],
    ["locus", "--output", "/nonexistent-dir/x.png", "--points", "5"],
])
def test_bad_arguments_give_one_line_and_nonzero_exit(capsys, argv):
    assert main(argv) != 0
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "error" in err


def test_console_entry_point_has_no_traceback(tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, "-m", "fsw_bringup_scripts.model_cli", "export",
                           "--velocity", "-1",
                           "--output", str(tmp_path / "m.json")], capture_output=True,
                          text=True, env=env, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("suffix", [".json", ".npz", ".mat"])
def test_hardware_export_predicts_a_hardware_flight_at_its_frames(tmp_path, suffix):
    """The exported frame form (Phi, G0, G1, CONVENTION) flies what the plant node flies."""
    from fsw_plant.hardware.plant import HardwarePlant
    from fsw_plant.hardware.profiles import X29

    out = tmp_path / f"x29{suffix}"
    assert main(["export", "--velocity", "1200", "--hardware", "x29", "--dt", "0.001",
                 "--output", str(out)]) == 0
    if suffix == ".json":
        doc = {k: np.asarray(v) if isinstance(v, list) else v
               for k, v in json.loads(out.read_text()).items()}
    elif suffix == ".npz":
        with np.load(out) as data:
            doc = {k: data[k] for k in data.files}
    else:
        doc = {k: v for k, v in scipy.io.loadmat(out).items() if not k.startswith("__")}
    plant = HardwarePlant(1200.0, 0.001, X29)
    names = [str(np.ravel(s)[0]) if suffix == ".mat" else str(s) for s in np.ravel(
        doc["states"])]
    assert names == list(plant.states) and int(np.squeeze(doc["frame_steps"])) == 25
    Phi, G0, G1 = (np.asarray(doc[k], dtype=float) for k in ("Phi", "G0", "G1"))
    assert int(np.squeeze(doc["delay_frames"])) == 0
    rng = np.random.default_rng(4)
    z, previous = plant.z.copy(), np.zeros(2)
    for _ in range(8):
        u = 0.002 * rng.standard_normal(2)
        plant.command(u)
        for _ in range(25):
            plant.step(0.0)
        z = Phi @ z + G0 @ u + G1 @ previous
        previous = u
        np.testing.assert_allclose(plant.z, z, rtol=1e-9, atol=1e-15)
