"""The LIPM walking pattern: pendulum dynamics, continuity, speed by step, feet and ZMP."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from robot.gait.lipm import LipmWalkPlanner
from robot.sim.body_spec import SOLE

PLANNER = LipmWalkPlanner()
T_SS, T_DS, T = PLANNER.single_support_s, PLANNER.double_support_s, PLANNER.step_period_s
SOLE_HALF_M = np.array(SOLE.size_m[:2]) / 2
EPS_S = 1e-9  # either side of a phase boundary


def step_start_s(n):
    """Single support of step n, for a walk that starts at t = 0."""
    return PLANNER.shift_s + n * T


def walk(speeds, times, planner=None):
    """References at ``times``, the walk starting at t = 0 (times must include it).

    The speed of step n is set, as the locomotion layer does, during the double
    support of step n - 1; after the last speed comes 0, which stops.
    """
    planner = planner or LipmWalkPlanner()
    planner.set_speed(speeds[0])
    refs = []
    for t in times:
        ref = planner.reference(t)
        if ref.phase == "double_support":
            n = ref.step_index + 1
            planner.set_speed(speeds[n] if n < len(speeds) else 0.0)
        refs.append(ref)
    return refs


def dense(speeds, planner=None, dt_s=0.01):
    """Every ``dt_s`` from the start to standing again."""
    return walk(speeds, np.arange(0.0, step_start_s(len(speeds) + 1) + PLANNER.shift_s, dt_s), planner)


def stance_foot(ref):
    return getattr(ref, f"{ref.stance}_foot")


def swing_foot(ref):
    return ref.left_foot if ref.stance == "right" else ref.right_foot


SPEEDS = [0.08, 0.08, 0.08, 0.12, 0.12, 0.12, 0.04, 0.04, 0.04]
speed_lists = st.lists(st.floats(0.0, PLANNER.max_speed_mps), min_size=1, max_size=5)


@pytest.mark.parametrize("phase, start_s, duration_s", [("single_support", 0.0, T_SS), ("double_support", T_SS, T_DS)])
def test_cog_obeys_the_pendulum(phase, start_s, duration_s):
    # x'' = g / z_c (x - p), from finite differences of the COG positions the planner reports.
    h = 1e-4
    times = [0.0]
    for n in range(len(SPEEDS)):
        for u in (0.1, 0.3, 0.5, 0.7, 0.9):
            t = step_start_s(n) + start_s + u * duration_s
            times += [t - h, t, t + h]
        times.append(step_start_s(n) + T_SS + T_DS / 2)  # a decision point, if not yet sampled
    times = sorted(set(times))
    by_time = {ref.time_s: ref for ref in walk(SPEEDS, times)}
    g_over_zc = 9.81 / PLANNER.cog_height_m
    checked = 0
    for t in times:
        ref = by_time[t]
        if ref.phase != phase or t - h not in by_time or t + h not in by_time:
            continue
        before, after = by_time[t - h].cog_position_m, by_time[t + h].cog_position_m
        acceleration = (after - 2 * ref.cog_position_m + before) / h**2
        np.testing.assert_allclose(acceleration[:2], g_over_zc * (ref.cog_position_m[:2] - ref.zmp_m), atol=1e-6)
        np.testing.assert_allclose((after - before) / (2 * h), ref.cog_velocity_mps, atol=1e-7)
        assert acceleration[2] == 0 and ref.cog_position_m[2] == PLANNER.cog_height_m
        checked += 1
    assert checked == 5 * len(SPEEDS)


def test_cog_zmp_and_feet_are_continuous_across_phases():
    boundaries = []
    for n in range(len(SPEEDS) + 1):
        boundaries += [step_start_s(n), step_start_s(n) + T_SS]
    boundaries.append(step_start_s(len(SPEEDS)) + T_SS + PLANNER.shift_s)  # settle -> standing
    times = [0.0] + [t + side for t in sorted(set(boundaries)) for side in (-EPS_S, EPS_S)]
    refs = walk(SPEEDS, times)[1:]
    for before, after in zip(refs[::2], refs[1::2]):
        assert before.phase != after.phase
        for value in ("cog_position_m", "cog_velocity_mps", "zmp_m"):
            np.testing.assert_allclose(getattr(after, value), getattr(before, value), atol=1e-8, err_msg=value)
        for foot in ("left_foot", "right_foot"):
            np.testing.assert_allclose(getattr(after, foot).position_m, getattr(before, foot).position_m, atol=1e-8)
            np.testing.assert_allclose(getattr(after, foot).velocity_mps, getattr(before, foot).velocity_mps, atol=1e-6)
    assert [ref.phase for ref in refs[-2:]] == ["settle", "standing"]


def test_cog_averages_the_commanded_speed_over_each_step():
    # The COG state at the start of every single support, at the start of each step.
    times = [0.0] + [step_start_s(n) + d for n in range(len(SPEEDS) + 1) for d in (EPS_S, T_SS + T_DS / 2)]
    refs = walk(SPEEDS, times)[1::2]
    x = np.array([ref.cog_position_m[0] for ref in refs])
    v = np.array([ref.cog_velocity_mps[0] for ref in refs])
    foot_x = np.array([stance_foot(ref).position_m[0] for ref in refs])
    average = np.diff(x) / T
    for n, speed in enumerate(SPEEDS):
        before = SPEEDS[n - 1] if n else 0.0
        if speed == before:  # the COG started this step on the periodic gait of its speed
            assert average[n] == pytest.approx(speed, abs=1e-9)
            assert x[n] - foot_x[n] == pytest.approx(x[n + 1] - foot_x[n + 1], abs=1e-9)
            assert v[n] == pytest.approx(v[n + 1], abs=1e-9)
        else:  # the step that changes speed: the COG lags by a third of the change
            lag = (speed - average[n]) / (speed - before)
            assert 0.30 < lag < 0.35


def test_a_speed_takes_effect_at_the_next_step():
    speeds = [0.08, 0.08, 0.12, 0.12]
    times = [0.0] + [step_start_s(n) + EPS_S for n in range(len(speeds) + 1)]
    refs = walk(speeds, sorted(times + [step_start_s(n) + T_SS + T_DS / 2 for n in range(len(speeds))]))
    starts = [ref for ref in refs if ref.phase == "single_support" and ref.time_s in times]
    foot_x = np.array([stance_foot(ref).position_m[0] for ref in starts])
    np.testing.assert_allclose(np.diff(foot_x), np.array(speeds) * T, atol=1e-12)

    # A speed set in the middle of a single support leaves that step's landing alone.
    changed, unchanged = LipmWalkPlanner(), LipmWalkPlanner()
    for planner in (changed, unchanged):
        planner.set_speed(0.08)
        planner.reference(0.0)
        planner.reference(step_start_s(1) + T_SS / 2)
    changed.set_speed(0.12)
    touchdown = step_start_s(1) + T_SS + EPS_S  # of the right foot, 2 steps of 0.08 m from the start
    landed = [planner.reference(touchdown).right_foot.position_m[0] for planner in (changed, unchanged)]
    assert landed == [pytest.approx(0.16)] * 2
    next_touchdown = step_start_s(2) + T_SS + EPS_S  # of the left foot: step 2 took the new speed
    assert changed.reference(next_touchdown).left_foot.position_m[0] == pytest.approx(0.16 + 0.12 * T)
    assert unchanged.reference(next_touchdown).left_foot.position_m[0] == pytest.approx(0.16 + 0.08 * T)


@settings(max_examples=15, deadline=None)
@given(speeds=speed_lists)
def test_cog_stays_between_the_feet(speeds):
    for ref in dense(speeds):
        assert ref.right_foot.position_m[1] < ref.cog_position_m[1] < ref.left_foot.position_m[1]


@settings(max_examples=15, deadline=None)
@given(speeds=speed_lists)
def test_zmp_stays_in_the_support(speeds):
    corners = np.array([[sx, sy] for sx in (-1, 1) for sy in (-1, 1)]) * SOLE_HALF_M
    for ref in dense(speeds):
        if ref.phase == "single_support":
            assert (np.abs(ref.zmp_m - stance_foot(ref).position_m[:2]) <= SOLE_HALF_M).all()
        else:  # both feet down: inside the convex hull of the two soles
            hull = ConvexHull(np.vstack([foot.position_m[:2] + corners for foot in (ref.left_foot, ref.right_foot)]))
            assert (hull.equations[:, :2] @ ref.zmp_m + hull.equations[:, 2] <= 1e-12).all()


@pytest.mark.parametrize("inset_m", [0.0, PLANNER.zmp_inset_m])
def test_steady_walking_keeps_the_zmp_at_its_point_in_the_sole(inset_m):
    planner = LipmWalkPlanner(zmp_inset_m=inset_m)
    for ref in dense([0.1] * 5, planner):
        if ref.phase == "single_support" and 1 <= ref.step_index <= 4:
            inward = -1.0 if ref.stance == "left" else 1.0
            np.testing.assert_allclose(ref.zmp_m, stance_foot(ref).position_m[:2] + [0.0, inward * inset_m], atol=1e-9)


def test_swing_foot_clears_and_lands_softly():
    speeds = [0.1, 0.1, 0.1]
    h = 1e-5
    times = [0.0]
    for n in range(len(speeds) + 1):
        start, end = step_start_s(n), step_start_s(n) + T_SS
        times += [start + EPS_S, start + T_SS / 4, start + T_SS / 4 + h, start + T_SS / 2, end - EPS_S, end + EPS_S]
    refs = walk(speeds, times)
    for n in range(len(speeds) + 1):
        lift, quarter, quarter_later, middle, touch, landed = refs[1 + 6 * n: 7 + 6 * n]
        assert middle.phase == "single_support"
        assert swing_foot(middle).position_m[2] == pytest.approx(PLANNER.clearance_m, abs=1e-12)
        for ref in (lift, touch):
            assert swing_foot(ref).position_m[2] < 1e-12
            assert np.linalg.norm(swing_foot(ref).velocity_mps) < 1e-6
        swing = "left" if touch.stance == "right" else "right"
        np.testing.assert_allclose(getattr(landed, f"{swing}_foot").position_m, swing_foot(touch).position_m, atol=1e-9)
        rate = (swing_foot(quarter_later).position_m - swing_foot(quarter).position_m) / h
        np.testing.assert_allclose(rate, swing_foot(quarter).velocity_mps, atol=1e-4)
    heights = [swing_foot(ref).position_m[2] for ref in dense(speeds) if ref.phase == "single_support"]
    assert 0 <= min(heights) and max(heights) <= PLANNER.clearance_m


def test_speed_zero_stops_with_the_feet_together_and_the_walk_restarts():
    planner = LipmWalkPlanner()
    refs = walk([0.1, 0.1], np.arange(0.0, 7.0, 0.01), planner)
    still = refs[-1]
    assert still.phase == "standing" and still.step_index == 3
    assert still.left_foot.position_m[0] == still.right_foot.position_m[0] == pytest.approx(0.2)
    assert still.left_foot.position_m[1] - still.right_foot.position_m[1] == pytest.approx(PLANNER.foot_spacing_m)
    np.testing.assert_allclose(still.cog_position_m[:2], [0.2, 0.0], atol=1e-12)
    np.testing.assert_allclose(still.cog_velocity_mps, 0.0, atol=1e-12)
    np.testing.assert_allclose(still.zmp_m, still.cog_position_m[:2])

    planner.set_speed(0.05)
    restart = planner.reference(7.5)
    assert restart.phase == "shift" and restart.step_index == 3
    first = planner.reference(7.5 + PLANNER.shift_s + T_SS / 2)
    assert (first.phase, first.stance, first.step_index) == ("single_support", "right", 3)
    assert first.right_foot.position_m[0] == pytest.approx(0.2)


def test_inputs_are_checked():
    planner = LipmWalkPlanner()
    for bad in (-0.01, float("nan"), planner.max_speed_mps * 1.01):
        with pytest.raises(ValueError, match="speed_mps"):
            planner.set_speed(bad)
    planner.set_speed(0.1)
    planner.reference(1.0)
    with pytest.raises(ValueError, match="time_s"):
        planner.reference(0.5)
    with pytest.raises(ValueError, match="foot_spacing_m"):
        LipmWalkPlanner(foot_spacing_m=SOLE.size_m[1])
    with pytest.raises(ValueError, match="cog_height_m"):
        LipmWalkPlanner(cog_height_m=0.0)
    for bad in (-0.001, SOLE_HALF_M[1], float("nan")):
        with pytest.raises(ValueError, match="zmp_inset_m"):
            LipmWalkPlanner(zmp_inset_m=bad)


def across_boundaries(speeds, planner):
    """(just before, just after) every phase boundary of a walk, from the phases' times; speeds set as walk() does."""
    planner.set_speed(speeds[0])
    after, pairs = planner.reference(0.0), []
    while after.phase != "standing" or not pairs:
        end_s = after.phase_start_s + after.phase_duration_s
        before = planner.reference(end_s - EPS_S)
        if before.phase == "double_support":
            n = before.step_index + 1
            planner.set_speed(speeds[n] if n < len(speeds) else 0.0)
        after = planner.reference(end_s + EPS_S)
        pairs.append((before, after))
    return pairs


