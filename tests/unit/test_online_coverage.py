"""The online coverage planner of ch. 5 (Algorithm 1, the turn of Sec. 5.3 and Eq. (5.6)),
driven with hand-placed union shapes on an otherwise empty raster."""

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from mascot.metrics.coverage_grid import CoverageGrid
from mascot.planners.online_coverage import ConvexArea, OnlineCoveragePlanner, PlannerSettings

RECT = shapely.Polygon([(0, 0), (100, 0), (100, 60), (0, 60)])
TRIANGLE = shapely.Polygon([(0, 0), (120, 0), (60, 90)])
HALF = np.array([5.0, 5.0])  # two agents' footprints, 10 m squares


def planner(area=RECT, **kw) -> OnlineCoveragePlanner:
    a = ConvexArea(area)
    return OnlineCoveragePlanner(a, PlannerSettings(**kw), CoverageGrid(a.polygon, margin_m=20))


def test_a_non_convex_area_or_one_without_a_horizontal_lowest_edge_is_refused():
    with pytest.raises(ValueError, match="not convex"):
        ConvexArea(shapely.Polygon([(0, 0), (10, 0), (10, 10), (5, 5), (0, 10)]))
    with pytest.raises(ValueError, match="lowest edge is not horizontal"):
        ConvexArea(shapely.Polygon([(0, 5), (5, 0), (10, 5), (5, 10)]))


def test_the_boundary_crossing_of_a_triangle():
    (x_l, s_l), (x_r, s_r) = ConvexArea(TRIANGLE).crossing(45.0)
    assert (x_l, x_r) == pytest.approx((30.0, 90.0))
    assert (s_l, s_r) == pytest.approx((1.5, -1.5))
    (x_l, s_l), (x_r, s_r) = ConvexArea(RECT).crossing(-7.0)  # clipped into the area
    assert (x_l, x_r) == (0.0, 100.0) and math.isinf(s_l) and math.isinf(s_r)


def test_the_border_regions_lie_outside_the_area_on_their_side():
    a = ConvexArea(TRIANGLE)
    bounds = (-20, -20, 140, 110)
    above, right = a.beyond("above", bounds), a.beyond("right", bounds)
    assert above.contains(shapely.Point(60, 100)) and above.contains(shapely.Point(10, 80))
    assert not above.intersects(shapely.Point(60, 45))
    assert right.contains(shapely.Point(110, 30)) and not right.contains(shapely.Point(10, 30))
    assert above.intersection(a.polygon).area == pytest.approx(0.0, abs=1e-9)


def test_in_a_lane_dx_is_dx_max_along_the_direction_of_flip():
    p = planner()
    centres = np.array([[30.0, 30.0], [40.0, 30.0]])
    assert p.plan(0, centres, HALF).d[0] == pytest.approx(0.1)
    p.flip = 1
    assert p.plan(1, centres, HALF).d[0] == pytest.approx(-0.1)


@settings(max_examples=25, deadline=None)
@given(top=st.floats(40.0, 75.0))
def test_dy_keeps_the_overlap_with_the_upper_border_within_the_band(top):
    """Algorithm 1, lines 3-8, in the first lane: p is the share of the (projected) union shape
    beyond the upper border; below L_thr the swarm moves up, from H_thr on it moves down, and
    in between it goes straight."""
    p = planner()
    centres = np.array([[30.0, top - 5.0], [40.0, top - 5.0]])  # the union shape's top at `top`
    step = p.plan(0, centres, HALF)
    share = 100 * max(0.0, min(top - 60.0, 10.0)) / 10.0  # of the 10 m high shape above y = 60
    assert step.p == pytest.approx(share, abs=2.5)  # a cell row of 0.25 m is 2.5 % of 10 m
    if step.p < 20.0:
        assert step.d[1] == pytest.approx(0.1 * (1 - step.p / 20.0))
    elif step.p >= 60.0:
        assert step.d[1] == pytest.approx(-0.1 * step.p / 100.0)
    else:
        assert step.d[1] == 0.0


def test_full_overlap_moves_down_by_dy_max():
    """ "Only when complete overlap occurs, i.e. p = 100, it results in d_y = -dy_max"."""
    p = planner()
    step = p.plan(0, np.array([[30.0, 75.0], [40.0, 75.0]]), HALF)
    assert step.p == pytest.approx(100.0) and step.d[1] == pytest.approx(-0.1)


