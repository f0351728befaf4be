"""The neck-mounted laser range finder, and the terrain ahead (x5, x6) from its scan.

The paper mounts the laser "perpendicular to the ground": its scan plane is
the robot's sagittal plane. Beams lie in the sensor frame's x-z plane at
angles phi from its +x axis, positive towards -z (downwards), 0.36 deg apart
over 240 deg: 667 beams at phi = (i - 333) 0.36 deg. With the sensor frame
level (x forward, z up) the lower half of the fan sweeps the ground from the
horizon ahead, through straight down, to 30 deg behind the vertical.

Readings are ranges quantised to the laser's 10 mm accuracy
(``body_spec.LASER_ACCURACY_M``), after optional Gaussian noise; a beam with
nothing within ``LASER_MAX_RANGE_M`` returns NaN. The beams are cast against a
Bullet collision group that holds only the terrain, whatever detector the
world uses: only the DART and Bullet detectors answer ray casts
(docs/dart_facts.md), and a terrain-only group cannot see the robot's own
limbs.

:func:`terrain_ahead` turns a scan into the Falling Risk model's two
environmental measurements at x positions ahead (see its docstring for the
rule): x5, the ground slope [rad], and x6, the step height [m]. The
quantisation makes 10 mm cushions nearly invisible, as in the paper, while
50 mm steps stand out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import dartpy as dart
import numpy as np

from robot.sim import body_spec as spec

FOOT_LENGTH_M = spec.SOLE.size_m[0]  #: x6 looks at the height change under one foot


def sensor_pose(position_m, pitch_rad: float = 0.0) -> np.ndarray:
    """World-from-sensor transform (4 x 4) of a laser at ``position_m`` pitched by ``pitch_rad``.

    Positive pitch tilts the sensor's +x axis (the centre beam) down.

    Examples
    --------
    >>> sensor_pose([0.0, 0.0, 0.95], math.pi / 2)[:3, 0].round(6).tolist()  # centre beam straight down
    [0.0, 0.0, -1.0]
    """
    c, s = math.cos(pitch_rad), math.sin(pitch_rad)
    pose = np.eye(4)
    pose[:3, :3] = [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
    pose[:3, 3] = position_m
    return pose


def terrain_collision_group(skeletons):
    """A Bullet collision group holding only the shapes of ``skeletons``, for ray casts.

    Returns the detector with the group: keep both (and the skeletons)
    alive while ray casting, since the group refers to them.
    """
    detector = dart.collision.BulletCollisionDetector()
    group = detector.createCollisionGroup()
    for skeleton in skeletons:
        group.addShapeFramesOf(skeleton)
    return detector, group


@dataclass(frozen=True)
class Scan:
    """One sweep: where it was taken from and what each beam read.

    ``origin_m`` is the sensor position, ``directions`` the unit beam
    directions (n_beams, 3) in the world, ``ranges_m`` the readings (NaN: no
    return within the maximum range), ``range_error_m`` the largest error of
    a reading along its beam: half the quantum plus two sigmas of the range
    noise (0 for exact ranges).
    """

    origin_m: np.ndarray
    directions: np.ndarray
    ranges_m: np.ndarray
    range_error_m: float = 0.0

    @property
    def points_m(self) -> np.ndarray:
        """Every beam's hit point in the world (n_beams, 3), NaN where there was no return."""
        return self.origin_m + self.ranges_m[:, None] * self.directions

    @property
    def hits_m(self) -> np.ndarray:
        """The hit points only, in beam order (n_hits, 3)."""
        return self.points_m[np.isfinite(self.ranges_m)]

    @property
    def hit_height_errors_m(self) -> np.ndarray:
        """The largest height error of each hit of :attr:`hits_m` [m]: the range error times the beam's slant."""
        return self.range_error_m * np.abs(self.directions[np.isfinite(self.ranges_m), 2])


