"""The locomotion reward of the paper: eq. 6-8, extended by eq. 10-12.

The reward of an option a (a gait, or any choice) at time step k is

    R(k, a) = gamma_R R(k - 1, a) + R0(a) + sum_n w_n V0(S*(k + n), R0(a))

with the basic reward R0 (eq. 7), the state penalty V0 (eq. 8, or eq. 11-12
with the speed term), and the normalised future weights
w_n = (1 - gamma_S) / (1 - gamma_S^(N+1)) gamma_S^n, n = 0..N. This module
computes the part of R that the current step adds; the gamma_R memory lives
in :class:`robot.locomotion.selection.RewardSelector`.
"""

from __future__ import annotations

import numpy as np
from scipy.special import expit

from robot.locomotion.parameters import LocomotionParameters


def horizon_weights(future_discount: float, horizon_steps: int) -> np.ndarray:
    """w_n of eq. 6: gamma_S^n normalised to sum to 1 (uniform when gamma_S = 1).

    Examples
    --------
    >>> horizon_weights(0.5, 2).round(4).tolist()
    [0.5714, 0.2857, 0.1429]
    """
    weights = future_discount ** np.arange(horizon_steps + 1, dtype=float)
    return weights / weights.sum()


def basic_reward(value, is_current, params: LocomotionParameters) -> np.ndarray:
    """Eq. 7: C_R v(a), discounted by gamma_T for options other than the current one."""
    value = np.asarray(value, dtype=float)
    return params.reward_coefficient * value * np.where(is_current, 1.0, params.transition_discount)


def step_reward(
    basic: np.ndarray, risk: np.ndarray, risk_shift: np.ndarray, weights: np.ndarray, params: LocomotionParameters
) -> np.ndarray:
    """R0 + sum_n w_n V0 for each option: what one step adds to eq. 6.

    Parameters
    ----------
    basic : array (n_options,)
        R0 of each option (eq. 7).
    risk : array (n_options, N + 1)
        Predicted Falling Risk S(k + n) of each option.
    risk_shift : array (n_options,)
        C_v dv / v_b of eq. 10 (0 for an option at its basis speed), so that
        the penalty sees S* = S + C_v dv / v_b (eq. 11).
    weights : array (N + 1,)
        :func:`horizon_weights`.

    Notes
    -----
    V0 = -R0 / (1 + exp(r (D - S*))) = -R0 expit(r (S* - D)) (eq. 11), so the
    result is R0 (1 - sum_n w_n expit(...)), which lies in (0, R0) for every
    finite S: every option keeps a chance to be selected (Section IV).
    """
    exponent = risk + (risk_shift - params.stability_demand)[:, None]
    exponent *= params.penalty_steepness
    penalty_share = expit(exponent, out=exponent) @ weights
    return basic - basic * penalty_share