def test_the_overlap_counts_the_previous_lanes_not_the_current_one():
    """The overall polygon is what was covered before the current lane's turn began."""
    p = planner()
    here = np.array([[30.0, 30.0], [40.0, 30.0]])
    p.observe(0, here, HALF)  # covered in this lane, right under the swarm
    assert p.plan(1, here, HALF).p == pytest.approx(0.0)


def test_a_turn_at_a_vertical_border_lasts_ceil_gamma_v_steps_down_then_flips():
    """Eq. (5.6) with a vertical border (turn_end = "steps", the thesis as printed)."""
    p = planner(turn_end="steps", gamma=2.0)
    centres = np.array([[90.0, 30.0], [95.0, 30.0]])  # the union shape touches x = 100
    first = p.plan(0, centres, HALF)
    assert first.turning and first.d[1] == pytest.approx(-0.1)
    v = 10.0  # the union shape's height, m
    steps = 1
    while p.flip == 0:
        assert p.plan(steps, centres, HALF).d[1] == pytest.approx(-0.1)
        steps += 1
    assert steps == math.ceil(2.0 * v) and p.turns == 1 and p.direction == -1


def test_a_turn_at_a_sloped_border_takes_rho_over_sigma_more_steps():
    """Eq. (5.6): ceil(gamma V + rho / |sigma|), sigma the slope of the border segment."""
    p = planner(TRIANGLE, turn_end="steps", gamma=2.0, rho=6.0, safedist=6.0)
    y = 30.0  # the union shape's lowest edge; the right border there is at x = 100
    centres = np.array([[85.0, y + 5], [90.0, y + 5]])  # its right edge at 95: safedist 5 m
    p.plan(0, centres, HALF)
    assert p._turn_left + 1 == math.ceil(2.0 * 10.0 + 6.0 / 1.5)


def test_the_turn_follows_a_sloped_border():
    p = planner(TRIANGLE, safedist=6.0)
    step = p.plan(0, np.array([[85.0, 35.0], [90.0, 35.0]]), HALF)
    # Down the right edge of slope -1.5: 0.1 m down is 0.1 / 1.5 m to the left, plus a push
    # toward the border (nothing of the shape is beyond it yet): within dx_max.
    assert step.turning and step.d[1] == pytest.approx(-0.1)
    assert -0.1 <= step.d[0] <= 0.1


def test_the_mission_is_done_when_the_lowest_edge_is_covered():
    p = planner()
    assert not p.done
    xs = np.arange(2.0, 100.0, 4.0)
    p.observe(0, np.column_stack([xs, np.full_like(xs, 1.0)]), np.full(len(xs), 2.5))
    assert p.done


def test_the_mission_is_done_once_the_swarm_has_passed_below_the_area():
    """ "The path planning algorithm keeps running until the swarm reaches the bottom of the
    area": a union shape wholly below the lowest edge ends it, covered edge or not."""
    p = planner()
    p.observe(0, np.array([[50.0, -6.0], [60.0, -6.0]]), HALF)  # top edge at y = -1
    assert p.done
    p.observe(1, np.array([[50.0, -4.0], [60.0, -4.0]]), HALF)  # its top at y = 1: inside
    assert not p.done


def test_outside_metrics_measure_the_flight_beyond_the_area():
    """The leader outside the area, the footprint area outside it and the depth below it, on
    hand-made flights over the 10 m square (its boundary counts as inside)."""
    from types import SimpleNamespace

    from mascot.systems.online_planner.metrics import outside_area

    square = shapely.box(0.0, 0.0, 10.0, 10.0)

    def flight(xy, half):
        xy = np.asarray(xy, dtype=float)
        return SimpleNamespace(area_polygon=square, area_bounds=square.bounds, positions=xy,
                               half_sides=np.full(xy.shape[:2], half))  # fmt: skip

    inside = flight([[[5.0, 5.0]], [[5.0, 1.0]], [[0.0, 5.0]]], 1.0)  # one on the boundary
    assert outside_area(inside) == {
        "leader_outside_area_fraction": 0.0,
        "footprint_outside_area_fraction": pytest.approx(1 / 6),  # half of one of 3 squares
        "leader_below_area_m": 0.0,
    }
    below = flight([[[5.0, 5.0], [5.0, 7.0]], [[5.0, -2.5], [5.0, 7.0]]], 1.0)
    out = outside_area(below)
    assert out["leader_outside_area_fraction"] == 0.5
    assert out["footprint_outside_area_fraction"] == pytest.approx(0.25)  # 1 of 4 squares
    assert out["leader_below_area_m"] == 2.5
