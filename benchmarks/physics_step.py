"""What one ``world.step()`` of the robot costs, split by what DART has to solve.

The baseline is the step of ``benchmarks/simulation.py``'s physics-only
figure: the robot standing 1 mm above flat ground, servo commands set to
hold still. Beside it, in the same run (the variants alternate ``--rounds``
times, so that they meet the machine's load alike):

* ``collision``: the collision detection alone, on that standing pose;
* ``air``: the robot 10 m up, falling: every velocity servo (24 joints, 16
  pads) a row of the constraint problem, no contact;
* ``air_pads_passive``: the same with the 16 pads' servos off;
* ``air_no_gravity``: 10 m up without gravity: the servos already at their
  commanded (zero) velocities, so no row at all.

The differences split the standing step into the joint servos, the pads'
servos, the contacts and the rest. Run: ``python benchmarks/physics_step.py``;
the last line is JSON (microseconds per step, and each part's share of the
standing step).
"""

import argparse
import json
import time

import dartpy as dart
import numpy as np

from robot.sim.body import standing_positions
from robot.sim.course import load_course
from robot.sim.terrain import build_skeleton
from robot.sim.world import Simulation

VARIANTS = ("standing", "collision", "air", "air_pads_passive", "air_no_gravity")


def _simulation(variant: str) -> Simulation:
    sim = Simulation([build_skeleton(load_course("flat").terrain())])
    q = standing_positions(sim.robot)
    q[5] += 0.001 if variant in ("standing", "collision") else 10.0
    sim.robot.skeleton.setPositions(q)
    if variant == "air_no_gravity":
        sim.world.setGravity(np.zeros(3))
    if variant == "air_pads_passive":
        skeleton, pads = sim.robot.skeleton, {int(d) for d in sim.robot.pad_dofs}
        for i in range(skeleton.getNumJoints()):
            joint = skeleton.getJoint(i)
            if joint.getNumDofs() == 1 and joint.getIndexInSkeleton(0) in pads:
                joint.setActuatorType(dart.dynamics.ActuatorType.PASSIVE)
    return sim


def step_us(variant: str, steps: int) -> float:
    """Wall time [us] of one step of ``variant`` (one collision detection for ``collision``), over ``steps``."""
    sim = _simulation(variant)
    commands = np.zeros(sim.robot.skeleton.getNumDofs())
    for _ in range(100):  # settle the contacts (and fall 5 cm in the air)
        sim.robot.skeleton.setCommands(commands)
        sim.world.step()
    solver = sim.world.getConstraintSolver()
    result = dart.collision.CollisionResult()
    start = time.perf_counter()
    for _ in range(steps):
        if variant == "collision":
            result.clear()
            solver.getCollisionGroup().collide(solver.getCollisionOption(), result)
        else:
            sim.robot.skeleton.setCommands(commands)
            sim.world.step()
    return (time.perf_counter() - start) / steps * 1e6


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1000, help="steps timed per variant and round")
    parser.add_argument("--rounds", type=int, default=3, help="times the variants alternate")
    args = parser.parse_args(argv)
    times = {variant: [] for variant in VARIANTS}
    for _ in range(args.rounds):
        for variant in VARIANTS:
            times[variant].append(step_us(variant, args.steps))
    us = {variant: float(np.median(values)) for variant, values in times.items()}
    parts = {
        "joint_servos": us["air_pads_passive"] - us["air_no_gravity"],
        "pad_servos": us["air"] - us["air_pads_passive"],
        "contacts": us["standing"] - us["air"],
        "rest": us["air_no_gravity"],
    }
    for variant in VARIANTS:
        print(f"{variant:17s} {us[variant]:7.1f} us a step (median of {args.rounds})")
    for part, value in parts.items():
        print(f"{part:17s} {value:7.1f} us, {value / us['standing']:.2f} of the standing step")
    print(json.dumps({**{f"{v}_us": round(us[v], 1) for v in VARIANTS},
                      **{f"{p}_share_of_standing": round(value / us["standing"], 3) for p, value in parts.items()}}))


if __name__ == "__main__":
    main()
