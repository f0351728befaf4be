"""Footholds clear of step edges: where a crawling limb lands, given the edges the laser has seen.

The crawl finds the ground by touch, and touch cannot tell an edge: a hand
that comes down with only its back pads on a platform reads its 15 N there
and slides off when it is loaded (the crawl's steps trial of seed 4,
docs/simulation.md). The laser can: :func:`robot.sim.laser.step_edges_x_m`
finds the steps in a scan. :class:`EdgeMap` keeps them, and
:func:`clear_of_edges` moves a planned foothold so that the limb end's
footprint keeps a margin from every edge: forward a little, or back to a
shorter step, whichever is nearer.

Edges are lines across the course (x = const, in the estimate's odometry
frame), as the scan reads them: the robot is taken to move along +x.

The footholds ignore the arms' reach, and the episodes do not use them
(docs/simulation.md, *Footholds off the edges*): ``scripts/crawl_trials.py
--avoid-edges`` does.
"""

from __future__ import annotations

import math

import numpy as np


class EdgeMap:
    """The step edges [m, along x] the laser has seen; a new scan replaces what it covers.

    Examples
    --------
    >>> edges = EdgeMap()
    >>> edges.see([0.8, 1.1], seen_from_x_m=0.2, seen_to_x_m=1.6)
    >>> edges.see([1.1], seen_from_x_m=0.9, seen_to_x_m=1.8)  # the up edge at 0.8 m is out of view: kept
    >>> edges.edges_x_m.tolist()
    [0.8, 1.1]
    """

    def __init__(self):
        self.edges_x_m = np.empty(0)

    def see(self, edges_x_m, seen_from_x_m: float, seen_to_x_m: float) -> None:
        """Take the edges a scan found between ``seen_from_x_m`` and ``seen_to_x_m``, the ground it covered.

        A scan whose covered stretch is not finite (placed from a broken
        estimate) changes nothing, and a non-finite edge is dropped: the
        map holds finite edges only.
        """
        if not (math.isfinite(seen_from_x_m) and math.isfinite(seen_to_x_m)):
            return
        edges = np.asarray(edges_x_m, dtype=float)
        kept = self.edges_x_m[(self.edges_x_m < seen_from_x_m) | (self.edges_x_m > seen_to_x_m)]
        self.edges_x_m = np.sort(np.concatenate([kept, edges[np.isfinite(edges)]]))


def clear_of_edges(target_x_m: float, start_x_m: float, half_length_m: float, edges_x_m, margin_m: float,
                   max_extension_m: float) -> float:
    """Where along x a limb end lands so that its footprint keeps ``margin_m`` from every edge.

    A foothold whose footprint (``half_length_m`` either side of it) comes
    within the margin of an edge moves to the nearer end of the ground to
    avoid: forward by at most ``max_extension_m``, or back, but not behind
    where the limb starts. If neither is possible, it stands as planned.

    Parameters
    ----------
    target_x_m, start_x_m : float
        The planned foothold and where the limb lifts off [m].
    half_length_m : float
        The footprint's extent along x either side of its centre [m].
    edges_x_m : array_like
        The edges [m].
    margin_m, max_extension_m : float

    Returns
    -------
    float
        The foothold [m].

    Examples
    --------
    >>> edges = [0.8, 1.1]  # the paper's platform
    >>> round(clear_of_edges(1.137, 1.037, 0.04, edges, margin_m=0.02, max_extension_m=0.04), 3)  # 37 mm past
    1.16
    >>> round(clear_of_edges(1.105, 1.00, 0.04, edges, margin_m=0.02, max_extension_m=0.04), 3)  # on it
    1.04
    """
    reach = half_length_m + margin_m
    lows, highs = _merged(np.sort(np.asarray(edges_x_m, dtype=float)), reach)
    inside = np.flatnonzero((lows < target_x_m) & (target_x_m < highs))
    if not inside.size:
        return target_x_m
    low, high = float(lows[inside[0]]), float(highs[inside[0]])
    candidates = [x for x in (low, high) if start_x_m <= x <= target_x_m + max_extension_m]
    return min(candidates, key=lambda x: abs(x - target_x_m)) if candidates else target_x_m


def _merged(edges_x_m: np.ndarray, reach_m: float) -> tuple[np.ndarray, np.ndarray]:
    """The stretches of x to avoid, ``reach_m`` either side of each edge, overlapping ones merged: (lows, highs)."""
    lows, highs = [], []
    for edge in edges_x_m:
        if lows and edge - reach_m <= highs[-1]:
            highs[-1] = edge + reach_m
        else:
            lows.append(edge - reach_m)
            highs.append(edge + reach_m)
    return np.array(lows), np.array(highs)


def footprint_half_length_m(size_m: tuple[float, float], yaw_rad: float) -> float:
    """How far along x [m] a limb end's box (length, width) reaches from its centre, turned by ``yaw_rad``."""
    return (size_m[0] * abs(math.cos(yaw_rad)) + size_m[1] * abs(math.sin(yaw_rad))) / 2
