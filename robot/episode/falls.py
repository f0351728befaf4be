"""Falls and diverged simulations, as the physics shows them.

A fall is read off the simulated body, never drawn or scripted: the pelvis
comes down near the lowest limb end, the torso tilts past a limit, or a body
other than a sole or a hand touches the ground. A simulation whose state is
no longer finite, or moves faster than any robot can, has diverged: that is
reported as such, never as a fall or a success.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robot.sim.sensors import torso_tilt_rad
from robot.sim.world import Simulation

#: Any generalised speed above this [m/s or rad/s] means the solver blew up.
DIVERGED_SPEED = 100.0


@dataclass(frozen=True)
class Event:
    """How an episode ended early."""

    kind: str  #: "fall" or "diverged"
    time_s: float
    reason: str


@dataclass(frozen=True)
class FallDetector:
    """Thresholds of a fall; :meth:`check` applies them to a simulation.

    Parameters
    ----------
    pelvis_height_min_m : float
        Pelvis height above the lowest limb end below which the robot is down
        (it stands at about 0.45 m).
    tilt_max_rad : float
        Torso tilt away from the posture the gait holds beyond which it is
        falling (the biped holds its torso upright; the crawl pitches it
        forward, and a transition moves between the two).
    """

    pelvis_height_min_m: float = 0.20
    tilt_max_rad: float = 1.0

    def check(self, sim: Simulation, tilt_reference_rad: float = 0.0) -> Event | None:
        """The event that ends the episode now, or None.

        ``tilt_reference_rad`` is the torso tilt the gait in use holds now.
        """
        skeleton = sim.robot.skeleton
        positions, velocities = skeleton.getPositions(), skeleton.getVelocities()
        if not (np.isfinite(positions).all() and np.isfinite(velocities).all()):
            return Event("diverged", sim.time_s, "non-finite state")
        if np.abs(velocities).max() > DIVERGED_SPEED:
            return Event("diverged", sim.time_s, f"speed {np.abs(velocities).max():.0f} beyond {DIVERGED_SPEED}")
        robot = sim.robot
        ends = robot.limb_ends()
        lowest = min(body.getTransform().translation()[2] for body in ends.values())
        height = robot.pelvis.getTransform().translation()[2] - lowest
        if height < self.pelvis_height_min_m:
            return Event("fall", sim.time_s, f"pelvis {height:.2f} m above the lowest limb end")
        tilt = torso_tilt_rad(robot)
        if abs(tilt - tilt_reference_rad) > self.tilt_max_rad:
            return Event("fall", sim.time_s, f"torso tilted {tilt:.2f} rad (held at {tilt_reference_rad:.2f} rad)")
        allowed = {body.getName() for body in ends.values()}
        for a, b in sim.contacts():
            for body, other in ((a, b), (b, a)):
                if body in sim.robot_bodies and body not in allowed and other in sim.terrain_bodies:
                    return Event("fall", sim.time_s, f"{body} touched the ground")
        return None
