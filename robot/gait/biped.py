"""Biped walking in DART: the LIPM plan turned into servo targets every physics step.

The pelvis is kept upright over the planned COG; the legs reach the planned
sole poses by analytic inverse kinematics (the joint targets depend only on
where the feet are planned relative to the pelvis, so the plan need not be
re-anchored in the world); the arms and the lumbar hold a fixed pose. Two
feedbacks close the loop: an ankle strategy, in which the stance ankles turn
the body back against the measured torso pitch and roll, and a foot force
control, which lengthens one leg and shortens the other until the soles share
the weight as the plan does.

Why the foot force control: with stiff servos and two soles down the legs
are statically indeterminate, and the plan assumes flat ground at z = 0. A
box of a few millimetres under one sole then makes the whole rigid body tilt
by its height over the 0.12 m foot spacing (4 mm gives 0.03 rad), one sole
carries all the weight on its edge and the body topples over that edge,
the ankle strategy only turning the sole further. Over 1.5 m of 2-5 mm boxes,
10 seeds: every episode fell at every speed without it, and 1, 4 and 3 in 10
at 0.04, 0.08 and 0.12 m/s with it (docs/simulation.md).
"""

from __future__ import annotations

import numpy as np

from robot.body import LEG_JOINTS, SIDES, Robot
from robot.gait.lipm import LipmWalkPlanner
from robot.kinematics import leg_inverse_kinematics, pelvis_position_for_cog_m
from robot.sensors import sole_normal_forces_n
from robot.simulation import GRAVITY_MPS2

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
    force_gain_m_per_n_s : float
        Foot force control: rate of the leg-length difference per newton of
        error in the left-minus-right sole load (0 turns it off). The contact
        is rigid, so the loop needs this gain times the body mass to stay
        well below the force filter time: 3e-4 on unfiltered loads made the
        robot bounce, its soles taking up to 2.7 body weights.
    force_return_s : float
        Time constant with which the leg-length difference relaxes to zero,
        so that it forgets a box once the sole has left it.
    force_filter_s : float
        Low-pass time constant of the measured sole loads, which chatter
        between 0 and 2 body weights from one 1 ms step to the next.
    """

    def __init__(self, robot: Robot, planner: LipmWalkPlanner | None = None, tilt_gain: float = 1.0,
                 force_gain_m_per_n_s: float = 1e-4, force_return_s: float = 0.5, force_filter_s: float = 0.02):
        self.robot = robot
        self.planner = planner or LipmWalkPlanner()
        self.tilt_gain = tilt_gain
        self.force_gain_m_per_n_s = force_gain_m_per_n_s
        self.force_return_s = force_return_s
        self.force_filter_s = force_filter_s
        self._weight_n = robot.skeleton.getMass() * GRAVITY_MPS2
        self._load_difference_n = 0.0  # left minus right sole normal force, low-passed
        self._leg_difference_m = 0.0  # the left sole is raised by half of this, the right lowered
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
        raise_m = self._foot_force_control(reference, time_s)
        for side, foot in (("left", reference.left_foot), ("right", reference.right_foot)):
            sole = foot.position_m + [0.0, 0.0, raise_m[side]]
            legs = leg_inverse_kinematics(side, pelvis, np.eye(3), sole, np.eye(3), clamp=True)
            if reference.stance in (side, "both"):
                legs[4:6] += correction
            targets[self._legs[side]] = legs
        rates = np.zeros_like(targets)
        if self._previous is not None and time_s > self._previous[0]:
            rates = (targets - self._previous[1]) / (time_s - self._previous[0])
        self._previous = (time_s, targets)
        return targets, rates, reference

    def _foot_force_control(self, reference, time_s: float) -> dict[str, float]:
        """Sole height offsets [m] per side that steer the measured load split towards the plan's.

        A sole that lands early on a box is overloaded against the plan and
        is drawn up; one that meets the ground late, in a dip, carries less
        than its share in double support and is pushed down.
        """
        dt_s = time_s - self._previous[0] if self._previous is not None else 0.0
        if self.force_gain_m_per_n_s > 0 and dt_s > 0:
            loads = sole_normal_forces_n(self.robot)
            measured_n = loads["left"] - loads["right"]
            self._load_difference_n += min(dt_s / self.force_filter_s, 1.0) * (measured_n - self._load_difference_n)
            planned_n = (2 * _left_load_share(reference) - 1) * self._weight_n
            self._leg_difference_m += dt_s * (self.force_gain_m_per_n_s * (self._load_difference_n - planned_n)
                                              - self._leg_difference_m / self.force_return_s)
        half_m = self._leg_difference_m / 2
        return {"left": half_m, "right": -half_m}


def _left_load_share(reference) -> float:
    """Fraction of the weight the plan puts on the left sole.

    All or nothing in single support; with both feet down, where the
    reference ZMP lies on the segment from the right sole to the left one.
    """
    if reference.stance != "both":
        return 1.0 if reference.stance == "left" else 0.0
    left, right = reference.left_foot.position_m[:2], reference.right_foot.position_m[:2]
    span = left - right
    return float(np.clip((reference.zmp_m[:2] - right) @ span / (span @ span), 0.0, 1.0))
