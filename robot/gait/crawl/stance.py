"""Stance geometry of the crawl: limb names, the stances, and the whole-body pose that puts the limb ends in place.

Everything here is kinematics on the body model (no control state): the
walker (:mod:`robot.gait.crawl.walker`) and the transitions
(:mod:`robot.gait.transition`) call it to turn a trunk pose and four limb
ends into servo targets. Frames: x forward, y left, z up, in the world's
frame; a stance is laid out from the middle of the two soles on the ground.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robot.gait.kinematics import (
    WRIST_ABOVE_HAND_M,
    arm_inverse_kinematics,
    heading_pitch_rotation_vector,
    leg_inverse_kinematics,
    rotation_y,
    rotation_z,
    shoulder_position_m,
)
from robot.sim.body import ARM_JOINTS, LEG_JOINTS, SIDES, Robot, build_robot
from robot.sim.body_spec import FOREARM_LENGTH_M, UPPER_ARM_LENGTH_M

#: The crawl's four limbs: the soles are the rear feet, the hands the front feet. A fixed order, so that sums over
#: limbs do not depend on the hash seed.
LIMBS = ("left_rear", "left_front", "right_rear", "right_front")
#: The limb end (a body of :meth:`robot.sim.body.Robot.limb_ends`) of each crawl limb.
LIMB_ENDS = {"left_rear": "left_sole", "right_rear": "right_sole", "left_front": "left_hand",
             "right_front": "right_hand"}


@dataclass(frozen=True)
class CrawlStance:
    """The quadruped stance the crawl starts from and returns to between cycles.

    Limb ends are given from the middle of the soles on the ground; the
    pelvis pitch and lumbar pitch set the trunk (torso pitch = their sum).
    The values come from a search over poses of this body: the COG about
    halfway between soles and hands, and no self-collision in the stance or
    with any limb lifted 70 mm and carried half a stride either way. The
    stance is long because the soles must stay well behind the pelvis: with
    them under it, a lifted thigh folds into the forward-pitched torso; with
    the torso pitched less than about 1 rad the arms are nearly straight and
    a hand carried forward no longer reaches the ground. So the torso
    pitches 1.05 rad (falls are judged against this planned tilt).
    :data:`SPLAYED_STANCE` turns the toes, and with them the knees, outward
    instead, so the soles can stand under the pelvis.

    Parameters
    ----------
    pelvis_m : tuple of float
        Pelvis centre ahead of and above the soles' middle [m].
    pelvis_pitch_rad, lumbar_pitch_rad : float
        Forward pitch of the pelvis, and of the torso on the pelvis [rad].
    sole_y_m : float
        Soles left/right of the middle [m].
    hand_x_m : float
        Hands ahead of the soles [m].
    hand_y_m : float
        Hands left/right of the middle, under the shoulders [m].
    sole_yaw_rad : float
        Toes turned outward [rad], which turns the knees out beside the torso.
    """

    pelvis_m: tuple[float, float] = (0.15, 0.30)
    pelvis_pitch_rad: float = 0.6
    lumbar_pitch_rad: float = 0.45
    sole_y_m: float = 0.06
    hand_x_m: float = 0.45
    hand_y_m: float = 0.16
    sole_yaw_rad: float = 0.0

    def limb_ends_m(self) -> dict[str, np.ndarray]:
        """Bottom centres [m] of the four limb ends (keys of :data:`LIMBS`), the soles' middle at the origin."""
        return {
            "left_rear": np.array([0.0, self.sole_y_m, 0.0]),
            "right_rear": np.array([0.0, -self.sole_y_m, 0.0]),
            "left_front": np.array([self.hand_x_m, self.hand_y_m, 0.0]),
            "right_front": np.array([self.hand_x_m, -self.hand_y_m, 0.0]),
        }


