"""The public API of FallingRiskModel, and the sensor-dropout behaviour."""

from itertools import product

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from falling_risk import FallingRiskModel, InvalidMeasurementError, paper_model
from falling_risk.handset import noisy_or

from random_models import random_measurements, random_model

NOMINAL = [0.01, 0.005, 0.02, 0.05, 0.0, 0.0]


def test_risk_returns_one_float_per_gait(model):
    s = model.risk(NOMINAL)
    assert list(s) == ["biped", "quadruped"]
    assert all(type(v) is float and 0.0 < v < 1.0 for v in s.values())
    assert list(s.values()) == model.risk_batch(NOMINAL).tolist()


def test_risk_takes_one_vector_only(model):
    with pytest.raises(InvalidMeasurementError, match="expected one vector.*use risk_batch"):
        model.risk([NOMINAL, NOMINAL])


def test_save_and_load_are_functions_not_methods():
    assert not hasattr(FallingRiskModel, "save") and not hasattr(FallingRiskModel, "load")


def test_a_step_ahead_raises_the_biped_risk_far_more_than_the_quadruped_risk(model):
    before = model.risk(NOMINAL)
    step = model.risk([*NOMINAL[:5], 0.05])  # the paper's 50 mm steps
    assert step["biped"] > 0.5 > before["biped"]
    assert step["biped"] - before["biped"] > 5 * (step["quadruped"] - before["quadruped"])


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_handset_risk_is_monotone_and_quadruped_is_safer(seed):
    model = paper_model()
    rng = np.random.default_rng(seed)
    x = rng.uniform(-0.2, 0.2, 6)
    bigger = x * rng.uniform(1.0, 3.0, 6)
    s, s_bigger = model.risk_batch(x), model.risk_batch(bigger)
    assert (s_bigger >= s - 1e-15).all()
    assert s[1] <= s[0]


def test_noisy_or_has_the_documented_form():
    table = noisy_or((0.5, 0.8), leak=0.1)
    assert table[0, 0] == pytest.approx(0.1)
    assert table[1, 1] == pytest.approx(1 - 0.9 * 0.5 * 0.2)


def test_network_is_a_pgmpy_model_with_the_fig4_edges(model):
    from pgmpy.models import DiscreteBayesianNetwork

    assert isinstance(model.network, DiscreteBayesianNetwork)
    assert set(model.network.get_parents("Y1")) == {"X1", "X2"}
    assert set(model.network.get_parents("Y2")) == {"X3", "X4"}
    assert set(model.network.get_parents("Y3")) == {"X5", "X6"}
    assert set(model.network.get_parents("Z")) == {"Y1", "Y2", "Y3", "gait"}
    assert model.network.get_cpds("gait").state_names["gait"] == ["biped", "quadruped"]
    assert model.cpt_source == "hand-set"


READING_METHODS = ["risk", "risk_batch", "evidence", "factor_probabilities"]


@pytest.mark.parametrize("method", READING_METHODS)
@pytest.mark.parametrize("bad", ["ignore", "Worst_case", None, 1])
def test_on_missing_must_be_a_known_policy_wherever_readings_are_taken(model, method, bad):
    with pytest.raises(ValueError, match=rf"on_missing: expected one of \('raise', 'worst_case'\), got {bad!r}"):
        getattr(model, method)(NOMINAL, on_missing=bad)


@pytest.mark.parametrize("method", READING_METHODS)
def test_a_missing_reading_raises_by_default_and_never_gives_nan_as_worst_case(model, method):
    dropped = [*NOMINAL[:2], np.nan, *NOMINAL[3:]]
    with pytest.raises(InvalidMeasurementError, match="measurement X3 of row 0 is nan"):
        getattr(model, method)(dropped)
    worst = getattr(model, method)(dropped, on_missing="worst_case")
    values = np.array(list(worst.values()) if isinstance(worst, dict) else worst)
    assert np.isfinite(values).all()


