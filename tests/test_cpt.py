"""CPTs from counts: agreement with pgmpy's estimators, exact batching, input checks."""

import numpy as np
import pandas as pd
import pytest
from learning_data import sampled_rows
from pgmpy.models import DiscreteBayesianNetwork
from pgmpy.parameter_estimator import DiscreteBayesianEstimator, DiscreteMLE

from falling_risk import FallingRiskModel, GaitLimits, NetworkStructure, paper_model
from falling_risk.network import conditional_true, node_states
from learning import cpt
from learning.base import InvalidTrainingDataError, most_probable_states
from learning.cpt import CPTEstimator

LIMITS = GaitLimits.paper()
GAITS = LIMITS.gaits  # ("biped", "quadruped")
#: Fig. 4 again, every parent list in another order than pgmpy's (sorted).
PERMUTED = NetworkStructure(
    measured=("X1", "X2", "X3", "X4", "X5", "X6"),
    factors=("Y1", "Y2", "Y3"),
    parents={"Y1": ("X2", "X1"), "Y2": ("X4", "X3"), "Y3": ("X6", "X5"), "Z": ("gait", "Y3", "Y1", "Y2")},
)
STRUCTURES = pytest.mark.parametrize("structure", [NetworkStructure.paper(), PERMUTED], ids=["paper", "permuted"])
#: A parent configuration of Z (Y1, Y2, Y3, gait) and one of Y1 (X1, X2) removed from the data.
UNSEEN_Z = (1, 1, 0, "quadruped")
UNSEEN_Y1 = (1, 1)


@pytest.fixture(scope="module")
def rows():
    """4,000-odd complete rows from the hand-set paper model, two parent configurations never seen."""
    sample = paper_model().network.simulate(5000, seed=3, show_progress=False)
    sample = sample.astype({n: int for n in sample.columns if n != "gait"})
    unseen = np.logical_and.reduce([sample[n] == v for n, v in zip(("Y1", "Y2", "Y3", "gait"), UNSEEN_Z)])
    unseen |= np.logical_and.reduce([sample[n] == v for n, v in zip(("X1", "X2"), UNSEEN_Y1)])
    sample = sample[~unseen].reset_index(drop=True)
    sample["gait"] = sample["gait"].astype(str)
    assert 3000 < len(sample) < 5000
    return sample


def pgmpy_p_true(estimator, rows, structure, sample_weight=None):
    """Pr(node = states[1] | parents) of every node, from a pgmpy estimator fitted on ``rows``."""
    dag = DiscreteBayesianNetwork(structure.edges())
    network = DiscreteBayesianNetwork(structure.edges())
    network.add_cpds(*estimator.fit(dag, rows, sample_weight=sample_weight).parameters_)
    states = {n: ("0", "1") for n in structure.nodes} | {structure.gait: GAITS}
    return {n: conditional_true(network, n, structure.parents_of(n), states) for n in structure.nodes}


def pgmpy_layout(table, parents):
    """One of our tables (*parents, states) as pgmpy's 2-D pseudo-counts (states, sorted parents)."""
    table = np.moveaxis(table, -1, 0)
    return table.transpose([0, *(1 + parents.index(p) for p in sorted(parents))]).reshape(len(table), -1)


def state_names(structure):
    return {n: [0, 1] for n in structure.nodes} | {structure.gait: list(GAITS)}


def assert_agrees(ours, theirs, structure):
    for node in structure.nodes:
        np.testing.assert_allclose(ours.cpt(node)[..., 1], theirs[node], rtol=0, atol=1e-12, err_msg=node)
        np.testing.assert_allclose(ours.cpt(node).sum(axis=-1), 1.0, rtol=0, atol=1e-12)


