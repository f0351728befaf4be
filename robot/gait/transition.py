"""The statically balanced transition between biped standing and the crawl stance (and back).

The soles stay where they are. Biped to quadruped, in the frame of the
soles (x forward from the middle of the soles, on the ground):

1. ``bend``: the trunk pitches forward 1.5 rad on nearly straight legs, the
   pelvis moving back so that the COG stays over the soles, and the hands
   come to ``clearance_m`` above the ground 0.25 m ahead. (No collision-free
   posture of this body has the hands further ahead with the COG over the
   soles.)
2. ``reach``: the hands lower until their force sensors read
   ``touch_force_n``: the ground is found by touch.
3. ``forward``: on four limbs, the trunk moves to a pose from which each hand
   reaches both 0.25 m and 0.45 m ahead.
4. ``move_left_hand``, ``move_right_hand``: one hand at a time unloads,
   rises, goes to the crawl stance's 0.45 m and lowers until it touches; the
   COG stays at least 5 cm inside the triangle of the other three limbs.
5. ``settle``: on four limbs into the crawl stance
   (:class:`~robot.gait.crawl.CrawlStance`), which it holds to the end.

Quadruped to biped runs the same poses backwards (the hands lift together
once the COG is back over the soles) and ends in
:meth:`BipedWalker.initial_positions <robot.gait.biped.BipedWalker.initial_positions>`.

The key poses came from a search over this body's poses (reach, no
self-collision along the straight line between them, COG margins). On four
limbs the load control of the crawl keeps the statically indeterminate
stance from chattering: the four limb heights move along their twist mode
towards the most even loads the measured total and centre of pressure allow,
and towards zero on a hand that is about to lift. The soles' centres of
pressure leave one more mode free: without more, the hands went unloaded
while the COG still stood at the soles' front edge (the support polygon was
then the soles alone, with 4 mm of margin). So a hand that carries less than
``hand_load_min_n`` presses down until it does.

Only what the robot senses is used: the limb force sensors (touch-down,
load control) and the joint angles of the start pose; never the terrain.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robot.estimation.attitude import GRAVITY_MPS2
from robot.gait.biped import BipedWalker
from robot.gait.crawl import LIMBS, CrawlStance, limb_normal_forces_n
from robot.gait.kinematics import (
    arm_inverse_kinematics,
    leg_inverse_kinematics,
    rotation_y,
    rotation_z,
    shoulder_position_m,
)
from robot.sim.body import ARM_JOINTS, LEG_JOINTS, SIDES, Robot, build_robot
from robot.sim.sensors import BOTTOM_Z_M

SOLES, HANDS = ("left_rear", "right_rear"), ("left_front", "right_front")
#: Trunk key poses in the soles' frame: (pelvis x [m], pelvis z [m], pelvis pitch [rad], lumbar pitch [rad]).
#: BENT has its pelvis x solved so that the COG lies over the soles.
BENT = (np.nan, 0.46, 1.4, 0.1)
HANDS_MOVE = (-0.02, 0.50, 1.3, 0.5)
#: Where the hands touch down from the bent pose, ahead of the soles' middle [m].
BENT_HAND_X_M = 0.25
#: The level ground [m] ahead of the robot's COG that a change of gait covers, rounded up: the hands go to 0.45 m
#: ahead of the soles' middle and the crawl stance settles beyond. On the paper's course a change begun with the
#: toes at a 50 mm riser had a shank strike the platform 0.08-0.15 m past the riser and the hands carried
#: 0.27-0.42 m past it (docs/closed_loop.md, case B's trace): about 0.6 m of level ground ahead of the soles' back.
TRANSITION_GROUND_M = 0.6
#: Share of the transition's time per segment, biped to quadruped (the reverse runs them backwards).
_SHARES = {"bend": 0.30, "reach": 0.08, "forward": 0.12, "move_left_hand": 0.14, "move_right_hand": 0.14,
           "settle": 0.14, "hold": 0.08}
#: Parts of a hand move, as shares of its time: unload, lift, carry.
_UNLOAD, _LIFT, _CARRY = 0.25, 0.20, 0.35


def _smooth(u: float) -> float:
    """Minimum-jerk blend from 0 to 1 over u in [0, 1]."""
    u = min(max(u, 0.0), 1.0)
    return u * u * u * (10 - 15 * u + 6 * u * u)


@dataclass(frozen=True)
class TransitionReference:
    """What the transition plans at one instant (the interface of the walkers' references)."""

    time_s: float
    phase: str
    step_index: int
    stance: frozenset
    cog_position_m: np.ndarray
    zmp_m: np.ndarray
    torso_tilt_rad: float
    segment: str  #: the part of the transition under way (see the module docstring)
    soles_m: dict  #: side -> bottom centre of that sole, where it stands throughout

    @property
    def is_double_support(self) -> bool:
        """Always False: a transition has no decision points."""
        return False


@dataclass
class _Segment:
    name: str
    duration_s: float
    trunk_from: np.ndarray
    trunk_to: np.ndarray
    hand: str | None = None  #: the hand a hand move moves, or both hands ("both") as they reach or lift
    hand_to_m: np.ndarray | None = None  #: where that hand goes (x, y)
    arms_from: dict | None = None  #: arm angles [rad] per side, joint-interpolated while no hand is down
    arms_to: dict | None = None
    pelvis_x_m: tuple | None = None  #: (u grid, pelvis x [m]) that holds the COG over the soles


class Transition:
    """Joint targets from standing in one gait to standing in the other, keeping static balance.

    Parameters
    ----------
    robot : Robot
        The body model (names, joints and the nominal mass; not the simulated robot).
    start_positions : array_like
        The robot's generalised positions now, standing still in the start gait, as it estimates them
        (:meth:`robot.estimation.state.StateEstimator.positions`: encoder angles, attitude and leg odometry).
    to : {"quadruped", "biped"}
    duration_s : float
        Nominal length (Table I's T_trans); a late touch-down lengthens it.
    clearance_m : float
        How high a free hand rises above the ground.
    cog_over_soles_m : float
        Where the COG stays ahead of the soles' middle while only the soles support.
    touch_force_n, search_speed_mps, search_depth_m : float
        A lowering hand has landed once its force sensor reads this; past its
        planned height it lowers at this speed, down to this depth.
    force_gain_m_per_n_s, force_filter_s : float
        Load control on four limbs (as :class:`~robot.gait.crawl.CrawlWalker`'s).
    sole_return_s : float
        Time constant with which the soles' height offsets of the load
        control relax while the soles stand alone.
    hand_load_min_n, press_gain_m_per_n_s : float
        On four limbs a hand that carries less than this presses down at
        this rate per newton short, so that the hands keep bearing load
        while the COG passes the soles' front edge.
    """

    def __init__(self, robot: Robot, start_positions, to: str = "quadruped", duration_s: float = 12.0,
                 clearance_m: float = 0.04, cog_over_soles_m: float = 0.01, touch_force_n: float = 15.0,
                 search_speed_mps: float = 0.03, search_depth_m: float = 0.06, force_gain_m_per_n_s: float = 5e-6,
                 force_filter_s: float = 0.02, sole_return_s: float = 0.5, hand_load_min_n: float = 15.0,
                 press_gain_m_per_n_s: float = 1e-4):
        if to not in ("quadruped", "biped"):
            raise ValueError(f"to: expected 'quadruped' or 'biped', got {to!r}")
        self.robot, self.to, self.duration_s = robot, to, float(duration_s)
        self.clearance_m, self.cog_over_soles_m = clearance_m, cog_over_soles_m
        self.touch_force_n, self.search_speed_mps, self.search_depth_m = touch_force_n, search_speed_mps, search_depth_m
        self.force_gain_m_per_n_s, self.force_filter_s, self.sole_return_s = (force_gain_m_per_n_s, force_filter_s,
                                                                              sole_return_s)
        self.hand_load_min_n, self.press_gain_m_per_n_s = hand_load_min_n, press_gain_m_per_n_s
        self._model = build_robot()  # for forward kinematics and the COG, never simulated
        actuated = sorted(robot.dof.values())
        self._column = {name: actuated.index(index) for name, index in robot.dof.items()}
        self._actuated = actuated
        self._weight_n = robot.skeleton.getMass() * GRAVITY_MPS2
        start = np.asarray(start_positions, dtype=float)
        self._frame_from_start(start)
        self._segments = self._plan(start)
        self._offset = start[actuated] - self._joint_targets(self._segments[0], 0.0)
        self._index, self._segment_start_s = 0, 0.0
        self._start_hands(self._segments[0])
        self._loads_n = dict.fromkeys(LIMBS, 0.0)
        self._previous: tuple[float, np.ndarray] | None = None

    # --- interface -----------------------------------------------------------------------------
    def done(self, time_s: float) -> bool:
        """True once ``duration_s`` has passed and the end pose is reached."""
        self._advance(time_s)
        return self._index == len(self._segments) - 1 and time_s >= max(
            self.duration_s, self._segment_start_s + self._segments[-1].duration_s)

    def targets(self, time_s: float, sensed):
        """(joint targets [rad], joint rates [rad/s], reference) at ``time_s`` [s] from the transition's start.

        Parameters
        ----------
        time_s, sensed : float, robot.estimation.state.StateEstimator
            The transition's clock [s], and what the robot senses: the transition reads its limb loads (the tilt
            is not needed, the motion is slow and statically balanced).

        Returns
        -------
        tuple
            (joint targets [rad], joint rates [rad/s], :class:`TransitionReference`).
        """
        dt_s = time_s - self._previous[0] if self._previous is not None else 0.0
        self._read_loads(sensed, dt_s)
        self._advance(time_s)
        segment = self._segments[self._index]
        u = (time_s - self._segment_start_s) / segment.duration_s
        self._move_hands(segment, time_s, u)
        stance = self._stance(segment, u)
        if dt_s > 0:
            if len(stance) == 4:
                lifting = segment.hand if segment.hand in HANDS and u < _UNLOAD else None
                self._control_loads(dt_s, lifting, u / _UNLOAD)
            else:
                for sole in SOLES:
                    self._ends[sole][2] -= dt_s * self._ends[sole][2] / self.sole_return_s
        targets = self._joint_targets(segment, u)
        if self._index == 0:
            targets = targets + (1 - _smooth(u)) * self._offset
        rates = (targets - self._previous[1]) / dt_s if dt_s > 0 else np.zeros_like(targets)
        self._previous = (time_s, targets)
        trunk = self._trunk(segment, u)
        cog = self._world(self._cog_m(trunk, targets))
        zmp = cog.copy()
        zmp[2] = self._origin_m[2]
        soles = {side: self._world(self._ends[f"{side}_rear"]) for side in SIDES}
        reference = TransitionReference(time_s, "transition", 0, stance, cog, zmp, abs(trunk[2] + trunk[3]),
                                        segment.name, soles)
        return targets, rates, reference

    # --- planning -------------------------------------------------------------------------------
    def _frame_from_start(self, start: np.ndarray) -> None:
        """The soles' frame (middle of the soles on the ground, x along their heading) and the limb ends in it."""
        self._model.skeleton.setPositions(start)
        soles = {side: self._model.soles[side].getTransform() for side in SIDES}
        bottoms = {side: t.multiply([0.0, 0.0, BOTTOM_Z_M["sole"]]) for side, t in soles.items()}
        heading = sum(t.rotation()[:, 0] for t in soles.values())
        self._yaw_rad = float(np.arctan2(heading[1], heading[0]))
        self._origin_m = np.mean(list(bottoms.values()), axis=0)
        self._ends = {f"{side}_rear": self._local(bottoms[side]) for side in SIDES}
        self._sole_rotations = {side: rotation_z(-self._yaw_rad) @ soles[side].rotation() for side in SIDES}
        for side in SIDES:
            hand = self._model.hands[side].getTransform().multiply([0.0, 0.0, BOTTOM_Z_M["hand"]])
            self._ends[f"{side}_front"] = self._local(hand)
        for sole in SOLES:  # the soles define the ground: their heights become load-control offsets
            self._ends[sole][2] = 0.0

    def _local(self, point_m) -> np.ndarray:
        return rotation_z(-self._yaw_rad) @ (np.asarray(point_m) - self._origin_m)

    def _world(self, point_m) -> np.ndarray:
        return self._origin_m + rotation_z(self._yaw_rad) @ np.asarray(point_m)

    def _measured_trunk(self, start: np.ndarray) -> np.ndarray:
        """(pelvis x, z, pelvis pitch, lumbar pitch) of the start pose in the soles' frame."""
        self._model.skeleton.setPositions(start)
        pelvis = self._model.pelvis.getTransform()
        rotation = rotation_z(-self._yaw_rad) @ pelvis.rotation()
        position = self._local(pelvis.translation())
        return np.array([position[0], position[2], np.arctan2(rotation[0, 2], rotation[2, 2]),
                         start[self._model.dof["lumbar_pitch"]]])

    def _plan(self, start: np.ndarray) -> list[_Segment]:
        """The segments of the transition (see the module docstring), with their trunk poses."""
        shares = {name: share * self.duration_s for name, share in _SHARES.items()}
        stance = CrawlStance()
        crawl = np.array([stance.pelvis_m[0], stance.pelvis_m[1], stance.pelvis_pitch_rad, stance.lumbar_pitch_rad])
        crawl_hands = {limb: end[:2] for limb, end in stance.limb_ends_m().items() if limb in HANDS}
        bent_hands = self._bent_hands = {limb: np.array([BENT_HAND_X_M, xy[1], self.clearance_m])
                                         for limb, xy in crawl_hands.items()}
        bent = np.array(BENT)
        bent[0] = self._solve_pelvis_x(bent, None, bent_hands, self.cog_over_soles_m)
        bent_arms = self._arm_angles(self._joint_targets_for(bent, None, bent_hands), actuated=True)
        hands_move = np.array(HANDS_MOVE)
        if self.to == "quadruped":
            segments = [
                _Segment("bend", shares["bend"], self._measured_trunk(start), bent,
                         arms_from=self._arm_angles(start), arms_to=bent_arms),
                _Segment("reach", shares["reach"], bent, bent, hand="both"),
                _Segment("forward", shares["forward"], bent, hands_move),
                _Segment("move_left_hand", shares["move_left_hand"], hands_move, hands_move, "left_front",
                         crawl_hands["left_front"]),
                _Segment("move_right_hand", shares["move_right_hand"], hands_move, hands_move, "right_front",
                         crawl_hands["right_front"]),
                _Segment("settle", shares["settle"], hands_move, crawl),
                _Segment("hold", shares["hold"], crawl, crawl),
            ]
        else:
            standing = BipedWalker(self._model).initial_positions(0.0)
            self._model.skeleton.setPositions(standing)
            bottoms = [self._model.soles[s].getTransform().multiply([0.0, 0.0, BOTTOM_Z_M["sole"]]) for s in SIDES]
            pelvis = standing[3:6] - np.mean(bottoms, axis=0)
            stand = np.array([pelvis[0], pelvis[2], 0.0, standing[self._model.dof["lumbar_pitch"]]])
            arms = self._arm_angles(standing)
            segments = [
                _Segment("settle", shares["settle"], self._measured_trunk(start), hands_move),
                _Segment("move_right_hand", shares["move_right_hand"], hands_move, hands_move, "right_front",
                         bent_hands["right_front"][:2]),
                _Segment("move_left_hand", shares["move_left_hand"], hands_move, hands_move, "left_front",
                         bent_hands["left_front"][:2]),
                _Segment("back", shares["forward"], hands_move, bent),
                _Segment("lift", shares["reach"], bent, bent, hand="both"),
                _Segment("rise", shares["bend"], bent, stand, arms_from=bent_arms, arms_to=arms),
                _Segment("hold", shares["hold"], stand, stand, arms_from=arms, arms_to=arms),
            ]
        for segment in segments:
            if segment.arms_from is not None:
                segment.pelvis_x_m = self._pelvis_x_over_soles(segment)
        return segments

    def _arm_angles(self, positions: np.ndarray, actuated: bool = False) -> dict:
        """Arm angles per side from generalised positions (or from servo targets, ``actuated``)."""
        index = self._column if actuated else self._model.dof
        return {side: positions[[index[f"{side}_{j}"] for j in ARM_JOINTS]] for side in SIDES}

    def _pelvis_x_over_soles(self, segment: _Segment) -> tuple[np.ndarray, np.ndarray]:
        """Pelvis x [m] on a grid of the segment's fraction that holds the COG over the soles.

        The COG blends from where the start pose has it to where the end pose
        has it; the pelvis x is solved for it in between.
        """
        cogs = [self._cog_m(self._trunk_interp(segment, u), self._joint_targets_for(
            self._trunk_interp(segment, u), self._arms_interp(segment, u)))[0] for u in (0.0, 1.0)]
        grid = np.linspace(0.0, 1.0, 41)
        xs = [self._solve_pelvis_x(self._trunk_interp(segment, u), self._arms_interp(segment, u), None,
                                   cogs[0] + _smooth(u) * (cogs[1] - cogs[0])) for u in grid]
        return grid, np.array(xs)

    def _solve_pelvis_x(self, trunk, arms, hands, cog_x_m: float) -> float:
        """The pelvis x [m] that puts the COG at ``cog_x_m`` (secant steps on the body model)."""
        trunk = np.array(trunk, dtype=float)

        def error(x):
            trunk[0] = x
            return self._cog_m(trunk, self._joint_targets_for(trunk, arms, hands))[0] - cog_x_m

        x0, x1 = 0.0, -0.05
        f0, f1 = error(x0), error(x1)
        for _ in range(6):
            if abs(f1) < 1e-5 or f1 == f0:
                break
            x0, x1, f0 = x1, x1 - f1 * (x1 - x0) / (f1 - f0), f1
            f1 = error(x1)
        return x1

    # --- kinematics ------------------------------------------------------------------------------
    @staticmethod
    def _trunk_pose(trunk):
        x, z, pitch, lumbar = trunk
        return np.array([x, 0.0, z]), rotation_y(pitch), rotation_y(pitch + lumbar)

    def _joint_targets_for(self, trunk, arms: dict | None, hands: dict | None = None) -> np.ndarray:
        """Servo targets for a trunk pose, the soles at their ends and the arms at ``arms`` (or reaching ``hands``)."""
        pelvis, pelvis_rotation, torso_rotation = self._trunk_pose(trunk)
        targets = np.zeros(len(self._actuated))
        targets[self._column["lumbar_pitch"]] = trunk[3]
        for side in SIDES:
            legs = leg_inverse_kinematics(side, pelvis, pelvis_rotation, self._ends[f"{side}_rear"],
                                          self._sole_rotations[side], clamp=True)
            targets[[self._column[f"{side}_{j}"] for j in LEG_JOINTS]] = legs
            if arms is not None:
                angles = arms[side]
            else:
                hand = self._ends[f"{side}_front"] if hands is None else hands[f"{side}_front"]
                shoulder = shoulder_position_m(side, pelvis, pelvis_rotation, torso_rotation)
                angles = arm_inverse_kinematics(side, shoulder, torso_rotation, hand, clamp=True)
            targets[[self._column[f"{side}_{j}"] for j in ARM_JOINTS]] = angles
        return targets

    def _cog_m(self, trunk, targets: np.ndarray) -> np.ndarray:
        """The body model's COG [m] in the soles' frame for a trunk pose and servo targets."""
        q = np.zeros(self._model.skeleton.getNumDofs())
        q[self._actuated] = targets
        q[1] = trunk[2]
        q[3:6] = [trunk[0], 0.0, trunk[1]]
        self._model.skeleton.setPositions(q)
        return self._model.skeleton.getCOM()

    @staticmethod
    def _trunk_interp(segment: _Segment, u: float) -> np.ndarray:
        return segment.trunk_from + _smooth(u) * (segment.trunk_to - segment.trunk_from)

    @staticmethod
    def _arms_interp(segment: _Segment, u: float) -> dict | None:
        if segment.arms_from is None:
            return None
        s = _smooth(u)
        return {side: segment.arms_from[side] + s * (segment.arms_to[side] - segment.arms_from[side]) for side in SIDES}

    def _trunk(self, segment: _Segment, u: float) -> np.ndarray:
        """The planned trunk at fraction ``u`` of ``segment``."""
        trunk = self._trunk_interp(segment, u)
        if segment.pelvis_x_m is not None:
            trunk[0] = np.interp(u, *segment.pelvis_x_m)
        return trunk

    def _joint_targets(self, segment: _Segment, u: float) -> np.ndarray:
        return self._joint_targets_for(self._trunk(segment, u), self._arms_interp(segment, u))

    # --- segments and hands -----------------------------------------------------------------------
    def _advance(self, time_s: float) -> None:
        """Start the next segment once this one's time is up and its hands have landed."""
        while self._index < len(self._segments) - 1:
            segment = self._segments[self._index]
            if time_s < self._segment_start_s + segment.duration_s or not all(self._hand_landed.values()):
                return
            self._index += 1
            self._segment_start_s = time_s
            self._start_hands(self._segments[self._index])

    def _start_hands(self, segment: _Segment) -> None:
        """Where the hands start the segment, and which of them have yet to land."""
        self._hand_start = {limb: self._ends[limb].copy() for limb in HANDS}
        self._hand_landed = {limb: segment.name != "reach" and limb != segment.hand for limb in HANDS}
        if segment.name == "reach":  # from above the touch-down points of the bent pose
            self._hand_start = {limb: hand.copy() for limb, hand in self._bent_hands.items()}

    def _stance(self, segment: _Segment, u: float) -> frozenset:
        """The limbs the plan stands on: a hand counts once landed, and until it lifts."""
        if segment.arms_from is not None or segment.name == "lift":
            return frozenset(SOLES)
        lifted = {limb for limb in HANDS if not self._hand_landed[limb] and (segment.name == "reach" or u >= _UNLOAD)}
        return frozenset(LIMBS) - lifted

    def _move_hands(self, segment: _Segment, time_s: float, u: float) -> None:
        """Hand ends for the segment: lower and feel for the ground, lift, or move one hand."""
        overtime_s = max(time_s - self._segment_start_s - segment.duration_s, 0.0)
        if segment.name == "reach":
            for limb in HANDS:
                if not self._hand_landed[limb]:
                    start = self._hand_start[limb]
                    self._lower(limb, start[:2], 0.0, start[2], 1 - _smooth(u), overtime_s, lowering=u > 0.5)
        elif segment.name == "lift":
            for limb in HANDS:
                self._ends[limb][2] = self._hand_start[limb][2] + self.clearance_m * _smooth(u)
        elif segment.hand in HANDS and not self._hand_landed[segment.hand]:
            start = self._hand_start[segment.hand]
            rise = _smooth((u - _UNLOAD) / _LIFT) - _smooth((u - _UNLOAD - _LIFT - _CARRY) / (1 - _UNLOAD - _LIFT - _CARRY))
            xy = start[:2] + _smooth((u - _UNLOAD - _LIFT) / _CARRY) * (segment.hand_to_m - start[:2])
            self._lower(segment.hand, xy, start[2], self.clearance_m, rise, overtime_s,
                        lowering=u > _UNLOAD + _LIFT + _CARRY)

    def _lower(self, limb: str, xy, ground_z_m: float, height_m: float, rise: float, overtime_s: float,
               lowering: bool) -> None:
        """Put ``limb`` at ``xy``, ``rise`` x ``height_m`` above the expected ground, then below it
        at the search speed; it has landed once its force sensor feels the ground."""
        z = ground_z_m + height_m * rise - self.search_speed_mps * overtime_s
        self._ends[limb] = np.array([xy[0], xy[1], z])
        if lowering and (self._loads_n[limb] >= self.touch_force_n or z <= ground_z_m - self.search_depth_m):
            self._hand_landed[limb] = True

    # --- sensing and load control -------------------------------------------------------------------
    def _read_loads(self, sensed, dt_s: float) -> None:
        """Low-pass the limb loads ``sensed`` estimates over ``dt_s`` [s]."""
        self._raw_loads_n = limb_normal_forces_n(sensed)
        blend = min(dt_s / self.force_filter_s, 1.0) if dt_s > 0 else 1.0
        for limb in LIMBS:
            self._loads_n[limb] += blend * (self._raw_loads_n[limb] - self._loads_n[limb])

    def _control_loads(self, dt_s: float, lifting: str | None, unload_share: float) -> None:
        """Twist the four limb heights toward the planned loads (the crawl's load control)."""
        loads = np.array([self._loads_n[limb] for limb in LIMBS])
        total = loads.sum()
        if self.force_gain_m_per_n_s <= 0 or total < self._weight_n / 2:
            return
        points = np.array([self._ends[limb][:2] for limb in LIMBS])
        a = np.vstack([np.ones(len(LIMBS)), points.T])
        b = a @ loads  # the measured total and moments: gravity fixes them
        planned = a.T @ np.linalg.solve(a @ a.T, b)  # the most even loads with them
        if lifting is not None:
            keep = [i for i, limb in enumerate(LIMBS) if limb != lifting]
            unloaded = np.zeros(len(LIMBS))
            unloaded[keep] = np.linalg.solve(a[:, keep], b)
            planned += unload_share * (unloaded - planned)
        twist = np.linalg.svd(a)[2][-1]  # the limb heights that change no total and no moment
        push = self.force_gain_m_per_n_s * dt_s * float(twist @ (planned - loads))
        for limb, component in zip(LIMBS, twist):
            self._ends[limb][2] -= push * component
        for limb in HANDS:  # the soles' centres of pressure are free: a light hand presses, moving them back
            if limb != lifting and self._loads_n[limb] < self.hand_load_min_n:
                self._ends[limb][2] -= self.press_gain_m_per_n_s * dt_s * (self.hand_load_min_n - self._loads_n[limb])
