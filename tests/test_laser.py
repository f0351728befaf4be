"""The laser range finder and the terrain ahead (x5, x6) it yields."""

import math
from dataclasses import replace

import dartpy as dart
import numpy as np
import pytest

from robot.sim import body_spec as spec
from robot.sim.course import load_course, paper_cushions
from robot.sim.laser import FOOT_LENGTH_M, LaserRangeFinder, Scan, sensor_pose, step_edges_x_m, terrain_ahead
from robot.sim.terrain import Flat, RoughGround, Slope, Steps, Terrain, build_skeleton

LASER_HEIGHT_M = spec.standing_height_m() - spec.HEAD.size_m[2] / 2  # the head's centre, standing
AHEAD_M = np.arange(0.1, 1.75, 0.05)  # where the next steps land, from the robot


def _laser(segments, **options):
    terrain = Terrain.from_segments(segments)
    return terrain, LaserRangeFinder([build_skeleton(terrain)], **options)


def _scan_from(laser, robot_x_m, pitch_rad=0.0):
    return laser.scan(sensor_pose([robot_x_m, 0.0, LASER_HEIGHT_M], pitch_rad))


def test_beams_span_240_deg_at_0_36_deg():
    _, laser = _laser([Flat(3.0)])
    angles = np.degrees(laser.angles_rad)
    assert angles.size == 667
    np.testing.assert_allclose(np.diff(angles), spec.LASER_RESOLUTION_DEG)
    assert angles[-1] - angles[0] == pytest.approx(spec.LASER_FIELD_OF_VIEW_DEG, abs=spec.LASER_RESOLUTION_DEG)
    np.testing.assert_allclose(np.linalg.norm(laser.directions, axis=1), 1.0)


def test_readings_are_quantised_ranges_of_points_on_the_ground():
    terrain, laser = _laser([Flat(6.0)])
    scan = _scan_from(laser, 0.5)
    finite = np.isfinite(scan.ranges_m)
    steps = scan.ranges_m[finite] / spec.LASER_ACCURACY_M
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-9)
    assert np.nanmax(scan.ranges_m) <= spec.LASER_MAX_RANGE_M
    hits = scan.hits_m
    assert np.all(np.abs(hits[:, 2] - terrain.height_at(hits[:, 0], hits[:, 1])) <= spec.LASER_ACCURACY_M / 2 + 1e-9)
    assert np.all(~finite[laser.angles_rad < 0])  # the upper half sees only sky
    farthest = math.sqrt(spec.LASER_MAX_RANGE_M**2 - LASER_HEIGHT_M**2)
    assert hits[:, 0].max() - 0.5 == pytest.approx(farthest, abs=0.1)


def test_pose_as_position_and_pitch_or_as_isometry_gives_the_same_scan():
    _, laser = _laser([Flat(3.0)])
    pose = sensor_pose([0.2, 0.1, LASER_HEIGHT_M], 0.4)
    a = laser.scan(pose)
    b = laser.scan(dart.math.Isometry3(pose))
    np.testing.assert_array_equal(a.ranges_m, b.ranges_m)
    down = laser.scan(sensor_pose([0.2, 0.1, 0.5], math.pi / 2)).points_m[333]
    np.testing.assert_allclose(down, [0.2, 0.1, 0.0], atol=1e-12)


def test_noise_is_seeded():
    scans = [_laser([Flat(3.0)], noise_std_m=0.01, seed=s)[1] for s in (5, 5, 6)]
    a, b, c = (_scan_from(laser, 0.0).ranges_m for laser in scans)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_the_laser_works_whatever_detector_the_world_uses():
    terrain = Terrain.from_segments([Flat(3.0)])
    skeleton = build_skeleton(terrain)
    world = dart.simulation.World()
    world.getConstraintSolver().setCollisionDetector(dart.collision.FCLCollisionDetector())
    world.addSkeleton(skeleton)
    world.step()
    scan = LaserRangeFinder([skeleton]).scan(sensor_pose([0.0, 0.0, LASER_HEIGHT_M]))
    assert np.isfinite(scan.ranges_m).sum() > 200


