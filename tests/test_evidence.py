"""Eq. 1-3: evidence from measurements, checked against the Gaussian integral."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from falling_risk import (FallingRiskModel, GaitLimits, InvalidMeasurementError, InvalidModelError, Measurement,
                          NetworkStructure)
from falling_risk.evidence import probability_true
from falling_risk.limits import X_MAX_MIN


@settings(max_examples=50, deadline=None)
@given(ratio=st.floats(-8, 8), sigma=st.floats(0.01, 2))
def test_eq2_is_the_gaussian_mass_inside_plus_minus_x(ratio, sigma):
    def density(t):  # eq. 1
        return math.exp(-t * t / (2 * sigma**2)) / (math.sqrt(2 * math.pi) * sigma)

    x = ratio * sigma
    mass, _ = quad(density, -abs(x), abs(x))
    assert probability_true(x, sigma) == pytest.approx(mass, abs=1e-9)


def test_a_reading_at_x_max_has_probability_0_9545(model):
    x_max = np.array(model.limits.x_max["biped"])
    p = model.evidence(x_max)  # eq. 3: x_max = 2 sigma
    np.testing.assert_allclose(p[model.gaits.index("biped")], math.erf(math.sqrt(2)), rtol=1e-12)


def test_evidence_depends_on_the_gait_through_x_max(model):
    p = model.evidence([0.02, 0.01, 0.05, 0.2, 0.05, 0.02])
    biped, quadruped = p[model.gaits.index("biped")], p[model.gaits.index("quadruped")]
    # Every quadruped limit is wider, so the same reading is less alarming.
    assert (quadruped < biped).all()


def test_sign_of_a_reading_does_not_matter(model):
    x = np.array([0.02, -0.01, 0.05, -0.2, 0.05, 0.02])
    np.testing.assert_array_equal(model.evidence(x), model.evidence(-x))


def _limits_with_x3(bad):
    x_max = dict(GaitLimits.paper().x_max)
    x_max["quadruped"] = (*x_max["quadruped"][:2], bad, *x_max["quadruped"][3:])
    return GaitLimits(GaitLimits.paper().measurements, x_max)


@pytest.mark.parametrize("bad", [0.0, -0.05, float("nan"), float("inf"), 1e-310, 10**400])
def test_x_max_must_be_positive_finite_and_normal(bad):
    with pytest.raises(InvalidModelError, match=r"x_max\['quadruped'\]\[X3\] must be positive and finite"):
        _limits_with_x3(bad)


@pytest.mark.parametrize("bad", [True, np.True_, "0.05", None])
def test_x_max_must_be_a_number_not_a_bool_or_a_string(bad):
    with pytest.raises(InvalidModelError, match=rf"x_max\['quadruped'\]\[X3\] must be a number, got {bad!r}"):
        _limits_with_x3(bad)


@pytest.mark.parametrize("x_max", [X_MAX_MIN, 1e308])
def test_extreme_x_max_still_gives_finite_evidence_and_risk(x_max):
    structure = NetworkStructure(measured=("X1",), factors=("Y1",), parents={"Y1": ("X1",), "Z": ("Y1",)})
    limits = GaitLimits((Measurement("X1", "q", "m"),), {"only": (x_max,)})
    model = FallingRiskModel.from_tables(
        structure, limits, {"Y1": np.array([0.1, 0.9]), "Z": np.array([0.2, 0.7])}, cpt_source="test"
    )
    x = np.array([[0.0], [1e-300], [1.0], [1e300], [np.nan]])
    with np.errstate(over="ignore"):  # |x| / sigma may overflow to inf, where erf is 1
        p = model.evidence(x, on_missing="worst_case")[:, 0, 0]
        s = model.risk_batch(x, on_missing="worst_case")[:, 0]
    assert np.isfinite(p).all() and np.isfinite(s).all()
    assert p[0] == 0.0 and p[-1] == 1.0


def test_x_max_needs_one_value_per_measured_node():
    with pytest.raises(InvalidModelError, match=r"x_max\['biped'\]: expected 6 values"):
        GaitLimits(GaitLimits.paper().measurements, {"biped": (0.1, 0.2)})


def test_unknown_gait_is_named():
    with pytest.raises(InvalidModelError, match=r"unknown gait\(s\) \['crawl'\]; known gaits are \['biped', 'quadruped'\]"):
        GaitLimits.paper().sigma("crawl")


def test_measurement_vector_of_wrong_length_is_rejected(model):
    with pytest.raises(InvalidMeasurementError, match=r"expected 6 values per row .*got shape \(5,\)"):
        model.risk([0.0] * 5)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_non_finite_reading_is_an_error_naming_node_and_row(model, bad):
    x = np.zeros((4, 6))
    x[2, 3] = bad
    with pytest.raises(InvalidMeasurementError, match=f"measurement X4 of row 2 is {bad}"):
        model.risk_batch(x)
    with pytest.raises(InvalidMeasurementError, match="measurement X4"):
        model.evidence(x)


def test_non_numeric_measurements_are_rejected(model):
    with pytest.raises(InvalidMeasurementError, match="not numeric"):
        model.risk(["a"] * 6)  # more in test_hostile_model_files.py


def test_integer_readings_are_numbers(model):
    assert model.risk([0] * 6) == model.risk([0.0] * 6)


def test_a_single_measured_node_works():
    limits = GaitLimits((Measurement("X1", "q", "m"),), {"only": (0.1,)})
    assert limits.gaits == ("only",)
