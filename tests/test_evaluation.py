"""Scores, calibration and lead time of a Falling Risk on held-out rows."""

import numpy as np
import pandas as pd
import pytest

from learning.evaluation import classification_scores, expected_calibration_error, lead_time, plot_calibration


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
