"""What each measured node measures, and its permissible maximum x_max per gait.

Eq. 3 sets sigma_i = x_imax / 2, so x_max is the one number per gait and node
that turns a raw measurement into evidence. The defaults below are derived in
``docs/measurements.md`` from the body of a Gorilla-Robot-III-like robot
(1.0 m, 24 kg):

* sole 0.16 m x 0.10 m, so the sole half-width is 0.05 m;
* biped centre-of-gravity height 0.50 m;
* quadruped support rectangle 0.40 m (hand to foot) x 0.20 m (left to right),
  whose three-limb support triangle has an inscribed radius of 0.076 m;
* quadruped centre-of-gravity height 0.40 m.
"""

from __future__ import annotations

import math
import numbers
import sys
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from falling_risk.errors import InvalidModelError


@dataclass(frozen=True)
class Measurement:
    """One measured quantity x_i, the evidence of node X_i.

    Parameters
    ----------
    node : str
        The name of its node in the network, such as ``"X1"``.
    quantity : str
        What is measured, in words.
    unit : str
        The unit of the reading and of its x_max, such as ``"m"`` or ``"rad/s"``.
    """

    node: str
    quantity: str
    unit: str

    @property
    def column(self) -> str:
        """Its column in an episode log or a CSV of readings: the node's name in lower case (``x1`` for X1)."""
        return self.node.lower()


PAPER_MEASUREMENTS: tuple[Measurement, ...] = (
    Measurement("X1", "ZMP error: measured minus reference ZMP, horizontal norm", "m"),
    Measurement("X2", "COG tracking error: estimated minus reference COG, horizontal norm", "m"),
    Measurement("X3", "torso posture error: tilt of the torso from its reference", "rad"),
    Measurement("X4", "torso angular rate: norm of roll and pitch rate", "rad/s"),
    Measurement("X5", "ground slope ahead, from the laser scan", "rad"),
    Measurement("X6", "step height ahead, from the laser scan", "m"),
)

#: How many of :data:`PAPER_MEASUREMENTS`, the first, a gait reads of its own motion (x1..x4, its errors); the
#: others (x5, x6) read the ground ahead, whichever gait walks on it.
ERROR_READINGS = 4


def errors_in_other_gait(errors, typical_walked, typical_other) -> np.ndarray:
    """x1..x4 of a gait not walked, from the errors of the gait walked: its typical errors, scaled node by node.

    A gait's errors, measured against its own references, say little about another gait's as they are. Read
    relative to what each gait usually reads, they transfer: ground that doubles the crawl's errors is read as
    doubling the biped's.

    Parameters
    ----------
    errors : array_like
        x1..x4 measured in the gait walked, shape (..., 4).
    typical_walked, typical_other : array_like
        The typical x1..x4 of the gait walked and of the other gait, positive, broadcast against ``errors``.

    Returns
    -------
    numpy.ndarray
        ``typical_other * errors / typical_walked``.

    Examples
    --------
    >>> errors_in_other_gait([0.04, 0.01, 0.01, 0.1], [0.02, 0.005, 0.005, 0.08], [0.017, 0.006, 0.006, 0.04])
    array([0.034, 0.012, 0.012, 0.05 ])
    """
    return np.asarray(typical_other, dtype=float) * np.asarray(errors, dtype=float) / np.asarray(typical_walked)


def _tipping_rate_rad_s(edge_angle_rad: float, cog_height_m: float) -> float:
    """Torso rate whose kinetic energy lifts the COG over the support edge."""
    return math.sqrt(2 * 9.81 * (1 - math.cos(edge_angle_rad)) / cog_height_m)


_BIPED_EDGE_RAD = math.atan(0.05 / 0.50)
_QUADRUPED_EDGE_RAD = math.atan(0.076 / 0.40)

