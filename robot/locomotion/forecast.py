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
    the terrain where it would be).
    """

    gaits: tuple[str, ...]

    def __call__(self, horizon_measurements: np.ndarray) -> np.ndarray: ...


class FallingRiskForecast:
    """A :class:`RiskForecast` from a Falling Risk model.

    A sensor dropout (NaN) is read as the worst case (see
    :meth:`falling_risk.FallingRiskModel.risk_batch`): the layer becomes more
    cautious, never less, and never sees a NaN.

    Parameters
    ----------
    model : falling_risk.FallingRiskModel
        The model; its gaits are the rows of the forecast.
    on_missing : {"worst_case", "raise"}
        What a missing reading means, as in :meth:`falling_risk.FallingRiskModel.risk_batch`.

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

    def __init__(self, model, on_missing: str = "worst_case"):
        self.model = model
        self.gaits = model.gaits
        self.on_missing = on_missing

    def swap(self, model) -> None:
        """Forecast from ``model`` from the next call on (an online learner's new CPTs, between two control periods).

        One assignment: a forecast under way finishes on the model it began with.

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
        self.model = model

    def __call__(self, horizon_measurements: np.ndarray) -> np.ndarray:
        x = np.asarray(horizon_measurements, dtype=float)
        if x.ndim == 2:
            return self.model.risk_batch(x, on_missing=self.on_missing).T
        if x.ndim != 3 or x.shape[0] != len(self.gaits):
            raise ValueError(f"horizon_measurements: expected (N + 1, m) or ({len(self.gaits)}, N + 1, m), "
                             f"got {x.shape}")
        gait = np.arange(len(self.gaits))
        return self.model.risk_batch(x, on_missing=self.on_missing)[gait, :, gait]
