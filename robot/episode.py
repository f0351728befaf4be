"""One simulated episode: a course, a gait, a speed command, a seed, a duration.

The runner steps the physics at 1 ms and the controller every 2 ms (the
servos hold its targets and rates in between; the force sensors' ZMP filter
reads every other controller period, 4 ms), and samples the measurement vector x1..x6, the
privileged ground truth and the robot's state every control period (20 ms).
The laser scans every 100 ms. At every decision point of the gait in use
(double support, or all four limbs down) a policy (:mod:`robot.policy`)
sets the gait and the speed; a change of gait stops the walker, runs a
transition and starts the other walker (:mod:`robot.gait.switcher`). The
episode ends at the goal, at a fall or a divergence read off the physics
(:mod:`robot.falls`), or at the end of its duration.

Run ``python -m robot.episode --help`` for the command line: it writes the
log as parquet and a plot of COG, ZMP, speed and x1..x6 against time.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from robot.body import BodyErrors, apply_body_errors
from robot.body_spec import SERVO_GAIN_1_S
from robot.course import Course, load_course
from robot.falls import FallDetector
from robot.gait.switcher import TRANSITION, WALKERS, WALKING, GaitSwitcher
from robot.ground_truth import step_height_ahead_m, support_margin_m
from robot.laser import LaserRangeFinder, terrain_ahead
from robot.measurements import SensorNoise, error_measurements, support_shift_m
from robot.policy import DecisionPoint, SpeedSchedule
from robot.sensors import ZmpFilter, limb_loads, limb_vertical_forces_n, torso_pitch_roll_rad, torso_tilt_rad
from robot.simulation import Push, Simulation
from robot.terrain import RoughGround, build_skeleton

MEASUREMENTS = ("x1", "x2", "x3", "x4", "x5", "x6")
#: A decision waits for this many measurement samples since the last one (and a first laser scan),
#: so that a walker that has just started (standing, or after a transition) decides on what it senses.
MIN_SAMPLES = 5


@dataclass(frozen=True)
class EpisodeConfig:
    """What to simulate.

    ``gait`` is the gait the robot starts in. Without a policy (see
    :func:`run_episode`) it keeps that gait, and ``speed_mps``, a constant
    or a function of time [s] -> speed [m/s], is read at every decision point
    (double support, or all limbs down), where the walker takes a new speed
    for its next step. ``transition_s`` is how long a change of gait takes
    (Table I's T_trans). The seed drives the sensor noise and reseeds every
    rough segment of the course, so the same seed gives the same episode.
    ``body_errors`` make the simulated body differ from the one the
    controllers assume (:class:`robot.body.BodyErrors`).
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
    noise: SensorNoise = field(default_factory=SensorNoise)
    laser_noise_m: float = 0.0
    pushes: tuple[Push, ...] = ()
    body_errors: BodyErrors = field(default_factory=BodyErrors)  #: how the simulated body differs from the model
    transition_s: float = 12.0

    def __post_init__(self):
        if self.gait not in WALKERS:
            raise ValueError(f"gait: expected one of {sorted(WALKERS)}, got {self.gait!r}")
        for key in ("duration_s", "time_step_s", "controller_period_s", "control_period_s", "laser_period_s",
                    "transition_s"):
            value = getattr(self, key)
            if not (isinstance(value, (int, float)) and np.isfinite(value) and value > 0):
                raise ValueError(f"{key}: must be a positive number of seconds, got {value!r}")
        for key in ("controller_period_s", "control_period_s", "laser_period_s"):
            steps = getattr(self, key) / self.time_step_s
            if abs(steps - round(steps)) > 1e-9 or round(steps) < 1:
                raise ValueError(f"{key}: {getattr(self, key)} s is not a whole number of {self.time_step_s} s steps")
        if not callable(self.speed_mps) and not (isinstance(self.speed_mps, (int, float)) and self.speed_mps >= 0):
            raise ValueError(f"speed_mps: expected a speed >= 0 or a function of time, got {self.speed_mps!r}")
        if self.laser_noise_m < 0:
            raise ValueError(f"laser_noise_m: must be >= 0, got {self.laser_noise_m!r}")


@dataclass
class Episode:
    """The per-control-period log, a summary of how the episode went, its decisions and transitions.

    ``decisions`` has one row per decision point (time, gait, next gait,
    speed command, and what the policy decided on); ``transitions`` lists
    (start [s], end [s], to gait).
    """

    log: pd.DataFrame
    summary: dict
    decisions: pd.DataFrame = field(default_factory=pd.DataFrame)
    transitions: list = field(default_factory=list)


def reseeded(course: Course, seed: int) -> Course:
    """The course with every rough segment drawn from ``seed`` (others unchanged)."""
    segments = [dataclasses.replace(s, seed=seed) if isinstance(s, RoughGround) else s for s in course.segments]
    return dataclasses.replace(course, segments=tuple(segments))


def run_episode(config: EpisodeConfig, policy=None) -> Episode:
    """Simulate one episode; see :class:`EpisodeConfig`.

    ``policy`` decides the gait and speed at every decision point (see
    :mod:`robot.policy`); by default a :class:`~robot.policy.SpeedSchedule`
    of the config's gait and speed. The decisions, with what they were
    decided on, are in ``Episode.decisions``.
    """
    course = config.course if isinstance(config.course, Course) else load_course(config.course)
    course = reseeded(course, config.seed)
    policy = policy or SpeedSchedule(config.gait, config.speed_mps)
    terrain = course.terrain()
    ground = build_skeleton(terrain)
    sim = Simulation([ground], time_step_s=config.time_step_s,
                     servo_gain_1_s=SERVO_GAIN_1_S * config.body_errors.servo_gain_scale)
    apply_body_errors(sim.robot, config.body_errors)
    sim.pushes = list(config.pushes)
    robot = sim.robot
    motion = GaitSwitcher(robot, config.gait, transition_s=config.transition_s)
    robot.skeleton.setPositions(motion.initial_positions(ground_z_m=float(terrain.height_at(0.0, 0.0)) + 0.001))
    laser = LaserRangeFinder([ground], noise_std_m=config.laser_noise_m, seed=config.seed)
    rng = np.random.default_rng(config.seed)
    detector = FallDetector()
    zmp = ZmpFilter()
    controller_every = round(config.controller_period_s / config.time_step_s)
    control_every = round(config.control_period_s / config.time_step_s)
    laser_every = round(config.laser_period_s / config.time_step_s)
    rows, decisions, errors = [], [], []
    scan, ahead, outcome, event = None, (np.nan, np.nan), "timeout", None
    was_double_support, decision_due = False, True
    start = time.perf_counter()
    for k in range(round(config.duration_s / config.time_step_s)):
        if k % controller_every == 0:
            targets, rates, reference = motion.targets(sim.time_s, torso_pitch_roll_rad(robot))
            decision_due |= reference.is_double_support and not was_double_support
            was_double_support = reference.is_double_support
            if decision_due and motion.mode == WALKING and scan is not None and len(errors) >= MIN_SAMPLES:
                point = DecisionPoint(sim.time_s, motion.gait, motion.speed_mps, float(robot.skeleton.getCOM()[0]),
                                      _mean_errors(errors), scan)
                decision = policy.decide(point)
                motion.command(decision.gait, decision.speed_mps)
                decisions.append({"time_s": sim.time_s, "cog_x_m": point.cog_x_m, "gait": point.gait,
                                  "next_gait": decision.gait,
                                  "speed_cmd_mps": decision.speed_mps, **decision.details})
                errors, decision_due = [], False
        sim.step(targets, rates)
        if k % (2 * controller_every) == 0:
            zmp.update(robot, 2 * config.controller_period_s)
        if k % control_every:
            continue
        cog = robot.skeleton.getCOM()
        next_step_x = cog[0] + motion.step_length_m
        if k % laser_every == 0:
            scan = laser.scan(robot.head.getWorldTransform())
            x5, x6 = terrain_ahead(scan, [next_step_x])
            ahead = (float(x5[0]), float(x6[0]))
        loads = limb_loads(robot)
        shift = support_shift_m(robot, reference.soles_m, loads)
        x = error_measurements(robot, zmp.zmp_m, reference.zmp_m, reference.cog_position_m, reference.torso_tilt_rad,
                               config.noise, rng, shift)
        if motion.mode == TRANSITION:
            errors = []  # the walker that takes over decides on its own samples
        else:
            errors.append(x)
        soles = {side: sole.getWorldTransform().translation() for side, sole in robot.soles.items()}
        event = detector.check(sim, reference.torso_tilt_rad)
        rows.append({
            "time_s": sim.time_s, **dict(zip(MEASUREMENTS, (*x, *ahead))),
            "gait": motion.gait, "mode": motion.mode, "speed_cmd_mps": motion.speed_mps, "phase": reference.phase,
            "step_index": reference.step_index, "double_support": reference.is_double_support,
            "cog_x_m": cog[0], "cog_y_m": cog[1], "cog_z_m": cog[2],
            "cog_ref_x_m": reference.cog_position_m[0], "cog_ref_y_m": reference.cog_position_m[1],
            "zmp_ref_x_m": reference.zmp_m[0], "zmp_ref_y_m": reference.zmp_m[1],
            **{f"load_{name}_n": load for name, load in limb_vertical_forces_n(robot).items()},
            "support_margin_m": support_margin_m(robot, loads),
            "cog_error_true_m": float(np.linalg.norm(cog[:2] - shift - reference.cog_position_m[:2])),
            "tilt_error_true_rad": abs(torso_tilt_rad(robot) - reference.torso_tilt_rad),
            "terrain_left_m": float(terrain.height_at(soles["left"][0], soles["left"][1])),
            "terrain_right_m": float(terrain.height_at(soles["right"][0], soles["right"][1])),
            "step_height_ahead_true_m": step_height_ahead_m(terrain, next_step_x),
            "fall": event is not None and event.kind == "fall",
        })
        if event is not None:
            outcome = event.kind
            break
        if cog[0] >= course.goal_m:
            outcome = "goal"
            break
    log = pd.DataFrame(rows)
    travelled = float(log["cog_x_m"].iloc[-1] - log["cog_x_m"].iloc[0])
    summary = {
        "course": course.name, "gait": config.gait, "seed": config.seed, "outcome": outcome,
        "time_s": round(sim.time_s, 3), "distance_m": round(travelled, 3),
        "mean_speed_mps": round(travelled / sim.time_s, 4) if sim.time_s > 0 else 0.0,
        "transitions": len(motion.transitions), "event_reason": event.reason if event else "",
        "wall_s": round(time.perf_counter() - start, 2),
    }
    return Episode(log, summary, pd.DataFrame(decisions), list(motion.transitions))


def _mean_errors(samples) -> np.ndarray:
    """x1..x4 averaged over the samples since the last decision point.

    One 20 ms sample of a chattering contact is mostly noise; the layer
    decides once per step, on the step's average. A quantity missing in some
    samples (a ZMP with no limb loaded) is averaged over the others; missing
    in all of them, or with no sample yet, it is NaN, which the Falling Risk
    forecast reads as the worst case.
    """
    if not samples:
        return np.full(4, np.nan)
    samples = np.asarray(samples)
    counts = np.isfinite(samples).sum(axis=0)
    sums = np.where(np.isfinite(samples), samples, 0.0).sum(axis=0)
    return np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)


