"""The intermittent crawl in DART: fast checks that would fail if crawling broke."""

import dartpy as dart
import numpy as np
import pytest

from robot.episode.falls import FallDetector
from robot.episode.observe import attach_sensing
from robot.gait.crawl import (
    CYCLE,
    LIMBS,
    SPLAYED_STANCE,
    STANDING,
    CrawlStance,
    CrawlWalker,
    flat_hand_arm_angles_rad,
    limb_normal_forces_n,
    stance_positions,
)
from robot.gait.crawl.controllers import LoadControl
from robot.gait.crawl.phases import lifted, lowered, rise_acceleration
from robot.gait.kinematics import (
    arm_forward_kinematics,
    arm_inverse_kinematics,
    rotation_x,
    rotation_y,
    rotation_z,
)
from robot.gait.switcher import GaitSwitcher
from robot.sim.body import build_robot
from robot.sim.hardware import SensorSpec
from robot.sim.sensors import torso_heading_rad, torso_side_roll_rad
from robot.sim.terrain import Flat, Terrain, build_skeleton
from robot.sim.world import Simulation, placed

FALLS = FallDetector()  # judged against the crawl's planned torso tilt (CrawlReference.torso_tilt_rad)


def toe_out_rad(robot) -> dict[str, float]:
    """How far each sole's toes point outward from the torso's heading [rad]."""
    heading = torso_heading_rad(robot)
    yaws = {side: np.arctan2(*sole.getWorldTransform().rotation()[[1, 0], 0]) for side, sole in robot.soles.items()}
    return {"left": yaws["left"] - heading, "right": heading - yaws["right"]}


def crawl(speed_mps, seconds, commands=(), start_yaw_rad=0.0, start_stance=None, **walker_kwargs):
    """Crawl on flat ground from a start turned ``start_yaw_rad`` from the course's heading.

    ``commands`` are (time [s], function of the walker), each called at the
    first decision point from that time on, as the locomotion layer would.
    """
    sim = Simulation([build_skeleton(Terrain.from_segments([Flat(2.0)]))])
    q = stance_positions(sim.robot, start_stance or walker_kwargs.get("stance", CrawlStance()), (0.0, 0.0, 0.001))
    start = placed(q, start_yaw_rad, [0.0, 0.0, 0.0])
    sim.robot.skeleton.setPositions(start)
    _, sensed = attach_sensing(sim, start)
    walker = CrawlWalker.from_robot(sim.robot, sensed, speed_mps=speed_mps, start_stance=start_stance,
                                    **walker_kwargs)
    commands = list(commands)
    trace, reference = [], None
    for k in range(round(seconds / sim.time_step_s)):
        if k % 2 == 0:  # the controller every 2 ms, as in robot.episode
            if commands and sim.time_s >= commands[0][0] and reference is not None and reference.is_double_support:
                commands.pop(0)[1](walker)
            targets, rates, reference = walker.targets(sim.time_s, sensed)
        sim.step(targets, rates)
        if k % 20 == 0:
            if event := FALLS.check(sim, tilt_reference_rad=reference.torso_tilt_rad):
                return event, trace
            ends = {limb: body.getWorldTransform().translation().copy()
                    for limb, body in zip(LIMBS, (sim.robot.soles["left"], sim.robot.hands["left"],
                                                  sim.robot.soles["right"], sim.robot.hands["right"]))}
            trace.append((reference, walker.limb_loads_n(), sim.robot.skeleton.getCOM().copy(), ends,
                          torso_heading_rad(sim.robot), toe_out_rad(sim.robot)))
    return None, trace


@pytest.fixture(scope="module")
def flat_crawl():
    return crawl(0.025, 12.0)


@pytest.fixture(scope="module")
def stop_and_go():
    """Stop at 4 s, start again at 12 s."""
    return crawl(0.025, 16.0, commands=[(4.0, lambda walker: walker.set_speed(0.0)),
                                        (12.0, lambda walker: walker.set_speed(0.025))])


@pytest.fixture(scope="module")
def into_splayed():
    """From the default stance into the splayed one, the start turned 0.15 rad off the course."""
    return crawl(0.025, 12.0, start_yaw_rad=0.15, start_stance=CrawlStance(), stance=SPLAYED_STANCE)


@pytest.fixture(scope="module")
def back_and_stop():
    """Splayed at the fastest commanded speed, then back to the default stance and a stop, as before a transition."""
    def back(walker):
        walker.change_stance(CrawlStance())
        walker.set_speed(0.0)
    return crawl(0.0375, 20.0, commands=[(7.0, back)], stance=SPLAYED_STANCE)


