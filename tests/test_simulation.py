"""The robot in DART: it stands, it falls when pushed hard, and the physics says so."""

import numpy as np
import pytest

from robot.episode.falls import FallDetector
from robot.episode.measurements import support_shift_m
from robot.sim.body import standing_positions
from robot.sim.course import Course, load_course
from robot.sim.sensors import BOTTOM_Z_M, measured_zmp, sole_loads, torso_rate_rad_s, torso_tilt_rad
from robot.sim.terrain import Flat, Steps, build_skeleton
from robot.sim.world import Push, Simulation


def standing_simulation():
    sim = Simulation([build_skeleton(load_course("flat").terrain())])
    q = standing_positions(sim.robot)
    q[5] += 0.001
    sim.robot.skeleton.setPositions(q)
    return sim, q[sim._actuated]


def hold(sim, targets, seconds, detector=FallDetector()):
    for k in range(int(round(seconds / sim.time_step_s))):
        sim.step(targets)
        if k % 10 == 0 and (event := detector.check(sim)):
            return event
    return None


def test_it_stands_and_the_feet_carry_its_weight():
    sim, targets = standing_simulation()
    assert hold(sim, targets, 1.5) is None
    loads = sole_loads(sim.robot)
    weight = sim.robot.skeleton.getMass() * 9.81
    assert sum(normal for _, normal in loads.values()) == pytest.approx(weight, rel=0.02)
    com = sim.robot.skeleton.getCOM()
    np.testing.assert_allclose(measured_zmp(sim.robot), com[:2], atol=2e-3)  # static: ZMP under the COM
    assert torso_tilt_rad(sim.robot) < 0.01 and torso_rate_rad_s(sim.robot) < 0.01


def test_a_strong_push_makes_it_fall_and_the_fall_is_detected():
    sim, targets = standing_simulation()
    sim.pushes.append(Push("torso", (80.0, 0.0, 0.0), start_s=0.2, duration_s=0.2))
    event = hold(sim, targets, 3.0)
    assert event is not None and event.kind == "fall" and 0.4 < event.time_s < 3.0


def test_a_light_push_does_not():
    sim, targets = standing_simulation()
    sim.pushes.append(Push("torso", (10.0, 0.0, 0.0), start_s=0.2, duration_s=0.1))
    assert hold(sim, targets, 1.5) is None


def test_a_body_other_than_a_limb_end_on_the_ground_is_a_fall():
    sim, targets = standing_simulation()
    q = sim.robot.skeleton.getPositions()
    q[5] = 0.30  # drop the pelvis: the knees land
    sim.robot.skeleton.setPositions(q)
    event = hold(sim, targets, 0.5, FallDetector(pelvis_height_min_m=0.0, tilt_max_rad=3.0))
    assert event is not None and "touched the ground" in event.reason


def test_a_blown_up_state_is_diverged_not_a_fall():
    sim, targets = standing_simulation()
    v = sim.robot.skeleton.getVelocities()
    v[7] = np.nan
    sim.robot.skeleton.setVelocities(v)
    assert FallDetector().check(sim).kind == "diverged"


def test_restoring_a_saved_state_replays_the_same_motion():
    sim, targets = standing_simulation()
    sim.pushes.append(Push("torso", (30.0, 10.0, 0.0), start_s=0.1, duration_s=0.1))
    state = sim.save()
    hold(sim, targets, 0.3)
    first = sim.robot.skeleton.getPositions().copy()
    sim.restore(state)
    hold(sim, targets, 0.3)
    np.testing.assert_array_equal(sim.robot.skeleton.getPositions(), first)


def test_the_support_shift_keeps_the_frame_of_the_feet_when_the_solver_unloads_both_soles():
    sim, _ = standing_simulation()
    robot = sim.robot
    soles = {side: sole.getWorldTransform().multiply([0.0, 0.0, BOTTOM_Z_M["sole"]]) for side, sole in
             robot.soles.items()}
    planned = {side: position - [1.0, 0.5, 0.0] for side, position in soles.items()}  # a plan in its own frame
    loaded = {"left_sole": (None, 100.0), "right_sole": (None, 0.0)}
    assert np.allclose(support_shift_m(soles, planned, loaded), [1.0, 0.5])
    unloaded = {"left_sole": (None, 0.0), "right_sole": (None, 0.0)}  # one 1 ms step of the contact solver
    assert np.allclose(support_shift_m(soles, planned, unloaded), [1.0, 0.5])


def test_a_start_pose_inside_the_terrain_names_the_bodies_in_it():
    """Standing 1 mm above flat ground nothing is in the terrain; moved onto the edge of a 20 mm step, both soles are."""
    sim, _ = standing_simulation()
    assert sim.bodies_in_terrain() == []
    course = Course("a step under the toes", (Flat(0.05), Steps((0.02,), (0.5,))), goal_m=0.55)
    on_step = Simulation([build_skeleton(course.terrain())])
    q = standing_positions(on_step.robot)
    q[3] += 0.1  # the soles' front halves over the step, which begins 5 cm ahead
    q[5] += 0.001
    on_step.robot.skeleton.setPositions(q)
    assert on_step.bodies_in_terrain() == ["left_sole", "right_sole"]
