"""Measure the facts about dartpy that ``robot.sim`` relies on, on the project's own robot and terrain.

Five facts, each measured here rather than taken on trust (docs/dart_facts.md
records the figures and what the code does with them):

a. *Self-collision.* ``skeleton.disableAdjacentBodyCheck()`` skips only
   parent/child pairs, so the standing robot collides with itself unless the
   pairs at most three joints apart are blacklisted (``robot.sim.body``
   ``close_body_pairs``, applied by ``robot.sim.world.Simulation``); and
   whether ``World.clone()`` keeps that blacklist.
b. *Commands and external forces.* ``world.step()`` clears joint commands and
   external forces: set once, they act in the first step only.
c. *Force sensing.* Reading a limb's wrench with ``getWrenchToChildBodyNode()``
   (``robot.sim.sensors``) costs about 2 us per limb, cheap next to going
   through the contacts of ``world.getLastCollisionResult()``, and agrees
   with the summed contact forces when standing (the claim; the figures say
   how far it holds).
d. *Ray casts.* Only the DART and Bullet collision detectors answer them
   (``robot.sim.laser`` casts against a Bullet group).
e. *Terrain.* Solids as shape nodes of one static body (``robot.sim.terrain``
   ``build_skeleton``) step faster than one static skeleton per solid.

Run: ``python scripts/dart_facts.py`` (about 30 s on 2 cores); it prints a
Markdown table and, as its last line, one JSON object of the figures. Times
are CPU times of this process (``time.process_time``: other jobs on a shared
machine inflate them less than wall time), medians over batches; the load
average at the start is printed with them, and ratios are worth more than
absolute times.
"""

from __future__ import annotations

import datetime
import json
import os
import platform
import time

import dartpy as dart
import numpy as np

from robot.sim import sensors
from robot.sim.body import build_robot, close_body_pairs, standing_positions
from robot.sim.laser import terrain_collision_group
from robot.sim.terrain import Bumps, Flat, RoughGround, Slope, Terrain, build_skeleton
from robot.sim.world import GRAVITY_MPS2, Simulation

ROUGH_SEED = 0  #: the seed of the rough boxes of fact e (nothing else here is random)
TERRAIN_STEPS = 1000  #: world steps per timing run of fact e (1 simulated second)
TERRAIN_ROUNDS = 7  #: timing runs per terrain layout, interleaved


def _flat_ground():
    return build_skeleton(Terrain.from_segments([Flat(1.0)]))


def _standing(simulation: Simulation, lift_m: float = 0.001) -> np.ndarray:
    """Put the robot in its standing pose ``lift_m`` above the ground; return its joint targets (actuated order)."""
    q = standing_positions(simulation.robot)
    q[5] += lift_m
    simulation.robot.skeleton.setPositions(q)
    return q[np.array(sorted(simulation.robot.dof.values()))]


def _median_us(fn, calls: int = 2000, batches: int = 15) -> float:
    """Median over ``batches`` of the mean CPU time of one ``fn()`` call [us]."""
    times = []
    for _ in range(batches):
        start = time.process_time()
        for _ in range(calls):
            fn()
        times.append((time.process_time() - start) / calls)
    return float(np.median(times) * 1e6)


def _body_pair(contact) -> tuple:
    return (contact.collisionObject1.getShapeFrame().getBodyNode(),
            contact.collisionObject2.getShapeFrame().getBodyNode())


# --- a. self-collision --------------------------------------------------------------------------


def _joints_apart(a, b) -> int:
    """How many joints separate bodies ``a`` and ``b`` of one skeleton (1: parent and child)."""
    def chain(body):
        names = []
        while body is not None:
            names.append(body.getName())
            body = body.getParentBodyNode()
        return names

    ca, cb = chain(a), chain(b)
    common = next(n for n in ca if n in cb)
    return ca.index(common) + cb.index(common)


def _self_pairs(world, result=None) -> dict[tuple[str, str], int]:
    """Robot-robot body pairs in contact -> joints apart: from ``result``, or a collision check of ``world``
    with its constraint solver's own collision option (the one ``world.step()`` uses)."""
    if result is None:
        result = dart.collision.CollisionResult()
        world.checkCollision(world.getConstraintSolver().getCollisionOption(), result)
    pairs = {}
    for i in range(result.getNumContacts()):
        a, b = _body_pair(result.getContact(i))
        if a.getSkeleton().getName() == b.getSkeleton().getName() == "gorilla":
            pairs[tuple(sorted((a.getName(), b.getName())))] = _joints_apart(a, b)
    return pairs