@STRUCTURES
@pytest.mark.parametrize(
    "ours, theirs",
    [
        ({"prior": "ml"}, {}),
        ({"prior": "bdeu", "equivalent_sample_size": 7.5}, {"prior_type": "BDeu", "equivalent_sample_size": 7.5}),
        ({"prior": "k2"}, {"prior_type": "K2"}),
        ({"prior": "dirichlet", "pseudo_counts": 0.3}, {"prior_type": "dirichlet", "pseudo_counts": 0.3}),
    ],
    ids=["ml", "bdeu", "k2", "dirichlet-scalar"],
)
def test_cpts_agree_with_pgmpy(rows, structure, ours, theirs):
    estimator = DiscreteBayesianEstimator(state_names=state_names(structure), **theirs) if theirs else (
        DiscreteMLE(state_names=state_names(structure))
    )
    fitted = CPTEstimator(structure, LIMITS, **ours).fit(rows)
    assert fitted.n_rows_ == len(rows)
    assert_agrees(fitted, pgmpy_p_true(estimator, rows, structure), structure)


@STRUCTURES
def test_bdeu_per_node_and_explicit_pseudo_counts_agree_with_pgmpy(rows, structure):
    rng = np.random.default_rng(1)
    sizes = {n: rng.uniform(0.5, 20.0) for n in structure.nodes}
    fitted = CPTEstimator(structure, LIMITS, prior="bdeu", equivalent_sample_size=sizes).fit(rows)
    reference = DiscreteBayesianEstimator(
        state_names=state_names(structure), prior_type="BDeu", equivalent_sample_size=sizes
    )
    assert_agrees(fitted, pgmpy_p_true(reference, rows, structure), structure)

    shapes = {n: table.shape for n, table in CPTEstimator(structure, LIMITS).fit(rows).counts_.items()}
    pseudo = {n: rng.uniform(0.1, 5.0, shapes[n]) for n in structure.nodes}
    fitted = CPTEstimator(structure, LIMITS, prior="dirichlet", pseudo_counts=pseudo).fit(rows)
    reference = DiscreteBayesianEstimator(
        state_names=state_names(structure), prior_type="dirichlet",
        pseudo_counts={n: pgmpy_layout(pseudo[n], structure.parents_of(n)) for n in structure.nodes},
    )
    assert_agrees(fitted, pgmpy_p_true(reference, rows, structure), structure)
    # The Z column never seen is the pseudo-counts' own distribution.
    z_axes = dict(zip(("Y1", "Y2", "Y3", "gait"), (*UNSEEN_Z[:3], GAITS.index(UNSEEN_Z[3]))))
    unseen = tuple(z_axes[p] for p in structure.parents_of("Z"))
    np.testing.assert_allclose(fitted.cpt("Z")[unseen], pseudo["Z"][unseen] / pseudo["Z"][unseen].sum())


def test_weighted_rows_agree_with_pgmpy_and_with_repeated_rows(rows):
    structure = NetworkStructure.paper()
    weights = np.random.default_rng(2).integers(0, 4, len(rows)).astype(float)
    fitted = CPTEstimator(structure, LIMITS, prior="bdeu").fit(rows, sample_weight=weights)
    reference = DiscreteBayesianEstimator(state_names=state_names(structure), prior_type="BDeu")
    assert_agrees(fitted, pgmpy_p_true(reference, rows, structure, sample_weight=weights), structure)
    repeated = CPTEstimator(structure, LIMITS, prior="bdeu").fit(rows.loc[rows.index.repeat(weights.astype(int))])
    for node in structure.nodes:
        np.testing.assert_array_equal(fitted.counts_[node], repeated.counts_[node])


