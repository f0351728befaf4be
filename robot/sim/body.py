"""The robot as a DART skeleton, built in code from :mod:`robot.sim.body_spec`.

The tree: a free-floating pelvis; lumbar yaw and pitch up to the torso; the
head welded on the torso (it carries the laser); per leg hip yaw, roll and
pitch (one point), knee, ankle pitch and roll (one point), then a sole on a
weld joint; per arm shoulder pitch, roll and yaw (one point), elbow, wrist,
then a hand on a weld joint. The weld joints are the force sensors: the
wrench they transmit is read with ``getWrenchToChildBodyNode``.

Under each sole and each hand, inside its outer box, four rubber pads at
its corners stand on prismatic joints along the limb end's normal with a
spring and a damper (:func:`robot.sim.body_spec.pad_stiffness_n_per_m`):
together they give the limb end normal and tilt compliance, and the weld
above the limb end measures the load through them. The pads are the bodies
that touch the ground, each through a sphere of ``PAD_CONTACT_RADIUS_M``
in its outer corner (one contact point per pad; its box is drawn and gives
its inertia); :meth:`Robot.limb_end_of` names the limb end a pad belongs
to.

Every joint is a velocity servo with torque, speed and position limits (the
positions from the body's geometry: ``body_spec.JOINT_LIMITS_RAD``). Self-collision
is on, but pairs of bodies at most three joints apart never collide: the
small links of the hip, shoulder and ankle (40 mm boxes where their joint
axes meet) would otherwise touch their neighbours at rest, and
``disableAdjacentBodyCheck`` only skips parent/child pairs (10 pairs in
contact at rest with it alone, 0 with this blacklist: docs/dart_facts.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import dartpy as dart
import numpy as np

from robot.sim import body_spec as spec

SIDES = ("left", "right")
LEG_JOINTS = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
ARM_JOINTS = ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist")
LUMBAR_JOINTS = ("lumbar_yaw", "lumbar_pitch")
_AXES = {"yaw": (0, 0, 1), "roll": (1, 0, 0), "pitch": (0, 1, 0), "knee": (0, 1, 0), "elbow": (0, 1, 0),
         "wrist": (0, 1, 0)}
_NO_COLLISION_TREE_DISTANCE = 3


def _axis(joint: str) -> tuple[int, int, int]:
    return _AXES[joint.split("_")[-1]]


def _isometry(translation) -> "dart.math.Isometry3":
    transform = dart.math.Isometry3()
    transform.set_translation(np.asarray(translation, dtype=float))
    return transform


def _set_box(body, box: spec.Box, centre, collides: bool = True) -> None:
    """Give ``body`` the mass, inertia and box shape of ``box``, centred at ``centre``.

    Parameters
    ----------
    body : dartpy BodyNode
    box : Box
    centre : array_like
        The box's centre in ``body``'s frame [m].
    collides : bool
        Whether the box is also ``body``'s collision shape (else it is only drawn).
    """
    x, y, z = box.size_m
    m = box.mass_kg
    body.setMass(m)
    body.setMomentOfInertia(m * (y * y + z * z) / 12, m * (x * x + z * z) / 12, m * (x * x + y * y) / 12, 0, 0, 0)
    body.setLocalCOM(np.asarray(centre, dtype=float))
    node = body.createShapeNode(dart.dynamics.BoxShape(np.array(box.size_m)))
    node.setRelativeTranslation(np.asarray(centre, dtype=float))
    node.createVisualAspect()
    if collides:
        node.createCollisionAspect()
        node.createDynamicsAspect()


def _half(box: spec.Box) -> spec.Box:
    return spec.Box(box.size_m, box.mass_kg / 2)


@dataclass(frozen=True)
class BodyErrors:
    """How the simulated body differs from the body the controllers assume: the model errors of a campaign.

    The walkers, transitions and sensors compute with the nominal body
    (:mod:`robot.sim.body_spec`); applied to the simulated robot only
    (:func:`apply_body_errors`), these make it heavier or lighter, move its
    torso's centre of mass, and make its servos stiffer or softer, which
    the controllers do not know. Link lengths are not varied: the analytic
    leg and arm IK would then miss their targets by design, a different kind
    of error.
    """

    mass_scale: float = 1.0  #: every body's mass and inertia times this
    torso_com_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)  #: the torso's COM moved by this, in its frame
    servo_gain_scale: float = 1.0  #: the velocity servos' position gain times this

    def __post_init__(self):
        for name in ("mass_scale", "servo_gain_scale"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and np.isfinite(value) and value > 0):
                raise ValueError(f"{name}: must be positive and finite, got {value!r}")
        offset = np.asarray(self.torso_com_offset_m, dtype=float)
        if offset.shape != (3,) or not np.isfinite(offset).all() or np.abs(offset).max() > 0.1:
            raise ValueError(f"torso_com_offset_m: three finite values within 0.1 m, got {self.torso_com_offset_m!r}")


def apply_body_errors(robot: "Robot", errors: BodyErrors) -> None:
    """Give the simulated ``robot`` the ``errors`` (the servo gain is the simulation's: see ``Simulation``)."""
    skeleton = robot.skeleton
    for i in range(skeleton.getNumBodyNodes()):
        body = skeleton.getBodyNode(i)
        moment = np.asarray(body.getInertia().getMoment()) * errors.mass_scale
        body.setMass(body.getMass() * errors.mass_scale)
        body.setMomentOfInertia(moment[0, 0], moment[1, 1], moment[2, 2], moment[0, 1], moment[0, 2], moment[1, 2])
    robot.torso.setLocalCOM(robot.torso.getLocalCOM() + np.asarray(errors.torso_com_offset_m, dtype=float))


@dataclass
class Robot:
    """The skeleton and the handles the controller and sensors need."""

    skeleton: "dart.dynamics.Skeleton"
    dof: dict[str, int]  #: joint name ("left_knee", "lumbar_pitch", ...) -> DOF index
    pelvis: "dart.dynamics.BodyNode"
    torso: "dart.dynamics.BodyNode"
    head: "dart.dynamics.BodyNode"
    soles: dict[str, "dart.dynamics.BodyNode"]  #: side -> sole (child of a weld joint)
    hands: dict[str, "dart.dynamics.BodyNode"]  #: side -> hand (child of a weld joint)
    pads: dict[str, tuple["dart.dynamics.BodyNode", ...]]  #: limb end name -> its four pads

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Actuated joints, in DOF order."""
        return tuple(sorted(self.dof, key=self.dof.get))

    def limb_ends(self) -> dict[str, "dart.dynamics.BodyNode"]:
        """The four force-sensed bodies: the only ones allowed to touch the ground."""
        return {**{f"{s}_sole": b for s, b in self.soles.items()}, **{f"{s}_hand": b for s, b in self.hands.items()}}

    def limb_end_of(self, body_name: str) -> str:
        """The limb end a body belongs to: a pad's limb end, any other body itself.

        Parameters
        ----------
        body_name : str
            A body of the robot.

        Returns
        -------
        str
            The name of the limb end whose pad ``body_name`` is, or ``body_name``.
        """
        return self._pad_owner.get(body_name, body_name)

    def __post_init__(self):
        self._pad_owner = {pad.getName(): end for end, pads in self.pads.items() for pad in pads}
        ordered = [(end, pad) for end, pads in self.pads.items() for pad in pads]
        #: the pads' DOFs, and each pad's stiffness [N/m] and damping [N s/m] in that order: the rubber's,
        #: which ``robot.sim.world.Simulation`` applies (DART's own joint springs cannot carry a contact
        #: load: docs/simulation.md)
        self.pad_dofs = np.array([pad.getParentJoint().getIndexInSkeleton(0) for _, pad in ordered])
        self.pad_stiffness_n_per_m = np.array([_pad_stiffness(end) for end, _ in ordered])
        self.pad_damping_n_s_per_m = np.array([_pad_damping(end) for end, _ in ordered])


def build_robot(name: str = "gorilla") -> Robot:
    """A new robot skeleton standing nowhere in particular (set its pose before use).

    Examples
    --------
    >>> robot = build_robot()
    >>> robot.skeleton.getNumDofs(), round(robot.skeleton.getMass(), 1)  # 6 free, 24 servoed, 16 pads
    (46, 24.3)
    """
    skeleton = dart.dynamics.Skeleton(name)
    dof: dict[str, int] = {}

    def revolute(parent, joint: str, offset, box: spec.Box, centre, body_name: str | None = None):
        props = dart.dynamics.RevoluteJointProperties()
        props.mName = joint
        props.mAxis = np.array(_axis(joint), dtype=float)
        props.mT_ParentBodyToJoint = _isometry(offset)
        body_props = dart.dynamics.BodyNodeProperties(
            dart.dynamics.BodyNodeAspectProperties(body_name or f"{joint}_link")
        )
        joint_node, body = parent.createRevoluteJointAndBodyNodePair(props, body_props)
        _set_box(body, box, centre)
        torque, speed = _limits(joint)
        joint_node.setActuatorType(dart.dynamics.ActuatorType.SERVO)
        joint_node.setForceLowerLimit(0, -torque)
        joint_node.setForceUpperLimit(0, torque)
        joint_node.setVelocityLowerLimit(0, -speed)
        joint_node.setVelocityUpperLimit(0, speed)
        low, high = _position_limits(joint)
        joint_node.setPositionLowerLimit(0, low)
        joint_node.setPositionUpperLimit(0, high)
        joint_node.setLimitEnforcement(True)
        dof[joint] = joint_node.getIndexInSkeleton(0)
        return body

    def weld(parent, body_name: str, offset, box: spec.Box, centre):
        joint, body = parent.createWeldJointAndBodyNodePair()
        joint.setName(f"{body_name}_sensor")
        joint.setTransformFromParentBodyNode(_isometry(offset))
        body.setName(body_name)
        _set_box(body, box, centre)
        return body

    root_props = dart.dynamics.FreeJointProperties()
    root_props.mName = "root"
    _, pelvis = skeleton.createFreeJointAndBodyNodePair(
        None, root_props, dart.dynamics.BodyNodeProperties(dart.dynamics.BodyNodeAspectProperties("pelvis"))
    )
    _set_box(pelvis, spec.PELVIS, (0, 0, 0))

    lumbar = revolute(pelvis, "lumbar_yaw", (0, 0, spec.LUMBAR_HEIGHT_M), spec.LUMBAR_LINK, (0, 0, 0))
    torso_z = spec.TORSO.size_m[2] / 2
    torso = revolute(lumbar, "lumbar_pitch", (0, 0, 0), spec.TORSO, (0, 0, torso_z), "torso")
    head = weld(torso, "head", (0, 0, spec.NECK_HEIGHT_M), spec.HEAD, (0, 0, spec.HEAD.size_m[2] / 2))

    soles, hands = {}, {}
    for side, sign in zip(SIDES, (1, -1)):
        body = revolute(pelvis, f"{side}_hip_yaw", (0, sign * spec.HIP_OFFSET_Y_M, -spec.HIP_DROP_M),
                        spec.HIP_LINK, (0, 0, 0))
        body = revolute(body, f"{side}_hip_roll", (0, 0, 0), spec.HIP_LINK, (0, 0, 0))
        body = revolute(body, f"{side}_hip_pitch", (0, 0, 0), spec.THIGH, (0, 0, -spec.THIGH_LENGTH_M / 2),
                        f"{side}_thigh")
        body = revolute(body, f"{side}_knee", (0, 0, -spec.THIGH_LENGTH_M), spec.SHANK,
                        (0, 0, -spec.SHANK_LENGTH_M / 2), f"{side}_shank")
        body = revolute(body, f"{side}_ankle_pitch", (0, 0, -spec.SHANK_LENGTH_M), _half(spec.ANKLE_LINK), (0, 0, 0))
        body = revolute(body, f"{side}_ankle_roll", (0, 0, 0), _half(spec.ANKLE_LINK), (0, 0, 0))
        sole = _plate(spec.SOLE, spec.SOLE_PAD_SIZE_M)
        sole_z = -spec.ANKLE_HEIGHT_M + spec.PAD_THICKNESS_M + sole.size_m[2] / 2
        soles[side] = weld(body, f"{side}_sole", (0, 0, 0), sole, (0, 0, sole_z))

        shoulder = (0, sign * spec.SHOULDER_OFFSET_Y_M, spec.SHOULDER_HEIGHT_M)
        body = revolute(torso, f"{side}_shoulder_pitch", shoulder, spec.SHOULDER_LINK, (0, 0, 0))
        body = revolute(body, f"{side}_shoulder_roll", (0, 0, 0), spec.SHOULDER_LINK, (0, 0, 0))
        body = revolute(body, f"{side}_shoulder_yaw", (0, 0, 0), spec.UPPER_ARM,
                        (0, 0, -spec.UPPER_ARM_LENGTH_M / 2), f"{side}_upper_arm")
        body = revolute(body, f"{side}_elbow", (0, 0, -spec.UPPER_ARM_LENGTH_M), spec.FOREARM,
                        (0, 0, -spec.FOREARM_LENGTH_M / 2), f"{side}_forearm")
        wrist_link = spec.Box(spec.HAND.size_m, spec.HAND.mass_kg / 3)
        hand = _plate(spec.Box(spec.HAND.size_m, spec.HAND.mass_kg - wrist_link.mass_kg), spec.HAND_PAD_SIZE_M)
        body = revolute(body, f"{side}_wrist", (0, 0, -spec.FOREARM_LENGTH_M), spec.Box((0.03, 0.03, 0.03),
                        wrist_link.mass_kg), (0, 0, 0))
        hands[side] = weld(body, f"{side}_hand", (0, 0, 0), hand, (0, 0, -hand.size_m[2] / 2))

    # pads last, so that the servoed joints keep their DOF indices
    pads = {}
    for side in SIDES:
        pads[f"{side}_sole"] = _add_pads(soles[side], spec.SOLE, spec.SOLE_PAD_SIZE_M, -spec.ANKLE_HEIGHT_M)
        pads[f"{side}_hand"] = _add_pads(hands[side], spec.HAND, spec.HAND_PAD_SIZE_M, -spec.HAND.size_m[2])
    dof = {joint: skeleton.getJoint(joint).getIndexInSkeleton(0) for joint in dof}

    skeleton.enableSelfCollisionCheck()
    skeleton.disableAdjacentBodyCheck()
    return Robot(skeleton, dof, pelvis, torso, head, soles, hands, pads)


def _pad_stiffness(end_name: str) -> float:
    size = spec.SOLE_PAD_SIZE_M if end_name.endswith("sole") else spec.HAND_PAD_SIZE_M
    return spec.pad_stiffness_n_per_m(size)


def _pad_damping(end_name: str) -> float:
    """A sole's pad carries a quarter of the robot in single support; a hand's pad a quarter of a hand's share."""
    carried_kg = spec.total_mass_kg() / (4 if end_name.endswith("sole") else 16)
    return spec.pad_damping_n_s_per_m(_pad_stiffness(end_name), carried_kg)


def _plate(outer: spec.Box, pad_size_m: tuple[float, float]) -> spec.Box:
    """The rigid part of a limb end whose outer box is ``outer``: all but the pads' thickness and mass."""
    x, y, z = outer.size_m
    return spec.Box((x, y, z - spec.PAD_THICKNESS_M), outer.mass_kg - 4 * spec.pad_mass_kg(pad_size_m))


def _add_pads(end, outer: spec.Box, pad_size_m: tuple[float, float], bottom_z_m: float) -> tuple:
    """Four sprung rubber pads at the corners of ``end``'s bottom face, at ``bottom_z_m`` in its frame.

    Parameters
    ----------
    end : dartpy BodyNode
        The limb end (a sole or a hand).
    outer : Box
        The limb end's outer box, pads included.
    pad_size_m : (float, float)
        Each pad's (x, y) [m].
    bottom_z_m : float
        The bottom face of the unloaded pads in the limb end's frame [m].

    Returns
    -------
    tuple of dartpy BodyNode
        The four pads: front left, front right, back left, back right.
    """
    thickness, radius = spec.PAD_THICKNESS_M, spec.PAD_CONTACT_RADIUS_M
    x, y = ((outer.size_m[i] - pad_size_m[i]) / 2 for i in (0, 1))
    pads = []
    for corner, (sx, sy) in zip(("front_left", "front_right", "back_left", "back_right"),
                                ((1, 1), (1, -1), (-1, 1), (-1, -1))):
        props = dart.dynamics.PrismaticJointProperties()
        props.mName = f"{end.getName()}_pad_{corner}"
        props.mAxis = np.array([0.0, 0.0, 1.0])  # a compression moves the pad up into its limb end
        props.mT_ParentBodyToJoint = _isometry((sx * x, sy * y, bottom_z_m + thickness / 2))
        body_props = dart.dynamics.BodyNodeProperties(dart.dynamics.BodyNodeAspectProperties(props.mName))
        joint, pad = end.createPrismaticJointAndBodyNodePair(props, body_props)
        _set_box(pad, spec.Box((*pad_size_m, thickness), spec.pad_mass_kg(pad_size_m)), (0, 0, 0), collides=False)
        _add_contact_sphere(pad, (sx * (pad_size_m[0] / 2 - radius), sy * (pad_size_m[1] / 2 - radius),
                                  radius - thickness / 2))
        joint.setActuatorType(dart.dynamics.ActuatorType.SERVO)  # its force limits are the rubber's: robot.sim.world
        pads.append(pad)
    return tuple(pads)


def _add_contact_sphere(pad, centre_m) -> None:
    """Give ``pad`` its collision shape: a sphere of ``PAD_CONTACT_RADIUS_M`` centred at ``centre_m`` in its frame.

    A sphere touches flat ground at one point (a box at up to four, each a
    contact with friction for the solver), so the pad's box is only drawn
    and carries its inertia.
    """
    node = pad.createShapeNode(dart.dynamics.SphereShape(spec.PAD_CONTACT_RADIUS_M))
    node.setRelativeTranslation(np.asarray(centre_m, dtype=float))
    node.createCollisionAspect()
    node.createDynamicsAspect()


def _position_limits(joint: str) -> tuple[float, float]:
    """The joint's range [rad] (``body_spec.JOINT_LIMITS_RAD``, the same for both sides)."""
    side, _, kind = joint.partition("_")
    return spec.JOINT_LIMITS_RAD[kind if side in SIDES else joint]


def _limits(joint: str) -> tuple[float, float]:
    if joint.startswith("lumbar"):
        return spec.LUMBAR_TORQUE_NM, spec.LUMBAR_SPEED_RAD_S
    if any(joint.endswith(j) for j in ARM_JOINTS):
        return spec.ARM_TORQUE_NM, spec.ARM_SPEED_RAD_S
    return spec.LEG_TORQUE_NM, spec.LEG_SPEED_RAD_S


def close_body_pairs(robot: Robot) -> list[tuple["dart.dynamics.BodyNode", "dart.dynamics.BodyNode"]]:
    """Pairs of bodies at most three joints apart: these never collide with each other."""
    skeleton = robot.skeleton
    bodies = [skeleton.getBodyNode(i) for i in range(skeleton.getNumBodyNodes())]
    parent = {b.getName(): (b.getParentBodyNode().getName() if b.getParentBodyNode() else None) for b in bodies}

    def ancestors(name):
        chain = [name]
        while parent[chain[-1]] is not None:
            chain.append(parent[chain[-1]])
        return chain

    chains = {b.getName(): ancestors(b.getName()) for b in bodies}
    pairs = []
    for i, a in enumerate(bodies):
        for b in bodies[i + 1:]:
            ca, cb = chains[a.getName()], chains[b.getName()]
            common = next(n for n in ca if n in cb)
            if ca.index(common) + cb.index(common) <= _NO_COLLISION_TREE_DISTANCE:
                pairs.append((a, b))
    return pairs


def standing_positions(robot: Robot, knee_bend_rad: float = 0.35, ground_z_m: float = 0.0) -> np.ndarray:
    """Generalised positions of a biped stance with bent knees, soles flat on the ground.

    Hip pitch -b, knee 2b, ankle pitch -b keep the sole parallel to the
    pelvis and the ankle under the hip; the pelvis height follows.
    """
    skeleton = robot.skeleton
    q = np.zeros(skeleton.getNumDofs())
    for side in SIDES:
        q[robot.dof[f"{side}_hip_pitch"]] = -knee_bend_rad
        q[robot.dof[f"{side}_knee"]] = 2 * knee_bend_rad
        q[robot.dof[f"{side}_ankle_pitch"]] = -knee_bend_rad
    q[5] = ground_z_m + spec.ANKLE_HEIGHT_M + spec.LEG_LENGTH_M * np.cos(knee_bend_rad) + spec.HIP_DROP_M
    return q
