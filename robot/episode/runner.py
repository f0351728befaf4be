"""One simulated episode: a course, a gait, a speed command, a seed, a duration.

The runner steps the physics at 1 ms and the controller every 2 ms (the
servos hold its targets and rates in between; the force sensors' ZMP filter
reads every other controller period, 4 ms). Every control period (20 ms) it
runs three steps: *observe* (:mod:`robot.episode.observe`: the sensors, x1..x6,
what the policy sees; the laser every 100 ms), the *end check* (a fall or a
divergence read off the physics, :mod:`robot.episode.falls`, or the goal), and
*log* (one row: readings, the robot's state and the privileged ground truth of
:mod:`robot.episode.ground_truth`; with ``record_poses``, every body's world pose too, for
:mod:`robot.episode.render`). At every decision point of the gait in use
(double support, or all four limbs down) the *decide* step
(:mod:`robot.episode.decide`) lets a policy (:mod:`robot.episode.policy`) set
the gait and the speed; a change of gait stops the walker, runs a transition
and starts the other walker (:mod:`robot.gait.switcher`).

``falling-risk episode`` runs one from the command line: it writes the log
as parquet and a plot of COG, ZMP, speed and x1..x6 against time
(:mod:`robot.episode.plots`).
"""

from __future__ import annotations

import dataclasses
import functools
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import pandas as pd

from falling_risk.errors import InvalidInputError
from falling_risk.progress import progress as progress_bar
from robot.episode.decide import Decider
from robot.episode.falls import Event, FallDetector
from robot.episode.ground_truth import step_height_ahead_m, support_margin_m
from robot.episode.measurements import MEASUREMENTS, SensorNoise, support_shift_m
from robot.episode.observe import Observation, Senses, attach_sensing
from robot.episode.policy import SpeedSchedule
from robot.episode.render.poses import PoseRecorder, Poses
from robot.gait.switcher import MAX_SPEED_MPS, GaitSwitcher, check_gait
from robot.sim.body import BodyErrors, apply_body_errors, build_robot
from robot.sim.body_spec import SERVO_GAIN_1_S
from robot.sim.course import Course, load_course
from robot.sim.hardware import SensorSpec
from robot.sim.sensors import BOTTOM_Z_M, limb_loads, limb_vertical_forces_n, torso_pitch_roll_rad, torso_tilt_rad
from robot.sim.terrain import RoughGround, build_skeleton
from robot.sim.world import Push, Simulation


class InvalidEpisodeError(InvalidInputError):
    """An episode config that cannot be simulated; the message names the field and the value."""


@dataclass(frozen=True)
class EpisodeConfig:
    """What to simulate.

    Parameters
    ----------
    course : str or Course
        A bundled course's name, a course TOML path, or a course.
    gait : str
        The gait the robot starts in. Without a policy (see
        :func:`run_episode`) it keeps that gait.
    speed_mps : float or callable
        Without a policy: a constant speed [m/s] or a function of time [s] ->
        speed [m/s], read at every decision point (double support, or all
        limbs down), where the walker takes a new speed for its next step.
    seed : int
        Seeds the episode's one generator (the sensors' biases and noise, the
        laser's noise) and reseeds every rough segment of the course, so the
        same seed gives the same episode.
    duration_s : float
        The longest simulated time [s].
    time_step_s, controller_period_s, control_period_s, laser_period_s : float
        The physics step, and the periods [s] of the walking controller, of
        the sensors and the log, and of the laser: whole numbers of physics steps.
    sensors : SensorSpec
        The sensor hardware's noise, bias, resolution and latency (a small
        humanoid's parts by default; docs/simulation.md has their sources).
    noise : SensorNoise
        Extra noise on x1..x4, on top of the sensors' (none by default).
    laser_noise_m : float
        Of the laser's ranges [m].
    pushes : tuple of Push
        External pushes on the body.
    body_errors : BodyErrors
        How the simulated body differs from the one the controllers assume
        (:class:`robot.sim.body.BodyErrors`).
    transition_s : float
        How long a change of gait takes [s] (Table I's T_trans).
    record_poses : bool
        Keep every body's world pose at every control period in ``Episode.poses``
        (:mod:`robot.episode.render.poses`: about 24 kB per simulated second in ``poses.npz``, 2-3 times
        the log); off for campaigns, which keep their logs only. It changes nothing in the simulation.

    Raises
    ------
    InvalidEpisodeError
        A field that cannot be simulated, named with its value.
    """

    course: str | Course = "flat"
    gait: str = "biped"
    speed_mps: float | Callable[[float], float] = 0.08
    seed: int = 0
    duration_s: float = 60.0
    time_step_s: float = 0.001
    controller_period_s: float = 0.002
    control_period_s: float = 0.02
    laser_period_s: float = 0.1
    sensors: SensorSpec = field(default_factory=SensorSpec)
    noise: SensorNoise = field(default_factory=SensorNoise)
    laser_noise_m: float = 0.0
    pushes: tuple[Push, ...] = ()
    body_errors: BodyErrors = field(default_factory=BodyErrors)
    transition_s: float = 12.0
    record_poses: bool = False

    def __post_init__(self):
        check_gait(self.gait, InvalidEpisodeError)
        for key in ("duration_s", "time_step_s", "controller_period_s", "control_period_s", "laser_period_s",
                    "transition_s"):
            value = getattr(self, key)
            if not (isinstance(value, (int, float)) and np.isfinite(value) and value > 0):
                raise InvalidEpisodeError(f"{key}: must be a positive number of seconds, got {value!r}")
        for key in ("controller_period_s", "control_period_s", "laser_period_s"):
            steps = getattr(self, key) / self.time_step_s
            if abs(steps - round(steps)) > 1e-9 or round(steps) < 1:
                raise InvalidEpisodeError(
                    f"{key}: {getattr(self, key)} s is not a whole number of {self.time_step_s} s steps")
        top = MAX_SPEED_MPS[self.gait]
        if not callable(self.speed_mps) and not (isinstance(self.speed_mps, (int, float)) and 0 <= self.speed_mps <= top):
            raise InvalidEpisodeError(f"speed_mps: expected a speed in [0, {top:g}] m/s (the {self.gait} walker's "
                                      f"range) or a function of time, got {self.speed_mps!r}")
        if self.laser_noise_m < 0:
            raise InvalidEpisodeError(f"laser_noise_m: must be >= 0, got {self.laser_noise_m!r}")