def test_a_50_mm_step_is_seen_ahead_and_flat_ground_reads_zero():
    _, laser = _laser([Flat(1.5), Steps((0.05, -0.05), (0.4, 0.4)), Flat(2.0)])  # edges at 1.5, 1.9
    for robot_x in (0.0, 0.3, 0.6):
        positions = robot_x + AHEAD_M
        _, x6 = terrain_ahead(_scan_from(laser, robot_x), positions)
        near_edge = np.min(np.abs(positions[:, None] - [1.5, 1.9]), axis=1)
        at_step, on_flat = near_edge < 0.06, near_edge > 0.1
        assert at_step.sum() >= 2 and np.all(np.isfinite(x6))
        np.testing.assert_allclose(x6[at_step], 0.05, atol=0.008)
        assert np.all(x6[on_flat] < 0.01)
        _, proven = terrain_ahead(_scan_from(laser, robot_x), positions, subtract_reading_errors=True)
        # at most the step, and short of it by at most the quantum (the two extreme hits' errors)
        assert np.all(proven[at_step] <= 0.05 + 1e-9) and np.all(proven[at_step] >= 0.05 - spec.LASER_ACCURACY_M)
        assert np.all(proven[on_flat] == 0.0)


@pytest.mark.parametrize("pitch_rad", [-0.03, 0.0, 0.03])
@pytest.mark.parametrize("height_m", [0.85, LASER_HEIGHT_M, 1.0])
def test_less_the_reading_errors_the_quantisation_alone_never_reads_as_a_step(pitch_rad, height_m):
    _, laser = _laser([Flat(4.0)])
    for robot_x in np.linspace(0.0, 0.1, 7):  # the range quanta fall differently on the ground each time
        scan = laser.scan(sensor_pose([robot_x, 0.0, height_m], pitch_rad))
        _, bare = terrain_ahead(scan, robot_x + AHEAD_M)
        _, proven = terrain_ahead(scan, robot_x + AHEAD_M, subtract_reading_errors=True)
        assert bare.max() > 0.002 and np.all(proven == 0.0)  # the spread scatters, what it proves does not


def test_the_reading_error_is_half_the_quantum_plus_two_sigmas_of_noise():
    _, exact = _laser([Flat(3.0)], accuracy_m=0.0)
    _, noisy = _laser([Flat(3.0)], noise_std_m=0.003)
    assert _scan_from(exact, 0.0).range_error_m == 0.0
    assert _scan_from(noisy, 0.0).range_error_m == pytest.approx(spec.LASER_ACCURACY_M / 2 + 0.006)
    scan = _scan_from(noisy, 0.0)
    vertical = np.abs(scan.directions[np.isfinite(scan.ranges_m), 2])
    np.testing.assert_allclose(scan.hit_height_errors_m, scan.range_error_m * vertical)


@pytest.mark.parametrize("seed", range(4))
def test_10_mm_cushions_are_not_seen_as_steps(seed):
    cushions = RoughGround(0.6, height_range_m=(0.008, 0.012), seed=seed)
    terrain, laser = _laser([Flat(0.4), cushions, Flat(2.0)])
    positions = np.arange(0.4, 1.0, 0.02)
    assert np.ptp(terrain.height_at(np.arange(0.4, 1.0, 0.005), 0.0)) >= 0.008  # they are there
    for robot_x in (0.0, 0.2):
        _, x6 = terrain_ahead(_scan_from(laser, robot_x), positions)
        assert np.all(np.isfinite(x6)) and np.all(x6 < 0.02)


