"""Capture-point balance: the COG velocity estimator and the feedback laws, on known pendulum motions."""

import math

import numpy as np
import pytest

from robot.estimation.com import LipmComEstimator
from robot.gait.balance import capture_point_error_m, desired_zmp_offset_m, landing_shift_m
from robot.gait.biped import BipedWalker
from robot.sim.body import build_robot

OMEGA_1_S = math.sqrt(9.81 / 0.5)
PERIOD_S = 0.002


def pendulum_walk(seconds=6.0, noise_m=0.0005, zmp_noise_m=0.002, seed=0):
    """A LIPM swaying from foothold to foothold 0.12 m apart every 0.5 s, its ZMP steering its capture point
    there, and its noisy readings."""
    rng = np.random.default_rng(seed)
    c, v = np.zeros(2), np.array([0.1, 0.0])
    truth, readings = [], []
    for k in range(int(seconds / PERIOD_S)):
        foothold = np.array([0.1 * k * PERIOD_S, 0.06 if (k * PERIOD_S) % 1.0 < 0.5 else -0.06])
        xi = c + v / OMEGA_1_S
        zmp = xi + 0.5 * (xi - foothold)  # xi' = -omega (xi - foothold) / 2
        v = v + PERIOD_S * OMEGA_1_S**2 * (c - zmp)
        c = c + PERIOD_S * v
        truth.append((c.copy(), v.copy()))
        readings.append((c + rng.normal(0, noise_m, 2), zmp + rng.normal(0, zmp_noise_m, 2)))
    return truth, readings


def test_the_estimator_gives_the_cog_velocity_without_differencing_the_noisy_cog():
    truth, readings = pendulum_walk()
    estimator = LipmComEstimator(OMEGA_1_S)
    estimator.reset(truth[0][0], truth[0][1])
    errors, differenced = [], []
    for k, ((c, v), (cog, zmp)) in enumerate(zip(truth, readings)):
        estimator.update(cog, zmp, PERIOD_S)
        errors.append(estimator.velocity_mps - v)
        if k:
            differenced.append((cog - readings[k - 1][0]) / PERIOD_S - v)
    rms = np.sqrt(np.mean(np.square(errors[500:]), axis=0))
    assert np.all(rms < 0.02)  # [m/s]
    assert np.all(rms < np.sqrt(np.mean(np.square(differenced), axis=0)) / 10)


def test_the_capture_point_is_the_cog_plus_its_velocity_over_omega():
    estimator = LipmComEstimator(OMEGA_1_S)
    estimator.reset([0.1, 0.0], [0.2, -0.1])
    np.testing.assert_allclose(estimator.capture_point_m, [0.1 + 0.2 / OMEGA_1_S, -0.1 / OMEGA_1_S])


def test_without_a_force_reading_it_coasts_at_its_velocity():
    estimator = LipmComEstimator(OMEGA_1_S)
    estimator.reset([0.0, 0.0], [0.1, 0.0])
    estimator.update([0.0002, 0.0], [np.nan, np.nan], PERIOD_S)
    assert estimator.velocity_mps[0] == pytest.approx(0.1, abs=0.01)


def test_a_non_finite_cog_is_refused():
    with pytest.raises(ValueError, match="cog_m"):
        LipmComEstimator(OMEGA_1_S).update([np.nan, 0.0], [0.0, 0.0], PERIOD_S)


def test_the_error_is_read_in_the_walking_frame_from_each_support():
    # The robot has turned by 90 degrees in the odometry frame: a capture point 0.02 m along the odometry's
    # +y from its support is 0.02 m ahead in the walking frame.
    error = capture_point_error_m([5.0, 3.02], [5.0, 3.0], math.pi / 2, [0.0, 0.0], [0.0, 0.0])
    np.testing.assert_allclose(error, [0.02, 0.0], atol=1e-12)


def test_the_zmp_offset_makes_the_error_decay_until_it_reaches_the_sole_edge():
    error = np.array([0.004, -0.01])
    free = desired_zmp_offset_m(error, OMEGA_1_S, OMEGA_1_S, [-0.05, -0.05], [0.05, 0.05])
    np.testing.assert_allclose(free, 2 * error)
    # the pendulum under that ZMP: xi' = omega (xi - p) = -omega e
    assert np.all(np.abs(error + PERIOD_S * OMEGA_1_S * (error - free)) < np.abs(error))
    clamped = desired_zmp_offset_m(error, OMEGA_1_S, OMEGA_1_S, [-0.005, -0.005], [0.005, 0.005])
    np.testing.assert_allclose(clamped, [0.005, -0.005])


def test_the_landing_moves_only_by_what_the_ankle_cannot_take_back_and_more_with_more_time_left():
    small = landing_shift_m([0.0, 0.01], [0.0, 0.02], OMEGA_1_S, OMEGA_1_S, 0.4)
    assert abs(small[1]) < 0.01  # the sole brings it back: the error decays
    big = [landing_shift_m([0.0, 0.03], [0.0, 0.02], OMEGA_1_S, OMEGA_1_S, t)[1] for t in (0.1, 0.3, 0.5)]
    assert 0.03 < big[0] < big[1] < big[2]
    assert landing_shift_m([0.0, -0.03], [0.0, -0.02], OMEGA_1_S, OMEGA_1_S, 0.3)[1] == pytest.approx(-big[1])


@pytest.mark.parametrize("option, value", [("stance_damping_nm_s_per_rad", 0.0), ("capture_decay_1_s", -1.0),
                                           ("zmp_margin", 1.5), ("step_shift_s", float("nan"))])
def test_a_wrong_walker_setting_is_named(option, value):
    with pytest.raises(ValueError, match=option):
        BipedWalker(build_robot(), **{option: value})