#: x_max per gait in the order of PAPER_MEASUREMENTS; see docs/measurements.md.
PAPER_X_MAX: dict[str, tuple[float, ...]] = {
    "biped": (
        0.05,  # x1: sole half-width
        0.03,  # x2: sole half-width less the 0.02 m the ZMP controller keeps in reserve
        _BIPED_EDGE_RAD,  # x3: tilt that puts the COG over the sole edge (0.100 rad)
        _tipping_rate_rad_s(_BIPED_EDGE_RAD, 0.50),  # x4: 0.441 rad/s
        _BIPED_EDGE_RAD,  # x5: slope that shifts the COG by the sole half-width
        0.025,  # x6: swing-foot clearance of the biped gait
    ),
    "quadruped": (
        0.076,  # x1: inscribed radius of the three-limb support triangle
        0.076,  # x2: static gait, so the COG margin is the same triangle
        _QUADRUPED_EDGE_RAD,  # x3: 0.188 rad
        _tipping_rate_rad_s(_QUADRUPED_EDGE_RAD, 0.40),  # x4: 0.928 rad/s
        _QUADRUPED_EDGE_RAD,  # x5
        0.10,  # x6: limb clearance of the crawl
    ),
}


#: The smallest x_max accepted: the smallest normal float (about 2.2e-308).
#: Eq. 2-3 evaluate erf(|x| * sqrt(2) / x_max); for any x_max at least this
#: large the scale sqrt(2) / x_max is finite (at most 6.4e307), so a finite
#: reading gives a finite product (0 for x = 0, at worst +inf, where erf is 1)
#: and Pr(X = 1) is never NaN. A subnormal x_max makes the scale infinite and
#: 0 * inf is NaN. Any physical limit is many orders of magnitude larger.
X_MAX_MIN = sys.float_info.min


