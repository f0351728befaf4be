"""The robot's subcommands of ``falling-risk``: ``episode``, ``course``, ``render`` and ``fig5``.

Registered in ``pyproject.toml`` under ``falling_risk.commands``; see
:mod:`falling_risk.cli` for what every command keeps to.
"""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

from falling_risk import load_model
from falling_risk.cli import Command, UsageError, fraction, non_negative_float, positive_float
from robot.episode.closed_loop import COURSE_MODEL, STRATEGIES, run_course
from robot.episode.plots import plot_episode, plot_fig10, plot_risk_band
from robot.episode.render import Camera, ffmpeg_found, load_run, save_poses, write_animation, write_page, write_stills
from robot.episode.render.poses import POSES_FILE
from robot.episode.render.run import SUMMARY_FILE
from robot.episode.runner import Episode, EpisodeConfig, run_episode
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
    parser.add_argument("--out", default="out/episode",
                        help="folder for episode.parquet, episode.png, poses.npz and summary.json")


def _run_episode(args: argparse.Namespace) -> None:
    config = EpisodeConfig(course=args.course, gait=args.gait, speed_mps=args.speed, seed=args.seed,
                           duration_s=args.duration, record_poses=True)
    episode = run_episode(config, progress=args.verbosity >= 0)
    out = _write_run(episode, args.out, "episode.parquet")
    plot_episode(episode, out / "episode.png")
    print(json.dumps(episode.summary))
    _LOG.info("wrote %s, %s and %s", out / "episode.parquet", out / "episode.png", out / POSES_FILE)


def _write_run(episode: Episode, folder: str, log_name: str) -> Path:
    """The log, the poses and the summary into ``folder`` (made if need be), which ``falling-risk render`` reads."""
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    episode.log.to_parquet(out / log_name, index=False)
    save_poses(episode.poses, out / POSES_FILE)
    (out / SUMMARY_FILE).write_text(json.dumps(episode.summary) + "\n", encoding="utf-8")
    return out


EPISODE = Command(
    "episode", "One simulated episode in DART at a fixed gait and speed: its log (parquet) and a plot.",
    _add_episode_arguments, _run_episode,
    description="The log has one row per control period (20 ms): time, x1..x6, gait, speed, phase, limb loads, "
                "ground truth and the fall flag. Prints the episode's summary as one line of JSON.")


def _add_parameters_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--params", default=None,
                        help="TOML file of locomotion parameters, keys of LocomotionParameters (default: Table I, "
                             "with the model's stability demand where a course run's model has one)")


def _parameters(args: argparse.Namespace) -> LocomotionParameters | None:
    return LocomotionParameters.from_toml(args.params) if args.params else None


def _add_course_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--course", default="paper_experiment", help=_course_help())
    parser.add_argument("--model", default=None,
                        help="Falling Risk model, its path without suffix (default: the bundled learned model)")
    _add_parameters_argument(parser)
    parser.add_argument("--strategy", default="both", choices=sorted(STRATEGIES),
                        help="gait selection and speed adjustment (both), one of them, or neither (fixed)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the sensor noise and of rough ground")
    parser.add_argument("--duration", type=positive_float, default=400.0, help="longest simulated time [s]")
    parser.add_argument("--risk-quantile", type=fraction(one_allowed=False), default=None,
                        help="decide on this posterior quantile of S under the model's CPT counts, in (0, 1), for "
                             "example 0.95, instead of S itself (default: S)")
    parser.add_argument("--out", default="out/paper_course",
                        help="folder for log.parquet, decisions.parquet, fig10.png, risk_band.png (a model with "
                             "CPT counts), poses.npz and summary.json")


def _run_course(args: argparse.Namespace) -> None:
    model, params = load_model(args.model or COURSE_MODEL), _parameters(args)
    episode = run_course(args.course, model, args.strategy, params, seed=args.seed, duration_s=args.duration,
                         progress=args.verbosity >= 0, record_poses=True, risk_quantile=args.risk_quantile)
    out = _write_run(episode, args.out, "log.parquet")
    episode.decisions.to_parquet(out / "decisions.parquet", index=False)
    plot_fig10(episode, model, out / "fig10.png")
    if model.cpt_counts is not None:
        plot_risk_band(episode, model, out / "risk_band.png")
    summary = episode.summary
    print(json.dumps(summary))
    print(f"travel time {summary['time_s']:.1f} s, outcome {summary['outcome']}, "
          f"falls {int(summary['outcome'] == 'fall')}, transitions {summary['transitions']}")
    _LOG.info("wrote %s, %s, %s and %s", out / "log.parquet", out / "decisions.parquet", out / "fig10.png",
              out / POSES_FILE)


COURSE = Command(
    "course", "The paper's experiment: a course in DART, gait and speed chosen by the locomotion layer.",
    _add_course_arguments, _run_course,
    description="At every decision point the robot reads Falling Risk for every gait over the horizon, picks the "
                "gait (strategy I) and adjusts the speed (strategy II). Writes the log and the decisions, a figure "
                "in the style of the paper's Fig. 10, and prints the travel time and the falls.")


_RENDER_FORMATS = ("gif", "mp4", "html")