def _histogram(pairs: dict) -> dict[int, int]:
    return {d: list(pairs.values()).count(d) for d in sorted(set(pairs.values()))}


def fact_self_collision():
    """Colliding body pairs of the standing robot under each filter, and in a clone of the project's world."""
    counts = {}

    robot = build_robot()
    robot.skeleton.enableAdjacentBodyCheck()  # no skipping at all
    sim = Simulation([_flat_ground()], robot=robot)
    sim.world.getConstraintSolver().getCollisionOption().collisionFilter.removeAllBodyNodePairsFromBlackList()
    _standing(sim)
    counts["adjacent_check_on"] = _self_pairs(sim.world)

    sim = Simulation([_flat_ground()])  # build_robot: disableAdjacentBodyCheck(); Simulation: the blacklist
    _standing(sim)
    blacklist_pairs = len(close_body_pairs(sim.robot))
    counts["project_blacklist"] = _self_pairs(sim.world)
    clone = sim.world.clone()
    counts["world_clone"] = _self_pairs(clone)
    sim.world.step()
    clone.step()
    counts["project_after_step"] = _self_pairs(sim.world, sim.world.getLastCollisionResult())
    counts["clone_after_step"] = _self_pairs(clone, clone.getLastCollisionResult())
    clone_detector = clone.getConstraintSolver().getCollisionDetector().getType()

    sim = Simulation([_flat_ground()])
    collision_filter = sim.world.getConstraintSolver().getCollisionOption().collisionFilter
    collision_filter.removeAllBodyNodePairsFromBlackList()
    _standing(sim)
    counts["adjacent_skip_only"] = _self_pairs(sim.world)
    for a, b in close_body_pairs(sim.robot):
        if _joints_apart(a, b) <= 2:
            collision_filter.addBodyNodePairToBlackList(a, b)
    counts["blacklist_2_joints"] = _self_pairs(sim.world)

    n = {key: len(pairs) for key, pairs in counts.items()}
    skip_only = counts["adjacent_skip_only"]
    rows = [
        ("a. self-collision", "colliding body pairs, standing, adjacent-body check on (nothing skipped)",
         f"{n['adjacent_check_on']} (by joints apart: {_histogram(counts['adjacent_check_on'])})"),
        ("a. self-collision", "... with `disableAdjacentBodyCheck()` only, as `build_robot` sets it",
         f"{n['adjacent_skip_only']} (by joints apart: {_histogram(skip_only)})"),
        ("a. self-collision", "... plus a blacklist of pairs at most 2 joints apart", f"{n['blacklist_2_joints']}"),
        ("a. self-collision", (f"... plus the project's blacklist (`close_body_pairs`: {blacklist_pairs} pairs, "
         "at most 3 joints apart)"), f"{n['project_blacklist']}"),
        ("a. self-collision", ("... in `World.clone()` of the project's world (its detector: "
         f"{clone_detector})"), f"{n['world_clone']}"),
        ("a. self-collision", ("self-contact pairs in the last collision result after one `step()`: "
         "project's world / its clone"), f"{n['project_after_step']} / {n['clone_after_step']}"),
    ]
    figures = {
        "colliding_pairs": n,
        "pairs_adjacent_skip_only": {f"{a}-{b}": d for (a, b), d in sorted(skip_only.items())},
        "blacklist_pairs": blacklist_pairs,
        "clone_keeps_blacklist": n["world_clone"] == n["project_blacklist"],
        "clone_collision_detector": clone_detector,
    }
    return rows, figures


# --- b. step() clears commands and external forces ------------------------------------------------


