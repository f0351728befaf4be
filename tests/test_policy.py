"""Policies at decision points: a schedule, and the locomotion layer reading the laser ahead."""

import numpy as np
import pytest

from falling_risk import paper_model
from robot.episode.closed_loop import course_parameters, locomotion_policy
from robot.episode.measurements import MEASUREMENTS, SPEED, speed_reading_mps
from robot.episode.policy import DecisionPoint, LocomotionPolicy, SpeedSchedule
from robot.gait.transition import TRANSITION_GROUND_M
from robot.locomotion.forecast import FallingRiskForecast, committed_risk
from robot.locomotion.parameters import LocomotionParameters
from robot.sim.laser import LaserRangeFinder, sensor_pose
from robot.sim.terrain import Flat, Steps, Terrain, build_skeleton

STEP_LENGTHS_M = {"biped": lambda v: v * 1.0, "quadruped": lambda v: 0.075}
ERRORS = np.array([0.03, 0.01, 0.02, 0.1])  # x1..x4 of a biped walking on flat ground


def scan_of(segments, x_m=0.0):
    laser = LaserRangeFinder([build_skeleton(Terrain.from_segments(segments))])
    return laser.scan(sensor_pose([x_m, 0.0, 0.95]))


@pytest.fixture(scope="module")
def step_scan():
    return scan_of([Flat(0.6), Steps((0.05, -0.05), (0.3, 0.3)), Flat(3.0)])


def policy():
    return LocomotionPolicy(FallingRiskForecast(paper_model()), STEP_LENGTHS_M)


def point(scan, cog_x_m=0.0, gait="biped", errors=ERRORS):
    return DecisionPoint(0.0, gait, 0.08, cog_x_m, errors, scan)


def test_a_schedule_keeps_its_gait_and_follows_its_speed():
    schedule = SpeedSchedule("quadruped", lambda t: 0.0125 * (1 + (t > 5)))
    assert schedule.decide(point(None, gait="quadruped")).speed_mps == 0.0125
    decision = schedule.decide(DecisionPoint(6.0, "quadruped", 0.0125, 0.0, ERRORS, None))
    assert (decision.gait, decision.speed_mps) == ("quadruped", 0.025)


def test_each_gait_sees_the_step_where_its_own_steps_would_meet_it(step_scan):
    rows = policy().horizon_measurements(point(step_scan))
    assert rows.shape == (2, 17, 6)
    np.testing.assert_array_equal(rows[:, :, :4], np.broadcast_to(ERRORS, (2, 17, 4)))
    step_x_m = np.array([0.6, 0.9])  # the edges of the platform
    for gait, row in zip(("biped", "quadruped"), rows):
        ahead_m = (np.arange(17) + 1) * {"biped": 0.08, "quadruped": 0.075}[gait]  # where step n lands
        near_edge = np.abs(ahead_m[:, None] - step_x_m).min(axis=1) < 0.05
        far = np.abs(ahead_m[:, None] - step_x_m).min(axis=1) > 0.12
        assert row[near_edge, 5].min() > 0.03, gait  # x6 [m] reads the 50 mm edge
        assert row[far & (ahead_m < 2.0), 5].max() < 0.015, gait


def test_a_gait_not_in_use_reads_the_terrain_from_where_a_change_would_leave_the_cog(step_scan):
    offsets = {"biped": 0.0, "quadruped": 0.25}  # a change to the crawl moves the COG 0.25 m forward
    for gait, other, shift_m in (("biped", "quadruped", 0.25), ("quadruped", "biped", -0.25)):
        shifted = LocomotionPolicy(FallingRiskForecast(paper_model()), STEP_LENGTHS_M, initial_gait=gait,
                                   transition_cog_m=offsets)
        plain = LocomotionPolicy(FallingRiskForecast(paper_model()), STEP_LENGTHS_M, initial_gait=gait)
        at = point(step_scan, cog_x_m=0.3, gait=gait)
        rows, plain_rows = shifted.horizon_measurements(at), plain.horizon_measurements(at)
        g, o = shifted.layer.gaits.index(gait), shifted.layer.gaits.index(other)
        np.testing.assert_array_equal(rows[g], plain_rows[g])  # the gait in use: from the COG now
        lands_m = 0.3 + shift_m + (np.arange(17) + 1) * STEP_LENGTHS_M[other](shifted.layer.basis_speed_mps[other])
        near_edge = np.abs(lands_m[:, None] - np.array([0.6, 0.9])).min(axis=1) < 0.04
        far = np.abs(lands_m[:, None] - np.array([0.6, 0.9])).min(axis=1) > 0.12
        assert rows[o, near_edge, 5].min() > 0.03, gait  # x6 reads the 50 mm edges where they are
        assert rows[o, far & (lands_m < 2.0), 5].max() < 0.015, gait


