"""Simulated seconds per wall second: the full loop next to ``world.step()`` alone.

The full loop is :func:`robot.episode.run_episode` on the flat course at
0.08 m/s for 20 simulated seconds at a 1 ms physics step: physics, the
walking controller (LIPM plan, foot force control and IK every 2 ms),
sensors and the measurement vector every 20 ms, a 667-beam laser scan every
100 ms. The
baseline, in the same run, is ``world.step()`` alone on the same robot
standing on the same ground for as long, with the servo commands set and
nothing else. ``controller_share`` is the full loop's extra time per
simulated second over the physics' own.

Run: ``python benchmarks/simulation.py``; the last line is JSON.
"""

import json
import time

import numpy as np

from robot.episode import EpisodeConfig, run_episode
from robot.sim.body import standing_positions
from robot.sim.course import load_course
from robot.sim.terrain import build_skeleton
from robot.sim.world import Simulation

SIMULATED_S = 20.0


def physics_only_realtime_factor(seconds: float) -> float:
    sim = Simulation([build_skeleton(load_course("flat").terrain())])
    q = standing_positions(sim.robot)
    q[5] += 0.001
    sim.robot.skeleton.setPositions(q)
    commands = np.zeros(sim.robot.skeleton.getNumDofs())
    steps = round(seconds / sim.time_step_s)
    start = time.perf_counter()
    for _ in range(steps):
        sim.robot.skeleton.setCommands(commands)
        sim.world.step()
    return steps * sim.time_step_s / (time.perf_counter() - start)


def main():
    physics = physics_only_realtime_factor(SIMULATED_S)
    start = time.perf_counter()
    episode = run_episode(EpisodeConfig(course="flat", speed_mps=0.08, duration_s=SIMULATED_S))
    full = episode.summary["time_s"] / (time.perf_counter() - start)
    figures = {
        "realtime_factor": round(full, 2),
        "physics_realtime_factor": round(physics, 2),
        "controller_share": round((1 / full - 1 / physics) / (1 / physics), 2),
        "time_step_s": 0.001,
        "simulated_s": episode.summary["time_s"],
        "outcome": episode.summary["outcome"],
    }
    print(f"full loop {figures['realtime_factor']}x real time, world.step() alone "
          f"{figures['physics_realtime_factor']}x; controller and sensors cost "
          f"{figures['controller_share']} of the physics' own time")
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