class LaserRangeFinder:
    """A scanning laser range finder that sees the terrain.

    Parameters
    ----------
    terrain : sequence of dartpy Skeleton
        The terrain's static skeletons (for example ``[build_skeleton(t)]``).
    noise_std_m : float
        Standard deviation of Gaussian range noise, added before quantisation.
    seed : int, optional
        Seed of the noise; the same seed gives the same sequence of scans.
    accuracy_m, max_range_m, field_of_view_rad, resolution_rad : float
        The sensor; the defaults are ``body_spec``'s.

    Examples
    --------
    >>> from robot.sim.terrain import Flat, Terrain, build_skeleton
    >>> laser = LaserRangeFinder([build_skeleton(Terrain.from_segments([Flat(3.0)]))])
    >>> laser.angles_rad.size
    667
    >>> scan = laser.scan(sensor_pose([0.0, 0.0, 0.957], math.pi / 2))  # looking down from 0.957 m
    >>> round(float(scan.ranges_m[333]), 6)  # the centre beam, quantised to 10 mm
    0.96
    """

    def __init__(
        self,
        terrain,
        noise_std_m: float = 0.0,
        seed: int | None = None,
        accuracy_m: float = spec.LASER_ACCURACY_M,
        max_range_m: float = spec.LASER_MAX_RANGE_M,
        field_of_view_rad: float = math.radians(spec.LASER_FIELD_OF_VIEW_DEG),
        resolution_rad: float = math.radians(spec.LASER_RESOLUTION_DEG),
    ):
        for key, value in (("noise_std_m", noise_std_m), ("accuracy_m", accuracy_m)):
            if not math.isfinite(value) or value < 0:
                raise ValueError(f"{key}: must be finite and >= 0, got {value!r}")
        for key, value in (("max_range_m", max_range_m), ("resolution_rad", resolution_rad)):
            if not math.isfinite(value) or value <= 0:
                raise ValueError(f"{key}: must be finite and > 0, got {value!r}")
        self.terrain = list(terrain)
        self._detector, self._group = terrain_collision_group(self.terrain)
        self.noise_std_m = noise_std_m
        self.accuracy_m = accuracy_m
        self.max_range_m = max_range_m
        half = int(field_of_view_rad / 2 / resolution_rad + 1e-9)
        self.angles_rad = np.arange(-half, half + 1) * resolution_rad
        #: beam directions in the sensor frame (n_beams, 3)
        self.directions = np.column_stack(
            [np.cos(self.angles_rad), np.zeros_like(self.angles_rad), -np.sin(self.angles_rad)]
        )
        self._rng = np.random.default_rng(seed)
        self._option = dart.collision.RaycastOption()  # closest hit only
        self._result = dart.collision.RaycastResult()

    def scan(self, pose) -> Scan:
        """Cast every beam from the sensor at ``pose`` (4 x 4 world-from-sensor, or a dartpy Isometry3)."""
        pose = np.asarray(pose.matrix() if hasattr(pose, "matrix") else pose, dtype=float)
        origin = pose[:3, 3].copy()
        directions = self.directions @ pose[:3, :3].T
        ends = origin + self.max_range_m * directions
        ranges = np.full(len(directions), np.nan)
        result = self._result
        for i, end in enumerate(ends):
            result.clear()
            if self._group.raycast(origin, end, self._option, result):
                ranges[i] = result.mRayHits[0].mFraction * self.max_range_m
        if self.noise_std_m > 0:
            ranges += self._rng.normal(0.0, self.noise_std_m, ranges.shape)
        if self.accuracy_m > 0:
            ranges = np.round(ranges / self.accuracy_m) * self.accuracy_m
        ranges[(ranges < 0) | (ranges > self.max_range_m)] = np.nan
        return Scan(origin, directions, ranges, self.accuracy_m / 2 + 2 * self.noise_std_m)


