"""Biped walking pattern from the 3D linear inverted pendulum, planned step by step.

The paper (Section II-B) models biped walking as a 3D linear inverted pendulum
(LIPM) after Kajita et al. [11]: the centre of gravity (COG) moves at a
constant height z_c over a point contact, the ZMP p, so that horizontally

    x'' = (x - p) / Tc**2,    Tc = sqrt(z_c / g),

and, "to realize adjustment of moving speed, trajectory of COG is calculated
sequentially according to the speed". :class:`LipmWalkPlanner` does that: at
the start of every single support it reads the commanded speed, places the
next footstep and writes the COG of the whole step in closed form.

Frames: x forward, y to the left, z up, ground at z = 0; the robot walks
straight along x, so every foot yaw is 0.

Phases
------
``standing`` (both feet side by side, COG at rest between them), ``shift``
(the COG moves onto the first stance foot, the right one), then steps, each a
``single_support`` followed by a ``double_support``; a step commanded with
speed 0 is the last one, followed by ``settle`` (the COG comes to rest between
the feet) and ``standing`` again. Every phase but single support has both feet
down: those are the decision points where the locomotion layer sets the speed
of the next step (:meth:`LipmWalkPlanner.set_speed`).

Why the footsteps are nominal and the ZMP moves in the sole
-----------------------------------------------------------
Step length is speed times step period and the feet keep their lateral
spacing, so the speed the locomotion layer commands is exactly the speed of
the footsteps, the feet never cross, and the legs see a known range of steps.

The pendulum has a divergent component, the capture point xi = x + Tc x'
(xi' = (xi - p) / Tc: it grows by e^(T / Tc), about 84, over a step), and a
convergent one, x - Tc x', which decays by the same factor. With the ZMP held
at the foot centres the COG would have no freedom left; Kajita's walk
primitive method modifies the foot placement instead, which changes the step
length and meets the terminal state only in least squares. Here the ZMP moves
inside the stance sole during single support, along foot + c1 u + c2 u**2
(u the elapsed fraction of single support), and c1, c2 are chosen per axis so
that the COG position and velocity at the end of the step (the end of its
double support) are those of the periodic gait at the commanded speed,
exactly: two linear equations per axis. Because the pendulum diverges, a few
millimetres of ZMP are enough (16 mm at most, to stop from 0.20 m/s), and in
steady walking c1 = c2 = 0: the paper's point contact, at a fixed point of the
sole.

Why that point is inside the sole centre
----------------------------------------
The point (``zmp_inset_m``) lies between the sole centre and its inner edge.
A capture point that strays outward over the stance sole (on uneven ground, a
sole that lands tilted) can only be brought back by that sole's ankle, by
moving the ZMP to its outer edge: the swing foot would have to cross the
stance foot to step under it. One that strays inward can also be caught by
moving the landing outward (``robot.gait.biped``'s step adjustment moves it up
to 0.05 m). So the default sets the plan's ZMP at half of the ankle's reach
inward (0.5 x the walker's 70 % of the 50 mm half width): the ankle's reach
outward is 1.5 times its reach inward. docs/simulation.md has what this does
to the fall rate.

So a speed set during the double support before step n is the speed of the
footsteps of step n, and the COG is on the periodic gait of that speed when
step n ends. Over step n itself the COG averages v_n - 0.33 (v_n - v_(n-1)),
because at the start of single support it trails the stance foot by a third
of the step length (by 0.326 with the default timing).

Double support
--------------
The ZMP moves at a constant rate from where single support left it to the
centre of the foot that has landed, and the LIPM has a closed form for a ZMP
ramp. So COG position and velocity, and the ZMP, are continuous everywhere,
and the ZMP stays on a segment between the two soles, inside the support
polygon. (Interpolating the COG velocity would break the pendulum dynamics;
an instantaneous transfer would leave the locomotion layer no time to decide.)

Start and stop
--------------
The shift moves the COG along a quintic from rest at the centre to rest at
the capture point of the first step (just inside the right sole); the ZMP
follows from the LIPM, p = x - Tc**2 x''. A step commanded with speed 0 puts
the swing foot beside the stance foot and steers xi to the midpoint of the
feet at touch-down (xi only, with c2 = 0: the COG itself cannot also stop
there with the ZMP inside one sole); the settle brings the COG to rest at the
midpoint along a quintic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from robot.checks import require_finite
from robot.sim.body_spec import HIP_OFFSET_Y_M, SOLE

STANDING, SHIFT, SINGLE_SUPPORT, DOUBLE_SUPPORT, SETTLE = (
    "standing", "shift", "single_support", "double_support", "settle"
)
GRAVITY_MPS2 = 9.81
SOLE_HALF_M = np.array(SOLE.size_m[:2]) / 2  #: half length (x), half width (y) of a sole [m]


@dataclass(frozen=True)
class FootPose:
    """Where the bottom centre of a sole is, how fast it moves, and its yaw."""

    position_m: np.ndarray
    velocity_mps: np.ndarray
    yaw_rad: float = 0.0


@dataclass(frozen=True)
class WalkReference:
    """What the controller tracks at one instant.

    ``stance`` is ``"left"``, ``"right"`` or ``"both"``; ``step_index`` counts
    the steps of the planner: a step is a single support and the double
    support or settle after it, and a shift or standing belongs to the step
    that comes next. The phase began at ``phase_start_s`` and lasts
    ``phase_duration_s`` (inf while standing).
    """

    time_s: float
    phase: str
    step_index: int
    stance: str
    cog_position_m: np.ndarray
    cog_velocity_mps: np.ndarray
    zmp_m: np.ndarray
    left_foot: FootPose
    right_foot: FootPose
    phase_start_s: float = 0.0
    phase_duration_s: float = math.inf

    @property
    def is_double_support(self) -> bool:
        """True with both feet down: a decision point of the locomotion layer."""
        return self.stance == "both"

    @property
    def soles_m(self) -> dict[str, np.ndarray]:
        """Where the plan puts each sole's bottom centre (the frame x1 and x2 are measured in)."""
        return {"left": self.left_foot.position_m, "right": self.right_foot.position_m}

    @property
    def torso_tilt_rad(self) -> float:
        """The biped keeps its torso upright: the tilt x3 is measured from 0."""
        return 0.0

    def moved(self, offset_m) -> WalkReference:
        """This reference with its COG, ZMP and soles moved by ``offset_m`` (x, y, z) [m].

        Returns
        -------
        WalkReference
        """
        offset_m = np.asarray(offset_m, dtype=float)
        feet = {side: replace(foot, position_m=foot.position_m + offset_m)
                for side, foot in (("left", self.left_foot), ("right", self.right_foot))}
        return replace(self, cog_position_m=self.cog_position_m + offset_m, zmp_m=self.zmp_m + offset_m[:2],
                       left_foot=feet["left"], right_foot=feet["right"])


