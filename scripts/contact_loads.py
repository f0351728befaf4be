"""Sole loads at every 1 ms physics step: how smooth the contacts are.

The biped walks flat ground at a constant speed (physics at 1 ms, the
walker every 2 ms on the state estimate fed by the default sensor hardware,
as the episode runner drives it); every physics step the
stance sole's normal force (``robot.sim.sensors.sole_normal_forces_n``) is
taken in *steady single support*: from the third step on, leaving out the
first and last ``--trim`` seconds of each single support (touch-down and
lift-off). Reported per speed: the share of those samples within 0.5-1.5
body weights, their range, and the chatter (the change from one 1 ms step
to the next). With ``--cushions`` it walks the ``paper_experiment`` course
instead and reports the same for single supports whose stance sole stands
on a cushion (the ground under it more than 5 mm above the floor), until the
course's flat stretch after them.

Run: ``python scripts/contact_loads.py`` (about 1 min on 2 cores); it
prints a markdown table and, as its last line, JSON.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from falling_risk.cli import Command, positive_float, run_standalone
from robot.episode.falls import FallDetector
from robot.episode.observe import attach_sensing
from robot.gait.biped import BipedWalker
from robot.sim.course import load_course
from robot.sim.sensors import sole_normal_forces_n
from robot.sim.terrain import build_skeleton
from robot.sim.world import GRAVITY_MPS2, Simulation

SPEEDS_MPS = (0.04, 0.08, 0.12)
CUSHION_M = 0.005  #: a sole stands on a cushion when the ground under it is higher than this [m]


def stance_loads(course: str, speed_mps: float, duration_s: float, trim_s: float,
                 on_cushions: bool = False, pad_stiffness_scale: float = 1.0) -> dict:
    """Walk ``course`` at ``speed_mps`` and summarise the stance sole's 1 ms loads in steady single support.

    Parameters
    ----------
    course : str
        A bundled course name.
    speed_mps : float
        The commanded walking speed [m/s].
    duration_s : float
        Simulated time to walk [s] (less if the robot falls).
    trim_s : float
        Left out at the start and end of every single support [s].
    on_cushions : bool
        Keep only samples whose stance sole stands on a cushion.
    pad_stiffness_scale : float
        The pads' stiffness times this, their damping times its square root (as the loss factor
        gives it), to find the stable range.

    Returns
    -------
    dict
        Sample count, share within 0.5-1.5 body weights, the 1st/50th/99th
        percentile and extremes of the load [body weights], the median and
        99th percentile of its change from one step to the next [body
        weights], and how the walk ended.
    """
    course_ = load_course(course)
    terrain = course_.terrain()
    sim = Simulation([build_skeleton(terrain)])
    robot = sim.robot
    robot.pad_stiffness_n_per_m *= pad_stiffness_scale
    robot.pad_damping_n_s_per_m *= np.sqrt(pad_stiffness_scale)
    walker = BipedWalker(robot)
    start = walker.initial_positions(ground_z_m=0.001)
    robot.skeleton.setPositions(start)
    _, sensed = attach_sensing(sim, start)
    walker.set_speed(speed_mps)
    weight_n = robot.skeleton.getMass() * GRAVITY_MPS2
    detector, samples, previous, outcome = FallDetector(), [], None, "walking"
    step, started_s = None, 0.0
    for k in range(int(round(duration_s / sim.time_step_s))):
        if k % 2 == 0:
            targets, rates, reference = walker.targets(sim.time_s, sensed)
        sim.step(targets, rates)
        load_n = sole_normal_forces_n(robot)
        if k % 10 == 0 and (event := detector.check(sim)):
            outcome = f"{event.kind} at {event.time_s:.2f} s"
            break
        stance = reference.stance
        if reference.phase == "single_support" and reference.step_index != step:
            step, started_s = reference.step_index, sim.time_s
        steady = (reference.phase == "single_support" and reference.step_index >= 3
                  and started_s + trim_s <= sim.time_s <= started_s + reference.phase_duration_s - trim_s)
        if steady and on_cushions:
            x, y = robot.soles[stance].getWorldTransform().translation()[:2]
            steady = float(terrain.height_at(x, y)) > CUSHION_M
        if not steady:
            previous = None
            continue
        value = load_n[stance] / weight_n
        samples.append((value, abs(value - previous) if previous is not None else np.nan))
        previous = value
    s = np.array(samples, dtype=float).reshape(-1, 2)
    loads, changes = s[:, 0], s[~np.isnan(s[:, 1]), 1]
    if not len(loads):
        return {"course": course, "speed_mps": speed_mps, "samples": 0, "outcome": outcome}
    return {
        "course": course, "speed_mps": speed_mps, "samples": int(len(loads)),
        "share_within_0_5_1_5": round(float(((loads >= 0.5) & (loads <= 1.5)).mean()), 4),
        "load_bw_p1_p50_p99": [round(float(v), 3) for v in np.percentile(loads, [1, 50, 99])],
        "load_bw_min_max": [round(float(loads.min()), 3), round(float(loads.max()), 3)],
        "change_bw_p50_p99": [round(float(v), 3) for v in np.percentile(changes, [50, 99])] if len(changes) else None,
        "outcome": outcome,
    }


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--speeds", type=positive_float, nargs="+", default=list(SPEEDS_MPS), help="[m/s]")
    parser.add_argument("--duration", type=positive_float, default=15.0, help="simulated seconds per walk")
    parser.add_argument("--trim", type=positive_float, default=0.1,
                        help="left out at each end of a single support [s]")
    parser.add_argument("--pad-stiffness-scale", type=positive_float, default=1.0,
                        help="the pads' stiffness times this (their damping times its square root)")
    parser.add_argument("--cushions", action="store_true",
                        help="walk the paper_experiment course and keep the samples on its cushions")


def _run(args: argparse.Namespace) -> None:
    course = "paper_experiment" if args.cushions else "flat"
    results = [stance_loads(course, speed, args.duration, args.trim, on_cushions=args.cushions,
                            pad_stiffness_scale=args.pad_stiffness_scale) for speed in args.speeds]
    print("| course | speed | samples | within 0.5-1.5 BW | load p1 / p50 / p99 [BW] | min / max [BW] "
          "| 1 ms change p50 / p99 [BW] | end |")
    print("|---|---|---|---|---|---|---|---|")
    for r in results:
        if not r["samples"]:
            print(f"| {r['course']} | {r['speed_mps']:g} | 0 | | | | | {r['outcome']} |")
            continue
        change = r["change_bw_p50_p99"] or ["", ""]
        print(f"| {r['course']} | {r['speed_mps']:g} | {r['samples']} | {100 * r['share_within_0_5_1_5']:.1f} % "
              f"| {' / '.join(map(str, r['load_bw_p1_p50_p99']))} | {' / '.join(map(str, r['load_bw_min_max']))} "
              f"| {' / '.join(map(str, change))} | {r['outcome']} |")
    print(json.dumps(results))


COMMAND = Command("contact_loads", __doc__.splitlines()[0], _add_arguments, _run,
                  description="Prints a markdown table and, as its last line, JSON.")

if __name__ == "__main__":
    sys.exit(run_standalone(COMMAND, "scripts/contact_loads.py"))
