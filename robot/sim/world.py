"""The DART world: the robot on a terrain, its servos, pushes, and fast resets.

``world.step()`` clears commands and external forces (docs/dart_facts.md), so
:meth:`Simulation.step` sets the servo commands and any active push before
every step. The world's collision detector is Bullet: it handles many small
bumps at speed and answers ray casts (the laser).

The rubber pads under the robot's limb ends and the foam tiles of soft
ground are springs and dampers. DART's own joint springs do not carry a
contact load (the contact solver does not see them: a pad on a joint spring
sank through its spring, docs/simulation.md), so each is a velocity servo on
its prismatic joint, commanded back to its rest position within one step
with at most the force ``abs(k x + c v)`` of its spring and damper (x its
compression, v the rate): the contact solver meets that force exactly, and
a pad in the air returns to rest without overshoot. (A position limit on
such a joint would switch its servo off while the joint is at the limit:
DART's joint constraint enforces one or the other.) :meth:`Simulation.step`
sets these before every step too.
"""

from __future__ import annotations

from dataclasses import dataclass

import dartpy as dart
import numpy as np
from scipy.spatial.transform import Rotation

from robot.sim import body_spec as spec
from robot.sim.body import Robot, build_robot, close_body_pairs
from robot.sim.terrain import tile_damping_n_s_per_m, tile_stiffness_n_per_m

GRAVITY_MPS2 = 9.81
SPRING_RETURN_S = 0.02


@dataclass(frozen=True)
class State:
    """Enough to replay an episode from a moment: positions, velocities, time, and the sprung tiles' state."""

    positions: np.ndarray
    velocities: np.ndarray
    time_s: float
    terrain_positions: tuple = ()  #: per terrain skeleton, as ``Simulation.terrain``
    terrain_velocities: tuple = ()


@dataclass(frozen=True)
class Springs:
    """Sprung prismatic DOFs of one skeleton: the servos that act as springs and dampers.

    Parameters
    ----------
    skeleton : dartpy Skeleton
    dofs : numpy.ndarray
        The DOF indices; each joint's position is its compression [m].
    stiffness_n_per_m, damping_n_s_per_m : numpy.ndarray
        Per DOF.
    """

    skeleton: "dart.dynamics.Skeleton"
    dofs: np.ndarray
    stiffness_n_per_m: np.ndarray
    damping_n_s_per_m: np.ndarray
    return_s: float = 0.0

    def set_commands(self, commands: np.ndarray, time_step_s: float) -> None:
        """Write the springs' servo commands into ``commands`` (all the skeleton's DOFs) and their force limits.

        Parameters
        ----------
        commands : numpy.ndarray
            The skeleton's velocity commands, changed in place at ``dofs``.
        time_step_s : float
            The physics step [s]: each spring is commanded back to rest within it.
        """
        x = self.skeleton.getPositions()[self.dofs]
        v = self.skeleton.getVelocities()[self.dofs]
        commands[self.dofs] = -x / max(time_step_s, self.return_s)
        force = -(self.stiffness_n_per_m * x + self.damping_n_s_per_m * v)  # on the joint, along its axis
        self.skeleton.setForceLowerLimits(self.dofs, np.minimum(force, 0.0))
        self.skeleton.setForceUpperLimits(self.dofs, np.maximum(force, 0.0))


def tile_springs(skeleton) -> Springs | None:
    """The sprung tiles of a terrain skeleton (``robot.sim.terrain.build_skeleton``), or None without any.

    Parameters
    ----------
    skeleton : dartpy Skeleton
        A terrain skeleton.

    Returns
    -------
    Springs or None
        Each tile's stiffness from its box (``tile_stiffness_n_per_m``).
    """
    joints = [skeleton.getJoint(i) for i in range(skeleton.getNumJoints())]
    tiles = [j for j in joints if j.getType() == "PrismaticJoint"]
    if not tiles:
        return None
    sizes = [j.getChildBodyNode().getShapeNode(0).getShape().getSize() for j in tiles]
    stiffness = np.array([tile_stiffness_n_per_m(*size) for size in sizes])
    return Springs(skeleton, np.array([j.getIndexInSkeleton(0) for j in tiles]), stiffness,
                   np.array([tile_damping_n_s_per_m(k) for k in stiffness]), SPRING_RETURN_S)