def test_the_transition_offsets_must_name_every_gait_with_a_finite_distance():
    with pytest.raises(ValueError, match=r"transition_cog_m: no value for gait\(s\)"):
        LocomotionPolicy(FallingRiskForecast(paper_model()), STEP_LENGTHS_M, transition_cog_m={"biped": 0.0})
    with pytest.raises(ValueError, match="transition_cog_m: a finite distance"):
        LocomotionPolicy(FallingRiskForecast(paper_model()), STEP_LENGTHS_M,
                         transition_cog_m={"biped": 0.0, "quadruped": float("nan")})


def test_a_change_of_gait_is_offered_only_where_the_scan_shows_its_ground_level(step_scan):
    level = LocomotionPolicy(FallingRiskForecast(paper_model()), STEP_LENGTHS_M, commitment_m=0.5)
    assert level.change_fits(point(scan_of([Flat(4.0)])))
    assert not level.change_fits(point(step_scan, cog_x_m=0.2))  # the riser at 0.6 m, 0.4 m ahead
    assert level.change_fits(point(scan_of([Flat(1.2), Steps((0.05, -0.05), (0.3, 0.3)), Flat(3.0)]), 0.6))
    assert not level.change_fits(point(None))  # nothing seen yet
    crawl = LocomotionPolicy(FallingRiskForecast(paper_model()), STEP_LENGTHS_M, initial_gait="quadruped",
                             commitment_m=0.5, transition_cog_m={"biped": 0.0, "quadruped": 0.25})
    past_the_platform = point(step_scan, cog_x_m=1.0, gait="quadruped")  # its edge down at 0.9 m, under the crawl
    assert not crawl.change_fits(past_the_platform) and level.change_fits(past_the_platform)
    assert policy().change_fits(point(None))  # without a commitment: anywhere, the paper's case
    risk, _, _, fits = level.risk(point(step_scan, cog_x_m=0.2))
    assert (risk[1] == 1.0).all() and (risk[0] < 1.0).all() and not fits  # no quadruped offered; the biped goes on
    decision = level.decide(point(step_scan, cog_x_m=0.2, errors=ERRORS * 3))
    assert decision.gait == "biped" and decision.details["change_fits"] is False  # the log says why
    assert policy().decide(point(step_scan, cog_x_m=0.2, errors=ERRORS * 3)).gait == "quadruped"  # the paper's


def test_the_closed_loop_forecasts_a_gait_not_in_use_from_its_transition_pose():
    offsets = locomotion_policy(paper_model()).transition_cog_m
    assert offsets["biped"] == pytest.approx(0.0, abs=0.01)  # standing: the COG over the soles
    assert 0.15 < offsets["quadruped"] < 0.35  # the crawl stance: about halfway to the hands, 0.45 m ahead


def test_the_step_ahead_raises_the_bipeds_risk_there_and_lowers_its_reward(step_scan):
    flat, step = policy(), policy()
    risk_flat = flat.forecast(flat.horizon_measurements(point(scan_of([Flat(4.0)]))))
    risk_step = step.forecast(step.horizon_measurements(point(step_scan)))
    edge = int(round(0.6 / 0.08)) - 1  # the step that lands at the edge
    assert risk_step[0, edge] > risk_flat[0, edge] + 0.2
    assert risk_step[0, 0] == pytest.approx(risk_flat[0, 0])  # the next step lands on the same flat ground
    on_flat = flat.decide(point(scan_of([Flat(4.0)])))
    before_step = step.decide(point(step_scan))
    assert before_step.details["reward_biped"] < on_flat.details["reward_biped"]


def test_walking_up_to_the_step_the_biped_hands_over_to_the_quadruped_before_the_edge():
    segments = [Flat(1.2), Steps((0.05, -0.05), (0.3, 0.3)), Flat(3.0)]
    layer_policy = policy()
    x_m, decision = 0.0, None
    while x_m < 1.2:
        decision = layer_policy.decide(point(scan_of(segments, x_m), x_m, errors=np.array([0.05, 0.01, 0.02, 0.1])))
        if decision.gait == "quadruped":
            break
        x_m += STEP_LENGTHS_M["biped"](decision.speed_mps)
    assert decision.gait == "quadruped"
    assert 0.7 < x_m < 1.2  # before the edge, not before the step is within a few steps


def test_without_a_scan_the_terrain_ahead_is_the_worst_case():
    rows = policy().horizon_measurements(point(None))
    assert np.isnan(rows[:, :, 4:]).all()
    risk = policy().forecast(rows)
    assert np.isfinite(risk).all() and (risk >= policy().forecast(np.nan_to_num(rows))).all()