#: A stance for steps and rough ground. The toes turn 1.3 rad outward, so the knees point sideways and a lifted
#: thigh folds beside the torso rather than into it: the soles then stand only 0.07 m behind the pelvis, the
#: knees 0.21 m above the ground (0.07 m in the default stance, whose shanks came down on the paper's 50 mm step
#: platform) and the stance is 0.30 m from the soles' front to the hands' back, no longer than that platform.
#: The torso pitches 1.25 rad and the arms reach the ground at 85 % of their length (89 % in the default).
SPLAYED_STANCE = CrawlStance(pelvis_m=(0.071, 0.33), pelvis_pitch_rad=0.8, lumbar_pitch_rad=0.45, sole_y_m=0.12,
                             hand_x_m=0.42, sole_yaw_rad=1.3)


def limb_normal_forces_n(sensed) -> dict[str, float]:
    """The vertical ground reaction on each crawl limb, as the robot estimates it from its force sensors.

    ``sensed.limb_vertical_forces_n()`` under the crawl's limb names.

    Parameters
    ----------
    sensed : robot.estimation.state.StateEstimator
        What the robot senses.

    Returns
    -------
    dict
        Limb name (:data:`LIMBS`) -> force [N].
    """
    forces = sensed.limb_vertical_forces_n()
    return {limb: forces[end] for limb, end in LIMB_ENDS.items()}


def rotate_xy(xy: np.ndarray, angle_rad: float) -> np.ndarray:
    """``xy`` (the first two entries) turned by ``angle_rad`` about the vertical, as a new (x, y) array."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([c * xy[0] - s * xy[1], s * xy[0] + c * xy[1]])


def _frame(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Orthonormal frame (columns) with its x along ``a`` and its y along a x b."""
    x = a / np.linalg.norm(a)
    y = np.cross(a, b)
    y /= np.linalg.norm(y)
    return np.column_stack([x, y, np.cross(x, y)])


def flat_hand_arm_angles_rad(shoulder_m, torso_rotation, hand_m) -> np.ndarray:
    """The five arm angles that put the hand's bottom centre at ``hand_m`` *and* its bottom level.

    ``robot.gait.kinematics.arm_inverse_kinematics`` keeps the shoulder yaw at 0,
    so a hand away from under its shoulder keeps the shoulder's roll (0.1-0.2
    rad in a sway) and stands on an edge: the load then rocks between the
    diagonals. Here the yaw levels it. In the upper arm's frame the
    shoulder-wrist vector and the hand's up axis both lie in the elbow's
    plane: the elbow fixes the first, the angle between them (the same in the
    torso frame) the hand's pitch in that plane, and the rotation that maps
    both pairs onto each other is the shoulder's (pitch, roll, yaw). Of the
    two solutions the one with the smaller yaw is taken.

    Parameters
    ----------
    shoulder_m : array_like
        The shoulder joint's position [m], world frame.
    torso_rotation : array_like
        The torso's rotation matrix (3 x 3), world frame.
    hand_m : array_like
        Where the hand's bottom centre goes [m], world frame.

    Returns
    -------
    numpy.ndarray
        Shoulder pitch, roll, yaw, elbow and wrist angles [rad].
    """
    torso_rotation = np.asarray(torso_rotation)
    d = torso_rotation.T @ (np.asarray(hand_m, dtype=float) + [0.0, 0.0, WRIST_ABOVE_HAND_M] - shoulder_m)
    up = torso_rotation.T @ [0.0, 0.0, 1.0]
    l1, l2 = UPPER_ARM_LENGTH_M, FOREARM_LENGTH_M
    distance = min(float(np.linalg.norm(d)), l1 + l2)  # out of reach: the straight arm aims at it
    elbow = -math.acos(min(max((distance**2 - l1**2 - l2**2) / (2 * l1 * l2), -1.0), 1.0))
    wrist = np.array([-l2 * math.sin(elbow), 0.0, -l1 - l2 * math.cos(elbow)])  # in the upper arm's frame
    angle = math.acos(min(max(float(d @ up) / float(np.linalg.norm(d)), -1.0), 1.0))
    best = None
    for hand_pitch in (math.atan2(wrist[0], wrist[2]) + angle, math.atan2(wrist[0], wrist[2]) - angle):
        shoulder = _frame(d, up) @ _frame(wrist, np.array([math.sin(hand_pitch), 0.0, math.cos(hand_pitch)])).T
        # shoulder = Ry(pitch) Rx(roll) Rz(yaw)
        angles = np.array([math.atan2(shoulder[0, 2], shoulder[2, 2]), math.asin(min(max(-shoulder[1, 2], -1.0), 1.0)),
                           math.atan2(shoulder[1, 0], shoulder[1, 1]), elbow, hand_pitch - elbow])
        if best is None or abs(angles[2]) < abs(best[2]):
            best = angles
    return best