def fact_step_clears():
    """A force and a servo command set once, then two steps: what each step did."""
    sim = Simulation([_flat_ground()])
    sim.world.setGravity(np.zeros(3))  # floating, 2 m up: only the force moves the centre of mass
    _standing(sim, lift_m=2.0)
    skeleton, pelvis = sim.robot.skeleton, sim.robot.pelvis
    dt, mass, force_n = sim.time_step_s, skeleton.getMass(), 100.0
    expected = force_n * dt / mass
    elbow = sim.robot.dof["left_elbow"]
    commands = np.zeros(skeleton.getNumDofs())
    commands[elbow] = 1.0  # rad/s: the elbow's velocity servo

    def com_vx():
        return float(skeleton.getCOMLinearVelocity()[0])

    pelvis.addExtForce(np.array([force_n, 0.0, 0.0]), np.zeros(3), False, True)
    skeleton.setCommands(commands)
    v0 = com_vx()
    sim.world.step()
    v1, rate1 = com_vx(), skeleton.getVelocity(elbow)
    force_left = float(np.abs(pelvis.getExternalForceGlobal()).max())
    command_left = float(skeleton.getCommands()[elbow])
    sim.world.step()  # nothing set again
    v2, rate2 = com_vx(), skeleton.getVelocity(elbow)
    pelvis.addExtForce(np.array([force_n, 0.0, 0.0]), np.zeros(3), False, True)  # control: set again
    skeleton.setCommands(commands)
    sim.world.step()
    v3, rate3 = com_vx(), skeleton.getVelocity(elbow)

    rows = [
        ("b. step() clears", (f"COM velocity change from {force_n:g} N on the pelvis, set once: step 1 / step 2 "
         f"(F dt / m = {expected:.3e} m/s)"), f"{v1 - v0:.3e} / {v2 - v1:.1e} m/s"),
        ("b. step() clears", "... set again before step 3 (control)", f"{v3 - v2:.3e} m/s"),
        ("b. step() clears", "external force left on the pelvis after step 1 (max abs)", f"{force_left:g} N"),
        ("b. step() clears", ("left elbow velocity with a 1 rad/s command set once: step 1 / step 2; "
         "set again: step 3"), f"{rate1:.4f} / {rate2:.1e} / {rate3:.4f} rad/s"),
        ("b. step() clears", "elbow command left after step 1", f"{command_left:g} rad/s"),
    ]
    figures = {
        "force_n": force_n, "expected_dv_mps": expected,
        "dv_step1_mps": v1 - v0, "dv_step2_mps": v2 - v1, "dv_step3_set_again_mps": v3 - v2,
        "force_after_step": force_left, "elbow_rate_step1": rate1, "elbow_rate_step2": rate2,
        "elbow_rate_step3_set_again": rate3, "command_after_step": command_left,
    }
    return rows, figures


# --- c. force sensing ------------------------------------------------------------------------------


def fact_force_sensing():
    """Wrench reads against the contacts of the last collision result: agreement and cost."""
    sim = Simulation([_flat_ground()])
    robot = sim.robot
    targets = _standing(sim)
    for _ in range(1000):  # settle for 1 s
        sim.step(targets)
    ends = robot.limb_ends()

    def from_contacts() -> dict[str, float]:
        """Vertical force on each limb end, summed over the last step's contacts (``force`` acts on object 1)."""
        loads = dict.fromkeys(ends, 0.0)
        result = sim.world.getLastCollisionResult()
        for i in range(result.getNumContacts()):
            contact = result.getContact(i)
            a, b = _body_pair(contact)
            if a.getName() in loads:
                loads[a.getName()] += contact.force[2]
            elif b.getName() in loads:
                loads[b.getName()] -= contact.force[2]
        return loads

    diff_vertical, diff_normal, totals = [], [], []
    for _ in range(300):
        sim.step(targets)
        contact = from_contacts()
        vertical = sensors.limb_vertical_forces_n(robot)
        normal = {name: load[1] for name, load in sensors.limb_loads(robot).items()}
        diff_vertical.append(max(abs(vertical[k] - contact[k]) for k in ends))
        diff_normal.append(max(abs(normal[k] - contact[k]) for k in ends))
        totals.append(sum(contact.values()))
    weight = robot.skeleton.getMass() * GRAVITY_MPS2
    n_contacts = sim.world.getLastCollisionResult().getNumContacts()

    joint = robot.soles["left"].getParentJoint()
    sole = robot.soles["left"]
    wrench_us = _median_us(joint.getWrenchToChildBodyNode)
    wrench_lookup_us = _median_us(lambda: sole.getParentJoint().getWrenchToChildBodyNode())
    transform_us = _median_us(sole.getWorldTransform)
    vertical_us = _median_us(lambda: sensors.limb_vertical_forces_n(robot), calls=1000)
    loads_us = _median_us(lambda: sensors.limb_loads(robot), calls=500)
    contacts_us = _median_us(from_contacts, calls=500)

    rows = [
        ("c. force sensing", "one `getWrenchToChildBodyNode()` read (joint handle kept / looked up from the body)",
         f"{wrench_us:.2f} / {wrench_lookup_us:.2f} us"),
        ("c. force sensing", "one `getWorldTransform()` of a limb end (the sensor functions need it per limb)",
         f"{transform_us:.2f} us"),
        ("c. force sensing", "`sensors.limb_vertical_forces_n`, per limb (4 limbs a call)",
         f"{vertical_us / 4:.1f} us"),
        ("c. force sensing", "`sensors.limb_loads` (normal force and centre of pressure), per limb",
         f"{loads_us / 4:.1f} us"),
        ("c. force sensing", (f"summing the {n_contacts} contacts of `getLastCollisionResult()` onto the 4 limbs, "
         "per limb"), f"{contacts_us / 4:.1f} us"),
        ("c. force sensing", ("wrench-derived minus contact-summed force, max over limbs and 300 standing steps: "
         "vertical / normal"), f"{max(diff_vertical):.1e} / {max(diff_normal):.1e} N"),
        ("c. force sensing", "summed contact force / body weight", f"{np.mean(totals):.2f} / {weight:.2f} N"),
    ]
    figures = {
        "wrench_read_us": wrench_us, "wrench_read_with_lookup_us": wrench_lookup_us,
        "world_transform_us": transform_us,
        "limb_vertical_forces_per_limb_us": vertical_us / 4, "limb_loads_per_limb_us": loads_us / 4,
        "contacts_per_limb_us": contacts_us / 4, "contacts": n_contacts,
        "max_diff_vertical_n": max(diff_vertical), "max_diff_normal_n": max(diff_normal),
        "mean_contact_total_n": float(np.mean(totals)), "weight_n": weight,
    }
    return rows, figures


