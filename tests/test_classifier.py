"""Falling Risk as a scikit-learn classifier: sklearn's conformance checks, and the fit on fall data."""

import pickle

import numpy as np
import pytest
from learning_data import MEASURED, MODEL, sampled_rows
from sklearn.metrics import roc_auc_score
from sklearn.model_selection import cross_val_score
from sklearn.utils.estimator_checks import parametrize_with_checks

from learning.classifier import FallingRiskClassifier

SYMMETRIC = ("eq. 2 reads each feature as |x_i|: the check's blobs, centred on 0, lie on either side of it and "
             "are the same evidence")


@parametrize_with_checks([FallingRiskClassifier(max_iterations=5)],
                         expected_failed_checks=lambda estimator: {"check_classifiers_train": SYMMETRIC})
def test_scikit_learn_conformance(estimator, check):
    check(estimator)


@pytest.fixture(scope="module")
def falls():
    rows = sampled_rows(6000, seed=7)
    X = np.column_stack([rows[MEASURED].to_numpy(), [MODEL.gaits.index(g) for g in rows["gait"]]])
    return X, rows["Z"].to_numpy()


def test_it_predicts_the_fitted_models_falling_risk_for_each_rows_gait(falls):
    X, y = falls
    clf = FallingRiskClassifier(start=MODEL, gait_column=6, max_iterations=10).fit(X, y)
    gait = X[:, 6].astype(int)
    assert np.allclose(clf.predict_proba(X)[:, 1], clf.model_.risk_batch(X[:, :6])[np.arange(len(X)), gait])
    assert np.allclose(pickle.loads(pickle.dumps(clf)).predict_proba(X[:50]), clf.predict_proba(X[:50]))


def test_on_falls_drawn_from_a_model_it_ranks_them_as_well_as_that_model(falls):
    X, y = falls
    truth = MODEL.risk_batch(X[:, :6])[np.arange(len(X)), X[:, 6].astype(int)]
    scores = cross_val_score(FallingRiskClassifier(start=MODEL, gait_column=6, max_iterations=10), X, y,
                             scoring="roc_auc", cv=3)
    assert scores.mean() > roc_auc_score(y, truth) - 0.02


@pytest.mark.parametrize("column, match", [(9, "gait_column"), (None, "gait_column")])
def test_a_two_gait_model_needs_its_gait_column(falls, column, match):
    X, y = falls
    with pytest.raises(ValueError, match=match):
        FallingRiskClassifier(start=MODEL, gait_column=column, max_iterations=1).fit(X[:, :7 if column else 6], y)


def test_a_gait_index_that_is_not_a_gait_is_refused(falls):
    X, y = falls
    X = X.copy()
    X[0, 6] = 2.0
    with pytest.raises(ValueError, match="not the index of a gait"):
        FallingRiskClassifier(start=MODEL, gait_column=6, max_iterations=1).fit(X, y)
