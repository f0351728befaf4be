"""The biped <-> quadruped transition in DART: both ways on flat ground, statically balanced."""

import numpy as np
import pytest

from robot.episode.falls import FallDetector
from robot.episode.ground_truth import support_margin_m
from robot.episode.observe import attach_sensing
from robot.gait.biped import BipedWalker
from robot.gait.crawl import CrawlStance, CrawlWalker
from robot.gait.transition import Transition
from robot.sim.body import build_robot
from robot.sim.sensors import (
    BOTTOM_Z_M,
    limb_vertical_forces_n,
    torso_tilt_rad,
)
from robot.sim.terrain import Flat, Terrain, build_skeleton
from robot.sim.world import Simulation

pytestmark = pytest.mark.slow  # DART episodes

#: The contact solver splits a four-limb load anew every 1 ms step, so a loaded limb reads 0 now and then:
#: the margin counts over 20 ms windows (the best instant of each).
WINDOW_STEPS = 20


def run(to):
    sim = Simulation([build_skeleton(Terrain.from_segments([Flat(3.0)]))])
    robot = sim.robot
    start = (BipedWalker(robot) if to == "quadruped" else CrawlWalker(robot)).initial_positions(0.001)
    robot.skeleton.setPositions(start)
    _, sensed = attach_sensing(sim, start)
    for _ in range(300 if to == "quadruped" else 1000):
        sim.step(start[sorted(robot.dof.values())])
    transition = Transition(build_robot(), sensed.positions(), to=to)
    detector, start_s, step = FallDetector(), sim.time_s, 0
    margins, windows, references, final_loads, event = [], [], [], [], None
    while not transition.done(sim.time_s - start_s) and event is None:
        if step % 2 == 0:
            targets, rates, reference = transition.targets(sim.time_s - start_s, sensed)
            references.append(reference)
        sim.step(targets, rates)
        step += 1
        margins.append(support_margin_m(robot))
        if step % WINDOW_STEPS == 0:
            windows.append(np.nanmax(margins[-WINDOW_STEPS:]))
            event = detector.check(sim, tilt_reference_rad=reference.torso_tilt_rad)
        if sim.time_s - start_s > transition.duration_s - 0.2:
            final_loads.append(limb_vertical_forces_n(robot))
    loads = {limb: np.mean([loads[limb] for loads in final_loads]) for limb in final_loads[0]}
    return {"sim": sim, "sensed": sensed, "event": event, "duration_s": sim.time_s - start_s, "windows": windows,
            "references": references, "loads": loads, "targets": targets}


@pytest.fixture(scope="module")
def down():
    return run("quadruped")


@pytest.fixture(scope="module")
def up():
    return run("biped")


def soles_middle(robot):
    return np.mean([s.getWorldTransform().multiply([0.0, 0.0, BOTTOM_Z_M["sole"]]) for s in robot.soles.values()],
                   axis=0)


def test_down_on_all_fours_without_a_fall_in_about_12_s(down):
    assert down["event"] is None
    assert down["duration_s"] == pytest.approx(12.0, abs=0.5)


def test_it_ends_in_the_crawl_stance_on_four_loaded_limbs(down):
    robot = down["sim"].robot
    stance = CrawlStance()
    pelvis = robot.pelvis.getWorldTransform().translation() - soles_middle(robot)
    assert pelvis[[0, 2]] == pytest.approx(stance.pelvis_m, abs=0.02)
    assert torso_tilt_rad(robot) == pytest.approx(stance.pelvis_pitch_rad + stance.lumbar_pitch_rad, abs=0.05)
    assert min(down["loads"].values()) > 15.0


def test_the_crawl_takes_over_without_a_jump(down):
    targets, _, _ = CrawlWalker.from_robot(build_robot(), down["sensed"]).targets(0.0, down["sensed"])
    assert np.abs(targets - down["targets"]).max() < 0.05


def test_up_on_two_feet_without_a_fall_in_about_12_s(up):
    assert up["event"] is None
    assert up["duration_s"] == pytest.approx(12.0, abs=0.5)


def test_it_ends_standing_on_both_soles_hands_free(up):
    robot = up["sim"].robot
    standing = BipedWalker(robot).initial_positions(0.0)
    q = robot.skeleton.getPositions()
    actuated = sorted(robot.dof.values())
    assert np.abs(q[actuated] - standing[actuated]).max() < 0.05
    assert torso_tilt_rad(robot) < 0.05
    loads = up["loads"]
    assert min(loads["left_sole"], loads["right_sole"]) > 80.0
    assert max(loads["left_hand"], loads["right_hand"]) < 1.0


@pytest.mark.parametrize("which", ["down", "up"])
def test_the_cog_stays_inside_the_support_polygon_with_margin(which, request):
    windows = np.array(request.getfixturevalue(which)["windows"])
    assert np.nanmin(windows) > 0.02


@pytest.mark.parametrize("which", ["down", "up"])
def test_the_reference_is_a_transition_without_decision_points(which, request):
    references = request.getfixturevalue(which)["references"]
    assert all(r.phase == "transition" and r.step_index == 0 and not r.is_double_support for r in references)
    assert {len(r.stance) for r in references} >= {2, 3, 4}
    # The plan's COG projection is static: its ZMP is the COG on the ground.
    assert all(np.allclose(r.zmp_m[:2], r.cog_position_m[:2]) for r in references)
