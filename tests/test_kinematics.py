"""Leg kinematics: the joint conventions, IK/FK round trips, reach, pelvis height, the walk in reach."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from hypothesis import given, settings
from hypothesis import strategies as st

from robot.gait.kinematics import (
    LEGS,
    heading_pitch_rotation_vector,
    hip_position_m,
    knee_for_pelvis_height_rad,
    leg_forward_kinematics,
    leg_inverse_kinematics,
    pelvis_height_m,
    rotation_x,
    rotation_y,
    rotation_z,
)
from robot.gait.biped import BipedWalker
from robot.sim.body import build_robot
from robot.sim.body_spec import ANKLE_HEIGHT_M, HIP_DROP_M, HIP_OFFSET_Y_M, LEG_LENGTH_M, SHANK_LENGTH_M, THIGH_LENGTH_M

STAND_M = np.array([0.0, 0.0, pelvis_height_m(0.0)])


def rotation(roll, pitch, yaw):
    return rotation_z(yaw) @ rotation_y(pitch) @ rotation_x(roll)


def angles(bound):
    return st.tuples(*(st.floats(-bound, bound) for _ in range(3)))


# Inside these the solution is unique (knee forward, hip roll and the hip's lean from the sole under pi/2).
joint_angles = st.tuples(
    st.floats(-1.0, 1.0), st.floats(-1.0, 1.0), st.floats(-2.0, 2.0),
    st.floats(0.05, 2.0), st.floats(-1.0, 0.5), st.floats(-1.0, 1.0),
)
positions = st.tuples(*(st.floats(-1.0, 1.0) for _ in range(3)))


@pytest.mark.parametrize("leg, side", [("left", 1), ("right", -1)])
def test_straight_leg_puts_the_sole_under_the_hip(leg, side):
    sole, sole_rotation = leg_forward_kinematics(leg, STAND_M, np.eye(3), np.zeros(6))
    np.testing.assert_allclose(sole, [0.0, side * HIP_OFFSET_Y_M, 0.0], atol=1e-15)
    np.testing.assert_allclose(sole_rotation, np.eye(3))
    assert STAND_M[2] == pytest.approx(ANKLE_HEIGHT_M + LEG_LENGTH_M + HIP_DROP_M)


def test_joint_signs_follow_the_right_hand_rule():
    def sole(joints):
        return leg_forward_kinematics("left", STAND_M, np.eye(3), joints)

    hip = hip_position_m("left", STAND_M, np.eye(3))
    position, flat = sole([0, 0, 0, np.pi / 2, -np.pi / 2, 0])  # a right-angle knee: the shank points back
    np.testing.assert_allclose(position, hip + [-SHANK_LENGTH_M, 0, -THIGH_LENGTH_M - ANKLE_HEIGHT_M], atol=1e-15)
    np.testing.assert_allclose(flat, np.eye(3), atol=1e-15)
    assert sole([0, 0, 0.3, 0, 0, 0])[0][0] < 0  # hip pitch + swings the leg back
    assert sole([0, 0.3, 0, 0, 0, 0])[0][1] > hip[1]  # hip roll + swings it to the left
    _, turned = sole([0.3, 0, 0, 0, 0, 0])
    assert turned[1, 0] > 0  # hip yaw + turns the toes to the left
    _, tilted = sole([0, 0, 0, 0, 0, 0.3])
    assert tilted[1, 2] < 0  # ankle roll + tips the sole's normal to the right


@settings(max_examples=300, deadline=None)
@given(leg=st.sampled_from(LEGS), joints=joint_angles, pelvis=positions, pelvis_angles=angles(np.pi))
def test_inverse_kinematics_inverts_forward_kinematics(leg, joints, pelvis, pelvis_angles):
    pelvis_rotation = rotation(*pelvis_angles)
    sole, sole_rotation = leg_forward_kinematics(leg, pelvis, pelvis_rotation, joints)
    solved = leg_inverse_kinematics(leg, pelvis, pelvis_rotation, sole, sole_rotation)
    np.testing.assert_allclose(solved, joints, atol=1e-9)
    again, again_rotation = leg_forward_kinematics(leg, pelvis, pelvis_rotation, solved)
    np.testing.assert_allclose(again, sole, atol=1e-9)
    np.testing.assert_allclose(again_rotation, sole_rotation, atol=1e-9)


@settings(max_examples=300, deadline=None)
@given(
    leg=st.sampled_from(LEGS), pelvis=positions, pelvis_angles=angles(np.pi), sole_angles=angles(0.6),
    direction=st.tuples(st.floats(-0.6, 0.6), st.floats(-0.6, 0.6)), reach=st.floats(0.05, 1.0),
)
def test_forward_kinematics_reaches_every_reachable_pose_inverse_kinematics_returns(
    leg, pelvis, pelvis_angles, sole_angles, direction, reach
):
    # A sole pose: the ankle below the hip within reach, the sole turned by up to 0.6 rad from the pelvis.
    pelvis_rotation = rotation(*pelvis_angles)
    down = pelvis_rotation @ rotation(*direction, 0.0) @ [0.0, 0.0, -1.0]
    ankle = hip_position_m(leg, pelvis, pelvis_rotation) + reach * (THIGH_LENGTH_M + SHANK_LENGTH_M) * down
    sole_rotation = pelvis_rotation @ rotation(*sole_angles)
    sole = ankle - sole_rotation @ [0.0, 0.0, ANKLE_HEIGHT_M]
    joints = leg_inverse_kinematics(leg, pelvis, pelvis_rotation, sole, sole_rotation)
    reached, reached_rotation = leg_forward_kinematics(leg, pelvis, pelvis_rotation, joints)
    np.testing.assert_allclose(reached, sole, atol=1e-9)
    np.testing.assert_allclose(reached_rotation, sole_rotation, atol=1e-9)
    assert joints[3] >= 0


def test_a_target_out_of_reach_names_the_leg_and_the_distance():
    sole = [0.0, -HIP_OFFSET_Y_M, STAND_M[2] - HIP_DROP_M - 0.5 - ANKLE_HEIGHT_M]  # ankle 0.5 m below the hip
    with pytest.raises(ValueError, match=r"right leg: the ankle target is 0\.5000 m from the hip"):
        leg_inverse_kinematics("right", STAND_M, np.eye(3), sole, np.eye(3))
    joints = leg_inverse_kinematics("right", STAND_M, np.eye(3), sole, np.eye(3), clamp=True)
    reached, _ = leg_forward_kinematics("right", STAND_M, np.eye(3), joints)
    assert joints[3] == 0  # stretched straight towards the target
    np.testing.assert_allclose(reached, [0.0, -HIP_OFFSET_Y_M, 0.0], atol=1e-15)
    with pytest.raises(ValueError, match="leg"):
        leg_inverse_kinematics("middle", STAND_M, np.eye(3), sole, np.eye(3))


@pytest.mark.parametrize("knee", [0.0, 0.3, 0.87, 1.5])
def test_pelvis_height_stands_the_robot_on_flat_soles(knee):
    height = pelvis_height_m(knee)
    assert knee_for_pelvis_height_rad(height) == pytest.approx(knee, abs=1e-7)
    for leg, side in (("left", 1), ("right", -1)):
        bent = [0, 0, -knee / 2, knee, -knee / 2, 0]
        sole, sole_rotation = leg_forward_kinematics(leg, [0, 0, height], np.eye(3), bent)
        np.testing.assert_allclose(sole, [0.0, side * HIP_OFFSET_Y_M, 0.0], atol=1e-15)
        np.testing.assert_allclose(sole_rotation, np.eye(3), atol=1e-15)
    with pytest.raises(ValueError, match="pelvis_height_m"):
        knee_for_pelvis_height_rad(pelvis_height_m(0.0) + 0.01)


def test_the_walk_at_top_speed_stays_in_the_legs_reach():
    walker = BipedWalker(build_robot())
    planner = walker.planner
    planner.set_speed(planner.max_speed_mps)
    for t in np.arange(0.0, 8.0, 0.01):
        ref = planner.reference(t)
        if ref.phase == "double_support" and ref.step_index == 3:
            planner.set_speed(0.0)
        pelvis = ref.cog_position_m - walker.cog_offset_m(ref)
        for leg in LEGS:
            foot = getattr(ref, f"{leg}_foot")
            sole_rotation = rotation_z(foot.yaw_rad)
            joints = leg_inverse_kinematics(leg, pelvis, np.eye(3), foot.position_m, sole_rotation)
            assert joints[3] > 0.3  # the knees stay bent, away from the straight-leg singularity
            reached, _ = leg_forward_kinematics(leg, pelvis, np.eye(3), joints)
            np.testing.assert_allclose(reached, foot.position_m, atol=1e-12)
    assert ref.phase == "standing"


@settings(max_examples=300, deadline=None)
@given(st.floats(-7.0, 7.0), st.floats(-4.0, 4.0))
def test_heading_pitch_rotation_vector_is_the_matrix_rotation(heading, pitch):
    """The closed form is the rotation of Rz(heading) Ry(pitch), with an angle in [0, pi] as scipy gives it."""
    matrix = rotation_z(heading) @ rotation_y(pitch)
    vector = heading_pitch_rotation_vector(heading, pitch)
    assert np.linalg.norm(vector) <= np.pi + 1e-12
    np.testing.assert_allclose(Rotation.from_rotvec(vector).as_matrix(), matrix, atol=1e-14)
    expected = Rotation.from_matrix(matrix).as_rotvec()
    if np.linalg.norm(expected) < np.pi - 1e-6:  # at pi, v and -v are the same rotation
        np.testing.assert_allclose(vector, expected, atol=1e-14)


def test_heading_pitch_rotation_vector_of_no_turn_is_zero():
    assert np.array_equal(heading_pitch_rotation_vector(0.0, 0.0), np.zeros(3))
    np.testing.assert_allclose(heading_pitch_rotation_vector(2 * np.pi, 0.0), np.zeros(3), atol=1e-15)  # a full turn
