"""The learning subcommands of ``falling-risk``: ``campaign`` and ``train``.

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

from falling_risk.cli import Command, positive_float, positive_int
from learning.campaign.conditions import bundled_campaigns
from learning.campaign.runner import run_campaign
from learning.pipeline import HORIZONS_S, train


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
    parser.add_argument("--horizons", type=positive_float, nargs="+", default=list(HORIZONS_S),
                        help="H of the label Z [s], a fall within H; the model written is fitted for the first")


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
