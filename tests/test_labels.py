"""Labels from episode logs (Z within a horizon) and splits by episode."""

import numpy as np
import pandas as pd
import pytest

from learning.campaign.labels import SPLITS, fall_labels, split_by_episode, step_labels


def episode_log(seconds=10.0, fall_at_s=None, transition=(None, None)):
    time_s = np.round(np.arange(0.0, seconds + 1e-9, 0.02), 3)
    if fall_at_s is not None:
        time_s = time_s[time_s <= fall_at_s]
    mode = np.where((time_s >= (transition[0] or np.inf)) & (time_s < (transition[1] or np.inf)), "transition",
                    "walking")
    fall = np.zeros(len(time_s), dtype=bool)
    if fall_at_s is not None:
        fall[-1] = True
    return pd.DataFrame({"time_s": time_s, "mode": mode, "fall": fall, "x1": np.linspace(0, 1, len(time_s))})


@pytest.mark.parametrize("horizon_s", [0.5, 1.0, 2.0])
def test_z_is_one_exactly_within_the_horizon_before_the_fall(horizon_s):
    rows = fall_labels(episode_log(fall_at_s=6.0), "fall", horizon_s)
    assert rows["time_s"].max() == 6.0
    assert (rows.loc[rows["Z"] == 1, "time_s"] >= 6.0 - horizon_s - 1e-9).all()
    assert (rows.loc[rows["Z"] == 0, "time_s"] < 6.0 - horizon_s).all()
    assert rows["Z"].sum() == round(horizon_s / 0.02) + 1


def test_an_episode_at_the_goal_is_all_zero_and_a_timeout_loses_its_censored_end():
    log = episode_log(seconds=10.0)
    goal = fall_labels(log, "goal", 1.0)
    assert len(goal) == len(log) and goal["Z"].eq(0).all()
    timeout = fall_labels(log, "timeout", 1.0)
    assert timeout["time_s"].max() == pytest.approx(9.0) and timeout["Z"].eq(0).all()


def test_rows_in_a_transition_are_dropped_and_the_rest_keep_their_columns():
    rows = fall_labels(episode_log(transition=(2.0, 4.0)), "goal", 1.0)
    assert not rows["time_s"].between(2.0, 3.99).any()
    assert {"x1", "Z", "mode"} <= set(rows.columns)


@pytest.mark.parametrize("outcome, log, match", [
    ("diverged", episode_log(), "outcome"),
    ("fall", episode_log(), "no row is flagged"),
    ("goal", episode_log(fall_at_s=3.0), "flagged as a fall"),
    ("goal", episode_log().drop(columns="fall"), "missing column"),
])
def test_episodes_that_cannot_be_labelled_are_refused_by_name(outcome, log, match):
    with pytest.raises(ValueError, match=match):
        fall_labels(log, outcome, 1.0)


@pytest.mark.parametrize("horizon_s", [0.0, -1.0, float("nan"), float("inf")])
def test_a_horizon_must_be_positive_and_finite(horizon_s):
    with pytest.raises(ValueError, match="horizon_s"):
        fall_labels(episode_log(), "goal", horizon_s)


def test_splits_are_by_episode_in_the_fractions_and_repeatable():
    episodes = np.repeat(np.arange(50), 7)  # 7 rows per episode
    split = split_by_episode(episodes, seed=3)
    assert len(split) == 50 and set(split.values()) == set(SPLITS)
    counts = {name: list(split.values()).count(name) for name in SPLITS}
    assert counts == {"train": 30, "validation": 10, "test": 10}
    assert split == split_by_episode(range(50), seed=3)
    assert split != split_by_episode(range(50), seed=4)
    assert split_by_episode(range(3), fractions=(0.5, 0.5, 0.0)).keys() == {0, 1, 2}
    with pytest.raises(ValueError, match="fractions"):
        split_by_episode(range(5), fractions=(0.5, 0.4, 0.2))


