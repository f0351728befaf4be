"""Footholds clear of step edges (robot.gait.crawl.footholds) and the crawl that plans with them."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from robot.gait.crawl import SPLAYED_STANCE, CrawlWalker
from robot.gait.crawl.footholds import EdgeMap, clear_of_edges, footprint_half_length_m
from robot.sim.body import build_robot

MARGIN_M, EXTENSION_M = 0.02, 0.04


def _clearance_m(x_m, half_length_m, edges_x_m):
    """How far the footprint centred at ``x_m`` keeps from the nearest edge [m] (negative: over it)."""
    return np.min(np.abs(np.asarray(edges_x_m) - x_m)) - half_length_m


@settings(max_examples=300, deadline=None)
@given(target=st.floats(0.0, 2.0), step=st.floats(0.0, 0.15), half=st.floats(0.03, 0.08),
       edges=st.lists(st.floats(0.0, 2.0), min_size=1, max_size=4))
def test_a_foothold_moves_only_off_an_edge_to_the_nearer_clear_place_within_reach(target, step, half, edges):
    start = target - step
    placed = clear_of_edges(target, start, half, edges, MARGIN_M, EXTENSION_M)
    grid = np.linspace(start, target + EXTENSION_M, 4001)
    clear = grid[[_clearance_m(x, half, edges) >= MARGIN_M + 1e-6 for x in grid]]
    if _clearance_m(target, half, edges) >= MARGIN_M:
        assert placed == target  # clear already: as planned
    elif placed != target:  # no step back, no reach beyond the extension, clear, and no clear place nearer
        assert start <= placed <= target + EXTENSION_M + 1e-12
        assert _clearance_m(placed, half, edges) >= MARGIN_M - 1e-9
        assert not clear.size or abs(placed - target) <= np.min(np.abs(clear - target)) + 1e-9
    else:  # left as planned: no clear place was within reach
        assert not clear.size


def test_a_hand_37_mm_past_the_far_edge_lands_clear_past_it():
    # the steps trial of seed 4 (docs/simulation.md): its back pads caught the platform's edge, and it slid off
    placed = clear_of_edges(1.137, 1.037, 0.04, [0.8, 1.1], MARGIN_M, EXTENSION_M)
    assert abs(placed - 1.16) < 1e-12  # 60 mm past the edge: half the hand's length and the margin


def test_a_splayed_sole_reaches_less_far_along_x_than_a_straight_one():
    assert footprint_half_length_m((0.16, 0.10), 0.0) == 0.08
    assert 0.05 < footprint_half_length_m((0.16, 0.10), SPLAYED_STANCE.sole_yaw_rad) < 0.08


def test_a_new_scan_replaces_the_edges_of_the_ground_it_covers_and_keeps_the_rest():
    edges = EdgeMap()
    edges.see([0.80, 1.10], 0.3, 1.5)
    edges.see([1.12], 0.9, 2.0)  # the far edge seen again, 2 cm further on
    assert edges.edges_x_m.tolist() == [0.80, 1.12]
    edges.see([], 0.0, 2.0)
    assert edges.edges_x_m.size == 0


def test_a_scan_from_a_broken_estimate_leaves_the_edges_as_they_were():
    edges = EdgeMap()
    edges.see([0.8, np.nan], 0.3, 1.5)  # a non-finite edge is dropped
    edges.see([1.0], np.nan, 2.0)  # a stretch that is not finite changes nothing
    assert edges.edges_x_m.tolist() == [0.8]


def test_the_crawl_plans_a_hand_off_an_edge_and_its_partner_from_where_it_would_have_stood():
    walker = CrawlWalker(build_robot(), speed_mps=0.025)
    blind = {limb: walker._move_target(limb)[0] for limb in ("left_front", "right_front")}
    edge = blind["left_front"][0] + 0.01  # the left hand would land over it
    walker.edges.see([edge], 0.0, 2.0)
    target, shift = walker._move_target("left_front")
    assert abs(target[0] - edge) >= 0.04 + MARGIN_M - 1e-9 and shift == target[0] - blind["left_front"][0]
    walker._ends["left_front"][:2] = target  # landed there
    walker._foothold_shift_m["left_front"] = shift
    partner, partner_shift = walker._move_target("right_front")
    # half a stride ahead of where the left hand would have stood (then off the edge in its turn):
    # the chain of footholds does not drift by the left hand's shift
    np.testing.assert_allclose(partner[0] - partner_shift, blind["left_front"][0] + walker.stride_m / 2, atol=1e-12)
    assert abs(partner[0] - edge) >= 0.04 + MARGIN_M - 1e-9
