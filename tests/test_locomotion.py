"""Strategies I and II: the paper's equations, its claims, and its Fig. 5 analysis."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from robot.locomotion import LocomotionLayer, LocomotionParameters, RewardSelector, SpeedAdjuster
from robot.locomotion.analysis import paper_analysis_parameters, reward_speed_gradient, speed_regions
from robot.locomotion.reward import basic_reward, horizon_weights, step_reward

P = LocomotionParameters()
HORIZON = P.horizon_steps + 1


def flat(biped, quadruped):
    return np.array([np.full(HORIZON, biped), np.full(HORIZON, quadruped)])


# --- eq. 6-8 -------------------------------------------------------------------------------


def test_step_reward_is_eq_6_to_8_written_out():
    rng = np.random.default_rng(0)
    risk = rng.random((2, HORIZON))
    basic = basic_reward([0.08, 0.025], [True, False], P)
    assert basic.tolist() == pytest.approx([80.0, 0.8 * 25.0])
    r, g = P.penalty_steepness, P.future_discount
    for a in range(2):
        v0 = [-basic[a] / (1 + np.exp(r * (0.5 - s))) for s in risk[a]]  # eq. 8
        expected = basic[a] + (1 - g) / (1 - g ** HORIZON) * sum(g**n * v for n, v in enumerate(v0))  # eq. 6
        got = step_reward(basic, risk, np.zeros(2), horizon_weights(g, P.horizon_steps), P)[a]
        assert got == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("gamma", [0.0, 0.3, 0.7, 1.0])
def test_future_weights_are_normalised(gamma):
    w = horizon_weights(gamma, 16)
    assert w.sum() == pytest.approx(1.0) and (np.diff(w) <= 0).all()


@settings(max_examples=60, deadline=None)
@given(risk=arrays(float, HORIZON, elements=st.floats(0, 1)), value=st.floats(0.001, 1.0))
def test_every_option_keeps_a_reward_inside_zero_and_r0(risk, value):
    # Section IV: 0 < R0 + sum V0 < R0, so every gait can always be selected.
    basic = np.array([P.reward_coefficient * value])
    r = step_reward(basic, risk[None], np.zeros(1), horizon_weights(P.future_discount, P.horizon_steps), P)[0]
    assert 0 < r < basic[0]


def test_a_higher_future_risk_lowers_the_reward():
    w = horizon_weights(P.future_discount, P.horizon_steps)

    def reward(risk):
        return step_reward(np.array([80.0]), risk, np.zeros(1), w, P)[0]

    low = np.full((1, HORIZON), 0.3)
    for n in (0, 8, 16):
        high = low.copy()
        high[0, n] = 0.6
        assert reward(high) < reward(low)


def test_v0_at_zero_risk_is_about_zero():
    w = horizon_weights(P.future_discount, P.horizon_steps)
    r = step_reward(np.array([80.0]), np.zeros((1, HORIZON)), np.zeros(1), w, P)[0]
    assert 80.0 - r == pytest.approx(80.0 * P.penalty_at_zero_risk, rel=1e-6)


# --- strategy I: eq. 6, 7, 9 ---------------------------------------------------------------


def test_transition_discount_makes_switching_harder():
    def winner(transition_discount, quadruped_speed):
        p = LocomotionParameters(transition_discount=transition_discount,
                                 initial_speed_mps={"biped": 0.08, "quadruped": quadruped_speed})
        selector = RewardSelector(p.gaits, "biped", p)
        selector.update([0.08, quadruped_speed], flat(0.2, 0.2))
        return selector.select()

    assert winner(1.0, 0.085) == "quadruped"  # no discount: the faster gait wins
    assert winner(0.8, 0.085) == "biped"  # gamma_T: the other gait must be worth 1 / 0.8 more
    assert winner(0.8, 0.105) == "quadruped"


def test_rewards_accumulate_with_the_past_discount_and_reset_after_a_selection():
    selector = RewardSelector(P.gaits, "biped", P)
    selector.update([0.08, 0.025], flat(0.1, 0.1))
    first = selector.rewards.copy()
    selector.update([0.08, 0.025], flat(0.1, 0.1))
    np.testing.assert_allclose(selector.rewards, first * (1 + P.past_discount))
    selector.select()
    assert (selector.rewards == 0).all()


def test_layer_changes_gait_only_at_a_decision_point():
    layer = LocomotionLayer(P)
    for _ in range(20):
        layer.update(flat(0.95, 0.05))  # the biped is about to fall
        assert layer.gait == "biped"
    selection = layer.select()
    assert selection.switched and selection.gait == "quadruped" and layer.gait == "quadruped"
    assert selection.rewards["quadruped"] > selection.rewards["biped"]
    assert all(v == 0 for v in layer.rewards.values())
    assert layer.speed_mps == layer.basis_speed_mps["quadruped"]  # the new gait starts at its basis speed


def test_stable_biped_is_kept_over_the_slower_quadruped():
    layer = LocomotionLayer(P)
    layer.update(flat(0.1, 0.01))
    assert not layer.select().switched


def test_three_options():
    p = LocomotionParameters(initial_speed_mps={"biped": 0.08, "quadruped": 0.025, "brachiation": 0.05})
    layer = LocomotionLayer(p)
    risk = np.array([np.full(HORIZON, 0.9), np.full(HORIZON, 0.1), np.full(HORIZON, 0.2)])
    layer.update(risk)
    assert layer.select().gait == "brachiation"


def test_risk_of_the_wrong_shape_or_not_a_probability_is_rejected():
    layer = LocomotionLayer(P)
    with pytest.raises(ValueError, match=r"risk: expected shape \(2, 17\)"):
        layer.update(np.zeros((17, 2)))
    for bad in (np.nan, 1.5, -0.1):
        risk = flat(0.1, 0.1)
        risk[1, 3] = bad
        with pytest.raises(ValueError, match="probability in"):
            layer.update(risk)


def test_a_risk_per_speed_of_the_wrong_shape_or_not_a_probability_is_rejected():
    layer = LocomotionLayer(P)
    with pytest.raises(ValueError, match=r"speed_risk: expected shape \(2, 17\)"):
        layer.update(flat(0.1, 0.1), np.zeros((3, HORIZON)))
    with pytest.raises(ValueError, match="speed_risk: every Falling Risk must be a probability"):
        layer.update(flat(0.1, 0.1), np.full((2, HORIZON), np.nan))


# --- strategy II: eq. 10-16 ----------------------------------------------------------------


def test_a_risk_per_speed_makes_strategy_two_choose_by_it():
    # The same risk at v_n: with no risk per speed the biped speeds up; where v_n + dv is riskier it holds,
    # and where v_n - dv is also safer it slows down. A risk per speed held at v_n's changes nothing.
    risk = flat(0.45, 0.05)  # near D = 1/2
    choices = {}
    for name, speed_risk in {"none": None, "same": risk[[0, 0]], "faster riskier": [[0.45] * HORIZON, [0.6] * HORIZON],
                             "slower safer": [[0.05] * HORIZON, [0.6] * HORIZON]}.items():
        layer = LocomotionLayer(P)
        choices[name] = layer.update(risk, None if speed_risk is None else np.asarray(speed_risk))
    v_n, dv = P.initial_speed_mps["biped"], P.speed_step_mps("biped")
    assert choices["none"] == choices["same"] == pytest.approx(v_n + dv)
    assert choices["faster riskier"] == pytest.approx(v_n)
    assert choices["slower safer"] == pytest.approx(v_n - dv)


def test_the_candidate_speeds_stay_inside_the_range():
    layer = LocomotionLayer(P)
    low, high = P.speed_limits_mps("biped")
    dv = P.speed_step_mps("biped")
    assert layer.speed_candidates_mps() == pytest.approx((P.initial_speed_mps["biped"] - dv,
                                                          P.initial_speed_mps["biped"] + dv))
    for _ in range(40):
        layer.update(flat(0.0, 0.0))
    assert layer.speed_candidates_mps() == pytest.approx((high - dv, high))


def test_speed_rises_when_stable_and_stays_in_range():
    adjuster = SpeedAdjuster("biped", P)
    speeds = [adjuster.adjust(np.full(HORIZON, 0.05)) for _ in range(40)]
    assert speeds[0] == pytest.approx(0.080 + P.speed_step_mps("biped"))
    assert max(speeds) == pytest.approx(0.120) and speeds[-1] == pytest.approx(0.120)


def test_speed_falls_when_uncertain_and_holds_when_unstable():
    adjuster = SpeedAdjuster("biped", P)
    adjuster.speed_mps = 0.12
    assert adjuster.adjust(np.full(HORIZON, 0.5)) == pytest.approx(0.115)
    assert adjuster.adjust(np.full(HORIZON, 0.9)) == pytest.approx(0.115)


def test_basis_speed_follows_the_ema_of_the_applied_steps():
    adjuster = SpeedAdjuster("biped", P)
    step = P.speed_step_mps("biped")
    for _ in range(3):
        adjuster.adjust(np.full(HORIZON, 0.05))  # three steps up
    ema = step * (1 - (1 - P.basis_speed_discount) ** 3)  # eq. 15 with gamma_v = 0.5
    assert adjuster.ema_mps == pytest.approx(ema)
    adjuster.update_basis()  # eq. 16
    assert adjuster.basis_speed_mps == pytest.approx(0.080 + ema) and adjuster.ema_mps == 0.0


def test_speed_influence_shifts_the_predicted_risk():
    adjuster = SpeedAdjuster("biped", P)
    assert adjuster.risk_shift(0.09) == pytest.approx(0.01)  # C_v = v_b: S* = S + dv
    other = SpeedAdjuster("biped", LocomotionParameters(speed_influence_mps=0.4))
    assert other.risk_shift(0.09) == pytest.approx(0.4 * 0.01 / 0.08)


# --- the paper's analysis, Section V-C and Fig. 5 ------------------------------------------


def test_gradient_is_the_derivative_of_the_reward():
    p = paper_analysis_parameters()
    for s in (0.1, 0.45, 0.6, 0.9):
        for dv in (-0.03, 0.0, 0.03):
            def reward(v):
                shift = np.array([v - 0.08])
                return step_reward(np.array([1000 * v]), np.array([[s]]), shift, np.ones(1), p)[0]

            numeric = (reward(0.08 + dv + 1e-7) - reward(0.08 + dv - 1e-7)) / 2e-7
            assert reward_speed_gradient(s, dv, 0.08, p) == pytest.approx(numeric, rel=1e-5, abs=1e-6)


@pytest.fixture(scope="module")
def biped_regions():
    return speed_regions("biped")


def test_the_three_regions_come_in_the_paper_order(biped_regions):
    (s1, e1), (s2, e2), (s3, e3) = (biped_regions.bounds(i) for i in (1, 2, 3))
    assert s1 == 0.0 and e1 < s2 <= e2 < s3 and e3 == 1.0
    assert 0.3 < e1 < 0.5 < e2 < 0.8


def test_region_i_stable_speed_rises_for_every_dv(biped_regions):
    g = biped_regions.gradient[:, biped_regions.region == 1]
    assert (g > 0).all()


def test_region_ii_uncertain_speed_falls_at_high_dv(biped_regions):
    g = biped_regions.gradient[:, biped_regions.region == 2]
    assert (g[-1] < 0).all()  # the highest dv
    assert (g < 0).mean() > 0.5


def test_region_iii_unstable_speed_change_is_below_the_resolution(biped_regions):
    g = biped_regions.gradient[:, biped_regions.region == 3]
    assert (np.abs(g) * P.speed_step_mps("biped") <= P.reward_resolution).all()


@pytest.mark.parametrize("region, start_mps, expected", [(1, 0.08, "up"), (2, 0.12, "down"), (3, 0.08, "hold")])
def test_the_adjuster_behaves_as_its_region_says(biped_regions, region, start_mps, expected):
    low, high = biped_regions.bounds(region)
    p = paper_analysis_parameters()
    for s in np.linspace(low, high, 7)[1:-1]:
        adjuster = SpeedAdjuster("biped", p)
        adjuster.speed_mps = start_mps
        change = adjuster.adjust(np.array([s])) - start_mps
        if expected == "up":
            assert change > 0
        elif expected == "down":
            assert change < 0
        else:
            assert change == 0


def test_the_quadruped_speeds_up_wherever_it_can_decide():
    regions = speed_regions("quadruped")
    assert np.isnan(regions.bounds(2)[0])  # no region (ii): it slows down nowhere, as in the experiment


# --- properties ------------------------------------------------------------------------------


@st.composite
def parameters(draw):
    return LocomotionParameters(
        past_discount=draw(st.floats(0, 1)),
        future_discount=draw(st.floats(0, 1)),
        transition_discount=draw(st.floats(0, 1)),
        horizon_steps=draw(st.integers(0, 20)),
        basis_speed_discount=draw(st.floats(0, 1)),
        penalty_at_zero_risk=draw(st.floats(1e-12, 0.4)),
        reward_resolution=draw(st.floats(0, 5)),
    )


@settings(max_examples=60, deadline=None)
@given(params=parameters(), data=st.data())
def test_layer_is_finite_deterministic_and_keeps_the_speed_in_range(params, data):
    n = params.horizon_steps + 1
    risks = data.draw(st.lists(arrays(float, (2, n), elements=st.sampled_from([0.0, 1.0]) | st.floats(0, 1)),
                               min_size=1, max_size=12))
    decide = data.draw(st.lists(st.booleans(), min_size=len(risks), max_size=len(risks)))
    runs = []
    for _ in range(2):
        layer, trace = LocomotionLayer(params), []
        for risk, at_decision_point in zip(risks, decide):
            speed = layer.update(risk)
            low, high = params.speed_limits_mps(layer.gait)
            assert low <= speed <= high
            assert all(np.isfinite(v) for v in layer.rewards.values())
            if at_decision_point:
                trace.append(layer.select().gait)
            trace.append(speed)
            for gait, basis in layer.basis_speed_mps.items():
                low, high = params.speed_limits_mps(gait)
                assert low <= basis <= high
        runs.append(trace)
    assert runs[0] == runs[1]


def test_the_fig5_script_writes_a_png_and_the_region_bounds(tmp_path, capsys):
    from falling_risk.cli import main

    assert main(["fig5", "--out", str(tmp_path / "fig5.png")]) == 0
    assert (tmp_path / "fig5.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    printed = capsys.readouterr().out
    assert "region (i) stable" in printed and "region (iii) unstable" in printed
