"""Evidence for the measured nodes: paper eq. 1-3.

x_i is read as zero-mean Gaussian with sigma_i = x_imax / 2 (eq. 3), and the
node's probability of being true is the mass of that Gaussian inside
[-|x_i|, |x_i|] (eq. 2): Pr(X_i = 1) = erf(|x_i| / (sqrt(2) sigma_i)).
A reading at the permissible maximum gives erf(sqrt 2) = 0.9545.
"""

from __future__ import annotations

import numpy as np
from scipy.special import erf

from falling_risk.errors import InvalidMeasurementError


def probability_true(x, sigma) -> np.ndarray:
    """Eq. 2: Pr(X_i = 1) for measurements ``x`` and spreads ``sigma``.

    Examples
    --------
    >>> round(float(probability_true(0.05, 0.025)), 4)  # x at x_max = 2 sigma
    0.9545
    """
    return erf(np.abs(x) / (np.sqrt(2.0) * np.asarray(sigma)))


def check_measurements(x, nodes: tuple[str, ...], require_finite: bool = True) -> np.ndarray:
    """Return ``x`` as a float array of shape (..., len(nodes)), or raise.

    With ``require_finite=False`` NaN and infinite readings pass, for a
    caller that treats them as sensor dropouts.
    """
    try:
        array = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as error:
        raise InvalidMeasurementError(f"measurements: not numeric ({error})") from None
    if array.ndim == 0 or array.shape[-1] != len(nodes):
        raise InvalidMeasurementError(
            f"measurements: expected {len(nodes)} values per row ({', '.join(nodes)}), "
            f"got shape {array.shape}"
        )
    if require_finite and not np.isfinite(array).all():
        raise_non_finite(array.reshape(-1, len(nodes)), nodes)
    return array


def raise_non_finite(rows: np.ndarray, nodes: tuple[str, ...]) -> None:
    """Raise an error naming the first NaN or infinite reading in ``rows`` (n_rows, n_nodes)."""
    row, column = (int(i) for i in np.argwhere(~np.isfinite(rows))[0])
    raise InvalidMeasurementError(
        f"measurement {nodes[column]} of row {row} is {rows[row, column]}: a reading must be "
        "finite (use on_missing='worst_case' to treat it as a sensor dropout)"
    )
