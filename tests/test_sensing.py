"""The sensor hardware (noise, bias, latency, seeding), the state estimator, and that no controller reads the
simulator's state (docs/simulation.md, *Sensor hardware* and *State estimation*)."""

import ast
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from robot.episode.observe import attach_sensing
from robot.episode.policy import SpeedSchedule
from robot.episode.runner import EpisodeConfig, _Run
from robot.estimation.attitude import AttitudeFilter
from robot.estimation.state import StateEstimator
from robot.gait.biped import BipedWalker
from robot.sim.body import build_robot, standing_positions
from robot.sim.course import load_course
from robot.sim.hardware import SensorHardware, SensorSpec
from robot.sim.sensors import BOTTOM_Z_M, torso_pitch_roll_rad
from robot.sim.terrain import Flat, Terrain, build_skeleton
from robot.sim.world import GRAVITY_MPS2, Simulation

ROOT = Path(__file__).resolve().parents[1]
DT_S = 0.001


def still_robot():
    """The body model standing still in the air (no world: every velocity zero, every wrench zero)."""
    robot = build_robot()
    robot.skeleton.setPositions(standing_positions(robot))
    return robot


def readings(hardware, n):
    return [hardware.sample(k * DT_S) for k in range(1, n + 1)]


def test_the_defaults_are_the_parts_numbers():
    spec = SensorSpec()
    assert spec.gyro_noise_density_rad_s_sqrt_hz == pytest.approx(math.radians(0.014))  # BMI088
    assert spec.accel_noise_density_mps2_sqrt_hz == pytest.approx(175e-6 * 9.80665)  # BMI088
    assert spec.encoder_step_rad == pytest.approx(2 * math.pi / 4096)  # 12 bits per turn
    assert 0.002 <= spec.latency_s <= 0.005
    with pytest.raises(ValueError, match="force_noise_n"):
        SensorSpec(force_noise_n=-1.0)


def test_gyro_and_accelerometer_white_noise_have_the_datasheet_density():
    spec = dataclasses.replace(SensorSpec(), gyro_bias_walk_rad_s_sqrt_s=0.0, latency_s=0.0)
    hardware = SensorHardware(still_robot(), DT_S, spec, np.random.default_rng(1))
    samples = readings(hardware, 20000)
    gyro = np.array([r.gyro_rad_s for r in samples]) - hardware.gyro_bias_rad_s
    accel = np.array([r.accel_mps2 for r in samples])
    # standard deviation = density / sqrt(dt), within the 1.5 % a 20000-sample estimate allows at 3 sigma
    np.testing.assert_allclose(gyro.std(axis=0) * math.sqrt(DT_S), spec.gyro_noise_density_rad_s_sqrt_hz, rtol=0.02)
    np.testing.assert_allclose(accel.std(axis=0) * math.sqrt(DT_S), spec.accel_noise_density_mps2_sqrt_hz,
                               rtol=0.02)
    np.testing.assert_allclose(gyro.mean(axis=0), 0.0, atol=4 * gyro.std() / math.sqrt(len(gyro)))
    # an upright torso at rest: the specific force is g upwards, plus the drawn bias
    np.testing.assert_allclose(accel.mean(axis=0), [0.0, 0.0, GRAVITY_MPS2] + hardware.accel_bias_mps2, atol=1e-3)


def test_the_biases_are_drawn_at_their_spread_and_the_gyro_bias_random_walks():
    spec = SensorSpec()
    starts = np.array([SensorHardware(still_robot(), DT_S, spec, np.random.default_rng(seed)).gyro_bias_rad_s
                       for seed in range(300)])
    assert starts.std() == pytest.approx(spec.gyro_bias_initial_rad_s, rel=0.1)
    hardware = SensorHardware(still_robot(), DT_S, spec, np.random.default_rng(2))
    biases = [hardware.gyro_bias_rad_s]
    for k in range(1, 5001):
        hardware.sample(k * DT_S)
        biases.append(hardware.gyro_bias_rad_s)
    steps = np.diff(np.array(biases), axis=0)
    assert steps.std() == pytest.approx(spec.gyro_bias_walk_rad_s_sqrt_s * math.sqrt(DT_S), rel=0.03)
    assert np.abs(steps.mean(axis=0)).max() < 4 * steps.std() / math.sqrt(len(steps))


def test_a_step_in_the_true_signal_arrives_exactly_the_latency_later():
    spec = dataclasses.replace(SensorSpec.ideal(), latency_s=0.003)
    robot = still_robot()
    hardware = SensorHardware(robot, DT_S, spec)
    knee = robot.dof["left_knee"]
    column = sorted(robot.dof.values()).index(knee)
    before = robot.skeleton.getPositions()[knee]
    seen = [hardware.sample(k * DT_S).joint_angles_rad[column] for k in range(1, 6)]
    q = robot.skeleton.getPositions()
    q[knee] += 0.2
    robot.skeleton.setPositions(q)  # the step, sampled first at k = 6
    seen += [hardware.sample(k * DT_S).joint_angles_rad[column] for k in range(6, 12)]
    arrived = next(k for k, angle in enumerate(seen, start=1) if angle > before + 0.1)
    assert arrived == 6 + hardware.latency_steps == 9
    assert hardware.sample(12 * DT_S).time_s == pytest.approx(9 * DT_S)  # readings carry when they were sampled