@dataclass(frozen=True)
class Push:
    """An external force on a body, held for a while."""

    body: str
    force_n: tuple[float, float, float]
    start_s: float
    duration_s: float


def placed(positions, yaw_rad: float, offset_m) -> np.ndarray:
    """Generalised positions of the robot turned by ``yaw_rad`` about the world's z axis and moved by ``offset_m``.

    For starting an episode at another place and heading: the free joint's
    rotation vector and position are turned, the joints are left as they are.
    """
    q = np.array(positions, dtype=float)
    turn = Rotation.from_rotvec([0.0, 0.0, yaw_rad])
    q[:3] = (turn * Rotation.from_rotvec(q[:3])).as_rotvec()
    q[3:6] = turn.apply(q[3:6]) + offset_m
    return q


def _body_names(skeletons) -> frozenset[str]:
    return frozenset(s.getBodyNode(i).getName() for s in skeletons for i in range(s.getNumBodyNodes()))


class Simulation:
    """A robot and its terrain in a DART world.

    Parameters
    ----------
    terrain : sequence of dartpy Skeleton
        Static skeletons of the ground (see :mod:`robot.sim.terrain`).
    time_step_s : float
        Physics step; 1 ms by default.
    servo_gain_1_s : float
        The velocity servos' position gain (the body's nominal one by
        default; a campaign varies it as a model error).
    """

    def __init__(self, terrain, time_step_s: float = 0.001, robot: Robot | None = None,
                 servo_gain_1_s: float = spec.SERVO_GAIN_1_S):
        self.robot = robot or build_robot()
        self.servo_gain_1_s = float(servo_gain_1_s)
        self.world = dart.simulation.World()
        self.world.setGravity(np.array([0.0, 0.0, -GRAVITY_MPS2]))
        self.world.setTimeStep(time_step_s)
        self.world.getConstraintSolver().setCollisionDetector(dart.collision.BulletCollisionDetector())
        self.terrain = list(terrain)
        for skeleton in self.terrain:
            self.world.addSkeleton(skeleton)
        self.world.addSkeleton(self.robot.skeleton)
        collision_filter = self.world.getConstraintSolver().getCollisionOption().collisionFilter
        for a, b in close_body_pairs(self.robot):
            collision_filter.addBodyNodePairToBlackList(a, b)
        self.pushes: list[Push] = []
        skeleton = self.robot.skeleton
        self._actuated = np.array(sorted(self.robot.dof.values()))
        self._speed_limits = np.array([skeleton.getDof(int(i)).getVelocityUpperLimit() for i in self._actuated])
        self._commands = np.zeros(skeleton.getNumDofs())
        self.robot_bodies = _body_names([skeleton])  #: names, for telling contacts apart
        self.terrain_bodies = _body_names(self.terrain)
        self.pads = Springs(skeleton, self.robot.pad_dofs, self.robot.pad_stiffness_n_per_m,
                            self.robot.pad_damping_n_s_per_m, SPRING_RETURN_S)
        self.tiles = [(springs, np.zeros(springs.skeleton.getNumDofs()))
                      for springs in map(tile_springs, self.terrain) if springs is not None]
        #: called with the time [s] after every physics step: the sensor hardware samples there
        self.after_step: list = []

    @property
    def time_s(self) -> float:
        return self.world.getTime()

    @property
    def time_step_s(self) -> float:
        return self.world.getTimeStep()

    def save(self) -> State:
        """The state now (about 20 us; replay from it is deterministic).

        Returns
        -------
        State
            The robot's and the terrain skeletons' positions and velocities, and the time.
        """
        skeleton = self.robot.skeleton
        return State(skeleton.getPositions().copy(), skeleton.getVelocities().copy(), self.time_s,
                     tuple(t.getPositions().copy() for t in self.terrain),
                     tuple(t.getVelocities().copy() for t in self.terrain))

    def restore(self, state: State) -> None:
        """Go back to a saved state.

        Parameters
        ----------
        state : State
            From :meth:`save` of this simulation.
        """
        skeleton = self.robot.skeleton
        skeleton.setPositions(state.positions)
        skeleton.setVelocities(state.velocities)
        for terrain, positions, velocities in zip(self.terrain, state.terrain_positions, state.terrain_velocities):
            terrain.setPositions(positions)
            terrain.setVelocities(velocities)
        self.world.setTime(state.time_s)

    def step(self, joint_targets_rad: np.ndarray, joint_rates_rad_s: np.ndarray | None = None) -> None:
        """One physics step with the servos tracking ``joint_targets_rad`` (actuated DOF order).

        The servo command is the velocity qd_ref + K (q_ref - q), clipped to the
        joint speed limits; the torque to reach it is limited by the joint.
        """
        q = self.robot.skeleton.getPositions()[self._actuated]
        rate = self.servo_gain_1_s * (joint_targets_rad - q)
        if joint_rates_rad_s is not None:
            rate += joint_rates_rad_s
        self._commands[self._actuated] = np.clip(rate, -self._speed_limits, self._speed_limits)
        self.pads.set_commands(self._commands, self.time_step_s)
        self.robot.skeleton.setCommands(self._commands)
        for springs, commands in self.tiles:
            springs.set_commands(commands, self.time_step_s)
            springs.skeleton.setCommands(commands)
        now = self.time_s
        for push in self.pushes:
            if push.start_s <= now < push.start_s + push.duration_s:
                body = self.robot.skeleton.getBodyNode(push.body)
                body.addExtForce(np.array(push.force_n), np.zeros(3), False, True)
        self.world.step()
        for listener in self.after_step:
            listener(self.time_s)

    def bodies_in_terrain(self, depth_m: float = 5e-4) -> list[str]:
        """The robot's bodies that reach into the terrain by more than ``depth_m`` in the pose set now.

        For checking a start pose before the first step: a limb end placed
        inside a box (the terrain under it is not the ground the pose was
        made for) is thrown out of it by the contact solver in one step, or
        held in it, and what follows is no walk of the robot's.

        Parameters
        ----------
        depth_m : float
            The penetration [m] tolerated.

        Returns
        -------
        list of str
            Sorted body names (a pad reported as its limb end); empty when the pose is clear.
        """
        solver = self.world.getConstraintSolver()
        result = dart.collision.CollisionResult()
        solver.getCollisionGroup().collide(solver.getCollisionOption(), result)
        inside = set()
        for i in range(result.getNumContacts()):
            contact = result.getContact(i)
            names = [o.getShapeFrame().getBodyNode().getName()
                     for o in (contact.collisionObject1, contact.collisionObject2)]
            if contact.penetrationDepth > depth_m and any(n in self.terrain_bodies for n in names):
                inside.update(self.robot.limb_end_of(n) for n in names if n in self.robot_bodies)
        return sorted(inside)

    def contacts(self) -> list[tuple[str, str]]:
        """Body-name pairs in contact after the last step (robot or terrain bodies).

        A limb end's pad is reported as its limb end (``Robot.limb_end_of``):
        the pads are part of the sole or hand.

        Returns
        -------
        list of (str, str)
            One pair per contact point.
        """
        result = self.world.getLastCollisionResult()
        name = self.robot.limb_end_of
        pairs = []
        for i in range(result.getNumContacts()):
            contact = result.getContact(i)
            pairs.append((name(contact.collisionObject1.getShapeFrame().getBodyNode().getName()),
                          name(contact.collisionObject2.getShapeFrame().getBodyNode().getName())))
        return pairs
