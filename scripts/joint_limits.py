"""Joint position limits from the body's geometry: where each joint's links would collide.

Method: the robot stands in its standing pose (``robot.sim.body.standing_positions``),
alone in a world, and its body pairs are checked for contact, leaving out
the pairs at most three joints apart (``robot.sim.body.close_body_pairs``:
the simulation never lets them collide, and their boxes meet at the joints
by construction: the small links where joint axes meet, a thigh's top on
the pelvis's bottom face, a pad on its limb end) and any pair already
touching in that pose. Then each joint in turn, the others held, turns from
its standing angle in steps of ``--step`` rad in each direction until a body
it moves touches a body of its own limb that it does not move (for the
lumbar joints: of the trunk); its limit is the last angle before that (the
shank folding onto the thigh ends where the sole meets the thigh). A limb
meeting the trunk or another limb is not a joint limit but a pose the
self-collision of the simulation handles: it depends on the other joints
(an arm hanging beside the torso meets it at a shoulder roll of -0.02 rad,
an arm the crawl holds forward does not at -0.38 rad; the crawl's splayed
stance turns a foot out that in the standing pose would meet the other
foot). Where nothing
touches, the mechanism ends: a knee does not bend backwards past straight,
nor an elbow (``MECHANISM_ENDS_RAD``), and any other joint stops at half a
turn (+-pi). Both sides are swept; the body is symmetric, and so are the
limits.

With ``--check`` it then runs every walker (the biped on flat ground at
0.04, 0.08 and 0.12 m/s, the crawl from the default stance into the
splayed one and on, both transitions) and reports, per joint, the range of
the targets they commanded and whether it lies inside the limits; it
records the targets by wrapping ``Simulation.step``.

Run: ``python scripts/joint_limits.py [--check]`` (about 20 s, with
``--check`` 3 min); it prints markdown tables and, as its last line, JSON
of ``{joint: [lower, upper]}`` in rad (and the commanded ranges), the
figures ``robot.sim.body_spec.JOINT_LIMITS_RAD`` holds.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys
from pathlib import Path

import dartpy as dart
import numpy as np

from falling_risk.cli import Command, positive_float, run_standalone
from robot.sim.body import build_robot, close_body_pairs, standing_positions
from robot.sim.world import Simulation

#: Where a joint's mechanism ends though no links touch: (joint suffix, lower, upper) [rad], None for no end.
#: A knee bends one way (positive, as the stance bends it), an elbow the other (negative).
MECHANISM_ENDS_RAD = {"knee": (0.0, None), "elbow": (None, 0.0)}


def _limb(body_name: str) -> str:
    """``"left_leg"``, ``"right_arm"``, ... for a limb's bodies, ``"trunk"`` for the others."""
    side, _, rest = body_name.partition("_")
    if side not in ("left", "right"):
        return "trunk"
    arm = rest.startswith(("shoulder", "upper_arm", "forearm", "wrist", "hand"))
    return f"{side}_{'arm' if arm else 'leg'}"


def _descendants(joint) -> set[str]:
    """Names of the bodies a joint moves."""
    names, stack = set(), [joint.getChildBodyNode()]
    while stack:
        body = stack.pop()
        names.add(body.getName())
        stack.extend(body.getChildBodyNode(i) for i in range(body.getNumChildBodyNodes()))
    return names


def _touching(world, ignored: set[frozenset[str]]) -> set[frozenset[str]]:
    """Pairs of body names in contact now, but for the ``ignored`` ones."""
    option = dart.collision.CollisionOption()
    option.maxNumContacts = 10000
    result = dart.collision.CollisionResult()
    world.checkCollision(option, result)
    pairs = set()
    for i in range(result.getNumContacts()):
        contact = result.getContact(i)
        pairs.add(frozenset((contact.collisionObject1.getShapeFrame().getBodyNode().getName(),
                             contact.collisionObject2.getShapeFrame().getBodyNode().getName())))
    return pairs - ignored


