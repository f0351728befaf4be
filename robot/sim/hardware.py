"""The robot's sensor hardware, simulated: a torso IMU, four limb-end force/torque sensors and the joint encoders.

This module and :mod:`robot.sim.world` are the only robot code that reads
the simulator's state for the controllers; everything a controller or a
measurement uses comes out of it as a :class:`SensorReading`, noisy,
quantised and late, and goes through the state estimator
(:mod:`robot.estimation`). The episode's ground truth and end check read
the simulator too, but only for the log and for ending the episode.

* **IMU** at the torso frame's origin, axes along the torso's. The gyro
  reads the angular velocity in the IMU frame, plus white noise, plus a bias
  that starts at a drawn value and random-walks. The accelerometer reads the
  specific force (linear acceleration minus gravity) in the IMU frame, plus
  white noise and a constant drawn bias. The acceleration is the change of
  the IMU point's velocity over the physics step: DART applies contact
  impulses as velocity jumps, so the body's acceleration
  (``getLinearAcceleration``) misses the ground's push and would read free
  fall on a robot standing still.
* **Force/torque** sensors between each limb and its end (the weld joint
  whose transmitted wrench ``getWrenchToChildBodyNode`` gives:
  [torque; force] in the end's frame, at its origin), plus white noise.
* **Encoders**: the actuated joint angles quantised to ``encoder_bits`` per
  turn, with white noise of ``encoder_noise_counts`` counts.

Every sample goes into a ring buffer and comes out ``latency_s`` later (the
serial bus and the sensor's own filters). Noise density follows the
discrete-time convention of IMU simulators (Kalibr, Gazebo): white noise of
density N [unit / sqrt(Hz)] sampled every dt has a standard deviation of
N / sqrt(dt). The sources of the defaults are in docs/simulation.md
(*Sensor hardware*).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, fields

import numpy as np

from robot.sim.body import Robot
from robot.sim.world import GRAVITY_MPS2

_DEG = math.pi / 180.0
_G_MPS2 = 9.80665  # standard gravity, the unit "g" of the accelerometer's datasheet
_GRAVITY_UP_MPS2 = np.array([0.0, 0.0, GRAVITY_MPS2])  # what an accelerometer at rest reads, in the world


@dataclass(frozen=True)
class SensorSpec:
    """The sensors' noise, bias, resolution and latency; the defaults are those of a small humanoid's parts.

    Parameters
    ----------
    gyro_noise_density_rad_s_sqrt_hz : float
        Gyro white noise: Bosch BMI088, 0.014 deg/s/sqrt(Hz).
    gyro_bias_initial_rad_s : float
        Standard deviation of each gyro axis's bias at the start: what is
        left of a standstill calibration at power-up after the part warms
        by about 3 K (BMI088 offset temperature drift, 0.015 deg/s/K: 0.05 deg/s).
    gyro_bias_walk_rad_s_sqrt_s : float
        Rate random walk of the gyro bias: the BMI088's 2 deg/h bias stability
        reached over about 100 s, (2 deg/h) / sqrt(100 s).
    accel_noise_density_mps2_sqrt_hz : float
        Accelerometer white noise: BMI088, 175 ug/sqrt(Hz).
    accel_bias_mps2 : float
        Standard deviation of each accelerometer axis's bias: 3 mg, a
        calibrated part's residual offset (BMI088 raw offset 20 mg, drift
        0.2 mg/K).
    force_noise_n, torque_noise_nm : float
        White noise of each force and torque axis of a limb-end sensor: a
        small six-axis strain-gauge sensor (ATI Mini45: 1/16 N and 1/752 N m
        resolution; the noise of a robot's foot sensors a few counts of that,
        0.3 N and 0.01 N m here).
    encoder_bits : int
        Counts per turn of the joint encoders: 12, the magnetic absolute
        encoder of a Dynamixel X-series servo (4096 per turn).
    encoder_noise_counts : float
        White noise of an encoder reading, in counts.
    latency_s : float
        How late every reading arrives [s]: 3 ms, a 1-4 Mbit/s servo and
        sensor bus read once per 1-2 ms control period plus the IMU's filter delay.
    """

    gyro_noise_density_rad_s_sqrt_hz: float = 0.014 * _DEG
    gyro_bias_initial_rad_s: float = 0.05 * _DEG
    gyro_bias_walk_rad_s_sqrt_s: float = 2.0 / 3600.0 * _DEG / 10.0
    accel_noise_density_mps2_sqrt_hz: float = 175e-6 * _G_MPS2
    accel_bias_mps2: float = 3e-3 * _G_MPS2
    force_noise_n: float = 0.3
    torque_noise_nm: float = 0.01
    encoder_bits: int = 12
    encoder_noise_counts: float = 0.5
    latency_s: float = 0.003

    def __post_init__(self):
        for item in fields(self):
            value = getattr(self, item.name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"{item.name}: must be a finite number >= 0, got {value!r}")
        if not (isinstance(self.encoder_bits, int) and self.encoder_bits >= 1):
            raise ValueError(f"encoder_bits: must be a whole number >= 1, got {self.encoder_bits!r}")

    @classmethod
    def ideal(cls) -> SensorSpec:
        """Sensors with no noise, bias, quantisation step worth mentioning (24 bits) or latency: for checks.

        Returns
        -------
        SensorSpec
        """
        return cls(gyro_noise_density_rad_s_sqrt_hz=0.0, gyro_bias_initial_rad_s=0.0, gyro_bias_walk_rad_s_sqrt_s=0.0,
                   accel_noise_density_mps2_sqrt_hz=0.0, accel_bias_mps2=0.0, force_noise_n=0.0, torque_noise_nm=0.0,
                   encoder_bits=24, encoder_noise_counts=0.0, latency_s=0.0)

    @property
    def encoder_step_rad(self) -> float:
        """One encoder count [rad]."""
        return 2 * math.pi / 2**self.encoder_bits


@dataclass(frozen=True)
class SensorReading:
    """One sample of every sensor, as the controller receives it.

    Parameters
    ----------
    time_s : float
        When the sample was taken (the simulation time; it arrives ``latency_s`` later).
    gyro_rad_s : numpy.ndarray
        Angular velocity in the IMU frame [rad/s].
    accel_mps2 : numpy.ndarray
        Specific force in the IMU frame [m/s^2] (about (0, 0, 9.81) standing upright).
    wrenches : dict
        Limb end (``left_sole``, ``right_sole``, ``left_hand``, ``right_hand``) -> six numbers,
        [torque [N m]; force [N]] that the limb transmits to its end, in the end's frame at its origin.
    joint_angles_rad : numpy.ndarray
        The actuated joints, in actuated DOF order (sorted DOF index) [rad].
    """

    time_s: float
    gyro_rad_s: np.ndarray
    accel_mps2: np.ndarray
    wrenches: dict
    joint_angles_rad: np.ndarray


class SensorHardware:
    """The sensors of one simulated robot: :meth:`sample` them after every physics step.

    Parameters
    ----------
    robot : Robot
        The simulated robot (the only place its true state is read).
    time_step_s : float
        How often :meth:`sample` is called [s] (the physics step).
    spec : SensorSpec
    rng : numpy.random.Generator
        The episode's generator: the biases are drawn from it here, the noise at every sample.
    """

    def __init__(self, robot: Robot, time_step_s: float, spec: SensorSpec | None = None,
                 rng: np.random.Generator | None = None):
        self.spec = spec = spec or SensorSpec()
        self.time_step_s = float(time_step_s)
        self._robot = robot
        self._rng = rng if rng is not None else np.random.default_rng(0)
        self._ends = list(robot.limb_ends().items())
        self._names = [name for name, _ in self._ends]
        self._welds = [body.getParentJoint() for _, body in self._ends]  # the force/torque sensors
        self._actuated = np.array(sorted(robot.dof.values()))
        self.gyro_bias_rad_s = self._rng.normal(0.0, spec.gyro_bias_initial_rad_s, 3)  #: the true bias now
        self.accel_bias_mps2 = self._rng.normal(0.0, spec.accel_bias_mps2, 3)  #: the true bias
        root_dt = math.sqrt(self.time_step_s)
        self._scale = np.concatenate([
            np.full(3, spec.gyro_noise_density_rad_s_sqrt_hz / root_dt),
            np.full(3, spec.accel_noise_density_mps2_sqrt_hz / root_dt),
            np.tile(np.r_[np.full(3, spec.torque_noise_nm), np.full(3, spec.force_noise_n)], len(self._ends)),
            np.full(len(self._actuated), spec.encoder_noise_counts * spec.encoder_step_rad),
        ])
        self._walk_rad_s = spec.gyro_bias_walk_rad_s_sqrt_s * root_dt
        self._velocity_mps = self._imu_velocity_mps()
        self._buffer: deque[SensorReading] = deque(maxlen=self.latency_steps + 1)
        self._listeners = []

    @property
    def latency_steps(self) -> int:
        """The latency in samples."""
        return round(self.spec.latency_s / self.time_step_s)

    def subscribe(self, listener) -> None:
        """Call ``listener(reading)`` with every reading as it arrives (the one ``latency_s`` old).

        Parameters
        ----------
        listener : callable
            Takes a :class:`SensorReading` (a state estimator's ``on_reading``).
        """
        self._listeners.append(listener)

    def sample(self, time_s: float) -> SensorReading:
        """Sample every sensor at ``time_s`` (after a physics step); hand on the reading that arrives now.

        Parameters
        ----------
        time_s : float
            The simulation time [s].

        Returns
        -------
        SensorReading
            The one sampled ``latency_s`` ago (the oldest there is, at the start), also given to the listeners.
        """
        spec, rng = self.spec, self._rng
        noise = self._scale * rng.standard_normal(self._scale.size)
        torso = self._robot.torso
        rotation = torso.getTransform().rotation()
        velocity = self._imu_velocity_mps()
        acceleration = (velocity - self._velocity_mps) / self.time_step_s
        self._velocity_mps = velocity
        self.gyro_bias_rad_s = self.gyro_bias_rad_s + self._walk_rad_s * rng.standard_normal(3)
        gyro = rotation.T @ torso.getAngularVelocity() + self.gyro_bias_rad_s + noise[:3]
        accel = rotation.T @ (acceleration + _GRAVITY_UP_MPS2) + self.accel_bias_mps2 + noise[3:6]
        ends = 6 + 6 * len(self._welds)
        wrenches = np.array([weld.getWrenchToChildBodyNode() for weld in self._welds]) + noise[6:ends].reshape(-1, 6)
        angles = self._robot.skeleton.getPositions()[self._actuated] + noise[ends:]
        step = spec.encoder_step_rad
        self._buffer.append(SensorReading(float(time_s), gyro, accel, dict(zip(self._names, wrenches)),
                                          np.round(angles / step) * step))
        reading = self._buffer[0]
        for listener in self._listeners:
            listener(reading)
        return reading

    def laser_scan(self, laser):
        """A scan of ``laser`` (a :class:`robot.sim.laser.LaserRangeFinder`) cast from where the head is: the
        physics of the sensor. The robot places its ranges from where it estimates its head to be.

        Parameters
        ----------
        laser : LaserRangeFinder
            The neck-mounted laser.

        Returns
        -------
        Scan
            In the world, from the true head pose.
        """
        return laser.scan(self._robot.head.getTransform())

    def _imu_velocity_mps(self) -> np.ndarray:
        """The IMU point's (the torso frame origin's) linear velocity in the world [m/s]."""
        return np.asarray(self._robot.torso.getLinearVelocity(), dtype=float)
