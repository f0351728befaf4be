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
by its height over the 0.12 m foot spacing (4 mm gives 0.03 rad) until it
topples over the loaded sole's edge.

Why the sole compliance and the step adjustment: on 8-12 mm boxes a sole
lands across a box edge or on a box corner and tilts, and the stiff body
tilts with it until it topples over a sole edge, where no ankle torque is
left. Three more feedbacks, from the sole force sensors and the IMU only:
a landing sole turns its ankle to follow its measured pressure moment
(Kajita's damping control) while the other sole still holds the body; a
swing sole that touches down early stops descending; and the swing foot
lands off its planned spot by the measured capture-point error, under the
body that leans. docs/simulation.md has what each feedback does to the fall
rate, and why the gains are what they are.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from robot.estimation.attitude import GRAVITY_MPS2
from robot.gait.kinematics import leg_inverse_kinematics, pelvis_position_for_cog_m
from robot.gait.lipm import FootPose, LipmWalkPlanner
from robot.sim.body import LEG_JOINTS, SIDES, Robot
from robot.sim.body_spec import SOLE
from robot.sim.sensors import CONTACT_FORCE_N

_STEP_PERIOD_S = LipmWalkPlanner().step_period_s  # of the default timing
_LEVEL = np.eye(3)  # pelvis and soles are kept level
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
        measured pitch and roll (no term in the tilt rate: docs/simulation.md).
    force_gain_m_per_n_s : float
        Foot force control: rate of the leg-length difference per newton of
        error in the left-minus-right sole load (0 turns it off). The contact
        is rigid, so the loop needs this gain times the body mass to stay
        well below the force filter time. A swing sole that senses the ground
        also stops following the plan's descent, so that it does not push the
        body over on a box.
    force_return_s : float
        Time constant with which the leg-length difference relaxes to zero,
        so that it forgets a box once the sole has left it.
    force_filter_s : float
        Low-pass time constant of the measured sole loads and pressure
        moments, which chatter between 0 and 2 body weights from one 1 ms
        step to the next.
    ankle_damping_nm_s_per_rad : float
        Sole compliance (Kajita's damping control; 0 turns it off): the swing
        sole, and the sole that has just landed until the next single
        support, turn their ankles at the rate of the sole's measured
        pressure moment about its centre over this damping, so a sole that
        lands across a box edge settles onto it while the other sole holds
        the body. The stance sole of single support does not follow its
        moment: there the ankle torque is what balances the body.
    ankle_return_s : float
        Time constant with which every ankle offset relaxes to zero, the
        stance sole's too: there an offset leans the whole body, and a held
        one grows from step to step.
    step_gain : float
        Step adjustment (0 turns it off): the swing foot lands beside its
        planned spot by this gain x the lateral capture-point error read from
        the torso's roll and roll rate (the body pivoting as one piece over
        its stance sole), so that it lands under a body that leans.
    step_shift_max_m : float
        Largest outward shift of a landing; inward it is held to three
        quarters of the gap between the soles, so that they never touch.
    step_shift_s : float
        Time constant with which the swing foot moves to its shifted landing.
    rate_filter_s : float
        Low-pass time constant of the tilt rate, which the gyro measures
        (its bias estimate taken off): its white noise (0.008 rad/s per
        1 ms sample at the BMI088's density) and the rigid contacts' 1 ms
        jolts are averaged over this.
    """

    def __init__(self, robot: Robot, planner: LipmWalkPlanner | None = None, tilt_gain: float = 1.0,
                 force_gain_m_per_n_s: float = 1e-4, force_return_s: float = 0.5, force_filter_s: float = 0.02,
                 ankle_damping_nm_s_per_rad: float = 5.0, ankle_return_s: float = 0.5, step_gain: float = 1.0,
                 step_shift_max_m: float = 0.05, step_shift_s: float = 0.1, rate_filter_s: float = 0.05):
        self.robot = robot
        self.planner = planner or LipmWalkPlanner()
        self.tilt_gain = tilt_gain
        self.force_gain_m_per_n_s = force_gain_m_per_n_s
        self.force_return_s = force_return_s
        self.force_filter_s = force_filter_s
        self.ankle_damping_nm_s_per_rad = ankle_damping_nm_s_per_rad
        self.ankle_return_s = ankle_return_s
        self.step_gain = step_gain
        self.step_shift_max_m = step_shift_max_m
        self.step_shift_s = step_shift_s
        self.rate_filter_s = rate_filter_s
        self._weight_n = robot.skeleton.getMass() * GRAVITY_MPS2
        self._load_difference_n = 0.0  # left minus right sole normal force, low-passed
        self._leg_difference_m = 0.0  # the left sole is raised by half of this, the right lowered
        self._sole_moment_nm = {side: np.zeros(2) for side in SIDES}  # low-passed, (x, y) in the sole frame
        self._ankle_offset_rad = {side: np.zeros(2) for side in SIDES}  # (pitch, roll)
        self._swing_side: str | None = None  # the foot in the air in the last single support
        self._step_shift_m = {side: np.zeros(3) for side in SIDES}
        self._tilt_rate_rad_s = np.zeros(2)  # low-passed
        actuated = sorted(robot.dof.values())
        self._column = {name: actuated.index(index) for name, index in robot.dof.items()}
        self._legs = {side: [self._column[f"{side}_{j}"] for j in LEG_JOINTS] for side in SIDES}
        self._pose = np.zeros(len(actuated))
        for side, sign in zip(SIDES, (1, -1)):
            for joint, angle in ARM_POSE_RAD.items():
                self._pose[self._column[f"{side}_{joint}"]] = sign * angle if joint.endswith("roll") else angle
        self._previous: tuple[float, np.ndarray] | None = None

    @classmethod
    def from_robot(cls, robot: Robot, sensed, **kwargs) -> "BipedWalker":
        """A walker that takes over a robot standing on its soles (after a transition).

        The joint targets depend only on where the feet are planned relative
        to the pelvis, so the plan needs no anchor in the world, and nothing
        of what the robot senses (``sensed``, taken for the interface the
        crawl's ``from_robot`` shares).

        Parameters
        ----------
        robot, sensed : Robot, StateEstimator
            The body model (not the simulated robot) and what the robot senses, as for :class:`BipedWalker` and
            :meth:`targets`.
        **kwargs
            The other parameters of :class:`BipedWalker`.

        Returns
        -------
        BipedWalker
        """
        del sensed
        return cls(robot, **kwargs)

    @property
    def speed_mps(self) -> float:
        """The speed [m/s] the next step takes."""
        return self.planner.speed_mps

    @property
    def max_speed_mps(self) -> float:
        return self.planner.max_speed_mps

    def set_speed(self, speed_mps: float) -> None:
        """The speed [m/s] of the next step (0: it is the last one, then the robot stands)."""
        self.planner.set_speed(speed_mps)

    @staticmethod
    def step_length_m(speed_mps: float) -> float:
        """How far [m] the biped advances per step, between two double supports, at ``speed_mps``."""
        return speed_mps * _STEP_PERIOD_S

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

    def targets(self, time_s: float, sensed):
        """(joint targets [rad], joint rates [rad/s], reference) at ``time_s``.

        Parameters
        ----------
        time_s : float
            The walker's clock [s].
        sensed : robot.estimation.state.StateEstimator
            What the robot senses: the torso's (pitch, roll) and their rates
            from the IMU, the soles' normal forces and pressure moments.

        Returns
        -------
        tuple
            (joint targets [rad], joint rates [rad/s], the plan's ``WalkReference`` with the landings as commanded).
        """
        reference = self.planner.reference(time_s)
        dt_s = time_s - self._previous[0] if self._previous is not None else 0.0
        pelvis = pelvis_position_for_cog_m(reference.cog_position_m)
        tilt_rad = np.asarray(sensed.tilt_rad, dtype=float)
        correction = self.tilt_gain * tilt_rad
        targets = self._pose.copy()
        self._swing_side = {"left": "right", "right": "left"}.get(reference.stance, self._swing_side)
        raise_m = self._foot_force_control(reference, dt_s, sensed.sole_normal_forces_n())
        self._sole_compliance(reference, dt_s, sensed.sole_pressure_moments_nm())
        self._step_adjustment(reference, dt_s, tilt_rad, np.asarray(sensed.tilt_rate_rad_s, dtype=float))
        for side, foot in (("left", reference.left_foot), ("right", reference.right_foot)):
            sole = foot.position_m + [0.0, 0.0, raise_m[side]] + self._step_shift_m[side]
            legs = leg_inverse_kinematics(side, pelvis, _LEVEL, sole, _LEVEL, clamp=True)
            if reference.stance in (side, "both"):
                legs[4:6] += correction
            legs[4:6] += self._ankle_offset_rad[side]
            targets[self._legs[side]] = legs
        rates = np.zeros_like(targets)
        if dt_s > 0:
            rates = (targets - self._previous[1]) / dt_s
        self._previous = (time_s, targets)
        commanded = {side: FootPose(foot.position_m + self._step_shift_m[side], foot.velocity_mps, foot.yaw_rad)
                     for side, foot in (("left", reference.left_foot), ("right", reference.right_foot))}
        return targets, rates, dataclasses.replace(reference, left_foot=commanded["left"],
                                                   right_foot=commanded["right"])

    def _foot_force_control(self, reference, dt_s: float, loads: dict[str, float]) -> dict[str, float]:
        """Sole height offsets [m] per side that steer the measured load split towards the plan's.

        A sole that lands early on a box is overloaded against the plan and
        is drawn up, and while the plan still has it in the air it stops
        descending; one that meets the ground late, in a dip, carries less
        than its share in double support and is pushed down.
        """
        if self.force_gain_m_per_n_s > 0 and dt_s > 0:
            measured_n = loads["left"] - loads["right"]
            self._load_difference_n += min(dt_s / self.force_filter_s, 1.0) * (measured_n - self._load_difference_n)
            planned_n = (2 * _left_load_share(reference) - 1) * self._weight_n
            self._leg_difference_m += dt_s * (self.force_gain_m_per_n_s * (self._load_difference_n - planned_n)
                                              - self._leg_difference_m / self.force_return_s)
            swing = self._swing_side
            if reference.stance not in (swing, "both") and loads[swing] > CONTACT_FORCE_N:
                descent_mps = max(-getattr(reference, f"{swing}_foot").velocity_mps[2], 0.0)
                self._leg_difference_m += dt_s * descent_mps * (1.0 if swing == "left" else -1.0)
        half_m = self._leg_difference_m / 2
        return {"left": half_m, "right": -half_m}

    def _sole_compliance(self, reference, dt_s: float, moments_nm: dict[str, np.ndarray]) -> None:
        """Turn the swing or just-landed ankle so that its sole's centre of pressure moves to the sole centre.

        A moment towards the toe (+x) turns the toe up (ankle pitch down); one
        towards the left edge (+y) turns the ankle roll up.
        """
        if self.ankle_damping_nm_s_per_rad <= 0 or dt_s <= 0:
            return
        blend = min(dt_s / self.force_filter_s, 1.0)
        for side, moment_nm in moments_nm.items():
            self._sole_moment_nm[side] += blend * (moment_nm - self._sole_moment_nm[side])
            follow = np.zeros(2)
            if side == self._swing_side:
                mx, my = self._sole_moment_nm[side]
                follow = np.array([-mx, my]) / self.ankle_damping_nm_s_per_rad
            offset = self._ankle_offset_rad[side]
            offset += dt_s * (follow - offset / self.ankle_return_s)

    def _step_adjustment(self, reference, dt_s: float, tilt_rad: np.ndarray, rate_rad_s: np.ndarray) -> None:
        """Move the swing foot's landing sideways by the capture-point error of the leaning body.

        Rolling over its stance sole as one piece, the body puts its COG
        h x roll to the right of the plan, and its capture point
        h x (roll + roll rate / omega), omega the LIPM's 1 / Tc. Sideways
        only: the falls on boxes are sideways, and the walker pitches forward
        by up to 0.03 rad on flat ground, which would lengthen every step.
        """
        if dt_s <= 0:
            return
        self._tilt_rate_rad_s += min(dt_s / self.rate_filter_s, 1.0) * (rate_rad_s - self._tilt_rate_rad_s)
        swing = self._swing_side
        if self.step_gain == 0 or reference.stance in (swing, "both"):
            return
        capture_m = self.planner.cog_height_m * (tilt_rad + self._tilt_rate_rad_s / self.planner.omega_1_s)
        inward_m = 0.75 * (self.planner.foot_spacing_m - SOLE.size_m[1])
        lateral = (-inward_m, self.step_shift_max_m) if swing == "left" else (-self.step_shift_max_m, inward_m)
        target = np.array([0.0, np.clip(-self.step_gain * capture_m[1], *lateral), 0.0])
        shift = self._step_shift_m[swing]
        shift += min(dt_s / self.step_shift_s, 1.0) * (target - shift)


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
