"""Two complete graphs at once on two ROS_DOMAIN_IDs, each undisturbed by the other.

Each domain runs ``fsw-run`` (plant, SAS, gust node with seeded stick noise, flexible design,
one process, recorded to its own bag with ``--bag``); the second domain is conftest's
``other_ros_domain`` (201..232, reserved like the first). Each bag must hold exactly its
own run: one message per sample with stamps k dt, its own seed's stick sequence, and states
equal to its own offline sampled loop; the two runs must overlap in wall time.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

pytest.importorskip("rclpy")

from references import STICK
from ros_helpers import child_processes

from fsw_bringup_scripts.bag_tools import bag_info
from fsw_bringup_scripts.graph_bag import read_samples
from fsw_gust.stick import stick_noise
from fsw_plant.contract.topics import STEP_TOPICS
from fsw_sas.designs import design_law
from fsw_sas.offline import sampled_loop

DT = 0.001
STEPS = 3000


def test_two_graphs_on_two_domains_each_match_their_own_reference(ros_domain, other_ros_domain,
                                                                  tmp_path):
    assert ros_domain != other_ros_domain
    runs = {ros_domain: 21, other_ros_domain: 22}  # domain -> seed
    with child_processes() as start:
        procs = {domain: start(
            [sys.executable, "-m", "fsw_bringup_scripts.run", "--nodes", "plant,sas,gust",
             "--design", "flexible", "--duration", str(STEPS * DT), "--dt", str(DT),
             "--stick-noise", "--seed", str(seed), "--bag", str(tmp_path / f"bag_{domain}")],
            env={"ROS_DOMAIN_ID": str(domain)}) for domain, seed in runs.items()}
        for domain, proc in procs.items():
            _, err = proc.communicate(timeout=60)
            assert proc.returncode == 0, (domain, err[-2000:])
    gains = design_law(1000.0, flexible=True)
    spans = []
    thetas = []
    for domain, seed in runs.items():
        bag = tmp_path / f"bag_{domain}"
        info = bag_info(bag)
        spans.append((info.start_ns, info.end_ns))
        rec = read_samples(bag)
        expected = np.arange(STEPS + 1, dtype=np.int64) * round(DT * 1e9)
        for topic in STEP_TOPICS:
            np.testing.assert_array_equal(rec.stamps[topic], expected, err_msg=f"{domain} {topic}")
        theta_c = stick_noise(STEPS + 1, DT, **STICK, seed=seed + 1)
        np.testing.assert_array_equal(rec.theta_c, theta_c)
        ref = sampled_loop(1000.0, True, gains, DT, STEPS, theta_c=theta_c[:STEPS])
        assert np.max(np.abs(rec.x - ref.x)) / np.max(np.abs(ref.x)) < 1e-9, domain
        thetas.append(rec.theta_c)
    assert not np.array_equal(*thetas)
    (a0, a1), (b0, b1) = spans
    assert a0 < b1 and b0 < a1, "the two graphs did not run at the same time"
