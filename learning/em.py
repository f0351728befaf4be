"""CPTs from raw measurements by expectation-maximisation, the X evidence as the core reads it.

The core never observes the measured nodes X: eq. 2-3 turn a reading x_i
into Pr(X_i = 1), the root's marginal, and the network does the rest. A
training row is read the same way here: its x gives every X a prior
(:func:`falling_risk.evidence.probability_true` with the sigma of the row's
gait), its gait and Z are observed, and Y1..Y3 are observed where the
simulator labels them or latent where it does not. So X (and an unlabelled
Y) are hidden variables, and the CPTs of the factors and the fall node are
fitted by EM: the E-step is exact (given x, the factors fall into groups
that share no measured parent; each group's X are summed out on its own,
and only the factors' joint states, 2**3 in the paper's network, meet in
Z), the M-step adds the Dirichlet prior of :class:`learning.cpt.CPTEstimator`
to the expected counts. The likelihood of a row is the core's own
Pr(Z | x, gait) (times Pr(Y | x) when Y is labelled), so what EM maximises is
what the model reports: Falling Risk.

Discretising x (X_i = 1 when ``|x_i|`` is over some threshold) would make the
data complete and the fit a single count, but it would fit a different
model from the one the core evaluates, which feeds it probabilities.

With Y latent the factors' CPTs are not identifiable from (x, gait, Z)
alone, only Pr(Z | x, gait) is: a model whose factor Y1 has its two states
swapped (its CPT turned over, Z's table flipped along the Y1 axis) gives
every row the same likelihood, to 1e-16 (docs/learning.md, "EM with the
evidence as the core reads it"). EM then keeps whatever meaning the start
model gives the factors, which is why it starts from a fit on labelled
rows, or from the hand-set model.
"""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd

from falling_risk.evidence import probability_true
from falling_risk.limits import GaitLimits
from falling_risk.model import FallingRiskModel
from falling_risk.network import conditional_true, node_states
from falling_risk.structure import NetworkStructure
from learning.base import InvalidTrainingDataError, NetworkEstimator, checked_readings
from learning.cpt import conditional, encode_rows, prior_counts


class SoftEvidenceEM(NetworkEstimator):
    """Fit the factor and fall CPTs of a structure to rows of (x, gait, Z[, Y]) by EM.

    Parameters
    ----------
    start : FallingRiskModel
        The model EM starts from; it also gives the structure and the x_max
        table (the sigma of eq. 3 per gait).
    prior, equivalent_sample_size, pseudo_counts
        The Dirichlet prior of the M-step (see :class:`learning.cpt.CPTEstimator`).
    max_iterations : int, default 50
        Upper bound on EM iterations.
    tolerance : float, default 1e-6
        Stop once the mean log-likelihood per row gains less than this.
    chunk_rows : int, default 1024
        Rows per E-step block (memory: rows x configurations x 8 bytes).

    Attributes
    ----------
    model_ : FallingRiskModel
        The fitted model. Its :attr:`~falling_risk.FallingRiskModel.cpt_counts` are the Dirichlet posterior
        its tables came from: the prior plus the expected counts of the rows under the tables before
        (None when EM ran no iteration and the tables are the start's).
    log_likelihood_ : list of float
        Mean log-likelihood per row of each model EM went through, the start first.
    n_iterations_ : int
        The EM iterations run.

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> from falling_risk import paper_model
    >>> rng = np.random.default_rng(0)
    >>> x = np.abs(rng.normal(0.0, 0.03, (200, 6)))
    >>> rows = pd.DataFrame(x, columns=[f"X{i}" for i in range(1, 7)]).assign(
    ...     gait="biped", Z=(x[:, 0] > 0.04).astype(int))
    >>> em = SoftEvidenceEM(paper_model(), max_iterations=5).fit(rows)
    >>> em.log_likelihood_[-1] > em.log_likelihood_[0]
    True
    >>> em.predict_proba(rows[:2]).shape  # [Pr(no fall), Pr(fall)] per row
    (2, 2)
    """

    def __init__(self, start: FallingRiskModel, *, prior: str = "bdeu", equivalent_sample_size=5.0,
                 pseudo_counts=None, max_iterations: int = 50, tolerance: float = 1e-6, chunk_rows: int = 1024):
        self.start = start
        self.prior = prior
        self.equivalent_sample_size = equivalent_sample_size
        self.pseudo_counts = pseudo_counts
        self.max_iterations = max_iterations
        self.tolerance = tolerance
        self.chunk_rows = chunk_rows

    def fit(self, rows: pd.DataFrame) -> SoftEvidenceEM:
        """Run EM on ``rows``: the measured nodes' raw readings, ``gait``, Z, and optionally every factor.

        Parameters
        ----------
        rows : pandas.DataFrame
            The training table (:mod:`learning.base`). Rows must be complete:
            a reading that is NaN or infinite, a gait the model does not
            know, or a Z that is not 0/1 raises
            :class:`~learning.base.InvalidTrainingDataError` naming the
            column. A factor with a column is labelled, one without is latent.

        Returns
        -------
        SoftEvidenceEM
            The estimator itself.
        """
        if not (isinstance(self.max_iterations, int) and self.max_iterations >= 0):
            raise ValueError(f"max_iterations: a non-negative integer, got {self.max_iterations!r}")
        structure, limits = self.start.structure, self.start.limits
        e_step = _EStep(structure, limits, int(self.chunk_rows))
        prior = prior_counts(structure, e_step.states, self.prior, self.equivalent_sample_size, self.pseudo_counts)
        data = e_step.encode(rows)
        tables = e_step.tables(self.start)
        self.log_likelihood_ = []
        posterior = None  # the Dirichlet posterior the tables came from: none while they are the start's
        for iteration in range(self.max_iterations + 1):
            counts, log_likelihood = e_step.expected_counts(data, tables)
            self.log_likelihood_.append(log_likelihood / data["n_rows"])
            converged = iteration > 0 and self.log_likelihood_[-1] - self.log_likelihood_[-2] < float(self.tolerance)
            if converged or iteration == self.max_iterations:
                break
            posterior = {node: counts[node] + prior[node] for node in e_step.fitted}
            tables = {node: conditional(posterior[node]) for node in e_step.fitted}
        self.n_iterations_ = iteration
        self.model_ = FallingRiskModel.from_tables(
            structure, limits, {node: tables[node][..., 1] for node in e_step.fitted}, cpt_source="learned",
            cpt_counts=posterior)
        return self

    def score_samples(self, rows: pd.DataFrame) -> np.ndarray:
        """log Pr(Z, Y | x, gait) of every row under ``model_``, by the E-step's own sums.

        With the factors left out of ``rows`` and Z = 1 everywhere, its
        exponential is the Falling Risk of each row's gait.

        Parameters
        ----------
        rows : pandas.DataFrame
            As for :meth:`fit`: readings, ``gait``, Z, and any of the factors (the others latent).

        Returns
        -------
        ndarray of shape (n_rows,)
        """
        e_step, data, tables = self._scored(rows)
        return np.concatenate([np.log(likelihood) for likelihood in e_step.likelihoods(data, tables)])

    def score(self, rows: pd.DataFrame) -> float:
        """Mean log Pr(Z, Y | x, gait) per row under ``model_``: what EM maximises.

        On held-out rows this is what the training pipeline compares
        structures by (:mod:`learning.pipeline`).

        Parameters
        ----------
        rows : pandas.DataFrame
            As for :meth:`fit`.

        Returns
        -------
        float
        """
        e_step, data, tables = self._scored(rows)
        return sum(float(np.log(likelihood).sum()) for likelihood in e_step.likelihoods(data, tables)) / data["n_rows"]

    def _scored(self, rows: pd.DataFrame):
        e_step = _EStep(self.model_.structure, self.model_.limits, int(self.chunk_rows))
        return e_step, e_step.encode(rows), e_step.tables(self.model_)


