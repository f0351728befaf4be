"""Strategy I for any set of options: the greedy selection of eq. 9.

Nothing here knows about gaits: an option is a name with a value v(a) (its
efficiency: a speed for a gait) and a predicted Falling Risk over the
horizon. The same code picks a speed among v_n - dv, v_n, v_n + dv for
strategy II, and can serve other decision problems (the paper's future work).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from robot.locomotion.parameters import LocomotionParameters
from robot.locomotion.reward import basic_reward, horizon_weights, step_reward


def greedy_choice(rewards: Sequence[float], preferred: int, resolution: float) -> int:
    """Eq. 9: the index of the largest reward; a lead of at most ``resolution`` is a tie.

    Ties go to ``preferred`` (the current gait, or holding the speed), then to
    the lowest index, so the choice is deterministic. The resolution stands
    for the paper's rounding of R (see :mod:`robot.locomotion.parameters`).

    Parameters
    ----------
    rewards : sequence of float
        The reward of each option, in reward units (C_R times m/s).
    preferred : int
        The index of the option that wins a tie.
    resolution : float
        The largest lead over ``preferred`` that is still a tie, in reward units.

    Returns
    -------
    int
        The index of the chosen option.

    Examples
    --------
    >>> greedy_choice([10.2, 10.25, 3.0], preferred=0, resolution=0.1)
    0
    >>> greedy_choice([10.2, 10.4, 3.0], preferred=0, resolution=0.1)
    1
    """
    rewards = list(rewards)
    best = max(range(len(rewards)), key=rewards.__getitem__)
    if rewards[best] - rewards[preferred] <= resolution:
        return preferred
    return best


class RewardSelector:
    """Accumulate the locomotion reward of every option (eq. 6) and select (eq. 9).

    Call :meth:`update` once per time step k and :meth:`select` only at
    decision points (the SMDP of Section IV: double-support phases for
    gaits). A selection re-initialises every reward to 0.

    Parameters
    ----------
    options : sequence of str
        Any number of options, at least one.
    current : str
        The option in use (a_I); it gets the full basic reward, the others
        gamma_T of theirs (eq. 7).
    params : LocomotionParameters

    Examples
    --------
    Three ways to cross a room, each with its speed and its predicted risk:

    >>> import numpy as np
    >>> p = LocomotionParameters(horizon_steps=2)
    >>> choose = RewardSelector(["walk", "crawl", "roll"], current="walk", params=p)
    >>> risk = np.array([[0.9, 0.9, 0.9], [0.1, 0.1, 0.2], [0.3, 0.3, 0.3]])
    >>> choose.update(values=[0.08, 0.025, 0.04], risk=risk)
    >>> choose.select()
    'roll'
    >>> choose.rewards.tolist()  # re-initialised after the selection
    [0.0, 0.0, 0.0]
    """

    def __init__(self, options: Sequence[str], current: str, params: LocomotionParameters):
        self.options = tuple(options)
        if not self.options or len(set(self.options)) != len(self.options):
            raise ValueError(f"options: need distinct option names, got {list(options)}")
        if current not in self.options:
            raise ValueError(f"current: {current!r} is not one of the options {list(self.options)}")
        self.params = params
        self.current = current
        self.rewards = np.zeros(len(self.options))
        self._weights = horizon_weights(params.future_discount, params.horizon_steps)

    def update(self, values, risk, risk_shift=None) -> None:
        """Add one time step: R(k, a) = gamma_R R(k - 1, a) + R0(a) + sum_n w_n V0.

        Parameters
        ----------
        values : array (n_options,)
            v(a) of eq. 7, for example each gait's speed [m/s].
        risk : array (n_options, N + 1)
            S(k + n, a) for n = 0..N.
        risk_shift : array (n_options,), optional
            C_v dv / v_b of eq. 10 per option; 0 by default.
        """
        risk = np.asarray(risk, dtype=float)
        shift = np.zeros(len(self.options)) if risk_shift is None else np.asarray(risk_shift, dtype=float)
        is_current = np.arange(len(self.options)) == self.options.index(self.current)
        basic = basic_reward(values, is_current, self.params)
        self.accumulate(step_reward(basic, risk, shift, self._weights, self.params))

    def accumulate(self, step_rewards: np.ndarray) -> None:
        """Add step rewards R0 + sum_n w_n V0 computed elsewhere (eq. 6).

        Parameters
        ----------
        step_rewards : numpy.ndarray
            What this time step adds to each option's reward, shape (n_options,), in reward units
            (C_R times m/s); the past rewards are discounted by gamma_R first.
        """
        self.rewards = self.params.past_discount * self.rewards + step_rewards

    def select(self) -> str:
        """Eq. 9 at a decision point; then every reward is re-initialised.

        Returns
        -------
        str
            The option chosen, now :attr:`current`.
        """
        choice = greedy_choice(self.rewards.tolist(), self.options.index(self.current), self.params.reward_resolution)
        self.current = self.options[choice]
        self.rewards.fill(0.0)
        return self.current
