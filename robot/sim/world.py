"""The DART world: the robot on a terrain, its servos, pushes, and fast resets.

``world.step()`` clears commands and external forces (docs/dart_facts.md), so
:meth:`Simulation.step` sets the servo commands and any active push before
every step. The world's collision detector is Bullet: it handles many small
bumps at speed and answers ray casts (the laser).
"""

from __future__ import annotations

from dataclasses import dataclass

import dartpy as dart
import numpy as np
from scipy.spatial.transform import Rotation

from robot.sim import body_spec as spec
from robot.sim.body import Robot, build_robot, close_body_pairs

GRAVITY_MPS2 = 9.81


@dataclass(frozen=True)
class State:
    """Enough to replay an episode from a moment: positions, velocities, time."""

    positions: np.ndarray
    velocities: np.ndarray
    time_s: float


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
        #: called with the time [s] after every physics step: the sensor hardware samples there
        self.after_step: list = []

    @property
    def time_s(self) -> float:
        return self.world.getTime()

    @property
    def time_step_s(self) -> float:
        return self.world.getTimeStep()

    def save(self) -> State:
        """The state now (about 20 us; replay from it is deterministic)."""
        skeleton = self.robot.skeleton
        return State(skeleton.getPositions().copy(), skeleton.getVelocities().copy(), self.time_s)

    def restore(self, state: State) -> None:
        """Go back to a saved state."""
        skeleton = self.robot.skeleton
        skeleton.setPositions(state.positions)
        skeleton.setVelocities(state.velocities)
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
        self.robot.skeleton.setCommands(self._commands)
        now = self.time_s
        for push in self.pushes:
            if push.start_s <= now < push.start_s + push.duration_s:
                body = self.robot.skeleton.getBodyNode(push.body)
                body.addExtForce(np.array(push.force_n), np.zeros(3), False, True)
        self.world.step()
        for listener in self.after_step:
            listener(self.time_s)

    def contacts(self) -> list[tuple[str, str]]:
        """Body-name pairs in contact after the last step (robot or terrain bodies)."""
        result = self.world.getLastCollisionResult()
        pairs = []
        for i in range(result.getNumContacts()):
            contact = result.getContact(i)
            pairs.append((contact.collisionObject1.getShapeFrame().getBodyNode().getName(),
                          contact.collisionObject2.getShapeFrame().getBodyNode().getName()))
        return pairs