def test_factors_are_labelled_against_the_x_max_of_each_rows_gait():
    from falling_risk import GaitLimits
    from learning.campaign.labels import factor_labels
    limits = GaitLimits.paper()
    biped, quadruped = (dict(zip(limits.nodes, limits.x_max[g])) for g in ("biped", "quadruped"))
    rows = pd.DataFrame({
        "gait": ["biped", "quadruped", "biped", "biped", "quadruped"],
        "cog_error_true_m": [biped["X2"] * 1.1, biped["X2"] * 1.1, 0.0, 0.0, 0.0],  # over the biped's, not the crawl's
        "tilt_error_true_rad": [0.0, 0.0, biped["X3"] * 1.1, 0.0, 0.0],
        "support_margin_m": [0.01, 0.01, 0.01, -0.01, np.nan],
        "step_height_ahead_true_m": [0.0, quadruped["X6"] * 0.9, 0.0, 0.0, quadruped["X6"] * 1.1],
    })
    labelled = factor_labels(rows, limits)
    assert labelled["Y1"].tolist() == [1, 0, 0, 0, 0]
    assert labelled["Y2"].tolist() == [0, 0, 1, 1, 0]
    assert labelled["Y3"].tolist() == [0, 0, 0, 0, 1]
    with pytest.raises(ValueError, match="ground-truth"):
        factor_labels(rows.drop(columns="support_margin_m"), limits)
    with pytest.raises(ValueError, match="gait"):
        factor_labels(rows.assign(gait="hopping"), limits)


def walking_log(seconds=6.0, fall_at_s=None, transition=(None, None), period_s=1.0):
    """A biped log of 20 ms rows, a double support at the start of every ``period_s``, x1 = the time."""
    log = episode_log(seconds, fall_at_s, transition)
    t = log["time_s"].to_numpy()
    return log.assign(gait="biped", double_support=np.round(t % period_s, 3) < 0.2, x1=t, x2=0.01, x3=0.02,
                      x4=0.1, x5=0.0, x6=np.round(t, 2), tilt_error_true_rad=t / 100, support_margin_m=-t)


def test_a_step_row_holds_what_the_layer_decided_on_and_z_of_that_step():
    rows = step_labels(walking_log(fall_at_s=4.5), "fall")
    assert rows["time_s"].tolist() == [0.1, 1.0, 2.0, 3.0, 4.0]  # the first once five samples have come
    assert rows["Z"].tolist() == [0, 0, 0, 0, 1]  # the fall at 4.5 s came in the step begun at 4 s
    second = rows.iloc[1]
    assert second["x1"] == pytest.approx(np.mean(np.arange(0.1, 1.0 - 1e-9, 0.02)))  # the samples since the last
    assert second["x6"] == pytest.approx(0.98)  # the latest reading when it decided
    assert second["step_end_s"] == 2.0 and second["tilt_error_true_rad"] == pytest.approx(0.0198)
    assert second["support_margin_m"] == pytest.approx(-1.98)  # the step's worst


def test_a_step_cut_short_by_the_end_is_censored_and_a_push_drops_the_step_it_began_in():
    log = walking_log(seconds=6.0)
    assert step_labels(log, "timeout")["time_s"].max() == 5.0  # the step begun at 6 s, the last row, is cut short
    assert step_labels(log, "goal")["Z"].eq(0).all()
    pushed = step_labels(log, "timeout", unsensed_s=[2.5, 0.5])
    assert pushed["time_s"].tolist() == [1.0, 3.0, 4.0, 5.0]


def test_a_transition_drops_its_samples_and_the_next_decision_waits_for_five():
    rows = step_labels(walking_log(seconds=8.0, transition=(2.0, 3.0)), "goal")
    assert not rows["time_s"].between(2.01, 3.0).any()  # decided at 2 s, then the transition
    after = rows[rows["time_s"] > 2.0].iloc[0]
    assert after["time_s"] == 3.1 and after["x1"] == pytest.approx(3.04)  # on the five samples after it


def test_a_step_log_without_the_decision_columns_is_refused_by_name():
    with pytest.raises(ValueError, match="double_support"):
        step_labels(walking_log().drop(columns="double_support"), "goal")
