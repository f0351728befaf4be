"""The paper's two experiments in DART: Fig. 6 (strategy II on two bumps) and the course, case A against case B.

``fig6``: the biped on ``paper_simulation`` (two 10 mm x 500 mm bumps) with
speed adjustment alone (strategy II, Table I), over seeds; with
``--fixed-speed V``, at that fixed speed instead (is the speed what decides?). The paper saw the
speed rise on flat ground and fall on the bumps, with no fall. Per seed: the
outcome and the mean commanded speed while the COG is over a bump and while
it is on flat ground; a figure of S, R, v_n and v_b against time (the
first seed's), as the paper's Fig. 6.

``cases``: ``paper_experiment`` (cushions, then two 50 mm steps), the
hand-set model, case A (strategy I alone: gait selection) against case B
(strategies I and II), over seeds; each seed draws the cushions afresh.
The paper saw case A hand over to the quadruped at the cushions and case B
cross them slowly on two legs and change gait before the steps, back after
(80.6 s against 110 s). Per run: the outcome, the time to the goal, the gait
over the cushions and over the steps, where each change of gait began; a
Fig. 10 per case (the first seed's). Both tables compare the two cases'
times on the seeds both finish.

``models``: ``paper_experiment`` under strategies I and II (case B), the
bundled learned model against the hand-set one (each with its own stability
demand), on the same seeds: the same per-run table, and per model the falls,
the goals and the mean time on the seeds every model finishes.

Run ``python scripts/paper_experiment.py cases --out out/paper_experiment``
(``--help`` for the options; 10 seeds per case take about 35 min on 2
cores) or ``... fig6`` or ``... models``; each prints markdown tables and, as its last line, JSON.
"""

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

from falling_risk import load_model
from falling_risk.bundled import DEFAULT_MODEL, HANDSET_MODEL
from falling_risk.cli import Command, UsageError, markdown_table, positive_float, positive_int, run_standalone
from falling_risk.progress import progress
from robot.episode.closed_loop import run_course
from robot.episode.plots import plot_fig10
from robot.locomotion.parameters import LocomotionParameters
from robot.sim.course import load_course
from robot.sim.terrain import Bumps, RoughGround, Steps

CASES = {"A": "selection", "B": "both"}  #: the paper's case -> run_course's strategy
MODELS = {"learned": DEFAULT_MODEL, "hand-set": HANDSET_MODEL}  #: the models the ``models`` experiment compares


def segment_spans_m(course, kind) -> list[tuple[float, float]]:
    """(start, end) [m] along x of each segment of type ``kind``; for bumps, of each bump's footprint."""
    spans, start = [], 0.0
    for segment in course.segments:
        if isinstance(segment, kind):
            if isinstance(segment, Bumps):
                half = segment.diameter_m / 2
                spans += [(start + p - half, start + p + half) for p in segment.positions_m]
            else:
                spans.append((start, start + segment.length_m))
        start += segment.length_m
    return spans


def within(x_m: pd.Series, spans) -> pd.Series:
    """Whether each x lies in one of the spans."""
    return np.logical_or.reduce([(x_m >= a) & (x_m <= b) for a, b in spans])


def gaits_over(log: pd.DataFrame, spans) -> str:
    """The gait(s) the robot used with its COG over the spans: one name, ``"a+b"``, or ``"-"`` (never there)."""
    used = sorted(set(log.loc[within(log["cog_x_m"], spans), "gait"]))
    return "+".join(used) or "-"


def course_run(job) -> dict:
    """One closed-loop run of the course; its summary and what the robot did where.

    ``job`` is (course, case, model name, seed, duration [s], out): case A or B of the hand-set model, or
    case B of a model of :data:`MODELS` (case ``"model"``).
    """
    course_name, case, model_name, seed, duration_s, out = job
    model = load_model(MODELS[model_name])
    episode = run_course(course_name, model, CASES.get(case, "both"), seed=seed, duration_s=duration_s)
    course, log = load_course(course_name), episode.log
    if seed == out["first_seed"]:
        plot_fig10(episode, model, Path(out["dir"]) / f"fig10_{case}_{model_name}.png")
    s = episode.summary
    return {"case": case, "model": model_name, "seed": seed, "outcome": s["outcome"], "time_s": s["time_s"],
            "gait_on_cushions": gaits_over(log, segment_spans_m(course, RoughGround)),
            "gait_on_steps": gaits_over(log, segment_spans_m(course, Steps)),
            "transitions": " ".join(f"{to}@{x:.2f}m" for to, x in episode.transition_starts_m()),
            "event_reason": s["event_reason"]}