def test_the_arm_inverse_kinematics_places_the_hand_flat():
    shoulder, torso = np.array([0.1, 0.16, 0.40]), rotation_y(0.9)
    for hand in ([0.35, 0.20, 0.0], [0.30, 0.10, 0.05], [0.25, 0.16, -0.02]):
        position, rotation = arm_forward_kinematics("left", shoulder, torso,
                                                    arm_inverse_kinematics("left", shoulder, torso, hand))
        # The wrist is placed for a flat hand; the hand keeps the shoulder's roll, which shifts its bottom sideways.
        roll = np.arccos(rotation[2, 2])
        assert roll < 0.25
        assert np.allclose(position, hand, atol=1e-3 + 0.05 * roll)


def test_the_crawl_places_the_hand_level_with_the_shoulder_yaw():
    shoulder, torso = np.array([0.1, 0.16, 0.40]), rotation_y(1.05)
    for hand in ([0.35, 0.20, 0.0], [0.30, 0.10, 0.05], [0.40, 0.25, 0.0]):
        position, rotation = arm_forward_kinematics("left", shoulder, torso,
                                                    flat_hand_arm_angles_rad(shoulder, torso, hand))
        assert np.allclose(position, hand, atol=1e-9)
        assert rotation[2, 2] == pytest.approx(1.0, abs=1e-9)


def test_the_start_stance_stands_on_all_four_limbs():
    sim = Simulation([build_skeleton(Terrain.from_segments([Flat(1.0)]))])
    walker = CrawlWalker(sim.robot)
    start = walker.initial_positions(ground_z_m=0.001)
    sim.robot.skeleton.setPositions(start)
    _, sensed = attach_sensing(sim, start)
    targets = start[sorted(sim.robot.dof.values())]
    for _ in range(500):
        sim.step(targets)
    loads = limb_normal_forces_n(sensed)
    assert sum(loads.values()) == pytest.approx(sim.robot.skeleton.getMass() * 9.81, rel=0.05)
    assert min(loads.values()) > 20.0


def test_a_turn_of_the_pitched_trunk_does_not_read_as_a_roll():
    robot = build_robot()
    for yaw, roll in ((0.0, 0.0), (0.2, 0.0), (0.2, 0.1), (-0.3, -0.1)):
        q = np.zeros(robot.skeleton.getNumDofs())
        transform = dart.math.Isometry3()
        transform.set_rotation(rotation_z(yaw) @ rotation_x(roll) @ rotation_y(1.25))
        q[:6] = dart.dynamics.FreeJoint.convertToPositions(transform)
        robot.skeleton.setPositions(q)
        assert torso_side_roll_rad(robot) == pytest.approx(roll, abs=1e-9)


def test_the_splayed_stance_keeps_the_knees_high_and_clear_of_the_trunk():
    sim = Simulation([])
    robot = sim.robot
    robot.skeleton.setPositions(stance_positions(robot, SPLAYED_STANCE))
    for side in ("left", "right"):
        shank = robot.skeleton.getBodyNode(f"{side}_shank")
        knee = shank.getWorldTransform().multiply(shank.getParentJoint().getTransformFromChildBodyNode().translation())
        assert knee[2] > 0.15  # well above a 50 mm step
    result = dart.collision.CollisionResult()
    sim.world.checkCollision(sim.world.getConstraintSolver().getCollisionOption(), result)
    assert result.getNumContacts() == 0


def test_from_robot_takes_the_origin_where_the_soles_stand():
    sim = Simulation([])
    start = CrawlWalker(sim.robot, origin_m=(0.3, 0.1, 0.02)).initial_positions(ground_z_m=0.02)
    sim.robot.skeleton.setPositions(start)
    _, sensed = attach_sensing(sim, start, SensorSpec.ideal())  # 24-bit encoders: the pose to a micrometre
    assert np.allclose(CrawlWalker.from_robot(build_robot(), sensed).origin_m, [0.3, 0.1, 0.02], atol=1e-5)


def test_the_planned_rise_acceleration_is_the_second_derivative_of_the_rise():
    du = 1e-4
    for u in np.linspace(0.2, 1.05, 35):
        rise = [lifted(v) - lowered(v) for v in (u - du, u, u + du)]
        assert rise_acceleration(u) == pytest.approx((rise[0] - 2 * rise[1] + rise[2]) / du**2, abs=0.5)


class _Loads:
    """A state estimate that reads the same vertical force on every limb end."""

    def __init__(self, force_n):
        self.force_n = force_n

    def limb_vertical_forces_n(self):
        return dict.fromkeys(("left_sole", "right_sole", "left_hand", "right_hand"), self.force_n)


