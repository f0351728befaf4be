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
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from falling_risk.errors import InvalidModelError


@dataclass(frozen=True)
class Measurement:
    """One measured quantity x_i, the evidence of node X_i."""

    node: str
    quantity: str
    unit: str


PAPER_MEASUREMENTS: tuple[Measurement, ...] = (
    Measurement("X1", "ZMP error: measured minus reference ZMP, horizontal norm", "m"),
    Measurement("X2", "COG tracking error: estimated minus reference COG, horizontal norm", "m"),
    Measurement("X3", "torso posture error: tilt of the torso from its reference", "rad"),
    Measurement("X4", "torso angular rate: norm of roll and pitch rate", "rad/s"),
    Measurement("X5", "ground slope ahead, from the laser scan", "rad"),
    Measurement("X6", "step height ahead, from the laser scan", "m"),
)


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


@dataclass(frozen=True)
class GaitLimits:
    """The table of x_max [unit of x_i] per gait and measured node.

    Parameters
    ----------
    measurements : tuple of Measurement
        The measured nodes, in the order of the measurement vector.
    x_max : mapping of gait name to a sequence of floats
        One positive, finite x_max per measurement, for every gait.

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
            values = tuple(float(v) for v in values)
            if len(values) != len(self.measurements):
                raise InvalidModelError(
                    f"x_max[{gait!r}]: expected {len(self.measurements)} values "
                    f"(one per measured node), got {len(values)}"
                )
            for m, v in zip(self.measurements, values):
                if not math.isfinite(v) or v <= 0:
                    raise InvalidModelError(
                        f"x_max[{gait!r}][{m.node}]: must be positive and finite, got {v!r}"
                    )
            table[gait] = values
        if not table:
            raise InvalidModelError("x_max: the table must hold at least one gait")
        object.__setattr__(self, "x_max", table)

    @classmethod
    def paper(cls) -> "GaitLimits":
        """Defaults for the biped and quadruped gaits (docs/measurements.md)."""
        return cls(PAPER_MEASUREMENTS, PAPER_X_MAX)

    @property
    def gaits(self) -> tuple[str, ...]:
        """Gait names, in table order."""
        return tuple(self.x_max)

    @property
    def nodes(self) -> tuple[str, ...]:
        """Measured node names, in measurement-vector order."""
        return tuple(m.node for m in self.measurements)

    def sigma(self, gait: str) -> np.ndarray:
        """Eq. 3: sigma_i = x_imax / 2 for one gait."""
        if gait not in self.x_max:
            raise InvalidModelError(f"gait: unknown gait {gait!r}; known gaits are {list(self.gaits)}")
        return np.asarray(self.x_max[gait]) / 2

    def as_array(self) -> np.ndarray:
        """x_max as an array of shape (n_gaits, n_measurements)."""
        return np.array([self.x_max[g] for g in self.gaits])

    def gait_index(self, gaits) -> np.ndarray:
        """The index of each row's gait in ``self.gaits``; an unknown gait is named.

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

        Examples
        --------
        >>> GaitLimits.paper().x_max_of(["quadruped", "biped"])[:, 0].tolist()
        [0.076, 0.05]
        """
        return self.as_array()[self.gait_index(gaits)]
