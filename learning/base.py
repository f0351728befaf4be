"""What the learners of :mod:`learning` share: the training table, how its readings are read, and the estimator convention.

Every learner follows scikit-learn's convention. The constructor takes
hyper-parameters only and stores them unchanged; ``fit(...)`` returns the
estimator; what fitting finds is held in attributes whose names end in
``_``; predictions come from ``predict_proba``, whose column 1 is the Falling
Risk of each row's own gait (column 0 its complement). The learners of a
network (:class:`~learning.cpt.CPTEstimator`, :class:`~learning.em.SoftEvidenceEM`,
:class:`~learning.baselines.FixedModel`) hold their fitted
:class:`falling_risk.FallingRiskModel` in ``model_``.

Except :class:`~learning.classifier.FallingRiskClassifier` (the array-in
adapter that scikit-learn's model selection uses), they take the *training
table* (:func:`learning.campaign.labels.training_table`) whole, in
``fit(rows)`` and ``predict_proba(rows)``: a pandas DataFrame with one row
per sample and

* the measured nodes' raw readings, in columns named after the nodes
  (``X1`` .. ``X6``);
* ``gait``: the name of the row's gait;
* ``Y1`` .. ``Y3`` (0/1) where the simulator labels the factors;
* ``Z`` (0/1): a fall within the horizon.

Other columns (``episode``, ``time_s``) are ignored.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from sklearn.base import BaseEstimator
from sklearn.utils.validation import check_is_fitted

from falling_risk.errors import InvalidInputError
from falling_risk.evidence import probability_true
from falling_risk.limits import GaitLimits
from falling_risk.model import FallingRiskModel


class InvalidTrainingDataError(InvalidInputError):
    """Training rows that cannot be used; the message names the column."""


def checked_readings(rows: pd.DataFrame, measured) -> np.ndarray:
    """The raw readings of the ``measured`` columns of ``rows``, as floats of shape (rows, measured nodes).

    Parameters
    ----------
    rows : pandas.DataFrame
        The training table: the measured nodes' raw readings (in each node's unit) and ``gait``.
    measured : iterable of str
        The measured nodes' column names, in the order of the result's columns.

    Returns
    -------
    numpy.ndarray
        The readings, shape (n_rows, n_measured), every one finite.

    Raises
    ------
    InvalidTrainingDataError
        A column is missing (``gait`` included), or a reading is NaN or infinite (the message
        names the column, the row and the reading).
    """
    measured = list(measured)
    missing = [c for c in (*measured, "gait") if c not in rows.columns]
    if missing:
        raise InvalidTrainingDataError(f"rows: missing column(s) {missing}")
    x = rows[measured].to_numpy(dtype=float)
    bad = ~np.isfinite(x)
    if bad.any():
        row, column = np.argwhere(bad)[0]
        raise InvalidTrainingDataError(
            f"column {measured[column]!r}: reading {float(x[row, column])!r} at row {rows.index[row]!r}; "
            "training rows need every reading (drop or impute dropouts first)")
    return x


def most_probable_states(rows: pd.DataFrame, limits: GaitLimits) -> pd.DataFrame:
    """``rows`` with each measured reading replaced by its most probable X state (0/1) under eq. 2.

    X_i = 1 when Pr(X_i = 1) > 1/2, that is when ``|x_i|`` is over 0.674 sigma_i,
    with the sigma of the row's gait (eq. 3).

    Parameters
    ----------
    rows : pandas.DataFrame
        The training table: the measured nodes' raw readings (in each node's unit) and ``gait``.
    limits : GaitLimits
        The measured nodes and their x_max per gait.

    Returns
    -------
    pandas.DataFrame
        A copy of ``rows`` whose measured columns hold 0 or 1.

    Raises
    ------
    InvalidTrainingDataError
        A column is missing, or a reading is not finite.
    falling_risk.InvalidModelError
        A row's gait is not one of ``limits``.

    Examples
    --------
    >>> import pandas as pd
    >>> from falling_risk import GaitLimits
    >>> limits = GaitLimits.paper()  # x1_max = 0.05 m for the biped: sigma = 0.025 m
    >>> rows = pd.DataFrame({"X1": [0.01, 0.02], "X2": 0.0, "X3": 0.0, "X4": 0.0, "X5": 0.0, "X6": 0.0,
    ...                      "gait": "biped"})
    >>> most_probable_states(rows, limits)["X1"].tolist()
    [0, 1]
    """
    p = probability_true(checked_readings(rows, limits.nodes), limits.x_max_of(rows["gait"]) / 2)
    return rows.assign(**{node: (p[:, i] > 0.5).astype(int) for i, node in enumerate(limits.nodes)})


def typical_readings(rows: pd.DataFrame, gaits, measured) -> dict[str, list[float]] | None:
    """Per gait, the median of each measured node's readings in its rows: what the gait usually reads.

    The locomotion layer forecasts a gait not in use on these
    (:attr:`falling_risk.FallingRiskModel.typical_readings`). The median, as a
    gait's readings are skewed: the last steps before a fall are a few rows
    of large errors.

    Parameters
    ----------
    rows : pandas.DataFrame
        The training table (the measured nodes' columns and ``gait``).
    gaits : sequence of str
    measured : sequence of str
        The measured nodes, in the model's order.

    Returns
    -------
    dict of str to list of float, or None
        None if a gait has no row, or no finite reading of a node.

    Examples
    --------
    >>> rows = pd.DataFrame({"X1": [0.01, 0.02, 0.30], "gait": ["biped"] * 3})
    >>> typical_readings(rows, ["biped"], ["X1"])
    {'biped': [0.02]}
    >>> typical_readings(rows, ["biped", "quadruped"], ["X1"]) is None
    True
    """
    medians = rows.groupby("gait")[list(measured)].median()
    if not set(gaits) <= set(medians.index) or medians.loc[list(gaits)].isna().any(axis=None):
        return None
    return {gait: medians.loc[gait].astype(float).tolist() for gait in gaits}


def falling_risk_of_rows(model: FallingRiskModel, rows: pd.DataFrame) -> np.ndarray:
    """S of each row's own gait under ``model``: its Falling Risk given the row's readings.

    Parameters
    ----------
    model : FallingRiskModel
        The model to evaluate.
    rows : pandas.DataFrame
        The measured nodes' raw readings (in each node's unit) and ``gait``; other columns are ignored.

    Returns
    -------
    numpy.ndarray
        S(a) of each row's gait, shape (n_rows,).

    Raises
    ------
    falling_risk.InvalidModelError
        A row's gait is not one of the model's (the message names it).
    """
    gait = model.limits.gait_index(rows["gait"])
    return model.risk_batch(rows[list(model.structure.measured)].to_numpy(dtype=float))[np.arange(len(rows)), gait]


def as_proba(risk: np.ndarray) -> np.ndarray:
    """``predict_proba``'s two columns from Falling Risk: [1 - S, S] per row.

    Parameters
    ----------
    risk : numpy.ndarray
        Falling Risk S of each row, shape (n_rows,).

    Returns
    -------
    numpy.ndarray
        Shape (n_rows, 2): Pr(no fall), Pr(fall).
    """
    return np.column_stack([1.0 - risk, risk])


class NetworkEstimator(BaseEstimator):
    """A learner whose fitted ``model_`` is a :class:`falling_risk.FallingRiskModel`.

    Subclasses set ``model_`` in ``fit``; ``predict_proba`` is then that
    model's Falling Risk, as the core computes it.
    """

    def predict_proba(self, rows: pd.DataFrame) -> np.ndarray:
        """[Pr(no fall), Pr(fall)] of every row: column 1 is ``model_``'s S of the row's own gait.

        Parameters
        ----------
        rows : pandas.DataFrame
            The measured nodes' raw readings and ``gait`` (other columns are
            ignored).

        Returns
        -------
        ndarray of shape (n_rows, 2)
        """
        check_is_fitted(self)
        return as_proba(falling_risk_of_rows(self.model_, rows))
