"""The measurement vector x1..x6 of the Falling Risk model, from what the robot senses.

The definitions and units are those of ``falling_risk.limits``
(docs/measurements.md):

==  ===================================================  =====  ===========================
x   quantity                                             unit   sensed by
==  ===================================================  =====  ===========================
x1  ZMP error: measured minus reference ZMP, norm        m      the four limb force sensors
x2  COG tracking error: model COG minus reference, norm  m      joint encoders and the model
x3  torso posture error: tilt from its reference         rad    IMU
x4  torso angular rate: norm of roll and pitch rate      rad/s  IMU
x5  ground slope ahead                                   rad    laser scan
x6  step height ahead                                    m      laser scan
==  ===================================================  =====  ===========================

Sensor noise is Gaussian per quantity, seeded; a ZMP with no foot loaded is
NaN (the Falling Risk core reads it as a dropout, the worst case).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from falling_risk.limits import GaitLimits
from robot.sim.body import Robot
from robot.sim.sensors import BOTTOM_Z_M, CONTACT_FORCE_N, limb_loads, torso_rate_rad_s, torso_tilt_rad

#: The measurement vector's names, as the episode log's columns: the paper's x1..x6.
MEASUREMENTS = GaitLimits.paper().columns


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviation of the Gaussian noise on each sensed quantity."""

    zmp_m: float = 0.002
    cog_m: float = 0.002
    tilt_rad: float = 0.002
    rate_rad_s: float = 0.01


def support_shift_m(robot: Robot, planned_soles_m, loads=None) -> np.ndarray:
    """How far (x, y) [m] the loaded soles stand from where the gait planned them, on average.

    A robot measures its ZMP and COG relative to its feet, and its gait plans
    them relative to the planned feet; the two frames part as the robot
    slips or adjusts a step. Shifting the references by this puts them in
    the frame of the feet as they are. With no sole loaded (the contact
    solver leaves both unloaded for a 1 ms step now and then, and the
    biped's plan has no anchor in the world) both soles count: a shift of
    zero read a ZMP error of 1.9 m once. ``loads`` is
    :func:`robot.sim.sensors.limb_loads` of now, if already read.
    """
    loads = limb_loads(robot) if loads is None else loads
    loaded = [side for side in robot.soles if loads[f"{side}_sole"][1] >= CONTACT_FORCE_N] or list(robot.soles)
    return np.mean([robot.soles[side].getWorldTransform().multiply([0.0, 0.0, BOTTOM_Z_M["sole"]])[:2]
                    - planned_soles_m[side][:2] for side in loaded], axis=0)


def error_measurements(robot: Robot, zmp_m, zmp_reference_m, cog_reference_m, tilt_reference_rad: float,
                       noise: SensorNoise, rng: np.random.Generator, support_shift=(0.0, 0.0)) -> np.ndarray:
    """x1..x4 now, from the sensors and the references of the gait.

    ``zmp_m`` is the measured ZMP (x, y), from a :class:`robot.sim.sensors.ZmpFilter`;
    ``support_shift`` moves the ZMP and COG references with the feet
    (:func:`support_shift_m`).
    """
    zmp = np.asarray(zmp_m, dtype=float) - support_shift + rng.normal(0.0, noise.zmp_m, 2)
    cog = robot.skeleton.getCOM()[:2] - support_shift + rng.normal(0.0, noise.cog_m, 2)
    tilt = torso_tilt_rad(robot) + rng.normal(0.0, noise.tilt_rad)
    rate = torso_rate_rad_s(robot) + rng.normal(0.0, noise.rate_rad_s)
    return np.array([
        np.linalg.norm(zmp - np.asarray(zmp_reference_m)[:2]),
        np.linalg.norm(cog - np.asarray(cog_reference_m)[:2]),
        abs(tilt - tilt_reference_rad),
        abs(rate),
    ])
