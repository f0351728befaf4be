"""Structures and CPTs that are not a usable model get errors that name the problem."""

import numpy as np
import pytest
from pgmpy.factors.discrete import TabularCPD

from falling_risk import FallingRiskModel, GaitLimits, InvalidModelError, NetworkStructure
from falling_risk.handset import paper_model


def test_paper_structure_is_fig4():
    s = NetworkStructure.paper()
    assert s.measured == ("X1", "X2", "X3", "X4", "X5", "X6")
    assert ("gait", "Z") in s.edges() and ("X5", "Y3") in s.edges()


@pytest.mark.parametrize(
    "parents, message",
    [
        ({"Y1": ("Z",)}, "edge Z -> Y1"),
        ({"Z": ("X1",)}, "edge X1 -> Z"),
        ({"X1": ("Y1",)}, "edge Y1 -> X1"),
        ({"Y1": ("Y2",)}, "edge Y2 -> Y1"),
        ({"Q": ("X1",)}, "unknown nodes"),
        ({"Y1": ("X1", "X1")}, "repeat"),
    ],
)
def test_structure_outside_the_layering_is_rejected(parents, message):
    with pytest.raises(InvalidModelError, match=message):
        NetworkStructure(measured=("X1", "X2"), factors=("Y1", "Y2"), parents=parents)


def test_duplicate_node_names_are_rejected():
    with pytest.raises(InvalidModelError, match="used twice"):
        NetworkStructure(measured=("X1", "Y1"), factors=("Y1",))


def _broken_copy(node, values):
    model = paper_model()
    network = model.network.copy()
    old = network.get_cpds(node)
    network.remove_cpds(old)
    network.add_cpds(
        TabularCPD(node, 2, values, evidence=old.variables[1:], evidence_card=old.cardinality[1:],
                   state_names=old.state_names)
    )
    return network, model


def test_cpt_column_not_summing_to_one_is_named():
    values = paper_model().network.get_cpds("Y2").get_values().copy()
    values[1, 2] += 0.01
    network, model = _broken_copy("Y2", values)
    with pytest.raises(InvalidModelError, match=r"CPT of 'Y2': column 2 \(X3=1, X4=0\) sums to 1.01"):
        FallingRiskModel(network, model.structure, model.limits, cpt_source="test")


def test_missing_cpt_is_named():
    model = paper_model()
    network = model.network.copy()
    network.remove_cpds(network.get_cpds("Y3"))
    with pytest.raises(InvalidModelError, match="CPT of 'Y3' is missing"):
        FallingRiskModel(network, model.structure, model.limits, cpt_source="test")


def test_missing_table_when_building_is_named():
    p_true = {"Y1": np.zeros((2, 2)), "Y2": np.zeros((2, 2)), "Z": np.zeros((2, 2, 2, 2))}
    with pytest.raises(InvalidModelError, match="CPT of 'Y3' is missing"):
        FallingRiskModel.from_tables(NetworkStructure.paper(), GaitLimits.paper(), p_true, cpt_source="x")


def test_table_of_wrong_shape_is_named():
    p_true = {"Y1": np.zeros((2, 2)), "Y2": np.zeros((2, 2)), "Y3": np.zeros(2), "Z": np.zeros((2, 2, 2, 2))}
    with pytest.raises(InvalidModelError, match=r"CPT of 'Y3': expected shape \(2, 2\)"):
        FallingRiskModel.from_tables(NetworkStructure.paper(), GaitLimits.paper(), p_true, cpt_source="x")


def test_gait_states_must_match_the_gait_limits():
    model = paper_model()
    three = GaitLimits(model.limits.measurements, {**model.limits.x_max, "brachiation": (1.0,) * 6})
    with pytest.raises(InvalidModelError, match="states of 'gait'"):
        FallingRiskModel(model.network, model.structure, three, cpt_source="test")


def test_network_parents_must_match_the_structure():
    model = paper_model()
    other = NetworkStructure(
        measured=model.structure.measured, factors=model.structure.factors,
        parents={**model.structure.parents, "Y1": ("X1",)},
    )
    with pytest.raises(InvalidModelError, match="parents of 'Y1'"):
        FallingRiskModel(model.network, other, model.limits, cpt_source="test")


def test_cpt_with_other_evidence_and_state_order_is_read_correctly():
    # A file from another tool may order evidence and states differently.
    model = paper_model()
    network = model.network.copy()
    old = network.get_cpds("Y1")
    table = old.get_values().reshape(2, 2, 2)  # (Y1, X1, X2)
    reordered = table[::-1].transpose(0, 2, 1)[:, ::-1, :]  # Y1 states swapped, X2 first, X2 states swapped
    network.remove_cpds(old)
    network.add_cpds(TabularCPD("Y1", 2, reordered.reshape(2, 4), evidence=["X2", "X1"], evidence_card=[2, 2],
                                state_names={"Y1": ["1", "0"], "X2": ["1", "0"], "X1": ["0", "1"]}))
    same = FallingRiskModel(network, model.structure, model.limits, cpt_source="test")
    x = np.random.default_rng(0).normal(0, 0.05, (10, 6))
    np.testing.assert_allclose(same.risk_batch(x), model.risk_batch(x), rtol=0, atol=1e-15)


@pytest.mark.parametrize(
    "node, reason",
    [("X4", "eq. 2 sets the marginal of every measured node"), ("gait", "every risk is conditioned on a gait")],
)
def test_a_non_uniform_prior_of_a_measured_node_or_the_gait_is_refused(node, reason):
    network, model = _broken_copy(node, [[0.3], [0.7]])
    with pytest.raises(InvalidModelError, match=rf"CPT of '{node}': the stored prior \[0.3, 0.7\] is not uniform; {reason}"):
        FallingRiskModel(network, model.structure, model.limits, cpt_source="test")


def test_a_cpt_conditioned_on_other_nodes_than_its_parents_is_named():
    model = paper_model()
    network = model.network.copy()
    network.remove_cpds(network.get_cpds("Y1"))
    network.add_cpds(TabularCPD("Y1", 2, [[0.9, 0.2], [0.1, 0.8]], evidence=["X3"], evidence_card=[2],
                                state_names={"Y1": ["0", "1"], "X3": ["0", "1"]}))
    with pytest.raises(InvalidModelError, match=r"CPT of 'Y1': conditioned on \['X3'\], not its parents"):
        FallingRiskModel(network, model.structure, model.limits, cpt_source="test")
