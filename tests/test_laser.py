"""The laser range finder and the terrain ahead (x5, x6) it yields."""

import math
from dataclasses import replace

import dartpy as dart
import numpy as np
import pytest

from robot.sim import body_spec as spec
from robot.sim.course import load_course, paper_cushions
from robot.sim.laser import LaserRangeFinder, sensor_pose, step_edges_x_m, terrain_ahead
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