@dataclass(frozen=True)
class _Pendulum:
    """Horizontal COG of the LIPM from a start state, over a ZMP quadratic in time.

    For p(tau) = p0 + p1 tau + p2 tau**2 / 2, x = p + p2 / w**2 solves the
    LIPM, and the rest, x - that, grows or decays freely (cosh, sinh).
    """

    omega_1_s: float
    cog_m: np.ndarray
    cog_mps: np.ndarray
    zmp_m: np.ndarray
    zmp_mps: np.ndarray
    zmp_mps2: np.ndarray

    def state(self, tau_s: float):
        """COG position, velocity and acceleration at ``tau_s`` after the start."""
        w = self.omega_1_s
        cosh, sinh = math.cosh(w * tau_s), math.sinh(w * tau_s)
        lead = self.cog_m - self.zmp_m - self.zmp_mps2 / w**2  # COG ahead of the forced motion
        rate = self.cog_mps - self.zmp_mps
        free = lead * cosh + rate * sinh / w
        zmp_rate = self.zmp_mps + self.zmp_mps2 * tau_s
        position = self.zmp(tau_s) + self.zmp_mps2 / w**2 + free
        return position, zmp_rate + lead * w * sinh + rate * cosh, self.zmp_mps2 + w * w * free

    def zmp(self, tau_s: float) -> np.ndarray:
        return self.zmp_m + self.zmp_mps * tau_s + self.zmp_mps2 * tau_s**2 / 2


