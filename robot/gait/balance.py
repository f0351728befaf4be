"""Capture-point (DCM) balance of the biped: the ZMP it asks of its soles, and where the swing foot must land.

The linear inverted pendulum's divergent component, the capture point
xi = c + c' / omega, moves away from the ZMP p: xi' = omega (xi - p). A
capture-point error e = xi - xi_ref therefore decays at a rate k when the
soles put the ZMP at

    p_d = p_ref + (1 + k / omega) e

(Englsberger, Ott and Albu-Schaeffer, "Three-dimensional bipedal walking
control based on divergent component of motion", IEEE T-RO 2015). The ZMP
can only be where a sole is: :func:`desired_zmp_offset_m` clamps the offset
to the support. Beyond that, only a step helps: with the ZMP held at its
limit the error grows as e^(omega t) until touch-down, and
:func:`landing_shift_m` moves the landing by the error predicted there, so
that the capture point stands over the new sole as the plan has it
(Pratt et al.'s capture point, Koolen et al. 2012 for the step).

Everything here is relative to the support (the stance sole, or the mean of
both soles), so neither the plan's frame nor the leg odometry's drift
enters.
"""

from __future__ import annotations

import math

import numpy as np


def capture_point_error_m(estimated_xi_m, estimated_support_m, heading_rad: float,
                          reference_xi_m, reference_support_m) -> np.ndarray:
    """The capture point's error (x, y) [m] in the walking frame: estimate minus plan, each from its support.

    Parameters
    ----------
    estimated_xi_m, estimated_support_m : array_like
        The estimated capture point and support point (x, y) in the odometry frame [m].
    heading_rad : float
        The robot's estimated heading in the odometry frame (the plan walks along its own x).
    reference_xi_m, reference_support_m : array_like
        The plan's capture point and support point (x, y) [m].

    Examples
    --------
    >>> capture_point_error_m([1.0, 0.02], [1.0, 0.0], 0.0, [0.0, 0.0], [0.0, 0.0]).round(3)
    array([0.  , 0.02])
    """
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    estimated = np.asarray(estimated_xi_m, dtype=float)[:2] - np.asarray(estimated_support_m, dtype=float)[:2]
    walking = np.array([c * estimated[0] + s * estimated[1], -s * estimated[0] + c * estimated[1]])
    return walking - (np.asarray(reference_xi_m, dtype=float)[:2] - np.asarray(reference_support_m, dtype=float)[:2])


def desired_zmp_offset_m(error_m, omega_1_s: float, decay_1_s: float, low_m, high_m) -> np.ndarray:
    """The ZMP offset (x, y) [m] from the plan's ZMP that makes the capture-point error decay at ``decay_1_s``.

    Parameters
    ----------
    error_m : array_like
        The capture point's error (x, y) [m].
    omega_1_s, decay_1_s : float
        The pendulum's sqrt(g / z_c) and the error's wanted decay rate [1/s].
    low_m, high_m : array_like
        The offsets (x, y) [m] that keep the ZMP inside the support.

    Examples
    --------
    >>> desired_zmp_offset_m([0.01, 0.05], 4.0, 4.0, [-0.05, -0.04], [0.05, 0.04])
    array([0.02, 0.04])
    """
    return np.clip((1 + decay_1_s / omega_1_s) * np.asarray(error_m, dtype=float), low_m, high_m)


def landing_shift_m(error_m, offset_m, omega_1_s: float, decay_1_s: float, remaining_s: float) -> np.ndarray:
    """How far (x, y) [m] to move the swing foot's landing: the capture-point error predicted at touch-down.

    Where the ZMP offset is not clamped, or clamped but still beyond the
    capture point (so that it brings it back, if more slowly), the error
    decays as e^(-k t); where it is held at a limit d short of the capture
    point the error grows as d + (e - d) e^(omega t).

    Parameters
    ----------
    error_m, offset_m : array_like
        The capture point's error now and the (clamped) ZMP offset that the soles are asked for (x, y) [m].
    omega_1_s, decay_1_s : float
        As for :func:`desired_zmp_offset_m`.
    remaining_s : float
        Time left until touch-down [s].

    Examples
    --------
    >>> landing_shift_m([0.0, 0.03], [0.0, 0.06], 4.0, 4.0, 0.5).round(4)  # the ankle still holds it
    array([0.    , 0.0041])
    >>> landing_shift_m([0.0, 0.03], [0.0, 0.02], 4.0, 4.0, 0.5).round(4)  # it does not: step out
    array([0.    , 0.0939])
    """
    error = np.asarray(error_m, dtype=float)
    offset = np.asarray(offset_m, dtype=float)
    held = np.isclose(offset, (1 + decay_1_s / omega_1_s) * error) | (offset * error >= error**2)
    remaining_s = max(remaining_s, 0.0)
    return np.where(held, error * math.exp(-decay_1_s * remaining_s),
                    offset + (error - offset) * math.exp(omega_1_s * remaining_s))