def test_paper_experiment_cushions_stay_below_and_steps_above_the_step_threshold():
    course = load_course("paper_experiment")
    laser = LaserRangeFinder([build_skeleton(course.terrain())])
    _, x6 = terrain_ahead(_scan_from(laser, 0.0), [0.45, 0.6, 0.75, 1.5, 1.8])
    assert np.all(x6[:3] < 0.02) and np.all(x6[3:] > 0.04)


def test_slope_ahead_is_estimated_within_0_02_rad():
    _, laser = _laser([Flat(0.5), Slope(0.1, ramp_m=2.5, top_m=1.0)])
    for robot_x in (0.0, 0.3):
        positions = robot_x + AHEAD_M
        x5, _ = terrain_ahead(_scan_from(laser, robot_x), positions)
        on_ramp = positions > 0.5 + 0.2
        np.testing.assert_allclose(x5[on_ramp], 0.1, atol=0.02)
        np.testing.assert_allclose(x5[positions < 0.5 - 0.2], 0.0, atol=0.02)


def test_no_hits_give_nan():
    _, laser = _laser([Flat(6.0)])
    x5, x6 = terrain_ahead(_scan_from(laser, 0.0), [1.0, 4.5])  # 4.5 m is out of range
    assert np.isfinite([x5[0], x6[0]]).all() and np.isnan([x5[1], x6[1]]).all()
    x5, x6 = terrain_ahead(_scan_from(laser, 0.0, pitch_rad=-math.pi / 2), [1.0])  # looking up
    assert np.isnan(x5).all() and np.isnan(x6).all()


def test_a_shadow_too_wide_to_bridge_gives_nan():
    _, laser = _laser([Flat(1.0), Steps((0.3, -0.3), (0.3, 2.0))])  # a 0.3 m block hides what is behind it
    _, x6 = terrain_ahead(_scan_from(laser, 0.0), [0.5, 1.4])
    assert x6[0] < 0.01 and np.isnan(x6[1])


def _terrain_ahead_loop(scan, positions_x_m, foot_length_m=FOOT_LENGTH_M, slope_window_m=2 * FOOT_LENGTH_M,
                       smoothing_hits=5, max_gap_m=0.3, subtract_reading_errors=False):
    """The reference: :func:`terrain_ahead` as it was before it was vectorised, one position at a time."""
    positions = np.atleast_1d(np.asarray(positions_x_m, dtype=float))
    hits = scan.hits_m
    order = np.argsort(hits[:, 0], kind="stable")
    x, z = hits[order, 0], hits[order, 2]
    slope = np.full(positions.shape, np.nan)
    step = np.full(positions.shape, np.nan)
    if len(x) < max(3, smoothing_hits):
        return slope, step
    half = smoothing_hits // 2
    padded = np.pad(z, half, mode="edge")
    profile = np.median(np.lib.stride_tricks.sliding_window_view(padded, smoothing_hits), axis=1)
    if subtract_reading_errors:
        padded = np.pad(scan.hit_height_errors_m[order], half, mode="edge")
        error = np.max(np.lib.stride_tricks.sliding_window_view(padded, smoothing_hits), axis=1)
    else:
        error = np.zeros_like(z)
    gap_starts = x[:-1][np.diff(x) > max_gap_m]
    gap_ends = x[1:][np.diff(x) > max_gap_m]

    def covered(low, high):
        return x[0] <= low and high <= x[-1] and not np.any((gap_starts < high) & (gap_ends > low))

    def at(q):
        j = min(int(np.searchsorted(x, q, side="right")) - 1, len(x) - 2)
        return j if profile[j] <= profile[j + 1] else j + 1

    for i, p in enumerate(positions):
        low, high = p - foot_length_m / 2, p + foot_length_m / 2
        if covered(low, high):
            under_foot = np.append(np.flatnonzero((x >= low) & (x <= high)), [at(low), at(high)])
            heights, errors = profile[under_foot], error[under_foot]
            step[i] = max(0.0, np.max(heights - errors) - np.min(heights + errors))
        low, high = p - slope_window_m / 2, p + slope_window_m / 2
        if covered(low, high):
            inside = (x >= low) & (x <= high)
            if inside.sum() >= 3:
                slope[i] = math.atan(np.polyfit(x[inside], z[inside], 1)[0])
    return slope, step


