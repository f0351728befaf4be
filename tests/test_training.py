"""From simulated episodes to labelled rows, fitted learners and their comparison on held-out episodes."""

import numpy as np
import pytest

from falling_risk import InvalidModelError, NetworkStructure, paper_model
from learning.campaign.labels import training_table
from learning.em import SoftEvidenceEM
from learning.evaluation import compare
from learning.pipeline import fit_baselines, fit_networks, start_model
from robot.episode import EpisodeConfig, run_episode

pytestmark = pytest.mark.slow  # DART episodes

MODEL = paper_model()


@pytest.fixture(scope="module")
def episodes():
    """Biped episodes on the rough course at 0.12 m/s, 10 s each, seed after seed until two fell and two ran
    out of time (which seeds do depends on the walker: the table is checked against their outcomes)."""
    runs, outcomes = [], []
    for seed in range(12):
        episode = run_episode(EpisodeConfig(course="rough", gait="biped", speed_mps=0.12, seed=seed, duration_s=10.0))
        runs.append((seed, episode.log, episode.summary["outcome"]))
        outcomes.append(episode.summary["outcome"])
        if outcomes.count("fall") >= 2 and len(outcomes) - outcomes.count("fall") >= 2:
            return runs
    pytest.fail(f"12 seeds did not give two falls and two runs to the end: {outcomes}")


@pytest.fixture(scope="module")
def table(episodes):
    return training_table(episodes, MODEL.limits, horizon=1.0)


def split(table, episodes):
    """Train on all but one falling and one standing episode; test on those two."""
    falling = [seed for seed, _, outcome in episodes if outcome == "fall"]
    standing = [seed for seed, _, outcome in episodes if outcome != "fall"]
    test = [falling[-1], standing[-1]]
    rows, fall_times_s = table
    return (rows[~rows["episode"].isin(test)], rows[rows["episode"].isin(test)],
            {e: t for e, t in fall_times_s.items() if e in test})


def test_the_table_holds_labelled_rows_of_every_episode_in_node_names(table, episodes):
    rows, fall_times_s = table
    fell = {seed for seed, _, outcome in episodes if outcome == "fall"}
    assert set(rows["episode"]) == {seed for seed, _, _ in episodes} and set(fall_times_s) == fell
    assert {*MODEL.structure.measured, "gait", "Y1", "Y2", "Y3", "Z"} <= set(rows.columns)
    assert np.isfinite(rows[list(MODEL.structure.measured)]).all().all()
    for episode, fall_s in fall_times_s.items():  # Z = 1 exactly in the last second before each fall
        mine = rows[rows["episode"] == episode]
        assert mine.loc[mine["Z"] == 1, "time_s"].min() >= fall_s - 1.0 - 1e-9
        assert mine.loc[mine["time_s"] < fall_s - 1.0, "Z"].eq(0).all()
    assert rows.loc[~rows["episode"].isin(fell), "Z"].eq(0).all()


def test_learners_fitted_on_some_episodes_are_compared_on_others(table, episodes):
    train, test, falls = split(table, episodes)
    learned = SoftEvidenceEM(MODEL, max_iterations=20).fit(train)
    assert learned.score(train) > learned.log_likelihood_[0]  # EM fitted the rows: better than its start
    learners = {"learned network": learned, **fit_baselines(train, MODEL)}
    scores = compare({name: learner.predict_proba(test)[:, 1] for name, learner in learners.items()}, test, falls)
    assert list(scores.index) == ["learned network", "hand-set", "logistic", "boosting", "threshold"]
    assert scores[["roc_auc", "average_precision", "brier", "log_loss", "ece"]].notna().all().all()
    assert scores["roc_auc"].between(0, 1).all()
    for learner in learners.values():  # column 1: the risk of a fall, column 0 its complement
        proba = learner.predict_proba(test)
        assert proba.shape == (len(test), 2) and np.allclose(proba.sum(axis=1), 1.0)


def test_rows_of_a_gait_the_model_lacks_are_named(table, episodes):
    train, test, _ = split(table, episodes)
    with pytest.raises(InvalidModelError, match=r"unknown gait\(s\) \['crawl'\]"):
        fit_baselines(train, MODEL)["hand-set"].predict_proba(test.assign(gait="crawl"))


def test_the_hand_set_baseline_is_the_hand_set_model_whatever_the_start(table, episodes):
    train, test, _ = split(table, episodes)
    learned = NetworkStructure(measured=MODEL.structure.measured, factors=MODEL.structure.factors,
                               parents={"Y1": ("X2", "X3"), "Y2": ("X1", "X4"), "Y3": ("X5", "X6"), "Z": ("Y1", "Y2", "gait")})
    assert start_model(MODEL.structure, train, MODEL) is MODEL
    start = start_model(learned, train, MODEL)  # CPT counts on the readings' most probable states
    assert start.structure == learned and start.cpt_source == "learned"
    networks = fit_networks(train, {"learned": learned}, MODEL, max_iterations=2)
    hand_set = fit_baselines(train, MODEL)["hand-set"].predict_proba(test)[:, 1]
    np.testing.assert_array_equal(hand_set, MODEL.risk_batch(
        test[list(MODEL.structure.measured)].to_numpy())[np.arange(len(test)), MODEL.limits.gait_index(test["gait"])])
    assert not np.allclose(hand_set, networks["learned"].predict_proba(test)[:, 1])
