"""How sure the Falling Risk is: the posterior of S(a) under the Dirichlet posterior of its CPTs.

A model learned from counts keeps, per table column, the Dirichlet (for a
binary node, Beta) posterior of its CPT (:attr:`FallingRiskModel.cpt_counts`).
S(a) is then a random variable; its mean is the model's S(a), exactly,
because for fixed X every term of eq. 4-5 is a product of entries of
distinct tables, whose columns are independent a posteriori. Its spread is
what this module computes.

Method
------
Monte Carlo over :data:`DRAWS` joint draws of every table, fixed per model
(seeded), so that an interval is a deterministic function of the reading.
The draws are folded once into S_d(a | x), the risk of draw d at each hard
configuration x of the measured nodes that some factor reads; a reading's
soft evidence p = Pr(X = 1) then weighs those configurations, and S_d(a) for
every draw is one matrix product (eq. 4-5 are linear in those weights). A
q-quantile of 1000 draws has a standard error of sqrt(q (1 - q) / 1000) in
probability, 0.007 at q = 0.05: a 90 % interval holds 90 +- 1.4 % (2 sd) of
the posterior. The cost grows as 2^u in the u measured nodes the factors read
(u = 6 for the shipped model).

With latent factors (EM) the stored counts are expected counts; their
Dirichlet is the usual approximation of the true posterior, which is not one.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product
from typing import Mapping

import numpy as np

from falling_risk.compiled import gait_axis_first
from falling_risk.structure import NetworkStructure

#: Joint posterior draws of the CPTs behind an interval.
DRAWS = 1000


@dataclass(frozen=True)
class RiskInterval:
    """A credible interval of S(a) per gait, for one reading or a batch (arrays of shape (..., n_gaits)).

    Attributes
    ----------
    mean : numpy.ndarray
        The model's S(a), the posterior mean.
    low, high : numpy.ndarray
        The central credible interval at ``level``: the (1 - level) / 2 and (1 + level) / 2 quantiles.
    level : float
    column_counts : dict of str to numpy.ndarray
        Per factor and the fall node, the posterior count (rows seen plus the prior's pseudo-rows) of the
        table column the reading most likely falls in: each X read as its more likely state, each Y as its more
        likely state given those.
    """

    mean: np.ndarray
    low: np.ndarray
    high: np.ndarray
    level: float
    column_counts: dict[str, np.ndarray]


def counts_cpt(counts: np.ndarray) -> np.ndarray:
    """Pr(node = 1 | column) of counts shaped ``(*columns, 2)``: each column normalised, one without counts 1/2.

    Parameters
    ----------
    counts : numpy.ndarray

    Returns
    -------
    numpy.ndarray
        Shape ``columns``.

    Examples
    --------
    >>> counts_cpt(np.array([[3.0, 1.0], [0.0, 0.0]])).tolist()
    [0.25, 0.5]
    """
    totals = counts.sum(axis=-1)
    return np.divide(counts[..., 1], totals, out=np.full(totals.shape, 0.5), where=totals > 0)


def beta_draws(counts: np.ndarray, n_draws: int, rng: np.random.Generator) -> np.ndarray:
    """Draws of Pr(node = 1 | column) from each column's Beta posterior, ``(n_draws, *columns)``.

    A column without counts (never seen, no prior) is drawn uniform on [0, 1]; one whose count of a state is 0
    stays at that end.

    Parameters
    ----------
    counts : numpy.ndarray
        Counts shaped ``(*columns, 2)``, the node's states last.
    n_draws : int
    rng : numpy.random.Generator

    Returns
    -------
    numpy.ndarray

    Examples
    --------
    >>> draws = beta_draws(np.array([[90.0, 10.0], [0.0, 0.0]]), 4000, np.random.default_rng(0))
    >>> draws.shape, round(float(draws[:, 0].mean()), 2), round(float(draws[:, 1].mean()), 1)
    ((4000, 2), 0.1, 0.5)
    """
    counts = np.where(counts.sum(axis=-1, keepdims=True) > 0, counts, 1.0)
    true = rng.standard_gamma(counts[..., 1], size=(n_draws, *counts.shape[:-1]))
    false = rng.standard_gamma(counts[..., 0], size=(n_draws, *counts.shape[:-1]))
    total = true + false
    mean = counts[..., 1] / counts.sum(axis=-1)
    return np.divide(true, total, out=np.broadcast_to(mean, total.shape).copy(), where=total > 0)


class RiskPosterior:
    """The posterior of S(a) for one model's counts: intervals, quantiles and draws from Pr(X = 1).

    Parameters
    ----------
    structure : NetworkStructure
    gaits : tuple of str
        The gait states, in the counts' order.
    counts : mapping of str to numpy.ndarray
        :attr:`FallingRiskModel.cpt_counts`.
    n_draws : int
        Joint draws of the tables (:data:`DRAWS`).
    seed : int
        Seed of the draws: the same model gives the same intervals.
    """

    def __init__(self, structure: NetworkStructure, gaits: tuple[str, ...], counts: Mapping[str, np.ndarray],
                 n_draws: int = DRAWS, seed: int = 0):
        rng = np.random.default_rng(seed)
        n_gaits = len(gaits)
        read = [x for x in structure.measured if any(x in structure.parents_of(y) for y in structure.factors)]
        self._read = np.array([structure.measured.index(x) for x in read], dtype=np.intp)
        self._configs = np.array(list(product((0, 1), repeat=len(read))), dtype=bool).reshape(2 ** len(read), len(read))
        self._structure = structure
        self._column_totals, self._cpt = {}, {}
        factor_true = {}  # factor -> (draws, gait, configuration)
        for y in structure.factors:
            factor_true[y] = self._at_configurations(self._tables(y, counts[y], n_draws, rng, n_gaits), y, read)
        fall_parents = [y for y in structure.parents_of(structure.fall) if y != structure.gait]
        fall_true = self._tables(structure.fall, counts[structure.fall], n_draws, rng, n_gaits)
        hard = np.zeros((n_draws, n_gaits, len(self._configs)))
        for states in product((0, 1), repeat=len(fall_parents)):
            term = fall_true[(slice(None), slice(None), *states)][..., None]
            for y, state in zip(fall_parents, states):
                term = term * (factor_true[y] if state else 1.0 - factor_true[y])
            hard += term
        self._hard = np.ascontiguousarray(hard.transpose(1, 2, 0))  # (gait, configuration, draw): draws last

    def _tables(self, node: str, counts: np.ndarray, n_draws: int, rng: np.random.Generator,
                n_gaits: int) -> np.ndarray:
        """Draws of ``node``'s table as (draw, gait, *other parents); keeps its column totals and CPT, gait first."""
        parents, gait = self._structure.parents_of(node), self._structure.gait
        self._column_totals[node] = gait_axis_first(counts.sum(axis=-1), parents, gait, n_gaits)[0]
        self._cpt[node] = gait_axis_first(counts_cpt(counts), parents, gait, n_gaits)[0]
        draws = np.moveaxis(beta_draws(counts, n_draws, rng), 0, -1)  # draws last, to move the gait first
        return np.moveaxis(gait_axis_first(draws, parents, gait, n_gaits)[0], -1, 0)

    def _at_configurations(self, draws: np.ndarray, node: str, read: list[str]) -> np.ndarray:
        """A factor's drawn Pr(Y = 1) at every configuration of the read nodes: (draw, gait, configuration)."""
        xs = [p for p in self._structure.parents_of(node) if p != self._structure.gait]
        index = tuple(self._configs[:, read.index(x)].astype(np.intp) for x in xs)
        values = draws[(slice(None), slice(None), *index)]
        return np.broadcast_to(values if xs else values[..., None], (*draws.shape[:2], len(self._configs)))

    def _weights(self, p: np.ndarray) -> np.ndarray:
        """Pr(configuration) of each read node's hard state, from Pr(X = 1): (n_gaits, n_rows, configurations)."""
        p_read = np.asarray(p, dtype=float).transpose(1, 0, 2)[:, :, None, self._read]
        return np.where(self._configs, p_read, 1.0 - p_read).prod(axis=-1)

    def _draws(self, p: np.ndarray) -> np.ndarray:
        """S_d(a) of every draw, (n_gaits, n_rows, draws), contiguous: one batched matrix product."""
        return np.matmul(self._weights(p), self._hard)

    def draws(self, p: np.ndarray) -> np.ndarray:
        """S_d(a) of every draw, from Pr(X = 1) of shape (n_rows, n_gaits, n_measured): (n_rows, n_gaits, draws).

        Parameters
        ----------
        p : numpy.ndarray
            Pr(X_j = 1), as :meth:`FallingRiskModel.evidence` gives it.

        Returns
        -------
        numpy.ndarray
        """
        return self._draws(p).transpose(1, 0, 2)

    def quantiles(self, p: np.ndarray, q) -> np.ndarray:
        """Posterior quantiles ``q`` of S(a) from Pr(X = 1): (len(q), n_rows, n_gaits).

        Parameters
        ----------
        p : numpy.ndarray
            Pr(X_j = 1), shape (n_rows, n_gaits, n_measured).
        q : sequence of float
            Quantiles in [0, 1].

        Returns
        -------
        numpy.ndarray
        """
        return draw_quantiles(self._draws(p), q).swapaxes(1, 2)

    def column_counts(self, p: np.ndarray) -> dict[str, np.ndarray]:
        """:attr:`RiskInterval.column_counts` from Pr(X = 1): per node, (n_rows, n_gaits).

        Parameters
        ----------
        p : numpy.ndarray
            Pr(X_j = 1), shape (n_rows, n_gaits, n_measured).

        Returns
        -------
        dict of str to numpy.ndarray
        """
        structure, measured = self._structure, self._structure.measured
        hard = (np.asarray(p) >= 0.5).astype(np.intp)  # (n_rows, n_gaits, n_measured)
        gait = np.arange(hard.shape[1])[None, :]
        states, out = {}, {}
        for node in (*structure.factors, structure.fall):
            parents = [q for q in structure.parents_of(node) if q != structure.gait]
            index = (gait, *(hard[:, :, measured.index(q)] if q in measured else states[q] for q in parents))
            out[node] = np.broadcast_to(self._column_totals[node][index], hard.shape[:2]).copy()
            if node != structure.fall:
                states[node] = (self._cpt[node][index] >= 0.5).astype(np.intp)
        return out


def draw_quantiles(draws: np.ndarray, q) -> np.ndarray:
    """Quantiles ``q`` over the last axis, as :func:`numpy.quantile`'s default (linear) method, from one sort.

    Parameters
    ----------
    draws : numpy.ndarray
        Shape (..., n_draws).
    q : sequence of float
        Quantiles in [0, 1].

    Returns
    -------
    numpy.ndarray
        Shape (len(q), ...).

    Examples
    --------
    >>> values = np.random.default_rng(0).random((3, 101))
    >>> bool(np.allclose(draw_quantiles(values, [0.05, 0.95]), np.quantile(values, [0.05, 0.95], axis=-1)))
    True
    """
    ordered = np.sort(draws, axis=-1)
    position = (ordered.shape[-1] - 1) * np.asarray(q, dtype=float)
    below = np.floor(position).astype(np.intp)
    above = np.minimum(below + 1, ordered.shape[-1] - 1)
    weight = position - below
    values = ordered[..., below] * (1.0 - weight) + ordered[..., above] * weight
    return np.moveaxis(values, -1, 0)