def plot_episode(episode: Episode, path) -> None:
    """COG and ZMP, speed, and x1..x6 against time, to a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    log = episode.log
    t = log["time_s"]
    fig, axes = plt.subplots(4, 1, figsize=(9, 9), sharex=True)
    axes[0].plot(t, log["cog_x_m"], label="COG x")
    axes[0].plot(t, log["cog_ref_x_m"], "--", label="COG x, plan")
    axes[0].plot(t, log["zmp_ref_x_m"], ":", label="ZMP x, plan")
    axes[0].set_ylabel("x [m]")
    axes[1].plot(t, log["cog_y_m"], label="COG y")
    axes[1].plot(t, log["cog_ref_y_m"], "--", label="COG y, plan")
    axes[1].plot(t, log["zmp_ref_y_m"], ":", label="ZMP y, plan")
    axes[1].set_ylabel("y [m]")
    axes[2].plot(t, log["speed_cmd_mps"], label="speed command")
    axes[2].set_ylabel("speed [m/s]")
    for name in MEASUREMENTS:
        axes[3].plot(t, log[name], lw=0.8, label=name)
    axes[3].set_ylabel("x1..x6 [SI]")
    axes[3].set_yscale("symlog", linthresh=0.01)
    axes[3].set_xlabel("time [s]")
    s = episode.summary
    axes[0].set_title(f"{s['course']}, {s['gait']}, seed {s['seed']}: {s['outcome']} at {s['time_s']} s "
                      f"{s['event_reason']}".strip())
    save_panels(fig, axes, path, episode.transitions)


def save_panels(fig, axes, path, transitions=()) -> None:
    """Legends, grids and the transitions (start, end, to gait) shaded on every panel; write the PNG."""
    import matplotlib.pyplot as plt

    for ax in axes:
        for start_s, end_s, _ in transitions:
            ax.axvspan(start_s, end_s, color="0.85", zorder=0)
        ax.legend(fontsize=7, loc="upper left")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description="Run one simulated episode; write its log (parquet) and a plot.")
    parser.add_argument("--course", default="flat", help="bundled course name or TOML path")
    parser.add_argument("--gait", default="biped", choices=sorted(WALKERS))
    parser.add_argument("--speed", type=float, default=0.08, help="commanded speed [m/s]")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--duration", type=float, default=60.0, help="[s]")
    parser.add_argument("--out", default="out/episode", help="folder for episode.parquet, episode.png")
    args = parser.parse_args(argv)
    episode = run_episode(EpisodeConfig(course=args.course, gait=args.gait, speed_mps=args.speed, seed=args.seed,
                                        duration_s=args.duration))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    episode.log.to_parquet(out / "episode.parquet", index=False)
    plot_episode(episode, out / "episode.png")
    print(json.dumps(episode.summary))
    print(f"wrote {out / 'episode.parquet'} and {out / 'episode.png'}")


if __name__ == "__main__":
    main()