def _assert_as_the_loop(scan, positions, **options):
    """:func:`terrain_ahead` gives the loop's x6 exactly and its x5 to 1e-12 rad, NaN where the loop's is."""
    x5, x6 = terrain_ahead(scan, positions, **options)
    loop_x5, loop_x6 = _terrain_ahead_loop(scan, positions, **options)
    np.testing.assert_array_equal(x6, loop_x6, err_msg=str(options))
    np.testing.assert_allclose(x5, loop_x5, rtol=0, atol=1e-12, err_msg=str(options))
    return x5, x6


def _random_segments(rng):
    """Flat ground, then three of: a block (low steps, or one high enough to cast a shadow), cushions, a ramp."""
    segments = [Flat(rng.uniform(0.2, 1.0))]
    for kind in rng.choice(["steps", "rough", "slope"], 3):
        if kind == "steps":
            height = rng.choice([0.01, 0.05, 0.1, 0.3])
            segments.append(Steps((height, -height), tuple(rng.uniform(0.1, 0.6, 2))))
        elif kind == "rough":
            segments.append(RoughGround(rng.uniform(0.3, 1.0), seed=int(rng.integers(1000))))
        else:
            segments.append(Slope(rng.uniform(0.0, 0.2), ramp_m=rng.uniform(0.3, 1.0), top_m=0.3, descend=True))
    return segments + [Flat(3.0)]


@pytest.mark.parametrize("seed", range(8))
def test_terrain_ahead_gives_what_the_per_position_loop_gave(seed):
    rng = np.random.default_rng(seed)
    _, laser = _laser(_random_segments(rng), noise_std_m=rng.choice([0.0, 0.003]),
                      accuracy_m=rng.choice([0.0, spec.LASER_ACCURACY_M]), seed=seed)
    scan = laser.scan(sensor_pose([rng.uniform(-0.5, 1.0), 0.0, rng.uniform(0.5, 1.0)], rng.uniform(-0.1, 1.1)))
    x = np.sort(scan.hits_m[:, 0])
    max_gap_m = rng.uniform(0.05, 0.5)
    gaps = np.flatnonzero(np.diff(x) > max_gap_m)
    positions = np.concatenate([
        rng.uniform(-1.0, 5.0, 20),  # behind the first hit and past the range too
        x[-1] + rng.uniform(-0.2, 0.5, 4),  # about the last hit
        (x[gaps] + x[gaps + 1]) / 2, x[gaps], x[gaps + 1],  # in and at the gaps
        rng.choice(x, 4), rng.choice(x, 2) + FOOT_LENGTH_M / 2, [np.nan],  # on hits, a window's end on a hit
    ])
    assert np.any(np.isfinite(_assert_as_the_loop(scan, positions)[1]))  # the defaults
    for smoothing_hits in (1, 3, 5, 9):
        for subtract_reading_errors in (False, True):
            _assert_as_the_loop(scan, positions, smoothing_hits=smoothing_hits, max_gap_m=max_gap_m,
                                subtract_reading_errors=subtract_reading_errors,
                                foot_length_m=rng.uniform(0.02, 0.3), slope_window_m=rng.uniform(0.05, 0.6))


def _scan_of(hits_m, origin_m=(0.0, 0.0, 1.0), range_error_m=0.005):
    """A scan whose finite readings hit exactly ``hits_m`` (n, 2: x, z), in that beam order, and a miss.

    Its directions are the offsets from the origin and its ranges 1, so that
    the hits are exact: an origin and hits on a binary grid stay on it.
    """
    origin = np.asarray(origin_m, dtype=float)
    hits = np.array([[x, 0.0, z] for x, z in hits_m]).reshape(-1, 3)
    directions = np.vstack([hits - origin, [1.0, 0.0, 0.0]])
    return Scan(origin, directions, np.append(np.ones(len(hits)), np.nan), range_error_m)


