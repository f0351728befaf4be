"""The pgmpy network: built from a structure and CPTs, and checked.

CPTs are given compactly as Pr(node = 1 | parents): an array with one axis per
parent, in the structure's parent order, of length 2 for a binary parent and
one per gait for the gait node. Binary nodes have the states ``"0"`` (FALSE)
and ``"1"`` (TRUE), as strings, so that a network read back from XMLBIF is
equal to the one written.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np
from pgmpy.factors.discrete import TabularCPD
from pgmpy.models import DiscreteBayesianNetwork

from falling_risk.errors import InvalidModelError
from falling_risk.structure import NetworkStructure

BINARY_STATES = ("0", "1")
_SUM_TOLERANCE = 1e-9


def node_states(structure: NetworkStructure, gaits: tuple[str, ...]) -> dict[str, tuple[str, ...]]:
    """The states of every node: binary, except the gait node."""
    states = {node: BINARY_STATES for node in structure.nodes}
    states[structure.gait] = tuple(gaits)
    return states


def build_network(
    structure: NetworkStructure,
    gaits: tuple[str, ...],
    p_true: Mapping[str, np.ndarray],
) -> DiscreteBayesianNetwork:
    """A checked ``DiscreteBayesianNetwork`` from Pr(node = 1 | parents) tables.

    Measured nodes and the gait get uniform priors: eq. 2 sets the marginal
    of every X_i and the gait is always observed, so their priors never enter
    Falling Risk.
    """
    states = node_states(structure, gaits)
    network = DiscreteBayesianNetwork()
    network.add_nodes_from(structure.nodes)
    network.add_edges_from(structure.edges())
    cpds = [_uniform_cpd(node, states[node]) for node in (*structure.measured, structure.gait)]
    for node in (*structure.factors, structure.fall):
        if node not in p_true:
            raise InvalidModelError(f"CPT of {node!r} is missing")
        parents = structure.parents_of(node)
        shape = tuple(len(states[p]) for p in parents)
        table = np.asarray(p_true[node], dtype=float)
        if table.shape != shape:
            raise InvalidModelError(
                f"CPT of {node!r}: expected shape {shape} (parents {list(parents)}), got {table.shape}"
            )
        cpds.append(
            TabularCPD(
                node,
                2,
                np.stack([1 - table.ravel(), table.ravel()]),
                evidence=list(parents) or None,
                evidence_card=list(shape) or None,
                state_names={n: list(states[n]) for n in (node, *parents)},
            )
        )
    network.add_cpds(*cpds)
    check_network(network, structure, gaits)
    return network


def _uniform_cpd(node: str, states: tuple[str, ...]) -> TabularCPD:
    return TabularCPD(
        node, len(states), np.full((len(states), 1), 1 / len(states)),
        state_names={node: list(states)},
    )


def check_network(network: DiscreteBayesianNetwork, structure: NetworkStructure, gaits) -> None:
    """Raise :class:`InvalidModelError` unless ``network`` is a usable model.

    Checks the node set, each node's parents, that every node has a CPT with
    the expected states, and that every CPT column is a distribution.
    """
    missing = sorted(set(structure.nodes) - set(network.nodes()))
    extra = sorted(set(network.nodes()) - set(structure.nodes))
    if missing or extra:
        raise InvalidModelError(f"network: missing nodes {missing}, unexpected nodes {extra}")
    states = node_states(structure, tuple(gaits))
    for node in structure.nodes:
        parents = set(network.get_parents(node))
        if parents != set(structure.parents_of(node)):
            raise InvalidModelError(
                f"network: parents of {node!r} are {sorted(parents)}, "
                f"expected {sorted(structure.parents_of(node))}"
            )
        cpd = network.get_cpds(node)
        if cpd is None:
            raise InvalidModelError(f"CPT of {node!r} is missing")
        for variable in cpd.variables:
            names = tuple(str(s) for s in cpd.state_names[variable])
            if sorted(names) != sorted(states[variable]):
                raise InvalidModelError(
                    f"CPT of {node!r}: states of {variable!r} are {list(names)}, "
                    f"expected {list(states[variable])}"
                )
        values = cpd.get_values()
        if not np.isfinite(values).all() or (values < 0).any() or (values > 1).any():
            raise InvalidModelError(f"CPT of {node!r}: probabilities must lie in [0, 1]")
        sums = values.sum(axis=0)
        bad = np.flatnonzero(np.abs(sums - 1) > _SUM_TOLERANCE)
        if bad.size:
            raise InvalidModelError(
                f"CPT of {node!r}: column {int(bad[0])} ({_column_label(cpd, int(bad[0]))}) "
                f"sums to {float(sums[bad[0]])!r}, not 1"
            )


def _column_label(cpd: TabularCPD, column: int) -> str:
    evidence = cpd.variables[1:]
    if not evidence:
        return "prior"
    index = np.unravel_index(column, tuple(cpd.cardinality[1:]))
    return ", ".join(f"{v}={cpd.state_names[v][i]}" for v, i in zip(evidence, index))


def conditional_true(
    network: DiscreteBayesianNetwork, node: str, parents: tuple[str, ...], states
) -> np.ndarray:
    """Pr(node = "1" | parents) with one axis per parent, in ``parents`` order.

    Works whatever the CPT's own evidence order and state order are (a file
    written by another tool may order them differently).
    """
    cpd = network.get_cpds(node)
    values = cpd.get_values().reshape(tuple(cpd.cardinality))
    for axis, variable in enumerate(cpd.variables):
        names = [str(s) for s in cpd.state_names[variable]]
        values = np.take(values, [names.index(s) for s in states[variable]], axis=axis)
    own_order = list(cpd.variables[1:])
    return np.transpose(values[1], [own_order.index(p) for p in parents])