def geometric_limits(step_rad: float = 0.01) -> tuple[dict[str, tuple[float, float]], dict[str, tuple[str, str]]]:
    """Each servoed joint's range in which no new pair of bodies touches (see the module docstring).

    Parameters
    ----------
    step_rad : float
        The sweep's step [rad]; the limits are found to within it.

    Returns
    -------
    limits : dict
        Joint name -> (lower, upper) [rad].
    reasons : dict
        Joint name -> what ends it at the lower and at the upper limit: the bodies that touch
        there, or ``"mechanism"``.
    """
    robot = build_robot()
    skeleton = robot.skeleton
    skeleton.enableAdjacentBodyCheck()
    world = dart.simulation.World()
    world.setGravity(np.zeros(3))
    world.addSkeleton(skeleton)
    rest = standing_positions(robot)
    skeleton.setPositions(rest)
    ignored = {frozenset((a.getName(), b.getName())) for a, b in close_body_pairs(robot)}
    ignored |= _touching(world, ignored)
    limits, reasons = {}, {}
    for joint, dof in robot.dof.items():
        moved = _descendants(skeleton.getJoint(joint))
        limb = _limb(joint)

        def own(pair):
            inside, outside = set(pair) & moved, set(pair) - moved
            return len(inside) == 1 and len(outside) == 1 and _limb(outside.pop()) == limb

        ends = MECHANISM_ENDS_RAD.get(joint.split("_")[-1], (None, None))
        found, why = [], []
        for sign, end in zip((-1.0, 1.0), ends):
            bound = np.pi if end is None else abs(end)
            angle, reason = rest[dof], "mechanism"
            while sign * (angle + sign * step_rad) <= bound:
                q = rest.copy()
                q[dof] = angle + sign * step_rad
                skeleton.setPositions(q)
                touching = sorted(" and ".join(sorted(pair)) for pair in _touching(world, ignored) if own(pair))
                if touching:
                    reason = "; ".join(touching)
                    break
                angle += sign * step_rad
            else:
                angle = sign * bound
            found.append(round(float(angle), 2))
            why.append(reason)
        limits[joint] = (found[0], found[1])
        reasons[joint] = (why[0], why[1])
    return limits, reasons


def _script(name: str):
    path = Path(__file__).resolve().parent / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def commanded_ranges() -> dict[str, tuple[float, float]]:
    """The range of the targets every walker commands per joint [rad] (see the module docstring).

    Returns
    -------
    dict
        Joint name -> (lowest, highest) commanded target [rad].
    """
    low, high, names = None, None, None
    step = Simulation.step

    def recording(sim, joint_targets_rad, joint_rates_rad_s=None):
        nonlocal low, high, names
        if low is None:
            low, high, names = joint_targets_rad.copy(), joint_targets_rad.copy(), sim.robot.joint_names
        np.minimum(low, joint_targets_rad, out=low)
        np.maximum(high, joint_targets_rad, out=high)
        step(sim, joint_targets_rad, joint_rates_rad_s)

    Simulation.step = recording
    try:
        for speed in (0.04, 0.08, 0.12):
            _script("contact_loads").stance_loads("flat", speed, 10.0, 0.1)
        _script("crawl_trials").trial("flat", 0.025, 0, distance_m=0.5)
        for to in ("quadruped", "biped"):
            _script("transition_trials").trial(to, 0)
    finally:
        Simulation.step = step
    return {name: (round(float(a), 3), round(float(b), 3)) for name, a, b in zip(names, low, high)}


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--step", type=positive_float, default=0.01, help="sweep step [rad]")
    parser.add_argument("--check", action="store_true", help="run the walkers and check their targets")


def _run(args: argparse.Namespace) -> None:
    limits, reasons = geometric_limits(args.step)
    print("| joint | lower [rad] | upper [rad] | what ends it (lower; upper) |")
    print("|---|---|---|---|")
    for joint, (low, high) in limits.items():
        print(f"| {joint} | {low:.2f} | {high:.2f} | {reasons[joint][0]}; {reasons[joint][1]} |")
    result = {"limits": limits}
    if args.check:
        result["commanded"] = commanded_ranges()
        print("\n| joint | commanded lowest / highest [rad] | inside |")
        print("|---|---|---|")
        for joint, (low, high) in result["commanded"].items():
            inside = limits[joint][0] <= low and high <= limits[joint][1]
            print(f"| {joint} | {low:.2f} / {high:.2f} | {'yes' if inside else 'NO'} |")
    print(json.dumps(result))


COMMAND = Command("joint_limits", __doc__.splitlines()[0], _add_arguments, _run,
                  description="Prints a markdown table and, as its last line, JSON.")

if __name__ == "__main__":
    sys.exit(run_standalone(COMMAND, "scripts/joint_limits.py"))