def test_the_load_control_takes_a_lowering_limb_ends_inertia_out_of_its_reading():
    loads = LoadControl(5e-5, 0.02, 235.0)
    loads.read(_Loads(30.0), 0.0, {"left_rear": 30.0, "left_front": 40.0})
    assert loads.loads_n == {"left_rear": 0.0, "left_front": 0.0, "right_rear": 30.0, "right_front": 30.0}


def test_decision_points_come_every_half_stride():
    assert CrawlWalker.step_length_m(0.025) == pytest.approx(0.05)
    assert CrawlWalker.step_length_m(0.0) == 0.0
    assert CrawlWalker.max_speed_mps >= 0.0375
    walker = CrawlWalker(build_robot())
    walker.set_speed(0.0125)
    assert walker.step_period_s == pytest.approx(4.0)  # the default stride, at half the pace: twice the time


def test_faster_than_the_shortest_cycle_the_stride_grows_instead_of_the_phases_shortening():
    walker = CrawlWalker(build_robot())
    walker.set_speed(0.0375)
    assert walker.step_period_s == pytest.approx(CrawlWalker.MIN_CYCLE_S / 2)
    assert CrawlWalker.step_length_m(0.0375) == pytest.approx(0.0375 * CrawlWalker.MIN_CYCLE_S / 2)
    assert CrawlWalker.step_length_m(0.0375) > CrawlWalker.STRIDE_M / 2


def test_a_crawl_speed_outside_its_range_is_refused():
    walker = CrawlWalker(build_robot())
    for bad in (-0.01, float("nan"), CrawlWalker.max_speed_mps * 1.01):
        with pytest.raises(ValueError, match="speed_mps"):
            walker.set_speed(bad)


@pytest.mark.slow
def test_the_crawl_stays_up_and_moves_forward(flat_crawl):
    event, trace = flat_crawl
    assert event is None
    assert trace[-1][2][0] - trace[0][2][0] > 0.15  # 12 s at 0.025 m/s, less the start


@pytest.mark.slow
def test_it_goes_through_the_six_phases_in_order(flat_crawl):
    _, trace = flat_crawl
    phases = [reference.phase for reference, *_ in trace]
    order = [p for i, p in enumerate(phases) if i == 0 or p != phases[i - 1]]
    start = order.index(CYCLE[0])
    assert tuple(order[start:start + len(CYCLE)]) == CYCLE


@pytest.mark.slow
def test_decision_points_have_all_four_limbs_down(flat_crawl):
    _, trace = flat_crawl
    decisions = [reference for reference, *_ in trace if reference.is_double_support]
    assert decisions and all(reference.stance == frozenset(LIMBS) for reference in decisions)
    assert all(reference.swing is None for reference in decisions)


@pytest.mark.slow
def test_the_limbs_carry_the_weight(flat_crawl):
    _, trace = flat_crawl
    weight_n = build_robot().skeleton.getMass() * 9.81
    totals = np.array([sum(loads.values()) for _, loads, *_ in trace[10:]])
    assert np.median(totals) == pytest.approx(weight_n, rel=0.1)


@pytest.mark.xfail(reason="open problem: the contact solver's impulses alternate between limbs from one 1 ms step "
                          "to the next, and even the 20 ms-filtered loads leave a limb near 0 N now and then",
                   strict=False)
@pytest.mark.slow
def test_every_supporting_limb_is_loaded(flat_crawl):
    _, trace = flat_crawl
    for reference, loads, *_ in trace[50:]:
        if reference.is_double_support:
            assert min(loads[limb] for limb in reference.stance) > 10.0


@pytest.mark.slow
def test_averaged_over_100_ms_every_limb_carries_load_through_most_of_the_cog_shifts(flat_crawl):
    # What the load control achieves despite the solver's 1 ms chatter (the check above is the open one).
    _, trace = flat_crawl
    loads = np.array([[loads[limb] for limb in LIMBS] for _, loads, *_ in trace])  # one row per 20 ms
    averaged = np.column_stack([np.convolve(loads[:, i], np.ones(5) / 5, mode="same") for i in range(len(LIMBS))])
    shifts = np.array([reference.phase == CYCLE[2] for reference, *_ in trace])
    shifts[:250] = False  # after the first 5 s
    assert (averaged[shifts].min(axis=1) > 10.0).mean() > 0.45  # 0.52 here; 0.24 with the gain 100 times lower


