"""Streaming sufficient statistics of the CPTs: counts that grow row by row, optionally forgetting.

A network's CPTs given complete rows are counts plus a Dirichlet prior
(:mod:`learning.cpt`). Counted as the rows stream in, the counts are exact:
any split of the same rows into batches gives the counts of one refit, to
rounding. With a forgetting factor lambda < 1 every row already counted
weighs lambda less each time a new row arrives, so a row ``a`` rows old
weighs lambda**a: that is a refit of the same rows with those weights.
The prior is not forgotten: it anchors the tables (the offline model's
counts, or its CPTs times a number of rows), so that a column the stream
has left long unseen goes back to the prior, never to nothing.

Only the tables the model uses are kept: the factors' and the fall node's.
The measured nodes are roots whose marginal eq. 2 sets from the readings,
and the gait is observed.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from falling_risk.limits import GaitLimits
from falling_risk.model import FallingRiskModel
from falling_risk.network import node_states
from falling_risk.structure import NetworkStructure
from learning.base import InvalidTrainingDataError
from learning.cpt import conditional, encode_rows


class StreamingCounts:
    """Counts of the factor and fall CPTs of a structure, updated as rows arrive.

    Parameters
    ----------
    structure : NetworkStructure
    gaits : tuple of str
        The gait node's states, in order.
    prior : mapping of str to ndarray, optional
        Dirichlet pseudo-counts per fitted node (factors and fall), shaped
        ``(*parent_cardinalities, 2)``; a node left out gets none. Never forgotten.
    forgetting : float, default 1.0
        lambda in (0, 1]: each new row multiplies the weight of every row counted before it by lambda
        (1: nothing is forgotten).

    Attributes
    ----------
    counts : dict of str to ndarray
        The weighted counts of the rows so far, per fitted node, shaped like its prior.
    n_rows : float
        Their total weight: the number of rows when nothing is forgotten.

    Examples
    --------
    >>> from falling_risk import paper_model
    >>> model = paper_model()
    >>> counts = StreamingCounts(model.structure, model.gaits)
    >>> states = np.zeros((3, len(model.structure.nodes)), dtype=np.intp)  # every node in state 0, the biped
    >>> states[0, model.structure.nodes.index("Z")] = 1  # one of the three fell
    >>> counts.update(states)
    >>> counts.counts["Z"][0, 0, 0, 0].tolist()  # Y1 = Y2 = Y3 = 0, biped: [no fall, fall]
    [2.0, 1.0]
    """

    def __init__(self, structure: NetworkStructure, gaits: tuple[str, ...],
                 prior: Mapping[str, np.ndarray] | None = None, forgetting: float = 1.0):
        if not (isinstance(forgetting, (int, float)) and 0.0 < forgetting <= 1.0):
            raise ValueError(f"forgetting: a number in (0, 1], got {forgetting!r}")
        self.structure, self.gaits, self.forgetting = structure, tuple(gaits), float(forgetting)
        self.states = node_states(structure, self.gaits)
        self.fitted = (*structure.factors, structure.fall)
        self._cardinalities = tuple(len(self.states[node]) for node in structure.nodes)
        self._families = {node: (*structure.parents_of(node), node) for node in self.fitted}
        shapes = {node: tuple(len(self.states[v]) for v in family) for node, family in self._families.items()}
        self.prior = {node: _checked_prior(node, (prior or {}).get(node, 0.0), shape) for node, shape in shapes.items()}
        unknown = sorted(set(prior or {}) - set(self.fitted))
        if unknown:
            raise ValueError(f"prior: {unknown} are not fitted nodes {list(self.fitted)}")
        self.counts = {node: np.zeros(shape) for node, shape in shapes.items()}
        self.n_rows = 0.0
        self._family_index = {  # a family's flat cell: its nodes' codes times these strides, summed
            node: [(structure.nodes.index(v), int(np.prod(shapes[node][i + 1:]))) for i, v in enumerate(family)]
            for node, family in self._families.items()}

    def encode(self, rows) -> np.ndarray:
        """The state codes of a table's rows, one column per node of the structure, for :meth:`update`.

        Parameters
        ----------
        rows : pandas.DataFrame
            One column per node, as :meth:`learning.cpt.CPTEstimator.partial_fit` takes them.

        Returns
        -------
        numpy.ndarray
            (n_rows, n_nodes) integer codes, nodes in ``structure.nodes`` order.
        """
        codes = encode_rows(rows, self.states)
        return np.column_stack([codes[node].astype(np.intp) for node in self.structure.nodes])

    def update(self, states, weights=None) -> None:
        """Count rows of states, in the order they arrived (the last is the newest).

        Nothing is counted if any row is bad.

        Parameters
        ----------
        states : array_like of int, shape (n_rows, n_nodes)
            Each node's state code (its position in :func:`falling_risk.network.node_states`), nodes in
            ``structure.nodes`` order (:meth:`encode` makes them from a table).
        weights : array_like of float, shape (n_rows,), optional
            Non-negative weight per row (1 each by default), before forgetting.

        Raises
        ------
        InvalidTrainingDataError
            A code that is not a state of its node (naming the node and the row), or bad weights.
        """
        codes = self._checked_states(states)
        n_rows = codes.shape[1]
        weights = self._row_weights(n_rows, weights)
        self._decay(n_rows)
        for node, terms in self._family_index.items():
            cell = sum(codes[column] * stride for column, stride in terms)
            table = self.counts[node]
            table += np.bincount(cell, weights=weights, minlength=table.size).reshape(table.shape)
        self.n_rows += float(weights.sum()) if weights is not None else float(n_rows)

    def add_expected(self, expected: Mapping[str, np.ndarray], n_rows: int) -> None:
        """Add expected counts of ``n_rows`` rows (an E-step's), the older counts forgotten by lambda**n_rows.

        The caller weighs each row as :meth:`row_weights` does, so that forgetting is the same as for
        :meth:`update`.

        Parameters
        ----------
        expected : mapping of str to ndarray
            Expected counts per fitted node, shaped like :attr:`counts`.
        n_rows : int
            How many rows they come from.
        """
        for node in self.fitted:
            table = np.asarray(expected[node], dtype=float)
            if table.shape != self.counts[node].shape or not np.isfinite(table).all() or (table < 0).any():
                raise InvalidTrainingDataError(f"expected counts of {node!r}: need finite non-negative numbers "
                                               f"of shape {self.counts[node].shape}, got shape {table.shape}")
        self._decay(n_rows)
        for node in self.fitted:
            self.counts[node] += expected[node]
        self.n_rows += float(np.sum(expected[self.structure.fall]))

    def row_weights(self, n_rows: int) -> np.ndarray:
        """The forgetting weights of a batch, the newest row last.

        Parameters
        ----------
        n_rows : int
            The rows in the batch.

        Returns
        -------
        numpy.ndarray
            lambda**(n_rows - 1 - j) for row j: 1 for the newest.
        """
        return self.forgetting ** np.arange(n_rows - 1, -1, -1, dtype=float)

    def p_true(self) -> dict[str, np.ndarray]:
        """The tables now: counts plus prior, normalised.

        Returns
        -------
        dict of str to numpy.ndarray
            Pr(node = 1 | parents) per fitted node (a column never seen and without prior is uniform), the
            tables :meth:`FallingRiskModel.from_tables` takes.
        """
        return {node: conditional(self.counts[node] + self.prior[node])[..., 1] for node in self.fitted}

    def model(self, limits: GaitLimits, cpt_source: str = "learned online",
              meaning: dict | None = None) -> FallingRiskModel:
        """A :class:`FallingRiskModel` of the tables now (about 2 ms: a pgmpy network and its compiled evaluator),
        with the counts plus the prior as its ``cpt_counts``.

        Parameters
        ----------
        limits : GaitLimits
            Its x_max per gait; its gaits must be these counts' gaits.
        cpt_source : str
            Recorded in the model.
        meaning : dict, optional
            How to read the model's S (:attr:`falling_risk.FallingRiskModel.meaning` of the model the counts
            learn from): what the rows' Z meant, the typical readings, the stability demand.

        Returns
        -------
        FallingRiskModel
        """
        if tuple(limits.gaits) != self.gaits:
            raise ValueError(f"limits: gaits {list(limits.gaits)} are not the counts' {list(self.gaits)}")
        return FallingRiskModel.from_tables(
            self.structure, limits, self.p_true(), cpt_source=cpt_source, **(meaning or {}),
            cpt_counts={node: self.counts[node] + self.prior[node] for node in self.fitted})

    # --- checks and forgetting ------------------------------------------------------------------------
    def _checked_states(self, states) -> np.ndarray:
        codes = np.asarray(states)
        nodes = self.structure.nodes
        if codes.ndim != 2 or codes.shape[1] != len(nodes):
            raise InvalidTrainingDataError(f"states: expected shape (n_rows, {len(nodes)}), one column per node "
                                           f"{list(nodes)}, got {codes.shape}")
        if codes.dtype.kind not in "iu":
            raise InvalidTrainingDataError(f"states: expected integer state codes, got {codes.dtype}")
        codes = np.ascontiguousarray(codes.T)  # one row per node: its columns are contiguous
        if codes.size and (codes.min() < 0 or (codes.max(axis=1) >= self._cardinalities).any()):
            column, row = np.argwhere((codes < 0) | (codes >= np.array(self._cardinalities)[:, None]))[0]
            raise InvalidTrainingDataError(f"states: {codes[column, row]} at row {row} is not a state of "
                                           f"{nodes[column]!r} (0..{self._cardinalities[column] - 1})")
        return codes

    def _row_weights(self, n_rows: int, weights) -> np.ndarray | None:
        if weights is not None:
            weights = np.asarray(weights, dtype=float).ravel()
            if weights.shape != (n_rows,):
                raise InvalidTrainingDataError(f"weights: expected {n_rows} (one per row), got shape {weights.shape}")
            if not np.isfinite(weights).all() or (weights < 0).any():
                raise InvalidTrainingDataError("weights: must be finite and non-negative")
        if self.forgetting == 1.0:
            return weights
        decay = self.row_weights(n_rows)
        return decay if weights is None else decay * weights

    def _decay(self, n_rows: int) -> None:
        if self.forgetting < 1.0:
            factor = self.forgetting ** n_rows
            for node in self.fitted:
                self.counts[node] *= factor
            self.n_rows *= factor


def _checked_prior(node: str, value, shape: tuple[int, ...]) -> np.ndarray:
    table = np.asarray(value, dtype=float)
    if table.ndim and table.shape != shape:
        raise ValueError(f"prior of {node!r}: expected shape {shape}, got {table.shape}")
    if not np.isfinite(table).all() or (table < 0).any():
        raise ValueError(f"prior of {node!r}: pseudo-counts must be finite and non-negative")
    return np.broadcast_to(table, shape).astype(float)
