"""The ZMP of the limb force sensors, low-passed."""

from __future__ import annotations

import numpy as np

from robot.sim.sensors import CONTACT_FORCE_N


def load_and_moment(loads: dict) -> tuple[float, np.ndarray]:
    """The total normal force [N] of the loaded limb ends and its moment, the sum of force x centre of pressure
    (x, y) [N m]: their ratio is the ZMP.

    Parameters
    ----------
    loads : dict
        Limb end -> (centre of pressure [m], normal force [N]); ends under ``CONTACT_FORCE_N`` are left out.

    Returns
    -------
    tuple
        (total normal force [N], moment (x, y) [N m]).

    Examples
    --------
    >>> force, moment = load_and_moment({"left_sole": (np.array([0.1, 0.06, 0.0]), 100.0),
    ...                                  "right_sole": (np.array([0.1, -0.06, 0.0]), 300.0)})
    >>> force, (moment / force).round(3)
    (400.0, array([ 0.1 , -0.03]))
    """
    force, moment = 0.0, np.zeros(2)
    for cop, normal in loads.values():
        if normal >= CONTACT_FORCE_N:
            force += normal
            moment += normal * cop[:2]
    return force, moment


class ZmpFilter:
    """The ZMP of the limb force sensors, low-passed as a robot reads its force sensors.

    On rigid contacts the load jumps between limbs from one 1 ms step to
    the next (the contact solver's split of a statically indeterminate
    load), so the instantaneous ZMP scatters over the support polygon. The
    filter low-passes the total normal force and its moment (the sum of
    force x centre of pressure) separately, so its ZMP is the centre of
    pressure of the time-averaged ground reaction: in a quasi-static gait it
    converges to the COG's ground projection, whatever the chatter.
    :meth:`update` it with the estimated limb loads every few controller periods.

    Parameters
    ----------
    time_constant_s : float
        Of the first-order low-pass; 0.05 s keeps the ZMP's motion within a
        walking step (0.2 s double support) and averages 50 chattering steps.
    """

    def __init__(self, time_constant_s: float = 0.05):
        if not time_constant_s > 0:
            raise ValueError(f"time_constant_s: must be positive, got {time_constant_s!r}")
        self.time_constant_s = time_constant_s
        self._force_n = 0.0
        self._moment_nm = np.zeros(2)

    def update(self, loads: dict, dt_s: float) -> None:
        """Take in the limb loads now, ``dt_s`` [s] after the last update.

        Parameters
        ----------
        loads : dict
            Limb end -> (centre of pressure [m], normal force [N]), as
            :meth:`robot.estimation.state.StateEstimator.limb_loads` gives them.
        dt_s : float
            The time since the last update [s].
        """
        force, moment = load_and_moment(loads)
        blend = min(dt_s / self.time_constant_s, 1.0)
        self._force_n += blend * (force - self._force_n)
        self._moment_nm += blend * (moment - self._moment_nm)

    @property
    def zmp_m(self) -> np.ndarray:
        """The filtered ZMP [m] (x, y); NaN while the filtered load is under ``CONTACT_FORCE_N``."""
        if self._force_n < CONTACT_FORCE_N:
            return np.full(2, np.nan)
        return self._moment_nm / self._force_n
