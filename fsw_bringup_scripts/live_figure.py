"""Draw the panels of the fsw-live layout from a recorded bag (matplotlib; not Foxglove).

    python -m fsw_bringup_scripts.live_figure --bag BAG --output live.png [--layout FILE]

Foxglove itself cannot run here, so the picture in ``docs/live.md`` is drawn by this module:
it reads the layout file (default: the shipped one, ``live_layout``), splits the figure as the
layout's panel tree splits the window, and draws each panel from the bag's messages:

- a plot panel: each series' message path (``/topic.field[i].field``, optionally
  ``.@derivative``) evaluated on every message of its topic in the bag, against the message's
  stamp in simulation time (the log time fsw-live gives it), over the panel's sliding window
  (the last ``followingViewWidth`` s), with the series' colour and label (a ``position[i]``
  of a message with a ``name`` array, the surfaces', is labelled with the ``name[i]`` the
  bag's messages carry, e.g. ``canard``, where Foxglove shows the layout's ``surface i``; a
  series without a sample says so);
- the diagnostics summary: the newest status of each node (level and message);
- the plant's status: the newest key/values of the plant (``selectedHardwareId``);
- the raw-message panel: the newest law change's fields.

It is a rendering of what the layout defines, on the bag's every sample (the live view shows
at most ``--rate`` samples a second of them, so its derivative is over longer intervals).
"""

from __future__ import annotations

import json
import re
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fsw_bringup_scripts.cli import OneLineArgumentParser, output_file
from fsw_bringup_scripts.live_settings import layout_path

_PATH = re.compile(r"^(/[^.]+)\.(.+?)(\.@derivative)?$")
_PART = re.compile(r"^(\w+)(?:\[(\d+)\])?$")
LEVELS = {0: ("OK", "#2ca02c"), 1: ("WARN", "#ff7f0e"), 2: ("ERROR", "#d62728"),
          3: ("STALE", "#7f7f7f")}
#: Size of the text in the text panels, points (monospace: a character is 0.6 of it wide).
TEXT_POINTS = 7


@dataclass(frozen=True)
class MessagePath:
    """A parsed Foxglove message path: topic, fields (name, index or None), derivative."""

    topic: str
    fields: tuple[tuple[str, int | None], ...]
    derivative: bool

    @classmethod
    def parse(cls, text: str) -> MessagePath:
        """``/fsw/state.position[1]`` and the like; ValueError for any other form."""
        found = _PATH.match(text)
        parts = [_PART.match(p) for p in found.group(2).split(".")] if found else [None]
        if found is None or None in parts:
            raise ValueError(f"unsupported message path {text!r}")
        fields = tuple((m.group(1), None if m.group(2) is None else int(m.group(2)))
                       for m in parts)
        return cls(found.group(1), fields, found.group(3) is not None)

    def value(self, msg: object) -> float | None:
        """The path's number in ``msg`` (a deserialized message), None where ``msg`` has no
        such field or index (Foxglove then draws no point)."""
        for name, index in self.fields:
            msg = getattr(msg, name, None)
            if msg is None or (index is not None and index >= len(msg)):
                return None
            if index is not None:
                msg = msg[index]
        return float(msg)


def stamp_s(msg: object) -> float:
    """A message's stamp (header or Clock), s of simulation time."""
    stamp = msg.header.stamp if hasattr(msg, "header") else msg.clock
    return stamp.sec + stamp.nanosec * 1e-9


def read_bag(bag: Path, wanted: set[str]) -> dict[str, list]:
    """The deserialized messages of the ``wanted`` topics of ``bag``, in bag order."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    out: dict[str, list] = {topic: [] for topic in wanted}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        connections = [c for c in reader.connections if c.topic in wanted]
        for connection, _, raw in reader.messages(connections=connections):
            out[connection.topic].append(reader.deserialize(raw, connection.msgtype))
    return out


def series_points(path: MessagePath, messages: list) -> tuple[np.ndarray, np.ndarray]:
    """x (s) and y of one series; the derivative is dy/dx between successive samples."""
    points = [(stamp_s(m), path.value(m)) for m in messages]
    x = np.array([t for t, value in points if value is not None])
    y = np.array([value for _, value in points if value is not None])
    if path.derivative and len(x) > 1:
        return x[1:], np.diff(y) / np.diff(x)
    return x, y


def series_label(path: MessagePath, label: str, messages: list, drawn: int) -> str:
    """The legend's label of a series (see the module docstring)."""
    if not drawn:
        return f"{label} (no samples)"
    name, index = path.fields[-1]
    if name != "position" or index is None:
        return label
    names = dict.fromkeys(m.name[index] for m in messages if index < len(m.name))
    return "/".join(names) + (" rate" if path.derivative else "")


def draw_plot(ax, config: dict, messages: dict[str, list]) -> None:
    ends = []
    for series in config["paths"]:
        path = MessagePath.parse(series["value"])
        x, y = series_points(path, messages[path.topic])
        label = series_label(path, series.get("label", series["value"]), messages[path.topic],
                             len(x))
        ax.plot(x, y, color=series.get("color"), label=label, linewidth=1.0)
        if len(x):
            ends.append(x[-1])
    if ends:
        end = max(ends)
        ax.set_xlim(max(0.0, end - config.get("followingViewWidth", end)), end)
    ax.grid(True, linewidth=0.3)
    ax.legend(loc="upper right", fontsize=7, framealpha=0.7)
    ax.tick_params(labelsize=7)
    ax.set_xlabel("simulation time, s", fontsize=7)


def newest_statuses(arrays: list) -> dict[tuple[str, str], object]:
    """The newest DiagnosticStatus of each (hardware_id, name)."""
    newest: dict[tuple[str, str], object] = {}
    for array in arrays:
        for status in array.status:
            newest[(status.hardware_id, status.name)] = status
    return newest