# --- d. ray casts --------------------------------------------------------------------------------


def fact_raycast():
    """One ray straight down onto a ground column, a bump (cylinder) and a slope (rotated box), per detector."""
    terrain = Terrain.from_segments([Flat(0.5), Bumps(1.0, (0.5,)), Slope(0.1, 1.0, 0.5)])
    ground = build_skeleton(terrain)
    xs = np.array([0.25, 1.0, 2.0])  # on the column, the bump, the ramp
    truth = terrain.height_at(xs, 0.0)
    classes = {"DART": "DARTCollisionDetector", "Bullet": "BulletCollisionDetector", "FCL": "FCLCollisionDetector",
               "ODE": "OdeCollisionDetector"}  # every detector dartpy 6.20 offers
    detectors = {name: getattr(dart.collision, cls) for name, cls in classes.items() if hasattr(dart.collision, cls)}
    figures = {}
    for name, detector_type in detectors.items():
        detector = detector_type()
        group = detector.createCollisionGroup()
        group.addShapeFramesOf(ground)
        hits, errors, raised = 0, [], None
        for x, z in zip(xs, truth):
            option, result = dart.collision.RaycastOption(), dart.collision.RaycastResult()
            try:
                if group.raycast(np.array([x, 0.0, 1.0]), np.array([x, 0.0, -1.0]), option, result):
                    hits += 1
                    errors.append(abs(result.mRayHits[0].mPoint[2] - z))
            except Exception as error:  # noqa: BLE001 - any failure is the measurement
                raised = f"{type(error).__name__}: {error}"
        figures[name] = {"hits": hits, "rays": len(xs), "max_height_error_m": max(errors) if errors else None,
                         "raised": raised}
    # the project's own group (robot.sim.laser): Bullet
    _detector, group = terrain_collision_group([ground])
    result = dart.collision.RaycastResult()
    laser_hit = group.raycast(np.array([1.0, 0.0, 1.0]), np.array([1.0, 0.0, -1.0]),
                              dart.collision.RaycastOption(), result)
    figures["laser_group_hits_bump"] = bool(laser_hit)

    def describe(f):
        text = f"{f['hits']} of {f['rays']}"
        if f["max_height_error_m"] is not None:
            text += f", height error {f['max_height_error_m']:.0e} m"
        return text + (f", raised {f['raised']}" if f["raised"] else ", no exception")  # DART logs a warning

    rows = [("d. ray casts", f"rays down onto column / bump / ramp that hit: {name}", describe(figures[name]))
            for name in detectors]
    rows.append(("d. ray casts", "`laser.terrain_collision_group` (Bullet) hits the bump", str(laser_hit)))
    return rows, figures


# --- e. terrain layout ---------------------------------------------------------------------------


