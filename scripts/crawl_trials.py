"""Multi-seed trials of the quadruped crawl (robot.gait.crawl) on flat ground, steps and rough boxes.

Physics at 1 ms, the controller every 2 ms, falls from ``robot.episode.falls`` judged
against the crawl's planned torso tilt. One process, one episode at a time.
By default the robot starts in the transitions' default stance and crawls
in the splayed one, as the gait switcher runs it. The seed draws the start
(heading within 0.2 rad of the course's, 5 cm of place either way) and, on
rough ground, the boxes. With ``--avoid-edges`` the laser scans every
100 ms, as in an episode, and the crawl keeps its footholds clear of the
step edges it shows (``CrawlWalker.see``; the episodes do not, see
docs/simulation.md). Run ``python scripts/crawl_trials.py --help``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from falling_risk.cli import Command, positive_float, run_standalone
from falling_risk.errors import InvalidInputError
from falling_risk.progress import progress
from robot.episode.falls import FallDetector
from robot.episode.measurements import SensorNoise
from robot.episode.observe import Senses, attach_sensing
from robot.gait.crawl import SPLAYED_STANCE, CrawlStance, CrawlWalker, stance_positions
from robot.sim.body import build_robot
from robot.sim.course import Course
from robot.sim.sensors import measured_zmp, torso_heading_rad, torso_pitch_roll_rad, torso_side_roll_rad  # the truth
from robot.sim.terrain import Flat, RoughGround, Steps, build_skeleton
from robot.sim.world import Simulation, placed

COURSES = {
    "flat": lambda seed: Course("flat", (Flat(3.0),), goal_m=3.0),
    "steps": lambda seed: Course("steps", (Flat(0.8), Steps((0.05, -0.05), (0.3, 0.3)), Flat(1.0)), goal_m=2.4),
    "rough": lambda seed: Course("rough", (Flat(0.8), RoughGround(1.5, height_range_m=(0.008, 0.012),
                                                                    size_range_m=(0.10, 0.25),
                                                                    density_per_m2=20.0, seed=seed), Flat(1.0)),
                                 goal_m=3.3),
}


STANCES = {"default": CrawlStance(), "splayed": SPLAYED_STANCE}


#: Every how many physics steps (1 ms) the laser scans: the episodes' 100 ms.
LASER_STEPS = 100


def trial(course: str, speed_mps: float, seed: int = 0, distance_m: float = 2.5, max_s: float | None = None,
          avoid_edges: bool = False, **walker_kwargs) -> dict:
    """Crawl ``distance_m`` (COG) on ``course``; a summary of outcome, attitude, loads and COG tracking.

    ``avoid_edges`` shows the walker a laser scan every 100 ms; ``walker_kwargs`` go to :class:`CrawlWalker`.
    """
    terrain = COURSES[course](seed).terrain()
    ground = build_skeleton(terrain)
    sim = Simulation([ground])
    rng = np.random.default_rng(seed)
    start_stance = walker_kwargs.get("start_stance") or walker_kwargs.get("stance", CrawlStance())
    q = stance_positions(sim.robot, start_stance, [0.0, 0.0, float(terrain.height_at(0.0, 0.0)) + 0.001])
    start = placed(q, rng.uniform(-0.2, 0.2), [*rng.uniform(-0.05, 0.05, 2), 0.0])
    sim.robot.skeleton.setPositions(start)
    if inside := sim.bodies_in_terrain():
        raise InvalidInputError(f"{course} seed {seed}: the start pose puts {', '.join(inside)} inside the terrain")
    hardware, sensed = attach_sensing(sim, start, rng=rng)  # the walker sees the sensors through the estimate
    senses = Senses(ground, sensed, SensorNoise(), 0.0, rng) if avoid_edges else None  # the laser, placed scans
    walker = CrawlWalker.from_robot(build_robot(), sensed, speed_mps=speed_mps, **walker_kwargs)
    detector = FallDetector()
    max_s = max_s or 1.3 * distance_m / speed_mps + 10.0
    start_x = sim.robot.skeleton.getCOM()[0]
    rows, event, outcome, wall = [], None, "timeout", time.perf_counter()
    for k in range(round(max_s / sim.time_step_s)):
        if senses is not None and k % LASER_STEPS == 0:
            walker.see(senses.placed_scan(hardware.laser_scan(senses.laser)))
        if k % 2 == 0:
            targets, rates, reference = walker.targets(sim.time_s, sensed)
        sim.step(targets, rates)
        if k % 20:
            continue
        cog = sim.robot.skeleton.getCOM()
        pitch, roll = torso_pitch_roll_rad(sim.robot)[0], torso_side_roll_rad(sim.robot)
        loads = walker.limb_loads_n()
        rows.append((sim.time_s, reference.is_double_support, min(loads[limb] for limb in reference.stance),
                     pitch - reference.torso_tilt_rad, roll, *(cog[:2] - reference.cog_position_m[:2]),
                     *(measured_zmp(sim.robot) - reference.zmp_m[:2])))
        if event := detector.check(sim, tilt_reference_rad=reference.torso_tilt_rad):
            outcome = event.kind
            break
        if cog[0] - start_x >= distance_m:
            outcome = "goal"
            break
    r = np.array(rows, dtype=float)
    settled = r[r[:, 0] > min(5.0, r[-1, 0] / 2)]
    shifts = settled[settled[:, 1] > 0]
    return {
        "course": course, "speed_mps": speed_mps, "seed": seed, "outcome": outcome,
        "reason": event.reason if event else "", "time_s": round(sim.time_s, 1),
        "distance_m": round(float(sim.robot.skeleton.getCOM()[0] - start_x), 3),
        "max_abs_roll_rad": round(float(np.abs(settled[:, 4]).max()), 3),
        "max_abs_pitch_err_rad": round(float(np.abs(settled[:, 3]).max()), 3),
        "min_load_4down_n": round(float(shifts[:, 2].min()), 1) if len(shifts) else None,
        "share_4down_below_10n": round(float((shifts[:, 2] < 10).mean()), 3) if len(shifts) else None,
        "min_load_stance_n": round(float(settled[:, 2].min()), 1),
        "cog_err_rms_m": [round(float(np.sqrt(np.nanmean(settled[:, i] ** 2))), 3) for i in (5, 6)],
        "zmp_err_rms_m": [round(float(np.sqrt(np.nanmean(settled[:, i] ** 2))), 3) for i in (7, 8)],
        "final_heading_rad": round(torso_heading_rad(sim.robot), 3),
        "wall_s": round(time.perf_counter() - wall, 1),
    }


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("course", choices=sorted(COURSES), help="where to crawl")
    parser.add_argument("--speed", type=positive_float, default=0.025, help="commanded speed [m/s]")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0], help="one trial per seed")
    parser.add_argument("--distance", type=positive_float, default=2.5, help="COG travel to reach [m]")
    parser.add_argument("--max-s", type=positive_float, default=None,
                        help="simulated time limit [s] (default: 1.3 x distance / speed + 10 s)")
    parser.add_argument("--stance", choices=sorted(STANCES), default="splayed", help="the stance it crawls in")
    parser.add_argument("--start-stance", choices=sorted(STANCES), default="default", help="the stance it starts in")
    parser.add_argument("--avoid-edges", action="store_true",
                        help="show the crawl the laser's scans: footholds off the step edges")


def _run(args: argparse.Namespace) -> None:
    for seed in progress(args.seeds, unit="trial", enabled=args.verbosity >= 0):
        result = trial(args.course, args.speed, seed, args.distance, args.max_s, args.avoid_edges,
                       stance=STANCES[args.stance], start_stance=STANCES[args.start_stance])
        print(json.dumps(result | {"stance": args.stance, "start_stance": args.start_stance,
                                   "avoid_edges": args.avoid_edges}),
              flush=True)


COMMAND = Command("crawl_trials", __doc__.splitlines()[0], _add_arguments, _run,
                  description="Prints one line of JSON per trial.")

if __name__ == "__main__":
    sys.exit(run_standalone(COMMAND, "scripts/crawl_trials.py"))
