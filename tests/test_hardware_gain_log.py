"""A scheduler that switches the SAS's gains often (on hardware ``fsw-envelope`` pushes every
1 ft/s and the SAS switches at once: 1764 changes over its ramp) does not flood the log: the
first switch says "gains now" at INFO, those within fsw_sas.sas_protocol.GAINS_INFO_PERIOD_S
after it at DEBUG, and the next INFO counts them."""

from __future__ import annotations

import itertools
import math

from fsw_plant.contract.actions import Log
from fsw_plant.hardware.profiles import X29
from fsw_sas.designs import design_law
from fsw_sas.frame_law import FrameLaw
from fsw_sas.sas_protocol import GAINS_INFO_PERIOD_S, SasGraph, SasProtocol, SasSettings

DT = 0.001


class Clock:
    now = 0.0

    def __call__(self) -> float:
        return self.now


def test_frequent_switches_say_info_once_a_period_and_count_the_rest():
    clock = Clock()
    laws = [FrameLaw.compensated(design_law(v, flexible=True), X29, DT)
            for v in (1000.0, 1001.0)]
    protocol = SasProtocol(laws[0], SasSettings(join_grace=0.0, blend_time=0.0, dt=DT,
                                                hardware="x29"),
                           "/fsw/measurements", "/fsw/pitch_rate_command", clock)
    assert protocol.on_graph(SasGraph()) == []
    every = 0.025                                   # a switch every frame, 10 periods long
    changes = round(10 * GAINS_INFO_PERIOD_S / every)
    logs: list[tuple[float, Log]] = []
    for i in range(changes):
        clock.now = i * every
        (log,) = protocol.change_law(laws[(i + 1) % 2], 1000.0 + (i + 1) % 2)
        assert isinstance(log, Log) and log.text.startswith("gains now: ")
        logs.append((clock.now, log))
    info = [(t, log) for t, log in logs if log.level == "info"]
    assert logs[0][1].level == "info" and "more changes" not in logs[0][1].text
    assert len(info) == math.ceil(changes * every / GAINS_INFO_PERIOD_S)
    for (start, _), (t, log) in itertools.pairwise(info):
        assert t - start >= GAINS_INFO_PERIOD_S
        between = sum(x.level == "debug" for s, x in logs if start < s < t)
        assert f"({between} more changes in the last" in log.text
    assert sum(log.level == "debug" for _, log in logs) == changes - len(info)


def test_a_switch_after_a_quiet_period_says_info_at_once():
    clock = Clock()
    law, other = design_law(1000.0), design_law(1400.0)
    protocol = SasProtocol(law, SasSettings(join_grace=0.0, blend_time=0.0),
                           "/fsw/measurements", "/fsw/pitch_rate_command", clock)
    assert protocol.change_law(other)[0].level == "info"
    clock.now = 0.5
    assert protocol.change_law(law)[0].level == "debug"
    clock.now = 0.5 + GAINS_INFO_PERIOD_S
    (log,) = protocol.change_law(other)
    assert log.level == "info" and "(1 more changes in the last" in log.text