def test_a_cadence_that_scales_with_speed_keeps_the_walk_ratio():
    planner = LipmWalkPlanner(cadence_speed_mps=0.08)
    assert planner.step_period_at_s(0.08) == T and planner.step_period_at_s(0.0) == T
    pairs = across_boundaries(SPEEDS, planner)
    for before, after in pairs:
        for value in ("cog_position_m", "cog_velocity_mps", "zmp_m"):
            np.testing.assert_allclose(getattr(after, value), getattr(before, value), atol=1e-8, err_msg=value)
    starts = [after for _, after in pairs if after.phase == "single_support"]
    assert len(starts) == len(SPEEDS) + 1  # and the last step, to stop
    for n, speed in enumerate(SPEEDS):
        period_s = starts[n + 1].time_s - starts[n].time_s
        assert period_s == pytest.approx(T * np.sqrt(0.08 / speed), abs=1e-8)  # v T**2 stays 0.08 m s
        advance_m = stance_foot(starts[n + 1]).position_m[0] - stance_foot(starts[n]).position_m[0]
        assert advance_m == pytest.approx(planner.step_length_at_m(speed), abs=1e-12)
        if n and SPEEDS[n - 1] == speed:  # on the periodic gait of its speed
            travelled_m = starts[n + 1].cog_position_m[0] - starts[n].cog_position_m[0]
            assert travelled_m / period_s == pytest.approx(speed, abs=1e-9)
    stop = [after for _, after in pairs if after.phase == "settle"][0]
    assert stop.time_s - starts[-1].time_s == pytest.approx(T_SS, abs=1e-8)  # the last step: the fixed single support
    for ref in walk(SPEEDS, np.arange(0.0, pairs[-1][1].time_s, 0.01), LipmWalkPlanner(cadence_speed_mps=0.08)):
        if ref.phase == "single_support":
            assert (np.abs(ref.zmp_m - stance_foot(ref).position_m[:2]) <= SOLE_HALF_M).all()
            assert swing_foot(ref).position_m[2] <= PLANNER.clearance_m + 1e-12


