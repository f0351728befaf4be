"""The measurement vector x1..x6 of the Falling Risk model, from what the robot senses, and x7, its own speed.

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

A learned model may read a seventh, x7 (:data:`SPEED`): the speed the
locomotion layer commands, above the slowest of Table I's range for the
gait (:func:`speed_reading_mps`). It is not sensed but known, and what
strategy II chooses; without it the risk of a step is the same at every
speed, while on rough ground and foam a step's fall rate rises with it.

Every quantity x1..x6 comes from the state estimator (:mod:`robot.estimation`),
which sees only the sensor hardware's noisy, late readings
(:mod:`robot.sim.hardware`); a ZMP with no foot loaded is NaN (the Falling
Risk core reads it as a dropout, the worst case).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from falling_risk.limits import GaitLimits, Measurement
from robot.locomotion.parameters import LocomotionParameters
from robot.sim.sensors import CONTACT_FORCE_N

#: The measurement vector's names, as the episode log's columns: the paper's x1..x6.
MEASUREMENTS = GaitLimits.paper().columns
#: x7: the commanded speed above the slowest of the gait's range (:func:`speed_reading_mps`).
SPEED = Measurement("X7", "commanded speed above the slowest of the gait's range (Table I: v_b0 / 2)", "m/s")
_TABLE_I = LocomotionParameters()


def speed_reading_mps(gait: str, speed_mps):
    """x7 of a gait at a commanded speed: the speed above the slowest of Table I's range for it.

    The reference is the slowest speed strategy II commands, v_b0 / 2 of Table I, so that eq. 2 reads the
    slowest walk as no speed at all (Pr(X7 = 1) = 0) and the top of the range, v_b0 above it, as x7_max. It is
    Table I's range whatever a run's parameters, as the readings a model was trained on.

    Parameters
    ----------
    gait : str
        A gait of Table I.
    speed_mps : float, numpy.ndarray or pandas.Series
        The commanded speed [m/s].

    Returns
    -------
    float, numpy.ndarray or pandas.Series
        x7 [m/s], of the type of ``speed_mps``.

    Examples
    --------
    >>> round(speed_reading_mps("biped", 0.08), 3), round(speed_reading_mps("quadruped", 0.0125), 4)
    (0.04, 0.0)
    """
    return speed_mps - _TABLE_I.speed_limits_mps(gait)[0]


def limits_with_speed(limits: GaitLimits) -> GaitLimits:
    """``limits`` and x7 (:data:`SPEED`), whose x_max per gait is the width of Table I's speed range, v_b0.

    Parameters
    ----------
    limits : GaitLimits
        The limits of x1..x6 (or any measured nodes without x7).

    Returns
    -------
    GaitLimits

    Examples
    --------
    >>> limits = limits_with_speed(GaitLimits.paper())
    >>> limits.columns[-1], limits.x_max["biped"][-1], limits.x_max["quadruped"][-1]
    ('x7', 0.08, 0.025)
    """
    low, high = _TABLE_I.speed_range
    width = {gait: (high - low) * _TABLE_I.initial_speed_mps[gait] for gait in limits.gaits}
    return GaitLimits((*limits.measurements, SPEED), {gait: (*limits.x_max[gait], width[gait]) for gait in limits.gaits})


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviation of extra Gaussian noise on each of x1..x4, on top of the sensor model.

    The readings already carry the noise, bias, quantisation and latency of
    the sensor hardware (:class:`robot.sim.hardware.SensorSpec`) through the
    state estimator, so the default adds nothing; a campaign draws these to
    vary how well the readings track the truth.
    """

    zmp_m: float = 0.0
    cog_m: float = 0.0
    tilt_rad: float = 0.0
    rate_rad_s: float = 0.0


def support_shift_m(soles_m, planned_soles_m, loads) -> np.ndarray:
    """How far (x, y) [m] the loaded soles stand from where the gait planned them, on average.

    A robot measures its ZMP and COG relative to its feet, and its gait plans
    them relative to the planned feet; the two frames part as the robot
    slips or adjusts a step. Shifting the references by this puts them in
    the frame of the feet as they are. With no sole loaded (the contact
    solver leaves both unloaded for a 1 ms step now and then, and the
    biped's plan has no anchor in the world) both soles count: a shift of
    zero read a ZMP error of 1.9 m once.

    Parameters
    ----------
    soles_m : dict
        Side -> the sole's bottom centre [m], as sensed (or, for the ground truth, as it is).
    planned_soles_m : dict
        Side -> where the gait planned it [m].
    loads : dict
        Limb end (``left_sole``, ...) -> (centre of pressure, normal force [N]).

    Returns
    -------
    numpy.ndarray
        (x, y) [m].
    """
    loaded = [side for side in soles_m if loads[f"{side}_sole"][1] >= CONTACT_FORCE_N] or list(soles_m)
    return np.mean([np.asarray(soles_m[side])[:2] - np.asarray(planned_soles_m[side])[:2] for side in loaded], axis=0)


def error_measurements(sensed, zmp_m, zmp_reference_m, cog_reference_m, tilt_reference_rad: float,
                       noise: SensorNoise, rng: np.random.Generator, support_shift=(0.0, 0.0)) -> np.ndarray:
    """x1..x4 now, from what the robot senses and the references of the gait.

    Parameters
    ----------
    sensed : robot.estimation.state.StateEstimator
        The COG of the body model in the encoder readings (x2), the torso's
        tilt (x3) and its roll-pitch rate from the gyro (x4).
    zmp_m : array_like
        The measured ZMP (x, y) [m], from a :class:`robot.estimation.zmp.ZmpFilter` of the estimated limb loads.
    zmp_reference_m, cog_reference_m : array_like
        The gait's planned ZMP and COG [m].
    tilt_reference_rad : float
        The torso tilt the gait holds [rad].
    noise : SensorNoise
        Extra noise on x1..x4.
    rng : numpy.random.Generator
        Draws that noise.
    support_shift : array_like
        Moves the ZMP and COG references with the feet (:func:`support_shift_m`) [m].

    Returns
    -------
    numpy.ndarray
        x1..x4 [m, m, rad, rad/s].
    """
    zmp = np.asarray(zmp_m, dtype=float) - support_shift + rng.normal(0.0, noise.zmp_m, 2)
    cog = sensed.cog_m[:2] - support_shift + rng.normal(0.0, noise.cog_m, 2)
    tilt = sensed.tilt_angle_rad + rng.normal(0.0, noise.tilt_rad)
    rate = float(np.hypot(*sensed.tilt_rate_rad_s)) + rng.normal(0.0, noise.rate_rad_s)
    return np.array([
        np.linalg.norm(zmp - np.asarray(zmp_reference_m)[:2]),
        np.linalg.norm(cog - np.asarray(cog_reference_m)[:2]),
        abs(tilt - tilt_reference_rad),
        abs(rate),
    ])
