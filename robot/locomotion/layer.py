"""The locomotion layer: strategies I and II over the robot's gaits.

It consumes Falling Risk only as an array S(k + n, a) of shape
(n_gaits, N + 1), one row per gait in :attr:`LocomotionLayer.gaits`, and is
driven by the robot's controller:

* :meth:`LocomotionLayer.update` once per time step k (every walking step is
  a natural choice; the biped's speed can change at every step): strategy II
  picks the speed of the gait in use (eq. 13-15) and strategy I adds the step
  to every gait's reward (eq. 6);
* :meth:`LocomotionLayer.select` at decision points only (double support,
  or all limbs down for the crawl): strategy I picks the gait (eq. 9), every
  reward is re-initialised, and the basis speed is updated (eq. 16).

During a transition (T_trans) the robot calls neither, as in the paper.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from robot.locomotion.parameters import LocomotionParameters
from robot.locomotion.reward import basic_reward, horizon_weights, step_reward
from robot.locomotion.selection import RewardSelector
from robot.locomotion.speed import SpeedAdjuster


class Selection(NamedTuple):
    """What a decision point decided, and the rewards it decided on.

    Parameters
    ----------
    gait : str
        The gait chosen, a_I from now on.
    previous_gait : str
        The gait in use before the decision.
    rewards : dict of str to float
        R(k, a) of every gait accumulated since the last selection, in reward units (C_R times m/s).
    """

    gait: str
    previous_gait: str
    rewards: dict[str, float]

    @property
    def switched(self) -> bool:
        """True when the robot must now transition to another gait."""
        return self.gait != self.previous_gait


class LocomotionLayer:
    """Gait selection (strategy I) and speed adjustment (strategy II).

    Parameters
    ----------
    params : LocomotionParameters
        Table I; its ``initial_speed_mps`` names the gaits.
    initial_gait : str, optional
        The gait at start; the first gait by default.
    gait_selection, speed_adjustment : bool
        Switch either strategy off to compare, as the paper does (strategy I
        alone, or a fixed gait at a fixed speed).

    Examples
    --------
    >>> import numpy as np
    >>> layer = LocomotionLayer(LocomotionParameters())
    >>> risk = np.array([np.full(17, 0.2), np.full(17, 0.05)])  # biped, quadruped
    >>> layer.update(risk)  # stable: the biped speeds up by one step
    0.085
    >>> layer.select().gait
    'biped'
    """

    def __init__(
        self,
        params: LocomotionParameters | None = None,
        initial_gait: str | None = None,
        gait_selection: bool = True,
        speed_adjustment: bool = True,
    ):
        self.params = params or LocomotionParameters()
        self.gaits = self.params.gaits
        gait = initial_gait or self.gaits[0]
        self._selector = RewardSelector(self.gaits, gait, self.params)
        self._speeds = {g: SpeedAdjuster(g, self.params) for g in self.gaits}
        self.gait_selection = gait_selection
        self.speed_adjustment = speed_adjustment
        self._shape = (len(self.gaits), self.params.horizon_steps + 1)
        self._weights = horizon_weights(self.params.future_discount, self.params.horizon_steps)
        # Per current gait c: the rows of (v_n - dv, v_n, v_n + dv), the risk row
        # of every reward row, and R0 / v of every row (eq. 7: gamma_T C_R for
        # the other gaits, C_R for the current one).
        n = len(self.gaits)
        self._candidate_rows = [np.array([n, c, n + 1]) for c in range(n)]
        self._risk_rows = [np.array([*range(n), c, c]) for c in range(n)]
        self._basic_factor = [
            basic_reward(1.0, np.isin(np.arange(n + 2), [c, n, n + 1]), self.params) for c in range(n)
        ]

    @property
    def gait(self) -> str:
        """The gait in use, a_I."""
        return self._selector.current

    @property
    def speed_mps(self) -> float:
        """The commanded speed v_n of the gait in use."""
        return self._speeds[self.gait].speed_mps

    @property
    def basis_speed_mps(self) -> dict[str, float]:
        """v_b of every gait."""
        return {g: s.basis_speed_mps for g, s in self._speeds.items()}

    @property
    def rewards(self) -> dict[str, float]:
        """R(k, a) accumulated since the last selection."""
        return dict(zip(self.gaits, self._selector.rewards.tolist()))

    def update(self, risk, speed_risk=None) -> float:
        """One time step k: adjust the speed, accumulate the rewards; return v_n [m/s].

        Parameters
        ----------
        risk : array (n_gaits, N + 1)
            Predicted Falling Risk S(k + n, a), n = 0..N, rows in gait order.
        speed_risk : array (2, N + 1), optional
            S(k + n) of the gait in use at v_n - dv and at v_n + dv (:meth:`speed_candidates_mps`), from a
            Falling Risk that reads the speed. None: the paper's assumption, the risk at v_n for both.

        Returns
        -------
        float
            The commanded speed v_n of the gait in use [m/s].

        Raises
        ------
        ValueError
            If ``risk`` or ``speed_risk`` has the wrong shape or a value outside [0, 1] (or NaN).
        """
        risk = _checked_risk("risk", risk, self._shape, f"gaits {list(self.gaits)} x N + 1")
        # One reward evaluation scores every gait (the current one at v_n) and
        # the current gait at v_n - dv and v_n + dv: rows [gaits..., minus, plus].
        current = self.gaits.index(self.gait)
        adjuster = self._speeds[self.gait]
        minus, hold, plus = adjuster.candidates()
        speeds = [s.basis_speed_mps for s in self._speeds.values()] + [minus, plus]
        speeds[current] = hold
        shifts = [0.0] * len(self.gaits) + [adjuster.risk_shift(minus), adjuster.risk_shift(plus)]
        shifts[current] = adjuster.risk_shift(hold)
        speeds, shifts = np.array([speeds, shifts])
        rows = self._candidate_rows[current]
        if speed_risk is None:
            option_risk = risk[self._risk_rows[current]]
        else:
            option_risk = np.vstack([risk, _checked_risk("speed_risk", speed_risk, (2, self._shape[1]),
                                                         "v_n - dv and v_n + dv x N + 1")])
        rewards = step_reward(speeds * self._basic_factor[current], option_risk, shifts, self._weights, self.params)
        if self.speed_adjustment:
            rewards[current] = rewards[rows[adjuster.choose(rewards[rows])]]
        self._selector.accumulate(rewards[: len(self.gaits)])
        return adjuster.speed_mps

    def speed_candidates_mps(self) -> tuple[float, float]:
        """v_n - dv and v_n + dv of the gait in use [m/s], each held inside its speed range: the speeds of
        ``speed_risk`` in :meth:`update` (one outside the range is never chosen, so its risk is that at the
        limit).

        Returns
        -------
        tuple of float
        """
        adjuster = self._speeds[self.gait]
        minus, _, plus = adjuster.candidates()
        return max(minus, adjuster.low_mps), min(plus, adjuster.high_mps)

    def select(self) -> Selection:
        """At a decision point: choose the gait (eq. 9), reset the rewards, update v_b (eq. 16).

        With gait selection off the gait stays; a new gait starts at its basis speed.

        Returns
        -------
        Selection
            The gait chosen, the gait before, and the rewards it was chosen on.
        """
        previous, rewards = self.gait, self.rewards
        self._speeds[previous].update_basis()
        if self.gait_selection:
            self._selector.select()
        else:
            self._selector.rewards.fill(0.0)
        if self.gait != previous:
            self._speeds[self.gait].restart()
        return Selection(gait=self.gait, previous_gait=previous, rewards=rewards)


def _checked_risk(name: str, risk, shape: tuple[int, int], axes: str) -> np.ndarray:
    """``risk`` as an array of ``shape`` of probabilities, or a ValueError naming ``name``."""
    risk = np.asarray(risk, dtype=float)
    if risk.shape != shape:
        raise ValueError(f"{name}: expected shape {shape} ({axes}), got {risk.shape}")
    if not (0.0 <= risk.min() and risk.max() <= 1.0):
        raise ValueError(f"{name}: every Falling Risk must be a probability in [0, 1] (NaN is not)")
    return risk