def test_a_policy_refuses_a_point_from_another_gait_and_a_missing_period():
    with pytest.raises(ValueError, match="point.gait"):
        policy().decide(point(None, gait="quadruped"))
    with pytest.raises(ValueError, match=r"step_length_m: no value for gait\(s\)"):
        LocomotionPolicy(FallingRiskForecast(paper_model()), {"biped": STEP_LENGTHS_M["biped"]})


def test_a_gait_not_in_use_keeps_the_errors_it_last_had_in_use(step_scan):
    layer_policy = policy()
    walking = np.array([0.02, 0.01, 0.01, 0.05])
    layer_policy.horizon_measurements(point(step_scan, errors=walking))
    crawling = np.array([0.08, 0.03, 0.02, 0.3])
    rows = layer_policy.horizon_measurements(point(step_scan, gait="quadruped", errors=crawling))
    np.testing.assert_array_equal(rows[0, :, :4], np.broadcast_to(walking, (17, 4)))  # biped: its own last errors
    np.testing.assert_array_equal(rows[1, :, :4], np.broadcast_to(crawling, (17, 4)))


def test_with_typical_errors_a_gait_not_in_use_is_forecast_on_them_as_far_from_typical(step_scan):
    typical = {"biped": [0.018, 0.004, 0.004, 0.06], "quadruped": [0.017, 0.006, 0.004, 0.036]}
    layer_policy = LocomotionPolicy(FallingRiskForecast(paper_model()), STEP_LENGTHS_M, typical_errors=typical)
    stumbling = np.array([0.05, 0.02, 0.07, 0.27])  # a biped against a riser
    rows = layer_policy.horizon_measurements(point(step_scan, errors=stumbling))
    np.testing.assert_array_equal(rows[0, :, :4], np.broadcast_to(stumbling, (17, 4)))
    scaled = np.array(typical["quadruped"]) * stumbling / np.array(typical["biped"])  # as far from typical
    np.testing.assert_allclose(rows[1, :, :4], np.broadcast_to(scaled, (17, 4)), rtol=1e-15)
    walking = layer_policy.horizon_measurements(point(step_scan, errors=np.array(typical["biped"])))
    np.testing.assert_allclose(walking[1, :, :4], np.broadcast_to(typical["quadruped"], (17, 4)), rtol=1e-15)
    np.testing.assert_array_equal(rows[1, :, 4:], layer_policy.horizon_measurements(point(step_scan))[1, :, 4:])
    with pytest.raises(ValueError, match=r"typical_errors: no value for gait\(s\) \['quadruped'\]"):
        LocomotionPolicy(_StepRisk(), STEP_LENGTHS_M, typical_errors={"biped": typical["biped"]})
    for bad in ([0.01, np.nan, 0.01, 0.01], [0.01, 0.0, 0.01, 0.01], [0.01] * 3):
        with pytest.raises(ValueError, match="typical_errors: four positive finite readings"):
            LocomotionPolicy(_StepRisk(), STEP_LENGTHS_M, typical_errors={**typical, "quadruped": bad})


def test_the_closed_loop_forecasts_a_gait_not_in_use_on_the_models_typical_errors():
    model = paper_model()
    assert locomotion_policy(model).typical_errors is None  # the hand-set model: none known
    model.typical_readings = {"biped": [0.01, 0.02, 0.03, 0.04, 0.0, 0.0], "quadruped": [0.05, 0.06, 0.07, 0.08, 0, 0]}
    typical = locomotion_policy(model).typical_errors
    np.testing.assert_array_equal(typical["quadruped"], [0.05, 0.06, 0.07, 0.08])
    np.testing.assert_array_equal(typical["biped"], [0.01, 0.02, 0.03, 0.04])


def test_the_closed_loop_compares_a_models_risk_with_its_own_stability_demand():
    model = paper_model()
    assert locomotion_policy(model).params.stability_demand == 0.5  # the hand-set model: Table I's
    model.stability_demand = 0.12
    assert locomotion_policy(model).params.stability_demand == 0.12
    assert course_parameters(model).penalty_steepness == pytest.approx(np.log(1e6 - 1) / 0.12)
    given = LocomotionParameters(stability_demand=0.3)
    assert locomotion_policy(model, params=given).params is given  # parameters given are used as they are


def test_committed_risk_is_the_risk_of_the_steps_a_change_of_gait_would_cross():
    rng = np.random.default_rng(0)
    p = rng.uniform(0.0, 0.3, (2, 30))
    p[0, 12] = 1.0  # a step certain to end in a fall
    windows = [5, 9]
    risk = committed_risk(p, windows, 17)
    for g, window in enumerate(windows):
        for n in range(17):
            assert risk[g, n] == pytest.approx(1 - np.prod(1 - p[g, n:n + window + 1]), abs=1e-11)
    assert (risk[0, 7:13] > 1 - 1e-11).all() and risk[0, 6] < 1 - 1e-6  # from W steps before it, not before
    with pytest.raises(ValueError, match="do not reach"):
        committed_risk(p, [5, 20], 17)


