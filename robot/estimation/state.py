"""The robot's estimate of its own state, from its sensor readings and the nominal body model.

A :class:`StateEstimator` takes every sensor reading as it arrives
(:meth:`~StateEstimator.on_reading`: the attitude filter runs on every IMU
sample) and, when asked, poses the nominal body model
(:func:`robot.sim.body.build_robot`, never simulated) in the encoder
readings, hung from the pelvis attitude that the IMU's attitude and the
lumbar angles give. From that pose and the force/torque readings it
answers, in the *odometry frame*:

* the limb loads: each limb end's normal force and centre of pressure, its
  vertical force, and each sole's pressure moment;
* where the limb ends, the COG and the head are;
* the torso's tilt, its rates (the gyro minus its bias estimate: no
  differences of noisy signals) and its heading.

The odometry frame is the world as the robot was set down in its start
pose (the pose its first controller commands): the estimate starts at that
pose's pelvis position and torso attitude (whose tilt the attitude filter
then levels from the accelerometer), and from there leg odometry places
the pelvis: a limb end in contact is taken to stay where it touched down,
and the pelvis is where those ends, weighted by their loads, put it. The
frame drifts as the limbs slip, and turns as the heading drifts.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from robot.estimation.attitude import GRAVITY_MPS2, AttitudeFilter
from robot.sim.body import SIDES, Robot, build_robot
from robot.sim.sensors import BOTTOM_Z_M, CONTACT_FORCE_N

LIMB_ENDS = ("left_sole", "right_sole", "left_hand", "right_hand")


class StateEstimator:
    """What the robot knows of itself; :meth:`on_reading` it every sensor reading.

    Parameters
    ----------
    start_positions : array_like
        The generalised positions of the start pose the robot is set down in (pelvis free joint included): the
        prior of the pelvis position and of the torso's attitude.
    attitude : AttitudeFilter, optional
        The torso IMU's attitude filter; by default one with its default gains and the start pose's attitude
        as its prior.
    model : Robot, optional
        The nominal body model to pose (a new :func:`~robot.sim.body.build_robot` by default); not a simulated one.
    contact_filter_s : float
        Low-pass time constant [s] of the normal forces that tell the leg odometry which limb ends stand.
    wrench_samples : int
        How many of the last force/torque readings are averaged: 2, one 2 ms controller period of 1 ms samples.
    """

    def __init__(self, start_positions, attitude: AttitudeFilter | None = None, model: Robot | None = None,
                 contact_filter_s: float = 0.02, wrench_samples: int = 2):
        self.contact_filter_s = contact_filter_s
        self.model = model or build_robot()
        start = np.asarray(start_positions, dtype=float)
        self.model.skeleton.setPositions(start)
        self.attitude = attitude or AttitudeFilter(initial_rotation=self.model.torso.getTransform().rotation())
        self._model_ends = [self.model.limb_ends()[name] for name in LIMB_ENDS]
        self._weights_n = np.array([model_end.getMass() * GRAVITY_MPS2 for model_end in self._model_ends])
        self._bottoms_m = [np.array([0.0, 0.0, BOTTOM_Z_M[name.split("_")[1]]]) for name in LIMB_ENDS]
        self._actuated = np.array(sorted(self.model.dof.values()))
        self._q = np.zeros(self.model.skeleton.getNumDofs())
        self.reading = None  #: the last sensor reading
        self._posed = False
        self._pelvis_m = start[3:6].copy()  # in the odometry frame
        self._anchors: dict[int, np.ndarray] = {}  # limb end in contact -> where its bottom stands
        self._wrench_window = np.zeros((wrench_samples, len(LIMB_ENDS), 6))  # the last force/torque readings
        self._wrench_count = 0
        self._contact_n = [0.0] * len(LIMB_ENDS)  # low-passed normal forces, for the contacts of the odometry
        self._odometry_s: float | None = None

    def on_reading(self, reading) -> None:
        """Take a sensor reading as it arrives.

        The gyro and accelerometer go to the attitude filter at once; the
        force/torque readings go into a moving average over the last
        ``wrench_samples`` (see :meth:`_wrench_loads`).

        Parameters
        ----------
        reading : robot.sim.hardware.SensorReading
            Its time, gyro, accelerometer, wrenches and joint angles.
        """
        if self.reading is not None and reading.time_s > self.reading.time_s:
            self.attitude.update(reading.gyro_rad_s, reading.accel_mps2, reading.time_s - self.reading.time_s)
        self._wrench_window[self._wrench_count % len(self._wrench_window)] = [reading.wrenches[name]
                                                                               for name in LIMB_ENDS]
        self._wrench_count += 1
        self.reading = reading
        self._posed = False

    # --- the torso ---------------------------------------------------------------------------------
    @property
    def torso_rotation(self) -> np.ndarray:
        """World (odometry frame) from torso rotation, the IMU's attitude (3 x 3)."""
        return self.attitude.rotation

    @property
    def tilt_rad(self) -> tuple[float, float]:
        """Torso pitch (forward positive) and roll (left side up positive) [rad], of its up axis."""
        up = self.attitude.rotation[:, 2]
        return math.atan2(up[0], up[2]), math.atan2(-up[1], up[2])

    @property
    def tilt_angle_rad(self) -> float:
        """Angle between the torso's up axis and the vertical [rad]."""
        return math.acos(min(max(self.attitude.rotation[2, 2], -1.0), 1.0))

    @property
    def tilt_rate_rad_s(self) -> np.ndarray:
        """The rates of :attr:`tilt_rad` for small tilts: the torso's angular velocity about the world's y and x
        [rad/s], from the gyro minus its bias estimate."""
        omega = self.attitude.rotation @ self.attitude.rate_rad_s
        return np.array([omega[1], omega[0]])

    @property
    def side_roll_rad(self) -> float:
        """Roll of the torso about the horizontal forward axis, left side up positive [rad]: the rise of its left
        axis, which a turn of a trunk pitched forward does not fake (see ``robot.sim.sensors.torso_side_roll_rad``)."""
        return math.asin(min(max(self.attitude.rotation[2, 1], -1.0), 1.0))

    @property
    def heading_rad(self) -> float:
        """The direction the torso faces about the vertical [rad] (the IMU's yaw: it drifts with the gyro's bias)."""
        return self.attitude.heading_rad

    # --- the body pose -------------------------------------------------------------------------------
    def _pose(self) -> None:
        """Pose the model in the latest encoder readings and the estimated attitude; move the leg odometry on."""
        if self._posed or self.reading is None:
            return
        self._q[self._actuated] = self.reading.joint_angles_rad
        self.model.skeleton.setPositions(self._q)  # the pelvis at the origin, unturned: all below is in its frame
        pelvis_rotation = self.attitude.rotation @ self.model.torso.getTransform().rotation().T
        self._pelvis_rotation = pelvis_rotation
        transforms = [model_end.getTransform().matrix() for model_end in self._model_ends]
        self._end_rotations = [pelvis_rotation @ t[:3, :3] for t in transforms]
        self._end_origins = [pelvis_rotation @ t[:3, 3] for t in transforms]
        relative = [origin + rotation @ b for origin, rotation, b in zip(self._end_origins, self._end_rotations,
                                                                        self._bottoms_m)]
        self._cog_relative_m = pelvis_rotation @ self.model.skeleton.getCOM()
        self._wrench_loads()
        self._odometry(relative)
        self._posed = True
        self._loads = self._centres_of_pressure()

    def _wrench_loads(self) -> None:
        """Each limb end's force with its own weight taken out, in its frame, and its vertical force.

        From the mean of the last ``wrench_samples`` force/torque readings:
        on rigid contacts the solver moves a statically indeterminate load
        between limbs from one 1 ms step to the next, in step with the 2 ms
        controller; sampled once per period, that chatter aliases into a
        steady bias whose sign depends on the latency's parity (with 3 ms,
        the crawl read its left sole unloaded, shifted its weight off it and
        rolled over). The moving mean over a period is the anti-aliasing
        filter a strain-gauge amplifier has before its converter; a moving
        one, so that it does not depend on when the estimate is asked for.
        """
        self._forces_n, self._torques_nm, self._vertical_n = [], [], []
        self._wrenches = self._wrench_window[:max(min(self._wrench_count, len(self._wrench_window)), 1)].mean(axis=0)
        for wrench, rotation, weight in zip(self._wrenches, self._end_rotations, self._weights_n):
            force = wrench[3:] + rotation[2] * weight  # + R^T (0, 0, m g): the end's weight hangs on the sensor
            self._forces_n.append(force)
            self._torques_nm.append(wrench[:3])
            self._vertical_n.append(max(float(rotation[2] @ wrench[3:]) + weight, 0.0))

    def _odometry(self, relative) -> None:
        """Leg odometry: the pelvis where the limb ends in contact (anchored where they touched down) put it.

        A limb end is in contact while its normal force, low-passed over
        ``contact_filter_s``, is above ``CONTACT_FORCE_N``: on rigid contacts
        the load of a standing sole drops to zero for a physics step now and
        then, and re-anchoring it there would let the frame creep.
        """
        time_s = self.reading.time_s
        blend = min((time_s - self._odometry_s) / self.contact_filter_s, 1.0) if self._odometry_s is not None else 1.0
        self._odometry_s = time_s
        for i, force in enumerate(self._forces_n):
            self._contact_n[i] += blend * (max(float(force[2]), 0.0) - self._contact_n[i])
        touching = [i for i in range(len(LIMB_ENDS)) if self._contact_n[i] >= CONTACT_FORCE_N]
        held = [i for i in touching if i in self._anchors]
        if held:
            total = sum(self._contact_n[i] for i in held)
            self._pelvis_m = sum(self._contact_n[i] * (self._anchors[i] - relative[i]) for i in held) / total
        self._anchors = {i: self._anchors.get(i, self._pelvis_m + relative[i]) for i in touching}
        self._relative_bottoms_m = relative

    @property
    def pelvis_m(self) -> np.ndarray:
        """The pelvis centre in the odometry frame [m]."""
        self._pose()
        return self._pelvis_m.copy()

    @property
    def cog_m(self) -> np.ndarray:
        """The COG of the nominal body posed in the encoder readings, in the odometry frame [m]."""
        self._pose()
        return self._pelvis_m + self._cog_relative_m

    def limb_bottoms_m(self) -> dict[str, np.ndarray]:
        """Where the limb ends stand.

        Returns
        -------
        dict
            Limb end (``left_sole``, ..., ``right_hand``) -> the centre of its bottom face, odometry frame [m].
        """
        self._pose()
        return {name: self._pelvis_m + r for name, r in zip(LIMB_ENDS, self._relative_bottoms_m)}

    def limb_rotations(self) -> dict[str, np.ndarray]:
        """How the limb ends are turned.

        Returns
        -------
        dict
            Limb end -> its world (odometry frame) from end rotation (3 x 3).
        """
        self._pose()
        return dict(zip(LIMB_ENDS, self._end_rotations))

    def head_pose(self) -> np.ndarray:
        """The head's (the laser's) pose.

        Returns
        -------
        numpy.ndarray
            4 x 4, odometry frame from head.
        """
        self._pose()
        head = self.model.head.getTransform().matrix()  # the model stays posed in the last reading
        pose = np.eye(4)
        pose[:3, :3] = self._pelvis_rotation @ head[:3, :3]
        pose[:3, 3] = self._pelvis_m + self._pelvis_rotation @ head[:3, 3]
        return pose

    def positions(self) -> np.ndarray:
        """The estimated generalised positions, for a controller that starts from the pose the robot stands in.

        Returns
        -------
        numpy.ndarray
            In the model's layout: the pelvis free joint (rotation vector, then position, odometry frame), then
            the encoder angles [rad, m].
        """
        self._pose()
        q = self._q.copy()
        q[:3] = Rotation.from_matrix(self._pelvis_rotation).as_rotvec()
        q[3:6] = self._pelvis_m
        return q

    # --- the limb loads --------------------------------------------------------------------------------
    def limb_loads(self) -> dict[str, tuple[np.ndarray, float]]:
        """The force sensors' loads: normal force and centre of pressure per limb end.

        Returns
        -------
        dict
            Limb end -> (centre of pressure on its bottom face, odometry frame [m], NaN while the end carries
            less than ``CONTACT_FORCE_N``; normal force [N]).
        """
        self._pose()
        return dict(self._loads)

    def _centres_of_pressure(self) -> dict[str, tuple[np.ndarray, float]]:
        """:meth:`limb_loads` of the pose just taken."""
        loads = {}
        for i, name in enumerate(LIMB_ENDS):
            force, torque = self._forces_n[i], self._torques_nm[i]
            normal = float(force[2])
            if normal < CONTACT_FORCE_N:
                loads[name] = (np.full(3, np.nan), max(normal, 0.0))
                continue
            z = self._bottoms_m[i][2]
            local = np.array([(z * force[0] - torque[1]) / normal, (torque[0] + z * force[1]) / normal, z])
            loads[name] = (self._pelvis_m + self._end_origins[i] + self._end_rotations[i] @ local, normal)
        return loads

    def limb_vertical_forces_n(self) -> dict[str, float]:
        """The vertical ground reactions: each limb's share of the weight, whatever its angle to the ground.

        Returns
        -------
        dict
            Limb end -> force [N], at least 0.
        """
        self._pose()
        return dict(zip(LIMB_ENDS, self._vertical_n))

    def sole_normal_forces_n(self) -> dict[str, float]:
        """The soles' normal forces.

        Returns
        -------
        dict
            Side -> force [N], at least 0.
        """
        self._pose()
        return {side: max(float(self._forces_n[i][2]), 0.0) for i, side in enumerate(SIDES)}

    def sole_pressure_moments_nm(self) -> dict[str, np.ndarray]:
        """The soles' pressure moments: unlike the centre of pressure they go to zero with the load.

        Returns
        -------
        dict
            Side -> the sole sensor's normal force times the centre of pressure's (x, y) offset from the sole's
            bottom centre, in the sole frame [N m].
        """
        self._pose()
        z = -BOTTOM_Z_M["sole"]
        moments = {}
        for i, side in enumerate(SIDES):
            torque, force = self._wrenches[i][:3], self._wrenches[i][3:]
            moments[side] = np.array([-z * force[0] - torque[1], torque[0] - z * force[1]])
        return moments