def terrain_ahead(
    scan: Scan,
    positions_x_m,
    foot_length_m: float = FOOT_LENGTH_M,
    slope_window_m: float = 2 * FOOT_LENGTH_M,
    smoothing_hits: int = 5,
    max_gap_m: float = 0.3,
    subtract_reading_errors: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """x5 (ground slope [rad]) and x6 (step height [m]) at each x position ahead, from one scan.

    The rule, in three parts:

    1. *Ground profile.* The hits, sorted by x, each with its height
       replaced by the median over ``smoothing_hits`` neighbours. The 10 mm
       range quantisation scatters single hits by up to +-5 mm in height; the
       median removes most of that scatter but keeps the edge of a step,
       because a step is a monotonic run of hits. Between two hits the ground
       is taken at the lower of the two: a gap in the hits is most often the
       shadow behind a down step, where the ground is out of sight below the
       line of sight, and this puts the step at its edge.
    2. *x6* at a position p is the spread (max - min) of the profile within
       one foot length centred on p: the height change a foot placed there
       meets (on a slope this includes the rise over the foot, 16 mm at
       0.1 rad). The quantisation alone spreads the profile of flat ground
       by up to its full band: 6.8 mm one step ahead of a walking biped.
       With ``subtract_reading_errors`` the spread is taken less what the
       readings' errors can explain, the highest point at its lowest
       possible height and the lowest at its highest, each hit's height
       being uncertain by the scan's range error times the beam's slant (up
       to 5 mm for the 10 mm quantum, looking down): the height change the
       foot is sure to meet. Flat ground then reads 0 wherever it is seen,
       and a step under the quantum reads as less than it is (a 10 mm edge
       a few millimetres, a 50 mm step 40-50 mm; docs/simulation.md).
       *x5* is the arctangent of the least-squares gradient of the
       hits within ``slope_window_m`` centred on p, positive uphill in +x.
    3. *No data.* Where a window is not covered by hits (beyond the last hit,
       or overlapping a gap wider than ``max_gap_m``), the value is NaN: the
       Falling Risk core reads NaN as a sensor dropout, the worst case. So
       is x5 where its window holds fewer than three hits, or hits at one x
       only (a vertical face, which has no gradient).

    The slope is measured against the world's horizontal, because the scan is
    in world coordinates (the simulator knows the sensor pose; a real robot
    would take it from its inertial sensor). The robot is taken to walk along
    +x, so the hits' y is ignored.

    Examples
    --------
    >>> from robot.sim.terrain import Flat, Steps, Terrain, build_skeleton
    >>> terrain = Terrain.from_segments([Flat(1.0), Steps((0.05,), (1.0,))])
    >>> laser = LaserRangeFinder([build_skeleton(terrain)])
    >>> scan = laser.scan(sensor_pose([0.0, 0.0, 0.95]))
    >>> x5, x6 = terrain_ahead(scan, [0.5, 1.0, 1.5, 5.0])
    >>> (x6.round(2) + 0.0).tolist()  # flat, the 50 mm step, its top, out of range
    [0.0, 0.05, 0.0, nan]
    >>> _, x6 = terrain_ahead(scan, [0.5, 1.0], subtract_reading_errors=True)
    >>> (x6.round(3) + 0.0).tolist()  # flat, the step, less what the 10 mm quantum explains
    [0.0, 0.045]
    """
    if smoothing_hits < 1 or smoothing_hits % 2 == 0:
        raise ValueError(f"smoothing_hits: must be a positive odd number, got {smoothing_hits!r}")
    positions = np.atleast_1d(np.asarray(positions_x_m, dtype=float))
    x, z, order = _sorted_hits(scan)
    slope = np.full(positions.shape, np.nan)
    step = np.full(positions.shape, np.nan)
    if len(x) < max(3, smoothing_hits):
        return slope, step
    half = smoothing_hits // 2
    # each hit's smoothing_hits neighbours (n_hits, smoothing_hits), the first and the last hit repeated past the ends
    neighbours = np.clip(np.arange(len(x))[:, None] + np.arange(-half, half + 1), 0, len(x) - 1)
    profile = np.sort(z[neighbours], axis=1)[:, half]  # the median
    if subtract_reading_errors:  # a smoothed height is as uncertain as the least certain hit it was taken from
        error = np.max(scan.hit_height_errors_m[order][neighbours], axis=1)
    else:
        error = np.zeros_like(z)
    gaps = np.diff(x) > max_gap_m
    gap_starts, gap_ends = x[:-1][gaps], x[1:][gaps]

    def covered(low, high):  # within the hits, and the first gap that ends past low starts at or past high
        next_gap_start = np.append(gap_starts, np.inf)[np.searchsorted(gap_ends, low, side="right")]
        return (x[0] <= low) & (high <= x[-1]) & (next_gap_start >= high)

    def hits_in(low, high):  # the hits in [low, high] are x[first:stop]
        return np.searchsorted(x, low, side="left"), np.searchsorted(x, high, side="right")

    def at(q):  # the index of the profile at q: the lower of the hits either side
        j = np.clip(np.searchsorted(x, q, side="right") - 1, 0, len(x) - 2)
        return np.where(profile[j] <= profile[j + 1], j, j + 1)

    low, high = positions - foot_length_m / 2, positions + foot_length_m / 2
    first, stop = hits_in(low, high)
    ends = at(np.stack([low, high]))  # the profile at the foot's two ends, shape (2, n_positions)
    lowest, highest = profile - error, profile + error  # where each smoothed height can be, at the extremes
    top = np.maximum(_window_reduce(np.maximum, lowest, first, stop, -np.inf), lowest[ends].max(axis=0))
    bottom = np.minimum(_window_reduce(np.minimum, highest, first, stop, np.inf), highest[ends].min(axis=0))
    foot = covered(low, high)
    step[foot] = np.maximum(0.0, top - bottom)[foot]
    low, high = positions - slope_window_m / 2, positions + slope_window_m / 2
    first, stop = hits_in(low, high)
    fits = covered(low, high) & (stop - first >= 3)
    fits[fits] = x[stop[fits] - 1] > x[first[fits]]  # the hits span some x
    slope[fits] = np.arctan(_least_squares_gradients(x, z, first[fits], stop[fits]))
    return slope, step


def step_edges_x_m(scan: Scan, min_rise_m: float = 0.02, window_hits: int = 5, merge_m: float = 0.03) -> np.ndarray:
    """Where [m, along x] the ground of one scan changes height by a step: the edges a limb should not land on.

    The hits sorted by x; between each two neighbours, the rise is the
    median height of the ``window_hits`` hits after less that of the
    ``window_hits`` before. A step is a run of neighbours whose rise is at
    least ``min_rise_m`` (of one sign), and its edge is where two
    neighbouring hits in the run differ most, at the upper of the two: the
    top of a riser going up, the last hit on the upper level going down
    (the lower ground beyond lies in its shadow). Edges closer than
    ``merge_m`` are one. The default 20 mm is twice the 10 mm range
    quantum, which alone spreads the profile of flat ground by at most
    6.8 mm (docs/simulation.md), so flat ground and the 8-12 mm cushions
    show no edge, and the paper's 50 mm steps do.

    Examples
    --------
    >>> from robot.sim.terrain import Flat, Steps, Terrain, build_skeleton
    >>> terrain = Terrain.from_segments([Flat(0.6), Steps((0.05, -0.05), (0.3, 0.3)), Flat(1.0)])
    >>> laser = LaserRangeFinder([build_skeleton(terrain)])
    >>> step_edges_x_m(laser.scan(sensor_pose([0.0, 0.0, 0.95]))).round(3).tolist()  # up at 0.6 m, down at 0.9 m
    [0.601, 0.885]

    The down edge is the last hit on the platform: the beams fall about 11
    mm apart there.
    """
    if window_hits < 1:
        raise ValueError(f"window_hits: must be at least 1, got {window_hits!r}")
    x, z, _ = _sorted_hits(scan)
    if len(x) < 2 * window_hits:
        return np.empty(0)
    medians = np.median(np.lib.stride_tricks.sliding_window_view(z, window_hits), axis=1)
    rises = medians[window_hits:] - medians[:-window_hits]  # rises[j]: between hits j + window_hits - 1 and the next
    steps = np.flatnonzero(np.abs(rises) >= min_rise_m)
    edges: list[float] = []
    for run in np.split(steps, np.flatnonzero((np.diff(steps) > 1) | (np.diff(np.sign(rises[steps])) != 0)) + 1):
        if not run.size:
            continue
        sign = np.sign(rises[run[0]])
        pairs = np.arange(run[0] + window_hits // 2, min(run[-1] + window_hits + window_hits // 2, len(z) - 1))
        before = pairs[np.argmax(sign * (z[pairs + 1] - z[pairs]))]  # the largest jump between neighbours
        edge = float(x[before + 1] if sign > 0 else x[before])
        if edges and edge - edges[-1] < merge_m:  # one riser's hits, shuffled along x by the quantum
            edges[-1] = (edges[-1] + edge) / 2
        else:
            edges.append(edge)
    return np.array(edges)


def _window_reduce(ufunc, values: np.ndarray, starts: np.ndarray, stops: np.ndarray, empty: float) -> np.ndarray:
    """``ufunc`` (``np.maximum``, ``np.minimum``) over ``values[start:stop]`` for each window; ``empty`` where none.

    ``starts`` and ``stops`` are index arrays of one shape, each in 0..len(values); so is the result.
    """
    bounds = np.stack([starts.ravel(), stops.ravel()], axis=1).ravel()
    reduced = ufunc.reduceat(np.append(values, empty), bounds)[::2].reshape(starts.shape)
    return np.where(stops > starts, reduced, empty)


def _least_squares_gradients(x: np.ndarray, z: np.ndarray, starts: np.ndarray, stops: np.ndarray) -> np.ndarray:
    """The least-squares gradient dz/dx of the points ``starts[i]:stops[i]`` of each window i (not all at one x).

    Each window's points are centred on their own means. Cumulative sums
    about one reference for all windows would lose the digits that a window
    a centimetre wide needs (1e-10 rad off there); the centred sums agree
    with exact arithmetic to a few 1e-16, and with ``np.polyfit`` to within
    its own rounding error (up to 6e-13 rad, on a riser's hits a few
    millimetres apart in a window a centimetre wide).
    """
    counts = stops - starts
    window = np.repeat(np.arange(len(counts)), counts)  # every window's points in a row: the window of each,
    points = np.arange(counts.sum()) + np.repeat(starts - (np.cumsum(counts) - counts), counts)  # its index in x
    dx, dz = (v[points] - (np.bincount(window, v[points], len(counts)) / counts)[window] for v in (x, z))
    return np.bincount(window, dx * dz, len(counts)) / np.bincount(window, dx * dx, len(counts))


def _sorted_hits(scan: Scan) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The scan's hits sorted by x: (x, height, the sorting order into :attr:`Scan.hits_m`)."""
    hits = scan.hits_m
    order = np.argsort(hits[:, 0], kind="stable")
    return hits[order, 0], hits[order, 2], order
