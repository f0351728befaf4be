"""The measurement vector x1..x6 of the Falling Risk model, from what the robot senses.

The definitions and units are those of ``falling_risk.limits``
(docs/measurements.md):

==  ==================================================  =====  ===========================
x   quantity                                            unit   sensed by
==  ==================================================  =====  ===========================
x1  ZMP error: measured minus reference ZMP, norm       m      the four limb force sensors
x2  COG tracking error: model COG minus reference, norm m      joint encoders and the model
x3  torso posture error: tilt from its reference        rad    IMU
x4  torso angular rate: norm of roll and pitch rate     rad/s  IMU
x5  ground slope ahead                                  rad    laser scan
x6  step height ahead                                   m      laser scan
==  ==================================================  =====  ===========================

Sensor noise is Gaussian per quantity, seeded; a ZMP with no foot loaded is
NaN (the Falling Risk core reads it as a dropout, the worst case).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robot.body import Robot
from robot.sensors import torso_rate_rad_s, torso_tilt_rad


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviation of the Gaussian noise on each sensed quantity."""

    zmp_m: float = 0.002
    cog_m: float = 0.002
    tilt_rad: float = 0.002
    rate_rad_s: float = 0.01


def error_measurements(robot: Robot, zmp_m, zmp_reference_m, cog_reference_m, tilt_reference_rad: float,
                       noise: SensorNoise, rng: np.random.Generator) -> np.ndarray:
    """x1..x4 now, from the sensors and the references of the gait.

    ``zmp_m`` is the measured ZMP (x, y), from a :class:`robot.sensors.ZmpFilter`.
    """
    zmp = np.asarray(zmp_m, dtype=float) + rng.normal(0.0, noise.zmp_m, 2)
    cog = robot.skeleton.getCOM()[:2] + rng.normal(0.0, noise.cog_m, 2)
    tilt = torso_tilt_rad(robot) + rng.normal(0.0, noise.tilt_rad)
    rate = torso_rate_rad_s(robot) + rng.normal(0.0, noise.rate_rad_s)
    return np.array([
        np.linalg.norm(zmp - np.asarray(zmp_reference_m)[:2]),
        np.linalg.norm(cog - np.asarray(cog_reference_m)[:2]),
        abs(tilt - tilt_reference_rad),
        abs(rate),
    ])
