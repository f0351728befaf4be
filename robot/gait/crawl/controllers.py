"""The crawl's feedback loops, each with its own state and gains: limb loads, attitude, ground, heading, touch-down.

The walker (:mod:`robot.gait.crawl.walker`) plans where the four limb ends
go; these loops correct the planned limb heights (and the plan's heading)
from the force sensors and the IMU. The load control moves the heights only
along the twist, the attitude control only along the two tilts, and the
ground follower moves the body, not the limbs: independent modes of the four
heights, so the loops do not fight. docs/simulation.md (*The quadruped
crawl*) gives the measurements behind each of them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robot.gait.crawl.stance import LIMBS, limb_normal_forces_n, rotate_xy
from robot.gait.kinematics import rotation_z


def _blend(dt_s: float, time_constant_s: float, at_zero: float) -> float:
    """The share of the way a first-order low-pass goes in ``dt_s`` (``at_zero`` for a first call, dt = 0)."""
    return min(dt_s / time_constant_s, 1.0) if dt_s > 0 else at_zero


def load_plans(points_m: np.ndarray, total_n: float, centre_m: np.ndarray, lifting: int | None):
    """Limb loads with a given total and centre of pressure: the most even, or with one limb unloaded.

    Parameters
    ----------
    points_m : numpy.ndarray
        The limb ends (x, y) [m], one row per limb.
    total_n : float
        The total load [N].
    centre_m : numpy.ndarray
        The centre of pressure (x, y) [m].
    lifting : int or None
        The row of a limb about to lift, whose planned load goes to zero.

    Returns
    -------
    tuple
        (even, unloaded, twist): the most even loads [N]; the loads with
        ``lifting`` unloaded [N], or None; and the unit vector of limb
        heights that changes no total and no moment.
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


class LoadControl:
    """The limb-load twist control: the measured limb loads, low-passed, and the limb heights twisted to share them.

    Four stiff position-servoed limbs on the ground are statically
    indeterminate: with one sole's target 1 mm low, the other sole's load
    fell from 56 N to 0 (docs/simulation.md). Gravity fixes the total load and its
    centre of pressure, so the one free mode is the *twist*, the limb heights
    orthogonal to any rigid tilt or lift of the body. This control moves the
    limbs along it only, at a rate proportional to the twist component of the
    error between the measured loads and a plan with the same total and
    centre: the most even split, or, before a limb lifts, one that ramps that
    limb's load to zero, so it leaves the ground unloaded.

    Parameters
    ----------
    gain_m_per_n_s : float
        Rate of twist per newton of twist in the load error [m/(N s)]; 0 turns the control off.
    filter_s : float
        Low-pass time constant of the measured loads [s]: on rigid contacts they chatter from one physics
        step to the next.
    weight_n : float
        The robot's weight [N]: with less than half of it on the limbs, the robot does not stand on them and
        there is nothing to share.
    """

    def __init__(self, gain_m_per_n_s: float, filter_s: float, weight_n: float):
        self.gain_m_per_n_s = gain_m_per_n_s
        self.filter_s = filter_s
        self.weight_n = weight_n
        self.loads_n = dict.fromkeys(LIMBS, 0.0)  #: limb -> the low-passed normal force [N]

    def read(self, sensed, dt_s: float, inertial_n: dict[str, float] | None = None) -> None:
        """Low-pass the limb loads ``sensed`` estimates over ``dt_s`` [s] (a first read, dt = 0, takes them as
        they are).

        Parameters
        ----------
        sensed : robot.estimation.state.StateEstimator
            What the robot senses.
        dt_s : float
            The time since the last read [s].
        inertial_n : dict, optional
            Limb -> the force [N] its sensor reads from accelerating its limb end downward, taken out before
            the low-pass: a sensor reads the mass below it times the end's downward acceleration as load, and
            a limb lowering at the fast crawl's 6 g read 30 N in the air (docs/simulation.md).
        """
        measured = limb_normal_forces_n(sensed)
        for limb, force_n in (inertial_n or {}).items():
            measured[limb] = max(measured[limb] - force_n, 0.0)
        blend = _blend(dt_s, self.filter_s, 1.0)
        for limb in LIMBS:
            self.loads_n[limb] += blend * (measured[limb] - self.loads_n[limb])

    def centre_m(self, ends_m: dict[str, np.ndarray]) -> np.ndarray | None:
        """The loads' centre (x, y) [m] at the planned limb ends ``ends_m``, which the plan keeps; None off the ground."""
        loads = np.array([self.loads_n[limb] for limb in LIMBS])
        if loads.sum() < self.weight_n / 2:
            return None
        return loads @ np.array([ends_m[limb][:2] for limb in LIMBS]) / loads.sum()

    def control(self, ends_m: dict[str, np.ndarray], dt_s: float, lifting: str | None, unload_share: float) -> None:
        """Twist the planned limb heights (``ends_m``, changed in place) towards the planned loads.

        Parameters
        ----------
        ends_m : dict
            Limb -> planned limb end [m]; the heights change.
        dt_s : float
            The time since the last control [s].
        lifting : str or None
            A limb about to lift.
        unload_share : float
            How far (0 to 1) the plan has moved that limb's load to the others.
        """
        centre = self.centre_m(ends_m)
        if self.gain_m_per_n_s <= 0 or centre is None:  # not standing on its limbs: nothing to distribute
            return
        loads = np.array([self.loads_n[limb] for limb in LIMBS])
        points = np.array([ends_m[limb][:2] for limb in LIMBS])
        even, unloaded, twist = load_plans(points, loads.sum(), centre, LIMBS.index(lifting) if lifting else None)
        planned = even if unloaded is None else even + unload_share * (unloaded - even)
        push = self.gain_m_per_n_s * dt_s * float(twist @ (planned - loads))
        for limb, component in zip(LIMBS, twist):
            ends_m[limb][2] -= push * component