@dataclass(frozen=True)
class _Quintic:
    """Horizontal COG on a quintic between two states; the ZMP is what the LIPM needs for it."""

    omega_1_s: float
    coefficients: np.ndarray  # (6, 2): x(tau) = sum_i c_i tau**i

    @classmethod
    def between(cls, start, end, duration_s: float, omega_1_s: float) -> _Quintic:
        """From (position, velocity, acceleration) ``start`` to ``end`` in ``duration_s``."""
        basis = np.vstack([_powers(0.0), _powers(duration_s)])
        return cls(omega_1_s, np.linalg.solve(basis, np.vstack([*start, *end])))

    def state(self, tau_s: float):
        return tuple(_powers(tau_s) @ self.coefficients)

    def zmp(self, tau_s: float) -> np.ndarray:
        position, _, acceleration = self.state(tau_s)
        return position - acceleration / self.omega_1_s**2


@dataclass(frozen=True)
class _Rest:
    """COG at rest, ZMP under it."""

    cog_m: np.ndarray

    def state(self, tau_s: float):
        return self.cog_m, np.zeros(2), np.zeros(2)

    def zmp(self, tau_s: float) -> np.ndarray:
        return self.cog_m


def _powers(tau_s: float) -> np.ndarray:
    """Rows tau**i and its first two derivatives, i = 0..5."""
    i = np.arange(6.0)
    return np.array([
        tau_s**i,
        i * tau_s ** np.maximum(i - 1, 0),
        i * (i - 1) * tau_s ** np.maximum(i - 2, 0),
    ])


@dataclass(frozen=True)
class _Phase:
    """One phase of the walk: its time span, COG motion, stance and feet."""

    name: str
    step_index: int
    start_s: float
    duration_s: float
    cog: _Pendulum | _Quintic | _Rest
    stance: str
    feet_m: dict  # side -> sole position (3,) at the start of the phase
    landing_m: np.ndarray | None = None  # where the swing foot lands, in single support

    @property
    def end_s(self) -> float:
        return self.start_s + self.duration_s

    def feet_at_end(self) -> dict:
        feet = dict(self.feet_m)
        if self.landing_m is not None:
            feet[_other(self.stance)] = self.landing_m
        return feet


def _other(side: str) -> str:
    return "left" if side == "right" else "right"


