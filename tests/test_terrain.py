"""Terrain segments: seeded generation, ground truth against DART, contact and friction."""

import math

import dartpy as dart
import numpy as np
import pytest

from robot.sim.laser import terrain_collision_group
from robot.sim.terrain import (
    Bumps,
    Flat,
    InvalidTerrainError,
    RoughGround,
    Slope,
    Steps,
    Terrain,
    build_skeleton,
)

EVERY_KIND = (
    Flat(0.5),
    RoughGround(0.6, seed=3),
    Bumps(1.0, positions_m=(0.5,)),
    Steps(rises_m=(0.05, 0.05, -0.05), treads_m=(0.3, 0.3, 0.3)),
    Slope(angle_rad=-0.1, ramp_m=0.4, top_m=0.2),  # down from the 50 mm level
    Slope(angle_rad=0.1, ramp_m=0.8, top_m=0.3, descend=True),
    Flat(0.3, friction=0.4),
)
DETECTORS = {
    "bullet": dart.collision.BulletCollisionDetector,
    "fcl": dart.collision.FCLCollisionDetector,
    "dart": dart.collision.DARTCollisionDetector,
}


def test_same_seed_same_terrain_and_another_seed_another():
    a, b, c = (RoughGround(1.0, density_per_m2=30, seed=s) for s in (7, 7, 8))
    assert np.array_equal(a.boxes_m(), b.boxes_m())
    assert np.array_equal(Terrain.from_segments([a]).blocks, Terrain.from_segments([b]).blocks)
    assert not np.array_equal(a.boxes_m(), c.boxes_m())


def test_rough_ground_boxes_stay_inside_their_segment_and_ranges():
    rough = RoughGround(0.8, height_range_m=(0.005, 0.015), size_range_m=(0.05, 0.2), density_per_m2=50, seed=1)
    x_min, x_max, y_min, y_max, height = rough.boxes_m().T
    assert len(height) == round(50 * 0.8 * 1.0)
    assert x_min.min() >= 0 and x_max.max() <= 0.8 and y_min.min() >= -0.5 and y_max.max() <= 0.5
    assert 0.005 <= height.min() and height.max() <= 0.015
    assert 0.05 <= (x_max - x_min).min() and (x_max - x_min).max() <= 0.2


def test_levels_follow_the_segments():
    terrain = Terrain.from_segments(EVERY_KIND)
    # Flat 0-0.5, rough 0.5-1.1, bumps 1.1-2.1 (centre 1.6), steps 2.1-3.0, slopes 3.0-3.6 and 3.6-5.5.
    x = np.array([-2.0, 0.25, 1.6, 2.2, 2.5, 2.9, 3.2, 3.5, 4.4, 4.6, 5.5, 5.7, 20.0])
    low = 0.05 - 0.4 * math.tan(0.1)  # after the first slope
    top = low + 0.8 * math.tan(0.1)
    expected = [0.0, 0.0, 0.01, 0.05, 0.10, 0.05, 0.05 - 0.2 * math.tan(0.1), low, top, top, low, low, np.nan]
    np.testing.assert_allclose(terrain.height_at(x, 0.0), expected, atol=1e-12)
    np.testing.assert_allclose(terrain.slope_at([3.2, 3.9, 5.0, 5.7], 0.0), [-0.1, 0.1, -0.1, 0.0], atol=1e-12)


def test_height_at_agrees_with_ray_casts_onto_the_dart_terrain():
    terrain = Terrain.from_segments(EVERY_KIND, start_x_m=0.2)
    skeleton = build_skeleton(terrain)
    _detector, group = terrain_collision_group([skeleton])
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.uniform(-0.5, terrain.end_x_m + 0.5, 1500), np.linspace(0, terrain.end_x_m, 500)])
    y = rng.uniform(-0.5, 0.5, x.size)
    option, result = dart.collision.RaycastOption(), dart.collision.RaycastResult()
    cast = np.empty(x.size)
    for i in range(x.size):
        result.clear()
        assert group.raycast(np.array([x[i], y[i], 1.0]), np.array([x[i], y[i], -1.0]), option, result)
        cast[i] = result.mRayHits[0].mPoint[2]
    np.testing.assert_allclose(cast, terrain.height_at(x, y), atol=1e-3)


def _level_spot(terrain, x_range, radius_m):
    """A point in x_range (y in [-0.3, 0.3]) where the ground is level within radius_m."""
    rng = np.random.default_rng(1)
    ring = radius_m * np.exp(1j * np.linspace(0, 2 * np.pi, 24, endpoint=False))
    for x, y in zip(rng.uniform(*x_range, 2000), rng.uniform(-0.3, 0.3, 2000)):
        around = terrain.height_at(x + np.r_[0, ring.real, ring.real / 2], y + np.r_[0, ring.imag, ring.imag / 2])
        if np.ptp(around) == 0 and terrain.slope_at(x, y) == 0:
            return x, y
    raise AssertionError("no level spot")


