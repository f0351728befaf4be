"""Biped fall rate against speed and roughness, over seeds: episodes from DART physics.

Each rough episode walks ``FLAT_BEFORE_M`` of flat ground, then ``--rough-m``
of random low boxes of a given height range, or the ``paper_experiment``
course's cushion segment (0.6 m of 8-12 mm sprung foam tiles: ``--roughness
"paper cushions"``), then flat ground to the goal, at a constant commanded
speed; the seed draws the boxes or tiles and the sensor noise. Two more rows: 2.5 m of flat ground, and the paper's
two 50 mm steps. A fall is whatever robot.episode.falls reads off the physics.

Three rates per cell, because a slower walk takes more steps over the same
ground (the step period is fixed, 1 s, so the step length is the speed):

- falls per episode, over the whole rough stretch;
- falls per 100 steps on the boxes (the hazard per step: the steps counted
  are those the COG made over the boxes until the episode ended);
- falls within the first ``--window-steps`` steps on the boxes, the same
  walking time at every speed.

Run: ``python scripts/fall_rates.py`` (``--help`` for the options; 10 seeds per cell, 1 m of boxes,
0.04-0.16 m/s; about 25 min on 2 cores); it prints markdown tables and, as
its last line, JSON.
"""

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from itertools import product

from falling_risk.cli import Command, positive_float, positive_int, run_standalone
from falling_risk.progress import progress
from robot.episode import EpisodeConfig, run_episode
from robot.sim.course import Course, paper_cushions
from robot.sim.terrain import Flat, RoughGround, Steps

ROUGHNESS_M = {"2-5 mm": (0.002, 0.005), "4-8 mm": (0.004, 0.008), "8-12 mm": (0.008, 0.012),
               "12-16 mm": (0.012, 0.016)}
SPEEDS_MPS = (0.04, 0.08, 0.12, 0.16)  #: the layer's range, and one step beyond it
CUSHIONS = "paper cushions"  #: the paper_experiment course's cushion segment, reseeded per episode
FLAT_BEFORE_M = 0.5


def rough_segment(name: str, rough_m: float) -> RoughGround:
    """The rough stretch of a terrain row: ``rough_m`` of rigid boxes of a height range, or the paper's cushions."""
    if name == CUSHIONS:
        return paper_cushions()
    return RoughGround(rough_m, height_range_m=ROUGHNESS_M[name], size_range_m=(0.10, 0.25), density_per_m2=20.0)


def rough_course(name: str, rough_m: float) -> Course:
    segment = rough_segment(name, rough_m)
    course = "cushions" if name == CUSHIONS else "rough_" + "_".join(f"{h * 1000:g}" for h in ROUGHNESS_M[name])
    return Course(course, (Flat(FLAT_BEFORE_M), segment, Flat(0.7)), goal_m=FLAT_BEFORE_M + segment.length_m + 0.5)


def flat_course() -> Course:
    return Course("flat_2_5", (Flat(2.7),), goal_m=2.5)


def steps_course() -> Course:
    """The paper's two 50 mm steps (up onto a platform and down), on flat ground."""
    return Course("two_steps", (Flat(1.0), Steps((0.05, -0.05), (0.3, 0.3)), Flat(0.7)), goal_m=2.2)


def exposure(log, rough_from_m: float, rough_to_m: float, window_steps: int) -> dict:
    """Steps taken over the boxes, and whether the fall came within the first ``window_steps`` of them."""
    on_rough = log[(log["cog_x_m"] >= rough_from_m) & (log["cog_x_m"] <= rough_to_m)]
    steps = on_rough["step_index"].nunique()
    fell = bool(log["fall"].iloc[-1])
    first = on_rough["step_index"].min() if steps else None
    early = fell and first is not None and log["step_index"].iloc[-1] - first < window_steps
    return {"rough_steps": int(steps), "fell_in_window": bool(early)}


def episode(args):
    name, course, speed, seed, rough_m, window_steps = args
    result = run_episode(EpisodeConfig(course=course, speed_mps=speed, seed=seed, duration_s=120.0))
    summary = dict(result.summary, terrain=name, speed_mps=speed)
    if name in (*ROUGHNESS_M, CUSHIONS):
        summary.update(exposure(result.log, FLAT_BEFORE_M, FLAT_BEFORE_M + rough_m, window_steps))
    return summary


