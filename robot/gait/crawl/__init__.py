"""The quadruped crawl: the paper's intermittent crawl on the robot's soles and hands, the trunk pitched forward.

Five modules, split by what changes together:

:mod:`~robot.gait.crawl.stance`
    Limb names, the stances (:class:`CrawlStance`, :data:`SPLAYED_STANCE`)
    and the whole-body pose that puts the limb ends in place.
:mod:`~robot.gait.crawl.controllers`
    The feedback loops on the planned limb heights and heading: limb loads,
    attitude, ground, heading, touch-down.
:mod:`~robot.gait.crawl.footholds`
    The step edges the laser has shown, and footholds clear of them.
:mod:`~robot.gait.crawl.phases` and :mod:`~robot.gait.crawl.walker`
    The cycle's phases and their timing, and :class:`CrawlWalker`, which
    plans them and composes the loops.

How the crawl works and why, with the measurements: docs/simulation.md,
*The quadruped crawl*.
"""

from robot.gait.crawl.phases import (
    CYCLE,
    MOVE_LEFT_FRONT,
    MOVE_LEFT_REAR,
    MOVE_RIGHT_FRONT,
    MOVE_RIGHT_REAR,
    SHIFT_COG,
    STANDING,
)
from robot.gait.crawl.stance import (
    LIMBS,
    SPLAYED_STANCE,
    CrawlStance,
    flat_hand_arm_angles_rad,
    limb_normal_forces_n,
    stance_cog_offset_m,
    stance_positions,
    trunk_rotations,
    whole_body_targets,
)
from robot.gait.crawl.walker import CrawlReference, CrawlWalker

__all__ = [
    "CYCLE",
    "LIMBS",
    "MOVE_LEFT_FRONT",
    "MOVE_LEFT_REAR",
    "MOVE_RIGHT_FRONT",
    "MOVE_RIGHT_REAR",
    "SHIFT_COG",
    "SPLAYED_STANCE",
    "STANDING",
    "CrawlReference",
    "CrawlStance",
    "CrawlWalker",
    "flat_hand_arm_angles_rad",
    "limb_normal_forces_n",
    "stance_cog_offset_m",
    "stance_positions",
    "trunk_rotations",
    "whole_body_targets",
]
