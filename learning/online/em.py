"""Stepwise EM of the factor and fall CPTs from what a running robot observes: its readings and its falls.

Online the factors Y are latent (the simulator's labels are ground truth the
robot does not have) and the measured nodes X are read through eq. 2, as
in :mod:`learning.em`. Each batch of labelled rows takes one E-step, the
exact posterior of :class:`learning.em.SoftEvidenceEM` under the current
tables, and its expected counts are added to :class:`StreamingCounts`; the
tables are then the counts plus the prior. This is stepwise EM (Cappé and
Moulines 2009; Liang and Klein 2009) in count form: the normalised
statistics move towards the batch's by a step of m / (m + lambda**m N),
for m new rows and N rows counted before, so the step shrinks as 1 / N
when nothing is forgotten and stays near 1 - lambda**m when lambda < 1.

The prior is the start model's own counts, the Dirichlet posterior of its
training (:attr:`~falling_risk.FallingRiskModel.cpt_counts`), where it has
them: a table column seen in few training rows then moves with few new ones,
one seen in thousands holds. A start without counts (the hand-set model)
weighs its tables as ``prior_rows`` rows in every parent configuration. The
prior anchors what each factor means (with Y latent, swapping a factor's two
states fits the falls equally well, :mod:`learning.em`), and it is never
forgotten.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from falling_risk.model import FallingRiskModel
from learning.cpt import conditional
from learning.em import _EStep
from learning.online.counts import StreamingCounts

#: The weight [rows per parent configuration] of a start model's tables that has no counts of its own.
PRIOR_ROWS = 100.0


class OnlineEM:
    """Update a model's factor and fall CPTs batch by batch from rows of (readings, gait, Z).

    Parameters
    ----------
    start : FallingRiskModel
        The model to start from (offline-learned or hand-set); it gives the
        structure, the x_max table and the prior.
    prior_rows : float, optional
        The start model's weight: its tables count as this many rows in every parent configuration. None (the
        default): its own :attr:`~falling_risk.FallingRiskModel.cpt_counts`, or :data:`PRIOR_ROWS` rows
        where it has none.
    forgetting : float, default 1.0
        lambda of :class:`StreamingCounts`, per row.
    chunk_rows : int, default 1024
        Rows per block of the E-step.

    Attributes
    ----------
    start : FallingRiskModel
        The model the counts started from; every model of the counts takes its x_max table and its
        :attr:`~falling_risk.FallingRiskModel.meaning`.
    counts : StreamingCounts
        The expected counts so far, over the start model's prior.
    log_likelihood : list of float
        Per batch, the mean log Pr(Z | x, gait) per row under the tables before that batch was
        counted: a prequential score (each batch is predicted before it is learned from).

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> from falling_risk import paper_model
    >>> learner = OnlineEM(paper_model(), prior_rows=10.0)
    >>> x = np.full((50, 6), 0.06)  # every reading past x_max
    >>> rows = pd.DataFrame(x, columns=[f"X{i}" for i in range(1, 7)]).assign(gait="biped", Z=0)
    >>> before = learner.model.risk(x[0])["biped"]
    >>> learner.step(rows)  # 50 rows with large readings and no fall
    >>> bool(learner.model.risk(x[0])["biped"] < before)
    True
    """

    def __init__(self, start: FallingRiskModel, prior_rows: float | None = None, forgetting: float = 1.0,
                 chunk_rows: int = 1024):
        if prior_rows is not None and not (isinstance(prior_rows, (int, float)) and np.isfinite(prior_rows)
                                           and prior_rows > 0):
            raise ValueError(f"prior_rows: a positive number or None (the start's own counts), got {prior_rows!r}")
        structure, limits = start.structure, start.limits
        self._e_step = _EStep(structure, limits, int(chunk_rows))
        self._tables = self._e_step.tables(start)  # the E-step's tables until the first step
        if prior_rows is None and start.cpt_counts is not None:
            prior = dict(start.cpt_counts)
        else:
            prior = {node: (prior_rows or PRIOR_ROWS) * table for node, table in self._tables.items()}
        self.counts = StreamingCounts(structure, limits.gaits, prior=prior, forgetting=forgetting)
        self.start = start
        self.log_likelihood: list[float] = []
        # the start itself where its counts are the prior; else built from the prior, which gives it counts
        self._model: FallingRiskModel | None = start if prior_rows is None and start.cpt_counts is not None else None

    @classmethod
    def resume(cls, counts: StreamingCounts, start: FallingRiskModel, log_likelihood=(),
               chunk_rows: int = 1024) -> OnlineEM:
        """The learner whose counts (over their prior) are ``counts``: to go on from a checkpoint.

        Parameters
        ----------
        counts : StreamingCounts
            As :func:`learning.online.checkpoint.load_checkpoint` read them.
        start : FallingRiskModel
            The model the counts started from: its x_max table and its meaning.
        log_likelihood : sequence of float
            The batches' prequential scores so far.
        chunk_rows : int
            Rows per block of the E-step.

        Returns
        -------
        OnlineEM
            Its next step is the one the learner that saved ``counts`` would have taken.
        """
        learner = cls.__new__(cls)
        learner._e_step = _EStep(counts.structure, start.limits, int(chunk_rows))
        learner._tables = {node: conditional(counts.counts[node] + counts.prior[node]) for node in counts.fitted}
        learner.counts, learner.start = counts, start
        learner.log_likelihood = [float(v) for v in log_likelihood]
        learner._model = None
        return learner

    @property
    def model(self) -> FallingRiskModel:
        """The model of the tables now (built on first use after a step)."""
        if self._model is None:
            self._model = self.counts.model(self.start.limits, meaning=self.start.meaning)
        return self._model

    def step(self, rows: pd.DataFrame) -> None:
        """One E-step on ``rows`` (in the order they arrived) and the counts updated with it.

        Parameters
        ----------
        rows : pandas.DataFrame
            The measured nodes' raw readings, ``gait`` and ``Z`` (0/1), as the training table
            (:mod:`learning.base`); no factor columns.

        Raises
        ------
        InvalidTrainingDataError
            A reading that is NaN or infinite, an unknown gait, or a Z that is not 0/1 (named); nothing is
            counted then.
        """
        data = self._e_step.encode(rows.drop(columns=list(self.counts.structure.factors), errors="ignore"))
        n_rows = data["n_rows"]
        if n_rows == 0:
            return
        weights = self.counts.row_weights(n_rows) if self.counts.forgetting < 1.0 else None
        expected, log_likelihood = self._e_step.expected_counts(data, self._tables, weights)
        self.counts.add_expected(expected, n_rows)
        self.log_likelihood.append(log_likelihood / n_rows)
        self._tables = {node: conditional(self.counts.counts[node] + self.counts.prior[node])
                        for node in self.counts.fitted}
        self._model = None
