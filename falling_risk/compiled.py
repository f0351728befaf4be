"""Falling Risk (eq. 4-5) compiled from the CPTs into a few numpy array steps.

Why it is exact
---------------
The X nodes are roots with independent marginals p_j = Pr(X_j = 1) (eq. 2), so
any probability in the network is a *multilinear* polynomial in the p_j. The
evaluator writes eq. 4-5 in that polynomial form, with coefficients computed
once from the CPTs:

1. Factor nodes whose X-parent sets overlap are dependent; they are grouped
   into *blocks* (in the paper's Fig. 4 every Y_i is its own block, which is
   why eq. 4 can take the product of the marginals Pr(Y_i)).
2. For every block and every non-empty set T of its factors, the *moment*
   Pr(all Y in T = 1) is a multilinear polynomial in the block's p_j
   (eq. 5 generalised to a block).
3. Pr(Z = 1 | Y, a) is multilinear in the binary Y, so
   S(a) = sum_T d_T(a) * prod_blocks Pr(Y_(T in block) = 1), which is eq. 4.

Each polynomial is evaluated as monomial products (a gather and a multiply)
followed by one matrix product with the coefficients. Batch and gaits are
array axes, so a control cycle (every gait x 17 horizon steps) is one call.
Agreement with pgmpy's VariableElimination is tested to 1e-12.
"""

from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor
from itertools import product

import numpy as np
from scipy.special import erf

from falling_risk.limits import GaitLimits
from falling_risk.network import conditional_true, node_states
from falling_risk.structure import NetworkStructure

#: rows per chunk in a batch: large enough to amortise numpy's call cost,
#: small enough for the intermediates to stay in cache.
CHUNK_ROWS = 8192


def _mobius(table: np.ndarray) -> np.ndarray:
    """Multilinear coefficients of a table over binary axes 1.. (axis 0 is the gait).

    ``table[g, x1, .., xm]`` becomes ``coef[g, t1, .., tm]`` with
    ``table = sum_t coef[t] * prod_{k: t_k = 1} x_k``.
    """
    coef = table.astype(float, copy=True)
    for axis in range(1, coef.ndim):
        upper = [slice(None)] * coef.ndim
        lower = [slice(None)] * coef.ndim
        upper[axis], lower[axis] = 1, 0
        coef[tuple(upper)] -= coef[tuple(lower)]
    return coef


def gait_axis_first(table: np.ndarray, parents: tuple[str, ...], gait: str, n_gaits: int):
    """Move the gait axis first, or add a broadcast gait axis if the node has none.

    Parameters
    ----------
    table : numpy.ndarray
        A table over ``parents`` (and possibly more axes after them).
    parents : tuple of str
        The node's parents, in the order of the table's first axes.
    gait : str
        The gait node's name.
    n_gaits : int

    Returns
    -------
    table : numpy.ndarray
        Shape (n_gaits, *the other parents' axes, ...).
    others : tuple of str
        The parents but the gait, in order.
    """
    if gait in parents:
        return np.moveaxis(table, parents.index(gait), 0), tuple(p for p in parents if p != gait)
    return np.broadcast_to(table, (n_gaits, *table.shape)), parents


def _on_axes(table: np.ndarray, own: tuple[str, ...], axes: tuple[str, ...]) -> np.ndarray:
    """Broadcast a (gait, *own) table onto (gait, *axes), with own a subset of axes."""
    order = sorted(range(len(own)), key=lambda k: axes.index(own[k]))
    table = np.transpose(table, (0, *(k + 1 for k in order)))
    shape = (table.shape[0], *(2 if a in own else 1 for a in axes))
    return np.broadcast_to(table.reshape(shape), (table.shape[0], *(2,) * len(axes)))


def _factor_index(terms: list[tuple[int, ...]], pad: int) -> np.ndarray:
    """Terms as rows of column indices, padded with the column that holds 1."""
    depth = max(1, max(len(t) for t in terms))
    return np.array([(*t, *(pad,) * (depth - len(t))) for t in terms], dtype=np.intp)


