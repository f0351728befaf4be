"""The check every controller and estimator runs on its numeric settings."""

from __future__ import annotations

import math


def require_finite(*named: tuple[str, float], positive: bool = True) -> None:
    """Raise a ValueError naming the first setting that is not a finite positive (or non-negative) number.

    Parameters
    ----------
    *named : tuple
        (name, value) pairs, checked in order.
    positive : bool
        True: each value must be > 0; False: >= 0.

    Examples
    --------
    >>> require_finite(("period_s", 0.002), ("gain", 0.0), positive=False)
    >>> require_finite(("period_s", float("nan")))
    Traceback (most recent call last):
    ...
    ValueError: period_s: must be a positive finite number, got nan
    """
    for name, value in named:
        if not (math.isfinite(value) and (value > 0 if positive else value >= 0)):
            kind = "positive" if positive else "non-negative"
            raise ValueError(f"{name}: must be a {kind} finite number, got {value!r}")
