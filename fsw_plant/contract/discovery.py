"""How long DDS discovery takes here: what a starting node may assume it has seen (no ROS).

Fast DDS (measured on this project's graph, ``benchmarks/bench_restart.py``): a participant
that starts is discovered by the participants already running at once, from the
announcements it sends as it starts; it discovers *them*, their nodes and their endpoints,
only when each of them next announces itself, which every participant does every
``ANNOUNCEMENT_S`` (the packaged profile's ``leaseAnnouncement``,
``fsw_plant/data/fastdds_profile.xml``; Fast DDS's default is 3 s). With 0.5 s a new
process saw the running plant's and gust node's endpoints 0.02-0.50 s after it started; with
0.1 s, 0.00-0.23 s.

So a node that has been up for ``DISCOVERY_ROUND_S`` (two announcement periods and slack for
a loaded machine) has seen every participant that was running when it started; one that it
has not seen by then was not there. A participant discovered later started later. The
plant's start gate (``fsw_plant.plant_start``) and a SAS joining a running loop
(``fsw_sas.sas_protocol``) wait for that round instead of a fixed delay; both also wait until
the graph they see has not changed for ``GRAPH_QUIET_S``, so that the endpoints of a
participant just discovered (sent right after it) have arrived.
"""

from __future__ import annotations

#: Every participant announces itself this often, s (``leaseAnnouncement`` in the profile).
ANNOUNCEMENT_S = 0.1
#: From a participant's start until every participant already running has announced itself
#: to it at least once, s: two announcement periods, and 0.1 s for a loaded machine (the
#: latest seen: 0.23 s with 0.1 s announcements, 2 cores shared by six sessions).
DISCOVERY_ROUND_S = 2 * ANNOUNCEMENT_S + 0.1
#: How long the discovered graph must stay unchanged before it is taken as complete, s.
GRAPH_QUIET_S = ANNOUNCEMENT_S