def whole_body_targets(robot: Robot, pelvis_m, pelvis_pitch_rad: float, lumbar_pitch_rad: float,
                       limb_ends_m: dict[str, np.ndarray], arm_pose_rad: dict[str, np.ndarray] | None = None,
                       sole_yaw_rad: float | dict[str, float] = 0.0, heading_rad: float = 0.0,
                       shoulder_yaw_rad: dict[str, float] | None = None) -> np.ndarray:
    """Servo targets for a trunk pose and the limb ends placed flat.

    The legs are always placed, the arms (hands level, see
    :func:`flat_hand_arm_angles_rad`, or as level as a given
    ``shoulder_yaw_rad`` per side lets them be) unless ``arm_pose_rad``
    gives their five angles per side instead.

    Parameters
    ----------
    robot : Robot
        Gives the DOF order.
    pelvis_m : array_like
        Pelvis centre [m], world frame.
    pelvis_pitch_rad, lumbar_pitch_rad : float
        Forward pitch of the pelvis, and of the torso on it [rad].
    limb_ends_m : dict
        Limb name (:data:`LIMBS`) -> bottom-centre position [m].
    arm_pose_rad : dict, optional
        Side -> the arm's five angles [rad], instead of placing the hands.
    sole_yaw_rad : float or dict
        Toes turned outward [rad]: one angle for both soles, or one per side.
    heading_rad : float
        The trunk's heading about the vertical, from the world's x [rad].
    shoulder_yaw_rad : dict, optional
        Side -> the shoulder yaw [rad] to hold (the other arm angles then place the hand, tilted).

    Returns
    -------
    numpy.ndarray
        Servo targets [rad] in actuated DOF order.
    """
    actuated = sorted(robot.dof.values())
    column = {name: actuated.index(index) for name, index in robot.dof.items()}
    targets = np.zeros(len(actuated))
    pelvis_rotation, torso_rotation = trunk_rotations(pelvis_pitch_rad, lumbar_pitch_rad, heading_rad)
    targets[column["lumbar_pitch"]] = lumbar_pitch_rad
    for side in SIDES:
        yaw = sole_yaw_rad[side] if isinstance(sole_yaw_rad, dict) else sole_yaw_rad
        sole_rotation = rotation_z(heading_rad + (yaw if side == "left" else -yaw))
        legs = leg_inverse_kinematics(side, pelvis_m, pelvis_rotation, limb_ends_m[f"{side}_rear"], sole_rotation,
                                      clamp=True)
        targets[[column[f"{side}_{j}"] for j in LEG_JOINTS]] = legs
        hand = limb_ends_m[f"{side}_front"]
        if arm_pose_rad is not None:
            arms = arm_pose_rad[side]
        elif shoulder_yaw_rad is not None:
            shoulder = shoulder_position_m(side, pelvis_m, pelvis_rotation, torso_rotation)
            arms = arm_inverse_kinematics(side, shoulder, torso_rotation, hand, clamp=True,
                                          shoulder_yaw_rad=shoulder_yaw_rad[side])
        else:
            shoulder = shoulder_position_m(side, pelvis_m, pelvis_rotation, torso_rotation)
            arms = flat_hand_arm_angles_rad(shoulder, torso_rotation, hand)
        targets[[column[f"{side}_{j}"] for j in ARM_JOINTS]] = arms
    return targets


def trunk_rotations(pelvis_pitch_rad: float, lumbar_pitch_rad: float, heading_rad: float = 0.0):
    """Rotation matrices of a trunk facing ``heading_rad`` and pitched forward as given (angles in rad).

    Returns
    -------
    tuple of numpy.ndarray
        (pelvis rotation, torso rotation), each 3 x 3.
    """
    heading = rotation_z(heading_rad)
    return heading @ rotation_y(pelvis_pitch_rad), heading @ rotation_y(pelvis_pitch_rad + lumbar_pitch_rad)