def test_the_cadence_is_held_past_four_times_its_speed():
    planner = LipmWalkPlanner(cadence_speed_mps=0.05)
    assert planner.step_period_at_s(0.01) == pytest.approx(2 * T)
    assert planner.step_period_at_s(0.4) == pytest.approx(T / 2)
    for cadence_mps in (0.2, 0.01, 1.0):  # the longest step: on the law, past 4 v_c, below v_c / 4
        scaled = LipmWalkPlanner(cadence_speed_mps=cadence_mps)
        assert scaled.step_length_at_m(scaled.max_speed_mps) == pytest.approx(scaled.max_step_length_m)
        assert scaled.step_length_at_m(scaled.max_speed_mps * 0.99) < scaled.max_step_length_m
    fixed = LipmWalkPlanner()
    assert fixed.step_length_at_m(0.1) == pytest.approx(0.1 * T) and fixed.max_speed_mps == pytest.approx(0.2 / T)
    for bad in (0.0, -0.08, float("nan")):
        with pytest.raises(ValueError, match="cadence_speed_mps"):
            LipmWalkPlanner(cadence_speed_mps=bad)
    with pytest.raises(ValueError, match="cadence_speed_mps: the shortest step"):
        LipmWalkPlanner(single_support_s=0.2, double_support_s=0.2, cadence_speed_mps=0.08)


def test_a_speed_change_the_sole_cannot_carry_is_refused():
    # Short steps leave the pendulum too little time to diverge: the ZMP would have to leave the sole.
    planner = LipmWalkPlanner(single_support_s=0.3, double_support_s=0.1)
    planner.set_speed(planner.max_speed_mps)
    planner.reference(0.0)
    with pytest.raises(ValueError, match="step 0: .* outside the sole"):
        planner.reference(planner.shift_s + 0.01)
