"""The baselines the learned network is compared with, as estimators of the training table.

On exactly the same rows as the learned network (:mod:`learning.pipeline`):

* :class:`FixedModel`: a given model, whose fit learns nothing; with the
  core's hand-set CPTs (:func:`falling_risk.paper_model`) it is the
  ``hand-set`` baseline;
* :class:`ReadingsClassifier`: a scikit-learn classifier on the raw readings
  and a one-hot gait; the ``logistic`` (logistic regression) and
  ``boosting`` (gradient-boosted trees) baselines;
* :class:`ThresholdRule`: the single reading (relative to its gait's x_max)
  that best ranks the training rows, as a step rule whose two levels are
  the fall rates seen on either side of the best threshold.

Like every learner of :mod:`learning` (see :mod:`learning.base`) they take
the training table in ``fit(rows)`` and ``predict_proba(rows)``.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from sklearn.base import BaseEstimator, clone
from sklearn.metrics import roc_auc_score, roc_curve
from sklearn.utils.validation import check_is_fitted

from falling_risk.limits import GaitLimits
from falling_risk.model import FallingRiskModel
from learning.base import NetworkEstimator, as_proba, checked_readings


class FixedModel(NetworkEstimator):
    """A model that is not fitted to the rows: its predictions are ``model``'s Falling Risk.

    Parameters
    ----------
    model : FallingRiskModel
        The model, for example the hand-set one (:func:`falling_risk.paper_model`).

    Attributes
    ----------
    model_ : FallingRiskModel
        ``model`` itself.

    Examples
    --------
    >>> import pandas as pd
    >>> from falling_risk import paper_model
    >>> rows = pd.DataFrame([[0.01, 0.005, 0.02, 0.05, 0.0, 0.05]], columns=["X1", "X2", "X3", "X4", "X5", "X6"])
    >>> FixedModel(paper_model()).fit(rows).predict_proba(rows.assign(gait="biped"))[:, 1].round(3)
    array([0.779])
    """

    def __init__(self, model: FallingRiskModel):
        self.model = model

    def fit(self, rows: pd.DataFrame) -> FixedModel:
        """Learn nothing from ``rows`` (they are not read): ``model_`` is ``model``, and the estimator is returned.

        Parameters
        ----------
        rows : pandas.DataFrame
            The training table, for the estimator convention only.

        Returns
        -------
        FixedModel
            The estimator itself, ``model_`` set.
        """
        self.model_ = self.model
        return self


def readings_and_gait(rows: pd.DataFrame, limits: GaitLimits) -> np.ndarray:
    """The raw readings of ``limits``' measured nodes and a one-hot gait (one column per gait of ``limits``).

    Parameters
    ----------
    rows : pandas.DataFrame
        The training table: the measured nodes' raw readings (in each node's unit) and ``gait``.
    limits : GaitLimits
        The measured nodes (in column order) and the gaits (in one-hot order).

    Returns
    -------
    numpy.ndarray
        Shape (n_rows, n_measured + n_gaits): the readings, then 1.0 in the column of the row's gait and 0.0
        in the others (all 0.0 for a gait not in ``limits``).

    Raises
    ------
    InvalidTrainingDataError
        A column is missing, or a reading is not finite.
    """
    gaits = np.array(limits.gaits)
    return np.column_stack([checked_readings(rows, limits.nodes),
                            (rows["gait"].to_numpy()[:, None] == gaits[None, :]).astype(float)])


class ReadingsClassifier(BaseEstimator):
    """A scikit-learn classifier of Z on the raw readings and the gait (one-hot).

    Parameters
    ----------
    estimator : scikit-learn classifier
        Cloned and fitted to ``(readings_and_gait(rows), Z)``.
    limits : GaitLimits
        The measured nodes (the readings' columns) and the gaits.

    Attributes
    ----------
    estimator_ : scikit-learn classifier
        The fitted clone of ``estimator``.

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> from sklearn.linear_model import LogisticRegression
    >>> from falling_risk import GaitLimits
    >>> rng = np.random.default_rng(0)
    >>> rows = pd.DataFrame(np.abs(rng.normal(0.0, 0.03, (200, 6))), columns=[f"X{i}" for i in range(1, 7)])
    >>> rows = rows.assign(gait="biped", Z=(rows["X1"] > 0.04).astype(int))
    >>> logistic = ReadingsClassifier(LogisticRegression(), GaitLimits.paper()).fit(rows)
    >>> logistic.predict_proba(rows[:2]).shape
    (2, 2)
    """

    def __init__(self, estimator, limits: GaitLimits):
        self.estimator = estimator
        self.limits = limits

    def fit(self, rows: pd.DataFrame) -> ReadingsClassifier:
        """Fit a clone of ``estimator`` to the rows' readings and gait, and their Z.

        Parameters
        ----------
        rows : pandas.DataFrame
            The training table: the readings of ``limits``' nodes, ``gait`` and ``Z``.

        Returns
        -------
        ReadingsClassifier
            The estimator itself, ``estimator_`` fitted.
        """
        self.estimator_ = clone(self.estimator).fit(readings_and_gait(rows, self.limits), rows["Z"].to_numpy())
        return self

    def predict_proba(self, rows: pd.DataFrame) -> np.ndarray:
        """The fitted classifier's [Pr(Z = 0), Pr(Z = 1)] of every row: an array of shape (n_rows, 2).

        Parameters
        ----------
        rows : pandas.DataFrame
            The readings of ``limits``' nodes and ``gait``; other columns are ignored.

        Returns
        -------
        numpy.ndarray
            Shape (n_rows, 2): Pr(no fall), Pr(fall).
        """
        check_is_fitted(self)
        return self.estimator_.predict_proba(readings_and_gait(rows, self.limits))


class ThresholdRule(BaseEstimator):
    """One reading over its gait's x_max against one threshold: the simplest baseline.

    Parameters
    ----------
    limits : GaitLimits
        The measured nodes and each gait's x_max.

    Attributes
    ----------
    node_ : str
        The measured node whose ``|x| / x_max`` ranks the training rows best (ROC-AUC).
    threshold_ : float
        The threshold on it of the highest Youden's J (true minus false positive rate).
    levels_ : tuple of float
        The fall rates of the training rows below and at or over the threshold:
        the risk the rule predicts on either side.

    Examples
    --------
    >>> import pandas as pd
    >>> from falling_risk import GaitLimits
    >>> rows = pd.DataFrame({"X1": [0.0, 0.01, 0.04, 0.06], "X2": 0.0, "X3": 0.0, "X4": 0.0, "X5": 0.0,
    ...                      "X6": 0.0, "gait": "biped", "Z": [0, 0, 1, 1]})
    >>> rule = ThresholdRule(GaitLimits.paper()).fit(rows)
    >>> rule.node_, round(rule.threshold_, 6), rule.levels_  # x1 / x1_max = 0.8 (x1 = 0.04 m) and over: all fell
    ('X1', 0.8, (0.0, 1.0))
    """

    def __init__(self, limits: GaitLimits):
        self.limits = limits

    def fit(self, rows: pd.DataFrame) -> ThresholdRule:
        """Choose the reading and the threshold on the rows, and the risk on either side.

        Parameters
        ----------
        rows : pandas.DataFrame
            The training table, with rows both with and without a fall (Z).

        Returns
        -------
        ThresholdRule
            The estimator itself, with ``node_``, ``threshold_`` and ``levels_``.
        """
        scaled = self._scaled(rows)
        z = rows["Z"].to_numpy()
        aucs = [roc_auc_score(z, scaled[:, i]) for i in range(scaled.shape[1])]
        self.node_ = self.limits.nodes[int(np.argmax(aucs))]
        column = scaled[:, int(np.argmax(aucs))]
        false_positive, true_positive, thresholds = roc_curve(z, column)
        self.threshold_ = float(thresholds[np.argmax(true_positive - false_positive)])  # Youden's J
        above = column >= self.threshold_
        self.levels_ = (float(z[~above].mean()) if (~above).any() else 0.0, float(z[above].mean()))
        return self

    def predict_proba(self, rows: pd.DataFrame) -> np.ndarray:
        """[1 - risk, risk] of every row, shape (n_rows, 2): the risk is ``levels_[1]`` where the row's reading
        of ``node_`` over its gait's x_max is at least ``threshold_``, and ``levels_[0]`` elsewhere.

        Parameters
        ----------
        rows : pandas.DataFrame
            The readings of ``limits``' nodes and ``gait``; other columns are ignored.

        Returns
        -------
        numpy.ndarray
            Shape (n_rows, 2): Pr(no fall), Pr(fall).
        """
        check_is_fitted(self)
        column = self._scaled(rows)[:, self.limits.nodes.index(self.node_)]
        return as_proba(np.where(column >= self.threshold_, self.levels_[1], self.levels_[0]))

    def _scaled(self, rows: pd.DataFrame) -> np.ndarray:
        return np.abs(checked_readings(rows, self.limits.nodes)) / self.limits.x_max_of(rows["gait"])
