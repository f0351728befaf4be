"""``world.step()`` and its contact points with the pads touching through spheres (as built) or through their boxes.

The robot stands still on flat ground, on its soles and on four limbs, its
servo commands set to hold still and nothing else, as
``benchmarks/simulation.py``'s physics-only figures. For ``box``, each pad's
drawn box is made its collision shape again and its sphere's collision
dropped: the pads before they were rounded (commit 0d7e8ac). The variants
alternate ``--rounds`` times, so that both meet the machine's load alike.

Run: ``python benchmarks/pad_contacts.py``; the last line is JSON.
"""

import argparse
import json
import time

import numpy as np

from robot.gait.crawl import SPLAYED_STANCE, CrawlWalker
from robot.sim.body import build_robot, standing_positions
from robot.sim.course import load_course
from robot.sim.terrain import build_skeleton
from robot.sim.world import Simulation

SHAPES = ("box", "sphere")
STANCES = ("biped", "quadruped")


def _touch_through_boxes(robot) -> None:
    for pads in robot.pads.values():
        for pad in pads:
            box, sphere = pad.getShapeNodes()
            box.createCollisionAspect()
            box.createDynamicsAspect()
            sphere.removeCollisionAspect()
            sphere.removeDynamicsAspect()


def physics_only(shape: str, stance: str, seconds: float) -> dict:
    """``world.step()`` alone for ``seconds`` simulated, after 0.5 s to settle.

    Parameters
    ----------
    shape : str
        ``"sphere"`` (the pads as built) or ``"box"``.
    stance : str
        ``"biped"`` (on the soles) or ``"quadruped"`` (the crawl's splayed stance, four limbs).
    seconds : float
        Simulated time to clock [s].

    Returns
    -------
    dict
        ``realtime_factor`` (simulated over wall time) and ``contacts`` (contact points per step, mean).
    """
    robot = build_robot()
    if shape == "box":
        _touch_through_boxes(robot)
    sim = Simulation([build_skeleton(load_course("flat").terrain())], robot=robot)
    if stance == "biped":
        q = standing_positions(robot)
        q[5] += 0.001
    else:
        q = CrawlWalker(robot, stance=SPLAYED_STANCE).initial_positions(ground_z_m=0.001)
    robot.skeleton.setPositions(q)
    commands = np.zeros(robot.skeleton.getNumDofs())
    for _ in range(500):
        robot.skeleton.setCommands(commands)
        sim.world.step()
    steps, contacts = round(seconds / sim.time_step_s), 0
    start = time.perf_counter()
    for _ in range(steps):
        robot.skeleton.setCommands(commands)
        sim.world.step()
        contacts += sim.world.getLastCollisionResult().getNumContacts()
    return {"realtime_factor": steps * sim.time_step_s / (time.perf_counter() - start), "contacts": contacts / steps}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="simulated seconds per measurement")
    parser.add_argument("--rounds", type=int, default=3, help="measurements per shape and stance")
    args = parser.parse_args()
    runs = {(shape, stance): [] for stance in STANCES for shape in SHAPES}
    for _ in range(args.rounds):
        for key, results in runs.items():
            results.append(physics_only(*key, args.seconds))
    figures = {}
    for (shape, stance), results in runs.items():
        factors = [r["realtime_factor"] for r in results]
        contacts = results[0]["contacts"]
        print(f"{stance:9s} pads touching through their {shape:6s}: {min(factors):.2f}-{max(factors):.2f}x real time,"
              f" {contacts:.1f} contact points")
        figures[f"{stance}_{shape}"] = {"realtime_factor": [round(f, 2) for f in factors], "contacts": contacts}
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
