"""The stability demand of a model of one step's risk: committed windows and the Youden threshold."""

import numpy as np
import pandas as pd
import pytest

from falling_risk import paper_model
from learning.base import InvalidTrainingDataError, falling_risk_of_rows
from learning.demand import committed_windows, stability_demand


def random_rows(seed, episodes=12):
    """Episodes of 5-15 steps, one gait each, that end in a fall or not, with readings that grow before a fall;
    each step commits the robot to 0-3 steps after it."""
    rng = np.random.default_rng(seed)
    tables = []
    for episode in range(episodes):
        n, gait, fell = int(rng.integers(5, 16)), rng.choice(["biped", "quadruped"]), rng.random() < 0.5
        z = np.zeros(n, dtype=int)
        z[-1] = fell
        readings = rng.uniform(0.0, 0.005, (n, 6)) + (fell * np.linspace(0, 0.06, n))[:, None] * [1, 1, 1, 4, 0, 0]
        tables.append(pd.DataFrame(readings, columns=[f"X{i}" for i in range(1, 7)]).assign(
            episode=episode, time_s=np.arange(n) * 1.0, gait=gait, window_steps=rng.integers(0, 4, n).astype(float),
            Z=z))
    return pd.concat(tables, ignore_index=True).sample(frac=1.0, random_state=seed)  # in no particular order


def brute_force_windows(rows, risk):
    kept = []
    for _, episode in rows.assign(risk=risk).sort_values(["episode", "time_s"]).groupby("episode"):
        p, z = episode["risk"].to_numpy(), episode["Z"].to_numpy()
        for k, width in enumerate(episode["window_steps"].astype(int)):
            window = slice(k, k + width + 1)
            if k + width + 1 <= len(p) or z[window].any():
                kept.append((1 - np.prod(1 - p[window]), bool(z[window].any())))
    return kept


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_each_step_is_committed_to_the_steps_its_episode_then_took(seed):
    rows = random_rows(seed)
    risk = falling_risk_of_rows(paper_model(), rows)
    windows = committed_windows(rows, risk)
    expected = brute_force_windows(rows, risk)
    assert len(windows) == len(expected)
    np.testing.assert_allclose(windows["committed_risk"], [r for r, _ in expected], rtol=1e-12)
    assert windows["fall_within"].tolist() == [f for _, f in expected]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_demand_is_the_committed_risk_of_the_largest_youden_index(seed):
    rows, model = random_rows(seed), paper_model()
    windows = committed_windows(rows, falling_risk_of_rows(model, rows))
    risk, fall = windows["committed_risk"].to_numpy(), windows["fall_within"].to_numpy()
    youden = {t: (risk[fall] >= t).mean() - (risk[~fall] >= t).mean() for t in np.unique(risk)}
    best = max(youden.values())
    demand = stability_demand(model, rows)
    assert youden[demand] == pytest.approx(best, abs=1e-12) and 0.0 < demand <= 1.0


def test_rows_the_demand_cannot_be_taken_from_are_refused_by_what_they_lack():
    rows, model = random_rows(0), paper_model()
    with pytest.raises(InvalidTrainingDataError, match=r"missing column\(s\) \['window_steps'\]"):
        stability_demand(model, rows.drop(columns="window_steps"))
    for bad in (np.nan, -1.0, 2.5):
        with pytest.raises(InvalidTrainingDataError, match="'window_steps' must be a whole number >= 0"):
            stability_demand(model, rows.assign(window_steps=np.where(rows["time_s"] == 3, bad, 1.0)))
    with pytest.raises(InvalidTrainingDataError, match="windows with a fall and windows without"):
        stability_demand(model, rows.assign(Z=0))
    backwards = pd.DataFrame({"episode": [0, 0, 1, 1], "time_s": [0.0, 1.0] * 2, "gait": "biped", "window_steps": 0.0,
                              "Z": [0, 1, 0, 0], **{f"X{i}": [0.0, 0.0, 0.05, 0.05] for i in range(1, 7)}})
    with pytest.raises(InvalidTrainingDataError, match="no threshold with a Youden index above 0"):
        stability_demand(model, backwards)  # the step that fell has the lowest risk
