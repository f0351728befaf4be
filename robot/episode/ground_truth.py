"""Privileged ground truth that only the simulator has, for labelling episodes.

A real robot does not know its true COG, how far it is from the edge of its
support polygon, or the exact terrain under and ahead of its feet; the
learning code uses these to label the direct falling factors offline.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from robot.sim import body_spec as spec
from robot.sim.body import Robot
from robot.sim.sensors import BOTTOM_Z_M, CONTACT_FORCE_N, limb_loads

#: Where each kind of limb end touches flat ground, in its own frame [m]: its pads' contact spheres, in the
#: corners of its bottom face inset by their radius (robot.sim.body).
_INSET_M = spec.PAD_CONTACT_RADIUS_M
_CORNERS = {kind: np.array([[sx * (box.size_m[0] / 2 - _INSET_M), sy * (box.size_m[1] / 2 - _INSET_M), BOTTOM_Z_M[kind]]
                            for sx in (-1, 1) for sy in (-1, 1)])
            for kind, box in (("sole", spec.SOLE), ("hand", spec.HAND))}


def support_margin_m(robot: Robot, loads=None) -> float:
    """Signed distance [m] from the COG's ground projection to the edge of the support polygon.

    Positive inside; the polygon is the convex hull of the loaded limb ends
    (soles, and hands on all fours); NaN with none loaded. ``loads`` is
    :func:`robot.sim.sensors.limb_loads` of now, if already read.
    """
    loads = limb_loads(robot) if loads is None else loads
    corners = [body.getTransform().multiply(c)[:2] for name, body in robot.limb_ends().items()
               if loads[name][1] >= CONTACT_FORCE_N for c in _CORNERS[name.split("_")[1]]]
    if not corners:
        return float("nan")
    try:
        hull = ConvexHull(np.array(corners))
    except QhullError:
        return float("nan")
    point = np.append(robot.skeleton.getCOM()[:2], 1.0)
    return float(-(hull.equations @ point).max())


def step_height_ahead_m(terrain, x_m: float, y_m: float = 0.0) -> float:
    """True x6: the height change within one foot length centred on ``x_m``."""
    xs = x_m + np.linspace(-spec.SOLE.size_m[0] / 2, spec.SOLE.size_m[0] / 2, 33)
    heights = terrain.height_at(xs, np.full_like(xs, y_m))
    return float(np.nanmax(heights) - np.nanmin(heights))
