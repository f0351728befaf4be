"""The intermittent crawl: a statically stable quadruped gait with force-controlled limb loads.

The paper (Section II-B, Fig. 3(b)) moves one thing at a time: 1) left rear
leg, 2) left front leg (the left hand), 3) the COG, 4) right rear leg, 5)
right front leg, 6) the COG. :class:`CrawlWalker` does that on the robot's
hands and soles, the trunk pitched forward.

Balance
-------
The COG moves only while all four limbs are down (``shift_cog``). Before
the two limbs of one side swing it goes to a point on the other side, a
sway of ``sway_m`` from the limbs' centroid, where it lies inside both
triangles of three supporting limbs that follow (about 35 mm from their
edges with the default stance). So the gait is statically stable: its ZMP is
the COG's ground projection, but for the small accelerations of a shift.

Limb loads
----------
Four stiff position-servoed limbs on the ground are statically
indeterminate (FACTS.md): a millimetre of error in one limb's height moves
tens of newtons between the diagonals. The total load and its centre of
pressure are fixed by gravity; the one free mode is the *twist*, the limb
heights that are orthogonal to any rigid tilt or lift of the body. The
force control moves the limbs along that mode only, at a rate proportional
to the twist component of the error between the measured limb loads
(normal forces from the four weld-joint force sensors, low-passed) and a
planned distribution with the same total and centre of pressure. The plan
is the most even distribution, and before a limb lifts its planned load
ramps to zero (``unload``), so it leaves the ground unloaded.

What it does not remove: with rigid contacts and velocity servos the
solver's contact impulses alternate between limbs from one 1 ms step to
the next (a sole reads 260 N, then 1 N), so even the 20 ms-filtered loads
swing by a hundred newtons. Averaged over 100 ms, every limb carries more
than 10 N in about 85 % of the COG shifts (55 % with the gain 100 times
lower), a median least load of about 20 N.

Attitude and COG
----------------
Position-servoed limbs give the trunk no attitude of its own: the limb
heights the plan holds drift from the real ground with every landing (a
limb lands wherever its force sensor reads ``touch_force_n``, a few mm off),
and the trunk rolls by that error over the stance width. So the measured
torso pitch and roll (IMU; the roll about the horizontal forward axis,
:func:`torso_side_roll_rad`) slowly move the limb heights along the two tilt
modes until the trunk holds the planned attitude; twist, tilts and lift
are independent modes of the four heights, so the loops do not fight. The
pelvis is placed for the COG of the body model in the commanded pose (the
limbs stay put while the pelvis sways, so the COG moves only about 0.7 as
far); for the hands see below.

Heading
-------
Limbs slip a little at every landing, and over a few metres the body would
turn by some hundredths of a radian. At every COG shift the plan is turned, as a whole,
about the limbs' centroid onto the IMU's heading (low-passed): that moves
no joint, but from then on the plan faces where the robot really does. In
the same shift the trunk turns over its planted limbs towards
``course_heading_rad``, by at most ``max_turn_rad``, and the following limb
moves step along the trunk's new heading. No odometry is used, so a
sideways slip of the limbs is not undone.

Hands
-----
A hand is placed level (:func:`flat_hand_arm_angles_rad`): the shoulder
yaw turns the wrist's axis horizontal. In the forward-pitched trunk the
upper arm hangs nearly along that yaw axis, where the level-hand yaw
swings by most of a radian for a few centimetres of sway, and that yaw
spins the hand on the ground about the vertical: at every COG shift the
hands slid 4-7 cm and the whole body turned by 0.1-0.15 rad. So each
shoulder holds the yaw that levels its hand in the stance's nominal pose;
the other arm angles put the hand exactly where planned, tilted a little
through the sway, and the hand no longer spins.

Stance changes
--------------
:meth:`CrawlWalker.change_stance` (and ``start_stance``) move the crawl
between stances, such as from the default stance the transitions use to
:data:`SPLAYED_STANCE`, which crosses the paper's steps: each sole in its
next move goes to its place in the new stance, toes turning out as it
rises (so the knee is out before it is carried under the trunk) or in as
it is carried (turned in while lowering, the shank swept the ground), and
the trunk's height and pitches follow the soles. Such a cycle runs at most
at ``stance_change_pace_mps``, and a sole may step back to its new place.

Stopping
--------
``set_speed(0.0)`` waits for level ground under the four limbs (the
transitions that follow need it: a sole on a step's edge tipped one over),
then lets the cycle under way finish with moves that close
the stagger between the sides (each limb then stands beside its partner, as
in :class:`CrawlStance`), and a last shift brings the COG to the middle of
the four limbs: the phase is then ``"standing"`` until a positive speed.

Terrain
-------
The gait is blind: a swinging limb rises ``clearance_m`` above where it
left the ground, moves forward, comes down to that height and then keeps
lowering slowly until its force sensor reads ``touch_force_n``; that height
is where it now stands. The body keeps its height and pitch over the plane
through the four limb heights. So steps up and down, and boxes, are found by
touch, as a real robot would, never from the simulator's terrain.

Frames: the plan's x is forward, y left, z up, in the world's frame;
``origin_m`` is the world point (the middle of the two soles, at ground
height) where the walker takes the start stance to stand.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from robot.body import ARM_JOINTS, LEG_JOINTS, SIDES, Robot, build_robot
from robot.body_spec import FOREARM_LENGTH_M, UPPER_ARM_LENGTH_M
from robot.kinematics import (
    WRIST_ABOVE_HAND_M,
    arm_inverse_kinematics,
    leg_inverse_kinematics,
    rotation_y,
    rotation_z,
    shoulder_position_m,
)
from robot.sensors import BOTTOM_Z_M, limb_vertical_forces_n, torso_heading_rad, torso_side_roll_rad
from robot.simulation import GRAVITY_MPS2

LIMBS = ("left_rear", "left_front", "right_rear", "right_front")
MOVE_LEFT_REAR, MOVE_LEFT_FRONT, SHIFT_COG, MOVE_RIGHT_REAR, MOVE_RIGHT_FRONT = (
    "move_left_rear", "move_left_front", "shift_cog", "move_right_rear", "move_right_front"
)
#: The phase of a crawl that has stopped: all four limbs down in the nominal stance, the COG over their middle.
STANDING = "standing"
#: One crawl cycle, as the paper orders it.
CYCLE = (MOVE_LEFT_REAR, MOVE_LEFT_FRONT, SHIFT_COG, MOVE_RIGHT_REAR, MOVE_RIGHT_FRONT, SHIFT_COG)
#: Share of a cycle's period that each of its phases takes: a limb move, a COG shift.
_MOVE_SHARE, _SHIFT_SHARE = 0.15, 0.20
#: Parts of a limb move, as shares of its nominal time: unload, lift, carry forward, lower.
_UNLOAD, _LIFT, _CARRY = 0.25, 0.20, 0.35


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
    """

    pelvis_m: tuple[float, float] = (0.15, 0.30)  #: pelvis centre ahead of and above the soles' middle
    pelvis_pitch_rad: float = 0.6
    lumbar_pitch_rad: float = 0.45
    sole_y_m: float = 0.06  #: soles left/right of the middle, as the biped stands
    hand_x_m: float = 0.45  #: hands ahead of the soles
    hand_y_m: float = 0.16  #: hands left/right of the middle, under the shoulders
    sole_yaw_rad: float = 0.0  #: toes turned outward, which turns the knees out beside the torso

    def limb_ends_m(self) -> dict[str, np.ndarray]:
        """Bottom centres of the four limb ends, soles' middle at the origin."""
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


