"""The torso's attitude from the IMU: Mahony's explicit complementary filter on SO(3), with gyro-bias estimation.

R. Mahony, T. Hamel and J.-M. Pflimlin, *Nonlinear complementary filters
on the special orthogonal group*, IEEE Trans. Automatic Control 53(5),
2008: the attitude R (world from IMU) integrates the gyro's rate minus the
bias estimate plus a correction ``kp e``, where ``e = a x R^T z`` is the
angle between the measured up direction (the accelerometer's specific force,
normalised) and the estimated one; the bias estimate integrates ``-ki e``.
Gravity fixes only the tilt: the heading integrates the gyro's vertical
rate and drifts with its bias, as a robot's IMU without a magnetometer
does.

Why this filter and not a library's: the ``ahrs`` package (MIT licence,
which fits the project's BSD-3; release 0.4.0 of 2025-10, so kept) has the
same Mahony filter, but in numpy calls on 3-vectors (tens of microseconds a
sample, at 1 kHz), and without what a walking robot needs: the
accelerometer ignored while its norm is far from g (touch-downs on rigid
contacts read several g for a millisecond), a prior attitude (the start
pose), and the bias estimate and the bias-free rate exposed for the
controllers. This one is 50 lines of float arithmetic (about 5 us a
sample). ``filterpy`` is a Kalman-filter toolkit whose attitude model one
would have to write oneself.

The gains: with a cut-off of ``kp / (2 pi)`` (0.016 Hz at the default
0.1 /s) the gyro carries the tilt through walking steps (0.4-1 s) and the
accelerometer only corrects its slow drift; the body's own sway
(0.5-1 m/s^2, which leans the apparent vertical by up to 0.1 rad) is
averaged out. Measured on flat ground at 0.08 m/s (seeds 0-2, 10 s): at
kp = 0.5 /s the estimated tilt erred by 0.008-0.019 rad rms, following the
sway, and the biped fell in all three seeds; at 0.1 /s the error was
0.001-0.004 rad and it walked in all three (at 0.05 /s alike).
``ki = kp^2 / 4`` damps the bias loop critically; it settles within about
``8 / kp``, 80 s, and until then a start bias b tilts the estimate by
b / kp (0.05 deg/s: 0.009 rad at worst).
"""

from __future__ import annotations

import math

import numpy as np

GRAVITY_MPS2 = 9.81


def _quaternion(rotation) -> tuple[float, float, float, float]:
    """The unit quaternion (w, x, y, z) of a 3 x 3 rotation matrix (Shepperd's method)."""
    m = np.asarray(rotation, dtype=float)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 2.0 * math.sqrt(1.0 + trace)
        q = (0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s)
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k])
        v = [0.0, 0.0, 0.0]
        v[i], v[j], v[k] = 0.25 * s, (m[j, i] + m[i, j]) / s, (m[k, i] + m[i, k]) / s
        q = ((m[k, j] - m[j, k]) / s, *v)
    return tuple(float(c) for c in q)


class AttitudeFilter:
    """Mahony's complementary filter: feed it every IMU sample with :meth:`update`.

    The attitude is kept as a unit quaternion in plain floats (a sample
    costs a few microseconds; numpy's small-array calls cost ten times
    that); :attr:`rotation` is its matrix.

    Parameters
    ----------
    proportional_gain_1_s : float
        ``kp``: how fast the tilt follows the accelerometer [1/s].
    integral_gain_1_s2 : float
        ``ki``: how fast the bias estimate follows the remaining error [1/s^2].
    initial_rotation : array_like, optional
        The prior: world from IMU as the robot is set down in its start pose
        (upright, facing the world's x, by default). The filter starts from
        it and corrects its tilt at ``kp``. Levelling from the mean
        specific force over the first 0.5 s instead tilted the start by
        0.035 rad, since the walkers move from their first controller period
        (the crawl starts with a sideways COG shift), and with a trunk
        pitched 1.25 rad that sideways error turned the heading by 0.1 rad.
    """

    def __init__(self, proportional_gain_1_s: float = 0.1, integral_gain_1_s2: float = 0.0025,
                 initial_rotation=None):
        self.proportional_gain_1_s = proportional_gain_1_s
        self.integral_gain_1_s2 = integral_gain_1_s2
        self._q = _quaternion(np.eye(3) if initial_rotation is None else initial_rotation)  # world from IMU
        self._bias = (0.0, 0.0, 0.0)
        self._rate = (0.0, 0.0, 0.0)

    def update(self, gyro_rad_s, accel_mps2, dt_s: float) -> None:
        """Take one IMU sample, ``dt_s`` [s] after the last one.

        Parameters
        ----------
        gyro_rad_s : array_like
            Angular velocity in the IMU frame [rad/s].
        accel_mps2 : array_like
            Specific force in the IMU frame [m/s^2].
        dt_s : float
            Time since the previous sample [s].
        """
        ax, ay, az = (float(c) / GRAVITY_MPS2 for c in accel_mps2)
        bx, by, bz = self._bias
        gx, gy, gz = (float(c) for c in gyro_rad_s)
        rx, ry, rz = gx - bx, gy - by, gz - bz
        self._rate = (rx, ry, rz)
        w, x, y, z = self._q
        ux, uy, uz = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)  # R^T z: up in the IMU frame
        ex, ey, ez = ay * uz - az * uy, az * ux - ax * uz, ax * uy - ay * ux  # (specific force / g) x estimated up
        k, ki = self.proportional_gain_1_s, self.integral_gain_1_s2 * dt_s
        self._bias = (bx - ki * ex, by - ki * ey, bz - ki * ez)
        rx, ry, rz = rx + k * ex, ry + k * ey, rz + k * ez
        hx, hy, hz = 0.5 * dt_s * rx, 0.5 * dt_s * ry, 0.5 * dt_s * rz  # q <- q (1, omega dt / 2), normalised
        w, x, y, z = (w - x * hx - y * hy - z * hz, x + w * hx + y * hz - z * hy, y + w * hy + z * hx - x * hz,
                      z + w * hz + x * hy - y * hx)
        n = 1.0 / math.sqrt(w * w + x * x + y * y + z * z)
        self._q = (w * n, x * n, y * n, z * n)

    @property
    def rotation(self) -> np.ndarray:
        """World from IMU (3 x 3)."""
        w, x, y, z = self._q
        return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                         [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                         [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])

    @property
    def bias_rad_s(self) -> np.ndarray:
        """The gyro bias estimate, IMU frame [rad/s]."""
        return np.array(self._bias)

    @property
    def rate_rad_s(self) -> np.ndarray:
        """The gyro's last reading minus the bias estimate, IMU frame [rad/s]."""
        return np.array(self._rate)

    @property
    def heading_rad(self) -> float:
        """The direction the IMU's left axis faces about the vertical, from the world's x [rad] (drifts)."""
        w, x, y, z = self._q
        return math.atan2(-2 * (x * y - w * z), 1 - 2 * (x * x + z * z))
