"""The compiled evaluator agrees with pgmpy's VariableElimination to 1e-12."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from falling_risk.reference import ReferenceInference

from random_models import random_measurements, random_model

TOLERANCE = 1e-12
seeds = st.integers(min_value=0, max_value=2**32 - 1)


@settings(max_examples=40, deadline=None)
@given(seed=seeds, paper_structure=st.booleans())
def test_risk_matches_pgmpy_for_random_structures_and_cpts(seed, paper_structure):
    model = random_model(seed, paper_structure)
    x = random_measurements(seed + 1, model, n_rows=3)
    expected = ReferenceInference(model).risk(x)
    assert np.abs(model.risk_batch(x) - expected).max() <= TOLERANCE


@settings(max_examples=15, deadline=None)
@given(seed=seeds)
def test_factor_probabilities_match_pgmpy_marginals(seed):
    model = random_model(seed)
    x = random_measurements(seed + 1, model, n_rows=2)
    reference = ReferenceInference(model)
    q = model.factor_probabilities(x)  # (rows, gaits, factors)
    for i, node in enumerate(model.structure.factors):
        assert np.abs(q[..., i] - reference.probability_true(node, x)).max() <= TOLERANCE


def test_overlapping_parents_make_factors_dependent_and_still_agree():
    # Y1 and Y2 share X2, so eq. 4's product of marginals would be wrong here;
    # the evaluator must treat {Y1, Y2} as one block.
    from falling_risk import FallingRiskModel, GaitLimits, Measurement, NetworkStructure

    structure = NetworkStructure(
        measured=("X1", "X2", "X3"),
        factors=("Y1", "Y2", "Y3"),
        parents={"Y1": ("X1", "X2"), "Y2": ("X2", "gait"), "Y3": ("X3",), "Z": ("Y1", "Y2", "Y3", "gait")},
    )
    limits = GaitLimits(
        tuple(Measurement(x, x, "m") for x in structure.measured),
        {"walk": (0.1, 0.2, 0.3), "crawl": (0.2, 0.3, 0.4), "roll": (0.3, 0.1, 0.5)},
    )
    rng = np.random.default_rng(7)
    p_true = {
        "Y1": rng.random((2, 2)),
        "Y2": rng.random((2, 3)),
        "Y3": rng.random(2),
        "Z": rng.random((2, 2, 2, 3)),
    }
    model = FallingRiskModel.from_tables(structure, limits, p_true, cpt_source="test")
    x = rng.normal(0, 0.2, (5, 3))
    reference = ReferenceInference(model).risk(x)
    assert np.abs(model.risk_batch(x) - reference).max() <= TOLERANCE
    # The naive product of marginals differs, so the test above is not vacuous.
    q = model.factor_probabilities(x)
    z = p_true["Z"]
    naive = np.einsum("rgi,rgj,rgk,ijkg->rg", np.stack([1 - q[..., 0], q[..., 0]], -1),
                      np.stack([1 - q[..., 1], q[..., 1]], -1), np.stack([1 - q[..., 2], q[..., 2]], -1), z)
    assert np.abs(naive - reference).max() > 1e-6


def test_batch_of_any_shape_matches_row_by_row(model):
    x = random_measurements(3, model, n_rows=3 * 17).reshape(3, 17, 6)
    batch = model.risk_batch(x)
    assert batch.shape == (3, 17, 2)
    rows = np.array([[list(model.risk(step).values()) for step in horizon] for horizon in x])
    np.testing.assert_allclose(batch, rows, rtol=0, atol=1e-15)


def test_large_batch_is_chunked_and_threaded_without_changing_results(model):
    from falling_risk.compiled import CHUNK_ROWS

    x = random_measurements(4, model, n_rows=2 * CHUNK_ROWS + 5)
    evaluator = model.evaluator
    one_thread = evaluator.risk(x, threads=1)
    np.testing.assert_array_equal(evaluator.risk(x, threads=2), one_thread)
    np.testing.assert_allclose(one_thread[-5:], model.risk_batch(x[-5:]), rtol=0, atol=1e-15)


def test_fall_node_with_only_the_gait_as_parent_has_a_constant_risk():
    from falling_risk import FallingRiskModel, GaitLimits, Measurement, NetworkStructure

    structure = NetworkStructure(measured=("X1",), factors=("Y1",), parents={"Y1": ("X1",), "Z": ("gait",)})
    limits = GaitLimits((Measurement("X1", "q", "m"),), {"a": (0.1,), "b": (0.2,)})
    model = FallingRiskModel.from_tables(
        structure, limits, {"Y1": np.array([0.1, 0.9]), "Z": np.array([0.3, 0.6])}, cpt_source="test"
    )
    x = np.array([[0.0], [0.05], [3.0]])
    np.testing.assert_allclose(model.risk_batch(x), [[0.3, 0.6]] * 3, rtol=0, atol=1e-15)
    np.testing.assert_allclose(ReferenceInference(model).risk(x), model.risk_batch(x), rtol=0, atol=TOLERANCE)


def test_empty_batch_gives_an_empty_result(model):
    assert model.risk_batch(np.zeros((0, 6))).shape == (0, 2)
    assert model.risk_batch(np.zeros((0, 17, 6)), on_missing="worst_case").shape == (0, 17, 2)