@dataclass(frozen=True)
class CrawlReference:
    """What the crawl plans at one instant (the counterpart of the biped's ``WalkReference``).

    ``phase`` is one of :data:`CYCLE` or :data:`STANDING`; ``stance`` is
    the set of supporting limbs; ``step_index`` counts limb moves; ``swing``
    names the moving limb, or is None; ``torso_tilt_rad`` is the planned
    angle between the torso's up axis and vertical (about 1.05 rad, 1.25 in :data:`SPLAYED_STANCE`, more on
    a downhill plane), against which a fall detector judges the real tilt.
    """

    time_s: float
    phase: str
    step_index: int
    stance: frozenset
    swing: str | None
    cog_position_m: np.ndarray
    zmp_m: np.ndarray
    torso_tilt_rad: float
    soles_m: dict  #: side -> planned bottom centre of that sole (the frame x1 and x2 are measured in)

    @property
    def is_double_support(self) -> bool:
        """True during a COG shift or standing: all four limbs down, a decision point of the locomotion layer."""
        return self.phase in (SHIFT_COG, STANDING)


#: The limb end of each crawl limb.
_LIMB_ENDS = {"left_rear": "left_sole", "right_rear": "right_sole", "left_front": "left_hand",
              "right_front": "right_hand"}


def limb_normal_forces_n(robot: Robot) -> dict[str, float]:
    """Per limb (see :data:`LIMBS`): the vertical ground reaction [N] its force sensor reads.

    :func:`robot.sensors.limb_vertical_forces_n` under the crawl's limb names.
    """
    forces = limb_vertical_forces_n(robot)
    return {limb: forces[end] for limb, end in _LIMB_ENDS.items()}


def _smooth(u: float) -> float:
    """Minimum-jerk blend from 0 to 1 over u in [0, 1]."""
    u = min(max(u, 0.0), 1.0)
    return u * u * u * (10 - 15 * u + 6 * u * u)


def _carried(u: float) -> float:
    """How far (0 to 1) a limb move at fraction ``u`` of its time has carried the limb to its target."""
    return _smooth((u - _UNLOAD - _LIFT) / _CARRY)


def _smooth_acceleration(u: float) -> float:
    """Second derivative of :func:`_smooth` with respect to u."""
    u = min(max(u, 0.0), 1.0)
    return 60 * u - 180 * u * u + 120 * u * u * u


