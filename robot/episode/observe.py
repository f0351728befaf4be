"""Observe: what the robot senses every control period, its measurement vector x1..x6, and what the policy sees.

:class:`Senses` holds the sensors an episode reads (the force sensors' ZMP
filter, the laser, the seeded sensor noise) and turns one control period's
readings into an :class:`Observation`. :class:`PolicyView` gathers what the
policy decides on at the next decision point: the x1..x4 samples since the
last one and the latest laser scan. The COG the next step is placed from
is the body model's, as x2 takes it (:mod:`robot.episode.measurements`);
the privileged ground truth (:mod:`robot.episode.ground_truth`) is left to
the log.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robot.episode.measurements import SensorNoise, error_measurements, support_shift_m
from robot.episode.policy import DecisionPoint
from robot.gait.switcher import TRANSITION, GaitSwitcher
from robot.sim.body import Robot
from robot.sim.laser import LaserRangeFinder, Scan, terrain_ahead
from robot.sim.sensors import ZmpFilter, limb_loads

#: A decision waits for this many measurement samples since the last one (and a first laser scan),
#: so that a walker that has just started (standing, or after a transition) decides on what it senses.
MIN_SAMPLES = 5


@dataclass(frozen=True)
class Observation:
    """One control period's readings.

    Parameters
    ----------
    x : tuple of float
        x1..x6 as logged: x1..x4 of now, x5 and x6 from the latest scan.
    next_step_x_m : float
        Where the next step lands along x [m] (the COG plus the walker's
        step length), at which the laser reads x5 and x6.
    loads : dict
        :func:`robot.sim.sensors.limb_loads` of now.
    support_shift_m : numpy.ndarray
        How far (x, y) [m] the loaded soles stand from where the gait planned them.
    """

    x: tuple
    next_step_x_m: float
    loads: dict
    support_shift_m: np.ndarray


def mean_errors(samples) -> np.ndarray:
    """x1..x4 averaged over the samples since the last decision point.

    One 20 ms sample of a chattering contact is mostly noise; the layer
    decides once per step, on the step's average. A quantity missing in some
    samples (a ZMP with no limb loaded) is averaged over the others; missing
    in all of them, or with no sample yet, it is NaN, which the Falling Risk
    forecast reads as the worst case.

    Parameters
    ----------
    samples : sequence of numpy.ndarray
        x1..x4, one array per control period.

    Returns
    -------
    numpy.ndarray
        Four means.
    """
    if not samples:
        return np.full(4, np.nan)
    samples = np.asarray(samples)
    counts = np.isfinite(samples).sum(axis=0)
    sums = np.where(np.isfinite(samples), samples, 0.0).sum(axis=0)
    return np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)


class PolicyView:
    """What the policy sees at the next decision point: the x1..x4 samples since the last one, the latest scan."""

    def __init__(self):
        self.samples: list[np.ndarray] = []
        self.scan: Scan | None = None

    def add(self, errors: np.ndarray, mode: str) -> None:
        """Keep one period's x1..x4; a transition drops them: the walker that takes over decides on its own."""
        if mode == TRANSITION:
            self.clear()
        else:
            self.samples.append(errors)

    def clear(self) -> None:
        """Drop the samples: after a decision, the next one decides on its own."""
        self.samples = []

    def ready(self) -> bool:
        """True once there is a scan and :data:`MIN_SAMPLES` samples to decide on."""
        return self.scan is not None and len(self.samples) >= MIN_SAMPLES

    def point(self, time_s: float, gait: str, speed_mps: float, cog_x_m: float) -> DecisionPoint:
        """The decision point of now, on the samples' mean (:func:`mean_errors`) and the latest scan."""
        return DecisionPoint(time_s, gait, speed_mps, cog_x_m, mean_errors(self.samples), self.scan)


class Senses:
    """The sensors of an episode: the ZMP filter on the force sensors, the laser, the seeded sensor noise.

    Parameters
    ----------
    ground : dartpy.dynamics.Skeleton
        The terrain the laser scans.
    noise : SensorNoise
        Of x1..x4.
    laser_noise_m : float
        Of the laser's ranges [m].
    seed : int
        Of the sensor noise and of the laser's noise.
    """

    def __init__(self, ground, noise: SensorNoise, laser_noise_m: float, seed: int):
        self.laser = LaserRangeFinder([ground], noise_std_m=laser_noise_m, seed=seed)
        self.rng = np.random.default_rng(seed)
        self.zmp = ZmpFilter()
        self.noise = noise
        self.view = PolicyView()  #: what the policy will decide on
        self._ahead = (np.nan, np.nan)  # x5, x6 of the latest scan

    def filter_zmp(self, robot: Robot, period_s: float) -> None:
        """Feed the ZMP filter the limb forces of now, ``period_s`` [s] after its last reading."""
        self.zmp.update(robot, period_s)

    def observe(self, robot: Robot, motion: GaitSwitcher, reference, scan: bool) -> Observation:
        """Read the sensors: x1..x4 against the gait's ``reference``, and with ``scan`` a laser scan for x5, x6.

        The samples go to :attr:`view`.

        Parameters
        ----------
        robot : Robot
        motion : GaitSwitcher
            The gait in use, its mode and its next step.
        reference : WalkReference or CrawlReference
            What the walker plans now.
        scan : bool
            Scan with the laser now (every laser period).

        Returns
        -------
        Observation
        """
        next_step_x = robot.skeleton.getCOM()[0] + motion.step_length_m
        if scan:
            self.view.scan = self.laser.scan(robot.head.getWorldTransform())
            x5, x6 = terrain_ahead(self.view.scan, [next_step_x])
            self._ahead = (float(x5[0]), float(x6[0]))
        loads = limb_loads(robot)
        shift = support_shift_m(robot, reference.soles_m, loads)
        x = error_measurements(robot, self.zmp.zmp_m, reference.zmp_m, reference.cog_position_m,
                               reference.torso_tilt_rad, self.noise, self.rng, shift)
        self.view.add(x, motion.mode)
        return Observation((*x, *self._ahead), next_step_x, loads, shift)
