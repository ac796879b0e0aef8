"""The packaged Fast DDS profile says what the discovery timing of the nodes assumes."""

from __future__ import annotations

import xml.etree.ElementTree as ET

from fsw_plant.contract.discovery import ANNOUNCEMENT_S, DISCOVERY_ROUND_S, GRAPH_QUIET_S
from fsw_plant.contract.runtime import dds_profile

NS = {"dds": "http://www.eprosima.com"}


def seconds(element: ET.Element) -> float:
    """A Fast DDS duration element (``sec`` and ``nanosec`` children) in seconds."""
    sec = element.find("dds:sec", NS)
    nanosec = element.find("dds:nanosec", NS)
    return (int(sec.text) if sec is not None else 0) + \
        (int(nanosec.text) if nanosec is not None else 0) * 1e-9


def test_the_announcement_period_is_the_one_the_start_gate_and_the_join_count_on():
    root = ET.parse(dds_profile()).getroot()
    (participant,) = [p for p in root.iter(f"{{{NS['dds']}}}participant")
                      if p.get("is_default_profile") == "true"]
    config = participant.find("dds:rtps/dds:builtin/dds:discovery_config", NS)
    announcement = seconds(config.find("dds:leaseAnnouncement", NS))
    lease = seconds(config.find("dds:leaseDuration", NS))
    assert announcement == ANNOUNCEMENT_S
    assert 2 * announcement <= DISCOVERY_ROUND_S and announcement <= GRAPH_QUIET_S
    assert lease >= 10 * announcement   # a busy peer that misses a few announcements lives on
