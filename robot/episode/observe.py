"""Observe: what the robot senses every control period, its measurement vector x1..x6, and what the policy sees.

:class:`Senses` holds what the robot knows of itself (the state estimator,
:mod:`robot.estimation`, fed by the sensor hardware), the ZMP filter on its
limb loads and the laser, and turns one control period's readings into an
:class:`Observation`. :class:`PolicyView` gathers what the policy decides
on at the next decision point: the x1..x4 samples since the last one and
the latest laser scan. Everything is in the estimate's odometry frame: the
COG the next step is placed from is the body model's, as x2 takes it
(:mod:`robot.episode.measurements`), and the laser's ranges, cast by the
hardware from where the head really is, are placed from where the robot
estimates its head to be. The privileged ground truth
(:mod:`robot.episode.ground_truth`) is left to the log.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from robot.episode.measurements import SensorNoise, error_measurements, support_shift_m
from robot.episode.policy import DecisionPoint
from robot.estimation.state import StateEstimator
from robot.estimation.zmp import ZmpFilter
from robot.gait.switcher import TRANSITION, GaitSwitcher
from robot.sim.hardware import SensorHardware, SensorSpec
from robot.sim.laser import LaserRangeFinder, Scan, terrain_ahead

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
        The estimated limb loads of now (:meth:`robot.estimation.state.StateEstimator.limb_loads`).
    support_shift_m : numpy.ndarray
        How far (x, y) [m] the loaded soles stand from where the gait planned them.
    """

    x: tuple
    next_step_x_m: float
    loads: dict
    support_shift_m: np.ndarray


def attach_sensing(sim, start_positions, spec: SensorSpec | None = None,
                   rng: np.random.Generator | None = None) -> tuple[SensorHardware, StateEstimator]:
    """Sensor hardware on ``sim``'s robot, sampled after every physics step, feeding a new state estimator.

    Call it with the robot set down in ``start_positions``; it takes the
    first reading at once.

    Parameters
    ----------
    sim : robot.sim.world.Simulation
        The world with the robot.
    start_positions : array_like
        The pose the robot was set down in (the estimate's prior: see :class:`StateEstimator`).
    spec : SensorSpec, optional
        The sensors (the defaults of a small humanoid's parts).
    rng : numpy.random.Generator, optional
        The episode's generator (a new one of seed 0 by default).

    Returns
    -------
    tuple
        (:class:`SensorHardware`, :class:`StateEstimator`).
    """
    hardware = SensorHardware(sim.robot, sim.time_step_s, spec, rng)
    estimator = StateEstimator(start_positions)
    hardware.subscribe(estimator.on_reading)
    sim.after_step.append(hardware.sample)
    hardware.sample(sim.time_s)
    return hardware, estimator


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
    if len(samples) == 0:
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
    """What the robot senses in an episode: the state estimate, the ZMP filter on its limb loads, the laser.

    Parameters
    ----------
    ground : dartpy.dynamics.Skeleton
        The terrain the laser scans.
    estimator : StateEstimator
        Fed by the sensor hardware (:class:`robot.sim.hardware.SensorHardware`).
    noise : SensorNoise
        Extra noise on x1..x4.
    laser_noise_m : float
        Of the laser's ranges [m].
    rng : numpy.random.Generator
        The episode's generator: the extra noise and the laser's.
    """

    def __init__(self, ground, estimator: StateEstimator, noise: SensorNoise, laser_noise_m: float,
                 rng: np.random.Generator):
        self.laser = LaserRangeFinder([ground], noise_std_m=laser_noise_m, seed=rng)
        self.estimator = estimator
        self.rng = rng
        self.zmp = ZmpFilter()
        self.noise = noise
        self.view = PolicyView()  #: what the policy will decide on
        self._ahead = (np.nan, np.nan)  # x5, x6 of the latest scan

    def filter_zmp(self, period_s: float) -> None:
        """Feed the ZMP filter the estimated limb loads of now, ``period_s`` [s] after its last reading."""
        self.zmp.update(self.estimator.limb_loads(), period_s)

    def placed_scan(self, scan: Scan) -> Scan:
        """The hardware's ``scan`` (ranges cast from the true head pose) placed at the estimated head pose.

        Parameters
        ----------
        scan : Scan
            As :meth:`robot.sim.hardware.SensorHardware.laser_scan` casts it.

        Returns
        -------
        Scan
            The same ranges from the estimated head position along the beams turned by the estimated head attitude.
        """
        pose = self.estimator.head_pose()
        return replace(scan, origin_m=pose[:3, 3], directions=self.laser.directions @ pose[:3, :3].T)

    def observe(self, motion: GaitSwitcher, reference, scan: Scan | None) -> Observation:
        """Read the sensors: x1..x4 against the gait's ``reference``, and with a ``scan`` x5, x6.

        The samples go to :attr:`view`.

        Parameters
        ----------
        motion : GaitSwitcher
            The gait in use, its mode and its next step.
        reference : WalkReference or CrawlReference
            What the walker plans now.
        scan : Scan or None
            A laser scan the hardware cast now (every laser period), or None.

        Returns
        -------
        Observation
        """
        estimator = self.estimator
        next_step_x = float(estimator.cog_m[0]) + motion.step_length_m
        if scan is not None:
            self.view.scan = self.placed_scan(scan)
            x5, x6 = terrain_ahead(self.view.scan, [next_step_x])
            self._ahead = (float(x5[0]), float(x6[0]))
        loads = estimator.limb_loads()
        bottoms = estimator.limb_bottoms_m()
        shift = support_shift_m({side: bottoms[f"{side}_sole"] for side in reference.soles_m}, reference.soles_m,
                                loads)
        x = error_measurements(estimator, self.zmp.zmp_m, reference.zmp_m, reference.cog_position_m,
                               reference.torso_tilt_rad, self.noise, self.rng, shift)
        self.view.add(x, motion.mode)
        return Observation((*x, *self._ahead), next_step_x, loads, shift)
