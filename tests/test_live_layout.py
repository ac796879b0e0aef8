"""The shipped Foxglove layout: up to date with the contract, every panel configured and
placed, every message path valid for the topic's installed type; and its rendering from a bag
(``live_figure``) draws the bag's values."""

from __future__ import annotations

import json
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy")

from rosbags.typesys import Stores, get_typestore

from fsw_bringup_scripts import live_figure, live_layout
from fsw_bringup_scripts.bag_storage import message_class, open_writer
from fsw_bringup_scripts.live_figure import MessagePath, rectangles
from fsw_bringup_scripts.live_settings import DEFAULT_TOPICS, layout_path
from fsw_plant import plant_params
from fsw_plant.contract import topics


def leaves(tree) -> list[str]:
    return [tree] if isinstance(tree, str) else leaves(tree["first"]) + leaves(tree["second"])


def test_the_shipped_file_is_the_generated_layout():
    with open(layout_path()) as handle:
        assert handle.read() == live_layout.layout_text(), (
            "stale: python -m fsw_bringup_scripts.live_layout --write")


def test_every_panel_is_configured_and_placed_once():
    layout = live_layout.layout()
    placed = leaves(layout["layout"])
    assert sorted(placed) == sorted(layout["configById"])
    assert len(set(placed)) == len(placed)
    area = sum(w * h for _, (_, _, w, h) in rectangles(layout["layout"], (0, 0, 1, 1)))
    assert area == pytest.approx(1.0)


def test_the_panels_read_the_relayed_topics_with_valid_paths():
    layout = live_layout.layout()
    configs = layout["configById"]
    assert live_figure.panel_topics(configs) <= set(DEFAULT_TOPICS)
    for panel_id, config in configs.items():
        for series in config.get("paths", []):
            path = MessagePath.parse(series["value"])
            msg = message_class(topics.type_name(path.topic))()
            for name, index in path.fields:
                assert name in msg.get_fields_and_field_types(), (panel_id, series["value"])
                msg = getattr(msg, name)
                if index is not None:
                    assert path.topic != topics.STATE or index < len(live_layout.STATE_NAMES)
                    msg = 0.0
            assert isinstance(msg, float), (panel_id, series["value"])
    status = configs[live_layout.STATUS_PANEL]
    assert status["selectedHardwareId"] == plant_params.NODE_NAME
    assert status["selectedName"] == f"/{plant_params.NODE_NAME}"


def test_state_paths_name_the_right_entries():
    assert live_layout.state("alpha") == "/fsw/state.position[1]"
    assert live_layout.state("Z_T") == "/fsw/state.position[4]"
    assert live_layout.surface(1, rate=True) == "/fsw/surfaces.position[1].@derivative"
    with pytest.raises(ValueError, match="unsupported message path"):
        MessagePath.parse("/fsw/state.position[:]")


def write_bag(path) -> None:
    """A small bag of the layout's topics (rosbags' own serializer): 20 steps of 10 ms,
    alpha = 0.01 k, one surface at 0.002 k^2, a plant report and a law change."""
    store = get_typestore(Stores.ROS2_JAZZY)
    t = store.types
    writer = open_writer(path)
    connections = {topic: writer.add_connection(topic, topics.type_name(topic), typestore=store)
                   for topic in DEFAULT_TOPICS}

    def write(topic: str, k: int, msg) -> None:
        writer.write(connections[topic], k, store.serialize_cdr(msg, topics.type_name(topic)))

    none = np.zeros(0)
    for k in range(20):
        header = t["std_msgs/msg/Header"](
            stamp=t["builtin_interfaces/msg/Time"](*divmod(k * 10_000_000, 1_000_000_000)),
            frame_id="")
        joint = t["sensor_msgs/msg/JointState"]
        write(topics.STATE, k, joint(header, list(live_layout.STATE_NAMES),
                                     np.array([0.0, 0.01 * k, 0.0, 0.0, 0.0, 0.0]), none, none))
        write(topics.SURFACES, k, joint(header, ["canard"], np.array([0.002 * k * k]), none,
                                        none))
        vector = t["geometry_msgs/msg/Vector3"](0.0, 0.0, 0.0)
        write(topics.GUST, k, t["geometry_msgs/msg/Vector3Stamped"](header, vector))
        write(topics.PITCH_RATE_COMMAND, k, t["geometry_msgs/msg/TwistStamped"](
            header, t["geometry_msgs/msg/Twist"](vector, vector)))
    status, value = t["diagnostic_msgs/msg/DiagnosticStatus"], t["diagnostic_msgs/msg/KeyValue"]
    array = t["diagnostic_msgs/msg/DiagnosticArray"]
    write(topics.DIAGNOSTICS, 20, array(header, [status(0, "/fsw_plant", "finished", "fsw_plant",
                                                        [value("lockstep_timeouts", "0")])]))
    write(topics.GAIN_CHANGES, 0, array(header, [status(0, "/fsw_sas", "design point",
                                                        "fsw_sas", [])]))
    writer.close()


