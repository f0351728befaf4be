"""Biped walking in DART: fast checks that would fail if walking broke."""

import numpy as np
import pytest

from robot.course import load_course
from robot.falls import FallDetector
from robot.gait.biped import BipedWalker
from robot.sensors import torso_pitch_roll_rad
from robot.simulation import Simulation
from robot.terrain import build_skeleton


def walk(speed_mps, seconds, course="flat"):
    sim = Simulation([build_skeleton(load_course(course).terrain())])
    walker = BipedWalker(sim.robot)
    sim.robot.skeleton.setPositions(walker.initial_positions(ground_z_m=0.001))
    walker.planner.set_speed(speed_mps)
    detector, trace = FallDetector(), []
    for k in range(int(round(seconds / sim.time_step_s))):
        targets, rates, reference = walker.targets(sim.time_s, torso_pitch_roll_rad(sim.robot))
        sim.step(targets, rates)
        if k % 10 == 0:
            if event := detector.check(sim):
                return event, trace
            trace.append((reference, sim.robot.skeleton.getCOM().copy()))
    return None, trace


@pytest.fixture(scope="module")
def flat_walk():
    return walk(0.08, 6.0)


def test_the_biped_stays_up_over_a_short_flat_walk(flat_walk):
    event, trace = flat_walk
    assert event is None
    steps = {reference.step_index for reference, _ in trace if reference.phase == "single_support"}
    assert len(steps) >= 4


def test_it_moves_forward(flat_walk):
    _, trace = flat_walk
    assert trace[-1][1][0] - trace[0][1][0] > 0.2


def test_the_cog_follows_the_lipm_plan(flat_walk):
    _, trace = flat_walk
    error = np.array([com - reference.cog_position_m for reference, com in trace])
    assert np.abs(error[:, 0]).max() < 0.02  # forward [m]
    assert np.abs(error[:, 1]).max() < 0.02  # lateral sway [m]
    assert np.abs(error[:, 2]).max() < 0.02  # height [m]
