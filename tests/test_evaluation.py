"""Scores, calibration and lead time of a Falling Risk on held-out rows."""

import numpy as np
import pandas as pd
import pytest

from sklearn.metrics import roc_auc_score

from learning.evaluation import (
    classification_scores,
    expected_calibration_error,
    lead_time,
    plot_calibration,
    roc_auc_difference,
)


def test_a_calibrated_risk_scores_a_small_calibration_error_and_a_biased_one_does_not():
    rng = np.random.default_rng(0)
    p = rng.random(200000)
    y = (rng.random(p.size) < p).astype(int)
    assert expected_calibration_error(y, p) < 0.01
    assert expected_calibration_error(y, np.clip(p + 0.2, 0, 1)) > 0.1
    scores = classification_scores(y, p)
    assert 0.8 < scores["roc_auc"] < 0.9 and scores["brier"] == pytest.approx(1 / 6, abs=0.01)


def test_scores_refuse_what_they_cannot_judge():
    with pytest.raises(ValueError, match="both"):
        classification_scores([0, 0], [0.1, 0.2])
    with pytest.raises(ValueError, match="probabilities"):
        classification_scores([0, 1], [0.1, np.nan])


def episodes(noise, seed=0):
    """Ten 60 s episodes at 50 Hz; the odd ones fall at 50 s, their risk ramping up over the 2 s before."""
    rng = np.random.default_rng(seed)
    rows, falls = [], {}
    for e in range(10):
        t = np.arange(0.0, 50.0 if e % 2 else 60.0, 0.02)
        risk = 0.1 + noise * rng.random(t.size)
        if e % 2:
            falls[e] = 50.0
            risk = np.where(t > 48.0, 0.9, risk)
        rows.append(pd.DataFrame({"episode": e, "time_s": t, "risk": risk}))
    return pd.concat(rows), falls


def test_a_risk_that_rises_2_s_before_each_fall_warns_2_s_ahead_without_false_alarms():
    rows, falls = episodes(noise=0.05)
    result = lead_time(rows, falls, false_alarms_per_min=1.0)
    assert result.false_alarms_per_min == 0.0
    assert result.median_s == pytest.approx(2.0, abs=0.03)
    assert len(result.lead_times_s) == 5


def test_noise_that_reaches_the_warning_level_costs_warning_time_or_false_alarms():
    rows, falls = episodes(noise=0.85)
    result = lead_time(rows, falls, false_alarms_per_min=1.0)
    assert result.false_alarms_per_min <= 1.0
    assert result.threshold > 0.9 and result.median_s == 0.0  # the threshold climbs over the warning level


def test_the_calibration_plot_is_written(tmp_path):
    rng = np.random.default_rng(1)
    p = rng.random(1000)
    plot_calibration({"model": ((rng.random(1000) < p).astype(int), p)}, tmp_path / "calibration.png")
    assert (tmp_path / "calibration.png").stat().st_size > 1000


def clustered_rows(seed=0, n_groups=60, rows_per_group=8):
    """Groups of identical rows (label and both risks): the most alike that the steps of one episode can be."""
    rng = np.random.default_rng(seed)
    y = (rng.random(n_groups) < 0.3).astype(int)
    p_a, p_b = y + rng.normal(0, 0.5, n_groups), y + rng.normal(0, 1.0, n_groups)
    return (*(np.repeat(a, rows_per_group) for a in (y, p_a, p_b)), np.repeat(np.arange(n_groups), rows_per_group))


def test_the_auc_difference_is_that_of_two_roc_auc_and_its_resamples_are_weighted_roc_auc():
    y, p_a, p_b, group = clustered_rows()
    p_a = np.round(p_a, 1)  # ties, as a network's few risk levels give
    d = roc_auc_difference(y, p_a, p_b, group, n_resamples=300, seed=3)
    assert d.value == pytest.approx(roc_auc_score(y, p_a) - roc_auc_score(y, p_b), abs=1e-12)
    rng = np.random.default_rng(3)  # the same draws, by sklearn's weighted ROC-AUC
    drawn = rng.multinomial(60, np.full(60, 1 / 60), 300)
    reference = [roc_auc_score(y, p_a, sample_weight=w[group]) - roc_auc_score(y, p_b, sample_weight=w[group])
                 for w in drawn if 0 < (w[group] * y).sum() < w[group].sum()]
    assert d.resamples == len(reference)
    assert (d.low, d.high) == pytest.approx(tuple(np.quantile(reference, [0.05, 0.95])), abs=1e-12)
    same = roc_auc_difference(y, p_a, p_a, group)
    assert same.value == same.low == same.high == 0.0


def test_resampling_whole_groups_widens_the_interval_of_rows_that_are_not_independent():
    y, p_a, p_b, group = clustered_rows(seed=1)
    by_group = roc_auc_difference(y, p_a, p_b, group)
    by_row = roc_auc_difference(y, p_a, p_b, np.arange(len(y)))
    assert by_group.low < by_group.value < by_group.high
    assert by_group.high - by_group.low > 2 * (by_row.high - by_row.low)  # 8 copies a group: sqrt(8) = 2.8


def test_the_auc_difference_refuses_what_it_cannot_resample():
    y, p_a, p_b, group = clustered_rows()
    with pytest.raises(ValueError, match="one value per row"):
        roc_auc_difference(y, p_a, p_b[:-1], group)
    with pytest.raises(ValueError, match="both falls"):
        roc_auc_difference(np.zeros_like(y), p_a, p_b, group)
    with pytest.raises(ValueError, match="level"):
        roc_auc_difference(y, p_a, p_b, group, level=1.0)
    one_fall = np.r_[np.ones(8), np.zeros(len(y) - 8)].astype(int)  # one group of 60 holds every fall
    with pytest.raises(ValueError, match="1 hold a fall"):
        roc_auc_difference(one_fall, p_a, p_b, group)
