"""What the laser reads as x6 (step height) on flat ground, the paper's cushions, a bump and steps.

The laser at the standing head height, level, at robot positions 0-0.2 m
(the range quanta fall differently on the ground at each); x6 at every
5 cm from 0.1 to 1.7 m ahead of it, on each terrain. Per terrain the
median, the 95th percentile and the largest x6 [mm] over the positions that
lie on it (or, for the steps and the bump, within 3 cm of an edge), read
two ways by :func:`robot.sim.laser.terrain_ahead`: as the episodes read it
(the spread of the profile) and with ``subtract_reading_errors`` (the
spread less what the readings' errors can explain).

Run ``python scripts/laser_readings.py`` (a few seconds); the last line is JSON.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys

import numpy as np

from falling_risk.cli import Command, markdown_table, positive_int, run_standalone
from robot.sim import body_spec as spec
from robot.sim.course import paper_cushions
from robot.sim.laser import LaserRangeFinder, sensor_pose, terrain_ahead
from robot.sim.terrain import Bumps, Flat, Steps, Terrain, build_skeleton

AHEAD_M = np.arange(0.1, 1.75, 0.05)  #: where x6 is read, ahead of the robot [m]
ROBOT_X_M = np.linspace(0.0, 0.2, 9)  #: where the robot stands [m]
LASER_HEIGHT_M = spec.standing_height_m() - spec.HEAD.size_m[2] / 2
EDGE_M = 0.03  #: a position this close to an edge reads the edge


def terrains(seeds: int) -> dict:
    """Per terrain: its segments (from x = 0) and which positions x [m] to count."""
    edges = np.array([1.2, 1.6])  # the two 50 mm steps
    bumps = np.array([1.0 - 0.25, 1.0 + 0.25])  # one 10 mm x 500 mm bump at x = 1 m
    out = {"flat": ([Flat(4.0)], lambda x: np.ones_like(x, bool)),
           "two 50 mm steps (edges)": ([Flat(1.2), Steps((0.05, -0.05), (0.4, 0.4)), Flat(2.0)],
                                       lambda x: np.min(np.abs(x[:, None] - edges), axis=1) < EDGE_M),
           "10 mm bump (edges)": ([Flat(0.5), Bumps(1.0, positions_m=(0.5,)), Flat(3.0)],
                                  lambda x: np.min(np.abs(x[:, None] - bumps), axis=1) < EDGE_M)}
    cushions = paper_cushions()
    for seed in range(seeds):  # the course's cushion segment (0.6 m of foam tiles), reseeded
        out[f"paper cushions, seed {seed}"] = ([Flat(0.3), dataclasses.replace(cushions, seed=seed), Flat(3.0)],
                                               lambda x: (x > 0.3 + EDGE_M) & (x < 0.9 - EDGE_M))
    return out


def readings_mm(segments, counted) -> tuple[np.ndarray, np.ndarray]:
    """x6 [mm] at every counted position ahead of every robot position: as the episodes read it, and less errors."""
    laser = LaserRangeFinder([build_skeleton(Terrain.from_segments(segments))])
    bare, proven = [], []
    for robot_x in ROBOT_X_M:
        scan = laser.scan(sensor_pose([robot_x, 0.0, LASER_HEIGHT_M]))
        positions = robot_x + AHEAD_M
        for out, subtract in ((bare, False), (proven, True)):
            _, x6 = terrain_ahead(scan, positions, subtract_reading_errors=subtract)
            out.append(1e3 * x6[counted(positions)])
    return np.concatenate(bare), np.concatenate(proven)


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seeds", type=positive_int, default=5, help="cushion layouts (default 5)")


def _run(args: argparse.Namespace) -> None:
    rows = []
    for name, (segments, counted) in terrains(args.seeds).items():
        row = {"terrain": name}
        for label, x6 in zip(("x6", "less errors"), readings_mm(segments, counted)):
            row |= {f"{label} median mm": round(float(np.median(x6)), 1),
                    f"{label} p95 mm": round(float(np.percentile(x6, 95)), 1),
                    f"{label} max mm": round(float(np.max(x6)), 1)}
        rows.append(row)
    print(markdown_table(rows))
    print(json.dumps({"terrains": rows}))


COMMAND = Command("laser_readings", __doc__.splitlines()[0], _add_arguments, _run)

if __name__ == "__main__":
    sys.exit(run_standalone(COMMAND, "scripts/laser_readings.py"))