class AttitudeControl:
    """Tilt the supporting limbs' heights so that the measured torso pitch and roll go to the planned ones.

    Position-servoed limbs give the trunk no attitude of its own: the planned
    limb heights drift from the real ground with every landing (a limb lands
    wherever its force sensor reads the touch force, a few millimetres off),
    and the trunk rolls by that error over the stance width. A limb end at
    (x, y) from the stance's middle rises by roll * y - pitch * x when the
    body rolls and pitches on the ground; the planned heights take that up,
    slowly, so the body levels. The roll to level is the one about the
    horizontal forward axis: a trunk pitched forward shows a slow turn as a
    roll of the up axis, and levelling that rolled the crawl over.

    Parameters
    ----------
    return_s : float
        Time constant [s] with which the heights take up the measured error; inf turns the control off.
    """

    def __init__(self, return_s: float):
        self.return_s = return_s

    def control(self, ends_m: dict[str, np.ndarray], stance: frozenset, heading_rad: float, pitch_error_rad: float,
                roll_error_rad: float, dt_s: float) -> None:
        """Move the heights of the supporting limbs (``ends_m``, changed in place) against the attitude error.

        Parameters
        ----------
        ends_m : dict
            Limb -> planned limb end [m]; the heights of those in ``stance`` change.
        stance : frozenset
            The supporting limbs.
        heading_rad : float
            The plan's heading [rad]: pitch is about its side axis, roll about its forward axis.
        pitch_error_rad, roll_error_rad : float
            Measured minus planned torso pitch, and the measured roll about the forward axis [rad].
        dt_s : float
            The time since the last control [s].
        """
        if not math.isfinite(self.return_s):
            return
        supporting = [limb for limb in LIMBS if limb in stance]  # a fixed order: sums must not vary with the hash seed
        middle = np.mean([ends_m[limb][:2] for limb in supporting], axis=0)
        blend = dt_s / self.return_s
        for limb in supporting:
            x, y = rotate_xy(ends_m[limb][:2] - middle, -heading_rad)
            ends_m[limb][2] += blend * (roll_error_rad * y - pitch_error_rad * x)


class GroundFollower:
    """The body's ground: a low-pass of the height and slope of the plane through the four limb heights.

    The crawl is blind, so the limb heights where each limb found the
    ground are all it knows of the terrain; the body keeps its height and
    pitch over the plane through them, and so climbs a step a limb at a time.

    Parameters
    ----------
    filter_s : float
        Time constant [s] of the low-pass.
    ground_z_m : float
        The ground height [m] at the start.
    """

    def __init__(self, filter_s: float, ground_z_m: float):
        self.filter_s = filter_s
        self.ground_z_m = ground_z_m  #: the plane's height under the pelvis [m]
        self.slope = 0.0  #: the plane's rise per metre along the heading

    def follow(self, ends_xy_m: dict[str, np.ndarray], heights_m: dict[str, float], pelvis_x_m: float,
               dt_s: float) -> None:
        """Low-pass towards the plane through the limb heights.

        Parameters
        ----------
        ends_xy_m : dict
            Limb -> (x, y) [m] in the frame of the plan's heading.
        heights_m : dict
            Limb -> the height [m] of the ground it stands on (where a lifted limb left it).
        pelvis_x_m : float
            The pelvis' x [m] in the same frame.
        dt_s : float
            The time since the last update [s].
        """
        a = np.array([[1.0, *ends_xy_m[limb]] for limb in LIMBS])
        level, slope, _ = np.linalg.lstsq(a, np.array([heights_m[limb] for limb in LIMBS]), rcond=None)[0]
        blend = _blend(dt_s, self.filter_s, 0.0)
        self.ground_z_m += blend * (level + slope * pelvis_x_m - self.ground_z_m)
        self.slope += blend * (slope - self.slope)


