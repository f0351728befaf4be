"""From simulated episodes to labelled rows, fitted models and their comparison on held-out episodes."""

import numpy as np
import pytest

from falling_risk import InvalidModelError, paper_model
from learning.em import SoftEvidenceEM
from learning.parameters import CPTEstimator
from learning.structure import held_out_log_likelihood, most_probable_states
from learning.training import compare, fit_models, training_table
from robot.episode import EpisodeConfig, run_episode

MODEL = paper_model()


@pytest.fixture(scope="module")
def table():
    """Six 10 s biped episodes on the rough course at 0.12 m/s: four fall, two run out of time (seeds 4, 5)."""
    episodes = []
    for seed in range(6):
        episode = run_episode(EpisodeConfig(course="rough", gait="biped", speed_mps=0.12, seed=seed, duration_s=10.0))
        episodes.append((seed, episode.log, episode.summary["outcome"]))
    return training_table(episodes, MODEL.limits, horizon_s=1.0)


def test_the_table_holds_labelled_rows_of_every_episode_in_node_names(table):
    rows, fall_times_s = table
    assert set(rows["episode"]) == set(range(6)) and sorted(fall_times_s) == [0, 1, 2, 3]
    assert {*MODEL.structure.measured, "gait", "Y1", "Y2", "Y3", "Z"} <= set(rows.columns)
    assert np.isfinite(rows[list(MODEL.structure.measured)]).all().all()
    for episode, fall_s in fall_times_s.items():  # Z = 1 exactly in the last second before each fall
        mine = rows[rows["episode"] == episode]
        assert mine.loc[mine["Z"] == 1, "time_s"].min() >= fall_s - 1.0 - 1e-9
        assert mine.loc[mine["time_s"] < fall_s - 1.0, "Z"].eq(0).all()
    assert rows.loc[rows["episode"].isin([4, 5]), "Z"].eq(0).all()


def test_models_fitted_on_some_episodes_are_compared_on_others(table):
    rows, fall_times_s = table
    train, test = rows[rows["episode"].isin([0, 1, 3, 4])], rows[rows["episode"].isin([2, 5])]
    learned, models = fit_models(train, MODEL, MODEL, max_iterations=20)
    assert held_out_log_likelihood(learned, train) > held_out_log_likelihood(MODEL, train)  # EM fitted the rows
    scores = compare(models, test, {e: t for e, t in fall_times_s.items() if e in (2, 5)})
    assert list(scores.index) == ["learned network", "hand-set", "logistic", "boosting", "threshold"]
    assert scores[["roc_auc", "average_precision", "brier", "log_loss", "ece"]].notna().all().all()
    assert scores["roc_auc"].between(0, 1).all()


def test_rows_of_a_gait_the_model_lacks_are_named(table):
    rows, fall_times_s = table
    train = rows[rows["episode"].isin([0, 1, 3, 4])]
    _, models = fit_models(train, MODEL, MODEL, max_iterations=2)
    crawling = rows[rows["episode"].isin([2, 5])].assign(gait="crawl")
    with pytest.raises(InvalidModelError, match=r"unknown gait\(s\) \['crawl'\]"):
        models["hand-set"](crawling)


def test_the_hand_set_baseline_is_the_hand_set_model_whatever_the_start(table):
    rows, _ = table
    train, test = rows[rows["episode"].isin([0, 1, 3, 4])], rows[rows["episode"].isin([2, 5])]
    start = CPTEstimator(MODEL.structure, MODEL.gaits).fit(most_probable_states(train, MODEL.limits)).to_model(
        MODEL.limits)
    _, models = fit_models(train, start, MODEL, max_iterations=2)
    np.testing.assert_array_equal(models["hand-set"](test), MODEL.risk_batch(
        test[list(MODEL.structure.measured)].to_numpy())[np.arange(len(test)), MODEL.limits.gait_index(test["gait"])])
    assert not np.allclose(models["hand-set"](test), models["learned network"](test))
