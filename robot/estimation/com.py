"""The COG's horizontal velocity and capture point, from the kinematic COG and the measured ZMP.

Capture-point (DCM) feedback needs the COG velocity, and differentiating
the encoders' COG would amplify their quantisation (0.5 count of noise
over a 0.5 m leg is about 0.4 mm; over a 2 ms period, 0.2 m/s). The linear
inverted pendulum relates the two quantities the robot does measure: the
COG accelerates away from the ZMP, c'' = omega**2 (c - p). A Kalman filter
on (c, c') per axis, driven by the force sensors' ZMP and corrected by the
kinematic COG (the body model posed in the encoders, leg odometry), gives
the velocity without a difference (Stephens, "State estimation for
force-controlled humanoid balance", Humanoids 2010, uses the same model).
Its steady-state gain is solved once per period length, so an update is
a few multiplies.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_discrete_are

from robot.checks import require_finite


class LipmComEstimator:
    """Horizontal COG position and velocity from the kinematic COG and the ZMP; :meth:`update` every period.

    Parameters
    ----------
    omega_1_s : float
        The pendulum's sqrt(g / z_c) [1/s].
    cog_noise_m : float
        Of the kinematic COG [m]: encoder quantisation and noise, attitude error.
    acceleration_noise_mps2 : float
        Of the pendulum model [m/s**2]: the multi-body motion (the swing leg, the arms) that the LIPM leaves
        out, and the ZMP's noise times omega**2.

    Examples
    --------
    >>> estimator = LipmComEstimator(omega_1_s=4.43)
    >>> for k in range(500):  # a COG moving at 0.1 m/s over a ZMP under it
    ...     _ = estimator.update(np.array([0.1 * 0.002 * k, 0.0]), np.array([0.1 * 0.002 * k, 0.0]), 0.002)
    >>> estimator.velocity_mps.round(3)
    array([0.1, 0. ])
    """

    def __init__(self, omega_1_s: float, cog_noise_m: float = 0.001, acceleration_noise_mps2: float = 0.5):
        require_finite(("omega_1_s", omega_1_s), ("cog_noise_m", cog_noise_m),
                       ("acceleration_noise_mps2", acceleration_noise_mps2))
        self.omega_1_s = omega_1_s
        self.cog_noise_m = cog_noise_m
        self.acceleration_noise_mps2 = acceleration_noise_mps2
        self._models: dict[float, tuple] = {}  # period [s] -> (transition, ZMP input, steady-state gain)
        self._state: np.ndarray | None = None  # (2 axes, position and velocity)

    def _model(self, period_s: float) -> tuple:
        """The discrete pendulum over ``period_s`` and its steady-state Kalman gain (solved once per period)."""
        key = round(period_s, 9)
        if key not in self._models:
            w2, dt = self.omega_1_s**2, key
            transition = np.array([[1 + w2 * dt**2 / 2, dt], [w2 * dt, 1.0]])
            zmp_input = np.array([-w2 * dt**2 / 2, -w2 * dt])
            noise = np.array([dt**2 / 2, dt])
            process = self.acceleration_noise_mps2**2 * np.outer(noise, noise)
            observe, measured = np.array([[1.0, 0.0]]), np.array([[self.cog_noise_m**2]])
            covariance = solve_discrete_are(transition.T, observe.T, process, measured)
            gain = (covariance @ observe.T / (observe @ covariance @ observe.T + measured)).ravel()
            self._models[key] = (transition, zmp_input, gain)
        return self._models[key]

    def reset(self, cog_m: np.ndarray, velocity_mps: np.ndarray | None = None) -> None:
        """Start again from ``cog_m`` (x, y) [m], at ``velocity_mps`` (at rest by default)."""
        self._state = np.stack([np.asarray(cog_m, dtype=float)[:2],
                                np.zeros(2) if velocity_mps is None else np.asarray(velocity_mps, dtype=float)[:2]],
                               axis=1)

    def update(self, cog_m: np.ndarray, zmp_m: np.ndarray, period_s: float) -> np.ndarray:
        """Predict over ``period_s`` [s] with the ZMP ``zmp_m`` (x, y) [m], correct with the kinematic COG ``cog_m``.

        A NaN ZMP (no limb loaded) predicts at constant velocity. The first call starts the filter at rest at
        ``cog_m``; a period of 0 only returns the capture point.

        Returns
        -------
        numpy.ndarray
            The capture point c + c' / omega (x, y) [m].
        """
        cog = np.asarray(cog_m, dtype=float)[:2]
        if not np.all(np.isfinite(cog)):
            raise ValueError(f"cog_m: must be finite, got {cog_m!r}")
        if self._state is None:
            self.reset(cog)
        if period_s <= 0:
            return self.capture_point_m
        transition, zmp_input, gain = self._model(period_s)
        zmp = np.asarray(zmp_m, dtype=float)[:2]
        if np.all(np.isfinite(zmp)):
            predicted = self._state @ transition.T + np.outer(zmp, zmp_input)
        else:  # no force reading: no acceleration known
            predicted = self._state @ np.array([[1.0, 0.0], [period_s, 1.0]])
        self._state = predicted + np.outer(cog - predicted[:, 0], gain)
        return self.capture_point_m

    @property
    def position_m(self) -> np.ndarray:
        return self._state[:, 0].copy()

    @property
    def velocity_mps(self) -> np.ndarray:
        return self._state[:, 1].copy()

    @property
    def capture_point_m(self) -> np.ndarray:
        """c + c' / omega (x, y) [m]."""
        return self._state[:, 0] + self._state[:, 1] / self.omega_1_s