def test_encoders_are_quantised_to_their_counts():
    spec = dataclasses.replace(SensorSpec.ideal(), encoder_bits=12)
    robot = still_robot()
    angles = SensorHardware(robot, DT_S, spec).sample(DT_S).joint_angles_rad
    counts = angles / spec.encoder_step_rad
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-9)
    true = robot.skeleton.getPositions()[sorted(robot.dof.values())]
    assert np.abs(angles - true).max() <= spec.encoder_step_rad / 2 + 1e-12


def test_the_same_seed_gives_the_same_readings():
    def run(seed):
        hardware = SensorHardware(still_robot(), DT_S, SensorSpec(), np.random.default_rng(seed))
        return np.concatenate([np.r_[r.gyro_rad_s, r.accel_mps2, r.wrenches["left_sole"], r.joint_angles_rad]
                               for r in readings(hardware, 50)])
    np.testing.assert_array_equal(run(3), run(3))
    assert not np.array_equal(run(3), run(4))


def imu_samples(rotations, rates_rad_s, spec, rng):
    """Gyro and accelerometer readings (n x 3 each) of a body at rest in translation turning through ``rotations``
    (n x 3 x 3) at ``rates_rad_s`` (n x 3, body frame), and the gyro's bias."""
    bias = rng.normal(0.0, spec.gyro_bias_initial_rad_s, 3)
    gyro = rates_rad_s + bias + rng.normal(0.0, spec.gyro_noise_density_rad_s_sqrt_hz / math.sqrt(DT_S),
                                           rates_rad_s.shape)
    accel = (rotations[:, 2, :] * GRAVITY_MPS2
             + rng.normal(0.0, spec.accel_noise_density_mps2_sqrt_hz / math.sqrt(DT_S), rates_rad_s.shape))
    return gyro, accel, bias


def test_the_attitude_follows_a_body_rocked_at_a_known_rate_and_learns_the_gyro_bias():
    # rocked about its x axis, 0.2 rad at 1 Hz, for 240 s: the gyro integrates it, the accelerometer holds the tilt
    rng = np.random.default_rng(5)
    times = np.arange(1, 240001) * DT_S
    angles = 0.2 * np.sin(2 * math.pi * times)
    rates = np.zeros((len(times), 3))
    rates[:, 0] = 0.4 * math.pi * np.cos(2 * math.pi * times)
    c, s = np.cos(angles), np.sin(angles)
    rotations = np.zeros((len(times), 3, 3))
    rotations[:, 0, 0] = 1.0
    rotations[:, 1, 1], rotations[:, 1, 2], rotations[:, 2, 1], rotations[:, 2, 2] = c, -s, s, c
    gyro, accel, bias = imu_samples(rotations, rates, SensorSpec(), rng)
    attitude = AttitudeFilter()
    ups = np.zeros((len(times), 3))
    for k in range(len(times)):
        attitude.update(gyro[k], accel[k], DT_S)
        if k >= 180000:
            ups[k] = attitude.rotation[2]  # the vertical in the body frame: the tilt, whatever the heading
    # (the heading drifts with the vertical bias, 0.05 rad over the run: the world-frame up axes part by 0.2 x that)
    errors = np.arccos(np.clip(np.einsum("ij,ij->i", ups[180000:], rotations[180000:, 2, :]), -1.0, 1.0))
    assert np.sqrt(np.mean(errors**2)) < 0.001  # rad, once the bias is learnt (it settles in about 8 / kp = 80 s)
    # the bias across gravity is observable and learnt; along gravity it is not, and the heading drifts with it
    np.testing.assert_allclose(attitude.bias_rad_s[:2], bias[:2], atol=1e-4)


def test_without_a_magnetometer_the_heading_drifts_with_the_vertical_gyro_bias():
    rng = np.random.default_rng(6)
    spec = dataclasses.replace(SensorSpec(), gyro_bias_initial_rad_s=0.002)
    n = 20000
    gyro, accel, bias = imu_samples(np.tile(np.eye(3), (n, 1, 1)), np.zeros((n, 3)), spec, rng)
    attitude = AttitudeFilter()
    for k in range(n):
        attitude.update(gyro[k], accel[k], DT_S)
    # within the gyro's angle random walk over 20 s (0.014 deg/s/sqrt(Hz): 1.1 mrad rms), three times over
    assert attitude.heading_rad == pytest.approx(bias[2] * n * DT_S, abs=0.0035)
    assert abs(attitude.heading_rad) > 0.01


