"""The learning subcommands of ``falling-risk``: ``campaign``, ``train``, ``evaluate`` and ``online``.

Registered in ``pyproject.toml`` under ``falling_risk.commands``; see
:mod:`falling_risk.cli` for what every command keeps to.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from collections import Counter
from pathlib import Path

from falling_risk import load_model
from falling_risk.bundled import DEFAULT_MODEL
from falling_risk.cli import Command, fraction, markdown_table, positive_float, positive_int
from learning.campaign.conditions import bundled_campaigns
from learning.campaign.labels import STEP
from learning.campaign.runner import run_campaign
from learning.online.runs import START_MODELS, online_runs
from learning.pipeline import HORIZONS, against_best_sentence, evaluate, train
from robot.episode.closed_loop import STRATEGIES


def _add_config_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("config", help=f"campaign TOML path, or a bundled campaign's name "
                                       f"({', '.join(bundled_campaigns())})")
    parser.add_argument("--workers", type=positive_int, default=None,
                        help="local worker processes (default: one per core)")


def _end_on_sigterm() -> None:
    """A terminated campaign unwinds like an interrupted one: queued episodes are cancelled and the workers
    end with their running episode, rather than being left behind as orphans."""
    signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(128 + signum))


def _add_campaign_arguments(parser: argparse.ArgumentParser) -> None:
    _add_config_arguments(parser)
    parser.add_argument("--out", required=True, help="folder for the batch files and manifest.json (resumes)")
    parser.add_argument("--scheduler", default=None,
                        help="a Dask scheduler's address (tcp://host:8786), to run on its cluster; needs the "
                             "'cluster' extra (default: local processes)")


def _run_campaign(args: argparse.Namespace) -> None:
    _end_on_sigterm()
    start = time.perf_counter()
    episodes = run_campaign(args.config, args.out, workers=args.workers, scheduler=args.scheduler,
                            progress=args.verbosity >= 0)
    print(json.dumps({"out": str(args.out), "episodes": len(episodes),
                      "outcomes": dict(Counter(episodes["outcome"])), "wall_s": round(time.perf_counter() - start, 1)}))


CAMPAIGN = Command(
    "campaign", "Run a campaign of simulated episodes into parquet batches; resume it if OUT holds part of it.",
    _add_campaign_arguments, _run_campaign,
    description="Each episode's conditions are drawn from the config, seeded; a campaign killed at any point "
                "loses at most the batches it had not written. Prints one line of JSON at the end.")


def _add_train_arguments(parser: argparse.ArgumentParser) -> None:
    _add_config_arguments(parser)
    parser.add_argument("--out", required=True,
                        help="folder for the model, its report and the campaign (its episodes/ resumes)")
    parser.add_argument("--horizons", type=_horizon, nargs="+", default=list(HORIZONS),
                        help=f"the label Z's horizons: {STEP!r} (a fall during the time step k) or H [s] (a fall "
                             "within H); the model written is fitted for the first")


def _horizon(text: str):
    """A horizon of ``--horizons``: ``step`` or a positive number of seconds."""
    return STEP if text == STEP else positive_float(text)


def _run_train(args: argparse.Namespace) -> None:
    _end_on_sigterm()
    report = train(args.config, args.out, tuple(args.horizons), args.workers, progress=args.verbosity >= 0)
    print(json.dumps({"out": args.out, "episodes": report["episodes"],
                      "chosen": {h: e["chosen"] for h, e in report["horizons"].items()}}))


TRAIN = Command(
    "train", "The offline pipeline: a campaign, labels, structure, CPTs, baselines and a report, to a model.",
    _add_train_arguments, _run_train,
    description="Runs (or resumes) the campaign into OUT/episodes, labels it for every horizon, learns a "
                "structure, fits the CPTs, compares with the baselines on held-out episodes and writes "
                "OUT/model.bifxml and model.json, OUT/report.md with its calibration plots, and OUT/campaign.toml.")


def _add_evaluate_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("episodes", help="a campaign's output folder (falling-risk campaign --out): the episodes "
                                         "to score on")
    parser.add_argument("--model", default=None, help="the model file (default: the bundled learned model)")
    parser.add_argument("--trained-on", default=None, metavar="TRAIN_OUT",
                        help="the falling-risk train --out folder the model came from: the baselines are fitted on "
                             "the training part of its episodes (default: no baselines but the hand-set model)")
    parser.add_argument("--horizon", type=_horizon, default=None,
                        help=f"the label's horizon, {STEP!r} or H [s] (default: the one the model was fitted for)")
    parser.add_argument("--out", default=None, help="a markdown file for the table (default: print only)")


def _run_evaluate(args: argparse.Namespace) -> None:
    result = evaluate(load_model(args.model or DEFAULT_MODEL), args.episodes, args.trained_on, args.horizon)
    text = (f"{result['label']}: {result['episodes']} episodes, {result['rows']} rows, falls per gait "
            f"{result['falls']}\n\n{markdown_table(result['scores'])}\n\n"
            f"{against_best_sentence(result['roc_auc against the best other'], 'the model')}\n")
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")
    print(text)
    print(json.dumps(result))


EVALUATE = Command(
    "evaluate", "Score a model, and baselines fitted on its training episodes, on another campaign's episodes.",
    _add_evaluate_arguments, _run_evaluate,
    description="The episodes are labelled at the horizon the model was fitted for, as train labels them; the "
                "scores are those of train's report (ROC-AUC, average precision, Brier, log loss, ECE, lead time). "
                "Use it on a campaign of conditions the training campaign never drew. Prints the table, then one "
                "line of JSON.")


def _add_online_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--course", default="paper_experiment",
                        help="bundled course name or a course TOML path")
    parser.add_argument("--runs", type=positive_int, default=30, help="closed-loop runs, each on a new seed")
    parser.add_argument("--start", choices=START_MODELS, default="learned",
                        help="the model the first run decides on")
    parser.add_argument("--strategy", choices=sorted(STRATEGIES), default="both",
                        help="gait selection and speed adjustment, one of them, or neither")
    parser.add_argument("--first-seed", type=int, default=1000, help="the first run's seed; run i has it plus i")
    parser.add_argument("--prior-rows", type=positive_float, default=None,
                        help="the start model's weight: its tables count as this many rows per parent "
                             "configuration (default: the learned start's own counts, 100 rows for the hand-set "
                             "start, 2 for the uniform one)")
    parser.add_argument("--forgetting", type=fraction(one_allowed=True), default=1.0,
                        help="per labelled row, the factor by which older counts weigh less, in (0, 1] "
                             "(1: nothing forgotten)")
    parser.add_argument("--risk-quantile", type=fraction(one_allowed=False), default=None,
                        help="decide on this posterior quantile of S under the counts learned so far, in (0, 1), "
                             "for example 0.95, instead of S itself (default: S)")
    parser.add_argument("--out", required=True, help="folder for runs.csv, stream.parquet, counts.npz, the model, "
                                                     "learning_curve.png and summary.json")


def _run_online(args: argparse.Namespace) -> None:
    _end_on_sigterm()
    start = time.perf_counter()
    runs = online_runs(args.course, args.runs, args.start, args.out, strategy=args.strategy,
                       first_seed=args.first_seed, prior_rows=args.prior_rows, forgetting=args.forgetting,
                       risk_quantile=args.risk_quantile)
    print(json.dumps({"out": str(args.out), "runs": len(runs), "falls": int(runs["fell"].sum()),
                      "falls_last_10": int(runs["fell"].tail(10).sum()),
                      "wall_s": round(time.perf_counter() - start, 1)}))


ONLINE = Command(
    "online", "Online-learning simulation runs: closed-loop course runs, the Falling Risk learned as the robot goes.",
    _add_online_arguments, _run_online,
    description="Each run is the paper's closed loop on a new seed, deciding on the model learned so far; rows "
                "are labelled as their horizon ends (a fall labels them at once), learned by stepwise EM in "
                "batches and swapped into the forecast between two control periods, and the counts are "
                "checkpointed after every run. Prints one line of JSON at the end.")
