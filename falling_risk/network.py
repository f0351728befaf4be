"""The pgmpy network: built from a structure and CPTs, and checked.

CPTs are given compactly as Pr(node = 1 | parents): an array with one axis per
parent, in the structure's parent order, of length 2 for a binary parent and
one per gait for the gait node. Binary nodes have the states ``"0"`` (FALSE)
and ``"1"`` (TRUE), as strings, so that a network read back from XMLBIF is
equal to the one written.
"""

from __future__ import annotations

import warnings
from typing import Mapping

import numpy as np
from pgmpy.factors.discrete import TabularCPD
from pgmpy.models import DiscreteBayesianNetwork

from falling_risk.errors import InvalidModelError, RoundedTableWarning
from falling_risk.structure import NetworkStructure

BINARY_STATES = ("0", "1")

#: How far a CPT column may sum from 1, and a root's prior from uniform: float
#: round-off in a table written at full precision.
SUM_TOLERANCE = 1e-9

#: How far a column of a table read from a file may sum from 1, per state, and
#: still be read as rounding: a tool that writes 6 significant digits
#: (pyAgrum's BIFXML) moves each probability in [0, 1] by at most half a unit
#: of its 6th digit, 5e-7 (exactly 0 for 1), so a column of n states sums to 1
#: within n * 5e-7: 1e-6 for a binary node. Such a column is renormalised
#: (:func:`renormalise_rounded`); an edit moves a sum further and is refused.
ROUNDING_TOLERANCE_PER_STATE = 5e-7


def node_states(structure: NetworkStructure, gaits: tuple[str, ...]) -> dict[str, tuple[str, ...]]:
    """The states of every node: binary, except the gait node.

    Parameters
    ----------
    structure : NetworkStructure
    gaits : tuple of str
        The states of the gait node.

    Returns
    -------
    dict of str to tuple of str
    """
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

    Parameters
    ----------
    structure : NetworkStructure
    gaits : tuple of str
        The states of the gait node.
    p_true : mapping of str to array_like
        Pr(node = 1 | parents) of every factor and the fall node, one axis
        per parent in ``structure`` order.

    Returns
    -------
    pgmpy.models.DiscreteBayesianNetwork

    Raises
    ------
    InvalidModelError
        If a table is missing, has the wrong shape, or is not a distribution.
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
    the expected states, that every CPT column is a distribution (within
    :data:`SUM_TOLERANCE`), and that the stored priors of the measured nodes
    and the gait are uniform.

    Parameters
    ----------
    network : pgmpy.models.DiscreteBayesianNetwork
    structure : NetworkStructure
        Node roles and parents the network must have.
    gaits : sequence of str
        The states the gait node must have.

    Raises
    ------
    InvalidModelError
        Naming the node and what is wrong with it.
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
        if set(cpd.variables[1:]) != parents:
            raise InvalidModelError(f"CPT of {node!r}: conditioned on {cpd.variables[1:]}, not its parents")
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
        bad = np.flatnonzero(np.abs(sums - 1) > SUM_TOLERANCE)
        if bad.size:
            raise InvalidModelError(
                f"CPT of {node!r}: column {int(bad[0])} ({_column_label(cpd, int(bad[0]))}) "
                f"sums to {float(sums[bad[0]])!r}, not 1"
            )
    _check_uniform_priors(network, structure)


def _check_uniform_priors(network: DiscreteBayesianNetwork, structure: NetworkStructure) -> None:
    """Refuse a stored prior that Falling Risk would silently ignore."""
    why = {x: "eq. 2 sets the marginal of every measured node from its reading" for x in structure.measured}
    why[structure.gait] = "every risk is conditioned on a gait"
    for node, reason in why.items():
        prior = network.get_cpds(node).get_values()[:, 0]
        if np.abs(prior - 1 / len(prior)).max() > SUM_TOLERANCE:
            raise InvalidModelError(
                f"CPT of {node!r}: the stored prior {prior.tolist()} is not uniform; {reason}, "
                "so a non-uniform prior would be silently ignored"
            )


def renormalise_rounded(network: DiscreteBayesianNetwork, source: str) -> None:
    """Renormalise, with a warning, CPT columns that miss 1 only by rounding.

    A column whose sum is off 1 by more than :data:`SUM_TOLERANCE` but within
    :data:`ROUNDING_TOLERANCE_PER_STATE` per state (a table another tool wrote
    with 6 significant digits) is divided by its sum, and a
    :class:`RoundedTableWarning` names the node and the largest deviation.
    Columns further off, and tables with values outside [0, 1], are left for
    :func:`check_network` to refuse.

    Parameters
    ----------
    network : pgmpy.models.DiscreteBayesianNetwork
        Read from a file; its CPTs are changed in place.
    source : str
        Where the network comes from, for the warning.
    """
    for cpd in network.get_cpds():
        values = cpd.get_values()
        if not np.isfinite(values).all() or (values < 0).any():
            continue
        deviation = float(np.abs(values.sum(axis=0) - 1).max())
        if SUM_TOLERANCE < deviation <= ROUNDING_TOLERANCE_PER_STATE * len(values) + SUM_TOLERANCE:
            cpd.normalize()
            warnings.warn(
                f"{source}: CPT of {cpd.variable!r} has a column summing to 1 only within {deviation:.3g} "
                "(probabilities rounded by the tool that wrote the file); renormalised",
                RoundedTableWarning,
                stacklevel=2,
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

    Parameters
    ----------
    network : pgmpy.models.DiscreteBayesianNetwork
        A checked network.
    node : str
        A binary node.
    parents : tuple of str
        Its parents, in the axis order wanted.
    states : mapping of str to tuple of str
        Every node's states (:func:`node_states`), in the index order wanted.

    Returns
    -------
    numpy.ndarray
        One axis per parent.
    """
    cpd = network.get_cpds(node)
    values = cpd.get_values().reshape(tuple(cpd.cardinality))
    for axis, variable in enumerate(cpd.variables):
        names = [str(s) for s in cpd.state_names[variable]]
        values = np.take(values, [names.index(s) for s in states[variable]], axis=axis)
    own_order = list(cpd.variables[1:])
    return np.transpose(values[1], [own_order.index(p) for p in parents])