def test_the_estimate_poses_the_body_model_where_the_robot_stands():
    sim = Simulation([build_skeleton(Terrain.from_segments([Flat(1.0)]))])
    start = BipedWalker(sim.robot).initial_positions(ground_z_m=0.001)
    sim.robot.skeleton.setPositions(start)
    _, sensed = attach_sensing(sim, start, SensorSpec(), np.random.default_rng(0))
    for _ in range(300):
        sim.step(start[sorted(sim.robot.dof.values())])
    robot = sim.robot
    true_soles = {f"{side}_sole": sole.getWorldTransform().multiply([0.0, 0.0, BOTTOM_Z_M["sole"]])
                  for side, sole in robot.soles.items()}
    for name, bottom in sensed.limb_bottoms_m().items():
        if name in true_soles:
            np.testing.assert_allclose(bottom, true_soles[name], atol=0.004)  # 12-bit encoders, 3 mg of tilt bias
    np.testing.assert_allclose(sensed.cog_m, robot.skeleton.getCOM(), atol=0.004)
    np.testing.assert_allclose(sensed.tilt_rad, torso_pitch_roll_rad(robot), atol=0.005)
    loads = sensed.limb_loads()
    total = sum(load for _, load in loads.values())
    assert total == pytest.approx(robot.skeleton.getMass() * GRAVITY_MPS2, rel=0.1)
    assert min(sensed.sole_normal_forces_n().values()) > 30.0
    positions = sensed.positions()
    np.testing.assert_allclose(positions[6:], robot.skeleton.getPositions()[6:], atol=2 * SensorSpec().encoder_step_rad)


def test_the_estimator_never_holds_the_simulated_robot():
    sim = Simulation([])
    start = standing_positions(sim.robot)
    sim.robot.skeleton.setPositions(start)
    _, sensed = attach_sensing(sim, start)
    assert isinstance(sensed, StateEstimator) and sensed.model is not sim.robot
    assert not any(value is sim.robot or value is sim.robot.skeleton for value in vars(sensed).values())


# --- no controller and no measurement reads the simulator's state ---------------------------------------------------

#: The robot's software: it sees the sensor readings through the estimate, never the simulator.
CONTROLLER_FILES = sorted([*(ROOT / "robot" / "gait").rglob("*.py"), *(ROOT / "robot" / "estimation").rglob("*.py"),
                           *(ROOT / "robot" / "episode" / name for name in
                             ("observe.py", "measurements.py", "policy.py", "decide.py"))])
#: What reads a skeleton's state (DART's getters of poses, velocities, accelerations and forces).
STATE_GETTERS = {"getCOM", "getWorldTransform", "getTransform", "getPositions", "getVelocities", "getAccelerations",
                 "getWrenchToChildBodyNode", "getAngularVelocity", "getLinearVelocity", "getCOMLinearVelocity",
                 "getCOMLinearAcceleration", "getLinearAcceleration", "getAngularAcceleration", "getSpatialVelocity",
                 "getConstraintForces", "getExternalForceLocal", "getLastCollisionResult"}
#: Modules that hold the simulator's truth; the robot's software may take their constants (UPPER_CASE) only.
TRUTH_MODULES = ("robot.sim.world", "robot.sim.sensors", "robot.sim.hardware", "robot.episode.ground_truth",
                 "robot.episode.falls", "robot.episode.runner")


def test_the_controllers_are_the_files_expected():
    names = {p.relative_to(ROOT).as_posix() for p in CONTROLLER_FILES}
    assert {"robot/gait/biped.py", "robot/gait/crawl/walker.py", "robot/gait/transition.py", "robot/gait/switcher.py",
            "robot/estimation/state.py", "robot/episode/observe.py", "robot/episode/measurements.py"} <= names


@pytest.mark.parametrize("path", CONTROLLER_FILES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_no_controller_calls_a_state_getter_but_on_a_body_model(path):
    # the nominal body model the estimator and the planners pose is allowed: its name says so ("model")
    calls = [f"line {node.lineno}: {ast.unparse(node.func)}()" for node in ast.walk(ast.parse(path.read_text()))
             if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
             and node.func.attr in STATE_GETTERS and "model" not in ast.unparse(node.func.value)]
    assert not calls, calls


@pytest.mark.parametrize("path", CONTROLLER_FILES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_no_controller_imports_the_truth(path):
    # observe.py attaches the sensor hardware to the world (attach_sensing): it may import the hardware's classes
    allowed = {"robot.sim.hardware"} if path.name == "observe.py" else set()
    breaking = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module in TRUTH_MODULES and node.module not in allowed:
            breaking += [f"{node.module}.{a.name}" for a in node.names if not a.name.isupper()]
        elif isinstance(node, ast.Import):
            breaking += [a.name for a in node.names if a.name in TRUTH_MODULES]
    assert not breaking, breaking


def test_an_episode_gives_the_controllers_a_body_model_of_their_own():
    run = _Run(EpisodeConfig(course="flat", duration_s=0.1), load_course("flat"), SpeedSchedule("biped", 0.08))
    simulated = run.sim.robot
    assert run.motion.robot is not simulated and run.motion.controller.robot is not simulated
    assert run.senses.estimator.model is not simulated
    run.control()  # the walker's first targets, from the estimate
    assert np.isfinite(run.targets).all()
