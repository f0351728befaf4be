"""Biped walking in DART: fast checks that would fail if walking broke."""

import numpy as np
import pytest

from robot.episode.falls import FallDetector
from robot.episode.observe import attach_sensing
from robot.gait.biped import BipedWalker
from robot.sim.body import SIDES
from robot.sim.course import Course, load_course
from robot.sim.terrain import Flat, RoughGround, build_skeleton
from robot.sim.world import Push, Simulation

pytestmark = pytest.mark.slow  # DART episodes


def walk(speed_mps, seconds, course="flat", pushes=(), controller_steps=1, **walker_options):
    """Walk ``seconds`` at ``speed_mps``, the walker every ``controller_steps`` physics steps (2: as episodes)."""
    course = load_course(course) if isinstance(course, str) else course
    sim = Simulation([build_skeleton(course.terrain())])
    sim.pushes = list(pushes)
    walker = BipedWalker(sim.robot, **walker_options)
    start = walker.initial_positions(ground_z_m=0.001)
    sim.robot.skeleton.setPositions(start)
    _, sensed = attach_sensing(sim, start)
    walker.planner.set_speed(speed_mps)
    detector, trace = FallDetector(), []
    for k in range(int(round(seconds / sim.time_step_s))):
        if k % controller_steps == 0:
            targets, rates, reference = walker.targets(sim.time_s, sensed)
        sim.step(targets, rates)
        if k % 10 == 0:
            if event := detector.check(sim):
                return event, trace
            trace.append((reference, sim.robot.skeleton.getCOM().copy()))
    return None, trace


@pytest.fixture(scope="module")
def flat_walk():
    return walk(0.08, 6.0)


def test_the_biped_stays_up_over_a_short_flat_walk(flat_walk):
    event, trace = flat_walk
    assert event is None
    steps = {reference.step_index for reference, _ in trace if reference.phase == "single_support"}
    assert len(steps) >= 4


def test_it_moves_forward(flat_walk):
    _, trace = flat_walk
    assert trace[-1][1][0] - trace[0][1][0] > 0.2


def test_the_cog_follows_the_lipm_plan(flat_walk):
    _, trace = flat_walk
    error = np.array([com - reference.cog_position_m for reference, com in trace])
    assert np.abs(error[:, 0]).max() < 0.02  # forward [m]
    assert np.abs(error[:, 1]).max() < 0.02  # lateral sway [m]
    assert np.abs(error[:, 2]).max() < 0.02  # height [m]


def test_the_force_feedbacks_carry_it_over_low_boxes():
    # Boxes under stiff legs: without the foot force control, the sole
    # compliance and the step adjustment, one sole takes all the weight on an
    # edge and the robot topples (docs/simulation.md). On the rubber pads the
    # stiff walker no longer falls on 2-5 mm boxes (it did on rigid soles); on
    # 4-8 mm ones it falls in 3 of these 4 layouts (seeds 1-3, at 10-17 s, on
    # the machine of 2026-12-24; seed 0 at 12.9 s on an earlier one). A single
    # layout decides nothing: which of them topples changes with the machine's
    # floating point. The balanced walker fell here too (13.0 s) until the
    # plan's ZMP moved inside the sole centre: a sole tipped outward over a box
    # edge, beyond the reach of the swing foot.
    controlled, stiff = [], []
    for seed in range(4):
        boxes = RoughGround(1.0, height_range_m=(0.004, 0.008), size_range_m=(0.10, 0.25), density_per_m2=20.0,
                            seed=seed)
        course = Course("low_boxes", (Flat(0.5), boxes, Flat(0.7)), goal_m=2.0)
        controlled.append(walk(0.08, 20.0, course)[0])
        stiff.append(walk(0.08, 20.0, course, force_gain_m_per_n_s=0.0, ankle_damping_nm_s_per_rad=0.0,
                          step_gain=0.0)[0])
    assert controlled == [None] * 4
    assert sum(event is not None and event.kind == "fall" for event in stiff) >= 2


@pytest.mark.parametrize("force_n, without", [
    (75.0, {"capture_decay_1_s": 0.0}),  # the capture-point feedback: the stiff walker
    (120.0, {"lateral_cog_gain": 0.0}),  # the sideways COG pull
], ids=["capture_point_feedback", "sideways_cog_pull"])
def test_a_balance_feedback_survives_a_sideways_push_that_topples_the_walker_without_it(force_n, without):
    # To the left for 0.1 s (75 N: 0.31 m/s of the 24 kg body) in the middle of a right single support, the
    # walker every 2 ms as in episodes: the left swing foot steps out under the body, and the hips pull the COG
    # back. On 2026-12-17 the stiff walker stood 45 N and fell at 60, 75 and 90 N; the balanced one without the
    # sideways pull stood 90 N and fell at 120 N. On 2026-12-18 the walker with it stood 120 N and fell at 150 N.
    push = Push(body="torso", force_n=(0.0, force_n, 0.0), start_s=3.3, duration_s=0.1)
    balanced, _ = walk(0.08, 7.0, pushes=[push], controller_steps=2)
    weaker, _ = walk(0.08, 7.0, pushes=[push], controller_steps=2, **without)
    assert balanced is None
    assert weaker is not None and weaker.kind == "fall" and weaker.time_s > 3.3


