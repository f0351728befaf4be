"""CPTs from complete, labelled rows: counts plus a Dirichlet prior.

Every CPT of a discrete network with complete data is a table of counts
N(node = k, parents = j) plus pseudo-counts, normalised over k. This module
computes those counts with numpy: each node's states become small integer
codes, and one ``np.bincount`` over a combined index counts them. The small
networks here (the paper's has 2**10 x 2 joint configurations) are counted
in a single pass over the joint configuration of all nodes, and every
family's counts are a marginal of that joint table; that is one pass over
the rows instead of one per node, with the index in 2-byte integers. A
network whose joint state space exceeds :data:`JOINT_CELLS_MAX` is counted
with one ``np.bincount`` per family (node and parents) instead. On a million
rows this is several times faster than pgmpy's pandas ``groupby``
(``benchmarks/learning.py``), and counts accumulate batch by batch exactly
(pgmpy's ``fit_update`` rebuilds pseudo-counts as the fitted CPD times the
number of earlier rows, for every parent configuration alike, and so drifts
from a refit: docs/learning.md).

The priors are pgmpy's (``pgmpy.parameter_estimator.DiscreteMLE`` and
``DiscreteBayesianEstimator`` in pgmpy 1.1.2), with the same definitions, so
that the CPTs agree with pgmpy's to rounding:

* ``"ml"``: no prior; a parent configuration never seen gets a uniform
  column (``DiscreteMLE`` sets such a column's counts to 1).
* ``"bdeu"``: every cell gets ``equivalent_sample_size / (r * q)``, r the
  node's number of states and q its number of parent configurations (1 for
  a root), so the prior weighs ``equivalent_sample_size`` in total per node.
  A configuration never seen is uniform.
* ``"k2"``: every cell gets 1.
* ``"dirichlet"``: explicit pseudo-counts, one number for every cell or one
  array per node; a configuration never seen gets the normalised
  pseudo-counts of its column.

Three deliberate differences from pgmpy, each where pgmpy would hand back
an unusable CPT or silently do something else: a column whose counts and
pseudo-counts are all zero (``"dirichlet"`` with zero pseudo-counts, or
``"bdeu"`` with an equivalent sample size of 0, on a configuration never
seen) is uniform, as in ``"ml"``, where pgmpy divides 0 by 0 and returns
NaN; an ``equivalent_sample_size`` mapping must name every node, where
pgmpy silently uses 0 for a node it does not name; and ``pseudo_counts``
with another prior than ``"dirichlet"`` is an error, where pgmpy logs a
warning and ignores them. The states of every node come
from the structure and the gaits, never from the data, so a gait absent from
a batch keeps its place in every table (pgmpy drops states the data never
shows unless it is given ``state_names``).

Tables are laid out like the rest of the project (:mod:`falling_risk.network`):
one axis per parent in the structure's parent order, then one axis for the
node's own states, in :func:`falling_risk.network.node_states` order.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
from sklearn.utils.validation import check_is_fitted

from falling_risk.limits import GaitLimits
from falling_risk.model import FallingRiskModel
from falling_risk.network import node_states
from falling_risk.structure import NetworkStructure
from learning.base import InvalidTrainingDataError, NetworkEstimator, most_probable_states

PRIORS = ("ml", "bdeu", "k2", "dirichlet")
#: How :class:`CPTEstimator` reads the measured nodes' columns.
MEASURED = ("states", "readings")

#: Largest joint state space counted in one pass (2**20 cells, 8 MB of counts).
JOINT_CELLS_MAX = 2**20


class CPTEstimator(NetworkEstimator):
    """Counts and Dirichlet-prior CPTs for every node of a structure.

    Parameters
    ----------
    structure : NetworkStructure
        Nodes and parents; one CPT per node, roots included.
    limits : GaitLimits
        The gaits (the states of the gait node, in order) and x_max per gait
        of the fitted model (eq. 3), and of ``measured="readings"``.
    prior : {"ml", "bdeu", "k2", "dirichlet"}, default "bdeu"
        The Dirichlet prior added to the counts (see the module docstring).
    equivalent_sample_size : float or mapping of str to float, default 5
        BDeu's total prior weight per node (``prior="bdeu"`` only; pgmpy's
        default is 5 too). A mapping must name every node.
    pseudo_counts : float or mapping of str to array, optional
        ``prior="dirichlet"`` only: one pseudo-count for every cell, or per
        node an array shaped like that node's table,
        ``(*parent_cardinalities, n_states)``. Nodes a mapping leaves out get
        zero pseudo-counts.
    measured : {"states", "readings"}, default "states"
        What the measured nodes' columns of the rows to fit hold: their
        states (complete rows, every node 0/1), or raw readings, each of
        which is then counted as its most probable state under eq. 2
        (:func:`learning.base.most_probable_states`), so that the training
        table itself can be fitted.

    Attributes
    ----------
    counts_ : dict of str to ndarray
        Weighted counts per node, shaped ``(*parent_cardinalities,
        n_states)``. Counts are sufficient statistics: two estimators'
        counts add up to the counts of both batches, which is what online
        updating needs.
    prior_counts_ : dict of str to ndarray
        The prior's pseudo-counts, shaped like ``counts_``.
    n_rows_ : float
        Total weight of the rows counted so far (their number, unweighted).
    states_ : dict of str to tuple of str
        Every node's states (:func:`falling_risk.network.node_states`).
    model_ : FallingRiskModel
        The model of the counts so far (see :attr:`model_`).

    Examples
    --------
    >>> import pandas as pd
    >>> from falling_risk import GaitLimits, Measurement, NetworkStructure
    >>> structure = NetworkStructure(measured=("X1",), factors=("Y1",),
    ...                              parents={"Y1": ("X1",), "Z": ("Y1", "gait")})
    >>> limits = GaitLimits((Measurement("X1", "COG error", "m"),), {"biped": (0.05,), "quadruped": (0.076,)})
    >>> rows = pd.DataFrame({"X1": [0, 0, 1, 1], "Y1": [0, 1, 1, 1], "Z": [0, 0, 1, 0],
    ...                      "gait": ["biped", "biped", "biped", "quadruped"]})
    >>> estimator = CPTEstimator(structure, limits, prior="ml").fit(rows)
    >>> estimator.cpt("Y1")  # Pr(Y1 | X1): one row per state of X1
    array([[0.5, 0.5],
           [0. , 1. ]])
    >>> estimator.cpt("Z")[0, 1]  # Y1 = 0 never seen with the quadruped: uniform
    array([0.5, 0.5])
    >>> estimator.model_.risk([0.0])  # x1 = 0: Pr(X1 = 1) = 0 (eq. 2), so Y1 is 0 or 1 by halves
    {'biped': 0.25, 'quadruped': 0.25}
    """

    def __init__(
        self,
        structure: NetworkStructure,
        limits: GaitLimits,
        *,
        prior: str = "bdeu",
        equivalent_sample_size: float | Mapping[str, float] = 5.0,
        pseudo_counts: float | Mapping[str, np.ndarray] | None = None,
        measured: str = "states",
    ):
        self.structure = structure
        self.limits = limits
        self.prior = prior
        self.equivalent_sample_size = equivalent_sample_size
        self.pseudo_counts = pseudo_counts
        self.measured = measured

    def fit(self, rows: pd.DataFrame, sample_weight=None) -> CPTEstimator:
        """Forget earlier counts and count ``rows``; see :meth:`partial_fit`.

        Rows that fail the checks leave the earlier counts as they were.

        Parameters
        ----------
        rows : pandas.DataFrame
            One column per node, as for :meth:`partial_fit`.
        sample_weight : array-like of shape (n_rows,), optional
            Non-negative weight per row (a row counts as its weight).

        Returns
        -------
        CPTEstimator
            The estimator itself.

        Raises
        ------
        InvalidTrainingDataError
            For a missing column, a missing value, a value that is not a state, or bad weights.
        ValueError
            For an unknown ``measured`` or prior, or a bad prior setting (:func:`prior_counts`).
        """
        if self.measured not in MEASURED:
            raise ValueError(f"measured: expected one of {MEASURED}, got {self.measured!r}")
        states = node_states(self.structure, self.limits.gaits)
        prior = prior_counts(self.structure, states, self.prior, self.equivalent_sample_size, self.pseudo_counts)
        codes, weights = self._checked(rows, sample_weight, states)
        self.states_, self.prior_counts_ = states, prior
        self.counts_ = {node: np.zeros(table.shape) for node, table in prior.items()}
        self.n_rows_ = 0.0
        return self._add(codes, weights, len(rows))

    def partial_fit(self, rows: pd.DataFrame, sample_weight=None) -> CPTEstimator:
        """Add the counts of ``rows`` to those so far (exact: counts add up); the first call is :meth:`fit`.

        Parameters
        ----------
        rows : pandas.DataFrame
            One column per node (others are ignored). Binary nodes: 0/1 as
            integers, booleans, integral floats, or the strings "0"/"1"
            (with ``measured="readings"``, the measured nodes: raw readings);
            the gait: its names, as strings or a categorical. No missing
            values.
        sample_weight : array-like of shape (n_rows,), optional
            Non-negative weight per row (a row counts as its weight).

        Returns
        -------
        CPTEstimator
            The estimator itself.

        Raises
        ------
        InvalidTrainingDataError
            Before anything is counted, for a missing column, a missing
            value, a value that is not a state, or bad weights.
        """
        if not hasattr(self, "counts_"):
            return self.fit(rows, sample_weight)
        return self._add(*self._checked(rows, sample_weight, self.states_), len(rows))

    def _checked(self, rows, sample_weight, states):
        if self.measured == "readings":
            rows = most_probable_states(rows, self.limits)
        codes = encode_rows(rows, states)
        if sample_weight is None:
            return codes, None
        weights = np.asarray(sample_weight, dtype=float).ravel()
        if weights.shape != (len(rows),):
            raise InvalidTrainingDataError(
                f"sample_weight: expected {len(rows)} weights (one per row), got shape {weights.shape}"
            )
        if not np.isfinite(weights).all() or (weights < 0).any():
            raise InvalidTrainingDataError("sample_weight: weights must be finite and non-negative")
        return codes, weights

    def _add(self, codes, weights, n_rows: int) -> CPTEstimator:
        families = {node: (*self.structure.parents_of(node), node) for node in self.counts_}
        nodes = self.structure.nodes
        cards = tuple(len(self.states_[n]) for n in nodes)
        if np.prod(cards, dtype=float) <= JOINT_CELLS_MAX:
            joint = _bincount(codes, nodes, cards, weights)
            for node, family in families.items():
                self.counts_[node] += _marginal(joint, nodes, family)
        else:
            for node, family in families.items():
                self.counts_[node] += _bincount(codes, family, self.counts_[node].shape, weights)
        self.n_rows_ += n_rows if weights is None else float(weights.sum())
        self._model = None  # the counts changed: model_ is built again when asked for
        return self

    def cpt(self, node: str) -> np.ndarray:
        """Pr(node | parents): counts plus pseudo-counts, normalised over the last axis.

        Parameters
        ----------
        node : str
            A node of the structure (roots included).

        Returns
        -------
        numpy.ndarray
            Shape ``(*parent_cardinalities, n_states)``, parents in the structure's order; each column over
            the last axis sums to 1 (uniform where counts and pseudo-counts are all zero).
        """
        check_is_fitted(self, "counts_")
        return conditional(self.counts_[node] + self.prior_counts_[node])

    def p_true(self) -> dict[str, np.ndarray]:
        """Pr(node = 1 | parents) of every factor and the fall node: the tables
        :meth:`FallingRiskModel.from_tables` takes.

        Returns
        -------
        dict of str to numpy.ndarray
            Node -> Pr(node = 1 | parents), shape ``parent_cardinalities`` (the last axis of :meth:`cpt` dropped).
        """
        return {node: self.cpt(node)[..., 1] for node in (*self.structure.factors, self.structure.fall)}

    @property
    def model_(self) -> FallingRiskModel:
        """A :class:`FallingRiskModel` with the fitted factor and fall CPTs (``cpt_source`` ``"learned"``), and
        their counts plus pseudo-counts as its ``cpt_counts`` (the Dirichlet posterior).

        The roots keep the uniform priors of :func:`falling_risk.network.build_network`
        (eq. 2 sets every X marginal and the gait is observed), so their
        fitted CPTs do not enter the model. Built on first use after each
        :meth:`fit` or :meth:`partial_fit`, so that counting batch by batch
        does not build a network per batch.
        """
        check_is_fitted(self, "counts_")
        if self._model is None:
            fitted = (*self.structure.factors, self.structure.fall)
            self._model = FallingRiskModel.from_tables(
                self.structure, self.limits, self.p_true(), cpt_source="learned",
                cpt_counts={node: self.counts_[node] + self.prior_counts_[node] for node in fitted})
        return self._model


def conditional(table: np.ndarray) -> np.ndarray:
    """Counts plus pseudo-counts normalised over the last axis; a column that sums to 0 is uniform.

    Parameters
    ----------
    table : numpy.ndarray
        Non-negative counts, the node's states on the last axis.

    Returns
    -------
    numpy.ndarray
        Probabilities of the same shape, summing to 1 over the last axis.
    """
    total = table.sum(axis=-1, keepdims=True)
    uniform = np.full_like(table, 1.0 / table.shape[-1])
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(total > 0, table / total, uniform)


def prior_counts(structure: NetworkStructure, states: Mapping[str, tuple[str, ...]], prior: str,
                 equivalent_sample_size: float | Mapping[str, float] = 5.0,
                 pseudo_counts: float | Mapping[str, np.ndarray] | None = None) -> dict[str, np.ndarray]:
    """The pseudo-counts of ``prior`` for every node, shaped ``(*parent_cardinalities, n_states)``.

    Parameters
    ----------
    structure : NetworkStructure
    states : mapping of str to tuple of str
        Every node's states (:func:`falling_risk.network.node_states`).
    prior, equivalent_sample_size, pseudo_counts
        As for :class:`CPTEstimator` (see the module docstring).

    Returns
    -------
    dict of str to ndarray

    Raises
    ------
    ValueError
        An unknown prior, pseudo-counts with another prior than
        ``"dirichlet"``, a node an ``equivalent_sample_size`` mapping leaves
        out, pseudo-counts of the wrong shape, or negative or non-finite ones.
    """
    if prior not in PRIORS:
        raise ValueError(f"prior: expected one of {PRIORS}, got {prior!r}")
    if pseudo_counts is not None and prior != "dirichlet":
        raise ValueError(f"pseudo_counts: only used with prior='dirichlet', not prior={prior!r}")
    tables = {}
    for node in structure.nodes:
        shape = (*(len(states[p]) for p in structure.parents_of(node)), len(states[node]))
        if prior in ("ml", "k2"):
            tables[node] = np.full(shape, 0.0 if prior == "ml" else 1.0)
            continue
        if prior == "bdeu":
            size = equivalent_sample_size
            if isinstance(size, Mapping):
                if node not in size:
                    raise ValueError(f"equivalent_sample_size: no value for node {node!r}")
                size = size[node]
            value, name = np.full(shape, float(size) / int(np.prod(shape))), f"equivalent_sample_size of {node!r}"
        else:
            given = pseudo_counts.get(node, 0.0) if isinstance(pseudo_counts, Mapping) else pseudo_counts
            value = np.asarray(given if given is not None else 0.0, dtype=float)
            if value.ndim and value.shape != shape:
                raise ValueError(
                    f"pseudo_counts of {node!r}: expected shape {shape} "
                    f"(parents {list(structure.parents_of(node))}, then {node}), got {value.shape}"
                )
            value, name = np.broadcast_to(value, shape).copy(), f"pseudo_counts of {node!r}"
        if not np.isfinite(value).all() or (value < 0).any():
            raise ValueError(f"{name}: must be finite and non-negative")
        tables[node] = value
    return tables


def marginal_pseudo_counts(structure: NetworkStructure, states: Mapping[str, tuple[str, ...]], rows: pd.DataFrame,
                           equivalent_sample_size: float = 5.0) -> dict[str, np.ndarray]:
    """Pseudo-counts of weight ``equivalent_sample_size`` per node whose mean is the node's marginal in ``rows``.

    BDeu spreads its weight evenly over a node's states, so a parent
    configuration the rows show seldom or never gets a probability near 1/2.
    For a rare state that is the prior speaking, not the data: a gait that
    never fell in the campaign got a risk of a few percent a step from
    BDeu's pseudo-counts alone. Here every column of a labelled node (a factor
    or the fall node with a column in ``rows``) gets ``equivalent_sample_size
    / q`` times the node's state frequencies in ``rows`` (BDe with an empty
    prior network), so such a configuration takes the base rate. Every other
    node keeps BDeu's. Pass the result as ``pseudo_counts`` with
    ``prior="dirichlet"``.

    Parameters
    ----------
    structure : NetworkStructure
    states : mapping of str to tuple of str
        Every node's states (:func:`falling_risk.network.node_states`).
    rows : pandas.DataFrame
        The training table.
    equivalent_sample_size : float
        The prior's weight per node, in rows.

    Returns
    -------
    dict of str to ndarray
        Per node, shaped ``(*parent_cardinalities, n_states)``.

    Examples
    --------
    >>> from falling_risk import paper_model
    >>> from falling_risk.network import node_states
    >>> model = paper_model()
    >>> rows = pd.DataFrame({"Z": [0] * 49 + [1]})  # a fall in 2 % of the rows
    >>> alpha = marginal_pseudo_counts(model.structure, node_states(model.structure, model.gaits), rows)
    >>> (alpha["Z"][0, 0, 0, 0] * 16).round(3).tolist()  # one column of 16, times 16: the marginal, ESS 5
    [4.9, 0.1]
    """
    tables = prior_counts(structure, states, "bdeu", equivalent_sample_size)
    labelled = {node: states[node] for node in (*structure.factors, structure.fall) if node in rows.columns}
    for node, codes in encode_rows(rows, labelled).items():
        frequency = np.bincount(codes, minlength=len(states[node])) / max(len(codes), 1)
        shape = tables[node].shape
        tables[node] = np.broadcast_to(frequency * equivalent_sample_size / np.prod(shape[:-1]), shape).copy()
    return tables


def _bincount(codes, variables, shape, weights) -> np.ndarray:
    """Counts over the joint states of ``variables``, the last varying fastest.

    The combined index is built in the smallest unsigned type that holds it:
    on a million rows the arithmetic then moves 2 bytes a row, not 8.
    """
    size = int(np.prod(shape))
    index = codes[variables[0]].astype(np.min_scalar_type(max(size - 1, 0)))
    for variable, cardinality in zip(variables[1:], shape[1:]):
        index *= cardinality
        index += codes[variable]
    return np.bincount(index, weights=weights, minlength=size).reshape(shape)


def _marginal(joint: np.ndarray, nodes: tuple[str, ...], family: tuple[str, ...]) -> np.ndarray:
    """Sum ``joint`` (one axis per node) down to ``family``'s axes, in family order."""
    keep = [nodes.index(v) for v in family]
    table = joint.sum(axis=tuple(i for i in range(len(nodes)) if i not in keep))
    return table.transpose(np.argsort(np.argsort(keep)))


