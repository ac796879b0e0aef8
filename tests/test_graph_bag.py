"""Nothing lost: a 10,000-step lockstep run recorded to a bag (recorder in the graph's executor).

Every sample topic holds exactly one message per plant sample, stamped k dt (no gap, no
duplicate), read back by two independent readers (rosbags AnyReader; mcap + mcap_ros2) with the
right types; two runs with the same seed give the same messages bit for bit.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy")

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from references import STICK

from fsw_bringup_scripts.graph import GraphConfig
from fsw_bringup_scripts.graph_bag import read_samples, run_recorded
from fsw_bringup_scripts.record import GRAPH_TOPICS
from fsw_gust.stick import stick_noise
from fsw_plant.contract import topics
from fsw_plant.contract.units import gust_to_si
from fsw_sas.designs import design_law
from fsw_sas.offline import sampled_loop

DT = 0.001
DT_NS = 1_000_000
STEPS = 10_000
SEED = 5


def fly(bag: Path) -> tuple[dict[str, int], int, int]:
    """One recorded run; returns the recorder's counts, the plant's steps and timeouts."""
    config = GraphConfig(
        velocity_ft_s=1000.0, flexible=True, dt=DT, duration=STEPS * DT,
        law=design_law(1000.0, flexible=True), gust_parameters={
            "gust_type": "dryden", "dryden_sigma": gust_to_si(3.0), "seed": SEED,
            "stick_noise": True, "dt": DT})
    _, counts, made = run_recorded(config, ("plant", "sas", "gust"), bag, wall_timeout=60.0)
    return counts, made["plant"].protocol.k, made["plant"].protocol.timeouts


@pytest.fixture(scope="module")
def bags(tmp_path_factory) -> tuple[Path, Path, tuple[dict[str, int], int, int]]:
    root = tmp_path_factory.mktemp("graph_bags")
    first = fly(root / "first")
    fly(root / "second")
    return root / "first", root / "second", first


def mcap_messages(bag: Path) -> dict[str, list]:
    """(schema name, header stamp ns, raw CDR bytes, decoded) per sample topic, mcap reader."""
    (path,) = bag.glob("*.mcap")
    out: dict[str, list] = {topic: [] for topic in GRAPH_TOPICS}
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages(
                topics=list(GRAPH_TOPICS)):
            stamp = decoded.header.stamp.sec * 10**9 + decoded.header.stamp.nanosec
            out[channel.topic].append((schema.name, stamp, message.data, decoded))
    return out


def test_every_sample_recorded_once_with_exact_stamps(bags):
    bag, _, (counts, steps, timeouts) = bags
    assert steps == STEPS and timeouts == 0
    expected = np.arange(STEPS + 1, dtype=np.int64) * DT_NS  # samples k = 0..STEPS
    for topic in topics.STEP_TOPICS:
        assert counts[topic] == STEPS + 1, (topic, counts[topic])
    samples = read_samples(bag)
    for topic, msgtype in GRAPH_TOPICS.items():
        assert samples.types[topic] == msgtype
    for topic in topics.STEP_TOPICS:
        np.testing.assert_array_equal(samples.stamps[topic], expected, err_msg=topic)
    by_mcap = mcap_messages(bag)
    for topic, msgtype in GRAPH_TOPICS.items():
        assert {m[0] for m in by_mcap[topic]} == {msgtype}
    for topic in topics.STEP_TOPICS:
        np.testing.assert_array_equal([m[1] for m in by_mcap[topic]], expected, err_msg=topic)
    # The airspeed at every step, and the one law the SAS flew, announced at step 0.
    np.testing.assert_allclose(samples.airspeed_ft_s, 1000.0, rtol=1e-15)
    (change,) = samples.law_changes
    assert change.t_ns == 0 and change.velocity_ft_s == 1000.0 and change.blend_time == 0.0
    np.testing.assert_array_equal(change.law.G_y, design_law(1000.0, flexible=True).G_y)
    # The two readers decode the same values.
    mcap_q = [m[3].position[list(m[3].name).index("q")] for m in by_mcap["/fsw/state"]]
    np.testing.assert_array_equal(mcap_q, samples.state("q"))
    np.testing.assert_array_equal([m[3].twist.angular.y for m in by_mcap[
        "/fsw/pitch_rate_command"]], samples.theta_c)
    # The bag is the closed loop: the offline sampled loop driven by the recorded gust and the
    # gust node's stick sequence (seed + 1) reproduces the recorded states.
    np.testing.assert_array_equal(samples.theta_c,
                                  stick_noise(STEPS + 1, DT, **STICK, seed=SEED + 1))
    ref = sampled_loop(1000.0, True, design_law(1000.0, flexible=True), DT, STEPS,
                       gust_ft_s=samples.gust_ft_s[:STEPS], theta_c=samples.theta_c[:STEPS])
    assert np.max(np.abs(samples.x - ref.x)) / np.max(np.abs(ref.x)) < 1e-9


def test_same_seed_gives_bit_identical_bags(bags):
    first, second, _ = bags
    a, b = mcap_messages(first), mcap_messages(second)
    for topic in GRAPH_TOPICS:
        assert [m[1] for m in a[topic]] == [m[1] for m in b[topic]], topic
        assert [m[2] for m in a[topic]] == [m[2] for m in b[topic]], topic