class LipmWalkPlanner:
    """Step-by-step LIPM walking pattern: COG, ZMP and feet of the biped at any time.

    Parameters
    ----------
    cog_height_m : float
        z_c. 0.50 m is the biped's COG height in ``falling_risk.limits``: the
        pelvis of body_spec (0.54 m up with straight legs) lowered by knees bent
        about 50 degrees (see ``robot.gait.kinematics.knee_for_pelvis_height_rad``).
    single_support_s, double_support_s : float
        Durations of the phases of a step; their sum is the step period (at
        ``cadence_speed_mps``, when the cadence scales with the speed).
    foot_spacing_m : float
        Lateral distance between the sole centres, the hip spacing by default;
        it must exceed the sole width so that the feet never touch.
    clearance_m : float
        Peak height of the swing sole: 0.025 m, the step height the biped clears
        (x6 max in ``falling_risk.limits``).
    shift_s : float
        Duration of the shift onto the first stance foot and of the settle.
    max_step_length_m : float
        Longest step, which sets the highest speed the planner accepts; 0.20 m
        keeps both legs inside their reach at the default COG height.
    cadence_speed_mps : float, optional
        None keeps the cadence fixed: every step lasts single plus double
        support. A speed v_c makes the cadence scale with the speed, as people
        walk: the step period is that sum at v_c and goes as 1 / sqrt(v) around
        it, so that the walk ratio (step length over step rate, v T**2) stays
        constant (Sekiya and Nagasaki, Gait & Posture 7, 1998). The double support
        keeps its duration, and the period is held within [1/2, 2] times the sum
        (speeds v_c / 4 to 4 v_c); a last step (speed 0) takes the fixed period.
    zmp_inset_m : float
        How far [m] the plan's ZMP rests inside the stance sole's centre, towards
        the other foot (0 puts it at the centre; see above why it is not).
    gravity_mps2 : float

    Examples
    --------
    >>> planner = LipmWalkPlanner()
    >>> planner.set_speed(0.08)
    >>> planner.reference(0.0).phase  # a walk starts at the first query that sees a speed
    'shift'
    >>> ref = planner.reference(2.5)  # shift 1 s, step 0 1 s, now in step 1
    >>> ref.phase, ref.step_index, ref.stance
    ('single_support', 1, 'left')
    >>> ref.left_foot.position_m  # step 0 put it 0.08 m ahead
    array([0.08, 0.06, 0.  ])
    >>> round(float(ref.cog_position_m[2]), 2)
    0.5
    """

    def __init__(
        self,
        cog_height_m: float = 0.50,
        single_support_s: float = 0.8,
        double_support_s: float = 0.2,
        foot_spacing_m: float = 2 * HIP_OFFSET_Y_M,
        clearance_m: float = 0.025,
        shift_s: float = 1.0,
        max_step_length_m: float = 0.20,
        zmp_inset_m: float = 0.0175,
        gravity_mps2: float = GRAVITY_MPS2,
        cadence_speed_mps: float | None = None,
    ):
        require_finite(
            ("cog_height_m", cog_height_m), ("single_support_s", single_support_s),
            ("double_support_s", double_support_s), ("foot_spacing_m", foot_spacing_m),
            ("clearance_m", clearance_m), ("shift_s", shift_s),
            ("max_step_length_m", max_step_length_m), ("gravity_mps2", gravity_mps2),
        )
        if not (math.isfinite(zmp_inset_m) and 0 <= zmp_inset_m < SOLE_HALF_M[1]):
            raise ValueError(f"zmp_inset_m: must be in [0, {SOLE_HALF_M[1]}) m (inside the sole), got {zmp_inset_m!r}")
        if cadence_speed_mps is not None and not (math.isfinite(cadence_speed_mps) and cadence_speed_mps > 0):
            raise ValueError(f"cadence_speed_mps: a positive speed [m/s] or None, got {cadence_speed_mps!r}")
        if cadence_speed_mps is not None and single_support_s <= double_support_s:
            raise ValueError(f"cadence_speed_mps: the shortest step (half of {single_support_s + double_support_s} s) "
                             f"must outlast its double support ({double_support_s} s)")
        if foot_spacing_m <= SOLE.size_m[1]:
            raise ValueError(
                f"foot_spacing_m: {foot_spacing_m} m would make the soles ({SOLE.size_m[1]} m wide) touch"
            )
        self.cog_height_m = cog_height_m
        self.single_support_s = single_support_s
        self.double_support_s = double_support_s
        self.foot_spacing_m = foot_spacing_m
        self.clearance_m = clearance_m
        self.shift_s = shift_s
        self.max_step_length_m = max_step_length_m
        self.zmp_inset_m = zmp_inset_m
        self.cadence_speed_mps = cadence_speed_mps
        self.omega_1_s = math.sqrt(gravity_mps2 / cog_height_m)  # 1 / Tc
        self._speed_mps = 0.0
        self._next_stance = "right"
        half = foot_spacing_m / 2
        feet = {"left": np.array([0.0, half, 0.0]), "right": np.array([0.0, -half, 0.0])}
        self._phase = _Phase(STANDING, 0, 0.0, math.inf, _Rest(np.zeros(2)), "both", feet)
        self._planned: _Phase | None = None  # the phase after the current single support

    @property
    def step_period_s(self) -> float:
        """Single plus double support [s]: every step's period, or the period at ``cadence_speed_mps``."""
        return self.single_support_s + self.double_support_s

    def step_period_at_s(self, speed_mps: float) -> float:
        """The period [s] of a step at ``speed_mps`` (see ``cadence_speed_mps``).

        Examples
        --------
        >>> planner = LipmWalkPlanner(cadence_speed_mps=0.08)
        >>> [round(planner.step_period_at_s(v), 3) for v in (0.04, 0.08, 0.12)]
        [1.414, 1.0, 0.816]
        """
        if self.cadence_speed_mps is None or speed_mps <= 0:
            return self.step_period_s
        scale = math.sqrt(self.cadence_speed_mps / speed_mps)
        return self.step_period_s * min(max(scale, 0.5), 2.0)

    def single_support_at_s(self, speed_mps: float) -> float:
        """The single support [s] of a step at ``speed_mps``: its period less the double support."""
        if self.cadence_speed_mps is None or speed_mps <= 0:
            return self.single_support_s
        return self.step_period_at_s(speed_mps) - self.double_support_s

    def step_length_at_m(self, speed_mps: float) -> float:
        """How far [m] a step at ``speed_mps`` puts the swing foot ahead of the stance foot."""
        return speed_mps * self.step_period_at_s(speed_mps)

    @property
    def max_speed_mps(self) -> float:
        """The highest speed [m/s], at which a step is ``max_step_length_m`` long."""
        if self.cadence_speed_mps is None:
            return self.max_step_length_m / self.step_period_s
        t0_s, vc = self.step_period_s, self.cadence_speed_mps
        speed = self.max_step_length_m**2 / (t0_s**2 * vc)  # the step length is t0 sqrt(vc v) from vc / 4 to 4 vc
        if speed > 4 * vc:
            return 2 * self.max_step_length_m / t0_s  # above 4 vc it is v t0 / 2
        return speed if speed >= vc / 4 else self.max_step_length_m / (2 * t0_s)  # below vc / 4, 2 v t0

    @property
    def speed_mps(self) -> float:
        """The speed command that the next step will take."""
        return self._speed_mps

    def set_speed(self, speed_mps: float) -> None:
        """Command the forward speed [m/s] of the next step to start; 0 stops.

        A step reads the command when its single support starts, so the usual
        moment to call this is a double support (or standing, to start).
        """
        speed_mps = float(speed_mps)
        if not (math.isfinite(speed_mps) and 0 <= speed_mps <= self.max_speed_mps):
            raise ValueError(f"speed_mps: must be in [0, {self.max_speed_mps:g}] m/s, got {speed_mps!r}")
        self._speed_mps = speed_mps

    def reference(self, time_s: float) -> WalkReference:
        """The reference at ``time_s`` [s]; time must not go backwards.

        Standing with a speed commanded, the walk's shift starts at ``time_s``.
        """
        phase = self._advance(time_s)
        tau_s = time_s - phase.start_s
        cog_m, cog_mps, _ = phase.cog.state(tau_s)
        feet = {side: FootPose(position.copy(), np.zeros(3)) for side, position in phase.feet_m.items()}
        if phase.name == SINGLE_SUPPORT:
            swing = _other(phase.stance)
            feet[swing] = self._swing(phase.feet_m[swing], phase.landing_m, tau_s, phase.duration_s)
        return WalkReference(
            time_s=time_s,
            phase=phase.name,
            step_index=phase.step_index,
            stance=phase.stance,
            cog_position_m=np.array([*cog_m, self.cog_height_m]),
            cog_velocity_mps=np.array([*cog_mps, 0.0]),
            zmp_m=np.array(phase.cog.zmp(tau_s)),
            left_foot=feet["left"],
            right_foot=feet["right"],
            phase_start_s=phase.start_s,
            phase_duration_s=phase.duration_s,
        )

    def _advance(self, time_s: float) -> _Phase:
        if time_s < self._phase.start_s:
            raise ValueError(f"time_s: {time_s} s is before the current phase ({self._phase.start_s} s)")
        while True:
            if self._phase.name == STANDING and self._speed_mps > 0:
                self._phase = self._shift(time_s)
            if time_s < self._phase.end_s:
                return self._phase
            self._phase = self._next(self._phase)

    def _next(self, phase: _Phase) -> _Phase:
        if phase.name == SINGLE_SUPPORT:
            return self._planned
        if phase.name == SETTLE:
            cog_m, _, _ = phase.cog.state(phase.duration_s)
            return _Phase(STANDING, phase.step_index + 1, phase.end_s, math.inf, _Rest(cog_m), "both",
                          phase.feet_m)
        return self._step(phase, phase.step_index + 1 if phase.name == DOUBLE_SUPPORT else phase.step_index)

    def _shift(self, time_s: float) -> _Phase:
        """From standing at ``time_s``: COG from rest to rest at the first step's capture point."""
        standing = self._phase
        self._next_stance = "right"
        foot = self._anchor(standing.feet_m["right"], standing.feet_m["left"])
        lateral_m = self._anchor(standing.feet_m["left"], standing.feet_m["right"])[1] - foot[1]
        position, velocity = self._periodic_start(np.array([0.0, lateral_m]), self.step_period_at_s(self._speed_mps))
        capture_m = foot + position + velocity / self.omega_1_s
        rest = np.zeros(2)
        start = (standing.cog.cog_m, rest, rest)
        end = (capture_m, rest, self.omega_1_s**2 * (capture_m - foot))  # the LIPM's own acceleration there
        cog = _Quintic.between(start, end, self.shift_s, self.omega_1_s)
        return _Phase(SHIFT, standing.step_index, time_s, self.shift_s, cog, "both", standing.feet_m)

    def _step(self, previous: _Phase, index: int) -> _Phase:
        """Plan step ``index`` at its start: footstep, ZMP in the sole, COG; return its single support."""
        stance = self._next_stance
        swing = self._next_stance = _other(stance)
        feet = previous.feet_at_end()
        cog_m, cog_mps, _ = previous.cog.state(previous.duration_s)
        lateral_m = feet[swing][1] - feet[stance][1]
        speed_mps = self._speed_mps
        period_s = self.step_period_at_s(speed_mps)
        landing = feet[stance][:2] + np.array([speed_mps * period_s, lateral_m])
        foot = self._anchor(feet[stance], feet[swing])  # the ZMP's points: inset into each sole
        landing_zmp = self._anchor(landing, feet[stance])
        w, single_s, double_s = self.omega_1_s, self.single_support_at_s(speed_mps), self.double_support_s

        def single_support(shape_m):  # ZMP foot + c1 u + c2 u**2, u = tau / single_s
            c1, c2 = shape_m
            return _Pendulum(w, cog_m, cog_mps, foot, c1 / single_s, 2 * c2 / single_s**2)

        def double_support(shape_m):  # ZMP at a constant rate onto the landed foot
            ss = single_support(shape_m)
            x, v, _ = ss.state(single_s)
            zmp = ss.zmp(single_s)
            return _Pendulum(w, x, v, zmp, (landing_zmp - zmp) / double_s, np.zeros(2))

        if speed_mps > 0:  # at the end of the step: the periodic gait's state, exactly
            def end_state(shape_m):
                x, v, _ = double_support(shape_m).state(double_s)
                return np.array([x, v])

            step_m = landing_zmp - foot
            target = np.array(self._periodic_start(np.array([step_m[0], -step_m[1]]), period_s))
            shape = self._zmp_shape_m(end_state, target + [landing_zmp, np.zeros(2)], 2, index, speed_mps)
            transfer = _Phase(DOUBLE_SUPPORT, index, previous.end_s + single_s, double_s, double_support(shape),
                              "both", {stance: feet[stance], swing: _on_ground(landing)})
        else:  # last step: xi at the midpoint of the feet at touch-down, then settle there
            def end_capture(shape_m):
                x, v, _ = single_support(shape_m).state(single_s)
                return (x + v / w)[None]

            midpoint = (feet[stance][:2] + landing) / 2
            shape = self._zmp_shape_m(end_capture, midpoint[None], 1, index, speed_mps)
            rest = np.zeros(2)
            settle = _Quintic.between(single_support(shape).state(single_s), (midpoint, rest, rest),
                                      self.shift_s, w)
            transfer = _Phase(SETTLE, index, previous.end_s + single_s, self.shift_s, settle, "both",
                              {stance: feet[stance], swing: _on_ground(landing)})
        self._planned = transfer
        return _Phase(SINGLE_SUPPORT, index, previous.end_s, single_s, single_support(shape), stance, feet,
                      _on_ground(landing))

    def _anchor(self, sole_m, other_sole_m) -> np.ndarray:
        """Where (x, y) [m] the plan's ZMP rests in a sole: ``zmp_inset_m`` from its centre towards the other sole."""
        inward = math.copysign(self.zmp_inset_m, other_sole_m[1] - sole_m[1])
        return np.array([sole_m[0], sole_m[1] + inward])

    def _periodic_start(self, next_step_m: np.ndarray, period_s: float):
        """COG position and velocity, from the stance foot, at single support start in the periodic gait.

        The gait's steps last ``period_s``; its next step is ``next_step_m`` (forward, lateral) from the
        stance foot; forward steps repeat, lateral ones alternate. Over a step
        the capture point's offset from the stance foot maps as e -> E e - b s
        and the convergent component's as f -> f / E - c s, with E = e^(w T)
        and b, c the effects of the ZMP ramp of double support; the gait is
        their fixed point, and the COG is the mean of the two components.
        """
        w = self.omega_1_s
        growth = math.exp(w * period_s)
        ramp = w * self.double_support_s
        diverging = math.expm1(ramp) / ramp * next_step_m / np.array([growth - 1, growth + 1])
        converging = -math.expm1(-ramp) / ramp * growth * next_step_m / np.array([1 - growth, growth + 1])
        return (diverging + converging) / 2, w * (diverging - converging) / 2

    def _zmp_shape_m(self, conditions, target, unknowns, index, speed_mps) -> np.ndarray:
        """Coefficients (c1, c2) per axis of the ZMP in the sole that meet ``conditions(shape) == target``.

        The conditions are affine in the shape, so ``unknowns + 1`` evaluations
        give the linear system; unused coefficients stay 0.
        """
        shape = np.zeros((2, 2))  # rows c1, c2; columns x, y
        base = conditions(shape)
        effect = np.stack([conditions(np.outer(unit, [1.0, 1.0])) - base for unit in np.eye(2)[:unknowns]], axis=-1)
        for axis in range(2):
            shape[:unknowns, axis] = np.linalg.solve(effect[:, axis, :], target[:, axis] - base[:, axis])
        c1, c2 = shape
        vertex = np.clip(np.divide(-c1, 2 * c2, out=np.ones(2), where=c2 != 0), 0.0, 1.0)
        peak = np.maximum(np.abs(c1 + c2), np.abs(c1 * vertex + c2 * vertex**2)) + [0.0, self.zmp_inset_m]
        if np.any(peak > SOLE_HALF_M):
            raise ValueError(
                f"step {index}: reaching {speed_mps} m/s needs the ZMP {peak.round(4).tolist()} m from the sole "
                f"centre, outside the sole (+-{SOLE_HALF_M.tolist()} m); change the speed in smaller "
                "steps or lengthen the step"
            )
        return shape

    def _swing(self, lift_m: np.ndarray, landing_m: np.ndarray, tau_s: float, duration: float) -> FootPose:
        """Quintic along the ground, sin**2 lift over ``duration`` [s]: zero velocity at lift-off and touch-down."""
        u = tau_s / duration
        along = u**3 * (10 - 15 * u + 6 * u**2)
        along_rate = 30 * u**2 * (1 - u) ** 2 / duration
        position = lift_m + (landing_m - lift_m) * along
        velocity = (landing_m - lift_m) * along_rate
        position[2] = self.clearance_m * math.sin(math.pi * u) ** 2
        velocity[2] = self.clearance_m * math.pi * math.sin(2 * math.pi * u) / duration
        return FootPose(position, velocity)


def _on_ground(xy_m: np.ndarray) -> np.ndarray:
    return np.array([*xy_m, 0.0])