def test_a_parent_configuration_never_seen_gets_a_uniform_column(rows):
    structure = NetworkStructure.paper()
    unseen_z = (*UNSEEN_Z[:3], GAITS.index(UNSEEN_Z[3]))
    for prior in ("ml", "bdeu"):
        fitted = CPTEstimator(structure, LIMITS, prior=prior).fit(rows)
        assert fitted.counts_["Z"][unseen_z].sum() == 0 and fitted.counts_["Y1"][UNSEEN_Y1].sum() == 0
        np.testing.assert_array_equal(fitted.cpt("Z")[unseen_z], [0.5, 0.5])
        np.testing.assert_array_equal(fitted.cpt("Y1")[UNSEEN_Y1], [0.5, 0.5])
    # Where pgmpy divides 0 by 0 (no pseudo-counts, nothing seen) the column is uniform too.
    fitted = CPTEstimator(structure, LIMITS, prior="bdeu", equivalent_sample_size=0).fit(rows)
    np.testing.assert_array_equal(fitted.cpt("Z")[unseen_z], [0.5, 0.5])
    assert np.isfinite(fitted.cpt("Z")).all()


def test_a_marginal_prior_gives_a_configuration_never_seen_the_base_rate(rows):
    structure = NetworkStructure.paper()
    unseen_z = (*UNSEEN_Z[:3], GAITS.index(UNSEEN_Z[3]))
    states = node_states(structure, GAITS)
    prior = cpt.marginal_pseudo_counts(structure, states, rows, equivalent_sample_size=8.0)
    fitted = CPTEstimator(structure, LIMITS, prior="dirichlet", pseudo_counts=prior).fit(rows)
    for node in ("Z", "Y1"):
        assert prior[node].sum() == pytest.approx(8.0)  # the weight of the prior, per node
        column = fitted.cpt(node)[unseen_z if node == "Z" else UNSEEN_Y1]
        np.testing.assert_allclose(column[1], rows[node].mean(), rtol=1e-12)  # never seen: the base rate
    seen = fitted.counts_["Z"].sum(axis=-1) > 0
    expected = (fitted.counts_["Z"] + prior["Z"]) / (fitted.counts_["Z"] + prior["Z"]).sum(axis=-1, keepdims=True)
    np.testing.assert_allclose(fitted.cpt("Z")[seen], expected[seen], rtol=1e-12)
    np.testing.assert_array_equal(prior["X1"], cpt.prior_counts(structure, states, "bdeu", 8.0)["X1"])


def test_batches_add_up_to_one_fit_exactly(rows):
    structure = NetworkStructure.paper()
    whole = CPTEstimator(structure, LIMITS, prior="bdeu").fit(rows)
    batched = CPTEstimator(structure, LIMITS, prior="bdeu")
    by_gait = rows.sort_values("gait", kind="stable")  # the first batches hold no quadruped row
    for batch in [[], *np.array_split(np.arange(len(rows)), 7)]:  # the first call starts the counts
        batched.partial_fit(by_gait.iloc[batch])
        model = batched.model_  # built again after every batch
        assert model is batched.model_
    assert batched.n_rows_ == whole.n_rows_ == len(rows)
    for node in structure.nodes:
        np.testing.assert_array_equal(batched.counts_[node], whole.counts_[node])
        np.testing.assert_array_equal(batched.cpt(node), whole.cpt(node))
    x = np.abs(np.random.default_rng(0).normal(0.0, 0.05, (50, 6)))
    np.testing.assert_array_equal(batched.model_.risk_batch(x), whole.model_.risk_batch(x))
    batched.fit(rows)  # fit forgets what came before
    np.testing.assert_array_equal(batched.counts_["Z"], whole.counts_["Z"])


def test_one_count_per_family_equals_the_joint_count(rows, monkeypatch):
    joint = CPTEstimator(PERMUTED, LIMITS).fit(rows)
    monkeypatch.setattr(cpt, "JOINT_CELLS_MAX", 0)
    per_family = CPTEstimator(PERMUTED, LIMITS).fit(rows)
    for node in PERMUTED.nodes:
        np.testing.assert_array_equal(per_family.counts_[node], joint.counts_[node])
    assert joint.counts_["Z"].shape == (2, 2, 2, 2, 2)  # gait, Y3, Y1, Y2, then Z


