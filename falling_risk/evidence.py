"""Evidence for the measured nodes: paper eq. 1-3.

x_i is read as zero-mean Gaussian with sigma_i = x_imax / 2 (eq. 3), and the
node's probability of being true is the mass of that Gaussian inside
``[-|x_i|, |x_i|]`` (eq. 2): ``Pr(X_i = 1) = erf(|x_i| / (sqrt(2) sigma_i))``.
A reading at the permissible maximum gives erf(sqrt 2) = 0.9545.
"""

from __future__ import annotations

import numpy as np
from scipy.special import erf

from falling_risk.errors import InvalidMeasurementError

#: What a NaN or infinite reading means: an error, or a sensor dropout.
ON_MISSING = ("raise", "worst_case")


def probability_true(x, sigma) -> np.ndarray:
    """Eq. 2: Pr(X_i = 1) for measurements ``x`` and spreads ``sigma``.

    Parameters
    ----------
    x : array_like
        Readings x_i.
    sigma : array_like
        sigma_i = x_imax / 2 (eq. 3), broadcast against ``x``.

    Returns
    -------
    numpy.ndarray
        ``erf(|x| / (sqrt(2) sigma))``.

    Examples
    --------
    >>> round(float(probability_true(0.05, 0.025)), 4)  # x at x_max = 2 sigma
    0.9545
    """
    return erf(np.abs(x) / (np.sqrt(2.0) * np.asarray(sigma)))


def check_on_missing(on_missing) -> None:
    """Raise ``ValueError`` naming ``on_missing`` unless it is one of :data:`ON_MISSING`.

    Parameters
    ----------
    on_missing : str
        The policy a caller passed.
    """
    if not isinstance(on_missing, str) or on_missing not in ON_MISSING:
        raise ValueError(f"on_missing: expected one of {ON_MISSING}, got {on_missing!r}")


def check_measurements(x, nodes: tuple[str, ...]) -> np.ndarray:
    """Return ``x`` as a float array of shape (..., len(nodes)), or raise.

    Readings must be numbers (integers or floats): strings, booleans and
    other objects are refused rather than converted. NaN and infinite
    readings pass; the caller decides what they mean (:func:`raise_non_finite`).

    Parameters
    ----------
    x : array_like
        Measurement vectors, one value per node in the last axis.
    nodes : tuple of str
        The measured nodes, in the order of the last axis.

    Returns
    -------
    numpy.ndarray
        ``x`` as float64.

    Raises
    ------
    InvalidMeasurementError
        If ``x`` is not numeric or its last axis does not have one value per node.
    """
    try:
        array = np.asarray(x)
    except (TypeError, ValueError) as error:
        raise InvalidMeasurementError(f"measurements: not numeric ({error})") from None
    # A Python list may mix booleans into floats, which numpy then converts silently.
    mixed = isinstance(x, (list, tuple)) and array.dtype.kind in "iuf" and any(
        isinstance(v, (bool, np.bool_)) for v in np.asarray(x, dtype=object).ravel()
    )
    if array.dtype.kind not in "iuf" or mixed:
        kind = "booleans" if mixed or array.dtype.kind == "b" else f"values of dtype {array.dtype}"
        raise InvalidMeasurementError(f"measurements: not numeric: readings must be numbers, got {kind}")
    if array.ndim == 0 or array.shape[-1] != len(nodes):
        raise InvalidMeasurementError(
            f"measurements: expected {len(nodes)} values per row ({', '.join(nodes)}), "
            f"got shape {array.shape}"
        )
    return array.astype(float, copy=False)


def raise_non_finite(rows: np.ndarray, nodes: tuple[str, ...]) -> None:
    """Raise an error naming the first NaN or infinite reading in ``rows``.

    Parameters
    ----------
    rows : numpy.ndarray
        Readings of shape (n_rows, n_nodes), at least one of them not finite.
    nodes : tuple of str
        The measured nodes, in column order.

    Raises
    ------
    InvalidMeasurementError
        Always.
    """
    row, column = (int(i) for i in np.argwhere(~np.isfinite(rows))[0])
    raise InvalidMeasurementError(
        f"measurement {nodes[column]} of row {row} is {rows[row, column]}: a reading must be "
        "finite (use on_missing='worst_case' to treat it as a sensor dropout)"
    )