def encode_rows(rows: pd.DataFrame, states: Mapping[str, tuple[str, ...]]) -> dict[str, np.ndarray]:
    """Each node's column as integer state codes (positions in ``states[node]``).

    Parameters
    ----------
    rows : pandas.DataFrame
        One column per node of ``states`` (others are ignored): 0/1 (integers, booleans, integral floats or
        the strings "0"/"1") for a node whose states are "0", "1", ...; names (strings or a categorical)
        for the gait.
    states : mapping of str to tuple of str
        Every node's states (:func:`falling_risk.network.node_states`).

    Returns
    -------
    dict of str to numpy.ndarray
        Node -> the code of each row, in the smallest unsigned integer type that holds them.

    Raises
    ------
    InvalidTrainingDataError
        A column is missing, holds a missing value, or holds a value that is
        not one of the node's states; the message names the column, the row
        label and the value.
    """
    if not isinstance(rows, pd.DataFrame):
        raise InvalidTrainingDataError(f"rows: expected a pandas DataFrame, got {type(rows).__name__}")
    missing = [node for node in states if node not in rows.columns]
    if missing:
        raise InvalidTrainingDataError(
            f"rows: missing column(s) {missing}; expected one column per node {list(states)}"
        )
    return {node: _encode_column(rows[node], node, tuple(states[node])) for node in states}