def _moment_coefficients(blocks, p_true, measured: tuple[str, ...], n_gaits: int):
    """Coefficients turning X monomials into every block's moments (eq. 5, per block).

    Returns (coefficients (gait, moment, monomial), monomials as tuples of X
    columns, first moment column of each block). A block's moments follow in
    bitmask order over its factors; mask 0 is the empty product, 1.
    """
    x_column = {x: j for j, x in enumerate(measured)}
    monomials: dict[tuple[int, ...], int] = {(): 0}
    segments, entries, start = [], [], 0
    for xs, ys in blocks:
        segments.append(start)
        for mask in range(1, 1 << len(ys)):
            subset = [y for k, y in enumerate(ys) if mask >> k & 1]
            coef = _mobius(np.prod([_on_axes(p_true[y][1], p_true[y][0], xs) for y in subset], axis=0))
            for bits in np.ndindex(*(2,) * len(xs)):
                term = tuple(x_column[x] for x, b in zip(xs, bits) if b)
                entries.append((monomials.setdefault(term, len(monomials)), start + mask, coef[(slice(None), *bits)]))
        start += 1 << len(ys)
    coefficients = np.zeros((n_gaits, start, len(monomials)))
    for monomial, column, values in entries:
        coefficients[:, column, monomial] += values
    coefficients[:, segments, 0] = 1.0
    return coefficients, list(monomials), segments


def _fall_terms(blocks, segments, fall_ys: tuple[str, ...], fall_table: np.ndarray, n_gaits: int):
    """Eq. 4 as weights on the Kronecker product of the blocks' moments.

    S = sum over sets T of Z's factor parents of d_T(a) * E[prod_T Y], and
    E[prod_T Y] is the product over blocks of the block's moment of T. Only
    blocks holding a parent of Z take part. Returns (moment slices, weights
    (gait, 1, term)).
    """
    fall_coef = _mobius(fall_table)
    used = [(ys, start) for (_, ys), start in zip(blocks, segments) if set(ys) & set(fall_ys)]
    # With no factor parent, S(a) is a constant: use block 0's empty product, 1.
    term_segments = [slice(start, start + (1 << len(ys))) for ys, start in used] or [slice(0, 1)]
    weights = []
    for masks in product(*(range(1 << len(ys)) for ys, _ in used)):
        chosen = {y for (ys, _), mask in zip(used, masks) for k, y in enumerate(ys) if mask >> k & 1}
        if chosen <= set(fall_ys):
            weights.append(fall_coef[(slice(None), *(int(y in chosen) for y in fall_ys))])
        else:
            weights.append(np.zeros(n_gaits))
    return term_segments, np.stack(weights, axis=1)[:, None, :]


def _available_cores() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


