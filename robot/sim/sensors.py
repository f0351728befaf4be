"""The simulator's true limb-end wrenches (ZMP), torso posture and rate: ground truth, for the log and checks.

The four limb ends sit on weld joints; the wrench such a joint transmits,
plus the end's own weight, is the ground reaction (quasi-statically), and
the centre of pressure follows from it (docs/dart_facts.md: a read costs
about 2 us, these functions 13-24 us per limb). No controller and no
measurement reads these: they see the sensor hardware
(:mod:`robot.sim.hardware`) through the state estimator
(:mod:`robot.estimation`). The constants (``CONTACT_FORCE_N``,
``BOTTOM_Z_M``) are the robot's, and shared.
"""

from __future__ import annotations

import numpy as np

from robot.sim import body_spec as spec
from robot.sim.body import Robot
from robot.sim.world import GRAVITY_MPS2

#: A limb end carrying less than this normal force [N] is taken as unloaded.
CONTACT_FORCE_N = 5.0
#: The contact face of each kind of limb end, in its own frame [m]: its bottom.
BOTTOM_Z_M = {"sole": -spec.ANKLE_HEIGHT_M, "hand": -spec.HAND.size_m[2]}


def limb_loads(robot: Robot) -> dict[str, tuple[np.ndarray, float]]:
    """Per limb end (``left_sole``, ``right_sole``, ``left_hand``, ``right_hand``):
    (centre of pressure in the world [m], normal force [N]).

    The centre of pressure is taken on the end's bottom face, NaN when the
    end carries less than ``CONTACT_FORCE_N``.
    """
    loads = {}
    for name, body in robot.limb_ends().items():
        wrench = body.getParentJoint().getWrenchToChildBodyNode()  # [torque; force] in the end's frame
        transform = body.getTransform()
        rotation = transform.rotation()
        torque = wrench[:3]
        force = wrench[3:] + rotation[2] * (body.getMass() * GRAVITY_MPS2)  # + R^T (0, 0, m g)
        normal = force[2]  # along the bottom face's normal
        if normal < CONTACT_FORCE_N:
            loads[name] = (np.full(3, np.nan), max(normal, 0.0))
            continue
        z = BOTTOM_Z_M[name.split("_")[1]]
        local = np.array([(z * force[0] - torque[1]) / normal, (torque[0] + z * force[1]) / normal, z])
        loads[name] = (rotation @ local + transform.translation(), normal)
    return loads


def sole_loads(robot: Robot) -> dict[str, tuple[np.ndarray, float]]:
    """Per sole (``left``, ``right``): (centre of pressure [m], normal force [N]); see :func:`limb_loads`."""
    loads = limb_loads(robot)
    return {side: loads[f"{side}_sole"] for side in robot.soles}


def sole_normal_forces_n(robot: Robot) -> dict[str, float]:
    """Per sole: the normal force [N] only, cheaper than :func:`sole_loads` (for a 1 kHz loop)."""
    return {side: max(sole.getParentJoint().getWrenchToChildBodyNode()[5] + sole.getMass() * GRAVITY_MPS2, 0.0)
            for side, sole in robot.soles.items()}


def measured_zmp(robot: Robot) -> np.ndarray:
    """The ZMP [m] (x, y): the force-weighted centre of pressure of the loaded limb ends; NaN in flight.

    A biped's hands carry nothing, so for it this is the ZMP of the feet.
    """
    points, forces = [], []
    for cop, normal in limb_loads(robot).values():
        if normal >= CONTACT_FORCE_N:
            points.append(cop[:2])
            forces.append(normal)
    if not forces:
        return np.full(2, np.nan)
    return np.average(points, axis=0, weights=forces)


def torso_tilt_rad(robot: Robot) -> float:
    """Angle between the torso's up axis and the world's vertical [rad]."""
    up = robot.torso.getTransform().rotation()[:, 2]
    return float(np.arccos(np.clip(up[2], -1.0, 1.0)))


def torso_pitch_roll_rad(robot: Robot) -> tuple[float, float]:
    """Torso pitch (forward positive) and roll (left side up positive) [rad]."""
    up = robot.torso.getTransform().rotation()[:, 2]
    return float(np.arctan2(up[0], up[2])), float(np.arctan2(-up[1], up[2]))


def torso_side_roll_rad(robot: Robot) -> float:
    """Roll of the torso about the horizontal forward axis [rad], left side up positive, from the IMU's orientation.

    The rise of the torso's left axis, which is how far the body has rolled
    over on its limbs: unlike the roll of its up axis
    (:func:`torso_pitch_roll_rad`), which a yaw of a trunk pitched
    forward by p shows as a roll tan(p) times as large (1.7x at 1.05 rad,
    3x at 1.25 rad), it does not change when the body turns about the
    vertical. The crawl turns slowly as its limbs slip, and levelling that
    phantom roll rolled the body over.
    """
    return float(np.arcsin(np.clip(robot.torso.getTransform().rotation()[2, 1], -1.0, 1.0)))


def torso_heading_rad(robot: Robot) -> float:
    """The direction the torso faces about the vertical [rad], from the world's x: the IMU's yaw.

    Read off the torso's left axis, which a pitch of the trunk leaves
    horizontal, so it holds for a trunk pitched far forward.
    """
    left = robot.torso.getTransform().rotation()[:, 1]
    return float(np.arctan2(-left[0], left[1]))


def torso_rate_rad_s(robot: Robot) -> float:
    """Norm of the torso's roll and pitch rate (the horizontal part of its angular velocity) [rad/s]."""
    omega = robot.torso.getAngularVelocity()  # world frame
    return float(np.hypot(omega[0], omega[1]))


def limb_vertical_forces_n(robot: Robot) -> dict[str, float]:
    """Per limb end (``left_sole``, ..., ``right_hand``): the vertical ground reaction [N].

    The share of the weight each limb carries, whatever the angle at which
    it meets the ground (for the log, and the crawl's force distribution).
    """
    loads = {}
    for name, body in robot.limb_ends().items():
        force = body.getTransform().rotation() @ body.getParentJoint().getWrenchToChildBodyNode()[3:]
        loads[name] = max(float(force[2]) + body.getMass() * GRAVITY_MPS2, 0.0)
    return loads