@dataclass
class Episode:
    """The per-control-period log, a summary of how the episode went, its decisions and transitions.

    Parameters
    ----------
    log : pandas.DataFrame
        One row per control period: time, x1..x6, gait, mode, speed command,
        phase, step index, double support, the COG and its plan, the planned
        ZMP, the four limb loads, the ground truth (support margin, COG and
        tilt errors without noise, terrain under the soles, step height
        ahead) and the fall flag.
    summary : dict
        Course, gait, seed, outcome ("timeout", "goal", "fall" or "diverged"), time, distance, mean speed,
        transitions, the reason of an early end, wall-clock time.
    decisions : pandas.DataFrame
        One row per decision point (time, gait, next gait, speed command, and what the policy decided on).
    transitions : list
        (start [s], end [s], to gait) of each change of gait.
    poses : Poses, optional
        Every body's world pose at every log row, the bodies' boxes and the terrain, with
        ``EpisodeConfig(record_poses=True)`` (:mod:`robot.episode.render`); None without.
    """

    log: pd.DataFrame
    summary: dict
    decisions: pd.DataFrame = field(default_factory=pd.DataFrame)
    transitions: list = field(default_factory=list)
    poses: Poses | None = None

    def transition_starts_m(self) -> list[tuple[str, float]]:
        """Where each change of gait began.

        Returns
        -------
        list of tuple
            (the gait changed to, the COG's x [m] as it began) of each change of gait, in order.
        """
        return [(to, float(self.log.loc[self.log["time_s"] <= start_s, "cog_x_m"].iloc[-1]))
                for start_s, _, to in self.transitions]


def reseeded(course: Course, seed: int) -> Course:
    """The course with every rough segment drawn from ``seed`` (others unchanged).

    Parameters
    ----------
    course : Course
        The course.
    seed : int
        The seed of every :class:`~robot.sim.terrain.RoughGround` segment's boxes.

    Returns
    -------
    Course
        A new course; ``course`` is left as it is.
    """
    segments = [dataclasses.replace(s, seed=seed) if isinstance(s, RoughGround) else s for s in course.segments]
    return dataclasses.replace(course, segments=tuple(segments))


@functools.lru_cache(maxsize=None)
def start_front_m(gait: str) -> float:
    """How far ahead of a course's start [m] the robot standing there to set off in ``gait`` reaches.

    The front of its limb ends' boxes in the episode's start pose: the
    course's first segment must begin beyond it (an episode that starts with
    a limb inside the terrain is refused).

    Parameters
    ----------
    gait : {"biped", "quadruped"}

    Returns
    -------
    float
        0.08 m on the soles, 0.46 m on all fours.
    """
    model = build_robot()
    model.skeleton.setPositions(GaitSwitcher(build_robot(), check_gait(gait)).initial_positions())
    front = -np.inf
    for body in model.limb_ends().values():
        half = np.asarray(body.getShapeNode(0).getShape().getSize()) / 2
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half
        box = body.getShapeNode(0).getRelativeTransform().matrix() @ np.c_[corners, np.ones(8)].T
        front = max(front, float((body.getTransform().matrix() @ box)[0].max()))
    return front


