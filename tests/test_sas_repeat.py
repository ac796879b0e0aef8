"""A step the plant publishes again gets the SAS's first answer again (no ROS).

In lockstep the plant republishes step k when an answer is late or lost (a lockstep timeout,
a late gust, a link that was cut). A second pass of the sample through the law would use the
first answer as u_{k-1} and give other surfaces: the flight would leave the offline loop.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_sas_protocol import World, command, make, sample

from fsw_sas.control_law import ControlLaw
from fsw_sas.designs import design_law
from fsw_sas.sas_protocol import Answer


@pytest.fixture(scope="module")
def law() -> ControlLaw:
    return design_law(1000.0)


def test_a_republished_step_gets_the_same_answer(law):
    world = World()
    protocol = make(law, world)
    answers = []
    for k in range(5):
        command(protocol, k, 0.01 * k)
        (answer,) = sample(protocol, k)
        answers.append(answer)
        if k == 2:
            for _ in range(3):                  # the plant publishes step 2 three more times
                assert sample(protocol, 2) == [answer]
    fresh = make(law, world)
    for k in range(5):
        command(fresh, k, 0.01 * k)
        (expected,) = sample(fresh, k)
        assert isinstance(expected, Answer)
        assert np.array_equal(expected.u, answers[k].u), k
    assert protocol.answered == 8 and protocol.stamps.repeats == 3


def test_a_repeat_does_not_wait_for_its_command_again(law):
    world = World()
    protocol = make(law, world)
    command(protocol, 0, 0.2)
    (answer,) = sample(protocol, 0)
    world.now += 10.0                           # its command was taken by the first answer
    assert sample(protocol, 0) == [answer]
