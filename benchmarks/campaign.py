"""Campaign throughput: episodes per hour on 1 and on 2 local worker processes, in the same run.

Both runs are :func:`learning.campaign.run_campaign` on the same episodes
(the bundled ``tiny`` campaign drawn out to 24 episodes of 3 simulated
seconds: every terrain kind, both gaits, pushes, speed changes), each into a
fresh directory, timed from the call to the last batch file written: pool
start, drawing the conditions, simulation, sending the logs back and
writing parquet. The two run in turn, three times each, and the figures are
the medians (the rule of ``benchmarks/timing.py``). The episodes are short
so that the script ends in about two minutes; a 20 s episode costs about 6
times as much simulation for the same overhead. ``mean_episode_wall_s_*``
is the simulation time of one episode inside its worker: if it grows from 1
to 2 workers, the two cores are not free (another process, or a shared
core) and the speedup says so.

Run: ``python benchmarks/campaign.py`` on a machine with at least 2 cores;
the last line is JSON. The load averages before and after are in it.
"""

import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

# benchmarks/learning.py would shadow the `learning` package; put the project first.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from learning.campaign import run_campaign
from learning.campaign.conditions import load_campaign_config

EPISODES = 24
DURATION_S = 3.0
REPEATS = 3


def episodes_per_hour(config, workers: int) -> tuple[float, float]:
    """Episodes per hour of wall time, and the mean in-worker time [s] of an episode."""
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        manifest = run_campaign(config, out, workers=workers, progress=False)
        elapsed = time.perf_counter() - start
    return len(manifest) / elapsed * 3600, float(manifest["wall_s"].mean())


def main():
    config = load_campaign_config("tiny").updated({"episodes": EPISODES, "duration_s": DURATION_S,
                                                   "batch_episodes": 4})
    load_before = os.getloadavg()[0]
    runs = {1: [], 2: []}
    for _ in range(REPEATS):  # alternating, so that a passing load falls on both
        for workers in runs:
            runs[workers].append(episodes_per_hour(config, workers))
    (one, one_wall), (two, two_wall) = ([statistics.median(column) for column in zip(*runs[w])] for w in (1, 2))
    figures = {
        "episodes_per_hour_1": round(one),
        "episodes_per_hour_2": round(two),
        "speedup_2_vs_1": round(two / one, 2),
        "mean_episode_wall_s_1": round(one_wall, 3),
        "mean_episode_wall_s_2": round(two_wall, 3),
        "episodes": EPISODES,
        "repeats": REPEATS,
        "duration_s": DURATION_S,
        "cores": os.cpu_count(),
        "load_1min_before": round(load_before, 2),
        "load_1min_after": round(os.getloadavg()[0], 2),
    }
    print(f"{EPISODES} episodes of {DURATION_S:g} s: {figures['episodes_per_hour_1']} episodes/h on 1 worker, "
          f"{figures['episodes_per_hour_2']} on 2 ({figures['speedup_2_vs_1']}x)")
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
