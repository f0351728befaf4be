"""Forward and analytic inverse kinematics of one 6-DOF leg of the robot (``robot.sim.body_spec``).

The leg, from the pelvis: hip yaw (about z), hip roll (x), hip pitch (y),
knee pitch (y), ankle pitch (y), ankle roll (x). Every angle is positive about
its axis by the right-hand rule, and all are zero with the leg straight down
and the sole flat, so a positive knee angle bends the knee forward as a
human's. The three hip axes meet at the hip joint, (0, +-HIP_OFFSET_Y_M,
-HIP_DROP_M) from the pelvis centre in the pelvis frame (+ for the left leg);
the two ankle axes meet at the ankle, ANKLE_HEIGHT_M above the bottom centre
of the sole. Because both ends are spherical, the inverse kinematics has the
closed form of Kajita et al. (*Introduction to Humanoid Robotics*, 2.5): the
knee from the hip-ankle distance, the ankle from where the hip lies seen from
the sole, and the hip from the rotation that remains.

The solution returned is the one with the knee bent forward (knee >= 0), the
hip roll inside (-pi/2, pi/2) and the forward lean of the hip, seen from the
sole, inside (-pi/2, pi/2); within those every reachable pose has exactly one.

Pelvis and COG
--------------
The walking pattern (``robot.gait.lipm``) plans the COG; the legs need the
pelvis. The biped walker (``robot.gait.biped``) places the pelvis where the
body model, posed in the joint targets, puts the planned COG: with the knees
bent the COG is about 13 mm ahead of the pelvis centre.
"""

from __future__ import annotations

import math

import numpy as np

from robot.sim import body_spec as spec
from robot.sim.body_spec import ANKLE_HEIGHT_M, HIP_DROP_M, HIP_OFFSET_Y_M, SHANK_LENGTH_M, THIGH_LENGTH_M

LEGS = ("left", "right")
#: A target this far beyond the straight leg still counts as reached (rounding of a straight pose).
_REACH_TOLERANCE_M = 1e-12


