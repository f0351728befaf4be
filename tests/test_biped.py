"""Biped walking in DART: fast checks that would fail if walking broke."""

import numpy as np
import pytest

from robot.episode.falls import FallDetector
from robot.episode.observe import attach_sensing
from robot.gait.biped import BipedWalker
from robot.sim.body import SIDES
from robot.sim.course import Course, load_course
from robot.sim.terrain import Flat, RoughGround, build_skeleton
from robot.sim.world import Simulation

pytestmark = pytest.mark.slow  # DART episodes


def walk(speed_mps, seconds, course="flat", **walker_options):
    course = load_course(course) if isinstance(course, str) else course
    sim = Simulation([build_skeleton(course.terrain())])
    walker = BipedWalker(sim.robot, **walker_options)
    start = walker.initial_positions(ground_z_m=0.001)
    sim.robot.skeleton.setPositions(start)
    _, sensed = attach_sensing(sim, start)
    walker.planner.set_speed(speed_mps)
    detector, trace = FallDetector(), []
    for k in range(int(round(seconds / sim.time_step_s))):
        targets, rates, reference = walker.targets(sim.time_s, sensed)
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


def test_the_force_feedbacks_carry_it_over_low_boxes():
    # Boxes under stiff legs: without the foot force control, the sole
    # compliance and the step adjustment, one sole takes all the weight on an
    # edge and the robot topples (docs/simulation.md). 4-8 mm boxes: on the
    # rubber pads the stiff walker no longer falls on 2-5 mm boxes (seed 0,
    # 20 s; it did on rigid soles), and falls at 12.9 s on 4-8 mm ones.
    boxes = RoughGround(1.0, height_range_m=(0.004, 0.008), size_range_m=(0.10, 0.25), density_per_m2=20.0, seed=0)
    course = Course("low_boxes", (Flat(0.5), boxes, Flat(0.7)), goal_m=2.0)
    controlled, _ = walk(0.08, 20.0, course)
    stiff, _ = walk(0.08, 20.0, course, force_gain_m_per_n_s=0.0, ankle_damping_nm_s_per_rad=0.0, step_gain=0.0)
    assert controlled is None
    assert stiff is not None and stiff.kind == "fall"


class Leaning:
    """What the robot would sense with its torso rolled by ``roll_rad``, still, its soles unloaded."""

    def __init__(self, roll_rad):
        self.tilt_rad = (0.0, roll_rad)
        self.tilt_rate_rad_s = np.zeros(2)

    @staticmethod
    def sole_normal_forces_n():
        return dict.fromkeys(SIDES, 0.0)

    @staticmethod
    def sole_pressure_moments_nm():
        return {side: np.zeros(2) for side in SIDES}


def test_the_swing_foot_lands_under_a_body_that_leans_sideways():
    # Step adjustment: with the torso rolled 0.05 rad to the left (its left side
    # down), the left swing foot is placed further left than with it upright.
    soles_y = []
    for roll_rad in (0.0, -0.05):
        sim = Simulation([build_skeleton(load_course("flat").terrain())])
        walker = BipedWalker(sim.robot)
        sim.robot.skeleton.setPositions(walker.initial_positions(ground_z_m=0.001))
        walker.planner.set_speed(0.08)
        time_s, swing_s = 0.0, 0.0
        while swing_s < 0.4:
            targets, _, reference = walker.targets(time_s, Leaning(roll_rad))
            swing_s += 0.002 if reference.stance == "right" else 0.0
            time_s += 0.002
        q = sim.robot.skeleton.getPositions()
        q[sorted(sim.robot.dof.values())] = targets
        sim.robot.skeleton.setPositions(q)
        soles_y.append(sim.robot.soles["left"].getWorldTransform().translation()[1])
    assert soles_y[1] - soles_y[0] > 0.015
