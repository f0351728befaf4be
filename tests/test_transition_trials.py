"""scripts/transition_trials.py: the policy that asks for the transition on the cushions."""

import numpy as np
import pytest

from robot.episode.policy import DecisionPoint

from script_modules import load_script


@pytest.fixture(scope="module")
def script():
    return load_script("scripts/transition_trials.py")


def point(gait: str, cog_x_m: float) -> DecisionPoint:
    return DecisionPoint(10.0, gait, 0.04, cog_x_m, np.zeros(4), None)


def test_the_biped_walks_on_until_it_is_past_the_switch_position_then_asks_for_the_quadruped(script):
    policy = script.SwitchPast(0.4)
    before, past = policy.decide(point("biped", 0.39)), policy.decide(point("biped", 0.41))
    assert (before.gait, before.speed_mps) == ("biped", script.WALK_ON_MPS)
    assert past.gait == "quadruped"


def test_after_the_transition_the_crawl_stands(script):
    decision = script.SwitchPast(0.4).decide(point("quadruped", 0.6))
    assert (decision.gait, decision.speed_mps) == ("quadruped", 0.0)
