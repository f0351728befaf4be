"""The public API of FallingRiskModel, and the sensor-dropout behaviour."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from falling_risk import InvalidMeasurementError, paper_model
from falling_risk.handset import noisy_or

from random_models import random_measurements, random_model

NOMINAL = [0.01, 0.005, 0.02, 0.05, 0.0, 0.0]


def test_risk_returns_one_value_per_gait(model):
    s = model.risk(NOMINAL)
    assert list(s) == ["biped", "quadruped"]
    assert all(0.0 < v < 1.0 for v in s.values())
    assert model.risk(NOMINAL, gait="quadruped") == s["quadruped"]


def test_unknown_gait_is_named(model):
    with pytest.raises(InvalidMeasurementError, match="unknown gait 'brachiation'"):
        model.risk(NOMINAL, gait="brachiation")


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


def test_on_missing_must_be_a_known_policy(model):
    with pytest.raises(ValueError, match="on_missing"):
        model.risk_batch(NOMINAL, on_missing="ignore")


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
