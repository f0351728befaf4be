"""The crawl walker: the phases of the cycle and their plans, with the feedback loops of :mod:`.controllers`.

:class:`CrawlWalker` has the interface of the biped's walker (``targets``,
``set_speed``, ``initial_positions``, ``from_robot``): every controller
period it reads the force sensors and the IMU, moves on to the next phase
when this one is done, plans the COG, the swinging limb and the trunk, lets
the controllers correct the planned limb heights, and solves the whole body
for servo targets (:mod:`.stance`). docs/simulation.md (*The quadruped
crawl*) explains the gait and the measurements behind its choices.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robot.estimation.attitude import GRAVITY_MPS2
from robot.gait.crawl.controllers import (
    AttitudeControl,
    GroundFollower,
    HeadingControl,
    LoadControl,
    TouchDown,
    turned_plan,
)
from robot.gait.crawl.footholds import EdgeMap, clear_of_edges, footprint_half_length_m
from robot.gait.crawl.phases import (
    CYCLE,
    MOVE_SHARE,
    SHIFT_COG,
    SHIFT_SHARE,
    STANDING,
    UNLOAD,
    carried,
    lifted,
    lowered,
    lowering,
    rise_acceleration,
    smooth,
    smooth_acceleration,
)
from robot.gait.crawl.stance import (
    LIMB_ENDS,
    LIMBS,
    BodyModel,
    CrawlStance,
    rotate_xy,
    stance_cog_offset_m,
    stance_positions,
    whole_body_targets,
)
from robot.gait.kinematics import rotation_z
from robot.sim import body_spec
from robot.sim.body import SIDES, Robot
from robot.sim.laser import Scan, step_edges_x_m


@dataclass(frozen=True)
class CrawlReference:
    """What the crawl plans at one instant (the counterpart of the biped's ``WalkReference``).

    Parameters
    ----------
    time_s : float
    phase : str
        One of :data:`~robot.gait.crawl.phases.CYCLE` or :data:`~robot.gait.crawl.phases.STANDING`.
    step_index : int
        Counts limb moves.
    stance : frozenset
        The supporting limbs.
    swing : str or None
        The moving limb.
    cog_position_m, zmp_m : numpy.ndarray
        The planned COG and ZMP [m].
    torso_tilt_rad : float
        The planned angle between the torso's up axis and vertical (about
        1.05 rad, 1.25 in the splayed stance, more on a downhill plane),
        against which a fall detector judges the real tilt.
    soles_m : dict
        Side -> planned bottom centre of that sole [m] (the frame x1 and x2 are measured in).
    """

    time_s: float
    phase: str
    step_index: int
    stance: frozenset
    swing: str | None
    cog_position_m: np.ndarray
    zmp_m: np.ndarray
    torso_tilt_rad: float
    soles_m: dict

    @property
    def is_double_support(self) -> bool:
        """True during a COG shift or standing: all four limbs down, a decision point of the locomotion layer."""
        return self.phase in (SHIFT_COG, STANDING)


@dataclass
class _Move:
    """A limb move under way: which limb, from where to where (x, y), into which stance, and whether it landed."""

    limb: str
    start: np.ndarray
    target: np.ndarray
    stance: CrawlStance
    landed: bool = False

    @property
    def side(self) -> str:
        return self.limb.split("_")[0]

    @property
    def is_sole(self) -> bool:
        return self.limb.endswith("_rear")


class CrawlWalker:
    """Joint targets for the intermittent crawl, in the interface of ``BipedWalker``.

    Frames: the plan's x is forward, y left, z up, in the world's frame.

    Parameters
    ----------
    robot : Robot
    speed_mps : float
        Average forward speed, in [0, :attr:`max_speed_mps`]; a cycle lasts
        its stride / speed (see ``min_cycle_s``). 0 stands (see :meth:`set_speed`).
    stride_m : float
        How far every limb, and the body, move per cycle at paces up to
        ``stride_m / min_cycle_s`` (the first side half as far after
        standing, to stagger the sides).
    min_cycle_s : float
        The shortest cycle: faster than ``stride_m / min_cycle_s`` the stride
        grows with the pace instead of the phases shortening. A COG shift is a
        minimum-jerk move of about 0.13 m (sway from one side to the other,
        and half a stride forward) over a fifth of the cycle, so its planned
        ZMP swings out by 5.77 x 0.13 m x the COG height (0.40 m) over g and
        the shift's time squared: 5 cm in a 4 s cycle, 11 cm in 2.7 s (0.0375
        m/s on the default stride), near the four limbs' edges.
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
        100 N error between the diagonals is about halved within 0.2 s
        (:class:`~robot.gait.crawl.controllers.LoadControl`).
    force_filter_s : float
        Low-pass time constant of the measured limb loads, which chatter
        from one physics step to the next on rigid contacts.
    touch_force_n : float
        A lowering limb has landed once its load reaches this
        (:class:`~robot.gait.crawl.controllers.TouchDown`).
    search_speed_mps, search_depth_m : float
        How fast a limb that has not yet landed keeps lowering, and how far
        below its lift-off height it gives up (and stands where it is).
    body_filter_s : float
        Time constant with which the body's height and pitch follow the
        plane through the limb heights (:class:`~robot.gait.crawl.controllers.GroundFollower`).
    attitude_return_s : float
        Time constant with which the limb heights tilt the trunk back to the
        planned pitch and roll, from the measured ones (inf turns it off;
        :class:`~robot.gait.crawl.controllers.AttitudeControl`).
    heading_rad : float
        The direction the plan faces at the start (about the vertical, from
        the world's x); ``start_stance`` is laid out along it from ``origin_m``.
    course_heading_rad : float
        The direction to crawl in: at every COG shift the trunk turns
        towards it over its limbs, by at most ``max_turn_rad``, and the limbs
        step along the trunk's heading (:class:`~robot.gait.crawl.controllers.HeadingControl`).
    max_turn_rad : float
        The largest such turn per COG shift.
    heading_filter_s : float
        Time constant of the low-pass on the IMU's heading.
    stance_change_move_s, stance_change_pace_mps : float
        The shortest time a sole's move to its place in another stance
        takes (its toes turn 1.3 rad in a fifth to a third of the move, and
        the hip's servos turn at most 6 rad/s), and the fastest pace of the
        phases until both soles stand in the new stance: faster, a thigh
        met the torso in 1 of 6 trials.
    level_tolerance_m : float
        A stop waits until the four limbs stand within this of one height:
        the transitions that follow a stop need level ground.
    edge_margin_m, max_extension_m : float
        A limb lands with its footprint at least ``edge_margin_m`` from every
        step edge the laser has shown it (:meth:`see`), its step lengthened
        by at most ``max_extension_m`` or shortened, whichever is nearer
        (:func:`~robot.gait.crawl.footholds.clear_of_edges`). The margin
        covers the edge's error in a scan (about 1 cm, 3.5 cm at worst at the
        crawl's head height: docs/simulation.md).
    """

    #: The default stride [m]; a decision point comes every half stride.
    STRIDE_M = 0.10
    #: The default shortest cycle [s]: the default stride at 0.025 m/s.
    MIN_CYCLE_S = 4.0
    #: The highest speed [m/s] the crawl takes (the locomotion layer commands up to 0.0375 m/s).
    max_speed_mps = 0.05

    def __init__(self, robot: Robot, speed_mps: float = 0.025, stride_m: float = STRIDE_M,
                 min_cycle_s: float = MIN_CYCLE_S, clearance_m: float = 0.07,
                 sway_m: float = 0.06, cog_ahead_m: float = -0.03, stance: CrawlStance = CrawlStance(),
                 start_stance: CrawlStance | None = None, origin_m=(0.0, 0.0, 0.0),
                 force_gain_m_per_n_s: float = 5e-5, force_filter_s: float = 0.02, touch_force_n: float = 15.0,
                 search_speed_mps: float = 0.05, search_depth_m: float = 0.08, body_filter_s: float = 0.5,
                 attitude_return_s: float = 5.0, heading_rad: float = 0.0, course_heading_rad: float = 0.0,
                 max_turn_rad: float = 0.05, heading_filter_s: float = 1.0, stance_change_move_s: float = 1.5,
                 stance_change_pace_mps: float = 0.025, level_tolerance_m: float = 0.015,
                 edge_margin_m: float = 0.02, max_extension_m: float = 0.04):
        self.robot = robot
        self.stride_m = stride_m
        self.min_cycle_s = min_cycle_s
        self.clearance_m = clearance_m
        self.sway_m = sway_m
        self.cog_ahead_m = cog_ahead_m
        self.stance = stance
        self._next_stance: CrawlStance | None = None  # asked for by change_stance, from the next COG shift
        self.start_stance = start = stance if start_stance is None else start_stance
        self.origin_m = np.asarray(origin_m, dtype=float)
        self.stance_change_move_s, self.stance_change_pace_mps = stance_change_move_s, stance_change_pace_mps
        self.level_tolerance_m = level_tolerance_m
        self.edge_margin_m, self.max_extension_m = edge_margin_m, max_extension_m
        self.edges = EdgeMap()  #: the step edges the laser has shown
        # the feedback loops (robot.gait.crawl.controllers)
        self.loads = LoadControl(force_gain_m_per_n_s, force_filter_s, robot.skeleton.getMass() * GRAVITY_MPS2)
        self.attitude = AttitudeControl(attitude_return_s)
        self.ground = GroundFollower(body_filter_s, self.origin_m[2])
        self.heading = HeadingControl(heading_filter_s, heading_rad, course_heading_rad, max_turn_rad)
        self.touch_down = TouchDown(touch_force_n, search_speed_mps, search_depth_m)
        #: limb -> the mass below its force sensor [kg]: the limb end and its pads
        ends = robot.limb_ends()
        self._sensed_mass_kg = {limb: ends[end].getMass() + sum(pad.getMass() for pad in robot.pads[end])
                                for limb, end in LIMB_ENDS.items()}
        self._swing_inertia_n: dict[str, float] = {}  # the moving limb's sensor's inertial reading, as planned
        self._heading_rad = heading_rad  # of the plan's trunk
        self._turn_rad: tuple[float, float] | None = None  # the plan's heading from, to over the shift under way
        self._pace_mps = speed_mps if speed_mps > 0 else self.max_speed_mps / 2  # of the phase timing
        heading = rotation_z(heading_rad)
        self._cog_offset_m = heading @ stance_cog_offset_m(start)  # COG minus pelvis, of the model in the target pose
        self._body = BodyModel()  # posed in the joint targets: the COG it predicts, the trunk of each stance
        self._ends = {limb: self.origin_m + heading @ end for limb, end in start.limb_ends_m().items()}
        #: limb -> how far [m, along the heading] its foothold was moved off an edge: the next move of its partner
        #: steps from where the limb would have stood
        self._foothold_shift_m = dict.fromkeys(LIMBS, 0.0)
        self._sole_stance = dict.fromkeys(SIDES, start)  # side -> the stance whose place that sole stands in
        self._sole_yaw_rad = dict.fromkeys(SIDES, start.sole_yaw_rad)
        self._pelvis_m = self.origin_m + heading @ [start.pelvis_m[0], 0.0, start.pelvis_m[1]]
        self._phase = len(CYCLE) - 1  # index into CYCLE: the crawl starts with a COG shift
        self._step_index = 0
        self._move: _Move | None = None  # the limb move under way
        self._shift: tuple[np.ndarray, np.ndarray] | None = None
        self._closing = False  # the coming moves close the stagger, to stand
        self._to_stand = False  # the shift under way ends in STANDING
        self._standing = False
        self._previous: tuple[float, np.ndarray] | None = None
        self.set_speed(speed_mps)
        self._start_shift(0.0)

    @classmethod
    def from_robot(cls, robot: Robot, sensed, **kwargs) -> CrawlWalker:
        """A walker that starts where the robot senses it stands: for taking over from a transition, without a jump.

        Its ``origin_m`` is the middle of the two soles' bottoms as the
        estimate has them now, and its ``heading_rad`` the soles' (the mean
        of their forward axes), in the estimate's odometry frame.

        Parameters
        ----------
        robot : Robot
            The body model (names and joints; not the simulated robot).
        sensed : robot.estimation.state.StateEstimator
            What the robot senses.
        **kwargs
            The other parameters of :class:`CrawlWalker`.

        Returns
        -------
        CrawlWalker
        """
        bottoms, rotations = sensed.limb_bottoms_m(), sensed.limb_rotations()
        soles = [f"{side}_sole" for side in SIDES]
        forward = sum(rotations[sole][:, 0] for sole in soles)
        return cls(robot, origin_m=np.mean([bottoms[sole] for sole in soles], axis=0),
                   heading_rad=float(np.arctan2(forward[1], forward[0])), **kwargs)

    # --- interface -----------------------------------------------------------------------------
    @staticmethod
    def step_length_m(speed_mps: float) -> float:
        """How far [m] the robot advances between two decision points (COG shifts) at ``speed_mps``.

        Half the default stride (the speed sets the time between them), or
        half of what the default shortest cycle covers at a faster speed; 0 standing.
        """
        return _stride_m(CrawlWalker.STRIDE_M, CrawlWalker.MIN_CYCLE_S, speed_mps) / 2 if speed_mps > 0 else 0.0

    @property
    def step_period_s(self) -> float:
        """Time [s] between two decision points at the current pace (half a cycle)."""
        return self._cycle_s() / 2

    def set_speed(self, speed_mps: float) -> None:
        """The average speed [m/s] from the next phase on; 0 finishes the cycle into :data:`STANDING`.

        A stop waits for level ground under the four limbs (a sole on a
        step's edge tipped a transition over), then the moves of the cycle
        under way close the stagger between the sides and a last shift
        brings the COG to the middle of the four limbs. Given during a COG
        shift, a stop (or a restart before the stop's last shift ends)
        re-plans that shift from where the COG is.

        Raises
        ------
        ValueError
            A speed outside [0, :attr:`max_speed_mps`].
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

    def see(self, scan: Scan) -> None:
        """Take the step edges of a laser scan for the footholds to come: they replace the edges of the ground
        it covers (:class:`~robot.gait.crawl.footholds.EdgeMap`).

        Parameters
        ----------
        scan : robot.sim.laser.Scan
            Placed in the estimate's frame, the plan's.
        """
        hits_x = scan.hits_m[:, 0]
        if hits_x.size:
            self.edges.see(step_edges_x_m(scan), float(hits_x.min()), float(hits_x.max()))

    def initial_positions(self, ground_z_m: float = 0.0) -> np.ndarray:
        """Generalised positions of the start stance (pelvis free joint included), ground at ``ground_z_m`` [m]."""
        return stance_positions(self.robot, self.start_stance,
                                self.origin_m + [0.0, 0.0, ground_z_m - self.origin_m[2]], self._heading_rad)

    def limb_loads_n(self) -> dict[str, float]:
        """The filtered normal force [N] on each limb (:data:`~robot.gait.crawl.stance.LIMBS`), as the load
        control sees it."""
        return dict(self.loads.loads_n)

    def targets(self, time_s: float, sensed):
        """Servo targets at ``time_s``: sense, advance the phase, plan, correct the limb heights, solve the body.

        Parameters
        ----------
        time_s : float
            The walker's clock [s], from its start.
        sensed : robot.estimation.state.StateEstimator
            What the robot senses: the limb loads, the heading, and the
            torso's pitch (of its up axis) and side roll (of its left axis,
            which a turn of the body does not fake) for the attitude control.

        Returns
        -------
        tuple
            (joint targets [rad], joint rates [rad/s], :class:`CrawlReference`).
        """
        dt_s = time_s - self._previous[0] if self._previous is not None else 0.0
        self.loads.read(sensed, dt_s, self._swing_inertia_n)  # the inertia planned a period ago: the servo lags
        self._swing_inertia_n = {}  # until the swing plans it again
        self.heading.measure(sensed.heading_rad, dt_s)
        self._advance(time_s)
        u = (time_s - self._phase_start_s) / self._phase_duration_s
        phase = STANDING if self._standing else CYCLE[self._phase]
        cog_xy, cog_acceleration = self._cog_plan(u)
        swing = self._move.limb if self._move is not None else None
        if swing is not None and not self._move.landed:
            self._ends[swing] = self._swing_position(time_s, u)
        unload = self._move.limb if self._move is not None and u < UNLOAD else None
        stance = frozenset(LIMBS) if swing is None or u < UNLOAD or self._move.landed else frozenset(
            set(LIMBS) - {swing})
        pelvis_height_m, pelvis_pitch, lumbar_pitch, *shoulder_yaws = self._trunk(u)
        pitch = pelvis_pitch - math.atan(self.ground.slope)
        torso_tilt = pitch + lumbar_pitch
        height_m = pelvis_height_m + self._cog_offset_m[2]
        zmp_xy = cog_xy - cog_acceleration * height_m / GRAVITY_MPS2
        if dt_s > 0:
            if len(stance) == 4:
                self.loads.control(self._ends, dt_s, unload, min(u / UNLOAD, 1.0) if unload else 0.0)
            self.attitude.control(self._ends, stance, self._heading_rad, sensed.tilt_rad[0] - torso_tilt,
                                  sensed.side_roll_rad, dt_s)
        self._follow_ground(dt_s)
        pelvis = np.array([*(cog_xy - self._cog_offset_m[:2]), self.ground.ground_z_m + pelvis_height_m])
        targets = whole_body_targets(self.robot, pelvis, pitch, lumbar_pitch, self._ends,
                                     sole_yaw_rad=self._sole_yaw_rad, heading_rad=self._heading_rad,
                                     shoulder_yaw_rad=dict(zip(SIDES, shoulder_yaws)))
        self._cog_offset_m = self._body.cog_offset_m(targets, pelvis, pitch, self._heading_rad)  # for the next pelvis
        rates = np.zeros_like(targets)
        if dt_s > 0:
            rates = (targets - self._previous[1]) / dt_s
        self._previous = (time_s, targets)
        cog = np.append(cog_xy, self.ground.ground_z_m + height_m)
        zmp = np.append(zmp_xy, self.ground.ground_z_m)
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
        if self._move is not None and not self._move.landed:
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
        target, self._foothold_shift_m[limb] = self._move_target(limb)
        self._move = _Move(limb, self._ends[limb].copy(), target, self.stance)
        self._phase_start_s = time_s
        self._phase_duration_s = MOVE_SHARE * self._cycle_s()
        if self._move.is_sole and self._move.stance != self._sole_stance[self._move.side]:
            self._phase_duration_s = max(self._phase_duration_s, self.stance_change_move_s)

    def _start_shift(self, time_s: float) -> None:
        """Plan the COG shift that starts at ``time_s`` (``self._phase`` is a shift): see :meth:`_shift_target`.

        The stance asked for takes over here; a stop closes the stagger only
        on level ground; the plan is re-anchored on the measured heading and
        the trunk turns towards the course's over the shift.
        """
        level = self._on_level_ground()
        if self._next_stance is not None and (self.speed_mps > 0 or level):
            self.stance, self._next_stance = self._next_stance, None
        self._closing = self.speed_mps == 0 and level
        self._to_stand = self._closing and self._in_nominal_stance()
        self._reanchor()
        turn = self.heading.course_turn_rad(self._heading_rad)
        self._turn_rad = (self._heading_rad, self._heading_rad + turn)
        self._shift = (self._cog_now(), self._shift_target())
        self._phase_start_s = time_s
        self._phase_duration_s = SHIFT_SHARE * self._cycle_s()

    def _pace(self) -> float:
        """The speed [m/s] that times the phases: the commanded pace, at most ``stance_change_pace_mps`` until
        both soles stand in :attr:`stance`."""
        if all(stance == self.stance for stance in self._sole_stance.values()):
            return self._pace_mps
        return min(self._pace_mps, self.stance_change_pace_mps)

    def _stride_now_m(self) -> float:
        """The stride [m] at the current pace."""
        return _stride_m(self.stride_m, self.min_cycle_s, self._pace())

    def _cycle_s(self) -> float:
        """How long a cycle lasts at the current pace [s]: its stride over the pace."""
        return self._stride_now_m() / self._pace()

    def _on_level_ground(self) -> bool:
        """True when the four limbs stand within ``level_tolerance_m`` of one height (as they found the ground)."""
        heights = [end[2] for end in self._ends.values()]
        return max(heights) - min(heights) <= self.level_tolerance_m

    def _in_nominal_stance(self) -> bool:
        """True when the soles stand in :attr:`stance` and each limb beside its partner (within a millimetre)."""
        ends = self._in_heading_frame()
        return all(stance == self.stance for stance in self._sole_stance.values()) and all(
            abs(ends[f"left_{kind}"][0] - ends[f"right_{kind}"][0]) < 1e-3 for kind in ("rear", "front"))

    # --- plans ---------------------------------------------------------------------------------
    def _move_target(self, limb: str) -> tuple[np.ndarray, float]:
        """Where ``limb`` is carried (x, y), and how far [m, along the heading] that is from where its partner
        would have it.

        Half a stride ahead of where its partner would stand but for an edge
        (a sole: its place in :attr:`stance`, its side offset from the hands'
        middle and as far behind the hands as that stance has it; it may step
        back to it), moved clear of the edges :meth:`see` found; or, closing
        to stand, beside its partner (which stands clear). Ahead and beside
        are along the trunk's heading.
        """
        ends = self._in_heading_frame()
        side, kind = limb.split("_")
        partner = f"{'right' if side == 'left' else 'left'}_{kind}"
        if self._closing:
            x = ends[partner][0]
        else:
            x = ends[partner][0] - self._foothold_shift_m[partner] + self._stride_now_m() / 2
        y = ends[limb][1]
        if kind != "rear" or self._sole_stance[side] == self.stance:
            x = max(x, ends[limb][0])  # no step back, but to a place in another stance
        if kind == "rear":
            x += self._sole_stance[partner.split("_")[0]].hand_x_m - self.stance.hand_x_m
            middle_y = (ends["left_front"][1] + ends["right_front"][1]) / 2
            y = middle_y + (self.stance.sole_y_m if side == "left" else -self.stance.sole_y_m)
        if self._closing:
            return rotate_xy(np.array([x, y]), self._heading_rad), self._foothold_shift_m[partner]
        shift = self._edge_shift_m(limb, x, y, ends[limb][0]) if self.edges.edges_x_m.size else 0.0
        return rotate_xy(np.array([x + shift, y]), self._heading_rad), shift

    def _edge_shift_m(self, limb: str, x: float, y: float, start_x: float) -> float:
        """How far [m] along the heading the foothold (x, y) in the heading's frame moves clear of the edges.

        The edges are lines across the world's x, the footprint the limb
        end's box turned by its yaw (the trunk's heading, a sole's toes turned
        out).
        """
        if limb.endswith("_rear"):  # the toes turn out: the left sole's yaw up, the right's down
            turn = self.stance.sole_yaw_rad if limb.startswith("left") else -self.stance.sole_yaw_rad
            size, yaw = body_spec.SOLE.size_m, self._heading_rad + turn
        else:
            size, yaw = body_spec.HAND.size_m, self._heading_rad
        cos = math.cos(self._heading_rad)

        def world_x(heading_x):
            return rotate_xy(np.array([heading_x, y]), self._heading_rad)[0]

        cleared = clear_of_edges(world_x(x), world_x(start_x), footprint_half_length_m(size, yaw),
                                 self.edges.edges_x_m, self.edge_margin_m, self.max_extension_m * cos)
        return (cleared - world_x(x)) / cos

    def _shift_target(self) -> np.ndarray:
        """Where the COG (x, y) goes in the shift planned now.

        Standing: the middle of the four limbs. Otherwise the centroid of the
        limbs as they will stand half-way through the coming moves (each of
        the two moving limbs half-way to its target), moved ``cog_ahead_m``
        forward and ``sway_m`` towards the side that stays down: inside both
        triangles of three supporting limbs that follow.
        """
        ends = {limb: end[:2].copy() for limb, end in self._ends.items()}
        if self._to_stand:
            return np.mean(list(ends.values()), axis=0)
        side = CYCLE[(self._phase + 1) % len(CYCLE)].removeprefix("move_").split("_")[0]
        for limb in ends:
            if limb.startswith(side):
                ends[limb] += (self._move_target(limb)[0] - ends[limb]) / 2
        offset = np.array([self.cog_ahead_m, -self.sway_m if side == "left" else self.sway_m])
        return np.mean(list(ends.values()), axis=0) + rotate_xy(offset, self._heading_rad)

    def _cog_now(self) -> np.ndarray:
        """The planned COG (x, y) where the body stands between shifts."""
        return self._pelvis_m[:2] + self._cog_offset_m[:2]

    def _cog_plan(self, u: float) -> tuple[np.ndarray, np.ndarray]:
        """Planned COG (x, y) and its acceleration at fraction ``u`` of the phase; a shift moves the pelvis
        and turns the plan's heading with it."""
        if self._shift is None:
            return self._cog_now(), np.zeros(2)
        start, end = self._shift
        self._heading_rad = self._turn_rad[0] + smooth(u) * (self._turn_rad[1] - self._turn_rad[0])
        cog = start + smooth(u) * (end - start)
        self._pelvis_m[:2] = cog - self._cog_offset_m[:2]
        acceleration = smooth_acceleration(u) * (end - start) / self._phase_duration_s**2
        return cog, acceleration

    def _swing_position(self, time_s: float, u: float) -> np.ndarray:
        """The moving limb's end: unload, lift, carry forward (a sole turning its toes), lower, then feel for the
        ground (:class:`~robot.gait.crawl.controllers.TouchDown`)."""
        move = self._move
        start = move.start
        rise = lifted(u) - lowered(u)
        overtime_s = max(time_s - self._phase_start_s - self._phase_duration_s, 0.0)
        z = start[2] + self.clearance_m * rise - self.touch_down.searched_m(overtime_s)
        down_mps2 = -self.clearance_m * rise_acceleration(u) / self._phase_duration_s**2
        self._swing_inertia_n = {move.limb: self._sensed_mass_kg[move.limb] * max(down_mps2, 0.0)}
        xy = start[:2] + carried(u) * (move.target - start[:2])
        if move.is_sole:  # toes turn out as the sole rises (the knee is out before it is carried), in as it is carried
            yaw_from, yaw_to = self._sole_stance[move.side].sole_yaw_rad, move.stance.sole_yaw_rad
            turned = lifted(u) if abs(yaw_to) > abs(yaw_from) else carried(u)
            self._sole_yaw_rad[move.side] = yaw_from + turned * (yaw_to - yaw_from)
        if lowering(u) and self.touch_down.landed(self.loads.loads_n[move.limb], z, start[2]):
            move.landed = True
            if move.is_sole:
                self._sole_stance[move.side] = move.stance
        return np.array([*xy, z])

    def _trunk(self, u: float) -> np.ndarray:
        """The mean of the soles' stances' trunks (:meth:`~robot.gait.crawl.stance.BodyModel.stance_trunk`).

        A sole carried to its place in another stance takes its share there
        as it is carried (fraction ``u`` of its move).
        """
        shares = []
        for side in SIDES:
            share = self._body.stance_trunk(self._sole_stance[side])
            move = self._move
            if move is not None and move.limb == f"{side}_rear" and move.stance != self._sole_stance[side]:
                share = share + carried(u) * (self._body.stance_trunk(move.stance) - share)
            shares.append(share)
        return np.mean(shares, axis=0)

    # --- the ground and the heading ---------------------------------------------------------------
    def _follow_ground(self, dt_s: float) -> None:
        """The ground follower on the limb heights as found (a limb in the air counts where it lifted off)."""
        move = self._move
        heights = {limb: (move.start[2] if move and limb == move.limb and not move.landed else end[2])
                   for limb, end in self._ends.items()}
        self.ground.follow(self._in_heading_frame(), heights, rotate_xy(self._pelvis_m[:2], -self._heading_rad)[0],
                           dt_s)

    def _reanchor(self) -> None:
        """Turn the whole plan about the limbs' centroid onto the measured heading (see
        :class:`~robot.gait.crawl.controllers.HeadingControl`)."""
        turn = self.heading.measured_rad - self._heading_rad
        self._ends, self._pelvis_m, self._cog_offset_m = turned_plan(self._ends, self._pelvis_m, self._cog_offset_m,
                                                                     turn)
        self._heading_rad += turn

    def _in_heading_frame(self) -> dict[str, np.ndarray]:
        """The limb ends (x, y) turned into the frame of the plan's heading."""
        return {limb: rotate_xy(end[:2], -self._heading_rad) for limb, end in self._ends.items()}


def _stride_m(stride_m: float, min_cycle_s: float, pace_mps: float) -> float:
    """The stride [m] at ``pace_mps``: ``stride_m``, or what ``min_cycle_s`` covers at a faster pace."""
    return max(stride_m, pace_mps * min_cycle_s)