def run_episode(config: EpisodeConfig, policy=None, progress: bool = False) -> Episode:
    """Simulate one episode: every physics step, and the controller, sensors and laser at their periods.

    Parameters
    ----------
    config : EpisodeConfig
    policy : optional
        Decides the gait and speed at every decision point (see
        :mod:`robot.episode.policy`); by default a
        :class:`~robot.episode.policy.SpeedSchedule` of the config's gait and speed.
    progress : bool
        A bar over simulated time, on a terminal.

    Returns
    -------
    Episode
        With the decisions, and what they were decided on, in ``Episode.decisions``.
    """
    course = reseeded(config.course if isinstance(config.course, Course) else load_course(config.course), config.seed)
    run = _Run(config, course, policy or SpeedSchedule(config.gait, config.speed_mps))
    every = _Ticks.of(config)
    start = time.perf_counter()
    bar = progress_bar(total=round(config.duration_s, 3), unit="s", desc=f"{course.name}, {config.gait}",
                       enabled=progress, bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s simulated [{elapsed}]")
    for k in range(every.episode):
        if k % every.controller == 0:
            run.control()  # the walker's targets, and the decide step at a decision point
        if k % every.zmp == 0:  # on the estimate the walker has just read: no second pose of the body model
            run.senses.filter_zmp(2 * config.controller_period_s)
        run.sim.step(run.targets, run.rates)  # the sensor hardware samples after it, the estimator takes the reading
        if k % every.control:
            continue
        bar.update(config.control_period_s)
        seen = run.observe(scan=k % every.laser == 0)
        ended = run.end_check()
        run.log(seen)
        if ended:
            break
    bar.close()
    return run.episode(start)


@dataclass(frozen=True)
class _Ticks:
    """Every how many physics steps each part of the loop runs, and how many steps the episode has at most."""

    controller: int
    zmp: int
    control: int
    laser: int
    episode: int

    @classmethod
    def of(cls, config: EpisodeConfig) -> _Ticks:
        controller = round(config.controller_period_s / config.time_step_s)
        return cls(controller, 2 * controller, round(config.control_period_s / config.time_step_s),
                   round(config.laser_period_s / config.time_step_s), round(config.duration_s / config.time_step_s))


class _Run:
    """An episode under way: the world, the gaits, the sensors and the policy, and the steps of its loop."""

    def __init__(self, config: EpisodeConfig, course: Course, policy):
        self.config, self.course = config, course
        self.terrain = course.terrain()
        ground = build_skeleton(self.terrain)
        self.sim = Simulation([ground], time_step_s=config.time_step_s,
                              servo_gain_1_s=SERVO_GAIN_1_S * config.body_errors.servo_gain_scale)
        apply_body_errors(self.sim.robot, config.body_errors)
        self.sim.pushes = list(config.pushes)
        self.robot = self.sim.robot  # the simulated robot: for the sensor hardware, the ground truth and the end check
        # the controllers plan with a body model of their own; they never hold the simulated robot
        self.motion = GaitSwitcher(build_robot(), config.gait, transition_s=config.transition_s)
        start = self.motion.initial_positions(ground_z_m=float(self.terrain.height_at(0.0, 0.0)) + 0.001)
        self.robot.skeleton.setPositions(start)
        if inside := self.sim.bodies_in_terrain():
            raise InvalidEpisodeError(
                f"course {course.name!r}: the {config.gait}'s start pose puts {', '.join(inside)} inside the terrain; "
                f"its first segment must begin beyond {start_front_m(config.gait):.2f} m")
        rng = np.random.default_rng(config.seed)
        self.hardware, estimator = attach_sensing(self.sim, start, config.sensors, rng)
        self.senses = Senses(ground, estimator, config.noise, config.laser_noise_m, rng)
        self.detector = FallDetector()
        self.decider = Decider(policy, self.senses.view)
        self.rows: list[dict] = []
        self.poses = PoseRecorder(self.robot.skeleton) if config.record_poses else None
        self.outcome = "timeout"
        self.event: Event | None = None  # of the last end check
        self.targets = self.rates = self.reference = None  # of the walker's last controller period

    def control(self) -> None:
        """The walker's targets for now, from what the robot senses; then the decide step."""
        estimator = self.senses.estimator
        self.targets, self.rates, self.reference = self.motion.targets(self.sim.time_s, estimator)
        self.decider.at(self.sim.time_s, self.reference, self.motion, float(estimator.cog_m[0]))

    def observe(self, scan: bool) -> Observation:
        """The observe step (:meth:`robot.episode.observe.Senses.observe`), against the walker's reference; with
        ``scan`` the hardware casts a laser scan first."""
        return self.senses.observe(self.motion, self.reference,
                                   self.hardware.laser_scan(self.senses.laser) if scan else None)

    def end_check(self) -> bool:
        """True once the episode ends: a fall or a divergence read off the physics, or the COG past the goal."""
        self.event = self.detector.check(self.sim, self.reference.torso_tilt_rad)
        if self.event is not None:
            self.outcome = self.event.kind
        elif self.robot.skeleton.getCOM()[0] >= self.course.goal_m:
            self.outcome = "goal"
        return self.outcome != "timeout"

    def log(self, seen: Observation) -> None:
        """One row of the log: the readings, the gait's state and plan, and the simulator's ground truth; the poses."""
        robot, motion, reference = self.robot, self.motion, self.reference
        cog = robot.skeleton.getCOM()
        soles = {side: sole.getTransform().translation() for side, sole in robot.soles.items()}
        true_loads = limb_loads(robot)
        true_shift = support_shift_m(
            {side: sole.getTransform().multiply([0.0, 0.0, BOTTOM_Z_M["sole"]]) for side, sole in robot.soles.items()},
            reference.soles_m, true_loads)
        estimator = self.senses.estimator
        self.rows.append({
            "time_s": self.sim.time_s, **dict(zip(MEASUREMENTS, seen.x)),
            "gait": motion.gait, "mode": motion.mode, "speed_cmd_mps": motion.speed_mps, "phase": reference.phase,
            "step_index": reference.step_index, "double_support": reference.is_double_support,
            "cog_x_m": cog[0], "cog_y_m": cog[1], "cog_z_m": cog[2],
            **dict(zip(("cog_est_x_m", "cog_est_y_m", "cog_est_z_m"), estimator.cog_m)),
            "cog_ref_x_m": reference.cog_position_m[0], "cog_ref_y_m": reference.cog_position_m[1],
            "zmp_ref_x_m": reference.zmp_m[0], "zmp_ref_y_m": reference.zmp_m[1],
            **{f"load_{name}_n": load for name, load in limb_vertical_forces_n(robot).items()},
            # the ground truth, for labels and checks only
            "support_margin_m": support_margin_m(robot, true_loads),
            "cog_error_true_m": float(np.linalg.norm(cog[:2] - true_shift - reference.cog_position_m[:2])),
            "tilt_error_true_rad": abs(torso_tilt_rad(robot) - reference.torso_tilt_rad),
            **dict(zip(("pitch_true_rad", "roll_true_rad"), torso_pitch_roll_rad(robot))),
            **dict(zip(("pitch_est_rad", "roll_est_rad"), estimator.tilt_rad)),
            "terrain_left_m": float(self.terrain.height_at(soles["left"][0], soles["left"][1])),
            "terrain_right_m": float(self.terrain.height_at(soles["right"][0], soles["right"][1])),
            "step_height_ahead_true_m": step_height_ahead_m(self.terrain, seen.next_step_x_m),
            "fall": self.event is not None and self.event.kind == "fall",
        })
        if self.poses is not None:
            self.poses.record(self.sim.time_s)

    def episode(self, started_s: float) -> Episode:
        """The log, the summary, the decisions, the transitions and the poses of the episode as it ended.

        ``started_s`` is the wall clock's :func:`time.perf_counter` when the loop started.
        """
        log = pd.DataFrame(self.rows)
        travelled = float(log["cog_x_m"].iloc[-1] - log["cog_x_m"].iloc[0])
        time_s = self.sim.time_s
        summary = {
            "course": self.course.name, "gait": self.config.gait, "seed": self.config.seed, "outcome": self.outcome,
            "time_s": round(time_s, 3), "distance_m": round(travelled, 3),
            "mean_speed_mps": round(travelled / time_s, 4) if time_s > 0 else 0.0,
            "transitions": len(self.motion.transitions), "event_reason": self.event.reason if self.event else "",
            "wall_s": round(time.perf_counter() - started_s, 2),
        }
        poses = self.poses.poses(self.terrain) if self.poses is not None else None
        return Episode(log, summary, pd.DataFrame(self.decider.rows), list(self.motion.transitions), poses)