class _StepRisk:
    """A risk of one step: 0.01, and for the biped 0.9 on a step that lands on an edge (x6 > 30 mm)."""

    gaits = ("biped", "quadruped")

    def __call__(self, measurements):
        edge = measurements[..., 5] > 0.03
        return np.where(edge & (np.arange(2) == 0)[:, None], 0.9, 0.01)


@pytest.mark.parametrize("commitment_m", [0.3, 0.6])
def test_committed_to_the_ground_a_change_covers_the_biped_hands_over_with_that_ground_left(commitment_m):
    edge_m = 2.0
    segments = [Flat(edge_m), Steps((0.05, -0.05), (0.3, 0.3)), Flat(3.0)]
    handed_over_at = {}
    for commitment in (commitment_m, None):
        layer_policy = LocomotionPolicy(_StepRisk(), STEP_LENGTHS_M, commitment_m=commitment)
        x_m = 0.0
        while x_m < edge_m:
            decision = layer_policy.decide(point(scan_of(segments, x_m), x_m))
            if decision.gait == "quadruped":
                break
            x_m += STEP_LENGTHS_M["biped"](decision.speed_mps)
        handed_over_at[commitment] = x_m
    assert edge_m - commitment_m - 0.2 < handed_over_at[commitment_m] < edge_m - commitment_m
    assert handed_over_at[None] >= edge_m  # a risk of one step read as the paper's S: never in time


def test_the_closed_loop_commits_a_model_of_one_steps_risk_and_not_the_hand_set_one():
    step_model = paper_model()
    step_model.fall_horizon = "step"
    assert locomotion_policy(step_model).commitment_m == TRANSITION_GROUND_M
    assert locomotion_policy(paper_model()).commitment_m is None
    with pytest.raises(ValueError, match="commitment_m"):
        LocomotionPolicy(_StepRisk(), STEP_LENGTHS_M, commitment_m=-1.0)


class _SpeedRisk:
    """A risk of one step that reads the speed: 0 at or below x7 = 0.03 m/s, rising to 1 at 0.05 m/s."""

    gaits = ("biped", "quadruped")
    columns = (*MEASUREMENTS, SPEED.column)

    def __call__(self, measurements):  # (N + 1, 7) for every gait, or (n_gaits, N + 1, 7)
        risk = np.clip((measurements[..., 6] - 0.03) * 50, 0.0, 1.0)
        return np.broadcast_to(risk, (len(self.gaits), risk.shape[-1]))


def test_each_gait_reads_its_own_speed_and_the_gait_in_use_any_speed_asked(step_scan):
    reader = LocomotionPolicy(_SpeedRisk(), STEP_LENGTHS_M)
    rows = reader.horizon_measurements(point(step_scan))
    assert rows.shape == (2, 17, 7)
    np.testing.assert_allclose(rows[0, :, 6], speed_reading_mps("biped", 0.08))  # v_n
    np.testing.assert_allclose(rows[1, :, 6], speed_reading_mps("quadruped", 0.025))  # v_b
    slower = reader.horizon_measurements(point(step_scan), speed_mps=0.065)
    np.testing.assert_allclose(slower[0, :, 6], speed_reading_mps("biped", 0.065))
    np.testing.assert_array_equal(slower[1], rows[1])  # another gait keeps its own
    assert not np.array_equal(slower[0, :, 4:6], rows[0, :, 4:6])  # shorter steps land elsewhere


def test_strategy_two_weighs_each_speed_by_its_own_risk_when_the_risk_reads_the_speed(step_scan):
    reader = LocomotionPolicy(_SpeedRisk(), STEP_LENGTHS_M, gait_selection=False)
    risk, speed_risk, _, _ = reader.risk(point(step_scan))
    assert risk[0, 0] == pytest.approx(0.5) and speed_risk.shape == (2, 17)
    assert speed_risk[0, 0] < risk[0, 0] < speed_risk[1, 0]  # at v_n - dv and v_n + dv
    assert reader.decide(point(step_scan)).speed_mps < 0.08  # the risk at v_n + dv outweighs its speed
    blind = LocomotionPolicy(_StepRisk(), STEP_LENGTHS_M, gait_selection=False)
    assert blind.risk(point(step_scan))[1] is None
    assert blind.decide(point(step_scan)).speed_mps > 0.08  # the paper's assumption: the same risk at any speed


def test_a_forecast_of_readings_the_robot_does_not_give_is_refused():
    class Unknown(_SpeedRisk):
        columns = ("x1", "x2")

    with pytest.raises(ValueError, match=r"forecast: reads \['x1', 'x2'\]"):
        LocomotionPolicy(Unknown(), STEP_LENGTHS_M)
