"""From labelled episodes to fitted models and a table that compares them on held-out episodes.

The pieces of the offline pipeline that come after the simulation campaign:
:func:`training_table` labels every episode (:mod:`learning.labels`) into
one table of rows in the network's node names; :func:`fit_models` fits the
learned network and its baselines on the training episodes;
:func:`compare` scores them all on the same held-out episodes.

The baselines, on exactly the same rows:

* ``hand-set``: the core's hand-set CPTs (:func:`falling_risk.paper_model`);
* ``logistic``: logistic regression on the raw readings and the gait;
* ``boosting``: gradient-boosted trees on the same;
* ``threshold``: the single reading (relative to its gait's x_max) that best
  ranks the training rows, as a step rule whose two levels are the fall
  rates seen on either side of the best threshold.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.linear_model import LogisticRegression
from sklearn.metrics import roc_auc_score, roc_curve
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from falling_risk.model import FallingRiskModel
from learning.em import SoftEvidenceEM
from learning.evaluation import classification_scores, lead_time
from learning.labels import factor_labels, fall_labels

#: The episode log's measurement columns, in the order of the network's measured nodes.
LOG_MEASUREMENTS = ("x1", "x2", "x3", "x4", "x5", "x6")


def training_table(episodes, limits, horizon_s: float) -> tuple[pd.DataFrame, dict]:
    """Labelled rows of every episode, and the fall time of each episode that fell.

    Parameters
    ----------
    episodes : iterable of (episode id, log DataFrame, outcome)
        As :func:`robot.episode.run_episode` gives them; diverged episodes
        are left out.
    limits : GaitLimits
        Names the measured nodes (the log's x1..x6, in order) and their x_max.
    horizon_s : float
        H of the fall label Z.

    Returns
    -------
    rows : pandas.DataFrame
        ``episode``, ``time_s``, the measured nodes (raw readings), ``gait``,
        Y1..Y3 and Z. Rows with a reading missing (the laser sees nothing
        there) are dropped: the fits need every reading.
    fall_times_s : dict
        Episode -> time of its fall [s].
    """
    tables, fall_times_s = [], {}
    for episode, log, outcome in episodes:
        if outcome == "diverged":
            continue
        labelled = factor_labels(fall_labels(log, outcome, horizon_s), limits)
        if outcome == "fall":
            fall_times_s[episode] = float(log.loc[log["fall"].astype(bool), "time_s"].iloc[0])
        renamed = labelled.rename(columns=dict(zip(LOG_MEASUREMENTS, limits.nodes)))
        tables.append(renamed[["time_s", *limits.nodes, "gait", "Y1", "Y2", "Y3", "Z"]].assign(episode=episode))
    rows = pd.concat(tables, ignore_index=True)
    return rows[np.isfinite(rows[list(limits.nodes)]).all(axis=1)].reset_index(drop=True), fall_times_s


def _features(rows: pd.DataFrame, model: FallingRiskModel) -> np.ndarray:
    """Raw readings and a one-hot gait, for the scikit-learn baselines."""
    gaits = np.array(model.gaits)
    return np.column_stack([rows[list(model.structure.measured)].to_numpy(dtype=float),
                            (rows["gait"].to_numpy()[:, None] == gaits[None, :]).astype(float)])


def _risk(model: FallingRiskModel, rows: pd.DataFrame) -> np.ndarray:
    """S of each row's own gait."""
    gait = model.limits.gait_index(rows["gait"])
    return model.risk_batch(rows[list(model.structure.measured)].to_numpy(dtype=float))[np.arange(len(rows)), gait]


class ThresholdRule:
    """One reading over its gait's x_max against one threshold: the simplest baseline."""

    def fit(self, rows: pd.DataFrame, model: FallingRiskModel) -> ThresholdRule:
        scaled = self._scaled(rows, model)
        z = rows["Z"].to_numpy()
        aucs = [roc_auc_score(z, scaled[:, i]) for i in range(scaled.shape[1])]
        self.node_ = model.structure.measured[int(np.argmax(aucs))]
        column = scaled[:, int(np.argmax(aucs))]
        false_positive, true_positive, thresholds = roc_curve(z, column)
        self.threshold_ = float(thresholds[np.argmax(true_positive - false_positive)])  # Youden's J
        above = column >= self.threshold_
        self.levels_ = (float(z[~above].mean()) if (~above).any() else 0.0, float(z[above].mean()))
        return self

    def risk(self, rows: pd.DataFrame, model: FallingRiskModel) -> np.ndarray:
        column = self._scaled(rows, model)[:, model.structure.measured.index(self.node_)]
        return np.where(column >= self.threshold_, self.levels_[1], self.levels_[0])

    @staticmethod
    def _scaled(rows, model):
        return np.abs(rows[list(model.structure.measured)].to_numpy(dtype=float)) / model.limits.x_max_of(rows["gait"])


def fit_models(train: pd.DataFrame, start: FallingRiskModel, hand_set: FallingRiskModel, max_iterations: int = 50):
    """The learned network (EM with labelled factors, from ``start``) and the baselines, fitted on ``train``.

    ``hand_set`` is the hand-set baseline; ``start`` may have another structure (a learned one) and
    CPTs counted from the data, so it is no baseline. Returns the learned model, and name -> a
    function of rows that gives their risks (the learned network's included).
    """
    learned = SoftEvidenceEM(start, max_iterations=max_iterations).fit(train).model_
    features, z = _features(train, start), train["Z"].to_numpy()
    logistic = make_pipeline(StandardScaler(), LogisticRegression(max_iter=1000)).fit(features, z)
    boosting = HistGradientBoostingClassifier(random_state=0).fit(features, z)
    rule = ThresholdRule().fit(train, start)
    return learned, {
        "learned network": lambda rows: _risk(learned, rows),
        "hand-set": lambda rows: _risk(hand_set, rows),
        "logistic": lambda rows: logistic.predict_proba(_features(rows, start))[:, 1],
        "boosting": lambda rows: boosting.predict_proba(_features(rows, start))[:, 1],
        "threshold": lambda rows: rule.risk(rows, start),
    }


def compare(models: dict, test: pd.DataFrame, fall_times_s: dict, false_alarms_per_min: float = 1.0,
            window_s: float = 5.0) -> pd.DataFrame:
    """One row per model: the scores of :func:`classification_scores` and the median lead time, on ``test``."""
    table = []
    for name, predict in models.items():
        risk = predict(test)
        warning = lead_time(test.assign(risk=risk), fall_times_s, false_alarms_per_min, window_s)
        table.append({"model": name, **classification_scores(test["Z"], risk),
                      "median_lead_time_s": warning.median_s, "false_alarms_per_min": warning.false_alarms_per_min})
    return pd.DataFrame(table).set_index("model")
