"""FallingRiskModel: the pgmpy network, its gait limits, and the compiled evaluator."""

from __future__ import annotations

import math
from itertools import product
from typing import Callable, Mapping, Sequence

import numpy as np

from falling_risk.compiled import CompiledEvaluator
from falling_risk.errors import InvalidMeasurementError, InvalidModelError
from falling_risk.evidence import check_measurements, check_on_missing, raise_non_finite
from falling_risk.limits import GaitLimits
from falling_risk.network import build_network, check_network, conditional_true, node_states
from falling_risk.posterior import RiskInterval, RiskPosterior, counts_cpt, draw_quantiles
from falling_risk.structure import NetworkStructure

#: The ``fall_horizon`` of a model of the risk of one step: Z = a fall during the time step k.
STEP = "step"
#: How far the normalised ``cpt_counts`` may lie from the CPTs they came with: a 6-digit network file's rounding.
COUNTS_TOLERANCE = 1e-6


class FallingRiskModel:
    """Falling Risk S(a) = Pr(Z = 1 | x, a) for every gait a (paper eq. 1-5).

    The pgmpy network is the model; a :class:`CompiledEvaluator` derived from
    its CPTs answers the queries. Treat :attr:`network` as read-only: after
    changing CPTs, build a new model from the changed network. Save and load
    with :func:`falling_risk.save_model` and :func:`falling_risk.load_model`.

    Every method that takes readings takes ``on_missing``, which says what a
    NaN or infinite reading means: ``"raise"`` (the default) raises an
    :class:`InvalidMeasurementError` naming the node and the row;
    ``"worst_case"`` reads it as a sensor dropout, whose Pr(X_i = 1) may be
    anything in [0, 1], and reports the most cautious answer (each method
    says what that is). No NaN ever comes out under ``"worst_case"``; rows
    without a missing reading take the normal path.

    Parameters
    ----------
    network : pgmpy.models.DiscreteBayesianNetwork
    structure : NetworkStructure
        Node roles; its parents must match the network's.
    limits : GaitLimits
        x_max per gait and measured node (eq. 3). Its gaits are the states
        of the gait node and the column order of every result.
    cpt_source : str
        Where the CPTs come from, for example ``"hand-set"`` or ``"learned"``.
    factor_meanings : mapping of str to str, optional
        What each factor node Y stands for.
    fall_horizon : str or float, optional
        What S is the probability of, for a model learned from falls: ``"step"``, a fall during the time step
        k the readings were taken for (the risk of one step, which the locomotion layer can compose over the
        steps it is committed to); a positive number, a fall within that many seconds. None (the default):
        not the probability of a fall over any one horizon (the hand-set model, on the paper's scale).
    typical_readings : mapping of str to sequence of float, optional
        Per gait, one reading per measured node: what that gait usually reads (for a learned model, the median
        of its training rows). The locomotion layer forecasts a gait not in use on its typical errors, as it
        has no errors of its own to read. None (the default, the hand-set model): not known.
    stability_demand : float, optional
        D, in (0, 1]: the risk the locomotion layer should compare this model's S with (eq. 11). A model learned
        for the risk of one step carries the D its training chose (:func:`learning.demand.stability_demand`).
        None (the default): Table I's D = 1/2, the hand-set model's.
    cpt_counts : mapping of str to numpy.ndarray, optional
        For a model learned from counts: per factor and the fall node, the Dirichlet posterior of its CPT, the
        pseudo-counts of its prior plus the (expected) counts of its training rows, shaped
        ``(*parent states, 2)`` with the parents in :meth:`NetworkStructure.parents_of` order, the gait's states
        in :attr:`gaits` order and the node's own two states last; its columns, normalised, are the CPT (a
        column of zeros, never seen and without prior, is uniform). An
        online learner takes them as its prior (:class:`learning.online.OnlineEM`): a column seen in ten rows
        moves with the next ten, one seen in ten thousand does not. None (the default): not known (the
        hand-set model).

    Raises
    ------
    InvalidModelError
        If ``fall_horizon`` is none of its values, ``typical_readings`` is not one finite reading per gait and
        measured node, ``stability_demand`` is not None or a number in (0, 1], ``cpt_counts`` are not
        non-negative finite counts of every table's shape that give its CPT, the limits and the structure disagree on the
        measured nodes, or
        the network does not pass :func:`falling_risk.network.check_network`.

    Examples
    --------
    >>> from falling_risk import paper_model
    >>> model = paper_model()
    >>> s = model.risk([0.01, 0.005, 0.02, 0.05, 0.0, 0.0])
    >>> sorted(s), s["biped"] > s["quadruped"]
    (['biped', 'quadruped'], True)
    """

    def __init__(
        self,
        network,
        structure: NetworkStructure,
        limits: GaitLimits,
        *,
        cpt_source: str,
        factor_meanings: Mapping[str, str] | None = None,
        fall_horizon: str | float | None = None,
        typical_readings: Mapping[str, Sequence[float]] | None = None,
        stability_demand: float | None = None,
        cpt_counts: Mapping[str, np.ndarray] | None = None,
    ):
        if not is_fall_horizon(fall_horizon):
            raise InvalidModelError(f"fall_horizon: 'step', a positive number of seconds or None, got {fall_horizon!r}")
        if not is_stability_demand(stability_demand):
            raise InvalidModelError(f"stability_demand: a number in (0, 1] or None, got {stability_demand!r}")
        if limits.nodes != structure.measured:
            raise InvalidModelError(
                f"gait limits cover nodes {list(limits.nodes)}, "
                f"but the structure measures {list(structure.measured)}"
            )
        check_network(network, structure, limits.gaits)
        self._network = network
        self.structure = structure
        self.limits = limits
        self.cpt_source = cpt_source
        self.factor_meanings = dict(factor_meanings or {})
        self.fall_horizon = fall_horizon
        self.typical_readings = typical_readings
        self.stability_demand = stability_demand
        self.cpt_counts = cpt_counts
        self._evaluator = CompiledEvaluator(network, structure, limits)

    @classmethod
    def from_tables(
        cls,
        structure: NetworkStructure,
        limits: GaitLimits,
        p_true: Mapping[str, np.ndarray],
        **metadata,
    ) -> "FallingRiskModel":
        """Build from Pr(node = 1 | parents) tables (see :func:`falling_risk.network.build_network`).

        Parameters
        ----------
        structure : NetworkStructure
        limits : GaitLimits
        p_true : mapping of str to array_like
            Pr(node = 1 | parents) of every factor and the fall node.
        **metadata
            ``cpt_source`` and optionally ``factor_meanings`` and the keys of :attr:`meaning`.

        Returns
        -------
        FallingRiskModel
        """
        return cls(build_network(structure, limits.gaits, p_true), structure, limits, **metadata)

    @property
    def meaning(self) -> dict:
        """How to read S: ``fall_horizon``, ``typical_readings`` and ``stability_demand``, as keyword arguments.

        A model of new CPTs learned from this one (online) means the same: pass these to
        :meth:`from_tables`.
        """
        return {"fall_horizon": self.fall_horizon, "typical_readings": self.typical_readings,
                "stability_demand": self.stability_demand}

    @property
    def typical_readings(self) -> dict[str, tuple[float, ...]] | None:
        """Per gait, what it usually reads on each measured node (None: not known); set it to a mapping or None."""
        return self._typical_readings

    @typical_readings.setter
    def typical_readings(self, readings: Mapping[str, Sequence[float]] | None) -> None:
        if readings is None:
            self._typical_readings = None
            return
        nodes = self.structure.measured
        try:
            table = {gait: tuple(float(v) for v in readings[gait]) for gait in self.gaits}
        except (KeyError, TypeError, ValueError):
            table = None
        if (table is None or set(readings) != set(self.gaits)
                or any(len(row) != len(nodes) or not all(map(math.isfinite, row)) for row in table.values())):
            raise InvalidModelError(f"typical_readings: one finite reading per measured node {list(nodes)} for each "
                                    f"of the gaits {list(self.gaits)}, got {readings!r}")
        self._typical_readings = table

    @property
    def cpt_counts(self) -> dict[str, np.ndarray] | None:
        """Per factor and the fall node, the Dirichlet posterior of its CPT (None: not known); set it to a
        mapping or None."""
        return self._cpt_counts

    @cpt_counts.setter
    def cpt_counts(self, counts: Mapping[str, np.ndarray] | None) -> None:
        self._posterior = None
        if counts is None:
            self._cpt_counts = None
            return
        fitted = (*self.structure.factors, self.structure.fall)
        if not isinstance(counts, Mapping) or set(counts) != set(fitted):
            raise InvalidModelError(f"cpt_counts: one table of counts for each of {list(fitted)}, got "
                                    f"{sorted(counts) if isinstance(counts, Mapping) else type(counts).__name__}")
        states = node_states(self.structure, self.gaits)
        checked = {}
        for node in fitted:
            parents = self.structure.parents_of(node)
            shape = (*(len(states[parent]) for parent in parents), 2)
            table = np.asarray(counts[node], dtype=float)
            if table.shape != shape:
                raise InvalidModelError(f"cpt_counts[{node!r}]: expected shape {shape} (parents {list(parents)}, "
                                        f"then the node's 2 states), got {table.shape}")
            if not (np.isfinite(table).all() and (table >= 0).all()):
                raise InvalidModelError(f"cpt_counts[{node!r}]: the counts must be finite and non-negative")
            worst = float(np.max(np.abs(counts_cpt(table) - conditional_true(self._network, node, parents, states))))
            if worst > COUNTS_TOLERANCE:
                raise InvalidModelError(f"cpt_counts[{node!r}]: the counts do not give the CPT of {node} (they are "
                                        f"{worst:.2g} off it, more than {COUNTS_TOLERANCE:g}): counts of another model")
            checked[node] = table
        self._cpt_counts = checked

    @property
    def network(self):
        """The underlying pgmpy ``DiscreteBayesianNetwork``."""
        return self._network

    @property
    def evaluator(self) -> CompiledEvaluator:
        """The compiled evaluator, for callers that validate their input upstream."""
        return self._evaluator

    @property
    def gaits(self) -> tuple[str, ...]:
        """Gait names, in the column order of every result."""
        return self.limits.gaits

    def evidence(self, x, on_missing: str = "raise") -> np.ndarray:
        """Eq. 2-3: Pr(X_i = 1) per gait.

        Parameters
        ----------
        x : array_like
            Readings, shape (..., n_measured).
        on_missing : {"raise", "worst_case"}
            Under ``"worst_case"`` a missing reading's Pr(X_i = 1) is reported
            as 1.0, the top of the interval [0, 1] it may lie in.

        Returns
        -------
        numpy.ndarray
            Shape (..., n_gaits, n_measured).
        """
        ev = self._evaluator
        return self._answer(x, on_missing, ev.probabilities, lambda p: p)

    def risk(self, x, on_missing: str = "raise") -> dict[str, float]:
        """Falling Risk S(a) of every gait for one measurement vector (eq. 4).

        Parameters
        ----------
        x : array_like
            One reading per measured node, shape (n_measured,).
        on_missing : {"raise", "worst_case"}
            As in :meth:`risk_batch`.

        Returns
        -------
        dict of str to float
            Gait -> S, in the order of :attr:`gaits`.

        Raises
        ------
        InvalidMeasurementError
            If ``x`` is not one vector of numbers (use :meth:`risk_batch` for
            several), or a reading is missing and ``on_missing="raise"``.
        """
        x = check_measurements(x, self.structure.measured)
        if x.ndim != 1:
            raise InvalidMeasurementError(f"measurements: expected one vector, got shape {x.shape}; use risk_batch")
        s = self.risk_batch(x, on_missing)
        return dict(zip(self.gaits, s.tolist()))

    def risk_batch(self, x, on_missing: str = "raise") -> np.ndarray:
        """Falling Risk for a batch: measurements (..., n_measured) -> (..., n_gaits).

        Any leading shape works, for example (horizon steps, n_measured) for
        one control cycle or (rows, horizon steps, n_measured) for a log.

        Parameters
        ----------
        x : array_like
            Readings, shape (..., n_measured).
        on_missing : {"raise", "worst_case"}
            Under ``"worst_case"`` a row's risk is, for each gait, the maximum
            of S over every Pr(X_i = 1) in [0, 1] of its missing nodes. S is
            multilinear in each Pr(X_i = 1), so that maximum is reached at a
            vertex of [0, 1]^m and is computed exactly, over the 2^m vertices:
            the risk can only go up, whatever the CPTs.

        Returns
        -------
        numpy.ndarray
            Shape (..., n_gaits).
        """
        ev = self._evaluator
        return self._answer(x, on_missing, ev.risk, ev.risk_from_probabilities)

    def factor_probabilities(self, x, on_missing: str = "raise") -> np.ndarray:
        """Pr(Y_i = 1) per gait (eq. 5).

        Parameters
        ----------
        x : array_like
            Readings, shape (..., n_measured).
        on_missing : {"raise", "worst_case"}
            Under ``"worst_case"`` each Pr(Y_i = 1) is its own exact maximum
            over the missing nodes' Pr(X = 1) in [0, 1]: multilinear, so
            reached at a vertex (possibly a different vertex for each factor).

        Returns
        -------
        numpy.ndarray
            Shape (..., n_gaits, n_factors).
        """
        ev = self._evaluator
        return self._answer(x, on_missing, ev.factor_probabilities, ev.factor_probabilities_from_probabilities)

    @property
    def posterior(self) -> RiskPosterior:
        """The posterior of S(a) under :attr:`cpt_counts` (built on first use, 30-50 ms for the shipped model).

        Raises
        ------
        InvalidModelError
            If the model has no counts (a hand-set model): its risk has no credible interval.
        """
        if self._cpt_counts is None:
            raise InvalidModelError(f"this model (cpt_source {self.cpt_source!r}) has no cpt_counts, so its risk has "
                                    f"no credible interval; a model learned from counts has them")
        if self._posterior is None:
            self._posterior = RiskPosterior(self.structure, self.gaits, self._cpt_counts)
        return self._posterior

    def risk_interval(self, x, level: float = 0.9) -> RiskInterval:
        """A credible interval of S(a) for each gait, for one measurement vector.

        Parameters
        ----------
        x : array_like
            One reading per measured node, shape (n_measured,).
        level : float
            The interval's posterior probability, in (0, 1).

        Returns
        -------
        RiskInterval
            Arrays of shape (n_gaits,).

        Raises
        ------
        InvalidModelError
            If the model has no :attr:`cpt_counts`.
        InvalidMeasurementError
            If ``x`` is not one vector of finite readings.

        Examples
        --------
        >>> from falling_risk import default_model
        >>> interval = default_model().risk_interval([0.01, 0.005, 0.02, 0.05, 0.0, 0.0, 0.0])
        >>> bool((interval.low <= interval.mean).all() and (interval.mean <= interval.high).all())
        True
        """
        x = check_measurements(x, self.structure.measured)
        if x.ndim != 1:
            raise InvalidMeasurementError(f"measurements: expected one vector, got shape {x.shape}; use "
                                          f"risk_interval_batch")
        return self.risk_interval_batch(x, level)

    def risk_interval_batch(self, x, level: float = 0.9) -> RiskInterval:
        """Credible intervals of S(a) for a batch: measurements (..., n_measured) -> arrays (..., n_gaits).

        Monte Carlo over posterior draws of every CPT S depends on (:mod:`falling_risk.posterior` states the
        method and its error). A missing reading raises: a worst case has no interval.

        Parameters
        ----------
        x : array_like
            Finite readings, shape (..., n_measured).
        level : float
            The interval's posterior probability, in (0, 1).

        Returns
        -------
        RiskInterval

        Raises
        ------
        InvalidModelError
            If the model has no :attr:`cpt_counts`.
        InvalidMeasurementError
            If a reading is missing or not a number.
        ValueError
            If ``level`` is not in (0, 1).
        """
        _check_probability("level", level)
        posterior = self.posterior
        x = check_measurements(x, self.structure.measured)
        rows = x.reshape(-1, x.shape[-1])
        if not np.isfinite(rows).all():
            raise_non_finite(rows, self.structure.measured)
        p = self._evaluator.probabilities(rows)
        low, high = posterior.quantiles(p, [(1.0 - level) / 2.0, (1.0 + level) / 2.0])
        shape = (*x.shape[:-1], len(self.gaits))
        counts = {node: value.reshape(shape) for node, value in posterior.column_counts(p).items()}
        mean = self._evaluator.risk_from_probabilities(p)
        return RiskInterval(mean.reshape(shape), low.reshape(shape), high.reshape(shape),
                            float(level), counts)

    def risk_bound_batch(self, x, quantile: float, on_missing: str = "raise") -> np.ndarray:
        """The posterior ``quantile`` of S(a), a pessimistic risk to decide on: (..., n_measured) -> (..., n_gaits).

        Parameters
        ----------
        x : array_like
            Readings, shape (..., n_measured).
        quantile : float
            In (0, 1); 0.95 is the upper end of the 90 % interval.
        on_missing : {"raise", "worst_case"}
            Under ``"worst_case"`` a row with missing readings gets the quantile of each draw's maximum over the
            vertices of its missing nodes' Pr(X = 1): each draw's S is multilinear in them, so the bound holds
            for whatever they are.

        Returns
        -------
        numpy.ndarray

        Raises
        ------
        InvalidModelError
            If the model has no :attr:`cpt_counts`.
        ValueError
            If ``quantile`` is not in (0, 1).
        """
        _check_probability("quantile", quantile)
        posterior, ev = self.posterior, self._evaluator
        return self._answer(x, on_missing, lambda rows: posterior.quantiles(ev.probabilities(rows), [quantile])[0],
                            posterior.draws, lambda draws: draw_quantiles(draws.max(axis=0), [quantile])[0])

    def _answer(self, x, on_missing: str, of_readings: Callable, of_probabilities: Callable,
                worst: Callable = lambda values: values.max(axis=0)) -> np.ndarray:
        """``of_readings`` of rows of readings, with NaN and inf handled as ``on_missing`` says.

        ``of_probabilities`` computes the same answer from Pr(X = 1) of shape
        (n_rows, n_gaits, n_measured); under ``"worst_case"`` ``worst`` turns
        its values at the vertices of the missing nodes into the row's answer
        (by default their maximum).
        """
        check_on_missing(on_missing)
        x = check_measurements(x, self.structure.measured)
        rows = x.reshape(-1, x.shape[-1])
        finite = np.isfinite(rows)
        if finite.all():
            out = of_readings(rows)
        elif on_missing == "raise":
            raise_non_finite(rows, self.structure.measured)
        else:
            out = self._worst_case(rows, finite, of_readings, of_probabilities, worst)
        return out.reshape(*x.shape[:-1], *out.shape[1:])

    def _worst_case(self, rows, finite, of_readings: Callable, of_probabilities: Callable,
                    worst: Callable) -> np.ndarray:
        """Rows with a missing reading: the maximum over the vertices of their missing nodes."""
        complete = finite.all(axis=1)
        answers = []
        for row in np.flatnonzero(~complete):
            missing = np.flatnonzero(~finite[row])
            p = self._evaluator.probabilities(np.where(finite[row], rows[row], 0.0))
            vertices = np.array(list(product((0.0, 1.0), repeat=len(missing))))
            p = np.repeat(p, len(vertices), axis=0)
            p[:, :, missing] = vertices[:, None, :]
            answers.append(worst(of_probabilities(p)))
        out = np.empty((len(rows), *answers[0].shape))
        out[~complete] = answers
        if complete.any():
            out[complete] = of_readings(rows[complete])
        return out


def _check_probability(name: str, value) -> None:
    """Raise ValueError naming ``name`` unless ``value`` is a number strictly between 0 and 1."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 < value < 1.0:
        raise ValueError(f"{name}: a number in (0, 1), got {value!r}")


def is_stability_demand(value) -> bool:
    """True for a ``stability_demand`` of :class:`FallingRiskModel`: None or a number in (0, 1]."""
    if value is None:
        return True
    return isinstance(value, (int, float)) and not isinstance(value, bool) and 0.0 < value <= 1.0


def is_fall_horizon(value) -> bool:
    """True for a ``fall_horizon`` of :class:`FallingRiskModel`: None, :data:`STEP` or a positive finite number."""
    if value is None or value == STEP:
        return True
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and value > 0