@pytest.mark.slow
def test_a_stop_ends_standing_in_the_nominal_stance_and_a_speed_starts_again(stop_and_go):
    event, trace = stop_and_go
    assert event is None
    standing = [i for i, (reference, *_) in enumerate(trace) if reference.phase == STANDING]
    assert standing and trace[standing[0]][0].time_s < 11.0  # within a cycle (4 s) and its last shift
    first, last = standing[0], standing[-1]
    assert all(trace[i][0].phase == STANDING for i in range(first, last + 1))  # it stays standing
    assert trace[last][0].time_s < 12.1 and trace[-1][0].phase != STANDING  # until the new speed
    reference, _, cog, ends, *_ = trace[last]
    assert reference.is_double_support and reference.stance == frozenset(LIMBS)
    axis = (ends["left_front"] + ends["right_front"] - ends["left_rear"] - ends["right_rear"])[:2]
    axis /= np.linalg.norm(axis)  # the body's own forward
    for kind in ("rear", "front"):  # each limb beside its partner (the plan's exactly; the hands slip ~2 cm)
        assert abs((ends[f"left_{kind}"] - ends[f"right_{kind}"])[:2] @ axis) < 0.025
    middle = np.mean([end[:2] for end in ends.values()], axis=0)
    assert np.allclose(cog[:2], middle, atol=0.025)  # the real COG over the real limbs' middle
    assert last - first > 50  # standing for over a second, at rest: the COG moved < 5 mm in the last one
    assert np.linalg.norm(cog[:2] - trace[last - 50][2][:2]) < 0.005
    assert trace[-1][2][0] > cog[0] + 0.01  # and on again (its first shift sways back 3 cm first)


def test_the_arm_inverse_kinematics_takes_a_given_shoulder_yaw():
    shoulder, torso = np.array([0.1, 0.16, 0.40]), rotation_z(0.3) @ rotation_y(1.2)
    for hand, yaw in (([0.35, 0.20, 0.0], 0.4), ([0.30, 0.10, 0.05], -0.3), ([0.25, 0.16, -0.02], 0.0)):
        angles = arm_inverse_kinematics("left", shoulder, torso, hand, shoulder_yaw_rad=yaw)
        position, rotation = arm_forward_kinematics("left", shoulder, torso, angles)
        wrist = position + rotation @ [0.0, 0.0, 0.04]
        assert angles[2] == yaw
        assert np.allclose(wrist, np.add(hand, [0.0, 0.0, 0.04]), atol=1e-9)  # the wrist exactly, the hand tilted


def test_the_heading_reads_the_yaw_of_a_pitched_trunk():
    robot = build_robot()
    for yaw in (0.0, 0.4, -1.2, 3.0):
        transform = dart.math.Isometry3()
        transform.set_rotation(rotation_z(yaw) @ rotation_y(1.25))
        q = np.zeros(robot.skeleton.getNumDofs())
        q[:6] = dart.dynamics.FreeJoint.convertToPositions(transform)
        robot.skeleton.setPositions(q)
        assert torso_heading_rad(robot) == pytest.approx(yaw, abs=1e-9)


@pytest.mark.slow
def test_the_crawl_changes_into_the_splayed_stance_and_turns_back_onto_the_course(into_splayed):
    event, trace = into_splayed
    assert event is None
    assert abs(trace[0][4] - 0.15) < 0.02
    *_, ends, heading, toe_out = trace[-1]
    assert abs(heading) < 0.05  # from 0.15 rad off, at most 0.05 rad per COG shift
    for side in ("left", "right"):
        assert toe_out[side] == pytest.approx(SPLAYED_STANCE.sole_yaw_rad, abs=0.1)
    width = np.linalg.norm((ends["left_rear"] - ends["right_rear"])[:2])
    assert width == pytest.approx(2 * SPLAYED_STANCE.sole_y_m, abs=0.03)
    assert trace[-1][2][0] - trace[0][2][0] > 0.1


@pytest.mark.slow
def test_a_splayed_crawl_returns_to_the_default_stance_to_stop(back_and_stop):
    event, trace = back_and_stop
    assert event is None
    assert trace[-1][0].phase == STANDING
    *_, ends, heading, toe_out = trace[-1]
    for side in ("left", "right"):
        assert abs(toe_out[side]) < 0.1
    width = np.linalg.norm((ends["left_rear"] - ends["right_rear"])[:2])
    assert width == pytest.approx(2 * CrawlStance().sole_y_m, abs=0.03)


@pytest.mark.slow
def test_the_switcher_crawls_splayed_and_returns_to_the_transition_stance_before_a_switch():
    robot = build_robot()
    switcher = GaitSwitcher(robot, "quadruped")
    assert switcher.controller.stance == SPLAYED_STANCE
    switcher.command("biped", 0.08)
    assert switcher.mode == "stopping" and switcher.controller.stance_asked == CrawlStance()