def _formats(text: str) -> tuple[str, ...]:
    formats = tuple(f.strip() for f in text.split(",") if f.strip())
    unknown = [f for f in formats if f not in _RENDER_FORMATS]
    if unknown or not formats:
        raise argparse.ArgumentTypeError(f"expected some of {', '.join(_RENDER_FORMATS)}, comma-separated, got {text}")
    return formats


def _times(text: str) -> list[float]:
    return [non_negative_float(t) for t in text.split(",")]


def _size(text: str) -> tuple[int, int]:
    width, _, height = text.partition("x")
    size = (int(width), int(height))
    if not all(64 <= n <= 4096 for n in size):
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT in pixels, each 64 to 4096, got {text}")
    return size


def _add_render_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("run_dir", metavar="RUN_DIR",
                        help="a folder written by `falling-risk episode` or `falling-risk course` (with poses.npz)")
    parser.add_argument("--out", default=None, help="folder for the files written (default: RUN_DIR)")
    parser.add_argument("--name", default="render", help="the files' name: NAME.gif, NAME.mp4, NAME.html, NAME_T.png")
    parser.add_argument("--formats", type=_formats, default="gif,html",
                        help="what to write, comma-separated: gif, mp4 (needs ffmpeg on PATH), html")
    parser.add_argument("--fps", type=positive_float, default=10.0,
                        help="animation frames per simulated second, played in real time; at most 50, one per "
                             "control period")
    parser.add_argument("--page-fps", type=positive_float, default=50.0,
                        help="the page's frames per simulated second (every pose: 60 kB per simulated second)")
    parser.add_argument("--start", type=non_negative_float, default=0.0, help="the window's start [s] (default: 0, the run's start)")
    parser.add_argument("--end", type=positive_float, default=None, help="the window's end [s] (default: the run's end)")
    parser.add_argument("--frames", type=_times, default=None,
                        help="comma-separated times [s]: write a PNG still at each, OUT/NAME_<time>s.png, instead "
                             "of the animation and the page (default: none)")
    parser.add_argument("--size", type=_size, default="640x400", help="the image's WIDTHxHEIGHT [px]")
    parser.add_argument("--azimuth", type=float, default=-60.0,
                        help="the camera's direction from the robot [deg] about the vertical, from its walking "
                             "direction (-90: from its right side)")
    parser.add_argument("--elevation", type=float, default=20.0, help="the camera's height above the horizon [deg]")
    parser.add_argument("--distance", type=positive_float, default=2.6, help="the camera's distance [m]")


def _run_render(args: argparse.Namespace) -> None:
    run = load_run(args.run_dir)
    out = Path(args.out or args.run_dir)
    out.mkdir(parents=True, exist_ok=True)
    camera = Camera(args.azimuth, args.elevation, args.distance, *args.size)
    if args.frames:
        for path in write_stills(run, args.frames, out, args.name, camera):
            print(path)
        return
    if "mp4" in args.formats and not ffmpeg_found():
        raise UsageError("--formats mp4: ffmpeg is not on PATH (matplotlib writes MP4 through it); write a gif")
    frames = run.frames(args.fps, args.start, args.end)
    for suffix in (f for f in args.formats if f != "html"):
        write_animation(run, out / f"{args.name}.{suffix}", frames, args.fps, camera, progress=args.verbosity >= 0)
        print(out / f"{args.name}.{suffix}")
    if "html" in args.formats:
        size = write_page(run, out / f"{args.name}.html", run.frames(args.page_fps, args.start, args.end), camera)
        print(out / f"{args.name}.html")
        _LOG.info("the page is %.1f MB", size / 1e6)


RENDER = Command(
    "render", "Watch a run: the robot's bodies over the terrain as an animation (GIF, MP4) and an HTML page.",
    _add_render_arguments, _run_render,
    description="Reads a folder written by `falling-risk episode` or `falling-risk course` (the poses, the log and, "
                "for a course, the decisions) and draws the robot's boxes over the terrain, the camera following "
                "it, with the time, gait, mode, speed command and S(a) per gait overlaid. The page is one file that "
                "a browser plays offline: drag to orbit, the wheel to zoom, a slider for the time. --frames writes "
                "stills instead.")


def _add_fig5_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--gait", default="biped", choices=sorted(MAX_SPEED_MPS), help="whose Table I speeds")
    _add_parameters_argument(parser)
    parser.add_argument("--out", default="out/fig5_speed_gradient.png", help="the PNG to write")


def _run_fig5(args: argparse.Namespace) -> None:
    regions = speed_regions(args.gait, _parameters(args) or LocomotionParameters())
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    plot_speed_regions(regions, args.gait, args.out)
    for number, name in ((1, "stable"), (2, "uncertain"), (3, "unstable")):
        low, high = regions.bounds(number)
        print(f"region ({'i' * number}) {name:<9} S in [{low:.3f}, {high:.3f}]")
    _LOG.info("wrote %s", args.out)


FIG5 = Command(
    "fig5", "The paper's Fig. 5: dR/dv of strategy II over Falling Risk and speed, with its three regions.",
    _add_fig5_arguments, _run_fig5)
