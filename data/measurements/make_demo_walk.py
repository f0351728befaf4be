"""Write demo_walk.csv: the readings of one simulated walk on the paper's course, one row per step.

The biped walks the paper's course (``data/courses/paper_experiment.toml``:
0.3 m of flat ground, 0.6 m of cushions, 0.6 m of flat ground, then a 50 mm
platform) in the DART simulation, in one gait at Table I's basis speed of
0.08 m/s (``falling-risk course --strategy fixed --seed 0 --duration 30``).
Each row is one time step k as the locomotion layer decides on it
(:func:`learning.campaign.labels.step_labels`): x1..x4 averaged over the
step, x5 and x6 read by the laser where the step lands, x7 the speed it
was commanded (above the slowest of Table I's range), the gait, and
whether the step ended in a fall. Seed 0's biped crosses the cushions (its
errors peak there, at 10-14 s), reads the riser ahead from 20.9 s, cannot
climb it, and steps against it until it falls there at 28.7 s.

Run: ``python data/measurements/make_demo_walk.py`` (about a minute). The
same machine writes the same file, and another machine may not: a walk of
DART contacts is chaotic, and other floating-point hardware or library
builds change its readings from the second step on (at 1e-4 by 1.9 s). The
file of 2026-12-24 afternoon, written on the machine of the earlier
sessions, stood against the riser to the end; this one, written on the AMD
EPYC of 2026-12-24 evening, falls.
``tests/test_bundled.py`` simulates the walk again on the machine that runs
it and compares the files.
"""

from pathlib import Path

from learning.campaign.labels import speed_reading_mps_per_gait, step_labels
from robot.episode.closed_loop import run_course

COURSE = "paper_experiment"
SEED = 0
DURATION_S = 30.0
COLUMNS = ["time_s", "x1", "x2", "x3", "x4", "x5", "x6", "x7", "gait"]


def main(out: Path = Path(__file__).with_name("demo_walk.csv")) -> None:
    episode = run_course(COURSE, strategy="fixed", seed=SEED, duration_s=DURATION_S)
    steps = step_labels(episode.log, episode.summary["outcome"])
    steps["x7"] = speed_reading_mps_per_gait(steps["gait"], steps["speed_cmd_mps"])
    table = steps[COLUMNS].assign(fall=steps["Z"])
    table.to_csv(out, index=False, float_format="%.6g")
    print(f"wrote {out} ({len(table)} steps, {episode.summary['outcome']} at {episode.summary['time_s']} s)")


if __name__ == "__main__":
    main()