def stance_positions(robot: Robot, stance: CrawlStance, origin_m=(0.0, 0.0, 0.0), heading_rad: float = 0.0
                     ) -> np.ndarray:
    """Generalised positions (pelvis free joint included) of the body standing in ``stance``.

    Parameters
    ----------
    robot : Robot
    stance : CrawlStance
    origin_m : array_like
        Where the soles' middle stands [m], on the ground.
    heading_rad : float
        The direction the stance faces about the vertical [rad].

    Returns
    -------
    numpy.ndarray
    """
    origin = np.asarray(origin_m, dtype=float)
    heading = rotation_z(heading_rad)
    pelvis = origin + heading @ [stance.pelvis_m[0], 0.0, stance.pelvis_m[1]]
    ends = {limb: origin + heading @ end for limb, end in stance.limb_ends_m().items()}
    targets = whole_body_targets(robot, pelvis, stance.pelvis_pitch_rad, stance.lumbar_pitch_rad, ends,
                                 sole_yaw_rad=stance.sole_yaw_rad, heading_rad=heading_rad)
    return _generalised_positions(robot, targets, pelvis, stance.pelvis_pitch_rad, heading_rad)


def _generalised_positions(robot: Robot, targets: np.ndarray, pelvis_m, pitch_rad: float, heading_rad: float
                           ) -> np.ndarray:
    """Generalised positions of the body posed in servo ``targets``.

    Parameters
    ----------
    robot : Robot
    targets : numpy.ndarray
        Joint angles [rad] in actuated DOF order.
    pelvis_m : array_like
        The pelvis centre [m].
    pitch_rad, heading_rad : float
        The pelvis' forward pitch and its heading about the vertical [rad].

    Returns
    -------
    numpy.ndarray
        All DOF: the free joint (a rotation vector, then the position), then the joints.
    """
    q = np.zeros(robot.skeleton.getNumDofs())
    q[sorted(robot.dof.values())] = targets
    q[:3] = heading_pitch_rotation_vector(heading_rad, pitch_rad)
    q[3:6] = pelvis_m
    return q


def stance_cog_offset_m(stance: CrawlStance) -> np.ndarray:
    """COG minus pelvis centre [m] of the body model standing in ``stance`` (facing +x)."""
    model = build_robot()
    q = stance_positions(model, stance)
    model.skeleton.setPositions(q)
    return model.skeleton.getCOM() - q[3:6]


class BodyModel:
    """The body model, posed in the servo targets (as a robot's encoders report): the COG it predicts, and the
    trunk of each stance."""

    def __init__(self):
        self.model = build_robot()
        self._trunks: dict[CrawlStance, np.ndarray] = {}

    def stance_trunk(self, stance: CrawlStance) -> np.ndarray:
        """The trunk of ``stance``: the shoulder yaws that level the hands in its nominal pose, held through the
        sway so that the hands do not spin on the ground.

        Returns
        -------
        numpy.ndarray
            Pelvis height [m], pelvis pitch [rad], lumbar pitch [rad], left and right shoulder yaw [rad].
        """
        if stance not in self._trunks:
            q = stance_positions(self.model, stance)
            yaws = [q[self.model.dof[f"{side}_shoulder_yaw"]] for side in SIDES]
            self._trunks[stance] = np.array([stance.pelvis_m[1], stance.pelvis_pitch_rad, stance.lumbar_pitch_rad,
                                             *yaws])
        return self._trunks[stance]

    def cog_offset_m(self, targets: np.ndarray, pelvis_m: np.ndarray, pitch_rad: float, heading_rad: float
                     ) -> np.ndarray:
        """The COG's offset [m] from the pelvis with the body posed in ``targets`` (see :func:`_generalised_positions`).

        The limbs stay on the ground while the pelvis moves, so the COG
        moves less than the pelvis (about 0.7 of a sideways sway): a fixed
        offset would leave the real COG centimetres short of the plan.
        """
        self.model.skeleton.setPositions(_generalised_positions(self.model, targets, pelvis_m, pitch_rad, heading_rad))
        return self.model.skeleton.getCOM() - pelvis_m