class HeadingControl:
    """The measured heading (a low-passed IMU yaw) and how far the trunk turns towards the course's.

    Limbs slip a little at every landing and the body turns with them. At
    every COG shift the walker turns its plan, rigidly, onto the measured
    heading (:func:`turned_plan`: no joint moves, but the plan faces where
    the robot really does), then turns the trunk over its planted limbs
    towards ``course_heading_rad`` by at most ``max_turn_rad``. No odometry
    is used, so a sideways slip is not undone.

    Parameters
    ----------
    filter_s : float
        Time constant [s] of the low-pass on the IMU's heading.
    heading_rad : float
        The heading [rad] at the start.
    course_heading_rad : float
        The direction to crawl in [rad].
    max_turn_rad : float
        The largest turn [rad] towards it per COG shift.
    """

    def __init__(self, filter_s: float, heading_rad: float, course_heading_rad: float, max_turn_rad: float):
        self.filter_s = filter_s
        self.measured_rad = heading_rad  #: the low-passed IMU heading [rad], unwrapped onto the plan's
        self.course_heading_rad = course_heading_rad
        self.max_turn_rad = max_turn_rad

    def measure(self, heading_rad: float, dt_s: float) -> None:
        """Low-pass the IMU's heading [rad] over ``dt_s`` [s], unwrapped onto the one measured so far."""
        heading_rad += 2 * math.pi * round((self.measured_rad - heading_rad) / (2 * math.pi))
        blend = _blend(dt_s, self.filter_s, 1.0)
        self.measured_rad += blend * (heading_rad - self.measured_rad)

    def course_turn_rad(self, heading_rad: float) -> float:
        """The trunk's turn [rad] from ``heading_rad`` towards the course's, at most ``max_turn_rad`` either way."""
        return min(max(self.course_heading_rad - heading_rad, -self.max_turn_rad), self.max_turn_rad)


def turned_plan(ends_m: dict[str, np.ndarray], pelvis_m: np.ndarray, cog_offset_m: np.ndarray, turn_rad: float):
    """The plan turned rigidly by ``turn_rad`` about the vertical through the limbs' centroid.

    A rigid turn of the whole plan changes no joint angle, so it moves
    nothing; it only makes the plan's heading the real one again.

    Parameters
    ----------
    ends_m : dict
        Limb -> planned limb end [m].
    pelvis_m, cog_offset_m : numpy.ndarray
        The planned pelvis [m], and the COG's offset from it [m].
    turn_rad : float

    Returns
    -------
    tuple
        (limb ends, pelvis, COG offset), turned.
    """
    rotation = rotation_z(turn_rad)
    pivot = np.mean([end for end in ends_m.values()], axis=0)
    ends = {limb: pivot + rotation @ (end - pivot) for limb, end in ends_m.items()}
    return ends, pivot + rotation @ (pelvis_m - pivot), rotation @ cog_offset_m


@dataclass(frozen=True)
class TouchDown:
    """How a lowering limb finds the ground blind, by touch.

    It comes down to where it left the ground, then keeps lowering at
    ``search_speed_mps`` until its low-passed force sensor reads
    ``touch_force_n`` (the filtered load: a lifting sole whose leg knocked
    the trunk read an inertial spike over 15 N at the top of its swing and
    "landed" in the air), or until it is ``search_depth_m`` below its
    lift-off height, where it gives up and stands. The load it reads has the
    limb end's planned inertia taken out (:meth:`LoadControl.read`): at
    0.0375 m/s a sole lowers 70 mm in 80 ms, accelerating down at up to
    62 m/s^2, and its sensor read its 0.5 kg times that, 30 N, in the air.

    Parameters
    ----------
    touch_force_n : float
        The load [N] at which a lowering limb has landed.
    search_speed_mps : float
        How fast a limb that has not yet landed keeps lowering [m/s].
    search_depth_m : float
        How far below its lift-off height it gives up [m].
    """

    touch_force_n: float = 15.0
    search_speed_mps: float = 0.05
    search_depth_m: float = 0.08

    def searched_m(self, overtime_s: float) -> float:
        """How far [m] a limb has lowered below its planned landing ``overtime_s`` [s] after it was due."""
        return self.search_speed_mps * overtime_s

    def landed(self, load_n: float, z_m: float, start_z_m: float) -> bool:
        """True once a lowering limb at height ``z_m`` [m] that lifted off at ``start_z_m`` [m], loaded with
        ``load_n`` [N], stands."""
        return load_n >= self.touch_force_n or z_m <= start_z_m - self.search_depth_m