def _one_skeleton_per_solid(terrain: Terrain) -> list:
    """The same solids as ``build_skeleton(terrain)``, each in a static skeleton of its own."""
    no_cylinders, no_ramps = np.zeros((0, 6)), np.zeros((0, 5))
    return [build_skeleton(Terrain((), 0.0, row[None], no_cylinders, no_ramps), name=f"solid_{i}")
            for i, row in enumerate(terrain.blocks)]


def fact_terrain():
    """World steps with the robot standing next to 200 rough boxes, laid out two ways (and without them)."""
    rough = RoughGround(10.0, density_per_m2=20.0, width_m=1.0, seed=ROUGH_SEED)  # 200 boxes
    terrain = Terrain.from_segments([Flat(0.5), rough])
    flat = Terrain.from_segments([Flat(10.5)])
    layouts = {
        "ground_only": lambda: [build_skeleton(flat)],
        "shape_nodes": lambda: [build_skeleton(terrain)],
        "skeleton_per_solid": lambda: _one_skeleton_per_solid(terrain),
    }
    times = {name: [] for name in layouts}
    final_com = {}
    for _ in range(TERRAIN_ROUNDS):
        for name, build in layouts.items():
            sim = Simulation(build())
            targets = _standing(sim)
            start = time.process_time()
            for _ in range(TERRAIN_STEPS):
                sim.step(targets)
            times[name].append((time.process_time() - start) / TERRAIN_STEPS * 1e6)
            final_com[name] = sim.robot.skeleton.getCOM()
    median = {name: float(np.median(t)) for name, t in times.items()}
    fastest = {name: float(np.min(t)) for name, t in times.items()}
    ratios = [p / s for p, s in zip(times["skeleton_per_solid"], times["shape_nodes"])]
    same = bool(np.allclose(final_com["shape_nodes"], final_com["skeleton_per_solid"], atol=1e-9))
    solids = len(terrain.blocks)
    rows = [
        ("e. terrain", "one `world.step()` (robot standing), ground column only", f"{median['ground_only']:.0f} us"),
        ("e. terrain", (f"... {solids} solids (column + {solids - 1} boxes) as shape nodes of one body "
         "(`build_skeleton`)"), f"{median['shape_nodes']:.0f} us"),
        ("e. terrain", f"... the same {solids} solids, one static skeleton each", f"{median['skeleton_per_solid']:.0f} us"),
        ("e. terrain", (f"skeleton per solid / shape nodes, median of {TERRAIN_ROUNDS} interleaved rounds "
         f"(range); ratio of the fastest runs"),
         (f"{np.median(ratios):.2f}x ({min(ratios):.2f}-{max(ratios):.2f}); "
         f"{fastest['skeleton_per_solid'] / fastest['shape_nodes']:.2f}x")),
        ("e. terrain", "same robot trajectory in both layouts", str(same)),
    ]
    figures = {"solids": solids, "steps": TERRAIN_STEPS, "rounds": TERRAIN_ROUNDS,
               "step_us": median, "fastest_step_us": fastest,
               "per_solid_over_shape_nodes": float(np.median(ratios)),
               "fastest_per_solid_over_shape_nodes": fastest["skeleton_per_solid"] / fastest["shape_nodes"],
               "ratio_range": [min(ratios), max(ratios)], "same_trajectory": same}
    return rows, figures


def main():
    start = time.perf_counter()
    load = os.getloadavg()[0]
    print(f"dartpy {dart.__version__}, Python {platform.python_version()}, numpy {np.__version__}, "
          f"{os.cpu_count()} cores, load average {load:.1f}, {datetime.date.today().isoformat()}")
    print()
    rows, figures = [], {}
    for key, fact in (("self_collision", fact_self_collision), ("step_clears", fact_step_clears),
                      ("force_sensing", fact_force_sensing), ("raycast", fact_raycast),
                      ("terrain", fact_terrain)):
        fact_rows, figures[key] = fact()
        rows += fact_rows
    print("| fact | measured | number |")
    print("|---|---|---|")
    for row in rows:
        print("| " + " | ".join(row) + " |")
    print()
    figures["dartpy"] = dart.__version__
    figures["cores"] = os.cpu_count()
    figures["load_average"] = round(load, 2)
    figures["date"] = datetime.date.today().isoformat()
    figures["seconds"] = round(time.perf_counter() - start, 1)
    print(json.dumps(figures, default=float))


if __name__ == "__main__":
    main()