def _frame(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Orthonormal frame (columns) with its x along ``a`` and its y along a x b."""
    x = a / np.linalg.norm(a)
    y = np.cross(a, b)
    y /= np.linalg.norm(y)
    return np.column_stack([x, y, np.cross(x, y)])


def flat_hand_arm_angles_rad(shoulder_m, torso_rotation, hand_m) -> np.ndarray:
    """The five arm angles [rad] that put the hand's bottom centre at ``hand_m`` *and* its bottom level.

    ``robot.kinematics.arm_inverse_kinematics`` keeps the shoulder yaw at 0,
    so a hand away from under its shoulder keeps the shoulder's roll (0.1-0.2
    rad in a sway) and stands on an edge: the load then rocks between the
    diagonals. Here the yaw levels it. In the upper arm's frame the
    shoulder-wrist vector and the hand's up axis both lie in the elbow's
    plane: the elbow fixes the first, the angle between them (the same in the
    torso frame) the hand's pitch in that plane, and the rotation that maps
    both pairs onto each other is the shoulder's (pitch, roll, yaw). Of the
    two solutions the one with the smaller yaw is taken.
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
    """Servo targets [rad] (actuated DOF order) for a trunk pose and the limb ends placed flat.

    ``limb_ends_m`` maps limb names (:data:`LIMBS`) to bottom-centre
    positions; the legs are always placed, the arms (hands level, see
    :func:`flat_hand_arm_angles_rad`, or as level as a given
    ``shoulder_yaw_rad`` per side lets them be) unless ``arm_pose_rad``
    gives their five angles per side instead. The soles lie flat, toes
    turned ``sole_yaw_rad`` outward (one angle for both, or one per side).
    The trunk faces ``heading_rad`` (about the vertical, from the world's x).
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
    """(pelvis, torso) rotation matrices of a trunk facing ``heading_rad`` and pitched forward as given."""
    heading = rotation_z(heading_rad)
    return heading @ rotation_y(pelvis_pitch_rad), heading @ rotation_y(pelvis_pitch_rad + lumbar_pitch_rad)


def stance_positions(robot: Robot, stance: CrawlStance, origin_m=(0.0, 0.0, 0.0), heading_rad: float = 0.0
                     ) -> np.ndarray:
    """Generalised positions (pelvis free joint included) of ``stance`` with the soles' middle at ``origin_m``,
    facing ``heading_rad``."""
    origin = np.asarray(origin_m, dtype=float)
    heading = rotation_z(heading_rad)
    pelvis = origin + heading @ [stance.pelvis_m[0], 0.0, stance.pelvis_m[1]]
    ends = {limb: origin + heading @ end for limb, end in stance.limb_ends_m().items()}
    targets = whole_body_targets(robot, pelvis, stance.pelvis_pitch_rad, stance.lumbar_pitch_rad, ends,
                                 sole_yaw_rad=stance.sole_yaw_rad, heading_rad=heading_rad)
    return _generalised_positions(robot, targets, pelvis, stance.pelvis_pitch_rad, heading_rad)


def _generalised_positions(robot: Robot, targets: np.ndarray, pelvis_m, pitch_rad: float, heading_rad: float
                           ) -> np.ndarray:
    """Generalised positions of the body posed in servo ``targets``, its pelvis at ``pelvis_m`` facing
    ``heading_rad`` and pitched ``pitch_rad`` (the free joint takes a rotation vector, then the position)."""
    q = np.zeros(robot.skeleton.getNumDofs())
    q[sorted(robot.dof.values())] = targets
    q[:3] = Rotation.from_matrix(rotation_z(heading_rad) @ rotation_y(pitch_rad)).as_rotvec()
    q[3:6] = pelvis_m
    return q


def stance_cog_offset_m(stance: CrawlStance) -> np.ndarray:
    """COG minus pelvis centre [m] in ``stance``, from the body model."""
    model = build_robot()
    q = stance_positions(model, stance)
    model.skeleton.setPositions(q)
    return model.skeleton.getCOM() - q[3:6]


def _load_plans(points_m: np.ndarray, total_n: float, centre_m: np.ndarray, lifting: int | None):
    """Limb loads [N] with this total and centre of pressure: the most even, or with ``lifting`` unloaded.

    Returns (even, lifting-unloaded or None, twist): ``twist`` is the unit
    vector of limb heights that changes no total and no moment.
    """
    a = np.vstack([np.ones(len(points_m)), points_m[:, 0], points_m[:, 1]])
    b = total_n * np.array([1.0, centre_m[0], centre_m[1]])
    even = a.T @ np.linalg.solve(a @ a.T, b)
    unloaded = None
    if lifting is not None:
        keep = [i for i in range(len(points_m)) if i != lifting]
        unloaded = np.zeros(len(points_m))
        unloaded[keep] = np.linalg.solve(a[:, keep], b)
    twist = np.linalg.svd(a)[2][-1]
    return even, unloaded, twist


class CrawlWalker:
    """Joint targets for the intermittent crawl, in the interface of ``BipedWalker``.

    Parameters
    ----------
    robot : Robot
    speed_mps : float
        Average forward speed, in [0, :attr:`max_speed_mps`]; a cycle of
        ``stride_m`` lasts stride / speed. 0 stands (see :meth:`set_speed`).
    stride_m : float
        How far every limb, and the body, move per cycle (the first side half
        as far after standing, to stagger the sides).
    clearance_m : float
        How far a swinging limb rises above where it left the ground: above
        the paper's 50 mm steps, so it clears them blind.
    sway_m : float
        Sideways COG shift off the limbs' centroid, towards the side that
        stays down.
    cog_ahead_m : float
        Where the COG goes along x at a shift, ahead of the centroid of the
        limbs as they will stand at mid-cycle.
    stance : CrawlStance
        The stance the crawl moves in.
    start_stance : CrawlStance, optional
        The stance the robot stands in at the start, if not ``stance``: the
        soles then go to their places in ``stance`` in their first moves
        (see :meth:`change_stance`).
    origin_m : array_like
        The world point (x, y, ground z) where the walker takes the middle of
        the two soles of ``start_stance`` to be at its start: the plan's limb ends
        and pelvis are laid out from it. Use :meth:`from_robot` to take it
        from where the robot stands.
    force_gain_m_per_n_s : float
        Rate of the twist of the limb heights per newton of twist in the load
        error (0 turns the load control off): 0.05 mm/s per newton, so a
        100 N error between the diagonals is about halved within 0.2 s.
    force_filter_s : float
        Low-pass time constant of the measured limb loads, which chatter
        from one physics step to the next on rigid contacts.
    touch_force_n : float
        A lowering limb has landed once its load reaches this.
    search_speed_mps, search_depth_m : float
        How fast a limb that has not yet landed keeps lowering, and how far
        below its lift-off height it gives up (and stands where it is).
    body_filter_s : float
        Time constant with which the body's height and pitch follow the
        plane through the limb heights.
    attitude_return_s : float
        Time constant with which the limb heights tilt the trunk back to the
        planned pitch and roll, from the measured ones (inf turns it off).
    heading_rad : float
        The direction the plan faces at the start (about the vertical, from
        the world's x); ``start_stance`` is laid out along it from ``origin_m``.
    course_heading_rad : float
        The direction to crawl in: at every COG shift the trunk turns
        towards it over its limbs, by at most ``max_turn_rad``, and the limbs
        step along the trunk's heading (see "Heading" above).
    heading_filter_s : float
        Time constant of the low-pass on the IMU's heading.
    level_tolerance_m : float
        A stop waits until the four limbs stand within this of one height:
        the transitions that follow a stop need level ground.
    stance_change_move_s, stance_change_pace_mps : float
        The shortest time a sole's move to its place in another stance
        takes (its toes turn 1.3 rad in a fifth to a third of the move, and
        the hip's servos turn at most 6 rad/s), and the fastest pace of the
        phases until both soles stand in the new stance: faster, a thigh
        met the torso in 1 of 6 trials.
    """

    #: The default stride [m]; a decision point comes every half stride.
    STRIDE_M = 0.10
    #: The highest speed [m/s] the crawl takes (the locomotion layer commands up to 0.0375 m/s).
    max_speed_mps = 0.05

    def __init__(self, robot: Robot, speed_mps: float = 0.025, stride_m: float = STRIDE_M, clearance_m: float = 0.07,
                 sway_m: float = 0.06, cog_ahead_m: float = -0.03, stance: CrawlStance = CrawlStance(),
                 start_stance: CrawlStance | None = None, origin_m=(0.0, 0.0, 0.0),
                 force_gain_m_per_n_s: float = 5e-5, force_filter_s: float = 0.02, touch_force_n: float = 15.0,
                 search_speed_mps: float = 0.05, search_depth_m: float = 0.08, body_filter_s: float = 0.5,
                 attitude_return_s: float = 5.0, heading_rad: float = 0.0, course_heading_rad: float = 0.0,
                 max_turn_rad: float = 0.05, heading_filter_s: float = 1.0, stance_change_move_s: float = 1.5,
                 stance_change_pace_mps: float = 0.025, level_tolerance_m: float = 0.015):
        self.robot = robot
        self.stride_m = stride_m
        self.clearance_m = clearance_m
        self.sway_m = sway_m
        self.cog_ahead_m = cog_ahead_m
        self.stance = stance
        self._next_stance: CrawlStance | None = None  # asked for by change_stance, from the next COG shift
        self.start_stance = start = stance if start_stance is None else start_stance
        self.origin_m = np.asarray(origin_m, dtype=float)
        self.force_gain_m_per_n_s = force_gain_m_per_n_s
        self.force_filter_s = force_filter_s
        self.touch_force_n = touch_force_n
        self.search_speed_mps = search_speed_mps
        self.search_depth_m = search_depth_m
        self.body_filter_s = body_filter_s
        self.attitude_return_s = attitude_return_s
        self.course_heading_rad, self.max_turn_rad = course_heading_rad, max_turn_rad
        self.heading_filter_s = heading_filter_s
        self.stance_change_move_s, self.stance_change_pace_mps = stance_change_move_s, stance_change_pace_mps
        self.level_tolerance_m = level_tolerance_m
        self._trunks: dict[CrawlStance, np.ndarray] = {}  # stance -> its trunk (see _stance_trunk)
        self._heading_rad = heading_rad  # of the plan's trunk
        self._measured_heading_rad = heading_rad  # low-passed IMU heading
        self._turn_rad: tuple[float, float] | None = None  # the plan's heading from, to over the shift under way
        self._pace_mps = speed_mps if speed_mps > 0 else self.max_speed_mps / 2  # of the phase timing
        self._weight_n = robot.skeleton.getMass() * GRAVITY_MPS2
        heading = rotation_z(heading_rad)
        self._cog_offset_m = heading @ stance_cog_offset_m(start)  # COG minus pelvis, of the model in the target pose
        self._model = build_robot()  # the body model, posed in the joint targets (as a robot's encoders report)
        self._ends = {limb: self.origin_m + heading @ end for limb, end in start.limb_ends_m().items()}
        self._sole_stance = dict.fromkeys(SIDES, start)  # side -> the stance whose place that sole stands in
        self._sole_yaw_rad = dict.fromkeys(SIDES, start.sole_yaw_rad)
        self._pelvis_m = self.origin_m + heading @ [start.pelvis_m[0], 0.0, start.pelvis_m[1]]
        self._ground_z_m = self.origin_m[2]  # of the body: the limb-height plane under the pelvis
        self._ground_slope = 0.0  # of that plane along the heading
        self._loads_n = dict.fromkeys(LIMBS, 0.0)
        self._phase = len(CYCLE) - 1  # index into CYCLE: the crawl starts with a COG shift
        self._step_index = 0
        self._move: dict | None = None  # the limb move under way
        self._shift: tuple[np.ndarray, np.ndarray] | None = None
        self._closing = False  # the coming moves close the stagger, to stand
        self._to_stand = False  # the shift under way ends in STANDING
        self._standing = False
        self._previous: tuple[float, np.ndarray] | None = None
        self.set_speed(speed_mps)
        self._start_shift(0.0)

    @classmethod
    def from_robot(cls, robot: Robot, **kwargs) -> CrawlWalker:
        """A walker whose ``origin_m`` is the middle of the robot's two soles now, at their bottom's height,
        and whose ``heading_rad`` is the soles' (the mean of their forward axes).

        For taking over from a transition that ends in the crawl stance:
        the plan then starts where the robot stands, without a jump.
        """
        transforms = [sole.getWorldTransform() for sole in robot.soles.values()]
        bottoms = [t.multiply([0.0, 0.0, BOTTOM_Z_M["sole"]]) for t in transforms]
        forward = sum(t.rotation()[:, 0] for t in transforms)
        return cls(robot, origin_m=np.mean(bottoms, axis=0), heading_rad=float(np.arctan2(forward[1], forward[0])),
                   **kwargs)

    # --- interface -----------------------------------------------------------------------------
    @staticmethod
    def step_length_m(speed_mps: float) -> float:
        """How far [m] the robot advances between two decision points (COG shifts) at ``speed_mps``.

        Half the default stride at any speed that crawls (the speed sets the
        time between them), 0 standing.
        """
        return CrawlWalker.STRIDE_M / 2 if speed_mps > 0 else 0.0

    @property
    def step_period_s(self) -> float:
        """Time [s] between two decision points at the current pace (half a cycle)."""
        return self.stride_m / (2 * self._pace())

    def set_speed(self, speed_mps: float) -> None:
        """The average speed [m/s] from the next phase on; 0 finishes the cycle into :data:`STANDING`.

        Given during a COG shift, a stop (or a restart before the stop's
        last shift ends) re-plans that shift from where the COG is.
        """
        if not (math.isfinite(speed_mps) and 0 <= speed_mps <= self.max_speed_mps):
            raise ValueError(f"speed_mps: must be in [0, {self.max_speed_mps:g}] m/s, got {speed_mps!r}")
        self.speed_mps = float(speed_mps)
        if speed_mps > 0:
            self._pace_mps = self.speed_mps
        stopping = speed_mps == 0
        if self._shift is not None and self._previous is not None and stopping != self._closing:
            self._start_shift(self._previous[0])

    def change_stance(self, stance: CrawlStance) -> None:
        """Crawl in ``stance`` from the next COG shift on.

        Each sole, in its next move, goes to its place in ``stance`` (its
        side offset and toe angle; its distance behind the hands, which keep
        their gait) and the trunk's height and pitches follow the soles, half
        per sole. A stop (:meth:`set_speed` 0) given with it stands in
        ``stance``; while that stop waits for level ground, the crawl goes on
        in the stance it has.
        """
        self._next_stance = stance

    @property
    def stance_asked(self) -> CrawlStance:
        """The stance the crawl has been asked to move in: :attr:`stance`, or the one :meth:`change_stance` gave."""
        return self._next_stance or self.stance

    def initial_positions(self, ground_z_m: float = 0.0) -> np.ndarray:
        """Generalised positions of the start stance (pelvis free joint included), ground at ``ground_z_m``."""
        return stance_positions(self.robot, self.start_stance,
                                self.origin_m + [0.0, 0.0, ground_z_m - self.origin_m[2]], self._heading_rad)

    def limb_loads_n(self) -> dict[str, float]:
        """The filtered normal force [N] on each limb (:data:`LIMBS`), as the load control sees it."""
        return dict(self._loads_n)

    def targets(self, time_s: float, tilt_rad=(0.0, 0.0)):
        """(joint targets [rad], joint rates [rad/s], reference) at ``time_s``.

        ``tilt_rad`` is the torso's measured (pitch, roll) from the IMU; the
        attitude control takes the pitch from it and the roll from
        :func:`torso_side_roll_rad`, which a turn of the body does not fake.
        """
        dt_s = time_s - self._previous[0] if self._previous is not None else 0.0
        self._read_loads(dt_s)
        self._measure_heading(dt_s)
        self._advance(time_s)
        u = (time_s - self._phase_start_s) / self._phase_duration_s
        phase = STANDING if self._standing else CYCLE[self._phase]
        cog_xy, cog_acceleration = self._cog_plan(u)
        swing = self._move["limb"] if self._move is not None else None
        if swing is not None and not self._move["landed"]:
            self._ends[swing] = self._swing_position(time_s, u)
        unload = self._move["limb"] if self._move is not None and u < _UNLOAD else None
        stance = frozenset(LIMBS) if swing is None or u < _UNLOAD or self._move["landed"] else frozenset(
            set(LIMBS) - {swing})
        pelvis_height_m, pelvis_pitch, lumbar_pitch, *shoulder_yaws = self._trunk(u)
        pitch = pelvis_pitch - math.atan(self._ground_slope)
        torso_tilt = pitch + lumbar_pitch
        height_m = pelvis_height_m + self._cog_offset_m[2]
        zmp_xy = cog_xy - cog_acceleration * height_m / GRAVITY_MPS2
        if dt_s > 0:
            if len(stance) == 4:
                self._control_loads(dt_s, unload, min(u / _UNLOAD, 1.0) if unload else 0.0)
            self._control_attitude(dt_s, tilt_rad, torso_tilt, stance)
        self._follow_ground(dt_s)
        pelvis = np.array([*(cog_xy - self._cog_offset_m[:2]),
                           self._ground_z_m + pelvis_height_m])
        targets = whole_body_targets(self.robot, pelvis, pitch, lumbar_pitch, self._ends,
                                     sole_yaw_rad=self._sole_yaw_rad, heading_rad=self._heading_rad,
                                     shoulder_yaw_rad=dict(zip(SIDES, shoulder_yaws)))
        self._update_cog_model(pelvis, pitch, targets)
        rates = np.zeros_like(targets)
        if dt_s > 0:
            rates = (targets - self._previous[1]) / dt_s
        self._previous = (time_s, targets)
        cog = np.append(cog_xy, self._ground_z_m + height_m)
        zmp = np.append(zmp_xy, self._ground_z_m)
        soles = {side: self._ends[f"{side}_rear"].copy() for side in SIDES}
        return targets, rates, CrawlReference(time_s, phase, self._step_index, stance, swing, cog, zmp, torso_tilt,
                                              soles)

    # --- phases --------------------------------------------------------------------------------
    def _advance(self, time_s: float) -> None:
        """Start the next phase once this one's time is up (and a moving limb has landed)."""
        if self._standing:
            if self.speed_mps > 0:
                self._standing = False
                self._start_shift(time_s)
            return
        if time_s < self._phase_start_s + self._phase_duration_s:
            return
        if self._move is not None and not self._move["landed"]:
            return
        if self._shift is not None:
            self._cog_plan(1.0)  # the body where the shift ends
            self._shift = None
            if self._to_stand:
                self._standing = True
                return
        self._phase = (self._phase + 1) % len(CYCLE)
        if CYCLE[self._phase] == SHIFT_COG:
            self._move = None
            self._start_shift(time_s)
            return
        self._step_index += 1
        limb = CYCLE[self._phase].removeprefix("move_")
        start = self._ends[limb].copy()
        self._move = {"limb": limb, "start": start, "target": self._move_target(limb), "stance": self.stance,
                      "landed": False}
        self._phase_start_s = time_s
        self._phase_duration_s = _MOVE_SHARE * self.stride_m / self._pace()
        side, kind = limb.split("_")
        if kind == "rear" and self._move["stance"] != self._sole_stance[side]:
            self._phase_duration_s = max(self._phase_duration_s, self.stance_change_move_s)

    def _start_shift(self, time_s: float) -> None:
        """Plan the COG shift that starts at ``time_s`` (``self._phase`` is a shift): see :meth:`_shift_target`."""
        level = self._on_level_ground()
        if self._next_stance is not None and (self.speed_mps > 0 or level):
            self.stance, self._next_stance = self._next_stance, None
        self._closing = self.speed_mps == 0 and level
        self._to_stand = self._closing and self._in_nominal_stance()
        self._reanchor()
        turn = min(max(self.course_heading_rad - self._heading_rad, -self.max_turn_rad), self.max_turn_rad)
        self._turn_rad = (self._heading_rad, self._heading_rad + turn)
        self._shift = (self._cog_now(), self._shift_target())
        self._phase_start_s = time_s
        self._phase_duration_s = _SHIFT_SHARE * self.stride_m / self._pace()

    def _pace(self) -> float:
        """The speed [m/s] that times the phases: the commanded pace, at most ``stance_change_pace_mps`` until
        both soles stand in :attr:`stance`."""
        if all(stance == self.stance for stance in self._sole_stance.values()):
            return self._pace_mps
        return min(self._pace_mps, self.stance_change_pace_mps)

    def _on_level_ground(self) -> bool:
        """True when the four limbs stand within ``level_tolerance_m`` of one height (as they found the ground)."""
        heights = [end[2] for end in self._ends.values()]
        return max(heights) - min(heights) <= self.level_tolerance_m

    def _in_nominal_stance(self) -> bool:
        """True when the soles stand in :attr:`stance` and each limb beside its partner (within a millimetre)."""
        ends = self._in_heading_frame()
        return all(stance == self.stance for stance in self._sole_stance.values()) and all(
            abs(ends[f"left_{kind}"][0] - ends[f"right_{kind}"][0]) < 1e-3 for kind in ("rear", "front"))

    def _move_target(self, limb: str) -> np.ndarray:
        """Where ``limb`` is carried (x, y): half a stride ahead of its partner, or beside it when closing to stand.

        A sole goes to its place in :attr:`stance`: its side offset from the
        hands' middle, and as far behind the hands as that stance has it.
        Ahead and beside are along the trunk's heading.
        """
        ends = self._in_heading_frame()
        side, kind = limb.split("_")
        other = "right" if side == "left" else "left"
        x = ends[f"{other}_{kind}"][0] + (0.0 if self._closing else self.stride_m / 2)
        y = ends[limb][1]
        if kind != "rear" or self._sole_stance[side] == self.stance:
            x = max(x, ends[limb][0])  # no step back, but to a place in another stance
        if kind == "rear":
            x += self._sole_stance[other].hand_x_m - self.stance.hand_x_m
            middle_y = (ends["left_front"][1] + ends["right_front"][1]) / 2
            y = middle_y + (self.stance.sole_y_m if side == "left" else -self.stance.sole_y_m)
        return _rotate_xy(np.array([x, y]), self._heading_rad)

    def _shift_target(self) -> np.ndarray:
        """Where the COG (x, y) goes in the shift planned now.

        Standing: the middle of the four limbs. Otherwise the centroid of the
        limbs as they will stand half-way through the coming moves (each of
        the two moving limbs half-way to its target), moved ``cog_ahead_m``
        forward and ``sway_m`` towards the side that stays down.
        """
        ends = {limb: end[:2].copy() for limb, end in self._ends.items()}
        if self._to_stand:
            return np.mean(list(ends.values()), axis=0)
        side = CYCLE[(self._phase + 1) % len(CYCLE)].removeprefix("move_").split("_")[0]
        for limb in ends:
            if limb.startswith(side):
                ends[limb] += (self._move_target(limb) - ends[limb]) / 2
        offset = np.array([self.cog_ahead_m, -self.sway_m if side == "left" else self.sway_m])
        return np.mean(list(ends.values()), axis=0) + _rotate_xy(offset, self._heading_rad)

    def _cog_now(self) -> np.ndarray:
        """The planned COG (x, y) where the body stands between shifts."""
        return self._pelvis_m[:2] + self._cog_offset_m[:2]

    def _cog_plan(self, u: float) -> tuple[np.ndarray, np.ndarray]:
        """Planned COG (x, y) and its acceleration at fraction ``u`` of the phase."""
        if self._shift is None:
            return self._cog_now(), np.zeros(2)
        start, end = self._shift
        self._heading_rad = self._turn_rad[0] + _smooth(u) * (self._turn_rad[1] - self._turn_rad[0])
        cog = start + _smooth(u) * (end - start)
        self._pelvis_m[:2] = cog - self._cog_offset_m[:2]
        acceleration = _smooth_acceleration(u) * (end - start) / self._phase_duration_s**2
        return cog, acceleration

    def _swing_position(self, time_s: float, u: float) -> np.ndarray:
        """The moving limb's end: unload, lift, carry forward (a sole turning its toes), lower, then feel for the ground."""
        move = self._move
        start = move["start"]
        rise = _smooth((u - _UNLOAD) / _LIFT) - _smooth((u - _UNLOAD - _LIFT - _CARRY) / (1 - _UNLOAD - _LIFT - _CARRY))
        overtime_s = max(time_s - self._phase_start_s - self._phase_duration_s, 0.0)
        z = start[2] + self.clearance_m * rise - self.search_speed_mps * overtime_s
        carried = _carried(u)
        xy = start[:2] + carried * (move["target"] - start[:2])
        side, kind = move["limb"].split("_")
        if kind == "rear":  # toes turn out as the sole rises (the knee is out before it is carried), in as it is carried
            yaw_from, yaw_to = self._sole_stance[side].sole_yaw_rad, move["stance"].sole_yaw_rad
            turned = _smooth((u - _UNLOAD) / _LIFT) if abs(yaw_to) > abs(yaw_from) else carried
            self._sole_yaw_rad[side] = yaw_from + turned * (yaw_to - yaw_from)
        lowering = u > _UNLOAD + _LIFT + _CARRY
        # the filtered load: a lifted sole's sensor also reads its own inertia, in spikes when its leg knocks the trunk
        if lowering and (self._loads_n[move["limb"]] >= self.touch_force_n or z <= start[2] - self.search_depth_m):
            move["landed"] = True
            if kind == "rear":
                self._sole_stance[side] = move["stance"]
        return np.array([*xy, z])

    def _trunk(self, u: float) -> np.ndarray:
        """The mean of the soles' stances' trunks (see :meth:`_stance_trunk`).

        A sole carried to its place in another stance takes its share there
        as it is carried (fraction ``u`` of its move).
        """
        shares = []
        for side in SIDES:
            share = self._stance_trunk(self._sole_stance[side])
            move = self._move
            if move is not None and move["limb"] == f"{side}_rear" and move["stance"] != self._sole_stance[side]:
                share = share + _carried(u) * (self._stance_trunk(move["stance"]) - share)
            shares.append(share)
        return np.mean(shares, axis=0)

    def _stance_trunk(self, stance: CrawlStance) -> np.ndarray:
        """(pelvis height [m], pelvis pitch [rad], lumbar pitch [rad], left and right shoulder yaw [rad]) of
        ``stance``: the shoulder yaws that level the hands in its nominal pose (see "Hands" above)."""
        if stance not in self._trunks:
            q = stance_positions(self._model, stance)
            yaws = [q[self._model.dof[f"{side}_shoulder_yaw"]] for side in SIDES]
            self._trunks[stance] = np.array([stance.pelvis_m[1], stance.pelvis_pitch_rad, stance.lumbar_pitch_rad,
                                             *yaws])
        return self._trunks[stance]

    # --- sensing and control -------------------------------------------------------------------
    def _update_cog_model(self, pelvis_m: np.ndarray, pitch_rad: float, targets: np.ndarray) -> None:
        """The COG's offset from the pelvis in the pose just commanded, for the next pelvis placement.

        The limbs stay on the ground while the pelvis moves, so the COG
        moves less than the pelvis (about 0.7 of a sideways sway): a fixed
        offset would leave the real COG centimetres short of the plan.
        """
        self._model.skeleton.setPositions(_generalised_positions(self._model, targets, pelvis_m, pitch_rad,
                                                                 self._heading_rad))
        self._cog_offset_m = self._model.skeleton.getCOM() - pelvis_m

    def _read_loads(self, dt_s: float) -> None:
        measured = limb_normal_forces_n(self.robot)
        blend = min(dt_s / self.force_filter_s, 1.0) if dt_s > 0 else 1.0
        for limb in LIMBS:
            self._loads_n[limb] += blend * (measured[limb] - self._loads_n[limb])

    def _measured_cop(self) -> np.ndarray | None:
        """The limb loads' centre (x, y) at the planned limb ends, which the load plan keeps; None off the ground."""
        loads = np.array([self._loads_n[limb] for limb in LIMBS])
        if loads.sum() < self._weight_n / 2:
            return None
        return loads @ np.array([self._ends[limb][:2] for limb in LIMBS]) / loads.sum()

    def _control_loads(self, dt_s: float, lifting: str | None, unload_share: float) -> None:
        """Twist the four limb heights toward the planned load distribution (see the module docstring)."""
        centre = self._measured_cop()
        if self.force_gain_m_per_n_s <= 0 or centre is None:  # not standing on its limbs: nothing to distribute
            return
        loads = np.array([self._loads_n[limb] for limb in LIMBS])
        points = np.array([self._ends[limb][:2] for limb in LIMBS])
        even, unloaded, twist = _load_plans(points, loads.sum(), centre, LIMBS.index(lifting) if lifting else None)
        planned = even if unloaded is None else even + unload_share * (unloaded - even)
        push = self.force_gain_m_per_n_s * dt_s * float(twist @ (planned - loads))
        for limb, component in zip(LIMBS, twist):
            self._ends[limb][2] -= push * component

    def _control_attitude(self, dt_s: float, tilt_rad, torso_tilt_rad: float, stance: frozenset) -> None:
        """Tilt the supporting limbs' heights so that the measured torso (pitch, roll) goes to (planned, 0).

        A limb end at (x, y) from the stance's middle rises by roll * y - pitch * x
        when the body rolls and pitches on the ground; the planned heights take
        that up, so the body levels (see the module docstring).
        """
        if not math.isfinite(self.attitude_return_s):
            return
        pitch_error, roll_error = tilt_rad[0] - torso_tilt_rad, torso_side_roll_rad(self.robot)
        supporting = [limb for limb in LIMBS if limb in stance]  # a fixed order: sums must not vary with the hash seed
        middle = np.mean([self._ends[limb][:2] for limb in supporting], axis=0)
        blend = dt_s / self.attitude_return_s
        for limb in supporting:
            x, y = _rotate_xy(self._ends[limb][:2] - middle, -self._heading_rad)
            self._ends[limb][2] += blend * (roll_error * y - pitch_error * x)

    def _follow_ground(self, dt_s: float) -> None:
        """Low-pass the body's ground height and slope toward the plane through the four limb heights."""
        heights = {limb: (self._move["start"][2] if self._move and limb == self._move["limb"] and
                          not self._move["landed"] else end[2]) for limb, end in self._ends.items()}
        ends = self._in_heading_frame()
        a = np.array([[1.0, *ends[limb]] for limb in LIMBS])
        level, slope, _ = np.linalg.lstsq(a, np.array([heights[limb] for limb in LIMBS]), rcond=None)[0]
        pelvis_x = _rotate_xy(self._pelvis_m[:2], -self._heading_rad)[0]
        blend = min(dt_s / self.body_filter_s, 1.0) if dt_s > 0 else 0.0
        self._ground_z_m += blend * (level + slope * pelvis_x - self._ground_z_m)
        self._ground_slope += blend * (slope - self._ground_slope)

    # --- heading ---------------------------------------------------------------------------------
    def _measure_heading(self, dt_s: float) -> None:
        """Low-pass the IMU's heading (unwrapped onto the plan's)."""
        measured = torso_heading_rad(self.robot)
        measured += 2 * math.pi * round((self._measured_heading_rad - measured) / (2 * math.pi))
        blend = min(dt_s / self.heading_filter_s, 1.0) if dt_s > 0 else 1.0
        self._measured_heading_rad += blend * (measured - self._measured_heading_rad)

    def _reanchor(self) -> None:
        """Turn the whole plan about the limbs' centroid onto the measured heading.

        Limbs that slip turn the real body away from the plan; a rigid turn
        of all of the plan changes no joint angle, so it moves nothing, but
        the plan's heading is then the real one again, and the limbs step
        along it (see "Heading" above).
        """
        turn = self._measured_heading_rad - self._heading_rad
        rotation = rotation_z(turn)
        pivot = np.mean([end for end in self._ends.values()], axis=0)
        for limb, end in self._ends.items():
            self._ends[limb] = pivot + rotation @ (end - pivot)
        self._pelvis_m = pivot + rotation @ (self._pelvis_m - pivot)
        self._cog_offset_m = rotation @ self._cog_offset_m
        self._heading_rad += turn

    def _in_heading_frame(self) -> dict[str, np.ndarray]:
        """The limb ends (x, y) turned into the frame of the plan's heading."""
        return {limb: _rotate_xy(end[:2], -self._heading_rad) for limb, end in self._ends.items()}


def _rotate_xy(xy: np.ndarray, angle_rad: float) -> np.ndarray:
    """``xy`` turned by ``angle_rad`` about the vertical."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([c * xy[0] - s * xy[1], s * xy[0] + c * xy[1]])
