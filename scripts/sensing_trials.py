"""Walking and crawling on flat ground with the sensor model: falls, time to the goal, and the estimate's errors.

Per gait, speed and seed: one episode (:func:`robot.episode.run_episode`) on
the bundled ``flat`` course to its goal, with the sensor hardware at
``SensorSpec()`` (or ``--ideal``: no noise, bias, latency or quantisation)
and the controllers reading only the state estimate. Reported per episode:
the outcome, the simulated time, and the estimate's errors against the
log's ground truth: the rms and largest error of the torso's pitch and
roll, and of the COG's horizontal position at the end (leg odometry).

Run ``python scripts/sensing_trials.py --help`` for the options; the last
line is JSON.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from falling_risk.cli import Command, positive_int, run_standalone
from robot.episode import EpisodeConfig, run_episode
from robot.sim.hardware import SensorSpec


def trial(gait: str, speed_mps: float, seed: int, ideal: bool = False) -> dict:
    """One episode on ``flat`` to its goal; its outcome and the estimate's errors as plain numbers.

    Parameters
    ----------
    gait : str
        ``biped`` or ``quadruped``.
    speed_mps : float
        The constant commanded speed [m/s].
    seed : int
        The episode's seed.
    ideal : bool
        Sensors without noise, bias, latency or quantisation.

    Returns
    -------
    dict
        Gait, speed, seed, outcome, time [s], the rms and largest pitch and roll errors [rad], the COG's error
        at the end [m].
    """
    sensors = SensorSpec.ideal() if ideal else SensorSpec()
    duration_s = 2.0 * 2.5 / speed_mps + 10.0
    episode = run_episode(EpisodeConfig(course="flat", gait=gait, speed_mps=speed_mps, seed=seed,
                                        duration_s=duration_s, sensors=sensors))
    log = episode.log
    row = {"gait": gait, "speed_mps": speed_mps, "seed": seed, "outcome": episode.summary["outcome"],
           "time_s": episode.summary["time_s"], "reason": episode.summary["event_reason"]}
    for angle in ("pitch", "roll"):
        error = (log[f"{angle}_est_rad"] - log[f"{angle}_true_rad"]).to_numpy()
        row[f"{angle}_rms_rad"] = round(float(np.sqrt(np.mean(error**2))), 4)
        row[f"{angle}_max_rad"] = round(float(np.abs(error).max()), 4)
    end = log.iloc[-1]
    row["cog_end_error_m"] = round(float(np.hypot(end["cog_est_x_m"] - end["cog_x_m"],
                                                  end["cog_est_y_m"] - end["cog_y_m"])), 4)
    return row


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seeds", type=positive_int, default=10, help="seeds per gait and speed")
    parser.add_argument("--biped-speeds", type=float, nargs="*", default=[0.04, 0.08, 0.12],
                        help="biped speeds [m/s]")
    parser.add_argument("--crawl-speeds", type=float, nargs="*", default=[0.0375], help="crawl speeds [m/s]")
    parser.add_argument("--ideal", action="store_true", help="ideal sensors, for comparison")


def _run(args: argparse.Namespace) -> None:
    cells = [("biped", s) for s in args.biped_speeds] + [("quadruped", s) for s in args.crawl_speeds]
    rows = []
    for gait, speed in cells:
        for seed in range(args.seeds):
            row = trial(gait, speed, seed, args.ideal)
            rows.append(row)
            print(" ".join(f"{key}={value}" for key, value in row.items()), flush=True)
    print(json.dumps(rows))


COMMAND = Command("sensing_trials", __doc__.splitlines()[0], _add_arguments, _run)

if __name__ == "__main__":
    sys.exit(run_standalone(COMMAND, "scripts/sensing_trials.py"))
