"""The robot's subcommands of ``falling-risk``: ``episode``, ``course`` and ``fig5``.

Registered in ``pyproject.toml`` under ``falling_risk.commands``; see
:mod:`falling_risk.cli` for what every command keeps to.
"""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

from falling_risk import load_model
from falling_risk.cli import Command, non_negative_float, positive_float
from robot.episode.closed_loop import COURSE_MODEL, STRATEGIES, run_course
from robot.episode.plots import plot_episode, plot_fig10
from robot.episode.runner import EpisodeConfig, run_episode
from robot.gait.switcher import MAX_SPEED_MPS
from robot.locomotion.analysis import plot_speed_regions, speed_regions
from robot.locomotion.parameters import LocomotionParameters
from robot.sim.course import bundled_courses

_LOG = logging.getLogger("falling-risk")


def _course_help() -> str:
    return f"bundled course name ({', '.join(bundled_courses())}) or a course TOML path"


def _add_episode_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--course", default="flat", help=_course_help())
    parser.add_argument("--gait", default="biped", choices=sorted(MAX_SPEED_MPS), help="the gait to walk in")
    parser.add_argument("--speed", type=non_negative_float, default=0.08,
                        help="commanded speed [m/s]; at most "
                             + ", ".join(f"{top:g} for the {gait}" for gait, top in MAX_SPEED_MPS.items()))
    parser.add_argument("--seed", type=int, default=0, help="seed of the sensor noise and of rough ground")
    parser.add_argument("--duration", type=positive_float, default=60.0, help="longest simulated time [s]")
    parser.add_argument("--out", default="out/episode", help="folder for episode.parquet and episode.png")


def _run_episode(args: argparse.Namespace) -> None:
    config = EpisodeConfig(course=args.course, gait=args.gait, speed_mps=args.speed, seed=args.seed,
                           duration_s=args.duration)
    episode = run_episode(config, progress=args.verbosity >= 0)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    episode.log.to_parquet(out / "episode.parquet", index=False)
    plot_episode(episode, out / "episode.png")
    print(json.dumps(episode.summary))
    _LOG.info("wrote %s and %s", out / "episode.parquet", out / "episode.png")


EPISODE = Command(
    "episode", "One simulated episode in DART at a fixed gait and speed: its log (parquet) and a plot.",
    _add_episode_arguments, _run_episode,
    description="The log has one row per control period (20 ms): time, x1..x6, gait, speed, phase, limb loads, "
                "ground truth and the fall flag. Prints the episode's summary as one line of JSON.")


def _add_parameters_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--params", default=None,
                        help="TOML file of locomotion parameters, keys of LocomotionParameters (default: Table I)")


def _parameters(args: argparse.Namespace) -> LocomotionParameters:
    return LocomotionParameters.from_toml(args.params) if args.params else LocomotionParameters()


def _add_course_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--course", default="paper_experiment", help=_course_help())
    parser.add_argument("--model", default=None,
                        help="Falling Risk model, its path without suffix (default: the bundled hand-set paper model)")
    _add_parameters_argument(parser)
    parser.add_argument("--strategy", default="both", choices=sorted(STRATEGIES),
                        help="gait selection and speed adjustment (both), one of them, or neither (fixed)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the sensor noise and of rough ground")
    parser.add_argument("--duration", type=positive_float, default=400.0, help="longest simulated time [s]")
    parser.add_argument("--out", default="out/paper_course", help="folder for log.parquet, decisions.parquet, "
                                                                  "fig10.png")


def _run_course(args: argparse.Namespace) -> None:
    model, params = load_model(args.model or COURSE_MODEL), _parameters(args)
    episode = run_course(args.course, model, args.strategy, params, seed=args.seed, duration_s=args.duration,
                         progress=args.verbosity >= 0)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    episode.log.to_parquet(out / "log.parquet", index=False)
    episode.decisions.to_parquet(out / "decisions.parquet", index=False)
    plot_fig10(episode, model, out / "fig10.png")
    summary = episode.summary
    print(json.dumps(summary))
    print(f"travel time {summary['time_s']:.1f} s, outcome {summary['outcome']}, "
          f"falls {int(summary['outcome'] == 'fall')}, transitions {summary['transitions']}")
    _LOG.info("wrote %s, %s and %s", out / "log.parquet", out / "decisions.parquet", out / "fig10.png")


COURSE = Command(
    "course", "The paper's experiment: a course in DART, gait and speed chosen by the locomotion layer.",
    _add_course_arguments, _run_course,
    description="At every decision point the robot reads Falling Risk for every gait over the horizon, picks the "
                "gait (strategy I) and adjusts the speed (strategy II). Writes the log and the decisions, a figure "
                "in the style of the paper's Fig. 10, and prints the travel time and the falls.")


def _add_fig5_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--gait", default="biped", choices=sorted(MAX_SPEED_MPS), help="whose Table I speeds")
    _add_parameters_argument(parser)
    parser.add_argument("--out", default="out/fig5_speed_gradient.png", help="the PNG to write")


def _run_fig5(args: argparse.Namespace) -> None:
    regions = speed_regions(args.gait, _parameters(args))
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    plot_speed_regions(regions, args.gait, args.out)
    for number, name in ((1, "stable"), (2, "uncertain"), (3, "unstable")):
        low, high = regions.bounds(number)
        print(f"region ({'i' * number}) {name:<9} S in [{low:.3f}, {high:.3f}]")
    _LOG.info("wrote %s", args.out)


FIG5 = Command(
    "fig5", "The paper's Fig. 5: dR/dv of strategy II over Falling Risk and speed, with its three regions.",
    _add_fig5_arguments, _run_fig5)