def rotation_x(angle_rad: float) -> np.ndarray:
    """Rotation matrix about x."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rotation_y(angle_rad: float) -> np.ndarray:
    """Rotation matrix about y."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rotation_z(angle_rad: float) -> np.ndarray:
    """Rotation matrix about z."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def heading_pitch_rotation_vector(heading_rad: float, pitch_rad: float) -> np.ndarray:
    """The rotation vector [rad] of ``rotation_z(heading_rad) @ rotation_y(pitch_rad)``, the angle in [0, pi].

    A free joint's rotation, in closed form from the product of the two
    half-angle quaternions (scipy's general conversion of the matrix costs
    about 0.1 ms, a twentieth of a walker's control period).

    Examples
    --------
    >>> from scipy.spatial.transform import Rotation
    >>> v = heading_pitch_rotation_vector(0.4, 1.2)
    >>> np.allclose(v, Rotation.from_matrix(rotation_z(0.4) @ rotation_y(1.2)).as_rotvec(), atol=1e-15)
    True
    """
    cz, sz = math.cos(heading_rad / 2), math.sin(heading_rad / 2)
    cy, sy = math.cos(pitch_rad / 2), math.sin(pitch_rad / 2)
    w, vector = cz * cy, np.array([-sz * sy, cz * sy, sz * cy])  # qz(heading) qy(pitch), (w, x, y, z)
    if w < 0:
        w, vector = -w, -vector  # the same rotation, turned the short way
    sine = float(np.linalg.norm(vector))
    if sine == 0.0:
        return np.zeros(3)
    return vector * (2.0 * math.atan2(sine, w) / sine)


#: Each hip joint from the pelvis centre, in the pelvis frame [m].
_HIP_IN_PELVIS_M = {"left": np.array([0.0, HIP_OFFSET_Y_M, -HIP_DROP_M]),
                    "right": np.array([0.0, -HIP_OFFSET_Y_M, -HIP_DROP_M])}
#: The ankle from the sole's bottom centre, in the sole frame [m].
_ANKLE_IN_SOLE_M = np.array([0.0, 0.0, ANKLE_HEIGHT_M])


def hip_position_m(leg: str, pelvis_position_m, pelvis_rotation) -> np.ndarray:
    """Where the hip joint of ``leg`` is in the world."""
    offset_m = _HIP_IN_PELVIS_M.get(leg)
    if offset_m is None:
        raise ValueError(f"leg: must be one of {LEGS}, got {leg!r}")
    return np.asarray(pelvis_position_m) + np.asarray(pelvis_rotation) @ offset_m


def leg_forward_kinematics(leg: str, pelvis_position_m, pelvis_rotation, joint_angles_rad):
    """Sole pose (bottom centre position, rotation matrix) from the six joint angles.

    Examples
    --------
    >>> position, rotation = leg_forward_kinematics("left", [0, 0, 0.54], np.eye(3), np.zeros(6))
    >>> position.round(12)  # straight leg: the sole on the ground under the hip
    array([0.  , 0.06, 0.  ])
    """
    yaw, roll, hip_pitch, knee, ankle_pitch, ankle_roll = joint_angles_rad
    thigh = np.asarray(pelvis_rotation) @ rotation_z(yaw) @ rotation_x(roll) @ rotation_y(hip_pitch)
    shank = thigh @ rotation_y(knee)
    sole = shank @ rotation_y(ankle_pitch) @ rotation_x(ankle_roll)
    ankle = (hip_position_m(leg, pelvis_position_m, pelvis_rotation)
             + thigh @ [0.0, 0.0, -THIGH_LENGTH_M] + shank @ [0.0, 0.0, -SHANK_LENGTH_M])
    return ankle + sole @ [0.0, 0.0, -ANKLE_HEIGHT_M], sole


def leg_inverse_kinematics(leg: str, pelvis_position_m, pelvis_rotation, sole_position_m, sole_rotation,
                           clamp: bool = False) -> np.ndarray:
    """The six joint angles [rad] that put the sole of ``leg`` at the given pose.

    Parameters
    ----------
    leg : {"left", "right"}
    pelvis_position_m, pelvis_rotation : array_like
        Pelvis centre (3,) and rotation matrix (3, 3) in the world.
    sole_position_m, sole_rotation : array_like
        Bottom centre of the sole (3,) and its rotation matrix (3, 3).
    clamp : bool
        When the ankle is out of the leg's reach, stretch the leg straight
        towards it instead of raising.

    Raises
    ------
    ValueError
        When the ankle is out of reach (and ``clamp`` is False); the message
        names the leg and the distance.

    Examples
    --------
    >>> pelvis = [0.0, 0.0, pelvis_height_m(0.6)]
    >>> q = leg_inverse_kinematics("right", pelvis, np.eye(3), [0.0, -0.06, 0.0], np.eye(3))
    >>> np.allclose(q, [0, 0, -0.3, 0.6, -0.3, 0])  # hip and ankle pitch share the knee bend
    True
    """
    sole_rotation = np.asarray(sole_rotation)
    ankle = np.asarray(sole_position_m) + sole_rotation @ _ANKLE_IN_SOLE_M
    to_hip = sole_rotation.T @ (hip_position_m(leg, pelvis_position_m, pelvis_rotation) - ankle)  # sole frame
    distance = math.sqrt(to_hip @ to_hip)
    l1, l2 = THIGH_LENGTH_M, SHANK_LENGTH_M
    if not clamp and not abs(l1 - l2) < distance <= l1 + l2 + _REACH_TOLERANCE_M:
        raise ValueError(
            f"{leg} leg: the ankle target is {distance:.4f} m from the hip, outside the leg's reach "
            f"({abs(l1 - l2):.3f} m, {l1 + l2:.3f} m]"
        )
    knee = math.acos(min(max((distance**2 - l1**2 - l2**2) / (2 * l1 * l2), -1.0), 1.0))
    ankle_roll = math.atan2(to_hip[1], to_hip[2])
    lean = math.atan2(to_hip[0], math.hypot(to_hip[1], to_hip[2]))  # of the hip, forward, seen from the sole
    ankle_pitch = -lean - math.atan2(l1 * math.sin(knee), l1 * math.cos(knee) + l2)
    hip = np.asarray(pelvis_rotation).T @ sole_rotation @ rotation_x(-ankle_roll) @ rotation_y(-knee - ankle_pitch)
    yaw = math.atan2(-hip[0, 1], hip[1, 1])  # hip = Rz(yaw) Rx(roll) Ry(pitch)
    roll = math.atan2(hip[2, 1], hip[1, 1] * math.cos(yaw) - hip[0, 1] * math.sin(yaw))
    hip_pitch = math.atan2(-hip[2, 0], hip[2, 2])
    return np.array([yaw, roll, hip_pitch, knee, ankle_pitch, ankle_roll])


def pelvis_height_m(knee_rad: float) -> float:
    """Pelvis centre above the ground, standing upright on flat soles under the hips with this knee bend.

    Examples
    --------
    >>> round(pelvis_height_m(0.0), 3)  # straight legs
    0.54
    """
    l1, l2 = THIGH_LENGTH_M, SHANK_LENGTH_M
    return ANKLE_HEIGHT_M + math.sqrt(l1**2 + l2**2 + 2 * l1 * l2 * math.cos(knee_rad)) + HIP_DROP_M


def knee_for_pelvis_height_rad(pelvis_height_m: float) -> float:
    """The knee bend that lowers the pelvis centre to ``pelvis_height_m`` (inverse of :func:`pelvis_height_m`).

    Examples
    --------
    >>> round(knee_for_pelvis_height_rad(0.50), 2)
    0.86
    """
    l1, l2 = THIGH_LENGTH_M, SHANK_LENGTH_M
    distance = pelvis_height_m - ANKLE_HEIGHT_M - HIP_DROP_M
    if not abs(l1 - l2) < distance <= l1 + l2 + _REACH_TOLERANCE_M:
        raise ValueError(
            f"pelvis_height_m: {pelvis_height_m} m needs the hip {distance:.4f} m above the ankle, "
            f"outside the leg's reach ({abs(l1 - l2):.3f} m, {l1 + l2:.3f} m]"
        )
    return math.acos(min((distance**2 - l1**2 - l2**2) / (2 * l1 * l2), 1.0))


ARMS = LEGS
#: Wrist axis above the bottom centre of the hand, the hand resting flat.
WRIST_ABOVE_HAND_M = spec.HAND.size_m[2]


def shoulder_position_m(arm: str, pelvis_position_m, pelvis_rotation, torso_rotation) -> np.ndarray:
    """Where the shoulder joint of ``arm`` is in the world, from the pelvis pose and the torso's rotation."""
    side = {"left": 1.0, "right": -1.0}.get(arm)
    if side is None:
        raise ValueError(f"arm: must be one of {ARMS}, got {arm!r}")
    lumbar = np.asarray(pelvis_position_m) + np.asarray(pelvis_rotation) @ [0.0, 0.0, spec.LUMBAR_HEIGHT_M]
    return lumbar + np.asarray(torso_rotation) @ [0.0, side * spec.SHOULDER_OFFSET_Y_M, spec.SHOULDER_HEIGHT_M]


def arm_forward_kinematics(arm: str, shoulder_position_m, torso_rotation, joint_angles_rad):
    """Hand pose (bottom centre position, rotation matrix) from the five arm angles.

    Examples
    --------
    >>> position, rotation = arm_forward_kinematics("left", [0, 0.16, 0.6], np.eye(3), np.zeros(5))
    >>> position.round(12)  # straight arm hanging: the hand 0.52 m below the shoulder
    array([0.  , 0.16, 0.08])
    """
    pitch, roll, yaw, elbow, wrist = joint_angles_rad
    upper = np.asarray(torso_rotation) @ rotation_y(pitch) @ rotation_x(roll) @ rotation_z(yaw)
    forearm = upper @ rotation_y(elbow)
    hand = forearm @ rotation_y(wrist)
    wrist_position = (np.asarray(shoulder_position_m) + upper @ [0.0, 0.0, -spec.UPPER_ARM_LENGTH_M]
                      + forearm @ [0.0, 0.0, -spec.FOREARM_LENGTH_M])
    return wrist_position + hand @ [0.0, 0.0, -WRIST_ABOVE_HAND_M], hand


def arm_inverse_kinematics(arm: str, shoulder_position_m, torso_rotation, hand_position_m,
                           clamp: bool = False, shoulder_yaw_rad: float = 0.0) -> np.ndarray:
    """The five arm angles [rad] that put the hand of ``arm`` at ``hand_position_m`` (bottom centre), as level
    as the wrist pitch can make it.

    The shoulder yaw is given (0 by default), so the arm is a two-link chain
    turned by the shoulder pitch and roll; the elbow bends backwards (as a
    human's on all fours, elbow <= 0), and the wrist pitch levels the hand
    about its own axis. The hand keeps the roll left about its forward axis
    (the arm has no wrist roll): with yaw 0 that is the shoulder's roll,
    small while the hand is placed under its shoulder.
    ``robot.gait.crawl.flat_hand_arm_angles_rad`` finds the yaw that levels
    the hand fully.

    Parameters
    ----------
    arm : {"left", "right"}
    shoulder_position_m : array_like
        The shoulder joint (3,) in the world (:func:`shoulder_position_m`).
    torso_rotation : array_like
        The torso's rotation matrix (3, 3) in the world.
    hand_position_m : array_like
        Bottom centre of the hand (3,); the hand is taken as flat.
    clamp : bool
        When the wrist is out of the arm's reach, stretch the arm straight
        towards it instead of raising.

    Raises
    ------
    ValueError
        When the wrist is out of reach (and ``clamp`` is False).

    Examples
    --------
    >>> q = arm_inverse_kinematics("left", [0.0, 0.16, 0.5], np.eye(3), [0.1, 0.16, 0.05])
    >>> position, rotation = arm_forward_kinematics("left", [0.0, 0.16, 0.5], np.eye(3), q)
    >>> position.round(9).tolist(), bool(np.allclose(rotation, np.eye(3)))
    ([0.1, 0.16, 0.05], True)
    """
    torso_rotation = np.asarray(torso_rotation)
    wrist = np.asarray(hand_position_m, dtype=float) + [0.0, 0.0, WRIST_ABOVE_HAND_M]
    d = torso_rotation.T @ (wrist - np.asarray(shoulder_position_m))  # torso frame
    distance = float(np.linalg.norm(d))
    l1, l2 = spec.UPPER_ARM_LENGTH_M, spec.FOREARM_LENGTH_M
    if not clamp and not abs(l1 - l2) < distance <= l1 + l2 + _REACH_TOLERANCE_M:
        raise ValueError(
            f"{arm} arm: the wrist target is {distance:.4f} m from the shoulder, outside the arm's reach "
            f"({abs(l1 - l2):.3f} m, {l1 + l2:.3f} m]"
        )
    elbow = -math.acos(min(max((distance**2 - l1**2 - l2**2) / (2 * l1 * l2), -1.0), 1.0))
    a, b = -l2 * math.sin(elbow), -l1 - l2 * math.cos(elbow)  # the wrist in the upper arm's plane (x, z)
    scale = min(distance, l1 + l2) / distance  # a clamped target: aim at it with the straight arm
    # The wrist after the yaw, v = Rz(yaw) (a, 0, b), must go to d = Ry(pitch) Rx(roll) v (scaled when clamped):
    # the roll sets d's y, v_y cos(roll) - v_z sin(roll) = d_y, and the pitch then turns (v_x, w) onto (d_x, d_z).
    v_x, v_y = a * math.cos(shoulder_yaw_rad), a * math.sin(shoulder_yaw_rad)
    radius, phase = math.hypot(v_y, b), math.atan2(b, v_y)
    roll = -phase - math.acos(min(max(d[1] / (scale * radius), -1.0), 1.0))
    roll = math.remainder(roll, 2 * math.pi)
    pitch = math.atan2(d[0], d[2]) - math.atan2(v_x, v_y * math.sin(roll) + b * math.cos(roll))
    forearm = torso_rotation @ rotation_y(pitch) @ rotation_x(roll) @ rotation_z(shoulder_yaw_rad) @ rotation_y(elbow)
    wrist_pitch = math.atan2(forearm[2, 0], forearm[2, 2])  # the wrist pitch that levels the hand best
    return np.array([pitch, roll, shoulder_yaw_rad, elbow, wrist_pitch])
