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
    """Anything that maps (N + 1, n_measured) measurements to (n_gaits, N + 1) risks."""

    gaits: tuple[str, ...]

    def __call__(self, horizon_measurements: np.ndarray) -> np.ndarray: ...


class FallingRiskForecast:
    """A :class:`RiskForecast` from a Falling Risk model.

    A sensor dropout (NaN) is read as the worst case (see
    :meth:`falling_risk.FallingRiskModel.risk_batch`): the layer becomes more
    cautious, never less, and never sees a NaN.

    Examples
    --------
    >>> import numpy as np
    >>> from falling_risk import paper_model
    >>> forecast = FallingRiskForecast(paper_model())
    >>> forecast(np.zeros((17, 6))).shape
    (2, 17)
    """

    def __init__(self, model, on_missing: str = "worst_case"):
        self.model = model
        self.gaits = model.gaits
        self.on_missing = on_missing

    def __call__(self, horizon_measurements: np.ndarray) -> np.ndarray:
        return self.model.risk_batch(horizon_measurements, on_missing=self.on_missing).T
