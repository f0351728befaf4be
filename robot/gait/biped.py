"""Biped walking in DART: the LIPM plan turned into servo targets, balanced on the capture point.

The pelvis is kept upright where the body model, posed in the joint
targets, puts the planned COG (with the knees bent the COG is 13 mm ahead
of the pelvis: a pelvis under the COG would leave the ZMP that far off the
plan); the legs reach the planned sole poses by analytic inverse
kinematics (the joint targets depend only on where the feet are planned
relative to the pelvis, so the plan needs no anchor in the world); the arms
and the lumbar hold a fixed pose. A landing moved by the balance below can
move the plan's frame with it (``reanchor_s``, off by default), so that the
next footsteps and the COG are laid from where that sole stands.

Balance is capture-point feedback (:mod:`robot.gait.balance`): the
estimated capture point (:class:`robot.estimation.com.LipmComEstimator`,
from the encoders' COG and the force sensors' ZMP) is compared with the
plan's, each from its support. Its error asks the soles for a ZMP offset
(ankle damping control: each loaded ankle turns until its sole's measured
centre of pressure is where the offset wants it), and what the sole cannot
give moves the swing foot's landing, forward and sideways; sideways the
hips also pull the COG against the error (``lateral_cog_gain``). An ankle
strategy turns the stance ankles back against the measured torso pitch and
roll, and a foot force control lengthens one leg and shortens the other
until the soles share the weight as the ZMP asks.

Why the foot force control: with stiff servos and two soles down the legs
are statically indeterminate, and the plan assumes flat ground at z = 0. A
box of a few millimetres under one sole then makes the whole rigid body tilt
by its height over the 0.12 m foot spacing (4 mm gives 0.03 rad) until it
topples over the loaded sole's edge.

Why the sole compliance: on boxes and cushions a sole lands across an
edge or on a corner and tilts, and the stiff body tilts with it until it
topples over a sole edge. A landing sole turns its ankle to bring its centre
of pressure to the sole centre (Kajita's damping control) while the other
sole still holds the body, and a swing sole that touches down early stops
descending. docs/simulation.md has what each feedback does to the fall
rate, and why the gains are what they are.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from robot.checks import require_finite
from robot.estimation.attitude import GRAVITY_MPS2
from robot.estimation.com import LipmComEstimator
from robot.estimation.zmp import load_and_moment
from robot.gait.balance import capture_point_error_m, desired_zmp_offset_m, landing_shift_m
from robot.gait.crawl.stance import BodyModel
from robot.gait.kinematics import leg_inverse_kinematics
from robot.gait.lipm import SOLE_HALF_M, FootPose, LipmWalkPlanner
from robot.sim.body import LEG_JOINTS, SIDES, Robot
from robot.sim.body_spec import SOLE
from robot.sim.sensors import CONTACT_FORCE_N

_DEFAULT_PLAN = LipmWalkPlanner()  # the default timing, whose step length the locomotion layer predicts with
_LEVEL = np.eye(3)  # pelvis and soles are kept level
#: Arm pose while walking: slightly spread so the hands clear the thighs [rad].
ARM_POSE_RAD = {"shoulder_roll": 0.15, "elbow": -0.2}


class BipedWalker:
    """Joint targets for the biped from a :class:`LipmWalkPlanner`, balanced on the capture point.

    Parameters
    ----------
    robot : Robot
    planner : LipmWalkPlanner
    tilt_gain : float
        Ankle strategy: the stance ankles turn by this gain x the torso's
        measured pitch and roll.
    force_gain_m_per_n_s : float
        Foot force control: rate of the leg-length difference per newton of
        error in the left-minus-right sole load (0 turns it off). A swing sole
        that senses the ground also stops following the plan's descent, so
        that it does not push the body over on a box.
    force_return_s : float
        Time constant with which the leg-length difference relaxes to zero,
        so that it forgets a box once the sole has left it.
    force_filter_s : float
        Low-pass time constant of the measured sole loads and pressure moments.
    ankle_damping_nm_s_per_rad : float
        Ankle damping control (0 turns it off): every ankle turns at the rate
        of the error of its sole's pressure moment over this damping, towards
        the centre of pressure it is asked for: the sole centre for the swing
        sole and the sole that has just landed (so that it settles onto an
        uneven ground), the plan's ZMP plus the capture-point offset for the
        stance sole of single support (at ``stance_damping_nm_s_per_rad``).
    stance_damping_nm_s_per_rad : float
        The damping of the stance ankle of single support. The sole stands on
        stiff pads: four of 1.21 MN/m at its corners resist a turn of the sole
        with 12,100 N m/rad about x and 31,000 about y, so a turn commanded in
        one 2 ms period changes the moment by that stiffness x the period over
        this damping: 0.24 and 0.62 at 100 N m s/rad. At 20 it is 1.2 and
        3.1, and the stance load chattered at the controller's period (59 %
        of the single-support samples within 0.5-1.5 body weights, against
        99 % at 100).
    ankle_return_s : float
        Time constant with which every ankle offset relaxes to zero.
    capture_decay_1_s : float
        The rate at which the capture-point feedback makes its error decay;
        0 turns the feedback off: the stance ankle is held stiff, and the
        landings are not moved.
    zmp_margin : float
        The ZMP is asked for within this fraction of the sole's half length
        and half width from its centre.
    step_gain : float
        Step adjustment (0 turns it off): the landing moves by this gain x the
        capture-point error predicted at touch-down.
    step_shift_max_m : float
        Largest shift of a landing, forward, back or outward; inward it is held
        to three quarters of the gap between the soles, so that they never touch.
    step_shift_s : float
        Time constant with which the swing foot moves to its shifted landing.
    step_freeze_s : float
        The landing is no longer moved in the last this-many seconds of the swing.
    reanchor_s : float
        Time constant with which the plan's frame takes over the shift of the
        sole that landed last (see :meth:`_reanchor`); the soles stay where
        they are, and the pelvis moves with the frame. 0 (the default) turns
        it off. At 0.1 s the biped fell less on the paper's cushions (6, 2 and
        5 of 20 at 0.04, 0.08 and 0.12 m/s, against 10, 14 and 13), but it
        no longer stood the 75 N sideways push of ``tests/test_biped.py``
        (it stood 60 N; off, 90 N): docs/simulation.md.
    lateral_cog_gain : float
        The pelvis target, and with it the COG, moves sideways against the
        capture point's sideways error by this gain x the error (0 turns it
        off, as does ``capture_decay_1_s`` <= 0). It catches what the sole
        and one landing's shift cannot: the ZMP offset stops short of the
        sole's edge, and inward the landing may move only 15 mm, while the hips
        pull the COG back at once. The joint rates stay those of the targets
        without it, so that no reading is differenced. Only sideways: the
        same pull forward and back made the single-support sole load spike
        (64 % of the samples within 0.5-1.5 body weights, against 99 %
        without): docs/simulation.md.
    """

    def __init__(self, robot: Robot, planner: LipmWalkPlanner | None = None, tilt_gain: float = 1.0,
                 force_gain_m_per_n_s: float = 1e-4, force_return_s: float = 0.5, force_filter_s: float = 0.02,
                 ankle_damping_nm_s_per_rad: float = 5.0, stance_damping_nm_s_per_rad: float = 100.0,
                 ankle_return_s: float = 0.5,
                 capture_decay_1_s: float = 4.0, zmp_margin: float = 0.7, step_gain: float = 1.0,
                 step_shift_max_m: float = 0.05, step_shift_s: float = 0.1, step_freeze_s: float = 0.15,
                 reanchor_s: float = 0.0, lateral_cog_gain: float = 0.5):
        require_finite(("tilt_gain", tilt_gain), ("force_gain_m_per_n_s", force_gain_m_per_n_s),
                       ("ankle_damping_nm_s_per_rad", ankle_damping_nm_s_per_rad),
                       ("capture_decay_1_s", capture_decay_1_s), ("step_gain", step_gain),
                       ("step_shift_max_m", step_shift_max_m), ("step_freeze_s", step_freeze_s),
                       ("reanchor_s", reanchor_s), ("lateral_cog_gain", lateral_cog_gain), positive=False)
        require_finite(("force_return_s", force_return_s), ("force_filter_s", force_filter_s),
                       ("stance_damping_nm_s_per_rad", stance_damping_nm_s_per_rad),
                       ("ankle_return_s", ankle_return_s), ("zmp_margin", zmp_margin), ("step_shift_s", step_shift_s))
        if zmp_margin > 1:
            raise ValueError(f"zmp_margin: a fraction of the sole, at most 1, got {zmp_margin!r}")
        self.robot = robot
        self.planner = planner or LipmWalkPlanner()
        self.tilt_gain = tilt_gain
        self.force_gain_m_per_n_s = force_gain_m_per_n_s
        self.force_return_s = force_return_s
        self.force_filter_s = force_filter_s
        self.ankle_damping_nm_s_per_rad = ankle_damping_nm_s_per_rad
        self.stance_damping_nm_s_per_rad = stance_damping_nm_s_per_rad
        self.ankle_return_s = ankle_return_s
        self.capture_decay_1_s = capture_decay_1_s
        self.zmp_margin = zmp_margin
        self.step_gain = step_gain
        self.step_shift_max_m = step_shift_max_m
        self.step_shift_s = step_shift_s
        self.step_freeze_s = step_freeze_s
        self.reanchor_s = reanchor_s
        self.lateral_cog_gain = lateral_cog_gain
        self._weight_n = robot.skeleton.getMass() * GRAVITY_MPS2
        self._body = BodyModel()  # posed in the joint targets: where the COG is from the pelvis
        self._cog_offset_m: np.ndarray | None = None
        self._com = LipmComEstimator(self.planner.omega_1_s)
        self._load_difference_n = 0.0  # left minus right sole normal force, low-passed
        self._leg_difference_m = 0.0  # the left sole is raised by half of this, the right lowered
        self._sole_moment_nm = {side: np.zeros(2) for side in SIDES}  # low-passed, (x, y) in the sole frame
        self._ankle_offset_rad = {side: np.zeros(2) for side in SIDES}  # (pitch, roll)
        self._swing_side: str | None = None  # the foot in the air in the last single support
        self._swing_started_s = 0.0
        self._step_shift_m = {side: np.zeros(3) for side in SIDES}  # of each sole from the anchored plan
        self._anchor_m = np.zeros(3)  # where the plan's frame is moved to: the landings' shifts, taken over
        self.capture_error_m = np.zeros(2)  #: the capture point's error of the last period (x, y) [m]
        self.zmp_offset_m = np.zeros(2)  #: the ZMP offset the soles were last asked for (x, y) [m]
        actuated = sorted(robot.dof.values())
        self._column = {name: actuated.index(index) for name, index in robot.dof.items()}
        self._legs = {side: [self._column[f"{side}_{j}"] for j in LEG_JOINTS] for side in SIDES}
        self._pose = np.zeros(len(actuated))
        for side, sign in zip(SIDES, (1, -1)):
            for joint, angle in ARM_POSE_RAD.items():
                self._pose[self._column[f"{side}_{joint}"]] = sign * angle if joint.endswith("roll") else angle
        self._previous: tuple[float, np.ndarray] | None = None

    @classmethod
    def from_robot(cls, robot: Robot, sensed, **kwargs) -> BipedWalker:
        """A walker that takes over a robot standing on its soles (after a transition).

        The joint targets depend only on where the feet are planned relative
        to the pelvis, and the capture point is compared from the support,
        so the plan needs no anchor in the world, and nothing of what the
        robot senses (``sensed``, taken for the interface the crawl's
        ``from_robot`` shares).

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
        return _DEFAULT_PLAN.step_length_at_m(speed_mps)

    def initial_positions(self, ground_z_m: float = 0.0) -> np.ndarray:
        """Generalised positions of the robot standing as the plan starts (pelvis free joint included)."""
        reference = self.planner.reference(0.0)
        pelvis = reference.cog_position_m - self.cog_offset_m(reference)
        targets = self._leg_targets(reference, pelvis + [0.0, 0.0, ground_z_m],
                                    dict.fromkeys(SIDES, np.array([0.0, 0.0, ground_z_m])))
        q = np.zeros(self.robot.skeleton.getNumDofs())
        q[sorted(self.robot.dof.values())] = targets
        q[3:6] = pelvis + [0.0, 0.0, ground_z_m]
        return q

    def cog_offset_m(self, reference) -> np.ndarray:
        """The COG's offset [m] from the pelvis of the body posed as ``reference`` (a ``WalkReference``) plans
        it, without feedback: the pelvis goes this far from the planned COG."""
        offset_m = np.zeros(3)
        for _ in range(3):  # it depends a little on where the pelvis is over the feet
            pelvis = reference.cog_position_m - offset_m
            offset_m = self._body.cog_offset_m(self._leg_targets(reference, pelvis), pelvis, 0.0, 0.0)
        return offset_m

    def _leg_targets(self, reference, pelvis_m, offsets_m=None) -> np.ndarray:
        """The joint targets that put the soles where ``reference`` plans them, moved by ``offsets_m`` per side
        (none by default), under a level pelvis at ``pelvis_m``."""
        targets = self._pose.copy()
        for side, foot in (("left", reference.left_foot), ("right", reference.right_foot)):
            sole = foot.position_m + (offsets_m[side] if offsets_m else 0.0)
            targets[self._legs[side]] = leg_inverse_kinematics(side, pelvis_m, _LEVEL, sole, _LEVEL, clamp=True)
        return targets

    def targets(self, time_s: float, sensed):
        """(joint targets [rad], joint rates [rad/s], reference) at ``time_s``.

        Parameters
        ----------
        time_s : float
            The walker's clock [s].
        sensed : robot.estimation.state.StateEstimator
            What the robot senses: the torso's (pitch, roll) and heading from
            the IMU, the COG and the soles from the encoders and the body
            model, the soles' loads and pressure moments.

        Returns
        -------
        tuple
            (joint targets [rad], joint rates [rad/s], the plan's ``WalkReference`` with the landings as commanded).
        """
        plan = self.planner.reference(time_s)
        dt_s = time_s - self._previous[0] if self._previous is not None else 0.0
        if plan.stance != "both" and self._swing_side != _other(plan.stance):
            self._swing_side, self._swing_started_s = _other(plan.stance), time_s
        self._reanchor(plan, dt_s)
        reference = plan.moved(self._anchor_m) if self._anchor_m.any() else plan
        if self._cog_offset_m is None:
            self._cog_offset_m = self.cog_offset_m(reference)
        pelvis = reference.cog_position_m - self._cog_offset_m
        loads = sensed.limb_loads()
        self._capture_point_feedback(reference, dt_s, sensed, loads)
        raise_m = self._foot_force_control(reference, dt_s, sensed.sole_normal_forces_n())
        self._ankle_damping(reference, dt_s, {side: loads[f"{side}_sole"][1] for side in SIDES},
                            sensed.sole_pressure_moments_nm())
        self._step_adjustment(reference, dt_s, time_s)
        offsets_m = {side: self._step_shift_m[side] + [0.0, 0.0, raise_m[side]] for side in SIDES}
        planned = self._leg_targets(reference, pelvis)
        followed = self._leg_targets(reference, pelvis, offsets_m)  # the plan and the feedbacks' filtered states
        targets = self._leg_targets(reference, pelvis + self._lateral_pull_m(), offsets_m)
        for side in SIDES:
            followed[self._legs[side][4:6]] += self._ankle_offset_rad[side]
            targets[self._legs[side][4:6]] += self._ankle_offset_rad[side]
        rates = np.zeros_like(targets)  # of ``followed``: no reading differenced
        if dt_s > 0:
            rates = (followed - self._previous[1]) / dt_s
        self._previous = (time_s, followed)
        correction = self.tilt_gain * np.asarray(sensed.tilt_rad, dtype=float)
        for side in SIDES:
            if reference.stance in (side, "both"):
                targets[self._legs[side][4:6]] += correction
        self._cog_offset_m = self._body.cog_offset_m(planned, pelvis, 0.0, 0.0)  # for the next period
        commanded = {side: FootPose(foot.position_m + self._step_shift_m[side], foot.velocity_mps, foot.yaw_rad)
                     for side, foot in (("left", reference.left_foot), ("right", reference.right_foot))}
        return targets, rates, dataclasses.replace(reference, left_foot=commanded["left"],
                                                   right_foot=commanded["right"])

    def _lateral_pull_m(self) -> np.ndarray:
        """The pelvis target's sideways move [m] (x, y, z) against the capture point's sideways error."""
        if self.capture_decay_1_s <= 0:
            return np.zeros(3)
        return np.array([0.0, -self.lateral_cog_gain * self.capture_error_m[1], 0.0])

    def _capture_point_feedback(self, reference, dt_s: float, sensed, loads) -> None:
        """The capture point's error from its support, and the ZMP offset that the soles are asked for."""
        force_n, moment_nm = load_and_moment({name: loads[f"{name}_sole"] for name in SIDES})
        zmp = moment_nm / force_n if force_n > 0 else np.full(2, np.nan)
        xi_m = self._com.update(sensed.cog_m, zmp, dt_s)
        bottoms = sensed.limb_bottoms_m()
        standing = SIDES if reference.stance == "both" else (reference.stance,)
        planned = reference.soles_m
        support_est = np.mean([bottoms[f"{side}_sole"][:2] for side in standing], axis=0)
        support_ref = np.mean([planned[side][:2] for side in standing], axis=0)
        xi_ref = reference.cog_position_m[:2] + reference.cog_velocity_mps[:2] / self.planner.omega_1_s
        self.capture_error_m = capture_point_error_m(xi_m, support_est, sensed.heading_rad, xi_ref, support_ref)
        if self.capture_decay_1_s <= 0:
            self.zmp_offset_m = np.zeros(2)
            return
        reach = self.zmp_margin * SOLE_HALF_M
        corners = np.array([planned[side][:2] + sign * reach for side in standing for sign in (-1, 1)])
        zmp_ref = reference.zmp_m[:2]
        self.zmp_offset_m = desired_zmp_offset_m(self.capture_error_m, self.planner.omega_1_s,
                                                 self.capture_decay_1_s, corners.min(axis=0) - zmp_ref,
                                                 corners.max(axis=0) - zmp_ref)

    def _foot_force_control(self, reference, dt_s: float, loads: dict[str, float]) -> dict[str, float]:
        """Sole height offsets [m] per side that steer the measured load split towards the one the ZMP asks.

        A sole that lands early on a box is overloaded against the plan and
        is drawn up, and while the plan still has it in the air it stops
        descending; one that meets the ground late, in a dip, carries less
        than its share in double support and is pushed down.
        """
        if self.force_gain_m_per_n_s > 0 and dt_s > 0:
            measured_n = loads["left"] - loads["right"]
            self._load_difference_n += min(dt_s / self.force_filter_s, 1.0) * (measured_n - self._load_difference_n)
            planned_n = (2 * _left_load_share(reference, self.zmp_offset_m) - 1) * self._weight_n
            self._leg_difference_m += dt_s * (self.force_gain_m_per_n_s * (self._load_difference_n - planned_n)
                                              - self._leg_difference_m / self.force_return_s)
            swing = self._swing_side
            if reference.stance not in (swing, "both") and loads[swing] > CONTACT_FORCE_N:
                descent_mps = max(-getattr(reference, f"{swing}_foot").velocity_mps[2], 0.0)
                self._leg_difference_m += dt_s * descent_mps * (1.0 if swing == "left" else -1.0)
        half_m = self._leg_difference_m / 2
        return {"left": half_m, "right": -half_m}

    def _ankle_damping(self, reference, dt_s: float, forces_n: dict[str, float],
                       moments_nm: dict[str, np.ndarray]) -> None:
        """Turn each ankle until its sole's measured pressure moment is the one asked of it.

        The swing sole and the sole that has just landed (until the next
        single support) are asked for the sole centre; the stance sole of
        single support, for the plan's ZMP plus the capture-point offset,
        within ``zmp_margin`` of the sole. A moment short of the one asked towards
        the toe (+x) turns the toe down; one towards the left edge (+y), the
        ankle roll down. A stance sole whose centre of pressure is already
        beyond the one asked, on the side the offset asks for, is left
        there: pulling it back to the margin would take away the ankle
        torque that holds a body falling that way. In double support the
        rear ankle is held stiff: with both soles on the ground, two ankles
        turning against each other slid the soles sideways.
        """
        if self.ankle_damping_nm_s_per_rad <= 0 or dt_s <= 0:
            return
        blend = min(dt_s / self.force_filter_s, 1.0)
        reach = self.zmp_margin * SOLE_HALF_M
        for side, moment_nm in moments_nm.items():
            self._sole_moment_nm[side] += blend * (moment_nm - self._sole_moment_nm[side])
            wanted_m = np.zeros(2)
            if reference.stance == side:
                wanted_m = np.clip(reference.zmp_m[:2] - reference.soles_m[side][:2] + self.zmp_offset_m,
                                   -reach, reach)
            error = forces_n[side] * wanted_m - self._sole_moment_nm[side]
            if side != self._swing_side and (reference.stance == "both" or self.capture_decay_1_s <= 0):
                error = np.zeros(2)  # held stiff
            elif reference.stance == side:  # a centre of pressure beyond the one asked, on the side asked, stays
                error = np.where(error * self.zmp_offset_m < 0, 0.0, error)
            damping = self.stance_damping_nm_s_per_rad if reference.stance == side else self.ankle_damping_nm_s_per_rad
            turn = np.array([error[0], -error[1]]) / damping
            offset = self._ankle_offset_rad[side]
            offset += dt_s * (turn - offset / self.ankle_return_s)

    def _reanchor(self, reference, dt_s: float) -> None:
        """Take the shift of the sole that landed last into the plan's frame, leaving every sole where it is.

        The plan lays each footstep from its own last one, and the legs put
        the pelvis where the plan has the COG relative to the soles. A landing
        moved by the capture point's error is where the body went; left as a
        correction of that one sole, the stance leg would carry the COG back
        towards the plan's line over the next single support, which asks the
        ZMP to leave the sole. So the plan's frame follows the landed sole
        (with ``reanchor_s``), and the next footsteps are laid from it. That
        pull back is also what catches a push bigger than one step's shift,
        which is why this is off by default.
        """
        if self.reanchor_s <= 0 or self._swing_side is None or dt_s <= 0:
            return
        landed = self._swing_side if reference.stance == "both" else reference.stance
        taken = min(dt_s / self.reanchor_s, 1.0) * self._step_shift_m[landed]
        self._anchor_m += taken
        for shift in self._step_shift_m.values():
            shift -= taken

    def _step_adjustment(self, reference, dt_s: float, time_s: float) -> None:
        """Move the swing foot's landing by the capture-point error predicted at touch-down."""
        swing = self._swing_side
        if dt_s <= 0 or self.step_gain == 0 or self.capture_decay_1_s <= 0 or reference.stance in (swing, "both"):
            return
        remaining_s = reference.phase_duration_s - (time_s - self._swing_started_s)
        if remaining_s < self.step_freeze_s:
            return
        shift = self.step_gain * landing_shift_m(self.capture_error_m, self.zmp_offset_m, self.planner.omega_1_s,
                                                 self.capture_decay_1_s, remaining_s)
        inward_m = 0.75 * (self.planner.foot_spacing_m - SOLE.size_m[1])
        lateral = (-inward_m, self.step_shift_max_m) if swing == "left" else (-self.step_shift_max_m, inward_m)
        target = np.array([np.clip(shift[0], -self.step_shift_max_m, self.step_shift_max_m),
                           np.clip(shift[1], *lateral), 0.0])
        current = self._step_shift_m[swing]
        current += min(dt_s / self.step_shift_s, 1.0) * (target - current)


def _other(side: str) -> str:
    return "left" if side == "right" else "right"


def _left_load_share(reference, zmp_offset_m) -> float:
    """Fraction of the weight the left sole should carry.

    All or nothing in single support; with both feet down, where the
    reference ZMP plus ``zmp_offset_m`` lies on the segment from the right
    sole to the left one.
    """
    if reference.stance != "both":
        return 1.0 if reference.stance == "left" else 0.0
    left, right = reference.left_foot.position_m[:2], reference.right_foot.position_m[:2]
    span = left - right
    return float(np.clip((reference.zmp_m[:2] + zmp_offset_m - right) @ span / (span @ span), 0.0, 1.0))