def test_binary_columns_may_be_ints_bools_floats_strings_or_categoricals(rows):
    structure = NetworkStructure.paper()
    reference = CPTEstimator(structure, LIMITS).fit(rows)
    binary = [n for n in structure.nodes if n != "gait"]
    variants = [
        rows.astype({n: "int8" for n in binary}),
        rows.astype({n: bool for n in binary}),
        rows.astype({n: float for n in binary} | {"gait": "category"}),
        rows.astype({n: str for n in binary}),
        rows.astype({n: "category" for n in structure.nodes}),
        rows.astype({n: "Int64" for n in binary}),
        rows.assign(episode=1, time_s=0.5),  # columns that are not nodes are ignored
    ]
    for variant in variants:
        fitted = CPTEstimator(structure, LIMITS).fit(variant)
        for node in structure.nodes:
            np.testing.assert_array_equal(fitted.counts_[node], reference.counts_[node])


def replaced(column, row, value, dtype=None):
    """A change to the rows: ``column``'s value at ``row`` replaced (after a cast to ``dtype``)."""
    return lambda r: r.assign(**{column: r[column].astype(dtype or r[column].dtype).where(r.index != row, value)})


@pytest.mark.parametrize(
    "change, message",
    [
        (replaced("X3", 5, np.nan, float), r"column 'X3': 1 missing value\(s\), the first at row 5"),
        (replaced("gait", 7, None), r"column 'gait': 1 missing value\(s\), the first at row 7"),
        (replaced("Y1", 9, 2), r"column 'Y1': value 2 at row 9 is not a state of Y1"),
        (replaced("Z", 2, 0.5, float), r"column 'Z': value 0.5 at row 2"),
        (replaced("X1", 4, -1), r"column 'X1': value -1 at row 4"),
        (replaced("gait", 3, "hopping"), r"column 'gait': value 'hopping' at row 3"),
        (lambda r: replaced("gait", 3, "hopping")(r).astype({"gait": "category"}), r"column 'gait': value 'hopping'"),
        (lambda r: r.assign(gait=(r["gait"] == "quadruped").astype(int)), r"column 'gait': holds numbers"),
        (lambda r: r.drop(columns=["Y2", "Z"]), r"missing column\(s\) \['Y2', 'Z'\]"),
    ],
    ids=["nan", "none", "out-of-range", "fraction", "negative", "unknown-gait", "unknown-category",
         "numeric-gait", "missing-column"],
)
def test_bad_rows_raise_an_error_naming_the_column(rows, change, message):
    estimator = CPTEstimator(NetworkStructure.paper(), LIMITS).fit(rows)
    before = {node: table.copy() for node, table in estimator.counts_.items()}
    for method in (estimator.partial_fit, estimator.fit):
        with pytest.raises(InvalidTrainingDataError, match=message):
            method(change(rows))
    for node, table in before.items():  # a rejected batch counts for nothing and erases nothing
        np.testing.assert_array_equal(estimator.counts_[node], table)
    assert estimator.n_rows_ == len(rows)


@pytest.mark.parametrize("parameters, message", [
    ({"prior": "BDeu"}, "prior: expected one of"),
    ({"prior": "bdeu", "pseudo_counts": 1.0}, "pseudo_counts: only used with prior='dirichlet'"),
    ({"equivalent_sample_size": {"Z": 5.0}}, "equivalent_sample_size: no value for node 'X1'"),
    ({"prior": "dirichlet", "pseudo_counts": {"Z": np.ones((2, 16))}}, r"pseudo_counts of 'Z': expected shape \(2, 2, 2, 2, 2\)"),
    ({"prior": "dirichlet", "pseudo_counts": {"Y1": -np.ones((2, 2, 2))}}, "pseudo_counts of 'Y1': must be finite and non-negative"),
    ({"measured": "probabilities"}, "measured: expected one of"),
], ids=["prior", "pseudo-counts-not-dirichlet", "ess-mapping", "pseudo-counts-shape", "negative", "measured"])
def test_bad_parameters_are_kept_and_named_by_fit(rows, parameters, message):
    estimator = CPTEstimator(NetworkStructure.paper(), LIMITS, **parameters)
    assert {k: estimator.get_params()[k] for k in parameters} == parameters  # stored unchanged
    with pytest.raises(ValueError, match=message):
        estimator.fit(rows)


