"""One simulated episode: a course, a gait, a speed command, a seed, a duration.

The runner steps the physics at 1 ms and the walking controller every 2 ms
(the servos hold its targets and rates in between), and samples the measurement vector x1..x6, the privileged
ground truth and the robot's state every control period (20 ms). The laser
scans every 100 ms. The episode ends at the goal, at a fall or a divergence
read off the physics (:mod:`robot.falls`), or at the end of its duration.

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

from robot.course import Course, load_course
from robot.falls import FallDetector
from robot.gait.biped import BipedWalker
from robot.ground_truth import step_height_ahead_m, support_margin_m
from robot.laser import LaserRangeFinder, terrain_ahead
from robot.measurements import SensorNoise, error_measurements
from robot.sensors import torso_pitch_roll_rad
from robot.simulation import Push, Simulation
from robot.terrain import RoughGround, build_skeleton

MEASUREMENTS = ("x1", "x2", "x3", "x4", "x5", "x6")


@dataclass(frozen=True)
class EpisodeConfig:
    """What to simulate.

    ``speed_mps`` is a constant or a function of time [s] -> speed [m/s],
    read at every decision point (double support), where the walker takes a
    new speed for its next step. The seed drives the sensor noise and reseeds
    every rough segment of the course, so the same seed gives the same
    episode.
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

    def __post_init__(self):
        for key in ("duration_s", "time_step_s", "controller_period_s", "control_period_s", "laser_period_s"):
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
    """The per-control-period log and a summary of how the episode went."""

    log: pd.DataFrame
    summary: dict


def reseeded(course: Course, seed: int) -> Course:
    """The course with every rough segment drawn from ``seed`` (others unchanged)."""
    segments = [dataclasses.replace(s, seed=seed) if isinstance(s, RoughGround) else s for s in course.segments]
    return dataclasses.replace(course, segments=tuple(segments))


def run_episode(config: EpisodeConfig) -> Episode:
    """Simulate one episode; see :class:`EpisodeConfig`."""
    if config.gait != "biped":
        raise ValueError(f"gait: only 'biped' is simulated so far, got {config.gait!r}")
    course = config.course if isinstance(config.course, Course) else load_course(config.course)
    course = reseeded(course, config.seed)
    terrain = course.terrain()
    ground = build_skeleton(terrain)
    sim = Simulation([ground], time_step_s=config.time_step_s)
    sim.pushes = list(config.pushes)
    robot = sim.robot
    walker = BipedWalker(robot)
    robot.skeleton.setPositions(walker.initial_positions(ground_z_m=float(terrain.height_at(0.0, 0.0)) + 0.001))
    laser = LaserRangeFinder([ground], noise_std_m=config.laser_noise_m, seed=config.seed)
    rng = np.random.default_rng(config.seed)
    speed = config.speed_mps if callable(config.speed_mps) else (lambda _t, v=config.speed_mps: v)
    detector = FallDetector()
    controller_every = round(config.controller_period_s / config.time_step_s)
    control_every = round(config.control_period_s / config.time_step_s)
    laser_every = round(config.laser_period_s / config.time_step_s)
    rows, ahead, outcome, event = [], (np.nan, np.nan), "timeout", None
    previous_phase = None
    start = time.perf_counter()
    for k in range(round(config.duration_s / config.time_step_s)):
        if k % controller_every == 0:
            targets, rates, reference = walker.targets(sim.time_s, torso_pitch_roll_rad(robot))
            if reference.phase != previous_phase and reference.phase in ("standing", "double_support"):
                walker.planner.set_speed(min(speed(sim.time_s), walker.planner.max_speed_mps))
            previous_phase = reference.phase
        sim.step(targets, rates)
        if k % control_every:
            continue
        cog = robot.skeleton.getCOM()
        next_step_x = cog[0] + walker.planner.speed_mps * walker.planner.step_period_s
        if k % laser_every == 0:
            x5, x6 = terrain_ahead(laser.scan(robot.head.getWorldTransform()), [next_step_x])
            ahead = (float(x5[0]), float(x6[0]))
        x = error_measurements(robot, reference.zmp_m, reference.cog_position_m, 0.0, config.noise, rng)
        soles = {side: sole.getWorldTransform().translation() for side, sole in robot.soles.items()}
        event = detector.check(sim)
        rows.append({
            "time_s": sim.time_s, **dict(zip(MEASUREMENTS, (*x, *ahead))),
            "gait": config.gait, "speed_cmd_mps": walker.planner.speed_mps, "phase": reference.phase,
            "step_index": reference.step_index, "double_support": reference.is_double_support,
            "cog_x_m": cog[0], "cog_y_m": cog[1], "cog_z_m": cog[2],
            "cog_ref_x_m": reference.cog_position_m[0], "cog_ref_y_m": reference.cog_position_m[1],
            "zmp_ref_x_m": reference.zmp_m[0], "zmp_ref_y_m": reference.zmp_m[1],
            "support_margin_m": support_margin_m(robot),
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
        "event_reason": event.reason if event else "", "wall_s": round(time.perf_counter() - start, 2),
    }
    return Episode(log, summary)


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
    for ax in axes:
        ax.legend(fontsize=7, loc="upper left")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description="Run one simulated episode; write its log (parquet) and a plot.")
    parser.add_argument("--course", default="flat", help="bundled course name or TOML path")
    parser.add_argument("--speed", type=float, default=0.08, help="commanded speed [m/s]")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--duration", type=float, default=60.0, help="[s]")
    parser.add_argument("--out", default="out/episode", help="folder for episode.parquet, episode.png")
    args = parser.parse_args(argv)
    episode = run_episode(EpisodeConfig(course=args.course, speed_mps=args.speed, seed=args.seed,
                                        duration_s=args.duration))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    episode.log.to_parquet(out / "episode.parquet", index=False)
    plot_episode(episode, out / "episode.png")
    print(json.dumps(episode.summary))
    print(f"wrote {out / 'episode.parquet'} and {out / 'episode.png'}")


if __name__ == "__main__":
    main()
