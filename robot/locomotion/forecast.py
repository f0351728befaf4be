"""The one interface between the locomotion layer and Falling Risk.

A :class:`RiskForecast` turns the measurement vectors predicted for the next
N + 1 steps (current errors, and the terrain the laser sees where the robot
will be) into S(k + n, a) for every gait. :class:`FallingRiskForecast` is the
one backed by a :class:`falling_risk.FallingRiskModel`; tests and other
robots can pass anything with the same shape.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np


class RiskForecast(Protocol):
    """Anything that maps horizon measurements to (n_gaits, N + 1) risks.

    The measurements are (N + 1, n_measured), the same for every gait, or
    (n_gaits, N + 1, n_measured), one row of steps per gait (each gait sees
    the terrain where it would be). A forecast may say which readings it takes,
    in that order, as ``columns`` (``("x1", ..., "x6")`` when it does not).
    """

    gaits: tuple[str, ...]

    def __call__(self, horizon_measurements: np.ndarray) -> np.ndarray: ...


class FallingRiskForecast:
    """A :class:`RiskForecast` from a Falling Risk model.

    A sensor dropout (NaN) is read as the worst case (see
    :meth:`falling_risk.FallingRiskModel.risk_batch`): the layer becomes more
    cautious, never less, and never sees a NaN.

    With ``risk_quantile`` it forecasts a pessimistic risk instead of S: the
    posterior quantile of S under the model's CPT counts
    (:meth:`falling_risk.FallingRiskModel.risk_bound_batch`), high where the
    tables behind a reading hold few rows, and never below S itself (where a
    column seen in few rows weighs in with a small probability, S's posterior
    has a long right tail and its 0.95 quantile can lie under its mean).

    Parameters
    ----------
    model : falling_risk.FallingRiskModel
        The model; its gaits are the rows of the forecast.
    on_missing : {"worst_case", "raise"}
        What a missing reading means, as in :meth:`falling_risk.FallingRiskModel.risk_batch`.
    risk_quantile : float, optional
        In (0, 1), for example 0.95, the upper end of the 90 % credible interval; the model must have
        :attr:`~falling_risk.FallingRiskModel.cpt_counts`. None (the default): the mean, S itself.

    Raises
    ------
    falling_risk.InvalidModelError
        With ``risk_quantile``, if the model has no CPT counts.

    Examples
    --------
    >>> import numpy as np
    >>> from falling_risk import paper_model
    >>> forecast = FallingRiskForecast(paper_model())
    >>> forecast(np.zeros((17, 6))).shape
    (2, 17)
    >>> forecast(np.zeros((2, 17, 6))).shape  # per gait
    (2, 17)
    """

    def __init__(self, model, on_missing: str = "worst_case", risk_quantile: float | None = None):
        self.gaits = model.gaits
        self.columns = model.limits.columns  #: the readings it takes, in order (x1..x6, or x1..x7 with the speed)
        self.on_missing = on_missing
        self.risk_quantile = risk_quantile
        self._set(model)

    def _set(self, model) -> None:
        """Forecast from ``model``; with :attr:`risk_quantile` its posterior is built here, not in a control period."""
        if self.risk_quantile is not None:
            model.posterior
        self.model = model

    def swap(self, model) -> None:
        """Forecast from ``model`` from the next call on (an online learner's new CPTs, between two control periods).

        One assignment: a forecast under way finishes on the model it began with. With :attr:`risk_quantile`
        the new model's posterior draws are made first (about 50 ms for the shipped model's structure).

        Parameters
        ----------
        model : falling_risk.FallingRiskModel
            The new model; the same gaits and measured nodes as the current one.

        Raises
        ------
        ValueError
            If ``model``'s gaits or measured nodes differ from the current model's.

        Examples
        --------
        >>> import numpy as np
        >>> from falling_risk import paper_model
        >>> forecast, updated = FallingRiskForecast(paper_model()), paper_model()
        >>> forecast.swap(updated)
        >>> forecast.model is updated
        True
        """
        if model.gaits != self.gaits or model.structure.measured != self.model.structure.measured:
            raise ValueError(f"model: gaits {list(model.gaits)} and measured nodes {list(model.structure.measured)} "
                             f"must be the forecast's {list(self.gaits)} and {list(self.model.structure.measured)}")
        self._set(model)

    def __call__(self, horizon_measurements: np.ndarray) -> np.ndarray:
        x = np.asarray(horizon_measurements, dtype=float)
        if x.ndim == 2:
            return self._risk(x).T
        if x.ndim != 3 or x.shape[0] != len(self.gaits):
            raise ValueError(f"horizon_measurements: expected (N + 1, m) or ({len(self.gaits)}, N + 1, m), "
                             f"got {x.shape}")
        gait = np.arange(len(self.gaits))
        return self._risk(x)[gait, :, gait]

    def _risk(self, x: np.ndarray) -> np.ndarray:
        """S, or its posterior quantile, for readings (..., m): (..., n_gaits)."""
        mean = self.model.risk_batch(x, on_missing=self.on_missing)
        if self.risk_quantile is None:
            return mean
        return np.maximum(mean, self.model.risk_bound_batch(x, self.risk_quantile, on_missing=self.on_missing))


def window_steps(ground_m: float, step_length_m: float) -> int:
    """W: the steps after the current one that cover ``ground_m`` at ``step_length_m`` a step (1e-9 m of slack).

    Parameters
    ----------
    ground_m : float
        The ground a change of gait covers [m].
    step_length_m : float
        How far the gait advances per step [m], positive.

    Returns
    -------
    int

    Examples
    --------
    >>> window_steps(0.6, 0.12), window_steps(0.6, 0.05)
    (5, 12)
    """
    return int(np.ceil(ground_m / step_length_m - 1e-9))


def committed_risk(step_risk: np.ndarray, window_steps, n_steps: int) -> np.ndarray:
    """The risk of being at step n of each gait: a fall over the steps a change of gait begun there would cross.

    A model of the risk of one step (``fall_horizon="step"``) says how likely
    step n is to end in a fall. The reward needs more: once at step n in
    gait a, the robot can leave that gait no sooner than a transition
    allows, so it is committed to the steps n .. n + W_a, W_a being the
    transition's ground in steps of gait a. The risk of being there is that
    of a fall over them, 1 - prod_{m=n}^{n+W_a} (1 - p_m): a dangerous step
    raises the risk of every step from W_a before it, while a change of
    gait still fits.

    Parameters
    ----------
    step_risk : numpy.ndarray
        p, the risk of each step, shape (n_gaits, M) with M >= ``n_steps`` + max(W).
    window_steps : sequence of int
        W_a per gait, at least 0.
    n_steps : int
        N + 1, the steps of the horizon.

    Returns
    -------
    numpy.ndarray
        Shape (n_gaits, ``n_steps``), in [0, 1].

    Raises
    ------
    ValueError
        If the steps do not reach the last window, or a window is negative.

    Examples
    --------
    >>> p = np.array([[0.0, 0.0, 0.5, 0.0, 0.0, 0.0]])
    >>> committed_risk(p, [2], 3).tolist()  # steps 0..2, each with the two after it
    [[0.5, 0.5, 0.5]]
    >>> committed_risk(p, [0], 3).tolist()  # committed to no more than the step itself
    [[0.0, 0.0, 0.5]]
    """
    p = np.asarray(step_risk, dtype=float)
    windows = np.asarray(window_steps, dtype=int)
    if windows.shape != (p.shape[0],) or (windows < 0).any():
        raise ValueError(f"window_steps: one count >= 0 per gait ({p.shape[0]}), got {window_steps!r}")
    if p.shape[1] < n_steps + windows.max():
        raise ValueError(f"step_risk: {p.shape[1]} steps do not reach step {n_steps - 1} + {windows.max()}")
    # log Pr(no fall) per step, a certain fall (p = 1) read as 1e-12 from it so that the sums stay finite
    log_survival = np.log1p(-np.clip(p, 0.0, 1.0 - 1e-12))
    before = np.concatenate([np.zeros((p.shape[0], 1)), np.cumsum(log_survival, axis=1)], axis=1)
    start = np.arange(n_steps)[None, :]
    end = start + windows[:, None] + 1
    rows = np.arange(p.shape[0])[:, None]
    return 0.0 - np.expm1(before[rows, end] - before[rows, start])