def test_bad_weights_are_named(rows):
    structure = NetworkStructure.paper()
    with pytest.raises(InvalidTrainingDataError, match="sample_weight: weights must be finite and non-negative"):
        CPTEstimator(structure, LIMITS).fit(rows, sample_weight=-np.ones(len(rows)))
    with pytest.raises(InvalidTrainingDataError, match="sample_weight: expected"):
        CPTEstimator(structure, LIMITS).fit(rows, sample_weight=np.ones(3))


def test_fitted_cpts_make_a_working_model_close_to_the_one_that_made_the_data(rows):
    fitted = CPTEstimator(NetworkStructure.paper(), LIMITS, prior="bdeu").fit(rows)
    model = fitted.model_
    assert isinstance(model, FallingRiskModel) and model.cpt_source == "learned"
    states = {n: ("0", "1") for n in model.structure.nodes} | {"gait": GAITS}
    for node, table in fitted.p_true().items():  # the model's network holds exactly the fitted tables
        np.testing.assert_allclose(conditional_true(model.network, node, model.structure.parents_of(node), states), table)
    x = [0.01, 0.005, 0.02, 0.05, 0.0, 0.05]
    learned, handset = model.risk(x), paper_model().risk(x)
    for gait in GAITS:
        assert 0.0 < learned[gait] < 1.0
        assert abs(learned[gait] - handset[gait]) < 0.05, (gait, learned[gait], handset[gait])
    x = np.array([x, [0.05, 0.0, 0.1, 0.0, 0.0, 0.0]])
    risk = model.risk_batch(x)
    rows_of_x = pd.DataFrame(x, columns=list(model.structure.measured)).assign(gait=["quadruped", "biped"])
    np.testing.assert_array_equal(fitted.predict_proba(rows_of_x), [[1 - risk[0, 1], risk[0, 1]],
                                                                   [1 - risk[1, 0], risk[1, 0]]])


def test_without_data_the_cpts_are_the_prior_mean(rows):
    structure = NetworkStructure.paper()
    pseudo = {"Z": np.stack([np.full((2, 2, 2, 2), 3.0), np.ones((2, 2, 2, 2))], axis=-1)}
    estimator = CPTEstimator(structure, LIMITS, prior="dirichlet", pseudo_counts=pseudo).fit(rows.iloc[:0])
    np.testing.assert_allclose(estimator.cpt("Z")[..., 1], 0.25)
    np.testing.assert_allclose(estimator.cpt("Y1"), 0.5)  # no pseudo-counts, no data: uniform


def test_readings_are_counted_as_their_most_probable_states():
    readings = sampled_rows(3000, seed=4)  # raw readings, gait, Y and Z
    fitted = CPTEstimator(NetworkStructure.paper(), LIMITS, measured="readings").fit(readings)
    states = CPTEstimator(NetworkStructure.paper(), LIMITS).fit(most_probable_states(readings, LIMITS))
    for node in NetworkStructure.paper().nodes:
        np.testing.assert_array_equal(fitted.counts_[node], states.counts_[node])
    with pytest.raises(InvalidTrainingDataError, match=r"column 'X4': reading nan at row 7"):
        fitted.partial_fit(readings.assign(X4=readings["X4"].where(readings.index != 7)))


def test_the_counted_model_carries_its_counts_plus_pseudo_counts(rows):
    structure = NetworkStructure.paper()
    estimator = CPTEstimator(structure, LIMITS, prior="dirichlet", pseudo_counts=1.5).fit(rows)
    for node in (*structure.factors, structure.fall):
        np.testing.assert_array_equal(estimator.model_.cpt_counts[node], estimator.counts_[node] + 1.5)
