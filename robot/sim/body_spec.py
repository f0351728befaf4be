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

import math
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

# --- compliant pads: four rubber pads under each sole and each hand, at its corners -------
# The sole's and the hand's outer boxes (SOLE, HAND) stay as they are: the bottom PAD_THICKNESS_M
# of each is four corner pads of rubber on sprung prismatic joints, the rest a rigid plate.
PAD_THICKNESS_M = 0.008
SOLE_PAD_SIZE_M = (0.04, 0.03)  # (x, y) of each of a sole's four pads
HAND_PAD_SIZE_M = (0.03, 0.03)  # (x, y) of each of a hand's four pads
#: Each pad touches the ground through a sphere of this radius, its lowest point the pad's bottom face, in
#: the pad's outer corner (inset by the radius): one contact point per pad (robot.sim.body), and the
#: support polygon of a sole 0.158 m x 0.098 m, 1 mm inside its outer box on every side.
PAD_CONTACT_RADIUS_M = 0.001
RUBBER_SHORE_A = 50.0  # a soft shoe-sole rubber
RUBBER_DENSITY_KG_M3 = 1200.0
RUBBER_LOSS_FACTOR = 0.15  # the ratio of loss to storage modulus of a filled natural rubber at a few Hz

# --- joint position limits [rad], from the body's geometry (scripts/joint_limits.py) -----
# Where a joint's links meet its own limb's links, or its mechanism ends (a knee and an elbow
# straight, any other joint at half a turn); the same for both sides, the body being symmetric.
JOINT_LIMITS_RAD = {
    "lumbar_yaw": (-math.pi, math.pi), "lumbar_pitch": (-math.pi, math.pi),
    "hip_yaw": (-math.pi, math.pi), "hip_roll": (-math.pi, math.pi), "hip_pitch": (-math.pi, math.pi),
    "knee": (0.0, 2.93), "ankle_pitch": (-1.88, 1.88), "ankle_roll": (-2.02, 2.02),
    "shoulder_pitch": (-math.pi, math.pi), "shoulder_roll": (-math.pi, math.pi),
    "shoulder_yaw": (-math.pi, math.pi), "elbow": (-math.pi, 0.0), "wrist": (-math.pi, math.pi),
}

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


def rubber_youngs_modulus_pa(shore_a: float = RUBBER_SHORE_A) -> float:
    """Young's modulus [Pa] of a rubber of Shore A hardness ``shore_a``, by Gent's relation (1958).

    E = 0.0981 (56 + 7.62336 S) / (0.137505 (254 - 2.54 S)) MPa, for S
    between about 20 and 80.

    Parameters
    ----------
    shore_a : float
        Shore A hardness.

    Returns
    -------
    float
        Young's modulus [Pa] (2.46 MPa at Shore A 50).
    """
    return 0.0981 * (56.0 + 7.62336 * shore_a) / (0.137505 * (254.0 - 2.54 * shore_a)) * 1e6


def pad_stiffness_n_per_m(size_m: tuple[float, float], thickness_m: float = PAD_THICKNESS_M,
                          shore_a: float = RUBBER_SHORE_A) -> float:
    """Compression stiffness [N/m] of one rubber pad bonded between the limb end and its tread.

    A bonded rubber block compresses with the modulus E_c = E (1 + 2 S^2)
    (Gent and Lindley 1959, the material factor taken as 1), S its shape
    factor: the loaded area over the free side area. k = E_c A / t.

    Parameters
    ----------
    size_m : (float, float)
        The pad's (x, y) [m].
    thickness_m : float
        The pad's thickness [m].
    shore_a : float
        The rubber's Shore A hardness.

    Returns
    -------
    float
        The pad's stiffness along its normal [N/m].
    """
    area = size_m[0] * size_m[1]
    shape_factor = area / (2 * (size_m[0] + size_m[1]) * thickness_m)
    return rubber_youngs_modulus_pa(shore_a) * (1 + 2 * shape_factor ** 2) * area / thickness_m


def pad_damping_n_s_per_m(stiffness_n_per_m: float, carried_kg: float,
                          loss_factor: float = RUBBER_LOSS_FACTOR) -> float:
    """Viscous damping [N s/m] equivalent to a material's loss factor at a spring's loaded natural frequency.

    c = eta k / omega, omega = sqrt(k / m) with m the mass the spring carries
    (a rubber pad's, and a foam tile's in ``robot.sim.terrain``).

    Parameters
    ----------
    stiffness_n_per_m : float
        The spring's stiffness [N/m].
    carried_kg : float
        The mass it carries [kg] (a quarter of the robot's for a sole's pad in single support).
    loss_factor : float
        The material's loss factor (the rubber's by default).

    Returns
    -------
    float
        The damping coefficient [N s/m].
    """
    return loss_factor * stiffness_n_per_m / math.sqrt(stiffness_n_per_m / carried_kg)


def pad_mass_kg(size_m: tuple[float, float], thickness_m: float = PAD_THICKNESS_M) -> float:
    """Mass [kg] of one rubber pad of ``size_m`` (x, y) and ``thickness_m`` [m].

    Parameters
    ----------
    size_m, thickness_m
        As for :func:`pad_stiffness_n_per_m`.

    Returns
    -------
    float
        Its mass at ``RUBBER_DENSITY_KG_M3`` [kg].
    """
    return RUBBER_DENSITY_KG_M3 * size_m[0] * size_m[1] * thickness_m


def standing_height_m() -> float:
    """Ground to top of head with straight legs."""
    return ANKLE_HEIGHT_M + LEG_LENGTH_M + HIP_DROP_M + LUMBAR_HEIGHT_M + NECK_HEIGHT_M + HEAD.size_m[2]