def text_rows(ax, rows: Sequence[tuple[str, str]]) -> None:
    """Draw ``(text, colour)`` rows top-down in ``ax`` (no axes), each cut to the panel's
    width."""
    ax.axis("off")
    inches = ax.get_position().width * ax.figure.get_figwidth()
    chars = int(inches * 72 / (0.6 * TEXT_POINTS))
    step = min(0.09, 0.95 / max(1, len(rows)))
    for i, (text, color) in enumerate(rows):
        ax.text(0.01, 0.97 - i * step, text if len(text) <= chars else text[:chars - 1] + "…",
                color=color, fontsize=TEXT_POINTS, family="monospace", va="top",
                transform=ax.transAxes)


def draw_summary(ax, config: dict, messages: dict[str, list]) -> None:
    rows = []
    for (hardware_id, _), status in sorted(newest_statuses(
            messages[config["topicToRender"]]).items()):
        level, color = LEVELS.get(int(status.level), ("?", "black"))
        rows.append((f"{level:5s} {hardware_id}: {status.message}", color))
    text_rows(ax, rows or [("no diagnostics in the bag", "black")])


def draw_status(ax, config: dict, messages: dict[str, list]) -> None:
    statuses = [s for (hardware_id, _), s in newest_statuses(
        messages[config["topicToRender"]]).items()
        if hardware_id == config["selectedHardwareId"]]
    if not statuses:
        text_rows(ax, [(f"no status of {config['selectedHardwareId']}", "black")])
        return
    status = statuses[0]
    level, color = LEVELS.get(int(status.level), ("?", "black"))
    rows = [(f"{level}: {status.message}", color)]
    rows += [(f"{kv.key} = {kv.value}", "black") for kv in status.values]
    text_rows(ax, rows)


def draw_raw(ax, config: dict, messages: dict[str, list]) -> None:
    changes = messages[config["topicPath"]]
    if not changes:
        text_rows(ax, [("no message on " + config["topicPath"], "black")])
        return
    newest = changes[-1]
    status = newest.status[0]
    rows = [(f"header.stamp: {stamp_s(newest):.3f} s", "black"),
            (f"status[0].message: {status.message}", "black")]
    rows += [(f"  {kv.key}: {kv.value}", "black") for kv in status.values]
    text_rows(ax, rows)


DRAW = {"Plot": draw_plot, "DiagnosticSummary": draw_summary,
        "DiagnosticStatusPanel": draw_status, "RawMessages": draw_raw}


def panel_topics(config_by_id: dict) -> set[str]:
    """Every topic the layout's panels read."""
    found = set()
    for panel_id, config in config_by_id.items():
        kind = panel_id.split("!")[0]
        if kind == "Plot":
            found.update(MessagePath.parse(s["value"]).topic for s in config["paths"])
        elif kind == "RawMessages":
            found.add(config["topicPath"])
        else:
            found.add(config["topicToRender"])
    return found


def rectangles(tree: object, box: tuple[float, float, float, float]) -> list:
    """(panel id, (left, bottom, width, height)) for every leaf of the layout's panel tree,
    split as Foxglove splits it (``row``: side by side, ``column``: one above the other)."""
    if isinstance(tree, str):
        return [(tree, box)]
    left, bottom, width, height = box
    share = tree.get("splitPercentage", 50.0) / 100.0
    if tree["direction"] == "row":
        first = (left, bottom, width * share, height)
        second = (left + width * share, bottom, width * (1 - share), height)
    else:
        first = (left, bottom + height * (1 - share), width, height * share)
        second = (left, bottom, width, height * (1 - share))
    return rectangles(tree["first"], first) + rectangles(tree["second"], second)


def render(layout: dict, bag: Path, output: Path, note: str) -> None:
    """Draw ``layout``'s panels from ``bag`` into the PNG ``output``; ``note`` at the foot."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    messages = read_bag(bag, panel_topics(layout["configById"]))
    fig = plt.figure(figsize=(16, 9), dpi=100)
    pad = 0.012
    for panel_id, (left, bottom, width, height) in rectangles(
            layout["layout"], (0.0, 0.03, 1.0, 0.97)):
        config = layout["configById"][panel_id]
        ax = fig.add_axes((left + 3 * pad, bottom + 4 * pad, width - 4 * pad,
                           height - 7 * pad))
        DRAW[panel_id.split("!")[0]](ax, config, messages)
        ax.set_title(config.get("foxglovePanelTitle", panel_id), fontsize=8, loc="left")
    fig.text(0.005, 0.008, note, fontsize=7, color="#555555")
    fig.savefig(output)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """``python -m fsw_bringup_scripts.live_figure``; exit code 2 on a bad argument."""
    p = OneLineArgumentParser(prog="live_figure", description="Draw the fsw-live layout's "
                              "panels from a bag (matplotlib, not Foxglove).")
    p.add_argument("--bag", required=True, type=Path, help="a bag recorded from the graph")
    p.add_argument("--output", required=True, type=output_file, help="PNG file to write")
    p.add_argument("--layout", type=Path, default=Path(layout_path()),
                   help="Foxglove layout file (default: the shipped one)")
    args = p.parse_args(sys.argv[1:] if argv is None else argv)
    for name in ("bag", "layout"):
        if not getattr(args, name).exists():
            p.error(f"argument --{name}: {getattr(args, name)} does not exist")
    layout = json.loads(args.layout.read_text())
    note = (f"Drawn with matplotlib by fsw_bringup_scripts.live_figure from the bag "
            f"{args.bag.name} and the panels of {args.layout.name}: not a Foxglove screenshot.")
    render(layout, args.bag, args.output, note)
    return 0


if __name__ == "__main__":
    sys.exit(main())