def _drop(terrain, shape, position_m, detector, pitch_rad=0.0, seconds=0.6):
    """Drop a 1 kg body from position_m onto the terrain; return its final pose and speed."""
    world = dart.simulation.World()
    world.setTimeStep(0.001)
    world.getConstraintSolver().setCollisionDetector(DETECTORS[detector]())
    world.addSkeleton(build_skeleton(terrain))
    probe = dart.dynamics.Skeleton("probe")
    _, body = probe.createFreeJointAndBodyNodePair()
    node = body.createShapeNode(shape)
    node.createCollisionAspect()
    node.createDynamicsAspect()
    body.setMass(1.0)
    world.addSkeleton(probe)
    probe.setPositions(np.r_[0.0, pitch_rad, 0.0, position_m])
    for _ in range(int(seconds / 0.001)):
        world.step()
    return body.getWorldTransform().matrix(), np.linalg.norm(probe.getVelocities())


@pytest.mark.parametrize("detector", sorted(DETECTORS))
@pytest.mark.parametrize(
    "segments, x_range",
    [
        ([Flat(1.0)], (0.2, 0.8)),
        ([RoughGround(1.0, density_per_m2=15, seed=2)], (0.1, 0.9)),  # on a cushion or between
        ([Bumps(1.0, positions_m=(0.5,))], (0.45, 0.55)),  # on the bump's top
        ([Flat(0.3), Steps((0.05, 0.05), (0.3, 0.3))], (0.35, 0.85)),  # on a tread
    ],
    ids=["flat", "rough", "bumps", "steps"],
)
def test_a_sphere_dropped_on_level_terrain_rests_on_it(segments, x_range, detector):
    terrain = Terrain.from_segments(segments)
    radius = 0.03
    x, y = _level_spot(terrain, x_range, radius)
    ground = float(terrain.height_at(x, y))
    pose, speed = _drop(terrain, dart.dynamics.SphereShape(radius), [x, y, ground + 0.1], detector)
    assert speed < 0.02
    assert pose[2, 3] == pytest.approx(ground + radius, abs=2e-3)
    assert np.hypot(pose[0, 3] - x, pose[1, 3] - y) < 2e-3


@pytest.mark.parametrize("detector", sorted(DETECTORS))
def test_a_box_dropped_on_a_slope_rests_on_the_plane(detector):
    angle = 0.2
    terrain = Terrain.from_segments([Flat(0.5), Slope(angle, ramp_m=1.0, top_m=0.3)])
    half = 0.03
    x = 1.0
    start = [x, 0.0, float(terrain.height_at(x, 0.0)) + half / math.cos(angle) + 0.01]
    pose, speed = _drop(terrain, dart.dynamics.BoxShape(np.full(3, 2 * half)), start, detector, pitch_rad=-angle)
    assert speed < 0.02
    centre = pose[:3, 3]
    distance = (centre[2] - terrain.height_at(centre[0], centre[1])) * math.cos(angle)  # normal to the plane
    assert distance == pytest.approx(half, abs=2e-3)
    assert abs(centre[0] - x) < 0.01  # friction 1 holds it on a 0.2 rad slope


def test_friction_is_set_per_segment_on_the_shapes():
    segments = [Flat(0.5, friction=0.3), RoughGround(0.5, seed=1, friction=0.6), Slope(0.1, 0.5, friction=0.9)]
    terrain = Terrain.from_segments(segments)
    body = build_skeleton(terrain).getBodyNode(0)
    seen = set()
    for i in range(body.getNumShapeNodes()):
        node = body.getShapeNode(i)
        mu = node.getDynamicsAspect().getFrictionCoeff()
        top = node.getWorldTransform().translation()
        if abs(top[0]) < 1.5:  # within the course, not the ground beyond
            x, y = top[0], np.clip(top[1], -0.5, 0.5)
            assert mu == pytest.approx(terrain.friction_at(x, y)), (i, top)
            seen.add(round(mu, 6))
    assert seen == {0.3, 0.6, 0.9}
    assert terrain.friction_at(-1.0, 0.0) == 1.0  # the ground behind the course keeps the default


def test_friction_decides_whether_a_box_slides_down_a_slope():
    angle = 0.3  # tan = 0.31

    def slide_m(friction):
        terrain = Terrain.from_segments([Flat(0.5), Slope(angle, ramp_m=1.0, top_m=0.3, friction=friction)])
        start = [1.0, 0.0, float(terrain.height_at(1.0, 0.0)) + 0.03 / math.cos(angle) + 0.002]
        pose, _ = _drop(terrain, dart.dynamics.BoxShape(np.full(3, 0.06)), start, "bullet", -angle, seconds=0.5)
        return 1.0 - pose[0, 3]

    assert abs(slide_m(1.0)) < 0.01
    assert slide_m(0.1) > 0.1


@pytest.mark.parametrize(
    "make, key",
    [
        (lambda: Flat(0.0), "length_m"),
        (lambda: Flat(1.0, friction=-0.1), "friction"),
        (lambda: RoughGround(1.0, height_range_m=(0.02, 0.01)), "height_range_m"),
        (lambda: RoughGround(1.0, seed=-1), "seed"),
        (lambda: Bumps(1.0, positions_m=(0.1,)), "positions_m[0]"),
        (lambda: Steps((0.05,), (0.3, 0.3)), "treads_m"),
        (lambda: Slope(1.0, 1.0), "angle_rad"),
        (lambda: Terrain.from_segments([Flat(1.0), Steps((-0.05,), (0.3,))]), "segments[1]"),
    ],
)
def test_bad_parameters_are_refused_naming_the_key(make, key):
    with pytest.raises(InvalidTerrainError, match=key.replace("[", r"\[")):
        make()