class CompiledEvaluator:
    """Falling Risk for every gait, from measurements, in vectorised numpy.

    Parameters
    ----------
    network : pgmpy.models.DiscreteBayesianNetwork
        A network checked against ``structure``.
    structure : NetworkStructure
    limits : GaitLimits
        x_max per gait and measured node; its gait order is the output order.
    """

    def __init__(self, network, structure: NetworkStructure, limits: GaitLimits):
        gaits = limits.gaits
        n_gaits, n_measured = len(gaits), len(structure.measured)
        states = node_states(structure, gaits)
        self.n_gaits = n_gaits
        self.n_measured = n_measured
        self._workspaces = threading.local()
        # eq. 2-3: Pr(X = 1) = erf(|x| * scale) with scale = 1 / (sqrt(2) sigma)
        self._scale = (np.sqrt(2.0) / limits.as_array())[:, :, None]

        p_true = {}  # factor -> (X parents, table over (gait, *X parents))
        for node in (*structure.factors, structure.fall):
            parents = structure.parents_of(node)
            table, others = gait_axis_first(
                conditional_true(network, node, parents, states), parents, structure.gait, n_gaits
            )
            p_true[node] = (others, table)

        blocks = [(xs, ys) for ys, xs in structure.factor_blocks()]  # (X nodes, factors) of each block
        self._moment_coefficients, monomials, segments = _moment_coefficients(
            blocks, p_true, structure.measured, n_gaits
        )
        factor_index = _factor_index(monomials, pad=n_measured)
        self._monomial_depth = factor_index.shape[1]
        self._monomial_gather = factor_index.T.ravel()
        column_of = {y: start + (1 << ys.index(y)) for (_, ys), start in zip(blocks, segments) for y in ys}
        self._factor_columns = np.array([column_of[y] for y in structure.factors])
        self._term_segments, self._term_coefficients = _fall_terms(
            blocks, segments, *p_true[structure.fall], n_gaits
        )

    def __getstate__(self) -> dict:
        """Picklable (for process pools and scikit-learn's joblib): the per-thread workspaces stay behind."""
        state = self.__dict__.copy()
        del state["_workspaces"]
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._workspaces = threading.local()

    def probabilities(self, x: np.ndarray) -> np.ndarray:
        """Eq. 2-3 for every gait: Pr(X = 1), (n_rows, n_measured) -> (n_rows, n_gaits, n_measured).

        Parameters
        ----------
        x : numpy.ndarray
            Finite readings x1..x6 in their units (m, m, rad, rad/s, rad, m), shape (n_rows, n_measured);
            one row may be given as a 1-D array.

        Returns
        -------
        numpy.ndarray
            Pr(X_j = 1), shape (n_rows, n_gaits, n_measured).
        """
        x = np.asarray(x, dtype=float).reshape(-1, self.n_measured)
        work = self._workspace(len(x))
        self._probabilities(x, work)
        return np.moveaxis(work.p_measured, -1, 0).copy()

    def risk(self, x: np.ndarray, threads: int | None = None) -> np.ndarray:
        """S(a) for rows of finite measurements: (n_rows, n_measured) -> (n_rows, n_gaits).

        A batch larger than :data:`CHUNK_ROWS` is cut into chunks, spread over
        ``threads`` threads (default: the cores this process may use); numpy
        releases the GIL in each step. Chunk boundaries do not depend on the
        thread count, so neither does the result.

        Parameters
        ----------
        x : numpy.ndarray
            Finite readings x1..x6 in their units (m, m, rad, rad/s, rad, m), shape (n_rows, n_measured);
            one row may be given as a 1-D array.
        threads : int, optional
            Threads for a batch of more than :data:`CHUNK_ROWS` rows; None uses every core this process may use.

        Returns
        -------
        numpy.ndarray
            S(a), shape (n_rows, n_gaits), in the gait order of the limits.
        """
        x = np.asarray(x, dtype=float).reshape(-1, self.n_measured)
        if len(x) <= CHUNK_ROWS:
            return self._evaluate(x).T.copy()
        out = np.empty((len(x), self.n_gaits))
        n_chunks = -(-len(x) // CHUNK_ROWS)
        threads = min(threads or _available_cores(), n_chunks)
        part = -(-n_chunks // threads) * CHUNK_ROWS
        with ThreadPoolExecutor(threads) as pool:
            parts = [pool.submit(self._risk_into, x[a : a + part], out[a : a + part]) for a in range(0, len(x), part)]
            for future in parts:
                future.result()
        return out

    def risk_from_probabilities(self, p: np.ndarray) -> np.ndarray:
        """S(a) from given Pr(X = 1) instead of readings (eq. 4-5 without eq. 2).

        Parameters
        ----------
        p : numpy.ndarray
            Pr(X_j = 1), shape (n_rows, n_gaits, n_measured).

        Returns
        -------
        numpy.ndarray
            S(a), shape (n_rows, n_gaits).
        """
        return self._risk(self._moments_from(p)).T.copy()

    def factor_probabilities(self, x: np.ndarray) -> np.ndarray:
        """Pr(Y_i = 1) per gait (eq. 5) for rows of finite measurements.

        Parameters
        ----------
        x : numpy.ndarray
            Readings, shape (n_rows, n_measured).

        Returns
        -------
        numpy.ndarray
            Pr(Y_i = 1), shape (n_rows, n_gaits, n_factors).
        """
        x = np.asarray(x, dtype=float).reshape(-1, self.n_measured)
        work = self._workspace(len(x))
        self._probabilities(x, work)
        self._moments(work)
        return self._factor_marginals(work)

    def factor_probabilities_from_probabilities(self, p: np.ndarray) -> np.ndarray:
        """Pr(Y_i = 1) per gait (eq. 5) from given Pr(X = 1) instead of readings.

        Parameters
        ----------
        p : numpy.ndarray
            Pr(X_j = 1), shape (n_rows, n_gaits, n_measured).

        Returns
        -------
        numpy.ndarray
            Pr(Y_i = 1), shape (n_rows, n_gaits, n_factors).
        """
        return self._factor_marginals(self._moments_from(p))

    def _moments_from(self, p: np.ndarray) -> "_Workspace":
        """This thread's workspace with the block moments of Pr(X = 1) ``p`` (n_rows, n_gaits, n_measured)."""
        p = np.asarray(p, dtype=float)
        work = self._workspace(len(p))
        work.p_measured[...] = np.moveaxis(p, 0, -1)
        self._moments(work)
        return work

    def _factor_marginals(self, work: "_Workspace") -> np.ndarray:
        """Pr(Y_i = 1) from the moments in ``work``: (n_rows, n_gaits, n_factors)."""
        return np.moveaxis(work.moments[:, self._factor_columns], -1, 0)

    def _risk_into(self, x: np.ndarray, out: np.ndarray) -> None:
        """Evaluate ``x`` chunk by chunk into ``out``."""
        for start in range(0, len(x), CHUNK_ROWS):
            chunk = x[start : start + CHUNK_ROWS]
            out[start : start + len(chunk)] = self._evaluate(chunk).T

    def _evaluate(self, x: np.ndarray) -> np.ndarray:
        """S for one chunk, (n_gaits, n_rows), a view into this thread's workspace."""
        work = self._workspace(len(x))
        self._probabilities(x, work)
        self._moments(work)
        return self._risk(work)

    def _workspace(self, n_rows: int) -> "_Workspace":
        """This thread's workspace for ``n_rows`` rows: a control loop allocates nothing."""
        work = getattr(self._workspaces, "last", None)
        if work is None or work.n_rows != n_rows:
            work = self._workspaces.last = _Workspace(self, n_rows)
        return work

    # Inside, arrays are laid out (gait, term, row): rows last, so that every
    # step is a long contiguous loop and the matrix products are true GEMMs.

    def _probabilities(self, x: np.ndarray, work: "_Workspace") -> None:
        """Eq. 2-3 into ``work.p``, whose last row stays 1 (the empty product)."""
        np.multiply(np.abs(x).T, self._scale, out=work.p_measured)
        erf(work.p_measured, out=work.p_measured)

    def _moments(self, work: "_Workspace") -> None:
        """Block moments (eq. 5): monomials from one gather, then one matrix product."""
        np.take(work.p, self._monomial_gather, axis=1, out=work.factors, mode="clip")
        first, *others = work.factor_parts
        for k, part in enumerate(others):
            np.multiply(first if k == 0 else work.monomials, part, out=work.monomials)
        np.matmul(self._moment_coefficients, work.monomials, out=work.moments)

    def _risk(self, work: "_Workspace") -> np.ndarray:
        """Eq. 4: the Kronecker product of the blocks' moments, weighted by d."""
        for terms, block, kron in work.kron_steps:
            np.multiply(terms, block, out=kron)
        np.matmul(self._term_coefficients, work.terms, out=work.risk)
        return work.risk[:, 0]


class _Workspace:
    """Every intermediate array (and view) of one evaluation of ``n_rows`` rows.

    Reused for every chunk and every call of the same size on a thread:
    allocating fresh temporaries cost as much as the arithmetic, and a
    control loop should not allocate.
    """

    def __init__(self, evaluator: CompiledEvaluator, n_rows: int):
        n_gaits = evaluator.n_gaits

        def array(n_terms: int) -> np.ndarray:
            return np.empty((n_gaits, n_terms, n_rows))

        depth = evaluator._monomial_depth
        n_monomials = evaluator._moment_coefficients.shape[2]
        self.n_rows = n_rows
        self.p = np.ones((n_gaits, evaluator.n_measured + 1, n_rows))
        self.p_measured = self.p[:, :-1]
        self.factors = array(depth * n_monomials)
        self.factor_parts = [self.factors[:, k * n_monomials : (k + 1) * n_monomials] for k in range(depth)]
        self.monomials = self.factor_parts[0] if depth == 1 else array(n_monomials)
        self.moments = array(evaluator._moment_coefficients.shape[1])
        self.kron_steps = []  # (terms so far, next block's moments, their Kronecker product)
        terms = self.moments[:, evaluator._term_segments[0]]
        for segment in evaluator._term_segments[1:]:
            size = segment.stop - segment.start
            kron = array(terms.shape[1] * size)
            self.kron_steps.append(
                (terms[:, :, None], self.moments[:, None, segment],
                 kron.reshape(n_gaits, terms.shape[1], size, n_rows))
            )
            terms = kron
        self.terms = terms
        self.risk = array(1)