def test_the_rendering_draws_the_bags_values(tmp_path):
    bag, png = tmp_path / "bag", tmp_path / "live.png"
    write_bag(bag)
    messages = live_figure.read_bag(bag, live_figure.panel_topics(live_layout.layout()[
        "configById"]))
    x, y = live_figure.series_points(MessagePath.parse(live_layout.state("alpha")),
                                     messages[topics.STATE])
    np.testing.assert_allclose(x, 0.01 * np.arange(20))
    np.testing.assert_allclose(y, 0.01 * np.arange(20))
    x, rate = live_figure.series_points(MessagePath.parse(live_layout.surface(0, rate=True)),
                                        messages[topics.SURFACES])
    np.testing.assert_allclose(rate, 0.2 * (2 * np.arange(1, 20) - 1))   # d(0.002 k^2)/dt
    x, y = live_figure.series_points(MessagePath.parse(live_layout.surface(1)),
                                     messages[topics.SURFACES])
    assert len(x) == 0                                   # one surface: no second series
    assert live_figure.main(["--bag", str(bag), "--output", str(png)]) == 0
    head = png.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    assert struct.unpack(">II", head[16:24]) == (1600, 900)


def test_the_rendering_refuses_a_missing_bag(tmp_path, capsys):
    with pytest.raises(SystemExit) as stop:
        live_figure.main(["--bag", str(tmp_path / "none"), "--output", str(tmp_path / "a.png")])
    assert stop.value.code == 2
    assert capsys.readouterr().err.strip() == (
        f"live_figure: error: argument --bag: {tmp_path / 'none'} does not exist")


def test_the_layout_file_is_json_with_the_export_keys():
    with open(layout_path()) as handle:
        exported = json.load(handle)
    assert set(exported) == {"configById", "globalVariables", "userNodes", "playbackConfig",
                             "layout"}


def documented_commands() -> list[list[str]]:
    """The two commands docs/live.md says made docs/live.png (the flight, the rendering)."""
    text = (Path(__file__).resolve().parents[1] / "docs" / "live.md").read_text()
    lines = [line.split() for line in text.splitlines()
             if (line.startswith("    fsw-run ") and "--bag" in line)
             or line.startswith("    python -m fsw_bringup_scripts.live_figure")]
    assert [line[0] for line in lines] == ["fsw-run", "python"], lines
    return lines


def test_the_documented_picture_commands_draw_a_short_flight(tmp_path):
    """docs/live.md's two commands, the flight shortened to 0.2 s: the bag renders, the
    surface series named from the bag (the design point's canard) and the second empty."""
    flight, figure = documented_commands()
    flight[flight.index("--duration") + 1] = "0.2"
    bag, png = tmp_path / "live_bag", tmp_path / "live.png"
    flight[flight.index("--bag") + 1] = str(bag)
    figure[figure.index("--bag") + 1], figure[figure.index("--output") + 1] = str(bag), str(png)
    done = subprocess.run([sys.executable, "-m", "fsw_bringup_scripts.run", *flight[1:]],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    done = subprocess.run([sys.executable, *figure[1:]], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0 and done.stderr == "", done.stderr[-2000:]
    assert struct.unpack(">II", png.read_bytes()[16:24]) == (1600, 900)
    surfaces = live_figure.read_bag(bag, {topics.SURFACES})[topics.SURFACES]
    labels = []
    for index in (0, 1):
        path = MessagePath.parse(live_layout.surface(index))
        x, _ = live_figure.series_points(path, surfaces)
        labels.append(live_figure.series_label(path, f"surface {index}", surfaces, len(x)))
    assert len(surfaces) == 201 and labels == ["canard", "surface 1 (no samples)"]
