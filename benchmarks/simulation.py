"""Simulated seconds per wall second: the biped, the crawl and a closed-loop course run, next to ``world.step()``.

Three loops at a 1 ms physics step, in one run:

* ``biped``: :func:`robot.episode.run_episode` on the flat course at 0.08 m/s
  for 20 simulated seconds (physics, the walking controller every 2 ms, the
  ZMP filter every 4 ms, sensors, x1..x6, ground truth and the log every
  20 ms, a 667-beam laser scan every 100 ms);
* ``crawl``: the same on all fours (the quadruped crawl at 0.0375 m/s, the
  locomotion layer's top crawl speed) for 20 simulated seconds;
* ``course``: :func:`robot.episode.run_course` on ``paper_experiment``, seed 0,
  to its goal (93 simulated seconds: biped, a transition, the crawl over the
  cushions and the 50 mm steps, a transition back, biped), with the laser,
  Falling Risk and the locomotion layer at every decision point.

Each loop's ``realtime_factor_*`` is its simulated time over its wall time.
The time ``world.step()`` itself takes inside the loop is clocked there (a
pass-through around the DART world adds about 0.3 us to a 200 us step), so
``controller_share_*`` is everything else (controllers, sensors, laser,
Falling Risk, the locomotion layer, the log) over that physics time: at most
1 is the target. The baselines, in the same run, are ``world.step()`` alone
on the same robot standing on the same ground with its servo commands set
and nothing else, on its soles (``physics_realtime_factor``, the figure of
earlier runs) and in the crawl stance on four limbs
(``physics_realtime_factor_crawl_stance``); four contacts cost the solver
more than two.

Run: ``python benchmarks/simulation.py``; the last line is JSON.
"""

import contextlib
import json
import time

import numpy as np

from robot.episode import EpisodeConfig, run_course, run_episode
from robot.gait.crawl import SPLAYED_STANCE, CrawlWalker
from robot.sim.body import standing_positions
from robot.sim.course import load_course
from robot.sim.terrain import build_skeleton
from robot.sim.world import Simulation

SIMULATED_S = 20.0
CRAWL_SPEED_MPS = 0.0375


class _TimedWorld:
    """The DART world, with the wall time of its ``step()`` added up; everything else passes through."""

    def __init__(self, world):
        self._world = world
        self.step_s = 0.0

    def step(self):
        start = time.perf_counter()
        self._world.step()
        self.step_s += time.perf_counter() - start

    def __getattr__(self, name):
        return getattr(self._world, name)


@contextlib.contextmanager
def physics_clocked():
    """Within it, every new :class:`Simulation` clocks its ``world.step()``; yields the list of their clocks."""
    clocks, original = [], Simulation.__init__

    def init(self, *args, **kwargs):
        original(self, *args, **kwargs)
        self.world = _TimedWorld(self.world)
        clocks.append(self.world)

    Simulation.__init__ = init
    try:
        yield clocks
    finally:
        Simulation.__init__ = original


def physics_only_realtime_factor(seconds: float, stance: str = "biped") -> float:
    """``world.step()`` alone: the robot standing on flat ground (on its soles, or on four limbs), servo commands
    set to hold still."""
    sim = Simulation([build_skeleton(load_course("flat").terrain())])
    if stance == "biped":
        q = standing_positions(sim.robot)
        q[5] += 0.001
    else:
        q = CrawlWalker(sim.robot, stance=SPLAYED_STANCE).initial_positions(ground_z_m=0.001)
    sim.robot.skeleton.setPositions(q)
    commands = np.zeros(sim.robot.skeleton.getNumDofs())
    steps = round(seconds / sim.time_step_s)
    start = time.perf_counter()
    for _ in range(steps):
        sim.robot.skeleton.setCommands(commands)
        sim.world.step()
    return steps * sim.time_step_s / (time.perf_counter() - start)


def clocked(run) -> dict:
    """Run ``run()`` (it returns an Episode) with its physics clocked: the wall and CPU times, the physics' own."""
    with physics_clocked() as clocks:
        wall, cpu = time.perf_counter(), time.process_time()
        episode = run()
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    simulated = episode.summary["time_s"]
    physics = sum(clock.step_s for clock in clocks)
    return {"realtime_factor": simulated / wall, "cpu_realtime_factor": simulated / cpu,
            "physics_in_loop_realtime_factor": simulated / physics, "controller_share": (wall - physics) / physics,
            "simulated_s": simulated, "wall_s": wall, "outcome": episode.summary["outcome"],
            "transitions": episode.summary["transitions"]}


def main():
    physics = physics_only_realtime_factor(SIMULATED_S, "biped")
    physics_crawl = physics_only_realtime_factor(SIMULATED_S, "quadruped")
    loops = {
        "biped": clocked(lambda: run_episode(EpisodeConfig(course="flat", speed_mps=0.08, duration_s=SIMULATED_S))),
        "crawl": clocked(lambda: run_episode(EpisodeConfig(course="flat", gait="quadruped", speed_mps=CRAWL_SPEED_MPS,
                                                           duration_s=SIMULATED_S))),
        "course": clocked(lambda: run_course("paper_experiment", seed=0)),
    }
    figures = {f"{key}_{name}": round(value, 2) for name, loop in loops.items()
               for key, value in loop.items() if key in ("realtime_factor", "cpu_realtime_factor",
                                                         "physics_in_loop_realtime_factor", "controller_share")}
    figures.update({
        "physics_realtime_factor": round(physics, 2),
        "physics_realtime_factor_crawl_stance": round(physics_crawl, 2),
        "realtime_factor": figures["realtime_factor_biped"],  # the keys of earlier runs: the biped loop
        "controller_share": figures["controller_share_biped"],
        "time_step_s": 0.001,
        **{f"simulated_s_{name}": loop["simulated_s"] for name, loop in loops.items()},
        **{f"outcome_{name}": loop["outcome"] for name, loop in loops.items()},
        "transitions_course": loops["course"]["transitions"],
    })
    print(f"world.step() alone: {physics:.2f}x real time standing on the soles, {physics_crawl:.2f}x on four limbs")
    for name, loop in loops.items():
        print(f"{name:6s} {loop['realtime_factor']:.2f}x real time ({loop['simulated_s']:.1f} s simulated in "
              f"{loop['wall_s']:.1f} s, {loop['outcome']}); its world.step() {loop['physics_in_loop_realtime_factor']:.2f}x;"
              f" controllers, sensors and the rest cost {loop['controller_share']:.2f} of the physics' own time")
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
