"""Strategy II for one gait: speed adjustment by the extended reward (eq. 10-16).

At every speed decision the three speeds v_n - dv, v_n, v_n + dv that lie in
[v_b0 / 2, 3 v_b0 / 2] are scored by the reward of eq. 6 with the penalty of
eq. 11, in which the predicted risk is shifted by C_v (v - v_b) / v_b
(eq. 10), and the best one is kept (eq. 13-14); a tie holds the speed.
:meth:`SpeedAdjuster.adjust` takes Falling Risk as unchanged by the speed,
as the paper assumes; the locomotion layer can instead score each speed on
a risk of its own (:meth:`robot.locomotion.layer.LocomotionLayer.update`,
``speed_risk``), for a model that reads the speed.

The basis speed v_b follows the speed through the EMA of eq. 15-16. Eq. 15
averages "delta v(k)": we read it, as its symbol says, as the speed step
applied at decision k (d* delta v of eq. 14; not the offset dv = v_n - v_b of
eq. 10). At each gait selection v_b moves by that average, and the average
restarts from 0, since v_b has absorbed it.
"""

from __future__ import annotations

import math

import numpy as np

from robot.locomotion.parameters import LocomotionParameters
from robot.locomotion.reward import horizon_weights, step_reward
from robot.locomotion.selection import greedy_choice

_RANGE_TOLERANCE_MPS = 1e-12  # speeds are sums of steps; let rounding not shrink the range


class SpeedAdjuster:
    """The commanded speed v_n and basis speed v_b of one gait.

    Parameters
    ----------
    gait : str
        The gait, one of ``params.gaits``; both speeds start at its v_b0.
    params : LocomotionParameters
        Table I: the speed range, the speed step, the discounts and the penalty.

    Examples
    --------
    >>> import numpy as np
    >>> adjuster = SpeedAdjuster("biped", LocomotionParameters())
    >>> adjuster.adjust(np.full(17, 0.05))  # a stable state: the speed rises
    0.085
    """

    def __init__(self, gait: str, params: LocomotionParameters):
        self.gait = gait
        self.params = params
        self.basis_speed_mps = params.initial_speed_mps[gait]
        self.speed_mps = self.basis_speed_mps
        self.step_mps = params.speed_step_mps(gait)
        self.low_mps, self.high_mps = params.speed_limits_mps(gait)
        self.ema_mps = 0.0
        self._weights = horizon_weights(params.future_discount, params.horizon_steps)

    def risk_shift(self, speed_mps: float) -> float:
        """Eq. 10's C_v dv / v_b for a speed (C_v = v_b by default, so just dv).

        Parameters
        ----------
        speed_mps : float
            A commanded speed v [m/s]; dv = v - v_b.

        Returns
        -------
        float
            The shift added to the predicted Falling Risk in eq. 11 (dv in m/s when C_v = v_b).
        """
        c_v = self.params.speed_influence_mps
        dv = speed_mps - self.basis_speed_mps
        return dv if c_v is None else c_v * dv / self.basis_speed_mps

    def candidates(self) -> tuple[float, float, float]:
        """v_n - dv, v_n, v_n + dv [m/s] (eq. 13).

        Returns
        -------
        tuple of float
            The speeds one step down, held and one step up [m/s], whether or not inside the speed range.
        """
        return self.speed_mps - self.step_mps, self.speed_mps, self.speed_mps + self.step_mps

    def choose(self, rewards) -> int:
        """Eq. 13-15 from the rewards of :meth:`candidates`: set v_n, return the chosen index.

        A candidate outside the speed range is never chosen; a tie holds the speed.

        Parameters
        ----------
        rewards : numpy.ndarray
            The reward of each of the three candidates, shape (3,), in reward units (C_R times m/s).

        Returns
        -------
        int
            0 (slow down), 1 (hold) or 2 (speed up).
        """
        low, high = self.low_mps - _RANGE_TOLERANCE_MPS, self.high_mps + _RANGE_TOLERANCE_MPS
        scores = [
            reward if low <= speed <= high else -math.inf
            for speed, reward in zip(self.candidates(), rewards.tolist())
        ]
        choice = greedy_choice(scores, 1, self.params.reward_resolution)
        step = choice - 1
        self.speed_mps = min(max(self.speed_mps + step * self.step_mps, self.low_mps), self.high_mps)
        gamma_v = self.params.basis_speed_discount
        self.ema_mps = gamma_v * step * self.step_mps + (1 - gamma_v) * self.ema_mps
        return choice

    def adjust(self, risk: np.ndarray) -> float:
        """Score the candidates against S(k + n), n = 0..N, and choose (eq. 10-15).

        Parameters
        ----------
        risk : numpy.ndarray
            The predicted Falling Risk S(k + n) of this gait, n = 0..N, shape (N + 1,).

        Returns
        -------
        float
            The new commanded speed v_n [m/s].
        """
        speeds = self.candidates()
        shifts = np.array([self.risk_shift(v) for v in speeds])
        rewards = step_reward(self.params.reward_coefficient * np.array(speeds), np.broadcast_to(risk, (3, len(risk))),
                              shifts, self._weights, self.params)
        self.choose(rewards)
        return self.speed_mps

    def update_basis(self) -> None:
        """Eq. 16 at a gait selection: v_b <- v_b + EMA, kept inside the speed range."""
        self.basis_speed_mps = min(max(self.basis_speed_mps + self.ema_mps, self.low_mps), self.high_mps)
        self.ema_mps = 0.0

    def restart(self) -> None:
        """Enter the gait (after a transition) at its basis speed."""
        self.speed_mps = self.basis_speed_mps
        self.ema_mps = 0.0
