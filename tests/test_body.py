"""The robot body: what the paper says of Gorilla Robot III, and a sound DART model."""

import numpy as np
import pytest

from robot.sim import body_spec
from robot.sim.body import ARM_JOINTS, LEG_JOINTS, LUMBAR_JOINTS, SIDES, build_robot, close_body_pairs, standing_positions


@pytest.fixture(scope="module")
def robot():
    return build_robot()


def test_size_and_mass_are_those_of_gorilla_robot_iii(robot):
    assert robot.skeleton.getMass() == pytest.approx(body_spec.total_mass_kg())
    assert robot.skeleton.getMass() == pytest.approx(24.0, abs=0.5)
    assert body_spec.standing_height_m() == pytest.approx(1.0, abs=0.05)


def test_joint_counts_are_6_per_leg_5_per_arm_2_lumbar(robot):
    names = set(robot.dof)
    assert {f"{s}_{j}" for s in SIDES for j in LEG_JOINTS} <= names
    assert {f"{s}_{j}" for s in SIDES for j in ARM_JOINTS} <= names
    assert set(LUMBAR_JOINTS) <= names
    assert len(names) == 2 * 6 + 2 * 5 + 2
    pads = sum(len(p) for p in robot.pads.values())
    assert pads == 16  # four under each sole and each hand
    assert robot.skeleton.getNumDofs() == len(names) + 6 + pads  # plus the free-floating pelvis


def test_every_joint_is_a_limited_servo(robot):
    import dartpy as dart

    for name, index in robot.dof.items():
        dof = robot.skeleton.getDof(index)
        assert robot.skeleton.getJoint(name).getActuatorType() == dart.dynamics.ActuatorType.SERVO, name
        assert 0 < dof.getForceUpperLimit() <= 40.0 and dof.getForceLowerLimit() == -dof.getForceUpperLimit()
        assert 0 < dof.getVelocityUpperLimit() <= 6.0


def _box_extent_m(body, frame) -> np.ndarray:
    """(min, max) corners of ``body``'s box in ``frame``'s coordinates."""
    node = body.getShapeNode(0)
    half = node.getShape().getSize() / 2
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    transform = frame.getWorldTransform().inverse().multiply(node.getWorldTransform())
    points = np.array([transform.multiply(c) for c in corners])
    return np.array([points.min(axis=0), points.max(axis=0)])


def test_force_sensed_limb_ends_sit_on_weld_joints_with_their_pads_inside_the_outer_box(robot):
    robot.skeleton.setPositions(np.zeros(robot.skeleton.getNumDofs()))
    for name, body in robot.limb_ends().items():
        assert body.getParentJoint().getType() == "WeldJoint"
        outer = body_spec.SOLE if name.endswith("sole") else body_spec.HAND
        parts = np.array([_box_extent_m(b, body) for b in (body, *robot.pads[name])])
        extent = np.array([parts[:, 0].min(axis=0), parts[:, 1].max(axis=0)])
        np.testing.assert_allclose(extent[1] - extent[0], outer.size_m, atol=1e-12)
        bottom = -body_spec.ANKLE_HEIGHT_M if name.endswith("sole") else -body_spec.HAND.size_m[2]
        assert extent[0][2] == pytest.approx(bottom)
        for pad in robot.pads[name]:
            assert pad.getParentJoint().getType() == "PrismaticJoint"


def test_bodies_on_the_same_joint_cluster_never_collide_but_the_legs_do(robot):
    pairs = {frozenset((a.getName(), b.getName())) for a, b in close_body_pairs(robot)}
    assert frozenset(("pelvis", "left_thigh")) in pairs  # three joints apart, touching at rest
    assert frozenset(("left_shank", "left_sole")) in pairs
    assert frozenset(("left_shank", "right_shank")) not in pairs
    assert frozenset(("torso", "left_forearm")) not in pairs


def test_default_pose_puts_the_soles_below_the_hips(robot):
    skeleton = robot.skeleton
    skeleton.setPositions(np.zeros(skeleton.getNumDofs()))
    left = robot.soles["left"].getWorldTransform().translation()
    hip_drop = body_spec.HIP_DROP_M + body_spec.LEG_LENGTH_M + body_spec.ANKLE_HEIGHT_M
    assert left.tolist() == pytest.approx([0.0, body_spec.HIP_OFFSET_Y_M, -(hip_drop - body_spec.ANKLE_HEIGHT_M)])


def test_every_joint_has_its_geometric_position_limits_enforced(robot):
    for name, index in robot.dof.items():
        joint = robot.skeleton.getJoint(name)
        assert joint.areLimitsEnforced(), name
        side, _, kind = name.partition("_")
        low, high = body_spec.JOINT_LIMITS_RAD[kind if side in SIDES else name]
        assert (joint.getPositionLowerLimit(0), joint.getPositionUpperLimit(0)) == (low, high), name


def test_the_stances_lie_inside_the_joint_limits(robot):
    from robot.gait.crawl import SPLAYED_STANCE, CrawlStance, stance_positions

    skeleton = robot.skeleton
    low, high = skeleton.getPositionLowerLimits(), skeleton.getPositionUpperLimits()
    actuated = sorted(robot.dof.values())
    for q in (standing_positions(robot), stance_positions(robot, CrawlStance()),
              stance_positions(robot, SPLAYED_STANCE)):  # the splayed stance turns the toes out 1.3 rad
        assert np.all(low[actuated] <= q[actuated]) and np.all(q[actuated] <= high[actuated])
