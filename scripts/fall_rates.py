"""Biped fall rate against speed and roughness, over seeds: episodes from DART physics.

Each rough episode walks 0.5 m of flat ground, then ``--rough-m`` of random
low boxes (the paper's cushions) of a given height range, then flat ground
to the goal, at a constant commanded speed; the seed draws the boxes and
the sensor noise. Two more rows: 2.5 m of flat ground, and the paper's two
50 mm steps. A fall is whatever robot.falls reads off the physics.

Run: ``python scripts/fall_rates.py --seeds 10`` (about 10 min on 2 cores);
it prints a markdown table and, as its last line, JSON.
"""

import argparse
import json
from concurrent.futures import ProcessPoolExecutor
from itertools import product

from robot.course import Course
from robot.episode import EpisodeConfig, run_episode
from robot.terrain import Flat, RoughGround, Steps

ROUGHNESS_M = {"2-5 mm": (0.002, 0.005), "4-8 mm": (0.004, 0.008), "8-12 mm": (0.008, 0.012)}
SPEEDS_MPS = (0.04, 0.08, 0.12)


def rough_course(height_range_m, rough_m: float) -> Course:
    segments = (Flat(0.5), RoughGround(rough_m, height_range_m=height_range_m, size_range_m=(0.10, 0.25),
                                       density_per_m2=20.0), Flat(0.7))
    return Course("rough_" + "_".join(f"{h * 1000:g}" for h in height_range_m), segments, goal_m=0.5 + rough_m + 0.5)


def flat_course() -> Course:
    return Course("flat_2_5", (Flat(2.7),), goal_m=2.5)


def steps_course() -> Course:
    """The paper's two 50 mm steps (up onto a platform and down), on flat ground."""
    return Course("two_steps", (Flat(1.0), Steps((0.05, -0.05), (0.3, 0.3)), Flat(0.7)), goal_m=2.2)


def episode(args):
    name, course, speed, seed = args
    summary = run_episode(EpisodeConfig(course=course, speed_mps=speed, seed=seed, duration_s=120.0)).summary
    return name, speed, seed, summary


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--rough-m", type=float, default=1.5)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    jobs = [(name, rough_course(heights, args.rough_m), speed, seed)
            for (name, heights), speed, seed in product(ROUGHNESS_M.items(), SPEEDS_MPS, range(args.seeds))]
    jobs += [(name, course, speed, seed) for (name, course), speed, seed in
             product((("flat", flat_course()), ("50 mm steps", steps_course())), SPEEDS_MPS, range(args.seeds))]
    with ProcessPoolExecutor(args.workers) as pool:
        results = list(pool.map(episode, jobs))
    table = {}
    for name, speed, _, summary in results:
        cell = table.setdefault(name, {}).setdefault(speed, {"fall": 0, "goal": 0, "other": 0})
        cell[summary["outcome"] if summary["outcome"] in ("fall", "goal") else "other"] += 1
    print("| terrain | " + " | ".join(f"{v:.2f} m/s" for v in SPEEDS_MPS) + " |")
    print("|---|" + "---|" * len(SPEEDS_MPS))
    for name, row in table.items():
        cells = [f"{row[v]['fall']}/{sum(row[v].values())} fell" for v in SPEEDS_MPS]
        print(f"| {name} | " + " | ".join(cells) + " |")
    print(json.dumps({"fall_counts": {n: {str(v): c for v, c in r.items()} for n, r in table.items()},
                      "episodes": [dict(s, terrain=n, speed_mps=v) for n, v, _, s in results]}))


if __name__ == "__main__":
    main()