class _EStep:
    """The E-step of one structure and x_max table: rows encoded, the exact posterior, the expected counts."""

    def __init__(self, structure: NetworkStructure, limits: GaitLimits, chunk_rows: int):
        self.structure, self.limits, self.chunk_rows = structure, limits, chunk_rows
        self.states = node_states(structure, limits.gaits)
        self.fitted = (*structure.factors, structure.fall)
        self.groups = structure.factor_blocks()  # fixed by the structure: found once, used in every block of rows

    # --- data ----------------------------------------------------------------------------------
    def encode(self, rows: pd.DataFrame) -> dict:
        x = checked_readings(rows, self.structure.measured)
        labelled = [y for y in self.structure.factors if y in rows.columns]
        codes = encode_rows(rows, {node: self.states[node] for node in ("gait", "Z", *labelled)})
        gait = codes["gait"].astype(np.intp)
        sigma = self.limits.as_array()[gait] / 2  # eq. 3, for each row's gait
        return {"p": probability_true(x, sigma), "gait": gait, "Z": codes["Z"].astype(np.intp),
                "Y": {y: codes[y].astype(np.intp) for y in labelled}, "n_rows": len(rows)}

    def tables(self, model: FallingRiskModel) -> dict[str, np.ndarray]:
        """Pr(node | parents) with the node's own two states last, for every fitted node."""
        tables = {}
        for node in self.fitted:
            p_true = conditional_true(model.network, node, self.structure.parents_of(node), self.states)
            tables[node] = np.stack([1.0 - p_true, p_true], axis=-1)
        return tables

    # --- E-step --------------------------------------------------------------------------------
    def posterior(self, data: dict, tables: dict, rows: slice):
        """For a block of rows: the likelihood of each row, and per fitted node the posterior mass over its
        family's states as (flat family index, weight) arrays, for the expected counts."""
        factors, fall = self.structure.factors, self.structure.fall
        p, gait, z = data["p"][rows], data["gait"][rows], data["Z"][rows]
        n = len(gait)
        y_config = _configurations(len(factors))  # the factors' joint states, in factor order
        weight = np.ones((n, len(y_config)))
        groups = []
        for block, xs in self.groups:
            u_config, b_config = _configurations(len(xs)), _configurations(len(block))
            prior = np.ones((n, len(u_config)))
            for i, node in enumerate(xs):
                column = p[:, self.structure.measured.index(node), None]
                prior *= np.where(u_config[:, i] == 1, column, 1.0 - column)
            value = {"gait": gait[:, None, None],
                     **{node: u_config[None, :, i, None] for i, node in enumerate(xs)},
                     **{node: b_config[None, None, :, i] for i, node in enumerate(block)}}
            per_gait = {**value, "gait": np.arange(len(self.states["gait"]))[:, None, None]}
            product = np.ones((len(self.states["gait"]), len(u_config), len(b_config)))  # the block's CPTs, per gait
            for factor in block:
                product = product * tables[factor][tuple(per_gait[q] for q in (*self.structure.parents_of(factor),
                                                                                factor))]
            joint = prior[:, :, None] * product[gait]
            marginal = joint.sum(axis=1)  # Pr(block's factors | x): (rows, block states)
            code = _state_code(y_config[:, [factors.index(f) for f in block]])
            weight *= marginal[:, code]
            groups.append((block, value, joint, marginal, code))
        value_z = {"gait": gait[:, None], fall: z[:, None], **{f: y_config[None, :, i] for i, f in enumerate(factors)}}
        weight *= tables[fall][tuple(value_z[q] for q in (*self.structure.parents_of(fall), fall))]
        for factor, labels in data["Y"].items():
            weight *= y_config[None, :, factors.index(factor)] == labels[rows, None]
        likelihood = weight.sum(axis=1)
        if not (likelihood > 0).all():
            row = rows.start + int(np.flatnonzero(likelihood <= 0)[0])
            raise InvalidTrainingDataError(f"row {row}: impossible under the model EM went from "
                                           "(a CPT entry of 0 where the row needs one); start from a smoothed fit")
        posterior = weight / likelihood[:, None]
        masses = {fall: (value_z, posterior)}
        for block, value, joint, marginal, code in groups:
            share = posterior @ (code[:, None] == np.arange(marginal.shape[1])[None, :])  # Pr(block states | all)
            mass = joint * np.divide(share, marginal, out=np.zeros_like(share), where=marginal > 0)[:, None, :]
            for factor in block:
                masses[factor] = (value, mass)
        return likelihood, masses

    def _chunks(self, data: dict):
        """Slices of at most ``chunk_rows`` rows, in order."""
        return (slice(start, start + self.chunk_rows) for start in range(0, data["n_rows"], self.chunk_rows))

    def likelihoods(self, data: dict, tables: dict):
        """The likelihood of every row, block by block of rows."""
        for rows in self._chunks(data):
            yield self.posterior(data, tables, rows)[0]

    def expected_counts(self, data: dict, tables: dict, weights: np.ndarray | None = None):
        """The expected counts of every fitted node's family (each row weighted by ``weights``, 1 by default),
        and the log-likelihood of all rows.

        A family's states are set per row only by the row's gait and Z (the rest of the posterior's axes
        run over the same states in every row), so the rows' masses are first summed per (gait, Z), in one
        pass, and only those sums are scattered into the table."""
        counts = {node: np.zeros(tables[node].shape) for node in self.fitted}
        log_likelihood = 0.0
        for rows in self._chunks(data):
            likelihood, masses = self.posterior(data, tables, rows)
            log_likelihood += float(np.log(likelihood).sum())
            for node, (value, mass) in masses.items():
                family = (*self.structure.parents_of(node), node)
                per_row = [v for v in family if np.shape(value[v])[0] != 1]  # the gait, Z
                sizes = tuple(len(self.states[v]) for v in per_row)
                key = np.zeros(len(mass), dtype=np.intp)
                for v, size in zip(per_row, sizes):
                    key = key * size + value[v].reshape(-1)
                share = np.zeros((len(mass), int(np.prod(sizes))))
                share[np.arange(len(mass)), key] = 1.0 if weights is None else weights[rows]
                # (gait, Z) -> the summed masses; einsum's own loop: a BLAS product's threads stall on a busy machine
                summed = np.einsum("nk,nj->kj", share, mass.reshape(len(mass), -1))
                for k, codes in enumerate(np.ndindex(*sizes)):
                    fixed = dict(zip(per_row, codes))
                    index = np.ravel_multi_index(
                        tuple(np.broadcast_to(fixed[v] if v in fixed else value[v][0], mass.shape[1:]) for v in family),
                        counts[node].shape)
                    counts[node] += np.bincount(index.ravel(), weights=summed[k],
                                                minlength=counts[node].size).reshape(counts[node].shape)
        return counts, log_likelihood


def _configurations(n_nodes: int) -> np.ndarray:
    """Every 0/1 assignment of ``n_nodes`` nodes, the last varying fastest: shape (2**n_nodes, n_nodes)."""
    return np.array(list(itertools.product((0, 1), repeat=n_nodes)), dtype=np.intp).reshape(2**n_nodes, n_nodes)


def _state_code(assignments: np.ndarray) -> np.ndarray:
    """Row index in :func:`_configurations` of each 0/1 assignment (the last node varying fastest)."""
    return assignments @ (2 ** np.arange(assignments.shape[1])[::-1])
