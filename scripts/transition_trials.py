"""The transitions over seeds, both ways on flat ground or begun on the paper's cushions: falls, durations, margins.

On flat ground (``--ground flat``), per seed: the robot stands at a random
place and heading on the ground (x, y within 0.3 m, yaw within 0.4 rad)
after a random settling time (0.2-1.0 s) in the start pose, and the
transition reads the sensor hardware (its default noise, bias and latency;
the force sensors' noise ``--force-noise``, N per axis) through the state
estimator.

The contact solver splits a statically indeterminate load differently from
one 1 ms step to the next, so a limb that carries 50 N on average reads 0
now and then: the support margin is reported both at every step and as the
best over each 20 ms window (a limb counts as loaded if it was within the
window).

Begun on the cushions (``--ground cushions``), per seed: an episode on
0.3 m of flat ground, the ``paper_experiment`` course's cushion segment
(0.6 m of sprung foam tiles) reseeded, and flat ground beyond. The biped
walks onto the tiles at 0.04 m/s; at its first decision point with the
estimated COG past a position drawn in [0.35, 0.50] m it is asked for the
quadruped, and the gait switcher stops it and runs the transition where it
stands, as in a course run. The crawl then stands (speed 0) until the
episode ends (after twice the walk's nominal time, the transition's and
20 s). A fall before the transition began is the walk's, not the
transition's, and is reported apart. Only this direction: a crawl's stop
waits for level ground (its four limbs within 15 mm), so the way back does
not begin on the tiles.

Run ``python scripts/transition_trials.py --help`` for the options.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys

import numpy as np

from falling_risk.cli import Command, non_negative_float, positive_int, run_standalone
from falling_risk.progress import progress
from robot.episode.falls import FallDetector
from robot.episode.ground_truth import support_margin_m
from robot.episode.observe import attach_sensing
from robot.episode.policy import Decision, DecisionPoint
from robot.episode.runner import EpisodeConfig, run_episode
from robot.gait import transition
from robot.gait.biped import BipedWalker
from robot.gait.crawl import CrawlWalker
from robot.sim.body import build_robot
from robot.sim.course import Course, paper_cushions
from robot.sim.hardware import SensorSpec
from robot.sim.sensors import limb_vertical_forces_n
from robot.sim.terrain import Flat, Terrain, build_skeleton
from robot.sim.world import Simulation, placed

WINDOW_STEPS = 20
#: Where the cushions begin on the course of ``--ground cushions`` [m], the biped's speed onto them [m/s], and
#: the range of the COG positions [m] past which it is asked for the quadruped.
CUSHIONS_FROM_M = 0.3
WALK_ON_MPS = 0.04
SWITCH_RANGE_M = (0.35, 0.50)


def trial(to: str, seed: int, force_noise_n: float = 0.0) -> dict:
    """One transition from a seeded start; the result as plain numbers."""
    rng = np.random.default_rng(seed)
    sim = Simulation([build_skeleton(Terrain.from_segments([Flat(3.0)]))])
    robot = sim.robot
    walker = BipedWalker(robot) if to == "quadruped" else CrawlWalker(robot)
    q = placed(walker.initial_positions(0.001), rng.uniform(-0.4, 0.4), [*rng.uniform(-0.3, 0.3, 2), 0.0])
    robot.skeleton.setPositions(q)
    _, sensed = attach_sensing(sim, q, dataclasses.replace(SensorSpec(), force_noise_n=force_noise_n), rng)
    hold = q[sorted(robot.dof.values())]
    for _ in range(int(rng.uniform(0.2, 1.0) / sim.time_step_s)):
        sim.step(hold)
    controller = transition.Transition(build_robot(), sensed.positions(), to=to)
    detector = FallDetector()
    start_s, step = sim.time_s, 0
    margins, windowed, event, worst_segment = [], [], None, None
    final_loads = []
    while True:
        t = sim.time_s - start_s
        if step % 2 == 0:
            if controller.done(t) or t > 2 * controller.duration_s:
                break
            targets, rates, reference = controller.targets(t, sensed)
        sim.step(targets, rates)
        step += 1
        margin = support_margin_m(robot)
        margins.append(margin)
        if step % WINDOW_STEPS == 0:
            window = np.nanmax(margins[-WINDOW_STEPS:])
            if not windowed or window < min(windowed):
                worst_segment = reference.segment
            windowed.append(window)
            if event := detector.check(sim, tilt_reference_rad=reference.torso_tilt_rad):
                break
        if t > controller.duration_s - 0.2:
            final_loads.append(list(limb_vertical_forces_n(robot).values()))
    loads = np.mean(final_loads, axis=0) if final_loads else np.full(4, np.nan)
    return {"to": to, "seed": seed, "event": event, "duration_s": sim.time_s - start_s,
            "min_margin_m": float(np.nanmin(margins)), "min_window_margin_m": float(np.nanmin(windowed)),
            "worst_segment": worst_segment, "final_loads_n": np.round(loads, 1).tolist()}


class SwitchPast:
    """Walk as a biped at :data:`WALK_ON_MPS`; at the first decision point with the COG past ``switch_x_m``,
    change to the quadruped, which then stands (speed 0)."""

    def __init__(self, switch_x_m: float):
        self.switch_x_m = switch_x_m

    def decide(self, point: DecisionPoint) -> Decision:
        if point.gait == "biped":
            return Decision("quadruped" if point.cog_x_m >= self.switch_x_m else "biped", WALK_ON_MPS)
        return Decision(point.gait, 0.0)


def cushion_trial(seed: int, transition_s: float = 12.0) -> dict:
    """Biped to quadruped, begun where the biped stops on the paper's cushions (reseeded by ``seed``)."""
    cushions = paper_cushions()
    course = Course("cushions_transition", (Flat(CUSHIONS_FROM_M), cushions, Flat(2.0)), goal_m=2.6)
    switch_x_m = float(np.random.default_rng(seed).uniform(*SWITCH_RANGE_M))
    duration_s = 2 * switch_x_m / WALK_ON_MPS + transition_s + 20.0
    episode = run_episode(EpisodeConfig(course=course, gait="biped", speed_mps=WALK_ON_MPS, seed=seed,
                                        duration_s=duration_s, transition_s=transition_s),
                          policy=SwitchPast(switch_x_m))
    log, summary = episode.log, episode.summary
    began = log[log["mode"] == "transition"]
    first = began.iloc[0] if len(began) else None
    fell = summary["outcome"] in ("fall", "diverged")
    end_s = float(log["time_s"].iloc[-1])
    if first is None:
        result = "walk fell" if fell else "no transition"
    elif not episode.transitions:
        result = "fell in the transition" if fell else "transition unfinished"
    else:
        result = "fell standing after it" if fell else "ok"
    on_tiles = None if first is None else int(first["terrain_left_m"] > 0) + int(first["terrain_right_m"] > 0)
    return {"seed": seed, "result": result, "reason": summary["event_reason"], "end_s": round(end_s, 2),
            "switch_x_m": round(switch_x_m, 3),
            "began_s": None if first is None else round(float(first["time_s"]), 2),
            "began_cog_x_m": None if first is None else round(float(first["cog_x_m"]), 3),
            "soles_on_tiles": on_tiles,
            "on_cushions": first is not None and float(first["cog_x_m"]) <= CUSHIONS_FROM_M + cushions.length_m,
            "duration_s": round(episode.transitions[0][1] - episode.transitions[0][0], 2) if episode.transitions
            else None}


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seeds", type=positive_int, default=10, help="trials per direction")
    parser.add_argument("--ground", choices=("flat", "cushions"), default="flat",
                        help="both ways on flat ground, or biped to quadruped begun where the biped stops on the "
                             "paper's cushions")
    parser.add_argument("--force-noise", type=non_negative_float, default=SensorSpec().force_noise_n,
                        help="Gaussian noise of each force axis of the limb-end sensors [N]")


def _run(args: argparse.Namespace) -> None:
    if args.ground == "cushions":
        for seed in progress(range(args.seeds), unit="trial", enabled=args.verbosity >= 0):
            print(json.dumps(cushion_trial(seed)), flush=True)
        return
    trials = [(to, seed) for to in ("quadruped", "biped") for seed in range(args.seeds)]
    for to, seed in progress(trials, unit="trial", enabled=args.verbosity >= 0):
        r = trial(to, seed, args.force_noise)
        event = f"{r['event'].kind} at {r['event'].time_s:.2f} s: {r['event'].reason}" if r["event"] else "ok"
        print(f"{to:9s} seed {seed:2d} {event:8s} {r['duration_s']:5.2f} s  margin min {r['min_margin_m']:+.3f} "
              f"windowed {r['min_window_margin_m']:+.3f} ({r['worst_segment']})  final loads "
              f"(LS RS LH RH) {r['final_loads_n']}", flush=True)


COMMAND = Command("transition_trials", __doc__.splitlines()[0], _add_arguments, _run)

if __name__ == "__main__":
    sys.exit(run_standalone(COMMAND, "scripts/transition_trials.py"))
