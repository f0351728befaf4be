"""Compliant contacts: the rubber pads under the limb ends and the sprung foam tiles of soft ground."""

import numpy as np
import pytest

from robot.sim import body_spec
from robot.sim.body import standing_positions
from robot.sim.sensors import sole_normal_forces_n
from robot.sim.terrain import Flat, RoughGround, Terrain, build_skeleton, tile_stiffness_n_per_m
from robot.sim.world import GRAVITY_MPS2, Simulation, placed

from script_modules import load_script


def _stand(sim, seconds, offset_m=(0.0, 0.0), ground_z_m=0.0005):
    robot = sim.robot
    q = placed(standing_positions(robot, ground_z_m=ground_z_m), 0.0, [*offset_m, 0.0])
    robot.skeleton.setPositions(q)
    targets = q[sorted(robot.dof.values())]
    for _ in range(round(seconds / sim.time_step_s)):
        sim.step(targets)
    return targets


@pytest.fixture(scope="module")
def standing():
    sim = Simulation([build_skeleton(Terrain.from_segments([Flat(1.0)]))])
    _stand(sim, 1.5)
    return sim


def test_each_pad_compresses_by_its_contact_load_over_its_stiffness(standing):
    robot = standing.robot
    result = standing.world.getLastCollisionResult()
    load_n = {}
    for i in range(result.getNumContacts()):
        contact = result.getContact(i)
        body = contact.collisionObject2.getShapeFrame().getBodyNode().getName()
        load_n[body] = load_n.get(body, 0.0) - contact.force[2]  # the terrain is object 1: the robot gets -force
    positions = robot.skeleton.getPositions()
    stiffness = dict(zip(robot.pad_dofs, robot.pad_stiffness_n_per_m))
    pads = [pad for end in ("left_sole", "right_sole") for pad in robot.pads[end]]
    assert set(load_n) == {pad.getName() for pad in pads}  # only the soles' pads touch the ground
    for pad in pads:
        dof = pad.getParentJoint().getIndexInSkeleton(0)
        x, k = positions[dof], stiffness[dof]
        spring_n = load_n[pad.getName()] - pad.getMass() * GRAVITY_MPS2
        assert x > 0 and k * x == pytest.approx(spring_n, rel=0.02), pad.getName()


def test_the_sole_sensor_reads_half_the_weight_through_the_pads(standing):
    robot = standing.robot
    pads_kg = sum(pad.getMass() for pad in robot.pads["left_sole"])
    half_n = (robot.skeleton.getMass() / 2 - pads_kg) * GRAVITY_MPS2  # the sensor is above the pads
    for side, force in sole_normal_forces_n(robot).items():
        assert force == pytest.approx(half_n, rel=0.01), side


def test_the_pads_keep_the_total_mass_and_the_contacts_name_the_limb_end(standing):
    assert standing.robot.skeleton.getMass() == pytest.approx(body_spec.total_mass_kg())
    assert set(standing.contacts()) == {("terrain", "left_sole"), ("terrain", "right_sole")}


def test_each_pad_touches_flat_ground_at_one_point_in_its_outer_corner(standing):
    result = standing.world.getLastCollisionResult()
    assert result.getNumContacts() == 8  # eight pads, one sphere each
    inset_m = body_spec.PAD_CONTACT_RADIUS_M
    half = np.array(body_spec.SOLE.size_m[:2]) / 2 - inset_m
    for i in range(result.getNumContacts()):
        contact = result.getContact(i)
        sole = standing.robot.skeleton.getBodyNode(
            standing.robot.limb_end_of(contact.collisionObject2.getShapeFrame().getBodyNode().getName()))
        point = sole.getWorldTransform().inverse().multiply(contact.point)
        np.testing.assert_allclose(np.abs(point[:2]), half, atol=2e-4)