def check_x_max(value, where: str) -> float:
    """``value`` as a float if it is a usable x_max, else an error naming ``where``.

    Parameters
    ----------
    value : object
        The candidate: a real number (not a bool, not a string), finite, and
        at least :data:`X_MAX_MIN`.
    where : str
        The name of the field, for the message.

    Returns
    -------
    float

    Raises
    ------
    InvalidModelError
        If ``value`` is not such a number.

    Examples
    --------
    >>> check_x_max(0.05, "x_max")
    0.05
    >>> check_x_max("0.05", "x_max")
    Traceback (most recent call last):
        ...
    falling_risk.errors.InvalidModelError: x_max must be a number, got '0.05'
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise InvalidModelError(f"{where} must be a number, got {value!r}")
    try:
        number, shown = float(value), repr(value)
    except OverflowError:
        number, shown = math.inf, "an integer beyond the float range"
    if not (math.isfinite(number) and number >= X_MAX_MIN):
        raise InvalidModelError(
            f"{where} must be positive and finite, at least {X_MAX_MIN!r} (so that 1/x_max is finite), got {shown}"
        )
    return number


@dataclass(frozen=True)
class GaitLimits:
    """The table of x_max [unit of x_i] per gait and measured node.

    Parameters
    ----------
    measurements : tuple of Measurement
        The measured nodes, in the order of the measurement vector.
    x_max : mapping of gait name to a sequence of floats
        One x_max per measurement, for every gait: a real number (not a bool
        or a string), finite and at least :data:`X_MAX_MIN`.

    Raises
    ------
    InvalidModelError
        If a gait name is not a non-empty string, a gait has the wrong number
        of values, a value is not a usable x_max, or the table is empty.

    Examples
    --------
    >>> limits = GaitLimits.paper()
    >>> limits.gaits
    ('biped', 'quadruped')
    >>> float(limits.sigma("biped")[0])  # eq. 3: sigma = x_max / 2
    0.025
    """

    measurements: tuple[Measurement, ...]
    x_max: Mapping[str, tuple[float, ...]]

    def __post_init__(self) -> None:
        object.__setattr__(self, "measurements", tuple(self.measurements))
        table = {}
        for gait, values in dict(self.x_max).items():
            if not isinstance(gait, str) or not gait:
                raise InvalidModelError(f"x_max: gait names must be non-empty strings, got {gait!r}")
            values = tuple(values)
            if len(values) != len(self.measurements):
                raise InvalidModelError(
                    f"x_max[{gait!r}]: expected {len(self.measurements)} values "
                    f"(one per measured node), got {len(values)}"
                )
            table[gait] = tuple(
                check_x_max(v, f"x_max[{gait!r}][{m.node}]") for m, v in zip(self.measurements, values)
            )
        if not table:
            raise InvalidModelError("x_max: the table must hold at least one gait")
        object.__setattr__(self, "x_max", table)

    @classmethod
    def paper(cls) -> "GaitLimits":
        """Defaults for the biped and quadruped gaits (docs/measurements.md).

        Returns
        -------
        GaitLimits
            :data:`PAPER_MEASUREMENTS` with the x_max of :data:`PAPER_X_MAX`.
        """
        return cls(PAPER_MEASUREMENTS, PAPER_X_MAX)

    @property
    def gaits(self) -> tuple[str, ...]:
        """Gait names, in table order."""
        return tuple(self.x_max)

    @property
    def nodes(self) -> tuple[str, ...]:
        """Measured node names, in measurement-vector order."""
        return tuple(m.node for m in self.measurements)

    @property
    def columns(self) -> tuple[str, ...]:
        """The readings' columns in an episode log or a CSV (:attr:`Measurement.column`), in the same order.

        Examples
        --------
        >>> GaitLimits.paper().columns
        ('x1', 'x2', 'x3', 'x4', 'x5', 'x6')
        """
        return tuple(m.column for m in self.measurements)

    def sigma(self, gait: str) -> np.ndarray:
        """Eq. 3: sigma_i = x_imax / 2 for one gait.

        Parameters
        ----------
        gait : str
            A gait of the table.

        Returns
        -------
        numpy.ndarray
            sigma_i per measured node, shape (n_measurements,), in the unit of each x_i.

        Raises
        ------
        InvalidModelError
            If the gait is not in the table.
        """
        return self.x_max_of([gait])[0] / 2

    def as_array(self) -> np.ndarray:
        """x_max as an array of shape (n_gaits, n_measurements).

        Returns
        -------
        numpy.ndarray
            x_max [unit of x_i], one row per gait in :attr:`gaits` order.
        """
        return np.array([self.x_max[g] for g in self.gaits])

    def gait_index(self, gaits) -> np.ndarray:
        """The index of each row's gait in ``self.gaits``; an unknown gait is named.

        Parameters
        ----------
        gaits : array_like of str
            One gait name per row, shape (n_rows,).

        Returns
        -------
        numpy.ndarray
            Integer indices into :attr:`gaits`, shape (n_rows,).

        Raises
        ------
        InvalidModelError
            If a gait is not in the table.

        Examples
        --------
        >>> GaitLimits.paper().gait_index(["quadruped", "biped", "quadruped"]).tolist()
        [1, 0, 1]
        """
        names, rows = np.unique(np.asarray(gaits).astype(str), return_inverse=True)
        unknown = sorted(set(names.tolist()) - set(self.gaits))
        if unknown:
            raise InvalidModelError(f"gait: unknown gait(s) {unknown}; known gaits are {list(self.gaits)}")
        return np.array([self.gaits.index(n) for n in names], dtype=np.intp)[rows]

    def x_max_of(self, gaits) -> np.ndarray:
        """x_max of each row's gait: gait names (n_rows,) -> (n_rows, n_measurements).

        Parameters
        ----------
        gaits : array_like of str
            One gait name per row, shape (n_rows,).

        Returns
        -------
        numpy.ndarray
            x_max [unit of x_i] of each row's gait, shape (n_rows, n_measurements).

        Raises
        ------
        InvalidModelError
            If a gait is not in the table.

        Examples
        --------
        >>> GaitLimits.paper().x_max_of(["quadruped", "biped"])[:, 0].tolist()
        [0.076, 0.05]
        """
        return self.as_array()[self.gait_index(gaits)]
