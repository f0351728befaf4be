"""The decider: decision points at the starts of double support, and the first of a new walker after a transition."""

from types import SimpleNamespace

import numpy as np

from robot.episode.decide import Decider
from robot.episode.observe import MIN_SAMPLES, PolicyView
from robot.episode.policy import Decision
from robot.gait.switcher import TRANSITION, WALKING


class Recording:
    """A policy that keeps its gait and speed and records what it was asked to decide on."""

    def __init__(self):
        self.points = []

    def decide(self, point):
        self.points.append(point)
        return Decision(point.gait, point.speed_mps)


def run(modes_and_double_support):
    """Feed the decider one control period per (mode, double support); x1 of each sample is its index."""
    policy, view = Recording(), PolicyView()
    view.scan = "a scan"  # the decider only needs one to have come
    decider = Decider(policy, view)
    motion = SimpleNamespace(mode=WALKING, gait="biped", speed_mps=0.05, command=lambda gait, speed_mps: None)
    for i, (mode, double_support) in enumerate(modes_and_double_support):
        motion.mode = mode
        view.add(np.array([float(i), 0.0, 0.0, 0.0]), mode)
        decider.at(float(i), SimpleNamespace(is_double_support=double_support), motion, 0.0)
    return policy.points, decider.rows


def walking(periods, step=10):
    """Walking periods, a double support for the first 3 of every ``step``."""
    return [(WALKING, i % step < 3) for i in range(periods)]


def test_a_decision_comes_at_each_double_support_once_five_samples_are_in():
    points, rows = run(walking(30))
    assert [p.time_s for p in points] == [MIN_SAMPLES - 1, 10, 20]  # the first waits for five samples
    assert points[1].errors[0] == np.mean(np.arange(MIN_SAMPLES, 11))  # the samples since the last decision
    assert len(rows) == 3


def test_a_transition_drops_the_samples_and_the_new_walker_decides_once_five_of_its_own_are_in():
    periods = walking(20) + [(TRANSITION, False)] * 10 + walking(30)  # the walker takes over at period 30
    points, _ = run(periods)
    assert [p.time_s for p in points] == [MIN_SAMPLES - 1, 10, 34, 40, 50]
    assert points[2].errors[0] == np.mean(np.arange(30, 35))  # none of the transition's, nor of before it
