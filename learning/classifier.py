"""Falling Risk as a scikit-learn classifier, so that sklearn's metrics, cross-validation and calibration apply.

:class:`FallingRiskClassifier` is the array-in adapter of the network: it
takes ``(X, y)`` as scikit-learn's model selection passes them (numbers:
the raw measurements and, optionally, a column of gait indices; y the
falls) where the other learners of :mod:`learning` take the training table.
It fits the network's CPTs by :class:`learning.em.SoftEvidenceEM` with the
factors latent (scikit-learn passes no labels but y), and predicts Pr(fall)
as the core computes Falling Risk. Started from a model (the hand-set one,
or one fitted on labelled factors), it keeps that model's structure and
x_max table; without one it builds a network of the paper's shape for any
number of features: one factor per pair of features, the fall node over all
factors, and an x_max per feature from the training rows.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data

from falling_risk.limits import GaitLimits, Measurement
from falling_risk.model import FallingRiskModel
from falling_risk.structure import NetworkStructure
from learning.base import as_proba
from learning.em import SoftEvidenceEM

#: The gait of a model built without a start model and without a gait column.
ANY_GAIT = "any"


class FallingRiskClassifier(ClassifierMixin, BaseEstimator):
    """A binary classifier whose probability of the second class is Falling Risk.

    Parameters
    ----------
    start : FallingRiskModel, optional
        The model EM starts from, and whose structure and x_max table it
        keeps. Its measured nodes are the feature columns, in order (with the
        gait column left out).
    gait_column : int, optional
        Index of the column that holds each row's gait, as its index in the
        gaits (``start.gaits``, or 0..k-1 without a start model). Without it
        every row is of the start model's only gait.
    prior, equivalent_sample_size, max_iterations, tolerance
        Of the EM fit (:class:`learning.em.SoftEvidenceEM`).

    Attributes
    ----------
    model_ : FallingRiskModel
        The fitted model.
    classes_ : ndarray of shape (2,)
        The labels; the second is the fall.

    Examples
    --------
    >>> import numpy as np
    >>> from falling_risk import paper_model
    >>> rng = np.random.default_rng(0)
    >>> x = np.abs(rng.normal(0.0, 0.03, (300, 6)))
    >>> X = np.column_stack([x, rng.integers(0, 2, 300)])  # x1..x6, then the gait's index
    >>> y = (x[:, 0] + x[:, 2] > 0.06).astype(int)
    >>> clf = FallingRiskClassifier(start=paper_model(), gait_column=6, max_iterations=10).fit(X, y)
    >>> clf.predict_proba(X[:2]).shape
    (2, 2)
    """

    def __init__(self, start: FallingRiskModel | None = None, gait_column: int | None = None, prior: str = "bdeu",
                 equivalent_sample_size: float = 5.0, max_iterations: int = 20, tolerance: float = 1e-6):
        self.start = start
        self.gait_column = gait_column
        self.prior = prior
        self.equivalent_sample_size = equivalent_sample_size
        self.max_iterations = max_iterations
        self.tolerance = tolerance

    def fit(self, X, y):
        """Fit the CPTs to the rows of ``X`` and their labels ``y`` (two classes).

        Parameters
        ----------
        X : array-like of shape (n_rows, n_features)
            Raw measurements, in the order of the start model's measured
            nodes, and the gait column if ``gait_column`` names one.
        y : array-like of shape (n_rows,)
            Two classes; the second (in sorted order) is the fall.

        Returns
        -------
        FallingRiskClassifier
            The classifier itself.
        """
        X, y = validate_data(self, X, y, dtype=float)
        check_classification_targets(y)
        self.classes_, z = np.unique(y, return_inverse=True)
        if len(self.classes_) != 2:
            raise ValueError(f"Only binary classification is supported (falls or not): y has "
                             f"{len(self.classes_)} class(es) {self.classes_.tolist()}")
        x, gait_codes = self._split(X)
        start = self.start if self.start is not None else _neutral_model(x, gait_codes)
        if x.shape[1] != len(start.structure.measured):
            raise ValueError(f"X: {x.shape[1]} measurement columns, but the start model measures "
                             f"{list(start.structure.measured)}")
        em = SoftEvidenceEM(start, prior=self.prior, equivalent_sample_size=self.equivalent_sample_size,
                            max_iterations=self.max_iterations, tolerance=self.tolerance)
        self.model_ = em.fit(_rows(start, x, gait_codes, z)).model_
        return self

    def predict_proba(self, X) -> np.ndarray:
        """[Pr(no fall), Pr(fall)] per row: the fitted model's Falling Risk for the row's gait.

        Parameters
        ----------
        X : array-like of shape (n_rows, n_features)
            As for :meth:`fit`.

        Returns
        -------
        ndarray of shape (n_rows, 2)
        """
        check_is_fitted(self)
        X = validate_data(self, X, dtype=float, reset=False)
        x, gait_codes = self._split(X)
        return as_proba(self.model_.risk_batch(x)[np.arange(len(x)), _checked_gaits(gait_codes, self.model_.gaits)])

    def predict(self, X) -> np.ndarray:
        """The fall class where Falling Risk is over one half, the other class elsewhere.

        Parameters
        ----------
        X : array-like of shape (n_rows, n_features)
            As for :meth:`fit`.

        Returns
        -------
        numpy.ndarray of shape (n_rows,)
            One of :attr:`classes_` per row.
        """
        check_is_fitted(self)
        return self.classes_[(self.predict_proba(X)[:, 1] > 0.5).astype(int)]

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.classifier_tags.multi_class = False
        return tags

    def _split(self, X: np.ndarray):
        """(measurements, gait codes or None) from the columns of ``X``."""
        if self.gait_column is None:
            return X, None
        if not (isinstance(self.gait_column, (int, np.integer)) and 0 <= self.gait_column < X.shape[1]):
            raise ValueError(f"gait_column: {self.gait_column!r} is not a column of X (it has {X.shape[1]})")
        return np.delete(X, self.gait_column, axis=1), X[:, self.gait_column]


def _checked_gaits(codes, gaits: tuple[str, ...]) -> np.ndarray:
    """Gait indices from a gait column (or all 0 without one), checked against ``gaits``."""
    if codes is None:
        if len(gaits) != 1:
            raise ValueError(f"gait_column: the model has gaits {list(gaits)}; say which column holds them")
        return 0
    bad = (codes != np.round(codes)) | (codes < 0) | (codes >= len(gaits))
    if bad.any():
        raise ValueError(f"gait column: {codes[bad][0]!r} is not the index of a gait in {list(gaits)}")
    return codes.astype(np.intp)


def _rows(model: FallingRiskModel, x: np.ndarray, gait_codes, z: np.ndarray) -> pd.DataFrame:
    gait = np.array(model.gaits)[_checked_gaits(gait_codes, model.gaits)]
    return pd.DataFrame(x, columns=list(model.structure.measured)).assign(gait=gait, Z=z)


def _neutral_model(x: np.ndarray, gait_codes) -> FallingRiskModel:
    """A start for data without one: one factor per pair of features, the fall node over all of them.

    x_max per feature is twice the 90 % quantile of |x| in the training rows
    (1 where that is 0), so a typical reading is evidence of neither state;
    each CPT starts as a leaky mean of its parents (more trouble, more risk).
    """
    n_features = x.shape[1]
    measured = tuple(f"X{i + 1}" for i in range(n_features))
    factors = tuple(f"Y{j + 1}" for j in range((n_features + 1) // 2))
    n_gaits = 1 if gait_codes is None else int(max(np.max(gait_codes), 0)) + 1
    gaits = (ANY_GAIT,) if gait_codes is None else tuple(f"gait{k}" for k in range(n_gaits))
    parents = {y: measured[2 * j:2 * j + 2] for j, y in enumerate(factors)}
    parents["Z"] = (*factors, "gait")
    structure = NetworkStructure(measured=measured, factors=factors, parents=parents)
    scale = 2.0 * np.quantile(np.abs(x), 0.9, axis=0)
    scale = np.where(np.isfinite(scale) & (scale > 0), scale, 1.0)
    limits = GaitLimits(tuple(Measurement(m, f"feature {m}", "1") for m in measured),
                        {g: tuple(scale) for g in gaits})
    p_true = {}
    for node in (*factors, "Z"):
        states = [np.arange(2)] * sum(p != "gait" for p in parents[node])
        mean = np.mean(np.meshgrid(*states, indexing="ij"), axis=0) if states else np.zeros(())
        table = 0.05 + 0.9 * mean
        p_true[node] = np.repeat(table[..., None], n_gaits, axis=-1) if "gait" in parents[node] else table
    return FallingRiskModel.from_tables(structure, limits, p_true, cpt_source="neutral start")