def test_worst_case_evidence_reports_the_top_of_the_interval(model):
    x = np.tile(NOMINAL, (3, 1))
    x[1, [0, 4]] = np.nan, np.inf
    p = model.evidence(x, on_missing="worst_case")
    assert (p[1][:, [0, 4]] == 1.0).all()
    np.testing.assert_array_equal(np.delete(p[1], [0, 4], axis=-1), np.delete(p[0], [0, 4], axis=-1))
    np.testing.assert_array_equal(p[[0, 2]], model.evidence(x[[0, 2]]))


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), data=st.data())
def test_worst_case_factor_probabilities_are_each_factors_exact_maximum(seed, data):
    model = random_model(seed)
    x = random_measurements(seed + 1, model, n_rows=1)[0]
    missing = data.draw(st.lists(st.integers(0, len(x) - 1), min_size=1, max_size=len(x), unique=True))
    dropped = x.copy()
    dropped[missing] = np.nan
    worst = model.factor_probabilities(dropped, on_missing="worst_case")
    # Brute force over a grid of every missing node's Pr(X = 1), vertices included.
    grid = np.array(list(product(np.linspace(0.0, 1.0, 5), repeat=len(missing))))
    p = np.repeat(model.evidence(np.where(np.isnan(dropped), 0.0, dropped))[None], len(grid), axis=0)
    p[:, :, missing] = grid[:, None, :]
    brute_force = model.evaluator.factor_probabilities_from_probabilities(p).max(axis=0)
    np.testing.assert_allclose(worst, brute_force, rtol=0, atol=1e-12)
    assert (worst >= model.factor_probabilities(x) - 1e-12).all()


def test_worst_case_risk_of_one_vector_is_the_batch_worst_case(model):
    dropped = [*NOMINAL[:5], np.nan]
    s = model.risk(dropped, on_missing="worst_case")
    assert list(s.values()) == model.risk_batch(dropped, on_missing="worst_case").tolist()


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), data=st.data())
def test_dropout_is_never_less_cautious_and_never_nan(seed, data):
    model = random_model(seed)
    x = random_measurements(seed + 1, model, n_rows=1)[0]
    n = len(x)
    missing = data.draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=n, unique=True))
    dropped = x.copy()
    dropped[missing] = data.draw(st.sampled_from([np.nan, np.inf, -np.inf]))
    worst = model.risk_batch(dropped, on_missing="worst_case")
    assert np.isfinite(worst).all()
    # Whatever the sensor would have read, the dropout risk is at least as high.
    lost = np.isin(np.arange(n), missing)
    for reading in (x, np.where(lost, 0.0, x), np.where(lost, 1e3, x)):
        assert (worst >= model.risk_batch(reading) - 1e-12).all()


def test_dropout_in_the_handset_model_reads_as_beyond_the_limit(model):
    x = np.array([NOMINAL, NOMINAL])
    x[1, 5] = np.nan  # the laser lost the step-height estimate
    s = model.risk_batch(x, on_missing="worst_case")
    np.testing.assert_allclose(s[0], model.risk_batch(NOMINAL), rtol=0, atol=1e-15)
    beyond = model.risk_batch([*NOMINAL[:5], 1e3])  # Pr(X6 = 1) = 1
    np.testing.assert_allclose(s[1], beyond, rtol=0, atol=1e-12)
    assert (s[1] > s[0]).all()


def test_factor_probabilities_have_one_value_per_gait_and_factor(model):
    q = model.factor_probabilities(np.tile(NOMINAL, (17, 1)))
    assert q.shape == (17, 2, 3)
    # Fig. 4 has no gait -> Y edge: Pr(Y) differs between gaits only through x_max.
    assert (q[:, 1, :2] < q[:, 0, :2]).all()
    np.testing.assert_allclose(q[:, :, 2], 0.005, rtol=1e-12)  # nothing ahead: Y3 is its leak