def _encode_column(column: pd.Series, node: str, states: tuple[str, ...]) -> np.ndarray:
    if pd.api.types.is_numeric_dtype(column.dtype):
        codes = _numeric_codes(column, node, states)
    else:  # names: a categorical's codes, or strings factorised (each hashed once)
        codes, names = (
            (column.cat.codes.to_numpy(), column.cat.categories)
            if isinstance(column.dtype, pd.CategoricalDtype)
            else pd.factorize(column)
        )
        lookup = [states.index(str(n)) if str(n) in states else -1 for n in names]
        codes = np.array([*lookup, -1])[codes]  # code -1 (missing) picks the final -1
    if codes.size and (codes.min() < 0 or codes.max() >= len(states)):
        _raise_bad_value(column, node, states, (codes < 0) | (codes >= len(states)))
    return codes.astype(np.min_scalar_type(len(states) - 1))


def _numeric_codes(column: pd.Series, node: str, states: tuple[str, ...]) -> np.ndarray:
    """Numbers stand for states only where the states are "0", "1", ... in order.

    Integers and booleans pass as they are; any other number (a float, a
    nullable integer) becomes -1 unless it is integral.
    """
    if states != tuple(str(i) for i in range(len(states))):
        raise InvalidTrainingDataError(
            f"column {node!r}: holds numbers ({column.dtype}), but the states of {node} are "
            f"names {list(states)}; give them as strings or a categorical"
        )
    if column.dtype.kind in "biu" and not isinstance(column.dtype, pd.api.extensions.ExtensionDtype):
        return column.to_numpy()
    values = column.to_numpy(dtype=float, na_value=np.nan)
    return np.where(values == np.floor(values), values, -1.0)  # NaN != NaN


def _raise_bad_value(column: pd.Series, node: str, states, bad: np.ndarray):
    bad = np.flatnonzero(bad)
    value = column.iloc[int(bad[0])]
    value = value.item() if isinstance(value, np.generic) else value
    label = column.index[int(bad[0])]
    n_missing = int(column.isna().sum())
    if n_missing:
        first = column.index[np.flatnonzero(column.isna().to_numpy())[0]]
        raise InvalidTrainingDataError(
            f"column {node!r}: {n_missing} missing value(s), the first at row {first!r}; "
            f"training rows must be complete"
        )
    raise InvalidTrainingDataError(
        f"column {node!r}: value {value!r} at row {label!r} is not a state of {node} "
        f"(states {list(states)}); {bad.size} row(s) like it"
    )
