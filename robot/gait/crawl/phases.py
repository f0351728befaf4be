"""The crawl cycle's phases and the timing profile of a limb move and of a COG shift.

The paper's intermittent crawl (Section II-B, Fig. 3(b)) moves one thing at
a time: a limb, or the COG while all four limbs are down. The profiles are
functions of u, the fraction of a phase's nominal time, and blend with a
minimum-jerk curve so that the servos see no jump in speed.
"""

from __future__ import annotations

MOVE_LEFT_REAR, MOVE_LEFT_FRONT, SHIFT_COG, MOVE_RIGHT_REAR, MOVE_RIGHT_FRONT = (
    "move_left_rear", "move_left_front", "shift_cog", "move_right_rear", "move_right_front"
)
#: The phase of a crawl that has stopped: all four limbs down in the nominal stance, the COG over their middle.
STANDING = "standing"
#: One crawl cycle, as the paper orders it.
CYCLE = (MOVE_LEFT_REAR, MOVE_LEFT_FRONT, SHIFT_COG, MOVE_RIGHT_REAR, MOVE_RIGHT_FRONT, SHIFT_COG)
#: Share of a cycle's period that each of its phases takes: a limb move, a COG shift.
MOVE_SHARE, SHIFT_SHARE = 0.15, 0.20
#: Parts of a limb move, as shares of its nominal time: unload, lift, carry forward (lowering takes the rest).
UNLOAD, LIFT, CARRY = 0.25, 0.20, 0.35


def smooth(u: float) -> float:
    """Minimum-jerk blend from 0 to 1 over u in [0, 1] (0 before, 1 after)."""
    u = min(max(u, 0.0), 1.0)
    return u * u * u * (10 - 15 * u + 6 * u * u)


def smooth_acceleration(u: float) -> float:
    """Second derivative of :func:`smooth` with respect to u."""
    u = min(max(u, 0.0), 1.0)
    return 60 * u - 180 * u * u + 120 * u * u * u


def lifted(u: float) -> float:
    """How far (0 to 1) a limb move at fraction ``u`` of its time has lifted the limb (after unloading it)."""
    return smooth((u - UNLOAD) / LIFT)


def carried(u: float) -> float:
    """How far (0 to 1) a limb move at fraction ``u`` of its time has carried the limb to its target."""
    return smooth((u - UNLOAD - LIFT) / CARRY)


def lowered(u: float) -> float:
    """How far (0 to 1) a limb move at fraction ``u`` of its time has lowered the limb to its landing height."""
    return smooth((u - UNLOAD - LIFT - CARRY) / (1 - UNLOAD - LIFT - CARRY))


def rise_acceleration(u: float) -> float:
    """Second derivative with respect to u of how far a limb is raised, ``lifted(u) - lowered(u)``.

    Times the clearance over the square of the move's nominal time, it is the
    swinging limb end's planned vertical acceleration [m/s^2].
    """
    lower = 1 - UNLOAD - LIFT - CARRY
    return (smooth_acceleration((u - UNLOAD) / LIFT) / LIFT**2
            - smooth_acceleration((u - UNLOAD - LIFT - CARRY) / lower) / lower**2)


def lowering(u: float) -> bool:
    """True once a limb move at fraction ``u`` of its time is lowering the limb (and may land)."""
    return u > UNLOAD + LIFT + CARRY