def test_a_sole_whose_front_pads_hang_over_a_tile_edge_stands_on_it():
    terrain = _one_tile()
    y_centre = _tile_centre(terrain)[1]
    front_edge_m = terrain.blocks[terrain.soft][0][1]
    # the front pads' spheres centred half a radius past the edge: they touch it on their rounded side
    sole_x_m = front_edge_m - body_spec.SOLE.size_m[0] / 2 + 1.5 * body_spec.PAD_CONTACT_RADIUS_M
    sim = Simulation([build_skeleton(terrain)])
    _stand(sim, 1.0, (sole_x_m, y_centre), ground_z_m=0.0105)
    robot = sim.robot
    assert sim.contacts().count(("terrain_tile_0", "left_sole")) == 4
    assert set(sim.contacts()) == {("terrain_tile_0", "left_sole"), ("terrain_tile_0", "right_sole")}
    deflection = float(sim.terrain[0].getPositions()[0])
    weight_n = robot.skeleton.getMass() * GRAVITY_MPS2
    assert deflection == pytest.approx(weight_n / tile_stiffness_n_per_m(0.25, 0.25, 0.01), rel=0.05)
    pads = [pad.getParentJoint().getIndexInSkeleton(0) for pad in robot.pads["left_sole"]]
    assert (robot.skeleton.getPositions()[pads] > 0).all()  # all four pads loaded


def _one_tile() -> Terrain:
    """A single 0.25 m x 0.25 m foam tile, 10 mm thick, wide enough for both soles."""
    tile = RoughGround(0.5, height_range_m=(0.01, 0.01), size_range_m=(0.25, 0.25), density_per_m2=4.0,
                       width_m=0.5, soft=True)
    return Terrain.from_segments([tile], start_x_m=-0.25)


def test_a_tile_deflects_by_the_robots_weight_over_its_stiffness():
    terrain = _one_tile()
    assert terrain.soft.sum() == 1 and float(terrain.height_at(*_tile_centre(terrain))) == pytest.approx(0.01)
    sim = Simulation([build_skeleton(terrain)])
    _stand(sim, 1.5, _tile_centre(terrain), ground_z_m=0.0105)
    deflection = float(sim.terrain[0].getPositions()[0])
    weight_n = sim.robot.skeleton.getMass() * GRAVITY_MPS2
    assert deflection == pytest.approx(weight_n / tile_stiffness_n_per_m(0.25, 0.25, 0.01), rel=0.05)
    assert {pair[0] for pair in sim.contacts()} == {"terrain_tile_0"}


def _tile_centre(terrain):
    x_min, x_max, y_min, y_max = terrain.blocks[terrain.soft][0][:4]
    return (x_min + x_max) / 2, (y_min + y_max) / 2


def test_a_saved_state_replays_the_tiles_too():
    terrain = _one_tile()
    sim = Simulation([build_skeleton(terrain)])
    targets = _stand(sim, 0.05, _tile_centre(terrain), ground_z_m=0.0105)
    state = sim.save()
    for _ in range(30):
        sim.step(targets)
    first = sim.terrain[0].getPositions().copy(), sim.robot.skeleton.getPositions().copy()
    sim.restore(state)
    for _ in range(30):
        sim.step(targets)
    np.testing.assert_array_equal(sim.terrain[0].getPositions(), first[0])
    np.testing.assert_array_equal(sim.robot.skeleton.getPositions(), first[1])


def test_rigid_rough_ground_has_no_tiles():
    terrain = Terrain.from_segments([RoughGround(0.6)])
    assert not terrain.soft.any()
    assert not build_skeleton(terrain).isMobile()


def _contact_loads_script():
    return load_script("scripts/contact_loads.py")


@pytest.mark.slow
def test_steady_single_support_loads_stay_within_half_and_one_and_a_half_body_weights():
    # 95.2-97.0 % on rigid soles (scripts/contact_loads.py, 2026-12-17), 100 % on the pads
    result = _contact_loads_script().stance_loads("flat", 0.08, 8.0, 0.1)
    assert result["outcome"] == "walking" and result["samples"] > 2000
    assert result["share_within_0_5_1_5"] >= 0.95