class Leaning:
    """What the robot would sense with its COG ``lateral_m`` to the left of the plan, still, its soles unloaded
    and where the plan has them; set :attr:`time_s` before each call of the walker."""

    tilt_rad, heading_rad = (0.0, 0.0), 0.0

    def __init__(self, walker, lateral_m):
        self.walker, self.lateral_m, self.time_s = walker, lateral_m, 0.0

    @property
    def cog_m(self):
        return self.walker.planner.reference(self.time_s).cog_position_m + [0.0, self.lateral_m, 0.0]

    def limb_bottoms_m(self):
        return {f"{side}_sole": position for side, position in self.walker.planner.reference(self.time_s).soles_m.items()}

    @staticmethod
    def limb_loads():
        return {f"{side}_sole": (np.full(3, np.nan), 0.0) for side in SIDES}

    @staticmethod
    def sole_normal_forces_n():
        return dict.fromkeys(SIDES, 0.0)

    @staticmethod
    def sole_pressure_moments_nm():
        return {side: np.zeros(2) for side in SIDES}


def test_the_swing_foot_lands_under_a_body_that_leans_sideways():
    # Capture-point step adjustment: with the COG 0.05 m left of the plan, more than the stance sole's
    # ZMP can bring back, the left swing foot is placed further left than with the COG where planned.
    soles_y = []
    for lateral_m in (0.0, 0.05):
        sim = Simulation([build_skeleton(load_course("flat").terrain())])
        walker = BipedWalker(sim.robot)
        sim.robot.skeleton.setPositions(walker.initial_positions(ground_z_m=0.001))
        walker.planner.set_speed(0.08)
        sensed, swing_s = Leaning(walker, lateral_m), 0.0
        while swing_s < 0.4:
            targets, _, reference = walker.targets(sensed.time_s, sensed)
            swing_s += 0.002 if reference.stance == "right" else 0.0
            sensed.time_s += 0.002
        q = sim.robot.skeleton.getPositions()
        q[sorted(sim.robot.dof.values())] = targets
        sim.robot.skeleton.setPositions(q)
        soles_y.append(sim.robot.soles["left"].getWorldTransform().translation()[1])
    assert soles_y[1] - soles_y[0] > 0.015


class Drifted(Leaning):
    """As :class:`Leaning`, with the soles where the walker last commanded them: set :attr:`commanded` to each
    reference it returns."""

    commanded = None

    def limb_bottoms_m(self):
        reference = self.commanded or self.walker.planner.reference(self.time_s)
        return {f"{side}_sole": position for side, position in reference.soles_m.items()}


def test_re_anchored_after_a_moved_landing_the_plan_is_laid_from_where_the_sole_stands():
    # The body stands 0.05 m left of the plan: the left foot lands out under it (step 0, right stance). Over
    # the next single support on that foot the legs must hold the COG where the plan has it from that sole,
    # not carry it back to the plan's line (they do, by 0.05 m, with reanchor_s=0, the default), and the
    # sole must stay where it landed.
    sim = Simulation([build_skeleton(load_course("flat").terrain())])
    walker = BipedWalker(sim.robot, reanchor_s=0.1)
    walker.planner.set_speed(0.08)
    sensed = Drifted(walker, 0.05)
    landed = None
    while True:
        _, _, sensed.commanded = walker.targets(sensed.time_s, sensed)
        plan = walker.planner.reference(sensed.time_s)
        if plan.step_index == 0 and plan.phase == "double_support" and landed is None:
            landed = sensed.commanded.left_foot.position_m.copy()
        if plan.step_index == 1 and sensed.time_s - walker._swing_started_s > 0.4:
            break
        sensed.time_s += 0.002
    moved_m = landed - plan.left_foot.position_m
    assert moved_m[1] > 0.03  # the landing went out under the body
    np.testing.assert_allclose(sensed.commanded.left_foot.position_m, landed, atol=1e-9)
    np.testing.assert_allclose(sensed.commanded.cog_position_m - sensed.commanded.left_foot.position_m,
                               plan.cog_position_m - plan.left_foot.position_m, atol=0.002)