def table(episodes, rows, speeds, cell) -> list[str]:
    """A markdown table: one row per terrain name (``"all boxes"`` pools every box height), one column per speed."""
    lines = ["| terrain | " + " | ".join(f"{v:.2f} m/s" for v in speeds) + " |", "|---|" + "---|" * len(speeds)]
    for name in rows:
        names = [n for n in ROUGHNESS_M] if name == "all boxes" else [name]
        cells = [cell([e for e in episodes if e["terrain"] in names and e["speed_mps"] == v]) for v in speeds]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return lines


def falls(episodes) -> int:
    return sum(e["outcome"] == "fall" for e in episodes)


def per_step(episodes, window_steps: int) -> str:
    """Falls per 100 steps on the boxes (95 % interval, Poisson), and falls within the first window."""
    n, steps = falls(episodes), max(sum(e["rough_steps"] for e in episodes), 1)
    low, high = (100 * q / steps for q in poisson_interval(n))
    return (f"{100 * n / steps:.1f} [{low:.1f}, {high:.1f}] per 100 of {steps}; "
            f"{sum(e['fell_in_window'] for e in episodes)}/{len(episodes)} in {window_steps}")


def poisson_interval(count: int, level: float = 0.95) -> tuple[float, float]:
    """Exact (Garwood) interval of a Poisson count."""
    from scipy.stats import chi2

    tail = (1 - level) / 2
    low = chi2.ppf(tail, 2 * count) / 2 if count else 0.0
    return low, chi2.ppf(1 - tail, 2 * count + 2) / 2


def print_tables(episodes, rough, speeds, window_steps: int) -> None:
    names = {e["terrain"] for e in episodes}
    print("Falls per episode:")
    rows = [*rough, *(n for n in ("flat", "50 mm steps") if n in names)]
    print("\n".join(table(episodes, rows, speeds, lambda cell: f"{falls(cell)}/{len(cell)}")))
    print(f"\nFalls per 100 steps on the boxes, and falls within the first {window_steps} steps on them:")
    pooled = ["all boxes"] if sum(name in ROUGHNESS_M for name in rough) > 1 else []
    print("\n".join(table(episodes, [*rough, *pooled], speeds, lambda cell: per_step(cell, window_steps))))


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seeds", type=positive_int, default=10, help="seeds per rough-ground cell")
    parser.add_argument("--other-seeds", type=positive_int, default=10, help="seeds per flat and steps cell")
    parser.add_argument("--rough-m", type=positive_float, default=1.0, help="length of the boxes [m]")
    parser.add_argument("--window-steps", type=positive_int, default=12,
                        help="falls within this many steps on the boxes are counted apart")
    parser.add_argument("--speeds", type=positive_float, nargs="+", default=SPEEDS_MPS, help="commanded speeds [m/s]")
    parser.add_argument("--roughness", nargs="+", default=list(ROUGHNESS_M), choices=[*ROUGHNESS_M, CUSHIONS],
                        help="box height ranges, or the paper's cushions")
    parser.add_argument("--workers", type=positive_int, default=2, help="worker processes")
    parser.add_argument("--tables-from", default=None,
                        help="print the tables of an earlier run from the JSON line it printed last; run nothing")


def _run(args: argparse.Namespace) -> None:
    rough = list(args.roughness)
    if args.tables_from:
        with open(args.tables_from) as file:
            print_tables(json.loads(file.readlines()[-1])["episodes"], rough, args.speeds, args.window_steps)
        return
    jobs = [(name, rough_course(name, args.rough_m), speed, seed, rough_segment(name, args.rough_m).length_m,
             args.window_steps) for name, speed, seed in product(rough, args.speeds, range(args.seeds))]
    jobs += [(name, course, speed, seed, args.rough_m, args.window_steps) for (name, course), speed, seed in
             product((("flat", flat_course()), ("50 mm steps", steps_course())), args.speeds, range(args.other_seeds))]
    with ProcessPoolExecutor(args.workers) as pool:
        episodes = list(progress(pool.map(episode, jobs), total=len(jobs), unit="episode",
                                 enabled=args.verbosity >= 0))
    print_tables(episodes, rough, args.speeds, args.window_steps)
    print(json.dumps({"episodes": episodes}))


COMMAND = Command("fall_rates", __doc__.splitlines()[0], _add_arguments, _run)

if __name__ == "__main__":
    sys.exit(run_standalone(COMMAND, "scripts/fall_rates.py"))
