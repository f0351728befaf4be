"""Baselines for the online learner: other learners on the same stream, scored the same way, prequentially.

A stream is the labelled rows of online-learning runs in the order they were
labelled (``stream.parquet`` of :mod:`learning.online.runs`). Each learner
predicts a batch before it learns from it (test, then train), batch by batch,
in the same batches as :class:`~learning.online.em.OnlineEM` learned them in the runs:

* :class:`PgmpyFitUpdate`: pgmpy's ``DiscreteBayesianNetwork.fit_update``,
  the library's online update. It needs complete rows, and online the
  factors are latent, so its network is the fall node with every measured
  node (read as its most probable state under eq. 2) and the gait as
  parents; the first batch is fitted with BDeu (equivalent sample size 5).
* :class:`OnlineLogistic`: logistic regression by stochastic gradient
  (scikit-learn's ``SGDClassifier(loss="log_loss").partial_fit``) on each
  reading over its gait's x_max and a one-hot gait.

Before its first batch each predicts 1/2.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from pgmpy.models import DiscreteBayesianNetwork
from pgmpy.parameter_estimator import DiscreteBayesianEstimator
from sklearn.linear_model import SGDClassifier

from falling_risk.limits import GaitLimits
from falling_risk.network import conditional_true
from learning.base import checked_readings, most_probable_states


class PgmpyFitUpdate:
    """Z with every measured node and the gait as parents, updated by pgmpy's ``fit_update``.

    Parameters
    ----------
    limits : GaitLimits
        The measured nodes, the gaits and their x_max (eq. 2 reads each reading as a state).
    """

    def __init__(self, limits: GaitLimits):
        self.limits = limits
        self.parents = (*limits.nodes, "gait")
        self.states = {**{node: ("0", "1") for node in (*limits.nodes, "Z")}, "gait": tuple(limits.gaits)}
        self.network: DiscreteBayesianNetwork | None = None
        self.n_rows = 0

    def _complete(self, rows: pd.DataFrame) -> pd.DataFrame:
        table = most_probable_states(rows[[*self.limits.nodes, "gait"]], self.limits)
        return table.assign(Z=rows["Z"].to_numpy(dtype=int), gait=rows["gait"].astype(str))

    def predict(self, rows: pd.DataFrame) -> np.ndarray:
        """Pr(Z = 1) of each row: the fall node's column of its states (1/2 before the first batch).

        Parameters
        ----------
        rows : pandas.DataFrame
            The measured nodes' readings and ``gait``.

        Returns
        -------
        numpy.ndarray
        """
        if self.network is None:
            return np.full(len(rows), 0.5)
        table = conditional_true(self.network, "Z", self.parents, self.states)
        complete = self._complete(rows)
        index = tuple(complete[p].to_numpy() if p != "gait" else
                      np.array([self.limits.gaits.index(g) for g in complete["gait"]]) for p in self.parents)
        return table[index]

    def learn(self, rows: pd.DataFrame) -> None:
        """Fit the first batch (BDeu), then ``fit_update`` every later one with the rows seen so far as weight.

        Parameters
        ----------
        rows : pandas.DataFrame
            The measured nodes' readings, ``gait`` and ``Z``.
        """
        complete = self._complete(rows)
        if self.network is None:
            names = {n: [0, 1] for n in (*self.limits.nodes, "Z")} | {"gait": list(self.limits.gaits)}
            edges = [(p, "Z") for p in self.parents]
            estimator = DiscreteBayesianEstimator(state_names=names, prior_type="BDeu", equivalent_sample_size=5)
            self.network = DiscreteBayesianNetwork(edges)
            self.network.add_cpds(*estimator.fit(DiscreteBayesianNetwork(edges), complete).parameters_)
        else:
            self.network.fit_update(complete, n_prev_samples=self.n_rows)
        self.n_rows += len(rows)


class OnlineLogistic:
    """Logistic regression by stochastic gradient on ``|x| / x_max`` of the row's gait and a one-hot gait.

    Parameters
    ----------
    limits : GaitLimits
    seed : int
        Of the gradient's shuffling within a batch.
    """

    def __init__(self, limits: GaitLimits, seed: int = 0):
        self.limits = limits
        self.model = SGDClassifier(loss="log_loss", random_state=seed)
        self.fitted = False

    def _features(self, rows: pd.DataFrame) -> np.ndarray:
        scaled = np.abs(checked_readings(rows, self.limits.nodes)) / self.limits.x_max_of(rows["gait"])
        gaits = np.array(self.limits.gaits)
        return np.column_stack([scaled, (rows["gait"].astype(str).to_numpy()[:, None] == gaits).astype(float)])

    def predict(self, rows: pd.DataFrame) -> np.ndarray:
        """Pr(Z = 1) of each row (1/2 before the first batch).

        Parameters
        ----------
        rows : pandas.DataFrame
            The measured nodes' readings and ``gait``.

        Returns
        -------
        numpy.ndarray
        """
        if not self.fitted:
            return np.full(len(rows), 0.5)
        return self.model.predict_proba(self._features(rows))[:, 1]

    def learn(self, rows: pd.DataFrame) -> None:
        """One pass of stochastic gradient over the batch.

        Parameters
        ----------
        rows : pandas.DataFrame
            The measured nodes' readings, ``gait`` and ``Z``.
        """
        self.model.partial_fit(self._features(rows), rows["Z"].to_numpy(dtype=int), classes=[0, 1])
        self.fitted = True


def prequential_risks(stream: pd.DataFrame, learner) -> np.ndarray:
    """Each row's risk as ``learner`` predicted it before learning from its batch, batches in stream order.

    Parameters
    ----------
    stream : pandas.DataFrame
        Labelled rows: the measured nodes' readings, ``gait``, ``Z`` and ``batch`` (the online learner's step
        that learned from the row), in the order they were labelled.
    learner
        Has ``predict(rows) -> risks`` and ``learn(rows)``.

    Returns
    -------
    numpy.ndarray
        One risk per row of ``stream``.
    """
    risks = np.empty(len(stream))
    batches = stream["batch"].to_numpy()
    starts = np.flatnonzero(np.r_[True, batches[1:] != batches[:-1]])
    for start, stop in zip(starts, np.r_[starts[1:], len(stream)]):
        batch = stream.iloc[start:stop]
        risks[start:stop] = learner.predict(batch)
        learner.learn(batch)
    return risks
