"""Mass, inertia-relevant sizes and dimensions of the robot, in one place.

A body modelled on Gorilla Robot III (paper Section II-A): about 1.0 m tall
and 24 kg, 6 DOF per leg, 5 DOF per arm, 2 DOF lumbar, position-servoed
joints, force sensing at the four limb ends, a laser range finder on the neck.
The published figures are height, mass and joint counts; the link sizes and
masses below are ours, chosen to give those totals, long (gorilla-like) arms
that reach the ground when the trunk pitches forward, and the support polygon
that ``falling_risk.limits`` derives its x_max from (sole 0.16 m x 0.10 m).

Frames: x forward (the walking direction), y to the robot's left, z up; the
ground of a flat course is z = 0. Links are boxes with uniform density, so
their inertia follows from mass and size.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Box:
    """A link as a uniform box: size (x, y, z) [m] and mass [kg]."""

    size_m: tuple[float, float, float]
    mass_kg: float


# --- trunk -------------------------------------------------------------------------------
PELVIS = Box((0.12, 0.20, 0.08), 3.0)
LUMBAR_LINK = Box((0.04, 0.04, 0.04), 0.3)  # between lumbar yaw and lumbar pitch
TORSO = Box((0.16, 0.26, 0.30), 7.0)
HEAD = Box((0.10, 0.10, 0.10), 1.0)  # carries the laser range finder
LUMBAR_HEIGHT_M = 0.04  # lumbar joints above the pelvis centre
NECK_HEIGHT_M = 0.32  # neck above the lumbar pitch joint; the head sits on it

# --- legs (6 DOF: hip yaw, hip roll, hip pitch, knee, ankle pitch, ankle roll) ----------
HIP_OFFSET_Y_M = 0.06  # hip joints left/right of the pelvis centre
HIP_DROP_M = 0.04  # hip joints below the pelvis centre
HIP_LINK = Box((0.04, 0.04, 0.04), 0.3)  # each of the two small links of the hip yaw / roll
THIGH_LENGTH_M = 0.22
SHANK_LENGTH_M = 0.22
ANKLE_HEIGHT_M = 0.06  # ankle roll/pitch axes above the bottom of the sole
THIGH = Box((0.06, 0.06, THIGH_LENGTH_M), 1.5)
SHANK = Box((0.05, 0.05, SHANK_LENGTH_M), 1.2)
ANKLE_LINK = Box((0.04, 0.04, 0.02), 0.2)
SOLE = Box((0.16, 0.10, 0.02), 0.5)  # force-sensed: welded to the ankle link

# --- arms (5 DOF: shoulder pitch, shoulder roll, shoulder yaw, elbow, wrist) ---------------
SHOULDER_OFFSET_Y_M = 0.16  # shoulder joints left/right of the torso centre
SHOULDER_HEIGHT_M = 0.26  # shoulder joints above the lumbar pitch joint
SHOULDER_LINK = Box((0.04, 0.04, 0.04), 0.2)  # each of the two small shoulder links
UPPER_ARM_LENGTH_M = 0.24
FOREARM_LENGTH_M = 0.24
UPPER_ARM = Box((0.05, 0.05, UPPER_ARM_LENGTH_M), 1.0)
FOREARM = Box((0.045, 0.045, FOREARM_LENGTH_M), 0.8)
HAND = Box((0.08, 0.08, 0.04), 0.3)  # force-sensed: welded to the wrist link

# --- actuators ---------------------------------------------------------------------------
#: Servo limits per joint group: torque [N m], speed [rad/s] (AC servos with harmonic drives).
LEG_TORQUE_NM, LEG_SPEED_RAD_S = 40.0, 6.0
ARM_TORQUE_NM, ARM_SPEED_RAD_S = 20.0, 6.0
LUMBAR_TORQUE_NM, LUMBAR_SPEED_RAD_S = 40.0, 4.0
#: Velocity-servo gain: command = qd_ref + SERVO_GAIN (q_ref - q) [1/s].
SERVO_GAIN_1_S = 60.0

# --- sensors -----------------------------------------------------------------------------
LASER_FIELD_OF_VIEW_DEG = 240.0
LASER_RESOLUTION_DEG = 0.36
LASER_ACCURACY_M = 0.010  # readings are quantised to this: obstacles under ~10 mm are not seen
LASER_MAX_RANGE_M = 4.0

LEG_LENGTH_M = THIGH_LENGTH_M + SHANK_LENGTH_M  # hip pitch axis to ankle axis, straight


def total_mass_kg() -> float:
    """The robot's mass: trunk, two legs, two arms."""
    trunk = PELVIS.mass_kg + LUMBAR_LINK.mass_kg + TORSO.mass_kg + HEAD.mass_kg
    leg = 2 * HIP_LINK.mass_kg + THIGH.mass_kg + SHANK.mass_kg + ANKLE_LINK.mass_kg + SOLE.mass_kg
    arm = 2 * SHOULDER_LINK.mass_kg + UPPER_ARM.mass_kg + FOREARM.mass_kg + HAND.mass_kg
    return trunk + 2 * leg + 2 * arm


def standing_height_m() -> float:
    """Ground to top of head with straight legs."""
    return ANKLE_HEIGHT_M + LEG_LENGTH_M + HIP_DROP_M + LUMBAR_HEIGHT_M + NECK_HEIGHT_M + HEAD.size_m[2]