@pytest.mark.parametrize("n_hits", [0, 1, 2, 3, 4, 5, 8, 40])
def test_few_hits_and_windows_ending_on_hits_give_what_the_loop_gave(n_hits):
    rng = np.random.default_rng(n_hits)
    grid_m = 1 / 64  # hits 0-2 grid steps apart, or 4 (a gap): ties, and windows that end on hits exactly
    x = rng.permutation(np.cumsum(rng.choice([0, 1, 2, 4], n_hits, p=[0.2, 0.4, 0.3, 0.1]))) * grid_m
    scan = _scan_of(np.column_stack([x, rng.integers(0, 8, n_hits) / 128]))
    assert np.array_equal(np.sort(scan.hits_m[:, 0]), np.sort(x))
    positions = np.arange(-4, 2 * x.max(initial=0) / grid_m + 5) * grid_m / 2
    for smoothing_hits in (1, 3, 5, 7):
        for subtract_reading_errors in (False, True):
            x5, x6 = _assert_as_the_loop(scan, positions, foot_length_m=3 * grid_m, slope_window_m=4 * grid_m,
                                         max_gap_m=3 * grid_m, smoothing_hits=smoothing_hits,
                                         subtract_reading_errors=subtract_reading_errors)
            if n_hits < max(3, smoothing_hits):
                assert np.isnan(x5).all() and np.isnan(x6).all()


def test_hits_at_one_x_fit_no_slope():
    scan = _scan_of([(0.0, 0.0), (0.25, 0.0), (0.25, 0.01), (0.25, 0.02), (0.5, 0.0)])  # a 20 mm face at 0.25 m
    x5, x6 = terrain_ahead(scan, [0.25], smoothing_hits=1)
    assert np.isnan(x5[0]) and x6[0] == pytest.approx(0.02)
    # the loop's np.polyfit gave a rank-deficient fit there, 0.02 rad: the mean height over twice the x of the face
    with pytest.warns(np.exceptions.RankWarning):
        assert _terrain_ahead_loop(scan, [0.25], smoothing_hits=1)[0][0] == pytest.approx(math.atan(0.01 / 0.5))


CRAWL_HEAD = (0.55, 1.05)  # about the crawl's head: height [m] and the torso's 1.05 rad forward pitch


@pytest.mark.parametrize("height_m, pitch_rad", [(LASER_HEIGHT_M, 0.0), CRAWL_HEAD])
def test_step_edges_are_found_where_the_paper_steps_are(height_m, pitch_rad):
    _, laser = _laser([Flat(0.8), Steps((0.05, -0.05), (0.3, 0.3)), Flat(1.0)])
    errors = []
    for robot_x in np.arange(0.0, 0.75, 0.05):
        edges = step_edges_x_m(laser.scan(sensor_pose([robot_x, 0.0, height_m], pitch_rad)))
        assert len(edges) == 2, (robot_x, edges)  # the up edge and the down edge, nothing else
        errors += (edges - [0.8, 1.1]).tolist()
    assert np.median(np.abs(errors)) < 0.01
    assert np.max(np.abs(errors)) < 0.04  # docs/simulation.md: about 1 cm, 3.5 cm at worst


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("height_m, pitch_rad", [(LASER_HEIGHT_M, 0.0), CRAWL_HEAD])
def test_flat_ground_and_the_paper_cushions_show_no_step_edge(seed, height_m, pitch_rad):
    _, laser = _laser([Flat(0.8), replace(paper_cushions(), seed=seed), Flat(1.0)])
    for robot_x in np.arange(0.0, 1.6, 0.1):
        assert step_edges_x_m(laser.scan(sensor_pose([robot_x, 0.0, height_m], pitch_rad))).size == 0, robot_x
