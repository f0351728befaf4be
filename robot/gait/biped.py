"""Biped walking in DART: the LIPM plan turned into servo targets every physics step.

The pelvis is kept upright over the planned COG; the legs reach the planned
sole poses by analytic inverse kinematics (the joint targets depend only on
where the feet are planned relative to the pelvis, so the plan need not be
re-anchored in the world); the arms and the lumbar hold a fixed pose. One
feedback closes the loop: an ankle strategy, in which the stance ankles turn
the body back against the measured torso pitch and roll.
"""

from __future__ import annotations

import numpy as np

from robot.body import LEG_JOINTS, SIDES, Robot
from robot.gait.lipm import LipmWalkPlanner
from robot.kinematics import leg_inverse_kinematics, pelvis_position_for_cog_m

#: Arm pose while walking: slightly spread so the hands clear the thighs [rad].
ARM_POSE_RAD = {"shoulder_roll": 0.15, "elbow": -0.2}


class BipedWalker:
    """Joint targets for the biped from a :class:`LipmWalkPlanner`.

    Parameters
    ----------
    robot : Robot
    planner : LipmWalkPlanner
    tilt_gain : float
        Ankle strategy: the stance ankles turn by this gain x the torso's
        measured pitch and roll. (A term in the tilt *rate* made the stance
        foot chatter on the ground, its load swinging between 0 and 2.5 times
        the body weight, and the foot slid: it is left out.)
    """

    def __init__(self, robot: Robot, planner: LipmWalkPlanner | None = None, tilt_gain: float = 1.0):
        self.robot = robot
        self.planner = planner or LipmWalkPlanner()
        self.tilt_gain = tilt_gain
        actuated = sorted(robot.dof.values())
        self._column = {name: actuated.index(index) for name, index in robot.dof.items()}
        self._legs = {side: [self._column[f"{side}_{j}"] for j in LEG_JOINTS] for side in SIDES}
        self._pose = np.zeros(len(actuated))
        for side, sign in zip(SIDES, (1, -1)):
            for joint, angle in ARM_POSE_RAD.items():
                self._pose[self._column[f"{side}_{joint}"]] = sign * angle if joint.endswith("roll") else angle
        self._previous: tuple[float, np.ndarray] | None = None

    def initial_positions(self, ground_z_m: float = 0.0) -> np.ndarray:
        """Generalised positions of the robot standing as the plan starts (pelvis free joint included)."""
        reference = self.planner.reference(0.0)
        pelvis = pelvis_position_for_cog_m(reference.cog_position_m) + [0.0, 0.0, ground_z_m]
        q = np.zeros(self.robot.skeleton.getNumDofs())
        targets = self._pose.copy()
        for side, foot in (("left", reference.left_foot), ("right", reference.right_foot)):
            sole = foot.position_m + [0.0, 0.0, ground_z_m]
            targets[self._legs[side]] = leg_inverse_kinematics(side, pelvis, np.eye(3), sole, np.eye(3))
        q[sorted(self.robot.dof.values())] = targets
        q[3:6] = pelvis
        return q

    def targets(self, time_s: float, tilt_rad=(0.0, 0.0)):
        """(joint targets [rad], joint rates [rad/s], reference) at ``time_s``.

        ``tilt_rad`` is the torso's measured (pitch, roll).
        """
        reference = self.planner.reference(time_s)
        pelvis = pelvis_position_for_cog_m(reference.cog_position_m)
        correction = self.tilt_gain * np.asarray(tilt_rad)
        targets = self._pose.copy()
        for side, foot in (("left", reference.left_foot), ("right", reference.right_foot)):
            legs = leg_inverse_kinematics(side, pelvis, np.eye(3), foot.position_m, np.eye(3), clamp=True)
            if reference.stance in (side, "both"):
                legs[4:6] += correction
            targets[self._legs[side]] = legs
        rates = np.zeros_like(targets)
        if self._previous is not None and time_s > self._previous[0]:
            rates = (targets - self._previous[1]) / (time_s - self._previous[0])
        self._previous = (time_s, targets)
        return targets, rates, reference