def fig6_run(job) -> dict:
    """One run on the bumps, of strategy II alone or at a fixed speed; its summary and the mean speed on and off them."""
    seed, out, fixed_speed_mps = job
    model = load_model(HANDSET_MODEL)
    if fixed_speed_mps is None:
        episode = run_course("paper_simulation", model, "speed", seed=seed)
        figure = "fig6_paper_simulation.png"
    else:
        params = LocomotionParameters(initial_speed_mps={**LocomotionParameters().initial_speed_mps,
                                                         "biped": fixed_speed_mps})
        episode = run_course("paper_simulation", model, "fixed", params, seed=seed)
        figure = f"fig6_fixed_{fixed_speed_mps:g}_mps.png"
    log = episode.log
    on_bump = within(log["cog_x_m"], segment_spans_m(load_course("paper_simulation"), Bumps))
    if seed == out["first_seed"]:
        plot_fig10(episode, model, Path(out["dir"]) / figure)
    s = episode.summary
    return {"seed": seed, "outcome": s["outcome"], "time_s": s["time_s"],
            "speed_on_flat_mps": round(float(log.loc[~on_bump, "speed_cmd_mps"].mean()), 4),
            "speed_on_bumps_mps": round(float(log.loc[on_bump, "speed_cmd_mps"].mean()), 4),
            "event_reason": s["event_reason"]}


def runs_summary(runs: list[dict], key: str) -> list[dict]:
    """Per value of ``key`` (case or model): falls, goals, the paper's case-B pattern, and the mean time on
    the seeds every value finishes."""
    values = sorted({r[key] for r in runs}, key=[r[key] for r in runs].index)
    finished = {value: {r["seed"]: r["time_s"] for r in runs if r[key] == value and r["outcome"] == "goal"}
                for value in values}
    common = sorted(set.intersection(*(set(seeds) for seeds in finished.values())))
    summary = []
    for value in values:
        mine = [r for r in runs if r[key] == value]
        summary.append({
            key: value, "runs": len(mine), "falls": sum(r["outcome"] == "fall" for r in mine),
            "goals": len(finished[value]),
            "biped on cushions, quadruped on steps": sum(r["gait_on_cushions"] == "biped"
                                                         and r["gait_on_steps"] == "quadruped" for r in mine),
            f"mean time on the {len(common)} seeds all finish [s]":
                round(float(np.mean([finished[value][s] for s in common])), 1) if common else "-"})
    return summary


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("experiment", choices=("cases", "fig6", "models"),
                        help="which of the paper's experiments, or the course on the learned and hand-set models")
    parser.add_argument("--seeds", type=positive_int, default=10, help="seeds per case (cases) or in all (fig6)")
    parser.add_argument("--first-seed", type=int, default=0, help="the seeds run from this one up")
    parser.add_argument("--out", default="out/paper_experiment", help="folder for the tables and figures")
    parser.add_argument("--models", nargs="+", choices=list(MODELS), default=list(MODELS),
                        help="models: which models to run")
    parser.add_argument("--duration", type=positive_float, default=400.0,
                        help="cases and models: the longest run [s]")
    parser.add_argument("--workers", type=positive_int, default=2, help="worker processes")
    parser.add_argument("--fixed-speed", type=positive_float, default=None, metavar="V",
                        help="fig6 only: the biped at this fixed speed [m/s] instead of strategy II, for comparison")


def _run(args: argparse.Namespace) -> None:
    if args.experiment != "fig6" and args.fixed_speed is not None:
        raise UsageError("--fixed-speed: for fig6 only; the cases and models are run by strategy I, II or both")
    out = {"dir": str(Path(args.out)), "first_seed": args.first_seed}
    Path(args.out).mkdir(parents=True, exist_ok=True)
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    if args.experiment == "cases":
        run, jobs = course_run, [("paper_experiment", case, "hand-set", seed, args.duration, out)
                                 for case in CASES for seed in seeds]
    elif args.experiment == "models":
        run, jobs = course_run, [("paper_experiment", "model", name, seed, args.duration, out)
                                 for name in args.models for seed in seeds]
    else:
        run, jobs = fig6_run, [(seed, out, args.fixed_speed) for seed in seeds]
    with ProcessPoolExecutor(args.workers) as pool:
        runs = list(progress(pool.map(run, jobs), total=len(jobs), unit="run", enabled=args.verbosity >= 0))
    tables = [markdown_table(runs)]
    if args.experiment != "fig6":
        tables.append(markdown_table(runs_summary(runs, "case" if args.experiment == "cases" else "model")))
    text = "\n\n".join(tables)
    name = args.experiment if args.fixed_speed is None else f"fig6_fixed_{args.fixed_speed:g}_mps"
    (Path(args.out) / f"{name}.md").write_text(text + "\n")
    print(text)
    print(json.dumps({"runs": runs}))


COMMAND = Command("paper_experiment", __doc__.splitlines()[0], _add_arguments, _run)

if __name__ == "__main__":
    sys.exit(run_standalone(COMMAND, "scripts/paper_experiment.py"))
